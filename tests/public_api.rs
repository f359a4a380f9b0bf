//! Every file in `energies/` compiles outside the crate, against the public
//! prelude only, exactly as a user's own material would.
//!
//! The energy files say `use crate::prelude::*;`: mounted here with `#[path]`,
//! `crate` is this test crate, whose `prelude` module re-exports
//! `ergon::prelude`. If a built-in ever reached for a crate-private item, this
//! test would stop compiling. Each mounted copy is then exercised once and
//! compared with the crate's own copy (same source, so results must agree to
//! the last bit) and with AD; `TEMPLATE.rs` is mounted as a working
//! `MyMaterial` and checked like a built-in.

mod prelude {
    pub use ergon::prelude::*;
}

#[path = "../energies/arap.rs"]
mod arap;
#[path = "../energies/corotated.rs"]
mod corotated;
#[path = "../energies/linear_elastic.rs"]
mod linear_elastic;
#[path = "../energies/mooney_rivlin.rs"]
mod mooney_rivlin;
#[path = "../energies/neo_hookean.rs"]
mod neo_hookean;
#[path = "../energies/stable_neo_hookean.rs"]
mod stable_neo_hookean;
#[path = "../energies/stvk.rs"]
mod stvk;
#[path = "../energies/TEMPLATE.rs"]
mod template;

use ergon::{ad, energies};
use prelude::*;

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
    // The mounted copy keeps its typed error.
    assert!(matches!(
        stable_neo_hookean::StableNeoHookean::new(Lame::new(1.0, -2.0 / 3.0).unwrap()),
        Err(Error::InvalidParameter { name: "lambda", .. })
    ));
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
