//! Wavefront `.obj` triangle surfaces.

use super::parse::{Format, Lines, ParseError, ParseErrorKind, quote, utf8};
use super::{TetMesh, TriMesh, check_indices, check_point, check_positions};
use crate::error::{Error, Result};
use nalgebra::Vector3;
use std::io::Write;
use std::path::Path;

/// OBJ statements that are valid but carry nothing for a triangle surface.
const SKIPPED: &[&str] = &[
    "vt",
    "vn",
    "vp",
    "o",
    "g",
    "s",
    "mg",
    "usemtl",
    "mtllib",
    "l",
    "p",
    "lod",
    "shadow_obj",
    "trace_obj",
    "ctech",
    "stech",
    "bevel",
    "c_interp",
    "d_interp",
    "maplib",
    "usemap",
    "cstype",
    "deg",
    "bmat",
    "step",
    "curv",
    "curv2",
    "surf",
    "parm",
    "trim",
    "hole",
    "scrv",
    "sp",
    "end",
    "con",
    "call",
    "csh",
];

/// Parses the contents of a Wavefront `.obj` file into a triangle mesh.
///
/// Reading keeps vertices (`v x y z [w]`, or `v x y z r g b` with vertex
/// colours; only x, y, z are kept) and faces (`f`). A face lists 3 or more
/// vertex references `i`, `i/t`, `i//n` or `i/t/n`; texture and normal
/// indices are checked to be integers and otherwise ignored. Indices are
/// 1-based; negative indices count back from the last vertex defined so far
/// (`-1` is the latest). A polygon with k vertices is fan-triangulated into
/// k − 2 triangles (v₀, vᵢ, vᵢ₊₁). All objects and groups are merged into
/// one mesh. Other statements of the format (`vt`, `vn`, `o`, `g`, `s`,
/// `usemtl`, `mtllib`, lines `l`, points `p`, free-form geometry, ...) are
/// skipped; an unknown statement is an error. Line continuation with `\` is
/// not supported.
///
/// # Errors
/// A [`ParseError`] with the line number for an empty file, malformed or
/// non-finite numbers, a face with fewer than 3 vertices, a vertex index
/// that is 0 or refers to a vertex not defined before the face, or an
/// unknown statement.
///
/// # Example
/// ```
/// let src = "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1/1/1 2/2/1 3/3/1 -1//1\n";
/// let mesh = ergon::mesh::parse_obj(src).unwrap();
/// assert_eq!(mesh.triangles, vec![[0, 1, 2], [0, 2, 3]]);
/// ```
pub fn parse_obj(src: &str) -> Result<TriMesh, ParseError> {
    let mut lines = Lines::new(src, Format::Obj, Some('#'));
    let mut mesh = TriMesh::default();
    let mut any = false;
    let mut face: Vec<usize> = Vec::new();
    while let Some(line) = lines.next_line() {
        any = true;
        let mut fields = line.split_whitespace();
        let keyword = fields.next().unwrap_or("");
        match keyword {
            "v" => {
                let mut p = [0.0; 3];
                let mut found = 0;
                for (k, t) in fields.enumerate() {
                    let x = lines.real(t)?;
                    if k < 3 {
                        p[k] = x;
                    }
                    found += 1;
                }
                if !(3..=7).contains(&found) {
                    return Err(lines.error(ParseErrorKind::WrongFieldCount {
                        expected: 4,
                        found: found + 1,
                    }));
                }
                mesh.vertices.push(Vector3::from(p));
            }
            "f" | "fo" => {
                face.clear();
                for r in fields {
                    face.push(vertex_ref(&lines, r, mesh.vertices.len())?);
                }
                if face.len() < 3 {
                    return Err(lines.error(ParseErrorKind::InvalidValue {
                        what: "face (fewer than 3 vertices)",
                        found: quote(line),
                    }));
                }
                for k in 1..face.len() - 1 {
                    mesh.triangles.push([face[0], face[k], face[k + 1]]);
                }
            }
            k if SKIPPED.contains(&k) => {}
            other => {
                return Err(lines.error(ParseErrorKind::UnexpectedToken {
                    expected: "an OBJ statement".into(),
                    found: quote(other),
                }));
            }
        }
    }
    if !any {
        return Err(ParseError::new(Format::Obj, 1, ParseErrorKind::Empty));
    }
    Ok(mesh)
}

