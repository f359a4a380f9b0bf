//! Energies written in invariants ([`IsotropicDensity`]): the invariant-space
//! chain rule against AD over the entries of F and against the hand-coded
//! built-ins with the same ψ, in 2D and 3D (proptest over
//! F = U diag(σ) Vᵀ, det F ∈ [0.2, 5]); the invariants against their
//! definitions; inadmissible states; the analytic projection against the
//! numeric one; the built-in `MooneyRivlin` (formula, plane strain, rest
//! tangent, typed errors).

use ergon::ad;
use ergon::energies::{NeoHookean, StVK};
use ergon::prelude::*;
use proptest::prelude::*;

use crate::common::deformation::{deformation2, deformation3};
use crate::common::invariant_models::{NeoHookeanInv, StVKInv, linear_tangent};

fn lame() -> Lame {
    Lame::from_young_poisson(2.5e3, 0.37).expect("valid")
}

/// Compressible Mooney–Rivlin with every invariant coupled:
/// c₁(Ī₁ − 3) + c₂(Ī₂ − 3) + κ/2 (J − 1)², Ī₁ = J^(−2/3) I₁,
/// Ī₂ = J^(−4/3) I₂ (3D), plus a cross term ε (I₁ − 3)(J − 1).
struct CoupledMooneyRivlin;

impl IsotropicDensity for CoupledMooneyRivlin {
    fn psi_invariants<T: Real>(&self, inv: &Invariants<T>) -> T {
        if inv.j <= 0.0 {
            return T::from(f64::INFINITY);
        }
        let j23 = inv.j.powf(-2.0 / 3.0);
        (inv.i1 * j23 - 3.0) * 30.0
            + (inv.i2 * j23 * j23 - 3.0) * 7.0
            + (inv.j - 1.0) * (inv.j - 1.0) * 400.0
            + (inv.i1 - 3.0) * (inv.j - 1.0) * 5.0
    }
}

/// max |a − b| ≤ tol · max(max |b|, floor), no NaN anywhere.
fn close(a: &[f64], b: &[f64], tol: f64, floor: f64) -> Result<(), TestCaseError> {
    prop_assert!(a.iter().chain(b).all(|x| x.is_finite()), "{a:?} {b:?}");
    let scale = b.iter().fold(floor, |s, x| s.max(x.abs()));
    let err = a
        .iter()
        .zip(b)
        .fold(0.0f64, |s, (x, y)| s.max((x - y).abs()));
    prop_assert!(err <= tol * scale, "error {err:e} > {tol:e} · {scale:e}");
    Ok(())
}

/// ψ, P and ∂P/∂F of `m` (invariant path) against `reference`, and the
/// tangent exactly symmetric; `first_piola` and `tangent` agree with the
/// bundled call.
fn agree<M: EnergyDensity, const D: usize, const DD: usize>(
    m: &M,
    f: &SMatrix<f64, D, D>,
    reference: (f64, SMatrix<f64, D, D>, SMatrix<f64, DD, DD>),
) -> Result<(), TestCaseError> {
    const TOL: f64 = 1e-10;
    let (psi, p, a) = m.psi_stress_tangent::<D, DD>(f);
    let (psi_r, p_r, a_r) = reference;
    close(&[psi], &[psi_r], TOL, 1.0)?;
    close(p.as_slice(), p_r.as_slice(), TOL, 1.0)?;
    close(a.as_slice(), a_r.as_slice(), TOL, 1.0)?;
    prop_assert_eq!(a, a.transpose());
    close(m.first_piola(f).as_slice(), p.as_slice(), 1e-13, 1.0)?;
    prop_assert_eq!(m.tangent::<D, DD>(f), a);
    close(&[m.psi(f)], &[psi], 1e-12, 1.0)?; // the same formula rounded twice
    Ok(())
}

