//! Mesh file I/O: round trips through every writer and reader, real files
//! written by Gmsh 4.8.4 and TetGen 1.5.0 (tests/data/mesh/), and malformed
//! files, each of which must give a typed error with the right line number.

use ergon::Error;
use ergon::mesh::{
    Field, Format, MshVersion, ParseError, ParseErrorKind, Surface, TetMesh, TriMesh, VtuSeries,
    parse_msh, parse_obj, parse_tetgen, read_msh, read_obj, read_tetgen, save_msh, save_obj,
    save_tetgen, tet_box, tri_grid, tri_rectangle, write_msh, write_obj, write_pvd, write_tetgen,
    write_vtu,
};
use nalgebra::{Matrix3, Vector2, Vector3};
use proptest::prelude::*;
use std::cell::{Cell, RefCell};
use std::panic::Location;
use std::path::{Path, PathBuf};

// ---------------------------------------------------------------- helpers

/// A tet box whose vertices are jittered so every coordinate uses all 53
/// mantissa bits, plus a few extreme (but finite) values.
fn jittered_box() -> TetMesh {
    let mut mesh = tet_box([3, 2, 2], Vector3::new(1.0, 0.3, 0.7));
    let mut state = 0x2545_f491_4f6c_dd1d_u64;
    let mut rand = || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        (state >> 11) as f64 / (1u64 << 53) as f64 - 0.5
    };
    for p in &mut mesh.vertices {
        for x in p.iter_mut() {
            *x += 1e-3 * rand();
        }
    }
    mesh.vertices[1].x = 5e-324; // smallest subnormal
    mesh.vertices[2].y = -1.7976931348623157e308;
    mesh.vertices[3].z = 1e-300;
    mesh.vertices[4].x = -0.0;
    mesh
}

/// Bitwise equality of positions (stronger than `==`: tells -0.0 from 0.0).
fn assert_same_bits(a: &[Vector3<f64>], b: &[Vector3<f64>]) {
    assert_eq!(a.len(), b.len());
    for (i, (p, q)) in a.iter().zip(b).enumerate() {
        for k in 0..3 {
            assert_eq!(p[k].to_bits(), q[k].to_bits(), "vertex {i} coordinate {k}");
        }
    }
}

fn signed_volume(v: &[Vector3<f64>], t: &[usize; 4]) -> f64 {
    let e = |a: usize| v[t[a]] - v[t[0]];
    Matrix3::from_columns(&[e(1), e(2), e(3)]).determinant() / 6.0
}

fn sorted_faces(faces: &[[usize; 3]]) -> Vec<[usize; 3]> {
    let mut out: Vec<[usize; 3]> = faces
        .iter()
        .map(|f| {
            let mut f = *f;
            f.sort_unstable();
            f
        })
        .collect();
    out.sort_unstable();
    out
}

fn data(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data/mesh")
        .join(name)
}

/// A fresh, empty scratch folder for one test.
fn scratch(test: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("ergon-mesh-io-{}-{test}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// The malformed-input cases of one test, checked one by one: every case
/// that does not give its expected error is collected, and `finish` reports
/// them all (each with its line in this file), so that one wrong case does
/// not hide the others.
struct Cases {
    test: &'static str,
    count: Cell<usize>,
    failures: RefCell<Vec<String>>,
}

impl Cases {
    fn new(test: &'static str) -> Self {
        Cases {
            test,
            count: Cell::new(0),
            failures: RefCell::new(Vec::new()),
        }
    }

    /// Expects the error `kind` at `line`.
    #[track_caller]
    fn expect(
        &self,
        result: Result<impl std::fmt::Debug, ParseError>,
        line: usize,
        kind: ParseErrorKind,
    ) {
        self.check(result, None, line, kind, Location::caller());
    }

    /// Expects the error `kind` at `line` of a file in `format`.
    #[track_caller]
    fn expect_in(
        &self,
        result: Result<impl std::fmt::Debug, ParseError>,
        format: Format,
        line: usize,
        kind: ParseErrorKind,
    ) {
        self.check(result, Some(format), line, kind, Location::caller());
    }

    fn check(
        &self,
        result: Result<impl std::fmt::Debug, ParseError>,
        format: Option<Format>,
        line: usize,
        kind: ParseErrorKind,
        at: &Location<'_>,
    ) {
        self.count.set(self.count.get() + 1);
        let want = format!("{format:?} line {line}: {kind:?}");
        let failure = match result {
            Ok(_) => Some("malformed input was accepted".to_string()),
            Err(e)
                if (e.line, &e.kind) != (line, &kind)
                    || format.as_ref().is_some_and(|f| *f != e.format) =>
            {
                Some(format!(
                    "got {:?} line {}: {:?} ({e})",
                    e.format, e.line, e.kind
                ))
            }
            Err(_) => None,
        };
        if let Some(f) = failure {
            self.failures.borrow_mut().push(format!(
                "{}:{}: expected {want}; {f}",
                at.file(),
                at.line()
            ));
        }
    }

    /// Panics with every failed case, if any.
    fn finish(self) {
        let failures = self.failures.into_inner();
        assert!(
            failures.is_empty(),
            "{}: {} of {} cases failed:\n{}",
            self.test,
            failures.len(),
            self.count.get(),
            failures.join("\n")
        );
    }
}

/// The whitespace-separated values of the `<DataArray Name="name">` of a
/// `.vtu` written by `write_vtu` (a minimal reader for our own output).
fn vtu_array<'a>(xml: &'a str, name: &str) -> Vec<&'a str> {
    let start = xml
        .find(&format!("Name=\"{name}\""))
        .unwrap_or_else(|| panic!("no array {name}"));
    let body = &xml[start..];
    let body = &body[body.find('>').unwrap() + 1..];
    body[..body.find("</DataArray>").unwrap()]
        .split_whitespace()
        .collect()
}

fn floats(tokens: &[&str]) -> Vec<f64> {
    tokens.iter().map(|t| t.parse().unwrap()).collect()
}

// ------------------------------------------------------------ round trips

#[test]
fn msh_v2_and_v4_round_trip_bit_exactly() {
    let mesh = jittered_box();
    let boundary = mesh.boundary();
    for version in [MshVersion::V2, MshVersion::V4] {
        let mut buf = Vec::new();
        write_msh(&mut buf, &mesh.vertices, &mesh.tets, &boundary, version).unwrap();
        let msh = parse_msh(std::str::from_utf8(&buf).unwrap()).unwrap();
        assert_same_bits(&msh.vertices, &mesh.vertices);
        assert_eq!(msh.tets, mesh.tets, "{version:?}");
        assert_eq!(msh.triangles, boundary, "{version:?}");
        assert_eq!(msh.skipped_elements, 0);
        assert_eq!(
            msh.node_tags,
            (1..=mesh.vertices.len() as u64).collect::<Vec<_>>()
        );
        assert_eq!(msh.tet_mesh(), mesh);
    }
}

