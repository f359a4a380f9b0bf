//! Gmsh `.msh` files, ASCII format versions 2 (2.0–2.2) and 4.1.

use super::parse::{Format, Lines, ParseError, ParseErrorKind, capacity, quote, utf8};
use super::{TetMesh, TriMesh, check_indices, check_positions};
use crate::error::Result;
use nalgebra::Vector3;
use std::collections::HashMap;
use std::io::Write;
use std::path::Path;

/// The contents of a `.msh` file: the vertices, and the tetrahedra and
/// triangles indexing them.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Msh {
    /// Vertex positions, in the order the nodes appear in the file.
    pub vertices: Vec<Vector3<f64>>,
    /// The Gmsh node tag of each vertex (`node_tags[i]` is vertex `i`'s).
    pub node_tags: Vec<u64>,
    /// Linear tetrahedra (type 4), in file order, with Gmsh's node order.
    pub tets: Vec<[usize; 4]>,
    /// Linear triangles (type 2), in file order.
    pub triangles: Vec<[usize; 3]>,
    /// The number of elements of other types that were skipped.
    pub skipped_elements: usize,
}

impl Msh {
    /// The tetrahedra as a [`TetMesh`] over all vertices.
    pub fn tet_mesh(&self) -> TetMesh {
        TetMesh {
            vertices: self.vertices.clone(),
            tets: self.tets.clone(),
        }
    }

    /// The triangles as a [`TriMesh`] over all vertices.
    pub fn tri_mesh(&self) -> TriMesh {
        TriMesh {
            vertices: self.vertices.clone(),
            triangles: self.triangles.clone(),
        }
    }
}

/// The `.msh` format version to write.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MshVersion {
    /// ASCII version 2.2 (read by every tool that reads `.msh`).
    V2,
    /// ASCII version 4.1 (Gmsh's default since Gmsh 4.1).
    V4,
}

/// Number of nodes of each element type Gmsh defines (as reported by
/// `gmsh.model.mesh.getElementProperties` in Gmsh 4.8), `None` for numbers
/// Gmsh does not define.
fn nodes_per_element(element_type: u64) -> Option<usize> {
    Some(match element_type {
        1 => 2,
        2 => 3,
        3 => 4,
        4 => 4,
        5 => 8,
        6 => 6,
        7 => 5,
        8 => 3,
        9 => 6,
        10 => 9,
        11 => 10,
        12 => 27,
        13 => 18,
        14 => 14,
        15 => 1,
        16 => 8,
        17 => 20,
        18 => 15,
        19 => 13,
        20 => 9,
        21 => 10,
        22 => 12,
        23 => 15,
        24 => 15,
        25 => 21,
        26 => 4,
        27 => 5,
        28 => 6,
        29 => 20,
        30 => 35,
        31 => 56,
        32 => 22,
        33 => 28,
        36 => 16,
        37 => 25,
        38 => 36,
        39 => 12,
        40 => 16,
        41 => 20,
        42 => 28,
        43 => 36,
        44 => 45,
        45 => 55,
        46 => 66,
        47 => 49,
        48 => 64,
        49 => 81,
        50 => 100,
        51 => 121,
        52 => 18,
        53 => 21,
        54 => 24,
        55 => 27,
        56 => 30,
        57 => 24,
        58 => 28,
        59 => 32,
        60 => 36,
        61 => 40,
        62 => 7,
        63 => 8,
        64 => 9,
        65 => 10,
        66 => 11,
        71 => 84,
        72 => 120,
        73 => 165,
        74 => 220,
        75 => 286,
        79 => 34,
        80 => 40,
        81 => 46,
        82 => 52,
        83 => 58,
        84..=89 => 1,
        92 => 64,
        93 => 125,
        94 => 216,
        95 => 343,
        96 => 512,
        97 => 729,
        98 => 1000,
        99 => 32,
        100 => 44,
        101 => 56,
        102 => 68,
        103 => 80,
        104 => 92,
        105 => 104,
        118 => 30,
        119 => 55,
        120 => 91,
        121 => 140,
        122 => 204,
        123 => 285,
        124 => 385,
        125 => 21,
        126 => 29,
        127 => 37,
        128 => 45,
        129 => 53,
        130 => 61,
        131 => 69,
        132 => 1,
        137 => 16,
        _ => return None,
    })
}

