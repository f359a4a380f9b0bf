//! Every file in `energies/` compiles outside the crate, against the public
//! prelude only, exactly as a user's own material would.
//!
//! The energy files say `use crate::prelude::*;`: mounted here with `#[path]`,
//! `crate` is the test suite, whose `prelude` module (tests/suite/main.rs)
//! re-exports `ergon::prelude`. If a built-in ever reached for a crate-private item, this
//! test would stop compiling. Each mounted copy is then exercised once and
//! compared with the crate's own copy (same source, so results must agree to
//! the last bit) and with AD (materials) or with `ergon::check` (the
//! stencils, the contact distances and barriers among them); `TEMPLATE.rs`
//! is mounted as a working `MyMaterial` and checked like a built-in.
//! `every_energy_file_is_mounted` fails when a new file is not.

#[allow(dead_code)] // accessors this test does not call
#[path = "../../energies/anchor.rs"]
mod anchor;
#[path = "../../energies/arap.rs"]
mod arap;
#[allow(dead_code)] // accessors this test does not call
#[path = "../../energies/area.rs"]
mod area;
#[path = "../../energies/corotated.rs"]
mod corotated;
#[allow(dead_code)] // accessors this test does not call
#[path = "../../energies/dihedral_bending.rs"]
mod dihedral_bending;
#[allow(dead_code)] // accessors this test does not call
#[path = "../../energies/distance.rs"]
mod distance;
#[allow(dead_code)] // accessors this test does not call
#[path = "../../energies/edge_edge_barrier.rs"]
mod edge_edge_barrier;
#[path = "../../energies/edge_edge_distance.rs"]
mod edge_edge_distance;
#[allow(dead_code)] // accessors this test does not call
#[path = "../../energies/half_space_barrier.rs"]
mod half_space_barrier;
#[allow(dead_code)] // accessors this test does not call
#[path = "../../energies/holzapfel_gasser_ogden.rs"]
mod holzapfel_gasser_ogden;
#[path = "../../energies/linear_elastic.rs"]
mod linear_elastic;
#[path = "../../energies/mooney_rivlin.rs"]
mod mooney_rivlin;
#[path = "../../energies/neo_hookean.rs"]
mod neo_hookean;
#[path = "../../energies/ogden.rs"]
mod ogden;
#[allow(dead_code)] // accessors this test does not call
#[path = "../../energies/point_triangle_barrier.rs"]
mod point_triangle_barrier;
#[path = "../../energies/point_triangle_distance.rs"]
mod point_triangle_distance;
#[allow(dead_code)] // accessors this test does not call
#[path = "../../energies/spring.rs"]
mod spring;
#[path = "../../energies/stable_neo_hookean.rs"]
mod stable_neo_hookean;
#[path = "../../energies/stvk.rs"]
mod stvk;
#[path = "../../energies/symmetric_dirichlet.rs"]
mod symmetric_dirichlet;
#[path = "../../energies/TEMPLATE.rs"]
mod template;
#[allow(dead_code)] // accessors this test does not call
#[path = "../../energies/volume_preservation.rs"]
mod volume_preservation;

use crate::prelude::*;
use ergon::{ad, check, energies};

fn lame() -> Lame {
    Lame::from_young_poisson(1e4, 0.3).unwrap()
}

fn sample_f3() -> Matrix3<f64> {
    Matrix3::new(1.2, 0.1, -0.05, 0.02, 0.9, 0.1, 0.03, -0.1, 1.05)
}

fn sample_f2() -> Matrix2<f64> {
    Matrix2::new(1.1, -0.2, 0.15, 0.85)
}