#[test]
fn msh_round_trips_surfaces_and_empty_meshes() {
    let cloth = tri_grid([4, 3], Vector2::new(2.0, 1.5));
    for version in [MshVersion::V2, MshVersion::V4] {
        let mut buf = Vec::new();
        write_msh(&mut buf, &cloth.vertices, &[], &cloth.triangles, version).unwrap();
        let msh = parse_msh(std::str::from_utf8(&buf).unwrap()).unwrap();
        assert_eq!(msh.tri_mesh(), cloth);
        assert!(msh.tets.is_empty());

        let mut buf = Vec::new();
        write_msh(&mut buf, &[], &[], &[], version).unwrap();
        let msh = parse_msh(std::str::from_utf8(&buf).unwrap()).unwrap();
        assert!(msh.vertices.is_empty() && msh.tets.is_empty() && msh.triangles.is_empty());
    }
}

#[test]
fn tetgen_round_trips_bit_exactly() {
    let mesh = jittered_box();
    let (mut node, mut ele) = (Vec::new(), Vec::new());
    write_tetgen(&mut node, &mut ele, &mesh).unwrap();
    let back = parse_tetgen(
        std::str::from_utf8(&node).unwrap(),
        std::str::from_utf8(&ele).unwrap(),
    )
    .unwrap();
    assert_same_bits(&back.vertices, &mesh.vertices);
    assert_eq!(back.tets, mesh.tets);
}

#[test]
fn obj_round_trips_cloth_and_tet_boundary() {
    let cloth = tri_grid([5, 2], Vector2::new(1.0, 0.4));
    let mut buf = Vec::new();
    write_obj(&mut buf, &cloth.vertices, &cloth.triangles).unwrap();
    assert_eq!(
        parse_obj(std::str::from_utf8(&buf).unwrap()).unwrap(),
        cloth
    );

    // A tet mesh's boundary, at deformed positions: only the surface
    // vertices are written, and the triangles are the boundary faces.
    let mesh = jittered_box();
    let surface = Surface::boundary(&mesh);
    let deformed: Vec<Vector3<f64>> = mesh
        .vertices
        .iter()
        .map(|p| Vector3::new(p.x, p.y + 0.25 * p.x * p.x, p.z))
        .collect();
    let mut buf = Vec::new();
    surface.write_obj(&mut buf, &deformed).unwrap();
    let back = parse_obj(std::str::from_utf8(&buf).unwrap()).unwrap();
    assert_eq!(back, surface.tri_mesh(&deformed).unwrap());
    // Interior vertices are dropped: a 3×2×2 box has 2 interior vertices.
    assert_eq!(back.vertices.len(), mesh.vertices.len() - 2);
    let global: Vec<[usize; 3]> = back
        .triangles
        .iter()
        .map(|t| t.map(|i| surface.vertices[i]))
        .collect();
    assert_eq!(global, mesh.boundary());
    for (local, &i) in surface.vertices.iter().enumerate() {
        assert_eq!(back.vertices[local], deformed[i]);
    }
}

#[test]
fn vtu_holds_points_cells_and_named_fields() {
    let mesh = jittered_box();
    let velocity: Vec<Vector3<f64>> = mesh.vertices.iter().map(|p| p * -0.5).collect();
    let psi: Vec<f64> = (0..mesh.tets.len()).map(|e| (e as f64).sqrt()).collect();
    let von_mises: Vec<f64> = (0..mesh.tets.len()).map(|e| 1.0 / (e + 1) as f64).collect();
    let flat: Vec<f64> = (0..2 * mesh.vertices.len())
        .map(|k| k as f64 * 0.1)
        .collect();
    let mut buf = Vec::new();
    write_vtu(
        &mut buf,
        &mesh.vertices,
        &mesh.tets,
        &[
            Field::vectors("velocity", &velocity),
            Field::components("uv <&>", 2, &flat),
        ],
        &[
            Field::scalars("energy density", &psi),
            Field::scalars("von Mises", &von_mises),
        ],
    )
    .unwrap();
    let xml = std::str::from_utf8(&buf).unwrap();
    assert!(xml.contains(&format!(
        "NumberOfPoints=\"{}\" NumberOfCells=\"{}\"",
        mesh.vertices.len(),
        mesh.tets.len()
    )));
    let points = floats(&vtu_array(xml, "Points"));
    let expected: Vec<f64> = mesh.vertices.iter().flat_map(|p| [p.x, p.y, p.z]).collect();
    assert_eq!(
        points.iter().map(|x| x.to_bits()).collect::<Vec<_>>(),
        expected.iter().map(|x| x.to_bits()).collect::<Vec<_>>()
    );
    let connectivity: Vec<usize> = vtu_array(xml, "connectivity")
        .iter()
        .map(|t| t.parse().unwrap())
        .collect();
    assert_eq!(
        connectivity,
        mesh.tets.iter().flatten().copied().collect::<Vec<_>>()
    );
    let offsets: Vec<usize> = vtu_array(xml, "offsets")
        .iter()
        .map(|t| t.parse().unwrap())
        .collect();
    assert_eq!(
        offsets,
        (1..=mesh.tets.len()).map(|e| 4 * e).collect::<Vec<_>>()
    );
    assert!(vtu_array(xml, "types").iter().all(|&t| t == "10"));
    assert_eq!(vtu_array(xml, "types").len(), mesh.tets.len());
    let v = floats(&vtu_array(xml, "velocity"));
    assert_eq!(
        v,
        velocity
            .iter()
            .flat_map(|p| [p.x, p.y, p.z])
            .collect::<Vec<_>>()
    );
    assert_eq!(floats(&vtu_array(xml, "energy density")), psi);
    assert_eq!(floats(&vtu_array(xml, "von Mises")), von_mises);
    assert_eq!(floats(&vtu_array(xml, "uv &lt;&amp;&gt;")), flat);
    assert!(xml.contains("Name=\"velocity\" NumberOfComponents=\"3\""));
    assert!(xml.contains("Name=\"uv &lt;&amp;&gt;\" NumberOfComponents=\"2\""));
    // Point data comes before cell data, both before the geometry.
    let order = ["<PointData>", "<CellData>", "<Points>", "<Cells>"].map(|t| xml.find(t).unwrap());
    assert!(order.windows(2).all(|w| w[0] < w[1]));
}