const TRIANGLE: u64 = 2;
const TETRAHEDRON: u64 = 4;

/// Parses the contents of a Gmsh `.msh` file (ASCII v2 or v4.1).
///
/// Reading keeps the linear tetrahedra (element type 4) and triangles
/// (type 2). Every other element type Gmsh defines (points, lines, quads,
/// hexahedra, prisms, pyramids, higher-order elements, ...) is validated —
/// its node tags must exist — and then skipped; it is counted in
/// [`Msh::skipped_elements`]. An element type number Gmsh does not define is
/// an error. Node tags may be any set of distinct non-negative integers
/// (non-contiguous tags are mapped to consecutive vertex indices in file
/// order). Sections other than `$MeshFormat`, `$Nodes` and `$Elements`
/// (`$PhysicalNames`, `$Entities`, `$NodeData`, `$Periodic`, ...) are
/// skipped, so physical groups are not read. Binary files and version 4.0
/// are rejected with [`ParseErrorKind::Unsupported`].
///
/// # Errors
/// A [`ParseError`] with the line number for any malformed input: empty or
/// truncated file, counts that disagree with the records, unparsable or
/// non-finite numbers, undefined or duplicate node tags, unknown element
/// types, binary files or unsupported versions.
///
/// # Example
/// ```
/// let src = "$MeshFormat\n2.2 0 8\n$EndMeshFormat\n\
///            $Nodes\n4\n1 0 0 0\n2 1 0 0\n3 0 1 0\n7 0 0 1\n$EndNodes\n\
///            $Elements\n1\n1 4 2 0 1 1 2 3 7\n$EndElements\n";
/// let msh = ergon::mesh::parse_msh(src).unwrap();
/// assert_eq!(msh.tets, vec![[0, 1, 2, 3]]);
/// ```
pub fn parse_msh(src: &str) -> Result<Msh, ParseError> {
    let mut lines = Lines::new(src, Format::Msh, None);
    let v4 = mesh_format(&mut lines)?;
    let mut msh = Msh::default();
    let mut tag_index: HashMap<u64, usize> = HashMap::new();
    let (mut have_nodes, mut have_elements) = (false, false);
    while let Some(line) = lines.next_line() {
        match line {
            "$Nodes" => {
                first_section(&lines, &mut have_nodes, "$Nodes")?;
                nodes_section(&mut lines, v4, src.len(), &mut msh, &mut tag_index)?;
            }
            "$Elements" => {
                first_section(&lines, &mut have_elements, "$Elements")?;
                elements_section(&mut lines, v4, &mut msh, &tag_index)?;
            }
            "$MeshFormat" => {
                return Err(lines.error(ParseErrorKind::DuplicateSection("$MeshFormat")));
            }
            other if other.starts_with('$') && !other.starts_with("$End") => {
                skip_section(&mut lines, other)?;
            }
            other => {
                return Err(lines.error(ParseErrorKind::UnexpectedToken {
                    expected: "a section header `$...`".into(),
                    found: quote(other),
                }));
            }
        }
    }
    if !have_nodes {
        return Err(lines.error(ParseErrorKind::MissingSection("$Nodes")));
    }
    if !have_elements {
        return Err(lines.error(ParseErrorKind::MissingSection("$Elements")));
    }
    Ok(msh)
}