proptest! {
    #[test]
    fn neo_hookean_matches_the_hand_coded_kernel_3d(f in deformation3()) {
        let hand = NeoHookean::new(lame());
        agree::<_, 3, 9>(&NeoHookeanInv(lame()), &f, hand.psi_stress_tangent(&f))?;
    }

    #[test]
    fn neo_hookean_matches_the_hand_coded_kernel_2d(f in deformation2()) {
        let hand = NeoHookean::new(lame());
        agree::<_, 2, 4>(&NeoHookeanInv(lame()), &f, hand.psi_stress_tangent(&f))?;
    }

    #[test]
    fn stvk_matches_the_hand_coded_kernel_3d(f in deformation3(), flip in any::<bool>()) {
        // StVK is defined for inverted F too.
        let f = if flip { -f } else { f };
        let hand = StVK::new(lame());
        agree::<_, 3, 9>(&StVKInv(lame()), &f, hand.psi_stress_tangent(&f))?;
    }

    #[test]
    fn stvk_matches_the_hand_coded_kernel_2d(f in deformation2()) {
        let hand = StVK::new(lame());
        agree::<_, 2, 4>(&StVKInv(lame()), &f, hand.psi_stress_tangent(&f))?;
    }

    #[test]
    fn coupled_mooney_rivlin_matches_ad_over_f(f in deformation3()) {
        let m = CoupledMooneyRivlin;
        agree::<_, 3, 9>(&m, &f, ad::psi_stress_tangent(&m, &f))?;
    }

    #[test]
    fn invariants_match_their_definitions(f in deformation3(), g in deformation2()) {
        let inv = Invariants::of(&f);
        let c = f.transpose() * f;
        close(&[inv.i1], &[c.trace()], 1e-14, 1.0)?;
        close(&[inv.i2], &[cofactor(&f).norm_squared()], 1e-13, 1.0)?;
        close(&[inv.j], &[f.determinant()], 1e-13, 1.0)?;
        close(&[inv.i3()], &[c.determinant()], 1e-12, 1.0)?;
        prop_assert_eq!(inv.dim, 3);
        let inv = Invariants::of(&g);
        close(&[inv.i2], &[g.determinant().powi(2)], 1e-13, 1.0)?;
        prop_assert_eq!(inv.dim, 2);
    }

    /// The analytic projection equals the numeric projection of the same
    /// tangent (eigenvalues clamped at 0), and is positive semi-definite.
    #[test]
    fn analytic_projection_matches_the_numeric_one(f in deformation3(), squash in 0.3..1.0f64) {
        // Squashing one direction makes Neo-Hookean's tangent indefinite.
        let f = f * Matrix3::from_diagonal(&Vector3::new(squash, 1.0, 1.0));
        for m in [&NeoHookeanInv(lame()) as &dyn Fn3, &CoupledMooneyRivlin, &StVKInv(lame())] {
            let analytic = m.projected(&f);
            let tangent = m.tangent9(&f);
            let numeric = project_symmetric(&tangent, Projection::Clamp(0.0));
            // Both are exact projections of the same matrix: they agree to
            // rounding relative to the tangent's scale.
            let scale = tangent.norm().max(1.0);
            close(analytic.as_slice(), numeric.as_slice(), 1e-9, scale)?;
            let min = analytic.symmetric_eigenvalues().min();
            prop_assert!(min >= -1e-12 * scale, "min eigenvalue {min:e} of {analytic}");
        }
    }
}

/// Object-safe view of the two calls the projection test compares.
trait Fn3 {
    fn projected(&self, f: &Matrix3<f64>) -> SMatrix<f64, 9, 9>;
    fn tangent9(&self, f: &Matrix3<f64>) -> SMatrix<f64, 9, 9>;
}

impl<M: EnergyDensity> Fn3 for M {
    fn projected(&self, f: &Matrix3<f64>) -> SMatrix<f64, 9, 9> {
        self.projected_tangent(f, Projection::Clamp(0.0))
    }
    fn tangent9(&self, f: &Matrix3<f64>) -> SMatrix<f64, 9, 9> {
        self.tangent(f)
    }
}

