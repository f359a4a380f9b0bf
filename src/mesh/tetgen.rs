//! TetGen `.node` / `.ele` files (3D, ASCII).

use super::parse::{Format, Lines, ParseError, ParseErrorKind, capacity, quote, utf8};
use super::{TetMesh, check_indices, check_positions};
use crate::error::Result;
use nalgebra::Vector3;
use std::ffi::OsString;
use std::io::Write;
use std::path::{Path, PathBuf};

/// Parses the contents of a TetGen `.node` file and its `.ele` file into a
/// [`TetMesh`]. Element indices are checked against the points.
///
/// `.node`: a header `<#points> [<dimension = 3> [<#attributes>
/// [<#boundary markers = 0|1>]]]`, then one line per point
/// `<index> <x> <y> <z> [attributes...] [marker]`. `.ele`: a header
/// `<#tets> [<nodes per tet = 4|10> [<#attributes>]]`, then one line per
/// tetrahedron `<index> <n1> ... <nk> [attributes...]`. Records are numbered
/// consecutively from 0 or 1 (the first record decides); `#` starts a
/// comment that runs to the end of the line. Attributes and markers are
/// validated and dropped; of a 10-node (second-order) tetrahedron only the
/// 4 corners are kept. Vertex order is kept as written (orientation is the
/// elements' business, not the reader's).
///
/// # Errors
/// A [`ParseError`] with the format ([`Format::TetgenNode`] or
/// [`Format::TetgenEle`]) and line number for any malformed input.
///
/// # Example
/// ```
/// let node = "4 3 0 0\n1 0 0 0\n2 1 0 0\n3 0 1 0\n4 0 0 1\n";
/// let ele = "1 4 0\n1 1 2 3 4\n";
/// let mesh = ergon::mesh::parse_tetgen(node, ele).unwrap();
/// assert_eq!(mesh.tets, vec![[0, 1, 2, 3]]);
/// ```
pub fn parse_tetgen(node: &str, ele: &str) -> Result<TetMesh, ParseError> {
    let (vertices, first) = parse_node(node)?;
    let tets = parse_ele(ele, vertices.len(), first)?;
    Ok(TetMesh { vertices, tets })
}

/// Parses a `.node` file: the points and the number of the first one.
fn parse_node(src: &str) -> Result<(Vec<Vector3<f64>>, u64), ParseError> {
    let mut lines = Lines::new(src, Format::TetgenNode, Some('#'));
    let header = lines
        .next_line()
        .ok_or_else(|| ParseError::new(Format::TetgenNode, 1, ParseErrorKind::Empty))?;
    let h: Vec<&str> = header.split_whitespace().collect();
    if h.len() > 4 {
        return Err(lines.error(ParseErrorKind::WrongFieldCount {
            expected: 4,
            found: h.len(),
        }));
    }
    let n = lines.count(h[0])?;
    if let Some(&dim) = h.get(1) {
        if lines.uint(dim)? != 3 {
            return Err(lines.error(ParseErrorKind::Unsupported(format!(
                "dimension {} (only 3D .node files)",
                quote(dim)
            ))));
        }
    }
    let attributes = match h.get(2) {
        Some(a) => lines.count(a)?,
        None => 0,
    };
    let markers = match h.get(3) {
        Some(&"0") | None => 0,
        Some(&"1") => 1,
        Some(other) => {
            return Err(lines.error(ParseErrorKind::InvalidValue {
                what: "boundary-marker count (0 or 1)",
                found: quote(other),
            }));
        }
    };
    let fields = attributes.saturating_add(4 + markers);
    let mut vertices = Vec::with_capacity(capacity(n, src.len()));
    let mut first = 0;
    for i in 0..n {
        let line = lines.expect_line("point")?;
        let mut f = line.split_whitespace();
        let found = line.split_whitespace().count();
        if found != fields {
            return Err(lines.error(ParseErrorKind::WrongFieldCount {
                expected: fields,
                found,
            }));
        }
        let mut next = || f.next().unwrap_or("");
        first = numbered(&lines, next(), i, first)?;
        let p = Vector3::new(
            lines.real(next())?,
            lines.real(next())?,
            lines.real(next())?,
        );
        for _ in 0..attributes {
            lines.real(next())?;
        }
        if markers == 1 {
            lines.int(next())?;
        }
        vertices.push(p);
    }
    trailing(&mut lines, "points", n)?;
    Ok((vertices, first))
}