/// The `$MeshFormat` section that opens the file: whether it is version 4.1
/// (`true`) or 2.x (`false`), ASCII.
fn mesh_format(lines: &mut Lines<'_>) -> Result<bool, ParseError> {
    let first = lines
        .next_line()
        .ok_or_else(|| ParseError::new(Format::Msh, 1, ParseErrorKind::Empty))?;
    if first != "$MeshFormat" {
        return Err(lines.error(ParseErrorKind::UnexpectedToken {
            expected: "$MeshFormat".into(),
            found: quote(first),
        }));
    }
    let header = lines.expect_line("version line")?;
    let [version, file_type, data_size] = lines.fields::<3>(header)?;
    let v4 = match version {
        "2" | "2.0" | "2.1" | "2.2" => false,
        "4.1" => true,
        _ => {
            return Err(lines.error(ParseErrorKind::Unsupported(format!(
                "msh version `{}` (only 2.x and 4.1)",
                quote(version)
            ))));
        }
    };
    match file_type {
        "0" => {}
        "1" => {
            return Err(lines.error(ParseErrorKind::Unsupported(
                "binary msh (only ASCII)".into(),
            )));
        }
        other => {
            return Err(lines.error(ParseErrorKind::InvalidValue {
                what: "file type",
                found: quote(other),
            }));
        }
    }
    lines.count(data_size)?;
    expect_end(lines, "$EndMeshFormat")?;
    Ok(v4)
}

/// Marks the section `name` as read; an error if it already was.
fn first_section(lines: &Lines<'_>, seen: &mut bool, name: &'static str) -> Result<(), ParseError> {
    if *seen {
        return Err(lines.error(ParseErrorKind::DuplicateSection(name)));
    }
    *seen = true;
    Ok(())
}

/// `$Nodes` … `$EndNodes`, after its header line.
fn nodes_section(
    lines: &mut Lines<'_>,
    v4: bool,
    src_len: usize,
    msh: &mut Msh,
    tag_index: &mut HashMap<u64, usize>,
) -> Result<(), ParseError> {
    if v4 {
        nodes_v4(lines, src_len, msh, tag_index)?;
    } else {
        nodes_v2(lines, src_len, msh, tag_index)?;
    }
    expect_end(lines, "$EndNodes")
}

/// `$Elements` … `$EndElements`, after its header line.
fn elements_section(
    lines: &mut Lines<'_>,
    v4: bool,
    msh: &mut Msh,
    tag_index: &HashMap<u64, usize>,
) -> Result<(), ParseError> {
    if v4 {
        elements_v4(lines, msh, tag_index)?;
    } else {
        elements_v2(lines, msh, tag_index)?;
    }
    expect_end(lines, "$EndElements")
}

/// Any other section (`$PhysicalNames`, `$Entities`, …): skipped to its end
/// marker.
fn skip_section(lines: &mut Lines<'_>, header: &str) -> Result<(), ParseError> {
    let end = format!("$End{}", &header[1..]);
    loop {
        match lines.next_line() {
            Some(l) if l == end => return Ok(()),
            Some(_) => {}
            None => return Err(lines.error(ParseErrorKind::UnexpectedEof { expected: end })),
        }
    }
}

/// Reads a Gmsh `.msh` file (ASCII v2 or v4.1); see [`parse_msh`].
///
/// # Errors
/// [`crate::Error::Io`] if the file cannot be read, [`crate::Error::Parse`]
/// (with the path) if it is malformed.
pub fn read_msh(path: impl AsRef<Path>) -> Result<Msh> {
    let path = path.as_ref();
    let bytes = std::fs::read(path).map_err(|e| crate::Error::io(path, &e))?;
    utf8(&bytes, Format::Msh)
        .and_then(parse_msh)
        .map_err(|e| e.with_path(path).into())
}

/// Expects the end marker `end` as the next line.
fn expect_end(lines: &mut Lines<'_>, end: &str) -> Result<(), ParseError> {
    let line = lines.expect_line(end)?;
    if line == end {
        Ok(())
    } else {
        Err(lines.error(ParseErrorKind::UnexpectedToken {
            expected: end.into(),
            found: quote(line),
        }))
    }
}

/// The next record line of a section holding `declared` records of kind
/// `what`, `found` of which were read: a section marker (`$...`) here means
/// the header count is too large.
fn record<'a>(
    lines: &mut Lines<'a>,
    what: &'static str,
    declared: usize,
    found: usize,
) -> Result<&'a str, ParseError> {
    let line = lines.expect_line(what)?;
    if line.starts_with('$') {
        return Err(lines.error(ParseErrorKind::CountMismatch {
            what,
            declared,
            found,
        }));
    }
    Ok(line)
}