/// Resolves one face vertex reference `i[/t[/n]]` against the `count`
/// vertices defined so far.
fn vertex_ref(lines: &Lines<'_>, token: &str, count: usize) -> Result<usize, ParseError> {
    let mut parts = token.split('/');
    let raw = lines.int(parts.next().unwrap_or(""))?;
    let mut extra = 0;
    for p in parts {
        extra += 1;
        if extra > 2 {
            return Err(lines.error(ParseErrorKind::InvalidValue {
                what: "vertex reference",
                found: quote(token),
            }));
        }
        if !p.is_empty() {
            lines.int(p)?;
        }
    }
    let resolved = if raw > 0 {
        usize::try_from(raw - 1).ok().filter(|&i| i < count)
    } else if raw < 0 {
        usize::try_from(raw.unsigned_abs())
            .ok()
            .and_then(|back| count.checked_sub(back))
    } else {
        None
    };
    resolved.ok_or_else(|| lines.error(ParseErrorKind::IndexOutOfRange { index: raw, count }))
}

/// Reads a Wavefront `.obj` file; see [`parse_obj`].
///
/// # Errors
/// [`crate::Error::Io`] if the file cannot be read, [`crate::Error::Parse`]
/// (with the path) if it is malformed.
pub fn read_obj(path: impl AsRef<Path>) -> Result<TriMesh> {
    let path = path.as_ref();
    let bytes = std::fs::read(path).map_err(|e| Error::io(path, &e))?;
    utf8(&bytes, Format::Obj)
        .and_then(parse_obj)
        .map_err(|e| e.with_path(path).into())
}

/// Writes a triangle mesh as `.obj` (`v` lines, then 1-based `f` lines).
/// Coordinates are written as they are, in shortest round-trip form
/// (Blender's importer assumes +Y up by default; choose "Z up" for ergon's
/// z-up scenes).
///
/// # Errors
/// [`crate::Error::NonFinite`] for a NaN or infinite position,
/// [`crate::Error::IndexOutOfRange`] for a triangle index past the vertex
/// list, [`crate::Error::Io`] if writing fails.
pub fn write_obj<W: Write>(
    w: W,
    vertices: &[Vector3<f64>],
    triangles: &[[usize; 3]],
) -> Result<()> {
    check_positions(vertices)?;
    check_indices(triangles, vertices.len(), "triangle")?;
    write_obj_unchecked(w, vertices.iter(), triangles)
}

/// Writes a `.obj` file at `path`; see [`write_obj`].
///
/// # Errors
/// As [`write_obj`], and [`crate::Error::Io`] if the file cannot be created.
pub fn save_obj(
    path: impl AsRef<Path>,
    vertices: &[Vector3<f64>],
    triangles: &[[usize; 3]],
) -> Result<()> {
    let path = path.as_ref();
    let file = std::fs::File::create(path).map_err(|e| Error::io(path, &e))?;
    write_obj(file, vertices, triangles).map_err(|e| e.at_path(path))
}

fn write_obj_unchecked<'a, W: Write>(
    w: W,
    vertices: impl Iterator<Item = &'a Vector3<f64>>,
    triangles: &[[usize; 3]],
) -> Result<()> {
    let mut w = std::io::BufWriter::new(w);
    for p in vertices {
        writeln!(w, "v {:?} {:?} {:?}", p.x, p.y, p.z)?;
    }
    for [a, b, c] in triangles {
        writeln!(w, "f {} {} {}", a + 1, b + 1, c + 1)?;
    }
    w.flush()?;
    Ok(())
}