/// Parses an `.ele` file over `count` points numbered from `first`.
fn parse_ele(src: &str, count: usize, first_point: u64) -> Result<Vec<[usize; 4]>, ParseError> {
    let mut lines = Lines::new(src, Format::TetgenEle, Some('#'));
    let header = lines
        .next_line()
        .ok_or_else(|| ParseError::new(Format::TetgenEle, 1, ParseErrorKind::Empty))?;
    let h: Vec<&str> = header.split_whitespace().collect();
    if h.len() > 3 {
        return Err(lines.error(ParseErrorKind::WrongFieldCount {
            expected: 3,
            found: h.len(),
        }));
    }
    let n = lines.count(h[0])?;
    let corners = match h.get(1) {
        None | Some(&"4") => 4,
        Some(&"10") => 10,
        Some(other) => {
            return Err(lines.error(ParseErrorKind::InvalidValue {
                what: "nodes per tetrahedron (4 or 10)",
                found: quote(other),
            }));
        }
    };
    let attributes = match h.get(2) {
        Some(a) => lines.count(a)?,
        None => 0,
    };
    let fields = attributes.saturating_add(1 + corners);
    let mut tets = Vec::with_capacity(capacity(n, src.len()));
    let mut first = 0;
    for i in 0..n {
        let line = lines.expect_line("tetrahedron")?;
        let found = line.split_whitespace().count();
        if found != fields {
            return Err(lines.error(ParseErrorKind::WrongFieldCount {
                expected: fields,
                found,
            }));
        }
        let mut f = line.split_whitespace();
        first = numbered(&lines, f.next().unwrap_or(""), i, first)?;
        let mut tet = [0usize; 4];
        for k in 0..corners {
            let raw = lines.int(f.next().unwrap_or(""))?;
            let index = raw
                .checked_sub(first_point as i64)
                .and_then(|i| usize::try_from(i).ok())
                .filter(|&i| i < count)
                .ok_or_else(|| {
                    lines.error(ParseErrorKind::IndexOutOfRange { index: raw, count })
                })?;
            if let Some(slot) = tet.get_mut(k) {
                *slot = index;
            }
        }
        for t in f {
            lines.real(t)?;
        }
        tets.push(tet);
    }
    trailing(&mut lines, "tetrahedra", n)?;
    Ok(tets)
}

/// Checks the number of record `i` (0-based position in the file): the
/// first record fixes the base (0 or 1), the others follow it. Returns the
/// base.
fn numbered(lines: &Lines<'_>, token: &str, i: usize, first: u64) -> Result<u64, ParseError> {
    let number = lines.uint(token)?;
    if i == 0 {
        if number > 1 {
            return Err(lines.error(ParseErrorKind::NonConsecutive {
                expected: 1,
                found: number,
            }));
        }
        return Ok(number);
    }
    let expected = first + i as u64;
    if number != expected {
        return Err(lines.error(ParseErrorKind::NonConsecutive {
            expected,
            found: number,
        }));
    }
    Ok(first)
}

/// Data after the declared records is a count mismatch.
fn trailing(lines: &mut Lines<'_>, what: &'static str, declared: usize) -> Result<(), ParseError> {
    let Some(_) = lines.next_line() else {
        return Ok(());
    };
    let line = lines.line;
    let mut extra = 1;
    while lines.next_line().is_some() {
        extra += 1;
    }
    Err(lines.error_at(
        line,
        ParseErrorKind::CountMismatch {
            what,
            declared,
            found: declared + extra,
        },
    ))
}

/// `base` with `.ext` appended (`mesh.1` → `mesh.1.node`); a trailing
/// `.node` or `.ele` on `base` is replaced.
fn with_ext(base: &Path, ext: &str) -> PathBuf {
    let base = match base.extension().and_then(|e| e.to_str()) {
        Some("node" | "ele") => base.with_extension(""),
        _ => base.to_path_buf(),
    };
    let mut s: OsString = base.into_os_string();
    s.push(".");
    s.push(ext);
    PathBuf::from(s)
}

