//! VTK output for ParaView: XML unstructured grids (`.vtu`, ASCII) with
//! named per-vertex and per-cell arrays, and `.pvd` collections that make a
//! sequence of `.vtu` frames an animation.
//!
//! The writers know nothing about materials: fields (velocity, energy
//! density ψ, von Mises stress, ...) are computed by the caller and passed
//! in as named [`Field`]s.

use super::check_point;
use crate::error::{Error, Result};
use nalgebra::{Vector2, Vector3};
use std::borrow::Cow;
use std::io::Write;
use std::path::{Path, PathBuf};

/// A cell type VTK knows: a fixed list of vertex indices and its VTK cell
/// type code.
pub trait VtkCell {
    /// The VTK cell type code (`VTK_TETRA` = 10, `VTK_TRIANGLE` = 5, ...).
    const VTK_TYPE: u8;
    /// The cell's vertex indices, in VTK's order.
    fn nodes(&self) -> &[usize];
}

/// `VTK_VERTEX`: a single point.
impl VtkCell for [usize; 1] {
    const VTK_TYPE: u8 = 1;
    fn nodes(&self) -> &[usize] {
        self
    }
}

/// `VTK_LINE`: a segment (springs, rods).
impl VtkCell for [usize; 2] {
    const VTK_TYPE: u8 = 3;
    fn nodes(&self) -> &[usize] {
        self
    }
}

/// `VTK_TRIANGLE`.
impl VtkCell for [usize; 3] {
    const VTK_TYPE: u8 = 5;
    fn nodes(&self) -> &[usize] {
        self
    }
}

/// `VTK_TETRA`.
impl VtkCell for [usize; 4] {
    const VTK_TYPE: u8 = 10;
    fn nodes(&self) -> &[usize] {
        self
    }
}

/// A point VTK can place: 3D positions as they are, 2D positions in the
/// plane z = 0.
pub trait VtkPoint {
    /// The point's x, y, z coordinates.
    fn xyz(&self) -> [f64; 3];
}

impl VtkPoint for Vector3<f64> {
    fn xyz(&self) -> [f64; 3] {
        [self.x, self.y, self.z]
    }
}

impl VtkPoint for Vector2<f64> {
    fn xyz(&self) -> [f64; 3] {
        [self.x, self.y, 0.0]
    }
}

/// The values of a [`Field`]: one tuple per vertex (point data) or per cell
/// (cell data).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum FieldData<'a> {
    /// One scalar per tuple (energy density, von Mises stress, ...).
    Scalars(&'a [f64]),
    /// One 3-vector per tuple (velocity, force, ...).
    Vectors(&'a [Vector3<f64>]),
    /// `components` values per tuple, stored contiguously: tuple `i` is
    /// `values[components·i .. components·(i + 1)]` (e.g. a flat state
    /// vector `[v₀ₓ, v₀ᵧ, v₀𝓏, v₁ₓ, ...]` with 3 components).
    Components {
        /// Values per tuple (≥ 1).
        components: usize,
        /// The values, `components` × number of tuples of them.
        values: &'a [f64],
    },
}

/// A named array of per-vertex or per-cell values for a `.vtu` file.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Field<'a> {
    /// The array's name as ParaView shows it.
    pub name: &'a str,
    /// The values.
    pub data: FieldData<'a>,
}

impl<'a> Field<'a> {
    /// A scalar field.
    pub fn scalars(name: &'a str, values: &'a [f64]) -> Self {
        Self {
            name,
            data: FieldData::Scalars(values),
        }
    }

    /// A 3-vector field.
    pub fn vectors(name: &'a str, values: &'a [Vector3<f64>]) -> Self {
        Self {
            name,
            data: FieldData::Vectors(values),
        }
    }

    /// A field of `components` values per tuple, stored contiguously.
    pub fn components(name: &'a str, components: usize, values: &'a [f64]) -> Self {
        Self {
            name,
            data: FieldData::Components { components, values },
        }
    }

    /// Values per tuple.
    fn width(&self) -> usize {
        match self.data {
            FieldData::Scalars(_) => 1,
            FieldData::Vectors(_) => 3,
            FieldData::Components { components, .. } => components,
        }
    }