#[test]
fn vtu_writes_2d_triangles_in_the_plane() {
    let m = tri_rectangle([2, 1], Vector2::new(2.0, 1.0));
    let mut buf = Vec::new();
    write_vtu(&mut buf, &m.vertices, &m.triangles, &[], &[]).unwrap();
    let xml = std::str::from_utf8(&buf).unwrap();
    let points = floats(&vtu_array(xml, "Points"));
    let expected: Vec<f64> = m.vertices.iter().flat_map(|p| [p.x, p.y, 0.0]).collect();
    assert_eq!(points, expected);
    assert!(vtu_array(xml, "types").iter().all(|&t| t == "5"));
    assert!(!xml.contains("<PointData>") && !xml.contains("<CellData>"));
}

#[test]
fn writers_reject_bad_input() {
    let mesh = tet_box([1, 1, 1], Vector3::new(1.0, 1.0, 1.0));
    let mut bad = mesh.clone();
    bad.vertices[3].y = f64::NAN;
    let sink = std::io::sink;
    assert!(matches!(
        write_msh(sink(), &bad.vertices, &bad.tets, &[], MshVersion::V2),
        Err(Error::NonFinite(_))
    ));
    assert!(matches!(
        write_tetgen(sink(), sink(), &bad),
        Err(Error::NonFinite(_))
    ));
    assert!(matches!(
        write_vtu(sink(), &bad.vertices, &bad.tets, &[], &[]),
        Err(Error::NonFinite(_))
    ));
    let mut out_of_range = mesh.clone();
    out_of_range.tets[2][1] = 8;
    assert!(matches!(
        write_msh(
            sink(),
            &out_of_range.vertices,
            &out_of_range.tets,
            &[],
            MshVersion::V4
        ),
        Err(Error::IndexOutOfRange {
            index: 8,
            len: 8,
            ..
        })
    ));
    assert!(matches!(
        write_tetgen(sink(), sink(), &out_of_range),
        Err(Error::IndexOutOfRange { index: 8, .. })
    ));
    assert!(matches!(
        write_vtu(sink(), &out_of_range.vertices, &out_of_range.tets, &[], &[]),
        Err(Error::IndexOutOfRange { index: 8, .. })
    ));
    assert!(matches!(
        write_obj(sink(), &mesh.vertices, &[[0, 1, 9]]),
        Err(Error::IndexOutOfRange { index: 9, .. })
    ));
    // Fields: wrong length, NaN value, duplicate and empty names.
    let short = vec![0.0; mesh.tets.len() - 1];
    assert!(matches!(
        write_vtu(
            sink(),
            &mesh.vertices,
            &mesh.tets,
            &[],
            &[Field::scalars("psi", &short)]
        ),
        Err(Error::SizeMismatch {
            expected: 6,
            got: 5,
            ..
        })
    ));
    let mut nan = vec![Vector3::zeros(); mesh.vertices.len()];
    nan[5].z = f64::INFINITY;
    assert!(matches!(
        write_vtu(sink(), &mesh.vertices, &mesh.tets, &[Field::vectors("v", &nan)], &[]),
        Err(Error::NonFinite(m)) if m.contains("tuple 5")
    ));
    let ok = vec![0.0; mesh.tets.len()];
    let twice = [Field::scalars("psi", &ok), Field::scalars("psi", &ok)];
    assert!(matches!(
        write_vtu(sink(), &mesh.vertices, &mesh.tets, &[], &twice),
        Err(Error::InvalidInput(_))
    ));
    assert!(matches!(
        write_vtu(
            sink(),
            &mesh.vertices,
            &mesh.tets,
            &[],
            &[Field::scalars("", &ok)]
        ),
        Err(Error::InvalidInput(_))
    ));
    let surface = Surface::boundary(&mesh);
    assert!(matches!(
        surface.write_obj(sink(), &mesh.vertices[..7]),
        Err(Error::IndexOutOfRange {
            index: 7,
            len: 7,
            ..
        })
    ));
    assert!(matches!(
        surface.write_obj(sink(), &bad.vertices),
        Err(Error::NonFinite(_))
    ));
    assert!(matches!(
        write_pvd(sink(), &[(0.0, "a.vtu"), (f64::NAN, "b.vtu")]),
        Err(Error::NonFinite(_))
    ));
}