/// Reads `<base>.node` and `<base>.ele` (`base` may also name either
/// file); see [`parse_tetgen`].
///
/// # Errors
/// [`crate::Error::Io`] if a file cannot be read, [`crate::Error::Parse`]
/// (with the path) if one is malformed.
pub fn read_tetgen(base: impl AsRef<Path>) -> Result<TetMesh> {
    let (node_path, ele_path) = (
        with_ext(base.as_ref(), "node"),
        with_ext(base.as_ref(), "ele"),
    );
    let node_bytes = std::fs::read(&node_path).map_err(|e| crate::Error::io(&node_path, &e))?;
    let ele_bytes = std::fs::read(&ele_path).map_err(|e| crate::Error::io(&ele_path, &e))?;
    let (vertices, first) = utf8(&node_bytes, Format::TetgenNode)
        .and_then(parse_node)
        .map_err(|e| e.with_path(&node_path))?;
    let tets = utf8(&ele_bytes, Format::TetgenEle)
        .and_then(|s| parse_ele(s, vertices.len(), first))
        .map_err(|e| e.with_path(&ele_path))?;
    Ok(TetMesh { vertices, tets })
}

/// Writes `mesh` as a TetGen `.node` file (to `node`) and `.ele` file (to
/// `ele`), numbered from 0, without attributes or markers. Floats are
/// written in their shortest round-trip form.
///
/// # Errors
/// [`crate::Error::NonFinite`] for a NaN or infinite position,
/// [`crate::Error::IndexOutOfRange`] for a tetrahedron index past the
/// vertex list, [`crate::Error::Io`] if writing fails.
pub fn write_tetgen<N: Write, E: Write>(node: N, ele: E, mesh: &TetMesh) -> Result<()> {
    check_positions(&mesh.vertices)?;
    check_indices(&mesh.tets, mesh.vertices.len(), "tetrahedron")?;
    write_node(node, mesh)?;
    write_ele(ele, mesh)?;
    Ok(())
}

fn write_node(node: impl Write, mesh: &TetMesh) -> std::io::Result<()> {
    let mut node = std::io::BufWriter::new(node);
    writeln!(node, "{} 3 0 0", mesh.vertices.len())?;
    for (i, p) in mesh.vertices.iter().enumerate() {
        writeln!(node, "{i} {:?} {:?} {:?}", p.x, p.y, p.z)?;
    }
    node.flush()
}

fn write_ele(ele: impl Write, mesh: &TetMesh) -> std::io::Result<()> {
    let mut ele = std::io::BufWriter::new(ele);
    writeln!(ele, "{} 4 0", mesh.tets.len())?;
    for (i, [a, b, c, d]) in mesh.tets.iter().enumerate() {
        writeln!(ele, "{i} {a} {b} {c} {d}")?;
    }
    ele.flush()
}

/// Writes `<base>.node` and `<base>.ele`; see [`write_tetgen`].
///
/// # Errors
/// As [`write_tetgen`], and [`crate::Error::Io`] if a file cannot be
/// created.
pub fn save_tetgen(base: impl AsRef<Path>, mesh: &TetMesh) -> Result<()> {
    let (node_path, ele_path) = (
        with_ext(base.as_ref(), "node"),
        with_ext(base.as_ref(), "ele"),
    );
    check_positions(&mesh.vertices)?;
    check_indices(&mesh.tets, mesh.vertices.len(), "tetrahedron")?;
    let node = std::fs::File::create(&node_path).map_err(|e| crate::Error::io(&node_path, &e))?;
    write_node(node, mesh).map_err(|e| crate::Error::io(&node_path, &e))?;
    let ele = std::fs::File::create(&ele_path).map_err(|e| crate::Error::io(&ele_path, &e))?;
    write_ele(ele, mesh).map_err(|e| crate::Error::io(&ele_path, &e))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paths_keep_dotted_stems() {
        assert_eq!(
            with_ext(Path::new("a/mesh.1"), "ele"),
            Path::new("a/mesh.1.ele")
        );
        assert_eq!(
            with_ext(Path::new("mesh.node"), "ele"),
            Path::new("mesh.ele")
        );
        assert_eq!(with_ext(Path::new("mesh"), "node"), Path::new("mesh.node"));
    }
}