#[test]
fn inadmissible_states_give_infinity_and_zero_derivatives() {
    let m = NeoHookeanInv(lame());
    for f in [
        Matrix3::from_diagonal(&Vector3::new(-1.0, 1.0, 1.0)),
        Matrix3::zeros(),
        Matrix3::new(1.0, 2.0, 3.0, 2.0, 4.0, 6.0, 0.0, 1.0, 1.0), // rank 2
    ] {
        let (psi, p, a) = m.psi_stress_tangent::<3, 9>(&f);
        assert_eq!(psi, f64::INFINITY, "{f}");
        assert_eq!(p, Matrix3::zeros());
        assert_eq!(a, SMatrix::<f64, 9, 9>::zeros());
        assert_eq!(m.first_piola(&f), Matrix3::zeros());
        let projected = m.projected_tangent::<3, 9>(&f, Projection::Clamp(0.0));
        assert!(projected.iter().all(|x| x.is_finite()), "{projected}");
    }
}

#[test]
fn the_rest_state_is_stress_free_with_the_linear_elastic_tangent() {
    let Lame { mu, lambda, .. } = lame();
    let m = NeoHookeanInv(lame());
    let (psi, p, a) = m.psi_stress_tangent::<3, 9>(&Matrix3::identity());
    assert_eq!(psi, 0.0);
    assert!(p.norm() < 1e-12 * mu, "{p}");
    let expected = linear_tangent::<3, 9>(mu, lambda);
    assert!((a - expected).norm() < 1e-12 * expected.norm(), "{a}");
}

#[test]
fn the_checker_passes_an_invariant_energy() {
    let f = Matrix3::new(1.1, 0.1, 0.05, -0.05, 0.95, 0.1, 0.02, 0.03, 1.05);
    let report = ergon::check::density(&CoupledMooneyRivlin, &f);
    assert!(report.passed(), "{report}");
}

#[test]
fn elements_use_the_invariant_path() {
    let rest = [
        Vector3::new(0.0, 0.0, 0.0),
        Vector3::new(1.0, 0.1, 0.0),
        Vector3::new(0.2, 0.9, 0.1),
        Vector3::new(0.1, 0.2, 1.1),
    ];
    let x = rest.map(|p| Matrix3::new(1.1, 0.1, 0.0, 0.0, 0.9, 0.05, 0.0, 0.0, 1.0) * p);
    let inv = Tet4::new(&rest, NeoHookeanInv(lame())).expect("valid");
    let hand = Tet4::new(&rest, NeoHookean::new(lame())).expect("valid");
    let (e, g, h) = inv.energy_gradient_hessian(&x);
    let (e_h, g_h, h_h) = hand.energy_gradient_hessian(&x);
    assert!((e - e_h).abs() <= 1e-12 * e_h.abs());
    assert!((g - g_h).norm() <= 1e-11 * g_h.norm());
    assert!((h - h_h).norm() <= 1e-11 * h_h.norm());
}

// ---------------------------------------------------------------------------
// The built-in MooneyRivlin (energies/mooney_rivlin.rs)
// ---------------------------------------------------------------------------

use ergon::energies::MooneyRivlin;

fn mooney_rivlin() -> ergon::energies::MooneyRivlin {
    MooneyRivlin::from_lame(lame(), 0.3).expect("valid")
}

/// ψ from its formula with nalgebra's own determinant, in 3D.
fn mooney_rivlin_reference(f: &Matrix3<f64>) -> f64 {
    let Lame { mu, lambda, .. } = lame();
    let (c10, c01, kappa) = (0.5 * mu * 0.7, 0.5 * mu * 0.3, lambda + 2.0 * mu / 3.0);
    let c = f.transpose() * f;
    let (i1, j) = (c.trace(), f.determinant());
    let i2 = 0.5 * (i1 * i1 - (c * c).trace());
    c10 * (j.powf(-2.0 / 3.0) * i1 - 3.0)
        + c01 * (j.powf(-4.0 / 3.0) * i2 - 3.0)
        + 0.5 * kappa * (j - 1.0).powi(2)
}