/// A triangle surface over a subset of a mesh's vertices, e.g. the boundary
/// of a [`TetMesh`]: computed once, then written frame after frame with the
/// current positions of the whole mesh.
///
/// # Example
/// ```
/// use ergon::mesh::{tet_box, Surface};
/// use nalgebra::Vector3;
/// let mesh = tet_box([2, 2, 2], Vector3::new(1.0, 1.0, 1.0));
/// let surface = Surface::boundary(&mesh);
/// assert_eq!(surface.vertices.len(), 27 - 1); // all but the centre vertex
/// let mut obj = Vec::new();
/// surface.write_obj(&mut obj, &mesh.vertices).unwrap();
/// ```
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Surface {
    /// The mesh vertex behind each surface vertex, in increasing order.
    pub vertices: Vec<usize>,
    /// Triangles over surface vertices (indices into [`Surface::vertices`]).
    pub triangles: Vec<[usize; 3]>,
}

impl Surface {
    /// The surface made of `triangles` (indices into a mesh's vertices),
    /// keeping only the vertices they use.
    pub fn new(triangles: &[[usize; 3]]) -> Self {
        let mut vertices: Vec<usize> = triangles.iter().flatten().copied().collect();
        vertices.sort_unstable();
        vertices.dedup();
        let local = |i: usize| vertices.binary_search(&i).unwrap_or_default();
        let triangles = triangles.iter().map(|t| t.map(local)).collect();
        Self {
            vertices,
            triangles,
        }
    }

    /// The boundary surface of a tetrahedral mesh ([`TetMesh::boundary`]),
    /// outward oriented.
    pub fn boundary(mesh: &TetMesh) -> Self {
        Self::new(&mesh.boundary())
    }

    /// The surface as a [`TriMesh`] at the given positions of the whole
    /// mesh.
    ///
    /// # Errors
    /// [`crate::Error::IndexOutOfRange`] if `positions` is shorter than the
    /// mesh the surface was made from.
    pub fn tri_mesh(&self, positions: &[Vector3<f64>]) -> Result<TriMesh> {
        self.check(positions)?;
        Ok(TriMesh {
            vertices: self.vertices.iter().map(|&i| positions[i]).collect(),
            triangles: self.triangles.clone(),
        })
    }

    /// Writes the surface as `.obj` at the given positions of the whole
    /// mesh (one frame of an animation).
    ///
    /// # Errors
    /// [`crate::Error::IndexOutOfRange`] if `positions` is shorter than the
    /// mesh the surface was made from, [`crate::Error::NonFinite`] for a NaN
    /// or infinite position on the surface, [`crate::Error::Io`] if writing
    /// fails.
    pub fn write_obj<W: Write>(&self, w: W, positions: &[Vector3<f64>]) -> Result<()> {
        self.check(positions)?;
        write_obj_unchecked(
            w,
            self.vertices.iter().map(|&i| &positions[i]),
            &self.triangles,
        )
    }

    /// Writes the surface to an `.obj` file; see [`Surface::write_obj`].
    ///
    /// # Errors
    /// As [`Surface::write_obj`], and [`crate::Error::Io`] if the file
    /// cannot be created.
    pub fn save_obj(&self, path: impl AsRef<Path>, positions: &[Vector3<f64>]) -> Result<()> {
        let path = path.as_ref();
        let file = std::fs::File::create(path).map_err(|e| Error::io(path, &e))?;
        self.write_obj(file, positions).map_err(|e| e.at_path(path))
    }

    fn check(&self, positions: &[Vector3<f64>]) -> Result<()> {
        if let Some(&last) = self.vertices.last() {
            if last >= positions.len() {
                return Err(Error::IndexOutOfRange {
                    index: last,
                    len: positions.len(),
                    context: "surface vertex".into(),
                });
            }
        }
        for &i in &self.vertices {
            check_point(i, positions[i].as_slice())?;
        }
        Ok(())
    }
}