    /// The flat values.
    fn flat(&self) -> impl Iterator<Item = f64> + '_ {
        let (s, v): (&[f64], &[Vector3<f64>]) = match self.data {
            FieldData::Scalars(s) => (s, &[]),
            FieldData::Components { values, .. } => (values, &[]),
            FieldData::Vectors(v) => (&[], v),
        };
        s.iter()
            .copied()
            .chain(v.iter().flat_map(|p| [p.x, p.y, p.z]))
    }

    /// Checks the name, the tuple count (`expected`, in `what`) and that
    /// every value is finite.
    fn check(&self, expected: usize, what: &str) -> Result<()> {
        if self.name.is_empty() {
            return Err(Error::InvalidInput(format!(
                "{what} field with an empty name"
            )));
        }
        let width = self.width();
        if width == 0 {
            return Err(Error::InvalidInput(format!(
                "{what} field `{}` with 0 components",
                self.name
            )));
        }
        let len = match self.data {
            FieldData::Scalars(s) => s.len(),
            FieldData::Vectors(v) => v.len() * 3,
            FieldData::Components { values, .. } => values.len(),
        };
        if len != expected * width {
            return Err(Error::SizeMismatch {
                context: format!("{what} field `{}` ({width} values per tuple)", self.name),
                expected: expected * width,
                got: len,
            });
        }
        if let Some(k) = self.flat().position(|x| !x.is_finite()) {
            return Err(Error::NonFinite(format!(
                "{what} field `{}`, tuple {}",
                self.name,
                k / width
            )));
        }
        Ok(())
    }
}

/// Escapes a string for an XML attribute value.
fn xml(s: &str) -> Cow<'_, str> {
    if !s.contains(['&', '<', '>', '"', '\'']) {
        return Cow::Borrowed(s);
    }
    let mut out = String::with_capacity(s.len() + 8);
    for c in s.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&apos;"),
            c => out.push(c),
        }
    }
    Cow::Owned(out)
}