/// The mounted copy `a` and the crate's `b` give identical ψ, P and tangent;
/// and the copy's hand-coded derivatives agree with AD.
fn same_material<A: EnergyDensity, B: EnergyDensity>(name: &str, a: &A, b: &B) {
    let f = sample_f3();
    assert_eq!(a.psi(&f), b.psi(&f), "{name}: psi");
    assert_eq!(a.first_piola(&f), b.first_piola(&f), "{name}: P");
    let (ta, tb): (SMatrix<f64, 9, 9>, SMatrix<f64, 9, 9>) = (a.tangent(&f), b.tangent(&f));
    assert_eq!(ta, tb, "{name}: tangent");
    let p_ad = ad::first_piola(a, &f);
    let t_ad: SMatrix<f64, 9, 9> = ad::tangent(a, &f);
    assert!(
        (a.first_piola(&f) - p_ad).norm() <= 1e-10 * p_ad.norm(),
        "{name}: P vs AD"
    );
    assert!(
        (ta - t_ad).norm() <= 1e-10 * t_ad.norm(),
        "{name}: tangent vs AD"
    );
    let g = sample_f2();
    assert_eq!(a.psi(&g), b.psi(&g), "{name}: psi 2D");
    assert_eq!(a.first_piola(&g), b.first_piola(&g), "{name}: P 2D");
}

#[test]
fn every_builtin_compiles_against_the_public_prelude() {
    let l = lame();
    same_material("Arap", &arap::Arap::new(l), &energies::Arap::new(l));
    same_material(
        "Corotated",
        &corotated::Corotated::new(l),
        &energies::Corotated::new(l),
    );
    same_material(
        "LinearElastic",
        &linear_elastic::LinearElastic::new(l),
        &energies::LinearElastic::new(l),
    );
    same_material(
        "NeoHookean",
        &neo_hookean::NeoHookean::new(l),
        &energies::NeoHookean::new(l),
    );
    same_material(
        "StableNeoHookean",
        &stable_neo_hookean::StableNeoHookean::new(l).unwrap(),
        &energies::StableNeoHookean::new(l).unwrap(),
    );
    same_material("StVK", &stvk::StVK::new(l), &energies::StVK::new(l));
    same_material(
        "MooneyRivlin",
        &mooney_rivlin::MooneyRivlin::from_lame(l, 0.3).unwrap(),
        &energies::MooneyRivlin::from_lame(l, 0.3).unwrap(),
    );
    same_material(
        "Ogden",
        &ogden::Ogden::from_lame(l, 1.7).unwrap(),
        &energies::Ogden::from_lame(l, 1.7).unwrap(),
    );
    same_material(
        "SymmetricDirichlet",
        &symmetric_dirichlet::SymmetricDirichlet::new(l.mu).unwrap(),
        &energies::SymmetricDirichlet::new(l.mu).unwrap(),
    );
    let fiber = Vector3::new(1.0, 0.4, -0.2).normalize();
    same_material(
        "HolzapfelGasserOgden",
        &holzapfel_gasser_ogden::HolzapfelGasserOgden::new(l, 2.0 * l.mu, 1.5, 0.0, fiber).unwrap(),
        &energies::HolzapfelGasserOgden::new(l, 2.0 * l.mu, 1.5, 0.0, fiber).unwrap(),
    );
    // The mounted copy keeps its typed error.
    assert!(matches!(
        stable_neo_hookean::StableNeoHookean::new(Lame::new(1.0, -2.0 / 3.0).unwrap()),
        Err(Error::InvalidParameter { name: "lambda", .. })
    ));
}

/// The mounted stencil `a` and the crate's `b` give identical E, g and H at
/// `x`, and the copy's hand-coded derivatives pass `ergon::check`.
fn same_stencil<A: Stencil<N, K>, B: Stencil<N, K>, const N: usize, const K: usize>(
    name: &str,
    a: &A,
    b: &B,
    x: &[Vector3<f64>; N],
) {
    assert_eq!(a.energy(x), b.energy(x), "{name}: energy");
    assert_eq!(a.gradient(x), b.gradient(x), "{name}: gradient");
    assert_eq!(a.hessian(x), b.hessian(x), "{name}: Hessian");
    assert_eq!(
        a.energy_gradient_hessian(x),
        b.energy_gradient_hessian(x),
        "{name}: energy_gradient_hessian"
    );
    assert!(
        a.energy(x) > 0.0,
        "{name}: the test point is not a rest state"
    );
    let report = check::stencil(a, x);
    assert!(report.passed(), "{name}: {report}");
}