/// Checks that the declared records are all there is: the next line must be
/// the section's end marker, otherwise the remaining records are counted
/// for the error (which points at the first extra record).
fn no_more_records(
    lines: &mut Lines<'_>,
    what: &'static str,
    declared: usize,
) -> Result<(), ParseError> {
    let Some(line) = lines.next_line() else {
        return Ok(()); // expect_end reports the truncation
    };
    if line.starts_with('$') {
        lines.unread(line);
        return Ok(());
    }
    let error_line = lines.line;
    let mut extra = 1;
    while let Some(l) = lines.next_line() {
        if l.starts_with('$') {
            break;
        }
        extra += 1;
    }
    Err(lines.error_at(
        error_line,
        ParseErrorKind::CountMismatch {
            what,
            declared,
            found: declared + extra,
        },
    ))
}

fn add_node(
    lines: &Lines<'_>,
    msh: &mut Msh,
    tag_index: &mut HashMap<u64, usize>,
    tag: u64,
) -> Result<(), ParseError> {
    let index = msh.node_tags.len();
    if tag_index.insert(tag, index).is_some() {
        return Err(lines.error(ParseErrorKind::DuplicateNodeTag { tag }));
    }
    msh.node_tags.push(tag);
    Ok(())
}

fn point(lines: &Lines<'_>, [x, y, z]: [&str; 3]) -> Result<Vector3<f64>, ParseError> {
    Ok(Vector3::new(lines.real(x)?, lines.real(y)?, lines.real(z)?))
}

fn nodes_v2(
    lines: &mut Lines<'_>,
    len: usize,
    msh: &mut Msh,
    tag_index: &mut HashMap<u64, usize>,
) -> Result<(), ParseError> {
    let header = lines.expect_line("number of nodes")?;
    let [n] = lines.fields::<1>(header)?;
    let n = lines.count(n)?;
    msh.vertices.reserve(capacity(n, len));
    msh.node_tags.reserve(capacity(n, len));
    tag_index.reserve(capacity(n, len));
    for i in 0..n {
        let line = record(lines, "nodes", n, i)?;
        let [tag, x, y, z] = lines.fields::<4>(line)?;
        let tag = lines.uint(tag)?;
        let p = point(lines, [x, y, z])?;
        add_node(lines, msh, tag_index, tag)?;
        msh.vertices.push(p);
    }
    no_more_records(lines, "nodes", n)
}