proptest! {
    #[test]
    fn builtin_mooney_rivlin_matches_ad_over_f(f in deformation3(), g in deformation2()) {
        let m = mooney_rivlin();
        agree::<_, 3, 9>(&m, &f, ad::psi_stress_tangent(&m, &f))?;
        agree::<_, 2, 4>(&m, &g, ad::psi_stress_tangent(&m, &g))?;
    }

    /// The formula in 3D, and in 2D the plane-strain restriction: ψ(F) of
    /// the 3D model at diag(F, 1).
    #[test]
    fn builtin_mooney_rivlin_matches_its_formula(f in deformation3(), g in deformation2()) {
        // Relative to the moduli: ψ is a sum of terms of that size that
        // nearly cancel close to rest.
        let (m, scale) = (mooney_rivlin(), lame().mu);
        close(&[m.psi(&f)], &[mooney_rivlin_reference(&f)], 1e-12, scale)?;
        let mut g3 = Matrix3::identity();
        g3.fixed_view_mut::<2, 2>(0, 0).copy_from(&g);
        close(&[m.psi(&g)], &[mooney_rivlin_reference(&g3)], 1e-12, scale)?;
        let r = crate::common::deformation::rotation3_about(Vector3::new(0.2, -1.0, 0.4), 1.3);
        close(&[m.psi(&(r * f))], &[m.psi(&f)], 1e-12, scale)?;
    }
}

#[test]
fn builtin_mooney_rivlin_linearizes_to_its_lame_parameters() {
    let Lame { mu, lambda, .. } = lame();
    let m = mooney_rivlin();
    let (psi, p, a) = m.psi_stress_tangent::<3, 9>(&Matrix3::identity());
    assert!(psi.abs() < 1e-12 * mu, "ψ(I) = {psi}");
    assert!(p.norm() < 1e-12 * mu, "{p}");
    let expected = linear_tangent::<3, 9>(mu, lambda);
    assert!((a - expected).norm() < 1e-10 * expected.norm(), "{a}");
    let (_, p2, _) = m.psi_stress_tangent::<2, 4>(&Matrix2::identity());
    assert!(p2.norm() < 1e-12 * mu, "{p2}");
}

#[test]
fn builtin_mooney_rivlin_is_infinite_when_inverted() {
    let m = mooney_rivlin();
    let f = Matrix3::from_diagonal(&Vector3::new(1.0, -1.0, 1.0));
    let (psi, p, a) = m.psi_stress_tangent::<3, 9>(&f);
    assert_eq!(psi, f64::INFINITY);
    assert_eq!((p, a), (Matrix3::zeros(), SMatrix::zeros()));
}

#[test]
fn builtin_mooney_rivlin_rejects_bad_parameters() {
    let name = |r: Result<MooneyRivlin>| match r {
        Err(Error::InvalidParameter { name, .. }) => name,
        other => panic!("expected InvalidParameter, got {other:?}"),
    };
    assert_eq!(name(MooneyRivlin::new(f64::NAN, 1.0, 1.0)), "c10");
    assert_eq!(name(MooneyRivlin::new(1.0, f64::INFINITY, 1.0)), "c01");
    assert_eq!(name(MooneyRivlin::new(1.0, -1.0, 1.0)), "c10");
    assert_eq!(name(MooneyRivlin::new(1.0, 0.0, 0.0)), "kappa");
    assert_eq!(name(MooneyRivlin::new(1.0, 0.0, f64::NAN)), "kappa");
    assert_eq!(name(MooneyRivlin::from_lame(lame(), 1.5)), "c01_share");
    assert_eq!(name(MooneyRivlin::from_lame(lame(), f64::NAN)), "c01_share");
    // λ + 2μ/3 = 0: a valid Lamé pair without bulk stiffness.
    let zero_bulk = Lame::new(1.0, -2.0 / 3.0).unwrap();
    assert_eq!(name(MooneyRivlin::from_lame(zero_bulk, 0.0)), "kappa");
    assert!(
        MooneyRivlin::new(1.0, -0.5, 1.0).is_ok(),
        "negative C₀₁ is allowed"
    );
}