fn v(x: f64, y: f64, z: f64) -> Vector3<f64> {
    Vector3::new(x, y, z)
}

#[test]
fn every_builtin_stencil_compiles_against_the_public_prelude() {
    let edge = [v(0.0, 0.0, 0.0), v(1.0, 0.0, 0.0)];
    let stretched = [v(0.1, 0.0, 0.05), v(1.2, 0.1, 0.0)];
    same_stencil(
        "Distance",
        &distance::Distance::new(&edge)
            .unwrap()
            .with_stiffness(3.0)
            .unwrap(),
        &energies::Distance::new(&edge)
            .unwrap()
            .with_stiffness(3.0)
            .unwrap(),
        &stretched,
    );
    same_stencil(
        "Spring",
        &spring::Spring::new(&edge)
            .unwrap()
            .with_stiffness(3.0)
            .unwrap(),
        &energies::Spring::new(&edge)
            .unwrap()
            .with_stiffness(3.0)
            .unwrap(),
        &stretched,
    );
    let tri = [v(0.0, 0.0, 0.0), v(1.0, 0.0, 0.0), v(0.0, 1.0, 0.0)];
    let tri_x = [v(0.05, 0.0, 0.0), v(1.1, 0.1, 0.0), v(0.0, 0.9, 0.1)];
    same_stencil(
        "Area",
        &area::Area::new(&tri).unwrap(),
        &energies::Area::new(&tri).unwrap(),
        &tri_x,
    );
    let hinge = [
        v(0.0, 0.0, 0.0),
        v(1.0, 0.0, 0.0),
        v(0.3, 0.8, 0.0),
        v(0.6, -1.2, 0.0),
    ];
    let folded = [hinge[0], hinge[1], hinge[2], v(0.6, -1.1, -0.4)];
    same_stencil(
        "DihedralBending",
        &dihedral_bending::DihedralBending::new(&hinge).unwrap(),
        &energies::DihedralBending::new(&hinge).unwrap(),
        &folded,
    );
    let tet = [
        v(0.0, 0.0, 0.0),
        v(1.0, 0.0, 0.0),
        v(0.0, 1.0, 0.0),
        v(0.0, 0.0, 1.0),
    ];
    let tet_x = [tet[0], tet[1], tet[2], v(0.1, 0.0, 1.3)];
    same_stencil(
        "VolumePreservation",
        &volume_preservation::VolumePreservation::new(&tet).unwrap(),
        &energies::VolumePreservation::new(&tet).unwrap(),
        &tet_x,
    );
    let p = v(0.2, -0.1, 0.3);
    same_stencil(
        "Anchor",
        &anchor::Anchor::new(p).unwrap(),
        &energies::Anchor::new(p).unwrap(),
        &[v(0.5, 0.1, 0.2)],
    );
    let n = v(0.0, 0.0, 1.0);
    same_stencil(
        "HalfSpaceBarrier",
        &half_space_barrier::HalfSpaceBarrier::new(n, 0.0, 0.1).unwrap(),
        &energies::HalfSpaceBarrier::new(n, 0.0, 0.1).unwrap(),
        &[v(0.3, 0.2, 0.04)],
    );
    // Contact: a point above a triangle, two skew edges, within d̂ = 0.5.
    let pt = [
        v(0.3, 0.2, 0.15),
        v(0.0, 0.0, 0.0),
        v(1.0, 0.0, 0.0),
        v(0.0, 1.0, 0.0),
    ];
    same_stencil(
        "PointTriangleDistance",
        &point_triangle_distance::PointTriangleDistance,
        &energies::PointTriangleDistance,
        &pt,
    );
    same_stencil(
        "PointTriangleBarrier",
        &point_triangle_barrier::PointTriangleBarrier::new(0.5).unwrap(),
        &energies::PointTriangleBarrier::new(0.5).unwrap(),
        &pt,
    );
    let ee = [
        v(0.0, 0.0, 0.0),
        v(1.0, 0.1, 0.0),
        v(0.4, -0.5, 0.2),
        v(0.5, 0.6, 0.25),
    ];
    same_stencil(
        "EdgeEdgeDistance",
        &edge_edge_distance::EdgeEdgeDistance,
        &energies::EdgeEdgeDistance,
        &ee,
    );
    same_stencil(
        "EdgeEdgeBarrier",
        &edge_edge_barrier::EdgeEdgeBarrier::new(&ee, 0.5).unwrap(),
        &energies::EdgeEdgeBarrier::new(&ee, 0.5).unwrap(),
        &ee,
    );
    // The mounted copies keep their typed errors.
    assert!(matches!(
        distance::Distance::new(&[edge[0], edge[0]]),
        Err(Error::Degenerate(_))
    ));
    assert!(matches!(
        anchor::Anchor::new(p).unwrap().with_stiffness(-1.0),
        Err(Error::InvalidParameter { .. })
    ));
}