fn nodes_v4(
    lines: &mut Lines<'_>,
    len: usize,
    msh: &mut Msh,
    tag_index: &mut HashMap<u64, usize>,
) -> Result<(), ParseError> {
    let header = lines.expect_line("nodes header")?;
    let [blocks, n, _min, _max] = lines.fields::<4>(header)?;
    let (blocks, n) = (lines.count(blocks)?, lines.count(n)?);
    lines.uint(_min)?;
    lines.uint(_max)?;
    msh.vertices.reserve(capacity(n, len));
    msh.node_tags.reserve(capacity(n, len));
    tag_index.reserve(capacity(n, len));
    let mut read = 0usize;
    for b in 0..blocks {
        let line = record(lines, "node blocks", blocks, b)?;
        let [dim, _entity, parametric, in_block] = lines.fields::<4>(line)?;
        let dim = lines.uint(dim)?;
        if dim > 3 {
            return Err(lines.error(ParseErrorKind::InvalidValue {
                what: "entity dimension",
                found: quote(line.split_whitespace().next().unwrap_or("")),
            }));
        }
        lines.int(_entity)?;
        let parametric = match parametric {
            "0" => false,
            "1" => true,
            other => {
                return Err(lines.error(ParseErrorKind::InvalidValue {
                    what: "parametric flag",
                    found: quote(other),
                }));
            }
        };
        let in_block = lines.count(in_block)?;
        if in_block > n - read {
            return Err(lines.error(ParseErrorKind::CountMismatch {
                what: "nodes",
                declared: n,
                found: read.saturating_add(in_block),
            }));
        }
        for i in 0..in_block {
            let line = record(lines, "nodes", n, read + i)?;
            let [tag] = lines.fields::<1>(line)?;
            let tag = lines.uint(tag)?;
            add_node(lines, msh, tag_index, tag)?;
        }
        let extra = if parametric { dim as usize } else { 0 };
        for i in 0..in_block {
            let line = record(lines, "nodes", n, read + i)?;
            let found = line.split_whitespace().count();
            if found != 3 + extra {
                return Err(lines.error(ParseErrorKind::WrongFieldCount {
                    expected: 3 + extra,
                    found,
                }));
            }
            let mut f = line.split_whitespace();
            let mut next = || f.next().unwrap_or("");
            let p = point(lines, [next(), next(), next()])?;
            for _ in 0..extra {
                lines.real(next())?;
            }
            msh.vertices.push(p);
        }
        read += in_block;
    }
    if read != n {
        // The blocks hold fewer nodes than the header declares.
        let line = lines.expect_line("$EndNodes")?;
        lines.unread(line);
        return Err(lines.error(ParseErrorKind::CountMismatch {
            what: "nodes",
            declared: n,
            found: read,
        }));
    }
    Ok(())
}

/// Stores one element of type `element_type` with node tags `nodes`.
fn add_element<'a>(
    lines: &Lines<'_>,
    msh: &mut Msh,
    tag_index: &HashMap<u64, usize>,
    element_type: u64,
    nodes: impl Iterator<Item = &'a str>,
) -> Result<(), ParseError> {
    let mut index = [0usize; 4];
    for (k, token) in nodes.enumerate() {
        let tag = lines.uint(token)?;
        let i = *tag_index
            .get(&tag)
            .ok_or_else(|| lines.error(ParseErrorKind::UnknownNodeTag { tag }))?;
        if k < 4 {
            index[k] = i;
        }
    }
    match element_type {
        TETRAHEDRON => msh.tets.push(index),
        TRIANGLE => msh.triangles.push([index[0], index[1], index[2]]),
        _ => msh.skipped_elements += 1,
    }
    Ok(())
}

fn element_nodes(lines: &Lines<'_>, token: &str) -> Result<(u64, usize), ParseError> {
    let t = lines.uint(token)?;
    nodes_per_element(t)
        .map(|k| (t, k))
        .ok_or_else(|| lines.error(ParseErrorKind::UnknownElementType(t)))
}

fn elements_v2(
    lines: &mut Lines<'_>,
    msh: &mut Msh,
    tag_index: &HashMap<u64, usize>,
) -> Result<(), ParseError> {
    let header = lines.expect_line("number of elements")?;
    let [n] = lines.fields::<1>(header)?;
    let n = lines.count(n)?;
    let mut fields: Vec<&str> = Vec::new();
    for i in 0..n {
        let line = record(lines, "elements", n, i)?;
        fields.clear();
        fields.extend(line.split_whitespace());
        if fields.len() < 3 {
            return Err(lines.error(ParseErrorKind::WrongFieldCount {
                expected: 3,
                found: fields.len(),
            }));
        }
        lines.uint(fields[0])?;
        let (element_type, k) = element_nodes(lines, fields[1])?;
        let ntags = lines.count(fields[2])?;
        let expected = ntags.saturating_add(3).saturating_add(k);
        if fields.len() != expected {
            return Err(lines.error(ParseErrorKind::WrongFieldCount {
                expected,
                found: fields.len(),
            }));
        }
        for t in &fields[3..3 + ntags] {
            lines.int(t)?;
        }
        add_element(
            lines,
            msh,
            tag_index,
            element_type,
            fields[3 + ntags..].iter().copied(),
        )?;
    }
    no_more_records(lines, "elements", n)
}