fn check_fields(fields: &[Field<'_>], expected: usize, what: &str) -> Result<()> {
    for (i, f) in fields.iter().enumerate() {
        f.check(expected, what)?;
        if fields[..i].iter().any(|g| g.name == f.name) {
            return Err(Error::InvalidInput(format!(
                "two {what} fields named `{}`",
                f.name
            )));
        }
    }
    Ok(())
}

fn write_fields(w: &mut impl Write, tag: &str, fields: &[Field<'_>]) -> std::io::Result<()> {
    if fields.is_empty() {
        return Ok(());
    }
    writeln!(w, "      <{tag}>")?;
    for f in fields {
        let width = f.width();
        writeln!(
            w,
            "        <DataArray type=\"Float64\" Name=\"{}\" NumberOfComponents=\"{width}\" format=\"ascii\">",
            xml(f.name)
        )?;
        for (k, x) in f.flat().enumerate() {
            let sep = if (k + 1) % width == 0 { '\n' } else { ' ' };
            write!(w, "{x:?}{sep}")?;
        }
        writeln!(w, "        </DataArray>")?;
    }
    writeln!(w, "      </{tag}>")
}

/// Writes one frame as a VTK XML unstructured grid (`.vtu`, ASCII): the
/// `points`, the `cells` (tetrahedra, triangles, segments or points — one
/// kind per file), and named per-vertex (`point_data`) and per-cell
/// (`cell_data`) arrays. The writer knows nothing about materials: fields
/// (velocity, energy density ψ, von Mises stress, ...) are computed by the
/// caller. Floats are written in their shortest round-trip form.
///
/// # Errors
/// [`Error::NonFinite`] for a NaN or infinite position or field value,
/// [`Error::IndexOutOfRange`] for a cell index past the points,
/// [`Error::SizeMismatch`] for a field whose length does not match the
/// points or cells, [`Error::InvalidInput`] for an empty or repeated field
/// name, [`Error::Io`] if writing fails.
///
/// # Example
/// ```
/// use ergon::mesh::{tet_box, write_vtu, Field};
/// use nalgebra::Vector3;
/// let mesh = tet_box([1, 1, 1], Vector3::new(1.0, 1.0, 1.0));
/// let velocity = vec![Vector3::new(0.0, 0.0, -1.0); mesh.vertices.len()];
/// let psi = vec![0.0; mesh.tets.len()];
/// let mut vtu = Vec::new();
/// write_vtu(
///     &mut vtu,
///     &mesh.vertices,
///     &mesh.tets,
///     &[Field::vectors("velocity", &velocity)],
///     &[Field::scalars("energy density", &psi)],
/// )
/// .unwrap();
/// ```
pub fn write_vtu<W: Write, P: VtkPoint, C: VtkCell>(
    w: W,
    points: &[P],
    cells: &[C],
    point_data: &[Field<'_>],
    cell_data: &[Field<'_>],
) -> Result<()> {
    for (i, p) in points.iter().enumerate() {
        check_point(i, &p.xyz())?;
    }
    for (e, c) in cells.iter().enumerate() {
        if let Some(&i) = c.nodes().iter().find(|&&i| i >= points.len()) {
            return Err(Error::IndexOutOfRange {
                index: i,
                len: points.len(),
                context: format!("cell {e}"),
            });
        }
    }
    check_fields(point_data, points.len(), "point")?;
    check_fields(cell_data, cells.len(), "cell")?;

    let mut w = std::io::BufWriter::new(w);
    writeln!(w, "<?xml version=\"1.0\"?>")?;
    writeln!(
        w,
        "<VTKFile type=\"UnstructuredGrid\" version=\"0.1\" byte_order=\"LittleEndian\">"
    )?;
    writeln!(w, "  <UnstructuredGrid>")?;
    writeln!(
        w,
        "    <Piece NumberOfPoints=\"{}\" NumberOfCells=\"{}\">",
        points.len(),
        cells.len()
    )?;
    write_fields(&mut w, "PointData", point_data)?;
    write_fields(&mut w, "CellData", cell_data)?;
    writeln!(w, "      <Points>")?;
    writeln!(
        w,
        "        <DataArray type=\"Float64\" Name=\"Points\" NumberOfComponents=\"3\" format=\"ascii\">"
    )?;
    for p in points {
        let [x, y, z] = p.xyz();
        writeln!(w, "{x:?} {y:?} {z:?}")?;
    }
    writeln!(w, "        </DataArray>")?;
    writeln!(w, "      </Points>")?;
    writeln!(w, "      <Cells>")?;
    writeln!(
        w,
        "        <DataArray type=\"Int64\" Name=\"connectivity\" format=\"ascii\">"
    )?;
    for c in cells {
        let mut sep = "";
        for i in c.nodes() {
            write!(w, "{sep}{i}")?;
            sep = " ";
        }
        writeln!(w)?;
    }
    writeln!(w, "        </DataArray>")?;
    writeln!(
        w,
        "        <DataArray type=\"Int64\" Name=\"offsets\" format=\"ascii\">"
    )?;
    let mut offset = 0;
    for c in cells {
        offset += c.nodes().len();
        writeln!(w, "{offset}")?;
    }
    writeln!(w, "        </DataArray>")?;
    writeln!(
        w,
        "        <DataArray type=\"UInt8\" Name=\"types\" format=\"ascii\">"
    )?;
    for _ in cells {
        writeln!(w, "{}", C::VTK_TYPE)?;
    }
    writeln!(w, "        </DataArray>")?;
    writeln!(w, "      </Cells>")?;
    writeln!(w, "    </Piece>")?;
    writeln!(w, "  </UnstructuredGrid>")?;
    writeln!(w, "</VTKFile>")?;
    w.flush()?;
    Ok(())
}

/// Writes a `.vtu` file at `path`; see [`write_vtu`].
///
/// # Errors
/// As [`write_vtu`], and [`Error::Io`] if the file cannot be created.
pub fn save_vtu<P: VtkPoint, C: VtkCell>(
    path: impl AsRef<Path>,
    points: &[P],
    cells: &[C],
    point_data: &[Field<'_>],
    cell_data: &[Field<'_>],
) -> Result<()> {
    let path = path.as_ref();
    let file = std::fs::File::create(path).map_err(|e| Error::io(path, &e))?;
    write_vtu(file, points, cells, point_data, cell_data).map_err(|e| e.at_path(path))
}

/// Writes a ParaView collection (`.pvd`): the animation made of the
/// `(time, file)` frames, file paths relative to the `.pvd` file's folder.
///
/// # Errors
/// [`Error::NonFinite`] for a NaN or infinite time, [`Error::InvalidInput`]
/// for a path that is not valid UTF-8, [`Error::Io`] if writing fails.
pub fn write_pvd<W: Write, F: AsRef<Path>>(w: W, frames: &[(f64, F)]) -> Result<()> {
    let mut files = Vec::with_capacity(frames.len());
    for (k, (t, f)) in frames.iter().enumerate() {
        if !t.is_finite() {
            return Err(Error::NonFinite(format!("time of frame {k}: {t}")));
        }
        let f = f.as_ref();
        files.push(f.to_str().ok_or_else(|| {
            Error::InvalidInput(format!("frame {k}: path {} is not UTF-8", f.display()))
        })?);
    }
    let mut w = std::io::BufWriter::new(w);
    writeln!(w, "<?xml version=\"1.0\"?>")?;
    writeln!(
        w,
        "<VTKFile type=\"Collection\" version=\"0.1\" byte_order=\"LittleEndian\">"
    )?;
    writeln!(w, "  <Collection>")?;
    for ((t, _), f) in frames.iter().zip(files) {
        writeln!(
            w,
            "    <DataSet timestep=\"{t:?}\" group=\"\" part=\"0\" file=\"{}\"/>",
            xml(f)
        )?;
    }
    writeln!(w, "  </Collection>")?;
    writeln!(w, "</VTKFile>")?;
    w.flush()?;
    Ok(())
}

/// Writes a `.pvd` file at `path`; see [`write_pvd`].
///
/// # Errors
/// As [`write_pvd`], and [`Error::Io`] if the file cannot be created.
pub fn save_pvd<F: AsRef<Path>>(path: impl AsRef<Path>, frames: &[(f64, F)]) -> Result<()> {
    let path = path.as_ref();
    let file = std::fs::File::create(path).map_err(|e| Error::io(path, &e))?;
    write_pvd(file, frames).map_err(|e| e.at_path(path))
}

/// An animation on disk: frames `<stem>_000000.vtu`, `<stem>_000001.vtu`,
/// ... in a folder, and the collection `<stem>.pvd` listing them, rewritten
/// after every frame (so it is valid even if the run stops early).
///
/// # Example
/// ```no_run
/// use ergon::mesh::{tet_box, Field, VtuSeries};
/// use nalgebra::Vector3;
/// let mesh = tet_box([4, 1, 1], Vector3::new(4.0, 1.0, 1.0));
/// let mut series = VtuSeries::new("out", "beam")?;
/// for step in 0..10 {
///     let t = 0.01 * step as f64;
///     series.write_frame(t, &mesh.vertices, &mesh.tets, &[], &[])?;
/// }
/// # Ok::<(), ergon::Error>(())
/// ```
#[derive(Debug, Clone)]
pub struct VtuSeries {
    dir: PathBuf,
    stem: String,
    frames: Vec<(f64, String)>,
}

impl VtuSeries {
    /// A new, empty series in folder `dir` (created if missing).
    ///
    /// # Errors
    /// [`Error::Io`] if the folder cannot be created,
    /// [`Error::InvalidInput`] for an empty stem or one containing a path
    /// separator.
    pub fn new(dir: impl AsRef<Path>, stem: &str) -> Result<Self> {
        if stem.is_empty() || stem.contains(['/', '\\']) {
            return Err(Error::InvalidInput(format!(
                "series stem `{stem}` must be a non-empty file name"
            )));
        }
        let dir = dir.as_ref().to_path_buf();
        std::fs::create_dir_all(&dir).map_err(|e| Error::io(&dir, &e))?;
        Ok(Self {
            dir,
            stem: stem.to_string(),
            frames: Vec::new(),
        })
    }

    /// Writes the next frame at time `time` (see [`write_vtu`]) and
    /// rewrites the `.pvd`. Returns the frame's path.
    ///
    /// # Errors
    /// As [`write_vtu`] and [`write_pvd`]; a failed frame is not added.
    pub fn write_frame<P: VtkPoint, C: VtkCell>(
        &mut self,
        time: f64,
        points: &[P],
        cells: &[C],
        point_data: &[Field<'_>],
        cell_data: &[Field<'_>],
    ) -> Result<PathBuf> {
        if !time.is_finite() {
            return Err(Error::NonFinite(format!("frame time {time}")));
        }
        let name = format!("{}_{:06}.vtu", self.stem, self.frames.len());
        let path = self.dir.join(&name);
        save_vtu(&path, points, cells, point_data, cell_data)?;
        self.frames.push((time, name));
        save_pvd(self.pvd_path(), &self.frames)?;
        Ok(path)
    }

    /// The path of the `.pvd` collection.
    pub fn pvd_path(&self) -> PathBuf {
        self.dir.join(format!("{}.pvd", self.stem))
    }

    /// The frames written so far: (time, file name relative to the folder).
    pub fn frames(&self) -> &[(f64, String)] {
        &self.frames
    }
}