#[test]
fn pvd_lists_frames_and_series_writes_them() {
    let mut buf = Vec::new();
    write_pvd(
        &mut buf,
        &[(0.0, "beam_0.vtu"), (0.1, "beam_1.vtu"), (1e-3, "a&b.vtu")],
    )
    .unwrap();
    let xml = std::str::from_utf8(&buf).unwrap();
    assert!(xml.contains("type=\"Collection\""));
    let a = xml
        .find("timestep=\"0.0\" group=\"\" part=\"0\" file=\"beam_0.vtu\"")
        .unwrap();
    let b = xml
        .find("timestep=\"0.1\" group=\"\" part=\"0\" file=\"beam_1.vtu\"")
        .unwrap();
    let c = xml
        .find("timestep=\"0.001\" group=\"\" part=\"0\" file=\"a&amp;b.vtu\"")
        .unwrap();
    assert!(a < b && b < c);

    let dir = scratch("series");
    let mesh = tet_box([2, 1, 1], Vector3::new(2.0, 1.0, 1.0));
    let mut series = VtuSeries::new(dir.join("out"), "beam").unwrap();
    for step in 0..3 {
        let x: Vec<Vector3<f64>> = mesh
            .vertices
            .iter()
            .map(|p| p + Vector3::new(0.0, 0.0, -0.1 * step as f64))
            .collect();
        let path = series
            .write_frame(0.5 * step as f64, &x, &mesh.tets, &[], &[])
            .unwrap();
        assert!(path.ends_with(format!("beam_{step:06}.vtu")));
        let xml = std::fs::read_to_string(&path).unwrap();
        let z: Vec<f64> = floats(&vtu_array(&xml, "Points"))
            .into_iter()
            .skip(2)
            .step_by(3)
            .collect();
        assert_eq!(z, x.iter().map(|p| p.z).collect::<Vec<_>>());
    }
    let pvd = std::fs::read_to_string(series.pvd_path()).unwrap();
    assert_eq!(pvd.matches("<DataSet").count(), 3);
    assert!(pvd.contains("timestep=\"1.0\" group=\"\" part=\"0\" file=\"beam_000002.vtu\""));
    assert_eq!(series.frames().len(), 3);
    assert!(matches!(
        VtuSeries::new(&dir, "a/b"),
        Err(Error::InvalidInput(_))
    ));
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn path_functions_round_trip_and_report_the_file() {
    let dir = scratch("paths");
    let mesh = jittered_box();
    let boundary = mesh.boundary();
    save_msh(
        dir.join("m.msh"),
        &mesh.vertices,
        &mesh.tets,
        &boundary,
        MshVersion::V4,
    )
    .unwrap();
    assert_eq!(read_msh(dir.join("m.msh")).unwrap().tet_mesh(), mesh);
    save_tetgen(dir.join("m.1"), &mesh).unwrap();
    assert_eq!(read_tetgen(dir.join("m.1")).unwrap(), mesh);
    assert_eq!(read_tetgen(dir.join("m.1.ele")).unwrap(), mesh);
    let cloth = tri_grid([2, 2], Vector2::new(1.0, 1.0));
    save_obj(dir.join("c.obj"), &cloth.vertices, &cloth.triangles).unwrap();
    assert_eq!(read_obj(dir.join("c.obj")).unwrap(), cloth);

    // Missing file: an I/O error naming the path.
    match read_msh(dir.join("missing.msh")) {
        Err(Error::Io { path, kind, .. }) => {
            assert_eq!(kind, std::io::ErrorKind::NotFound);
            assert_eq!(path.unwrap(), dir.join("missing.msh"));
        }
        other => panic!("{other:?}"),
    }
    // Malformed file: the parse error carries the path (and the format of
    // the TetGen file that is wrong).
    std::fs::write(dir.join("bad.obj"), "v 0 0 0\nv 1 0 0\nf 1 2 3\n").unwrap();
    match read_obj(dir.join("bad.obj")) {
        Err(Error::Parse(e)) => {
            assert_eq!((e.format, e.line), (Format::Obj, 3));
            assert_eq!(e.path.as_deref(), Some(dir.join("bad.obj").as_path()));
            assert!(e.to_string().contains("bad.obj"), "{e}");
        }
        other => panic!("{other:?}"),
    }
    std::fs::write(dir.join("m.1.ele"), "1 4 0\n0 0 1 2 99\n").unwrap();
    match read_tetgen(dir.join("m.1")) {
        Err(Error::Parse(e)) => {
            assert_eq!((e.format, e.line), (Format::TetgenEle, 2));
            assert_eq!(
                e.kind,
                ParseErrorKind::IndexOutOfRange {
                    index: 99,
                    count: mesh.vertices.len()
                }
            );
        }
        other => panic!("{other:?}"),
    }
    // Invalid UTF-8: the line of the first bad byte.
    std::fs::write(dir.join("bin.msh"), b"$MeshFormat\n2.2 0 8\n\xff\xfe\n").unwrap();
    match read_msh(dir.join("bin.msh")) {
        Err(Error::Parse(e)) => assert_eq!((e.line, e.kind), (3, ParseErrorKind::InvalidUtf8)),
        other => panic!("{other:?}"),
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

// --------------------------------------------- files written by real tools

/// The box [0, 1] × [0, 0.5] × [0, 0.25] of tests/data/mesh/box.geo, meshed
/// by Gmsh 4.8.4; Gmsh's own API reports 76 nodes, 172 tetrahedra, 148
/// triangles, 2 lines and 1 point for each of the three files.
#[test]
fn reads_gmsh_files() {
    for file in ["box_v2.msh", "box_v41.msh", "box_v41_parametric.msh"] {
        let msh = read_msh(data(file)).unwrap();
        assert_eq!(msh.vertices.len(), 76, "{file}");
        assert_eq!(msh.tets.len(), 172, "{file}");
        assert_eq!(msh.triangles.len(), 148, "{file}");
        assert_eq!(msh.skipped_elements, 3, "{file}");
        // Gmsh's tetrahedra are positively oriented and fill the box.
        let volume: f64 = msh
            .tets
            .iter()
            .map(|t| {
                let v = signed_volume(&msh.vertices, t);
                assert!(v > 0.0, "{file}: inverted tet {t:?}");
                v
            })
            .sum();
        assert!((volume - 0.125).abs() < 1e-12, "{file}: volume {volume}");
        // All six faces are in physical groups, so the triangles are
        // exactly the boundary of the tetrahedra.
        assert_eq!(
            sorted_faces(&msh.triangles),
            sorted_faces(&msh.tet_mesh().boundary())
        );
    }
    let v2 = read_msh(data("box_v2.msh")).unwrap();
    let v4 = read_msh(data("box_v41.msh")).unwrap();
    assert_eq!(v2.tet_mesh(), v4.tet_mesh());
}

/// The unit cube of tests/data/mesh/cube.poly meshed by TetGen 1.5.0
/// (`tetgen -pqa0.05A cube.poly`): 1-based numbering, a boundary marker
/// per point, a region attribute per tetrahedron, and a trailing comment.
#[test]
fn reads_tetgen_files() {
    let mesh = read_tetgen(data("cube.1")).unwrap();
    assert_eq!(mesh.vertices.len(), 50);
    assert_eq!(mesh.tets.len(), 68);
    assert_eq!(mesh.vertices[0], Vector3::zeros()); // point 1 of cube.poly
    assert_eq!(mesh.vertices[6], Vector3::new(1.0, 1.0, 1.0)); // point 7
    let volumes: Vec<f64> = mesh
        .tets
        .iter()
        .map(|t| signed_volume(&mesh.vertices, t))
        .collect();
    // TetGen 1.5's tetrahedra are positively oriented (like Gmsh's) and
    // fill the cube.
    assert!(volumes.iter().all(|&v| v > 0.0));
    assert!((volumes.iter().sum::<f64>() - 1.0).abs() < 1e-12);
}

// --------------------------------------------------------- parse details

const MSH_V2: &str = "\
$MeshFormat
2.2 0 8
$EndMeshFormat
$Nodes
4
1 0 0 0
2 1 0 0
3 0 1 0
10 0 0 1
$EndNodes
$Elements
2
1 4 2 0 1 1 2 3 10
2 2 2 0 1 1 2 3
$EndElements
";

const MSH_V4: &str = "\
$MeshFormat
4.1 0 8
$EndMeshFormat
$Nodes
2 5 1 12
0 1 0 1
12
0 0 0
3 1 0 4
1
2
3
4
1 0 0
0 1 0
0 0 1
1 1 1
$EndNodes
$Elements
2 3 1 3
3 1 4 2
1 12 1 2 3
2 1 2 3 4
0 1 15 1
3 12
$EndElements
";

/// `src` with line `n` (1-based) replaced by `with` (`None`: removed).
fn edit(src: &str, n: usize, with: Option<&str>) -> String {
    let mut out = String::new();
    for (i, l) in src.lines().enumerate() {
        if i + 1 == n {
            if let Some(w) = with {
                out.push_str(w);
                out.push('\n');
            }
        } else {
            out.push_str(l);
            out.push('\n');
        }
    }
    out
}

/// The first `n` lines of `src`.
fn head(src: &str, n: usize) -> String {
    src.lines().take(n).map(|l| format!("{l}\n")).collect()
}

#[test]
fn msh_maps_tags_and_skips_other_elements() {
    let m = parse_msh(MSH_V2).unwrap();
    assert_eq!(m.node_tags, vec![1, 2, 3, 10]);
    assert_eq!(m.tets, vec![[0, 1, 2, 3]]);
    assert_eq!(m.triangles, vec![[0, 1, 2]]);
    let m = parse_msh(MSH_V4).unwrap();
    assert_eq!(m.node_tags, vec![12, 1, 2, 3, 4]);
    assert_eq!(m.vertices[0], Vector3::zeros());
    assert_eq!(m.vertices[4], Vector3::new(1.0, 1.0, 1.0));
    assert_eq!(m.tets, vec![[0, 1, 2, 3], [1, 2, 3, 4]]);
    assert_eq!(m.skipped_elements, 1);
    // Unknown sections, blank lines and CRLF line ends are fine.
    let extra = MSH_V2.replace(
        "$Nodes",
        "$Comments\nanything $Nodes\n$EndComments\n\n$Nodes",
    );
    assert_eq!(
        parse_msh(&extra.replace('\n', "\r\n")).unwrap(),
        parse_msh(MSH_V2).unwrap()
    );
}

#[test]
fn malformed_msh_v2() {
    let cases = Cases::new("malformed_msh_v2");
    use ParseErrorKind::*;
    cases.expect(parse_msh(""), 1, Empty);
    cases.expect(parse_msh("\n  \n"), 1, Empty);
    // Truncated: between records, inside a record, before an end marker.
    cases.expect(
        parse_msh(&head(MSH_V2, 8)),
        9,
        UnexpectedEof {
            expected: "nodes".into(),
        },
    );
    cases.expect(
        parse_msh(&format!("{}3 0 1", head(MSH_V2, 7))),
        8,
        WrongFieldCount {
            expected: 4,
            found: 3,
        },
    );
    cases.expect(
        parse_msh(&head(MSH_V2, 14)),
        15,
        UnexpectedEof {
            expected: "$EndElements".into(),
        },
    );
    cases.expect(
        parse_msh(&head(MSH_V2, 2)),
        3,
        UnexpectedEof {
            expected: "$EndMeshFormat".into(),
        },
    );
    // Wrong counts, both ways.
    cases.expect(
        parse_msh(&edit(MSH_V2, 5, Some("5"))),
        10,
        CountMismatch {
            what: "nodes",
            declared: 5,
            found: 4,
        },
    );
    cases.expect(
        parse_msh(&edit(MSH_V2, 5, Some("2"))),
        8,
        CountMismatch {
            what: "nodes",
            declared: 2,
            found: 4,
        },
    );
    cases.expect(
        parse_msh(&edit(MSH_V2, 12, Some("3"))),
        15,
        CountMismatch {
            what: "elements",
            declared: 3,
            found: 2,
        },
    );
    // Out-of-range (undefined) node tag, duplicate tag.
    cases.expect(
        parse_msh(&edit(MSH_V2, 13, Some("1 4 2 0 1 1 2 3 11"))),
        13,
        UnknownNodeTag { tag: 11 },
    );
    cases.expect(
        parse_msh(&edit(MSH_V2, 8, Some("2 0 1 0"))),
        8,
        DuplicateNodeTag { tag: 2 },
    );
    // NaN / infinite coordinates.
    cases.expect(
        parse_msh(&edit(MSH_V2, 7, Some("2 NaN 0 0"))),
        7,
        NonFinite {
            found: "NaN".into(),
        },
    );
    cases.expect(
        parse_msh(&edit(MSH_V2, 7, Some("2 1 1e999 0"))),
        7,
        NonFinite {
            found: "1e999".into(),
        },
    );
    // Unknown element type; known but wrong node count.
    cases.expect(
        parse_msh(&edit(MSH_V2, 14, Some("2 200 2 0 1 1 2 3"))),
        14,
        UnknownElementType(200),
    );
    cases.expect(
        parse_msh(&edit(MSH_V2, 13, Some("1 4 2 0 1 1 2 3"))),
        13,
        WrongFieldCount {
            expected: 9,
            found: 8,
        },
    );
    cases.expect(
        parse_msh(&edit(MSH_V2, 13, Some("1 4 99999999999 1 2 3 10"))),
        13,
        WrongFieldCount {
            expected: 100000000006,
            found: 7,
        },
    );
    // Garbage tokens.
    cases.expect(
        parse_msh(&edit(MSH_V2, 7, Some("2 1 0 x0"))),
        7,
        InvalidNumber {
            expected: "real number",
            found: "x0".into(),
        },
    );
    cases.expect(
        parse_msh(&edit(MSH_V2, 13, Some("1 4 2 0 1 1 2 -3 10"))),
        13,
        InvalidNumber {
            expected: "non-negative integer",
            found: "-3".into(),
        },
    );
    cases.expect(
        parse_msh(&edit(MSH_V2, 11, Some("garbage"))),
        11,
        UnexpectedToken {
            expected: "a section header `$...`".into(),
            found: "garbage".into(),
        },
    );
    cases.expect(
        parse_msh(&edit(MSH_V2, 1, Some("$MeshFormatX"))),
        1,
        UnexpectedToken {
            expected: "$MeshFormat".into(),
            found: "$MeshFormatX".into(),
        },
    );
    // Unsupported variants and missing or repeated sections.
    assert!(matches!(
        parse_msh(&edit(MSH_V2, 2, Some("2.2 1 8"))),
        Err(ParseError {
            line: 2,
            kind: Unsupported(_),
            ..
        })
    ));
    assert!(matches!(
        parse_msh(&edit(MSH_V2, 2, Some("4 0 8"))),
        Err(ParseError {
            line: 2,
            kind: Unsupported(_),
            ..
        })
    ));
    cases.expect(
        parse_msh(&head(MSH_V2, 10)),
        11,
        MissingSection("$Elements"),
    );
    cases.expect(
        parse_msh(&format!("{MSH_V2}$Nodes\n0\n$EndNodes\n")),
        16,
        DuplicateSection("$Nodes"),
    );
    cases.expect(
        parse_msh(&format!("{MSH_V2}$Unterminated\n1 2 3\n")),
        18,
        UnexpectedEof {
            expected: "$EndUnterminated".into(),
        },
    );
    // The error formats with format and line.
    let e = parse_msh(&edit(MSH_V2, 7, Some("2 NaN 0 0"))).unwrap_err();
    assert_eq!(e.format, Format::Msh);
    assert_eq!(e.to_string(), "Gmsh .msh line 7: non-finite value `NaN`");
    let err: Error = e.into();
    assert!(matches!(err, Error::Parse(ParseError { line: 7, .. })));
    cases.finish();
}

#[test]
fn malformed_msh_v4() {
    let cases = Cases::new("malformed_msh_v4");
    use ParseErrorKind::*;
    cases.expect(
        parse_msh(&head(MSH_V4, 16)),
        17,
        UnexpectedEof {
            expected: "nodes".into(),
        },
    );
    cases.expect(
        parse_msh(&head(MSH_V4, 23)),
        24,
        UnexpectedEof {
            expected: "element blocks".into(),
        },
    );
    // Wrong counts: header vs blocks, blocks vs records.
    cases.expect(
        parse_msh(&edit(MSH_V4, 5, Some("2 6 1 12"))),
        18,
        CountMismatch {
            what: "nodes",
            declared: 6,
            found: 5,
        },
    );
    cases.expect(
        parse_msh(&edit(MSH_V4, 5, Some("3 5 1 12"))),
        18,
        CountMismatch {
            what: "node blocks",
            declared: 3,
            found: 2,
        },
    );
    cases.expect(
        parse_msh(&edit(MSH_V4, 9, Some("3 1 0 5"))),
        9,
        CountMismatch {
            what: "nodes",
            declared: 5,
            found: 6,
        },
    );
    cases.expect(
        parse_msh(&edit(MSH_V4, 20, Some("2 4 1 3"))),
        26,
        CountMismatch {
            what: "elements",
            declared: 4,
            found: 3,
        },
    );
    cases.expect(
        parse_msh(&edit(MSH_V4, 5, Some("1 5 1 12"))),
        9,
        CountMismatch {
            what: "nodes",
            declared: 5,
            found: 1,
        },
    );
    cases.expect(
        parse_msh(&edit(MSH_V4, 5, Some("1 1 1 12"))),
        9,
        UnexpectedToken {
            expected: "$EndNodes".into(),
            found: "3 1 0 4".into(),
        },
    );
    // Undefined node tag, NaN, unknown element type, garbage.
    cases.expect(
        parse_msh(&edit(MSH_V4, 23, Some("2 1 2 3 7"))),
        23,
        UnknownNodeTag { tag: 7 },
    );
    cases.expect(
        parse_msh(&edit(MSH_V4, 15, Some("0 nan 0"))),
        15,
        NonFinite {
            found: "nan".into(),
        },
    );
    cases.expect(
        parse_msh(&edit(MSH_V4, 24, Some("0 1 200 1"))),
        24,
        UnknownElementType(200),
    );
    cases.expect(
        parse_msh(&edit(MSH_V4, 21, Some("3 1 4 two"))),
        21,
        InvalidNumber {
            expected: "non-negative integer",
            found: "two".into(),
        },
    );
    cases.expect(
        parse_msh(&edit(MSH_V4, 14, Some("1 0 0 0"))),
        14,
        WrongFieldCount {
            expected: 3,
            found: 4,
        },
    );
    cases.expect(
        parse_msh(&edit(MSH_V4, 9, Some("3 1 2 4"))),
        9,
        InvalidValue {
            what: "parametric flag",
            found: "2".into(),
        },
    );
    // Parametric nodes carry dim extra coordinates.
    let parametric = edit(&edit(MSH_V4, 9, Some("1 1 1 4")), 14, Some("1 0 0 0.5"));
    let parametric = edit(&parametric, 15, Some("0 1 0 0.5"));
    let parametric = edit(&parametric, 16, Some("0 0 1 0.5"));
    let parametric = edit(&parametric, 17, Some("1 1 1 0.5"));
    assert_eq!(parse_msh(&parametric).unwrap(), parse_msh(MSH_V4).unwrap());
    cases.expect(
        parse_msh(&edit(&parametric, 17, Some("1 1 1"))),
        17,
        WrongFieldCount {
            expected: 4,
            found: 3,
        },
    );
    cases.finish();
}

const NODE: &str = "\
# four points, 1-based, with a boundary marker
4 3 0 1
1 0 0 0 5
2 1 0 0 5

3 0 1 0 5  # a comment
4 0 0 1 5
";

const ELE: &str = "\
2 4 1
1 1 2 3 4 7
2 2 3 4 1 7
# trailing comment
";

#[test]
fn tetgen_numbering_and_variants() {
    let m = parse_tetgen(NODE, ELE).unwrap();
    assert_eq!(m.tets, vec![[0, 1, 2, 3], [1, 2, 3, 0]]);
    assert_eq!(m.vertices[3], Vector3::new(0.0, 0.0, 1.0));
    // 0-based, minimal headers, 10-node tets (corners kept).
    let m0 = parse_tetgen("2\n0 0 0 0\n1 1 2 3\n", "1 10\n0 0 1 1 0 1 0 1 0 1 0\n").unwrap();
    assert_eq!(m0.tets, vec![[0, 1, 1, 0]]);
    assert_eq!(m0.vertices[1], Vector3::new(1.0, 2.0, 3.0));
}

#[test]
fn malformed_tetgen() {
    let cases = Cases::new("malformed_tetgen");
    use ParseErrorKind::*;
    cases.expect_in(parse_tetgen("", ELE), Format::TetgenNode, 1, Empty);
    cases.expect_in(
        parse_tetgen("# nothing\n\n", ELE),
        Format::TetgenNode,
        1,
        Empty,
    );
    cases.expect_in(parse_tetgen(NODE, ""), Format::TetgenEle, 1, Empty);
    // Truncated.
    cases.expect_in(
        parse_tetgen(&head(NODE, 6), ELE),
        Format::TetgenNode,
        7,
        UnexpectedEof {
            expected: "point".into(),
        },
    );
    cases.expect_in(
        parse_tetgen(NODE, &head(ELE, 2)),
        Format::TetgenEle,
        3,
        UnexpectedEof {
            expected: "tetrahedron".into(),
        },
    );
    cases.expect_in(
        parse_tetgen(&edit(NODE, 7, Some("4 0 0 1")), ELE),
        Format::TetgenNode,
        7,
        WrongFieldCount {
            expected: 5,
            found: 4,
        },
    );
    // Wrong counts (too many records for the header).
    cases.expect_in(
        parse_tetgen(&edit(NODE, 2, Some("3 3 0 1")), ELE),
        Format::TetgenNode,
        7,
        CountMismatch {
            what: "points",
            declared: 3,
            found: 4,
        },
    );
    cases.expect_in(
        parse_tetgen(NODE, &edit(ELE, 1, Some("1 4 1"))),
        Format::TetgenEle,
        3,
        CountMismatch {
            what: "tetrahedra",
            declared: 1,
            found: 2,
        },
    );
    // Out-of-range indices (1-based: 0 and 5 are out).
    cases.expect_in(
        parse_tetgen(NODE, &edit(ELE, 2, Some("1 1 2 3 5 7"))),
        Format::TetgenEle,
        2,
        IndexOutOfRange { index: 5, count: 4 },
    );
    cases.expect_in(
        parse_tetgen(NODE, &edit(ELE, 3, Some("2 0 3 4 1 7"))),
        Format::TetgenEle,
        3,
        IndexOutOfRange { index: 0, count: 4 },
    );
    cases.expect_in(
        parse_tetgen(NODE, &edit(ELE, 3, Some("2 -2 3 4 1 7"))),
        Format::TetgenEle,
        3,
        IndexOutOfRange {
            index: -2,
            count: 4,
        },
    );
    // NaN coordinate.
    cases.expect_in(
        parse_tetgen(&edit(NODE, 4, Some("2 nan 0 0 5")), ELE),
        Format::TetgenNode,
        4,
        NonFinite {
            found: "nan".into(),
        },
    );
    cases.expect_in(
        parse_tetgen(&edit(NODE, 4, Some("2 -inf 0 0 5")), ELE),
        Format::TetgenNode,
        4,
        NonFinite {
            found: "-inf".into(),
        },
    );
    // Unknown element kind (nodes per tetrahedron) and other headers.
    cases.expect_in(
        parse_tetgen(NODE, &edit(ELE, 1, Some("2 8 1"))),
        Format::TetgenEle,
        1,
        InvalidValue {
            what: "nodes per tetrahedron (4 or 10)",
            found: "8".into(),
        },
    );
    assert!(matches!(
        parse_tetgen(&edit(NODE, 2, Some("4 2 0 1")), ELE),
        Err(ParseError {
            line: 2,
            kind: Unsupported(_),
            ..
        })
    ));
    cases.expect_in(
        parse_tetgen(&edit(NODE, 2, Some("4 3 0 2")), ELE),
        Format::TetgenNode,
        2,
        InvalidValue {
            what: "boundary-marker count (0 or 1)",
            found: "2".into(),
        },
    );
    // Garbage tokens, misnumbered records.
    cases.expect_in(
        parse_tetgen(&edit(NODE, 3, Some("1 0 zero 0 5")), ELE),
        Format::TetgenNode,
        3,
        InvalidNumber {
            expected: "real number",
            found: "zero".into(),
        },
    );
    cases.expect_in(
        parse_tetgen(&edit(NODE, 3, Some("1 0 0 0 boundary")), ELE),
        Format::TetgenNode,
        3,
        InvalidNumber {
            expected: "integer",
            found: "boundary".into(),
        },
    );
    cases.expect_in(
        parse_tetgen(&edit(NODE, 2, Some("many 3 0 1")), ELE),
        Format::TetgenNode,
        2,
        InvalidNumber {
            expected: "non-negative integer",
            found: "many".into(),
        },
    );
    cases.expect_in(
        parse_tetgen(&edit(NODE, 6, Some("4 0 1 0 5")), ELE),
        Format::TetgenNode,
        6,
        NonConsecutive {
            expected: 3,
            found: 4,
        },
    );
    cases.expect_in(
        parse_tetgen(NODE, &edit(ELE, 2, Some("7 1 2 3 4 7"))),
        Format::TetgenEle,
        2,
        NonConsecutive {
            expected: 1,
            found: 7,
        },
    );
    cases.expect_in(
        parse_tetgen(NODE, &edit(ELE, 2, Some("1 1 2 3 4 region"))),
        Format::TetgenEle,
        2,
        InvalidNumber {
            expected: "real number",
            found: "region".into(),
        },
    );
    cases.finish();
}

const OBJ: &str = "\
# a quad and a triangle
o thing
v 0 0 0
v 1 0 0
v 1 1 0
v 0 1 0 1.0
vt 0 0
vn 0 0 1
f 1/1/1 2/1/1 3//1 4
f -4 -3 -1
s off
";

#[test]
fn obj_fans_polygons_and_resolves_relative_indices() {
    let m = parse_obj(OBJ).unwrap();
    assert_eq!(m.vertices.len(), 4);
    assert_eq!(m.triangles, vec![[0, 1, 2], [0, 2, 3], [0, 1, 3]]);
    // Relative indices count from the vertices defined so far.
    let m = parse_obj("v 0 0 0\nv 1 0 0\nv 0 1 0\nf -3 -2 -1\nv 0 0 1\nf -1 -2 -3\n").unwrap();
    assert_eq!(m.triangles, vec![[0, 1, 2], [3, 2, 1]]);
    // Vertex colours are dropped.
    let m = parse_obj("v 1 2 3 0.5 0.5 0.5\n").unwrap();
    assert_eq!(
        m,
        TriMesh {
            vertices: vec![Vector3::new(1.0, 2.0, 3.0)],
            triangles: vec![]
        }
    );
}

#[test]
fn malformed_obj() {
    let cases = Cases::new("malformed_obj");
    use ParseErrorKind::*;
    cases.expect(parse_obj(""), 1, Empty);
    cases.expect(parse_obj("# only a comment\n"), 1, Empty);
    // Truncated: a cut vertex line; a face before its vertices.
    cases.expect(
        parse_obj(&format!("{}v 0 1", head(OBJ, 5))),
        6,
        WrongFieldCount {
            expected: 4,
            found: 3,
        },
    );
    cases.expect(
        parse_obj(&edit(OBJ, 6, None)),
        8,
        IndexOutOfRange { index: 4, count: 3 },
    );
    // Wrong counts: too many coordinates; a face with 2 vertices.
    cases.expect(
        parse_obj(&edit(OBJ, 3, Some("v 0 0 0 0 0 0 0 0"))),
        3,
        WrongFieldCount {
            expected: 4,
            found: 9,
        },
    );
    cases.expect(
        parse_obj(&edit(OBJ, 10, Some("f 1 2"))),
        10,
        InvalidValue {
            what: "face (fewer than 3 vertices)",
            found: "f 1 2".into(),
        },
    );
    // Out of range: past the end, zero, too far back.
    cases.expect(
        parse_obj(&edit(OBJ, 10, Some("f 1 2 5"))),
        10,
        IndexOutOfRange { index: 5, count: 4 },
    );
    cases.expect(
        parse_obj(&edit(OBJ, 10, Some("f 0 1 2"))),
        10,
        IndexOutOfRange { index: 0, count: 4 },
    );
    cases.expect(
        parse_obj(&edit(OBJ, 10, Some("f -5 1 2"))),
        10,
        IndexOutOfRange {
            index: -5,
            count: 4,
        },
    );
    // NaN coordinate.
    cases.expect(
        parse_obj(&edit(OBJ, 4, Some("v 1 NaN 0"))),
        4,
        NonFinite {
            found: "NaN".into(),
        },
    );
    // Unknown statement (the OBJ analogue of an unknown element type).
    cases.expect(
        parse_obj(&edit(OBJ, 11, Some("triangle 1 2 3"))),
        11,
        UnexpectedToken {
            expected: "an OBJ statement".into(),
            found: "triangle".into(),
        },
    );
    // Garbage tokens.
    cases.expect(
        parse_obj(&edit(OBJ, 10, Some("f 1 2 x"))),
        10,
        InvalidNumber {
            expected: "integer",
            found: "x".into(),
        },
    );
    cases.expect(
        parse_obj(&edit(OBJ, 10, Some("f 1 2/y 3"))),
        10,
        InvalidNumber {
            expected: "integer",
            found: "y".into(),
        },
    );
    cases.expect(
        parse_obj(&edit(OBJ, 10, Some("f 1 2 3/1/1/1"))),
        10,
        InvalidValue {
            what: "vertex reference",
            found: "3/1/1/1".into(),
        },
    );
    cases.expect(
        parse_obj(&edit(OBJ, 3, Some("v 0 0 0,5"))),
        3,
        InvalidNumber {
            expected: "real number",
            found: "0,5".into(),
        },
    );
    cases.finish();
}

// ------------------------------------------- never panic (mutation tests)

/// Tokens a mutation may insert: numbers at the edges, markers, garbage.
const TOKENS: &[&str] = &[
    "0",
    "1",
    "-1",
    "2",
    "4",
    "15",
    "200",
    "18446744073709551615",
    "99999999999999999999",
    "-9223372036854775808",
    "nan",
    "inf",
    "1e999",
    "0.5",
    "$EndNodes",
    "$Nodes",
    "$Elements",
    "$EndElements",
    "$Foo",
    "f",
    "v",
    "#",
    "/",
    "//",
    "\n",
    " ",
    "\u{feff}",
    "é",
    "\r",
];

/// Applies `ops` mutations to `seed`: each op is (kind, position, token).
fn mutate(seed: &str, ops: &[(u8, usize, usize)]) -> String {
    let mut s: Vec<char> = seed.chars().collect();
    for &(kind, pos, tok) in ops {
        let pos = if s.is_empty() { 0 } else { pos % (s.len() + 1) };
        match kind % 4 {
            0 => {
                let end = (pos + 1 + tok % 8).min(s.len());
                if pos < end {
                    s.drain(pos..end);
                }
            }
            1 => {
                let t = TOKENS[tok % TOKENS.len()];
                for (k, c) in t.chars().enumerate() {
                    s.insert(pos + k, c);
                }
            }
            2 => {
                // Duplicate a span (repeats lines and records).
                let end = (pos + 1 + tok % 40).min(s.len());
                let span: Vec<char> = s[pos.min(s.len())..end].to_vec();
                for (k, c) in span.into_iter().enumerate() {
                    s.insert(pos + k, c);
                }
            }
            _ => s.truncate(pos),
        }
    }
    s.into_iter().collect()
}

fn lines_bound(src: &str, e: &ParseError) {
    assert!(
        e.line >= 1 && e.line <= src.lines().count() + 1,
        "{e} for {src:?}"
    );
}

/// 300 cases per reader by default; `MESH_IO_CASES=100000` for a longer
/// mutation-fuzzing run on stable Rust.
fn cases() -> u32 {
    std::env::var("MESH_IO_CASES")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(300)
}

proptest! {
    #![proptest_config(ProptestConfig { cases: cases(), failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn msh_reader_is_total(
        v4 in any::<bool>(),
        ops in prop::collection::vec((any::<u8>(), any::<usize>(), any::<usize>()), 1..6),
    ) {
        let src = mutate(if v4 { MSH_V4 } else { MSH_V2 }, &ops);
        match parse_msh(&src) {
            Ok(m) => {
                let n = m.vertices.len();
                prop_assert!(m.tets.iter().flatten().all(|&i| i < n));
                prop_assert!(m.triangles.iter().flatten().all(|&i| i < n));
                prop_assert!(m.vertices.iter().flatten().all(|x| x.is_finite()));
            }
            Err(e) => lines_bound(&src, &e),
        }
    }

    #[test]
    fn tetgen_reader_is_total(
        which in any::<bool>(),
        ops in prop::collection::vec((any::<u8>(), any::<usize>(), any::<usize>()), 1..6),
    ) {
        let (node, ele) = if which { (mutate(NODE, &ops), ELE.to_string()) } else { (NODE.to_string(), mutate(ELE, &ops)) };
        match parse_tetgen(&node, &ele) {
            Ok(m) => {
                let n = m.vertices.len();
                prop_assert!(m.tets.iter().flatten().all(|&i| i < n));
                prop_assert!(m.vertices.iter().flatten().all(|x| x.is_finite()));
            }
            Err(e) => lines_bound(if e.format == Format::TetgenNode { &node } else { &ele }, &e),
        }
    }

    #[test]
    fn obj_reader_is_total(
        ops in prop::collection::vec((any::<u8>(), any::<usize>(), any::<usize>()), 1..6),
    ) {
        let src = mutate(OBJ, &ops);
        match parse_obj(&src) {
            Ok(m) => {
                let n = m.vertices.len();
                prop_assert!(m.triangles.iter().flatten().all(|&i| i < n));
                prop_assert!(m.vertices.iter().flatten().all(|x| x.is_finite()));
            }
            Err(e) => lines_bound(&src, &e),
        }
    }
}