fn elements_v4(
    lines: &mut Lines<'_>,
    msh: &mut Msh,
    tag_index: &HashMap<u64, usize>,
) -> Result<(), ParseError> {
    let header = lines.expect_line("elements header")?;
    let [blocks, n, _min, _max] = lines.fields::<4>(header)?;
    let (blocks, n) = (lines.count(blocks)?, lines.count(n)?);
    lines.uint(_min)?;
    lines.uint(_max)?;
    let mut read = 0usize;
    for b in 0..blocks {
        let line = record(lines, "element blocks", blocks, b)?;
        let [dim, entity, element_type, in_block] = lines.fields::<4>(line)?;
        lines.uint(dim)?;
        lines.int(entity)?;
        let (element_type, k) = element_nodes(lines, element_type)?;
        let in_block = lines.count(in_block)?;
        if in_block > n - read {
            return Err(lines.error(ParseErrorKind::CountMismatch {
                what: "elements",
                declared: n,
                found: read.saturating_add(in_block),
            }));
        }
        for i in 0..in_block {
            let line = record(lines, "elements", n, read + i)?;
            let found = line.split_whitespace().count();
            if found != 1 + k {
                return Err(lines.error(ParseErrorKind::WrongFieldCount {
                    expected: 1 + k,
                    found,
                }));
            }
            let mut f = line.split_whitespace();
            lines.uint(f.next().unwrap_or(""))?;
            add_element(lines, msh, tag_index, element_type, f)?;
        }
        read += in_block;
    }
    if read != n {
        let line = lines.expect_line("$EndElements")?;
        lines.unread(line);
        return Err(lines.error(ParseErrorKind::CountMismatch {
            what: "elements",
            declared: n,
            found: read,
        }));
    }
    Ok(())
}

/// Writes vertices, tetrahedra and triangles as an ASCII `.msh` file of
/// the given version. Node tags are `1..=n` (vertex `i` has tag `i + 1`);
/// element tags number tetrahedra first, then triangles. Tetrahedra are in
/// elementary entity (volume) 1 and physical group 1, triangles in entity
/// (surface) 1 and physical group 2; version 4.1 files list these entities
/// in an `$Entities` section and place every node on the highest-dimensional
/// one. Floats are
/// written in their shortest round-trip form, so reading the file back
/// gives the same bits.
///
/// # Errors
/// [`crate::Error::NonFinite`] for a NaN or infinite position,
/// [`crate::Error::IndexOutOfRange`] for an element index past the vertex
/// list, [`crate::Error::Io`] if writing fails.
pub fn write_msh<W: Write>(
    w: W,
    vertices: &[Vector3<f64>],
    tets: &[[usize; 4]],
    triangles: &[[usize; 3]],
    version: MshVersion,
) -> Result<()> {
    check_positions(vertices)?;
    check_indices(tets, vertices.len(), "tetrahedron")?;
    check_indices(triangles, vertices.len(), "triangle")?;
    let mut w = std::io::BufWriter::new(w);
    let io = |e: std::io::Error| crate::Error::from(e);
    match version {
        MshVersion::V2 => write_v2(&mut w, vertices, tets, triangles).map_err(io)?,
        MshVersion::V4 => write_v4(&mut w, vertices, tets, triangles).map_err(io)?,
    }
    w.flush().map_err(io)
}

/// Writes a `.msh` file at `path`; see [`write_msh`].
///
/// # Errors
/// As [`write_msh`], and [`crate::Error::Io`] if the file cannot be created.
pub fn save_msh(
    path: impl AsRef<Path>,
    vertices: &[Vector3<f64>],
    tets: &[[usize; 4]],
    triangles: &[[usize; 3]],
    version: MshVersion,
) -> Result<()> {
    let path = path.as_ref();
    let file = std::fs::File::create(path).map_err(|e| crate::Error::io(path, &e))?;
    write_msh(file, vertices, tets, triangles, version).map_err(|e| e.at_path(path))
}