/// Every `.rs` file of `energies/` (but `mod.rs`) is mounted above: a new
/// energy cannot skip the public-prelude check.
#[test]
fn every_energy_file_is_mounted() {
    let this = include_str!("public_api.rs");
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/energies");
    let mut missing = Vec::new();
    for entry in std::fs::read_dir(dir).unwrap() {
        let name = entry.unwrap().file_name().into_string().unwrap();
        if name.ends_with(".rs") && name != "mod.rs" {
            let mount = format!("#[path = \"../../energies/{name}\"]");
            if !this.contains(&mount) {
                missing.push(name);
            }
        }
    }
    assert!(
        missing.is_empty(),
        "energies/ files not mounted here: {missing:?}"
    );
}

#[test]
fn the_template_is_a_working_material() {
    use template::MyMaterial;
    let l = lame();
    let m = MyMaterial::new(l);
    // ψ(I) = 0, P(I) = 0, tangent at rest = linear elasticity.
    let id = Matrix3::<f64>::identity();
    assert!(m.psi(&id).abs() <= 1e-12 * l.mu);
    assert!(m.first_piola(&id).norm() <= 1e-12 * l.mu);
    let a: SMatrix<f64, 9, 9> = m.tangent(&id);
    let linear: SMatrix<f64, 9, 9> = energies::LinearElastic::new(l).tangent(&id);
    assert!((a - linear).norm() <= 1e-12 * linear.norm());
    // Its formula: ψ = μ/2 (I₁ − 3) − μ ln J + λ/2 (J − 1)².
    let f = sample_f3();
    let j = f.determinant();
    let want = 0.5 * l.mu * ((f.transpose() * f).trace() - 3.0) - l.mu * j.ln()
        + 0.5 * l.lambda * (j - 1.0).powi(2);
    assert!((m.psi(&f) - want).abs() <= 1e-12 * want.abs());
    // The hand-coded P matches AD, in 3D and 2D.
    for (p, p_ad) in [
        (m.first_piola(&f), ad::first_piola(&m, &f)),
        (
            Matrix3::from_fn(|i, j| {
                if i < 2 && j < 2 {
                    m.first_piola(&sample_f2())[(i, j)]
                } else {
                    0.0
                }
            }),
            Matrix3::from_fn(|i, j| {
                if i < 2 && j < 2 {
                    ad::first_piola(&m, &sample_f2())[(i, j)]
                } else {
                    0.0
                }
            }),
        ),
    ] {
        assert!((p - p_ad).norm() <= 1e-10 * p_ad.norm());
    }
    // Inadmissible: +∞, not NaN, and zero stress.
    let inverted = Matrix3::from_diagonal(&Vector3::new(1.0, 1.0, -0.5));
    assert_eq!(m.psi(&inverted), f64::INFINITY);
    assert_eq!(m.first_piola(&inverted), Matrix3::zeros());
    // It drops into an element like a built-in.
    let rest = [Vector3::zeros(), Vector3::x(), Vector3::y(), Vector3::z()];
    let tet = Tet4::new(&rest, m).unwrap();
    let mut x = rest;
    x[3].z = 1.2;
    let g = tet.gradient(&x);
    let g_ad = ad::stencil_gradient(&tet, &x);
    assert!((g - g_ad).norm() <= 1e-10 * g_ad.norm() && g[11] > 0.0);
}