fn write_v2(
    w: &mut impl Write,
    vertices: &[Vector3<f64>],
    tets: &[[usize; 4]],
    triangles: &[[usize; 3]],
) -> std::io::Result<()> {
    writeln!(w, "$MeshFormat\n2.2 0 8\n$EndMeshFormat")?;
    writeln!(w, "$Nodes\n{}", vertices.len())?;
    for (i, p) in vertices.iter().enumerate() {
        writeln!(w, "{} {:?} {:?} {:?}", i + 1, p.x, p.y, p.z)?;
    }
    writeln!(w, "$EndNodes")?;
    writeln!(w, "$Elements\n{}", tets.len() + triangles.len())?;
    // elm-number elm-type number-of-tags (physical, elementary) nodes...
    for (e, t) in tets.iter().enumerate() {
        let [a, b, c, d] = t.map(|i| i + 1);
        writeln!(w, "{} 4 2 1 1 {a} {b} {c} {d}", e + 1)?;
    }
    for (e, t) in triangles.iter().enumerate() {
        let [a, b, c] = t.map(|i| i + 1);
        writeln!(w, "{} 2 2 2 1 {a} {b} {c}", tets.len() + e + 1)?;
    }
    writeln!(w, "$EndElements")
}

fn write_v4(
    w: &mut impl Write,
    vertices: &[Vector3<f64>],
    tets: &[[usize; 4]],
    triangles: &[[usize; 3]],
) -> std::io::Result<()> {
    writeln!(w, "$MeshFormat\n4.1 0 8\n$EndMeshFormat")?;
    let n = vertices.len();
    let node_dim = if !tets.is_empty() { 3 } else { 2 };
    // Gmsh needs the entities the node and element blocks refer to.
    let surface = !triangles.is_empty() || (tets.is_empty() && n > 0);
    let volume = !tets.is_empty();
    let (lo, hi) = vertices.iter().fold(
        (
            Vector3::repeat(f64::INFINITY),
            Vector3::repeat(f64::NEG_INFINITY),
        ),
        |(lo, hi), p| (lo.inf(p), hi.sup(p)),
    );
    let bbox = format!(
        "{:?} {:?} {:?} {:?} {:?} {:?}",
        lo.x, lo.y, lo.z, hi.x, hi.y, hi.z
    );
    writeln!(
        w,
        "$Entities\n0 0 {} {}",
        usize::from(surface),
        usize::from(volume)
    )?;
    // tag, bounding box, physical tags (count, tags), bounding entities.
    if surface {
        writeln!(w, "1 {bbox} 1 2 0")?;
    }
    if volume {
        writeln!(w, "1 {bbox} 1 1 0")?;
    }
    writeln!(w, "$EndEntities")?;
    if n == 0 {
        writeln!(w, "$Nodes\n0 0 0 0\n$EndNodes")?;
    } else {
        writeln!(w, "$Nodes\n1 {n} 1 {n}\n{node_dim} 1 0 {n}")?;
        for i in 1..=n {
            writeln!(w, "{i}")?;
        }
        for p in vertices {
            writeln!(w, "{:?} {:?} {:?}", p.x, p.y, p.z)?;
        }
        writeln!(w, "$EndNodes")?;
    }
    let blocks = usize::from(!tets.is_empty()) + usize::from(!triangles.is_empty());
    let total = tets.len() + triangles.len();
    writeln!(w, "$Elements\n{blocks} {total} {} {total}", total.min(1))?;
    if !tets.is_empty() {
        writeln!(w, "3 1 4 {}", tets.len())?;
        for (e, t) in tets.iter().enumerate() {
            let [a, b, c, d] = t.map(|i| i + 1);
            writeln!(w, "{} {a} {b} {c} {d}", e + 1)?;
        }
    }
    if !triangles.is_empty() {
        writeln!(w, "2 1 2 {}", triangles.len())?;
        for (e, t) in triangles.iter().enumerate() {
            let [a, b, c] = t.map(|i| i + 1);
            writeln!(w, "{} {a} {b} {c}", tets.len() + e + 1)?;
        }
    }
    writeln!(w, "$EndElements")
}
