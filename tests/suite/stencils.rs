//! The built-in stencils (energies/{distance, area, dihedral_bending, spring,
//! volume_preservation, anchor, half_space_barrier}.rs), one module per
//! stencil, each holding all of that stencil's tests:
//!
//! - a proptest over random states: the derivatives that `evaluate` returns
//!   checked by [`ergon::check`] (against AD, against central differences,
//!   the full evaluation; Taylor orders at the fixed states; see
//!   [`check_derivatives`]), the
//!   relation to the stencil's constraint, translation/rotation invariance
//!   (Σ g = 0, Σ x × g = 0) and the rest state (E = 0, g = 0, H PSD);
//! - hand-checkable closed forms;
//! - NaN-freedom at degenerate states;
//! - rejected input (typed errors).
//!
//! Run one stencil's tests with `cargo test --test suite stencils::spring::`.
//!
//! Translation/rotation invariance is checked for Distance, Area,
//! DihedralBending, Spring and VolumePreservation; Anchor and
//! HalfSpaceBarrier depend on a fixed point / plane and are not invariant.

use crate::report_gaps::{length_scale, worst_gap};
use ergon::ad;
use ergon::check::{self, Options};
use ergon::energies::{
    Anchor, Area, DihedralBending, Distance, HalfSpaceBarrier, Spring, VolumePreservation,
};
use ergon::prelude::*;
use ergon::stencil::{flatten, unflatten};
use nalgebra::{DMatrix, Rotation3};
use proptest::prelude::*;
use std::f64::consts::PI;

// ---------------------------------------------------------------------------
// Derivative checks (ergon::check) and the properties check does not cover
// ---------------------------------------------------------------------------

fn max_abs<'a>(v: impl IntoIterator<Item = &'a f64>) -> f64 {
    v.into_iter().fold(0.0, |m, x| m.max(x.abs()))
}

/// max |a − b| / max |b| (0 when both vanish).
fn rel_err<'a>(
    a: impl IntoIterator<Item = &'a f64>,
    b: impl IntoIterator<Item = &'a f64> + Clone,
) -> f64 {
    let scale = max_abs(b.clone());
    let diff = a
        .into_iter()
        .zip(b)
        .fold(0.0f64, |m, (x, y)| m.max((x - y).abs()));
    if diff == 0.0 { 0.0 } else { diff / scale }
}

/// The derivatives of `s` at `x`, by [`ergon::check`] plus what it does not
/// cover at this file's tolerances. `scale` is the length over which the
/// energy varies (1 for the unit-sized random states; the distance to the
/// plane or to d̂ for the barrier): the FD step is 10⁻⁶ · scale.
///
/// Check's Taylor rows are off here (the random states of the proptests):
/// over tens of thousands of random states a few give a false order (along
/// a fixed direction the remainder ε²/2 dᵀHd + O(ε³) changes sign when
/// dᵀHd ≈ 0; steps that leave a small stencil or cross the barrier's d̂),
/// and this file had no Taylor test before. The fixed states use
/// [`check_derivatives_with`] and run them.
///
/// `check` runs with AD tolerance 10⁻¹⁰ and FD tolerance 10⁻⁶ relative to
/// its scales s_g = max(‖g‖∞, ‖H‖ ℓ), s_H = s_g / ℓ. Those can exceed the
/// scales this file used before (‖g‖∞ and ‖H‖ for AD, ‖g‖ + ‖H‖ · scale for
/// FD), so each row's largest gap is also held to the earlier absolute
/// bound: AD 10⁻¹⁰ ‖g_AD‖∞ and 10⁻¹⁰ ‖H_AD‖, FD (10⁻⁶ + r)(‖g‖∞ + ‖H‖ scale)
/// and (10⁻⁵ + r) ‖H‖ with r = 4ε‖x‖/step the rounding of x ± step.
///
/// Not in `check` at these tolerances, so asserted here: E from
/// `energy_gradient_hessian` (the full evaluation, what the assembly calls)
/// within 10⁻¹² (|E| + ‖g‖ ‖x‖) of `energy()` and its g within 10⁻¹⁰ of AD
/// (`check` compares the full evaluation only with the separate calls, at
/// 10⁻¹⁰ s_g; its H is the same call as `hessian()`, which `check` covers);
/// the AD entry points agreeing to 10⁻¹²; H symmetric to 10⁻¹² ‖H‖ (`check`:
/// 10⁻¹⁰ s_H).
fn check_derivatives<S: Stencil<N, K>, const N: usize, const K: usize>(
    s: &S,
    x: &[Vector3<f64>; N],
    scale: f64,
) -> std::result::Result<(), TestCaseError> {
    check_derivatives_with(s, x, scale, None)
}

/// [`check_derivatives`] with check's Taylor rows on (`Some`), steps
/// 0.1 · 2⁻ᵏ · min(`taylor_scale`, ℓ), or off (`None`).
fn check_derivatives_with<S: Stencil<N, K>, const N: usize, const K: usize>(
    s: &S,
    x: &[Vector3<f64>; N],
    scale: f64,
    taylor_scale: Option<f64>,
) -> std::result::Result<(), TestCaseError> {
    let (e_ad, g_ad, h_ad) = ad::stencil_energy_gradient_hessian(s, x);
    let l = length_scale(x);
    let step = 1e-6 * scale;
    let options = Options {
        fd_step: step / l,
        epsilons: match taylor_scale {
            Some(t) => (0..=12)
                .map(|k| 0.1 * 0.5f64.powi(k) * (t / l).min(1.0))
                .collect(),
            None => Options::default().epsilons,
        },
        // Off (−∞) where no Taylor scale is given.
        min_order: if taylor_scale.is_some() {
            1.8
        } else {
            f64::NEG_INFINITY
        },
        ..Options::default().with_tolerances(1e-10, 1e-6)
    };
    let r = check::stencil_with(s, x, &options);
    prop_assert!(r.passed(), "{r}");

    let (gn, hn) = (max_abs(g_ad.iter()), max_abs(h_ad.iter()));
    let xmax = x.iter().map(|p| p.norm()).fold(0.0, f64::max);
    let round = 4.0 * f64::EPSILON * xmax / step;
    for (what, gap, bound) in [
        (
            "gradient vs AD",
            worst_gap(&r.gradient.ad, false),
            1e-10 * gn,
        ),
        ("Hessian vs AD", worst_gap(&r.hessian.ad, false), 1e-10 * hn),
        (
            "gradient vs FD",
            worst_gap(&r.gradient.fd, true),
            (1e-6 + round) * (gn + hn * scale),
        ),
        (
            "Hessian vs FD",
            worst_gap(&r.hessian.fd, true),
            (1e-5 + round) * hn,
        ),
    ] {
        prop_assert!(gap <= bound, "{what}: gap {gap:e} > {bound:e}\n{r}");
    }

    let (e, g, h) = s.energy_gradient_hessian(x);
    let e0 = s.energy(x);
    // Rounding in the positions moves E by about ε ‖∇E‖ ‖x‖, which dominates
    // |E| near a rest state.
    let tol_e = 1e-12 * (e0.abs() + gn * xmax);
    prop_assert!((e - e0).abs() <= tol_e, "E {e} vs {e0}");
    prop_assert!((e_ad - e0).abs() <= tol_e, "E_ad {e_ad} vs {e0}");
    prop_assert!(rel_err(ad::stencil_gradient(s, x).iter(), g_ad.iter()) <= 1e-12);
    prop_assert!(rel_err(ad::stencil_hessian(s, x).iter(), h_ad.iter()) <= 1e-12);
    let eg = rel_err(g.iter(), g_ad.iter());
    prop_assert!(
        eg <= 1e-10,
        "full-evaluation gradient rel err {eg:e}\nhand {g}\nad {g_ad}"
    );
    check_symmetric(&h)
}

fn check_symmetric<const K: usize>(
    h: &SMatrix<f64, K, K>,
) -> std::result::Result<(), TestCaseError> {
    let asym = max_abs((h - h.transpose()).iter());
    prop_assert!(asym <= 1e-12 * max_abs(h.iter()), "asymmetry {asym:e}");
    Ok(())
}

/// Σₐ gₐ = 0 and Σₐ xₐ × gₐ = 0.
fn check_invariance<const N: usize, const K: usize>(
    x: &[Vector3<f64>; N],
    g: &SVector<f64, K>,
) -> std::result::Result<(), TestCaseError> {
    let ga = unflatten::<f64, N, K>(g);
    let gmax = max_abs(g.iter());
    let xmax = x.iter().map(|p| p.norm()).fold(0.0, f64::max);
    let force: Vector3<f64> = ga.iter().sum();
    let torque: Vector3<f64> = x.iter().zip(&ga).map(|(p, f)| p.cross(f)).sum();
    prop_assert!(force.norm() <= 1e-10 * gmax, "net force {force:?}");
    prop_assert!(
        torque.norm() <= 1e-10 * gmax * xmax,
        "net torque {torque:?}"
    );
    Ok(())
}

fn eigenvalues<const K: usize>(h: &SMatrix<f64, K, K>) -> Vec<f64> {
    DMatrix::from_column_slice(K, K, h.as_slice())
        .symmetric_eigen()
        .eigenvalues
        .iter()
        .copied()
        .collect()
}

/// E = 0, ∇E = 0, ∇²E symmetric PSD at a rest state.
fn check_rest<S: Stencil<N, K>, const N: usize, const K: usize>(
    s: &S,
    x: &[Vector3<f64>; N],
    energy_scale: f64,
) -> std::result::Result<(), TestCaseError> {
    let (e, g, h) = s.energy_gradient_hessian(x);
    let hmax = max_abs(h.iter());
    let xmax = x.iter().map(|p| p.norm()).fold(1e-300, f64::max);
    prop_assert!(e.abs() <= 1e-20 * energy_scale, "rest energy {e:e}");
    prop_assert!(
        max_abs(g.iter()) <= 1e-10 * hmax * xmax,
        "rest gradient {g}"
    );
    check_symmetric(&h)?;
    let lo = eigenvalues(&h).into_iter().fold(f64::INFINITY, f64::min);
    prop_assert!(lo >= -1e-9 * hmax, "rest Hessian eigenvalue {lo:e}");
    Ok(())
}

/// What every rest-shape constraint stencil (distance, area, bending,
/// volume) is checked for at a random state `x`: its derivatives
/// ([`check_derivatives`]), Σ g = 0 and Σ x × g = 0, the constraint form
/// E = k_C C²/2 ([`check_constraint_form`]), and a rest state at `rest` and
/// at `rest` moved rigidly by `(axis, angle, shift)`.
fn check_constraint_stencil<S, const N: usize, const K: usize>(
    s: &S,
    k_c: f64,
    x: &[Vector3<f64>; N],
    rest: &[Vector3<f64>; N],
    k: f64,
    (axis, angle, shift): (&Vector3<f64>, f64, &Vector3<f64>),
) -> std::result::Result<(), TestCaseError>
where
    S: Stencil<N, K> + Constraint<N, K>,
{
    check_derivatives(s, x, 1.0)?;
    let (e, g, _) = s.energy_gradient_hessian(x);
    check_invariance(x, &g)?;
    check_constraint_form(s, k_c, x, e, &g)?;
    check_rest(s, rest, k)?;
    check_rest(s, &rest.map(|p| rigid(&p, axis, angle, shift)), k)
}

/// E = k_C C²/2 and ∇E = k_C C ∇C for a stencil written as a constraint C
/// with stiffness k_C, and `constraint_gradient` agreeing with `constraint`.
fn check_constraint_form<C: Constraint<N, K>, const N: usize, const K: usize>(
    s: &C,
    k_c: f64,
    x: &[Vector3<f64>; N],
    e: f64,
    g: &SVector<f64, K>,
) -> std::result::Result<(), TestCaseError> {
    let c = s.constraint(x);
    prop_assert!(close(e, 0.5 * k_c * c * c, 1e-12));
    let (c2, gc) = s.constraint_gradient(x);
    prop_assert!(close(c2, c, 1e-14));
    prop_assert!(rel_err((gc * (k_c * c)).iter(), g.iter()) <= 1e-12);
    Ok(())
}

/// No NaN anywhere (energy finite or +∞, derivatives finite), hand-coded
/// and AD alike.
fn assert_no_nan<S: Stencil<N, K>, const N: usize, const K: usize>(
    s: &S,
    x: &[Vector3<f64>; N],
    what: &str,
) {
    let (e, g, h) = s.energy_gradient_hessian(x);
    assert!(!e.is_nan() && e != f64::NEG_INFINITY, "{what}: energy {e}");
    assert!(g.iter().all(|v| v.is_finite()), "{what}: gradient {g}");
    assert!(h.iter().all(|v| v.is_finite()), "{what}: Hessian {h}");
    assert!(
        s.gradient(x).iter().all(|v| v.is_finite()),
        "{what}: gradient()"
    );
    assert!(
        s.hessian(x).iter().all(|v| v.is_finite()),
        "{what}: hessian()"
    );
    assert!(!s.energy(x).is_nan(), "{what}: energy()");
    let (e_ad, g_ad, h_ad) = ad::stencil_energy_gradient_hessian(s, x);
    assert!(!e_ad.is_nan(), "{what}: AD energy");
    assert!(
        g_ad.iter().all(|v| v.is_finite()),
        "{what}: AD gradient {g_ad}"
    );
    assert!(
        h_ad.iter().all(|v| v.is_finite()),
        "{what}: AD Hessian {h_ad}"
    );
}

fn rigid(x: &Vector3<f64>, axis: &Vector3<f64>, angle: f64, t: &Vector3<f64>) -> Vector3<f64> {
    Rotation3::from_scaled_axis(axis.normalize() * angle) * x + t
}

fn close(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol * b.abs().max(1.0)
}

fn is_degenerate<T: std::fmt::Debug>(r: Result<T>) -> bool {
    matches!(r, Err(Error::Degenerate(_)))
}
fn is_non_finite<T: std::fmt::Debug>(r: Result<T>) -> bool {
    matches!(r, Err(Error::NonFinite(_)))
}
fn is_invalid<T: std::fmt::Debug>(r: Result<T>, param: &str) -> bool {
    matches!(r, Err(Error::InvalidParameter { name, .. }) if name == param)
}

// ---------------------------------------------------------------------------
// Strategies (the per-stencil shape filters are in the stencils' modules)
// ---------------------------------------------------------------------------

fn point() -> impl Strategy<Value = Vector3<f64>> {
    (-1.0..1.0f64, -1.0..1.0f64, -1.0..1.0f64).prop_map(|(x, y, z)| Vector3::new(x, y, z))
}

fn axis() -> impl Strategy<Value = Vector3<f64>> {
    point().prop_filter("nonzero axis", |a| a.norm() > 0.1)
}

fn stiffness() -> impl Strategy<Value = f64> {
    (-1.0..1.0f64).prop_map(|p| 10f64.powf(p))
}

fn config() -> ProptestConfig {
    // Cases come from PROPTEST_CASES (default 256); the filters on random
    // geometry reject a fair share, so allow more global rejects.
    ProptestConfig {
        max_global_rejects: 100_000,
        ..ProptestConfig::default()
    }
}

/// Panics with the message of a failed check (for the `#[test]`s that are
/// not proptests).
fn assert_ok(r: std::result::Result<(), TestCaseError>) {
    if let Err(e) = r {
        panic!("{e}");
    }
}

// ---------------------------------------------------------------------------
// Distance
// ---------------------------------------------------------------------------

mod distance {
    use super::*;

    proptest! {
        #![proptest_config(config())]

        #[test]
        fn derivatives_invariance_and_rest_state(
            rest in proptest::array::uniform2(point()),
            x in proptest::array::uniform2(point()),
            k in stiffness(),
            (ax, ang, t) in (axis(), -PI..PI, point()),
        ) {
            prop_assume!((rest[1] - rest[0]).norm() > 0.1 && (x[1] - x[0]).norm() > 0.05);
            let s = Distance::new(&rest).unwrap().with_stiffness(k).unwrap();
            check_constraint_stencil(&s, s.constraint_stiffness(), &x, &rest, k, (&ax, ang, &t))?;
        }
    }

    #[test]
    fn stretched_edge_closed_form() {
        let rest = [
            Vector3::new(0.1, 0.2, 0.3),
            Vector3::new(0.1, 0.2, 0.3) + Vector3::new(1.0, 2.0, 2.0),
        ]; // ‖ē‖ = 3
        let k = 2.5;
        let s = Distance::new(&rest).unwrap().with_stiffness(k).unwrap();
        assert!((s.rest_length() - 3.0).abs() < 1e-15);
        for lambda in [0.5, 1.2, 2.0] {
            let x = [rest[0], rest[0] + (rest[1] - rest[0]) * lambda];
            let e = k * (1.0 - lambda) * (1.0 - lambda) * 3.0;
            assert!(close(s.energy(&x), e, 1e-14), "λ = {lambda}");
            // ∂E/∂x₁ = k_C C u = (2k/3)(3λ − 3) u = 2k(λ − 1) u.
            let g = s.gradient(&x);
            let u = (rest[1] - rest[0]) / 3.0;
            for i in 0..3 {
                assert!(close(g[3 + i], 2.0 * k * (lambda - 1.0) * u[i], 1e-14));
                assert!(close(g[i], -g[3 + i], 1e-14));
            }
        }
    }

    #[test]
    fn no_nan_when_coincident() {
        let rest = [Vector3::zeros(), Vector3::new(0.0, 1.0, 1.0)];
        let d = Distance::new(&rest).unwrap();
        let p = Vector3::new(0.3, 0.1, -0.2);
        for eps in [0.0, 1e-300, 1e-14, 1e-9] {
            let x = [p, p + Vector3::new(eps, 0.0, 0.0)];
            assert_no_nan(&d, &x, &format!("distance, ‖e‖ = {eps}"));
        }
        // Coincident: the cusp value with zero derivatives.
        let (e, g, h) = d.energy_gradient_hessian(&[p, p]);
        assert!(close(e, 2f64.sqrt(), 1e-15) && g.norm() == 0.0 && h.norm() == 0.0);
    }

    #[test]
    fn bad_input_is_rejected_with_typed_errors() {
        let p = Vector3::new(0.1, 0.2, 0.3);
        let nan = Vector3::new(f64::NAN, 0.0, 0.0);
        let inf = Vector3::new(0.0, f64::INFINITY, 0.0);
        assert!(is_degenerate(Distance::new(&[p, p])));
        assert!(is_non_finite(Distance::new(&[p, nan])));
        assert!(is_non_finite(Distance::new(&[inf, p])));
        let d = Distance::new(&[p, Vector3::zeros()]).unwrap();
        for k in [0.0, -1.0, f64::NAN, f64::INFINITY] {
            assert!(is_invalid(d.with_stiffness(k), "stiffness"), "k = {k}");
        }
    }
}

// ---------------------------------------------------------------------------
// Area
// ---------------------------------------------------------------------------

mod area {
    use super::*;

    /// A triangle whose smallest height is ≥ 0.1 of its longest edge.
    fn well_shaped(x: &[Vector3<f64>; 3]) -> bool {
        let longest = (0..3)
            .map(|i| (x[(i + 1) % 3] - x[i]).norm())
            .fold(0.0, f64::max);
        let twice_area = (x[1] - x[0]).cross(&(x[2] - x[0])).norm();
        longest > 0.1 && twice_area / longest >= 0.1 * longest
    }

    proptest! {
        #![proptest_config(config())]

        #[test]
        fn derivatives_invariance_and_rest_state(
            rest in proptest::array::uniform3(point()),
            x in proptest::array::uniform3(point()),
            k in stiffness(),
            (ax, ang, t) in (axis(), -PI..PI, point()),
        ) {
            prop_assume!(well_shaped(&rest) && well_shaped(&x));
            let s = Area::new(&rest).unwrap().with_stiffness(k).unwrap();
            check_constraint_stencil(&s, s.constraint_stiffness(), &x, &rest, k, (&ax, ang, &t))?;
        }
    }

    #[test]
    fn scaled_triangle_closed_form() {
        let rest = [
            Vector3::zeros(),
            Vector3::new(2.0, 0.0, 0.0),
            Vector3::new(0.5, 1.0, 0.0),
        ]; // Ā = 1
        let k = 3.0;
        let s = Area::new(&rest).unwrap().with_stiffness(k).unwrap();
        assert!((s.rest_area() - 1.0).abs() < 1e-15);
        for f in [0.5, 1.5, 3.0] {
            // In-plane uniform scaling by f (and a rotation out of plane): A = f².
            let x = rest.map(|p| rigid(&(p * f), &Vector3::new(1.0, 1.0, 0.0), 0.7, &Vector3::z()));
            let e = k * (1.0 - f * f) * (1.0 - f * f);
            assert!(close(s.energy(&x), e, 1e-13), "f = {f}");
            assert!(close(s.constraint(&x), f * f - 1.0, 1e-13));
        }
    }

    #[test]
    fn no_nan_when_collinear_or_coincident() {
        let rest = [Vector3::zeros(), Vector3::x(), Vector3::y()];
        let s = Area::new(&rest).unwrap();
        let cases = [
            (
                "collinear",
                [Vector3::zeros(), Vector3::x(), Vector3::x() * 2.0],
            ),
            (
                "nearly collinear",
                [Vector3::zeros(), Vector3::x(), Vector3::new(2.0, 1e-9, 0.0)],
            ),
            (
                "below threshold",
                [
                    Vector3::zeros(),
                    Vector3::x(),
                    Vector3::new(2.0, 1e-14, 0.0),
                ],
            ),
            (
                "two coincident",
                [Vector3::zeros(), Vector3::zeros(), Vector3::y()],
            ),
            ("all coincident", [Vector3::new(1.0, 2.0, 3.0); 3]),
        ];
        for (what, x) in cases {
            assert_no_nan(&s, &x, what);
        }
        let (e, g, h) = s.energy_gradient_hessian(&cases[0].1);
        assert!(close(e, 0.5, 1e-15) && g.norm() == 0.0 && h.norm() == 0.0);
    }

    #[test]
    fn bad_input_is_rejected_with_typed_errors() {
        let p = Vector3::new(0.1, 0.2, 0.3);
        let nan = Vector3::new(f64::NAN, 0.0, 0.0);
        let (x, y) = (Vector3::x(), Vector3::y());
        assert!(is_degenerate(Area::new(&[Vector3::zeros(), x, x * 3.0])));
        assert!(is_degenerate(Area::new(&[p, p, y])));
        assert!(is_degenerate(Area::new(&[p; 3])));
        assert!(is_non_finite(Area::new(&[Vector3::zeros(), x, nan])));
        assert!(is_invalid(
            Area::new(&[Vector3::zeros(), x, y])
                .unwrap()
                .with_stiffness(-2.0),
            "stiffness"
        ));
    }
}

// ---------------------------------------------------------------------------
// Dihedral bending
// ---------------------------------------------------------------------------

mod dihedral_bending {
    use super::*;

    /// Distance from x2 to the line through x0, x1, relative to ‖x1 − x0‖.
    fn relative_height(x0: &Vector3<f64>, x1: &Vector3<f64>, x2: &Vector3<f64>) -> f64 {
        let e = x1 - x0;
        (e.cross(&(x2 - x0))).norm() / e.norm_squared()
    }

    /// A hinge with edge ≥ 0.2 and both wing heights ≥ 0.1 of the edge.
    fn well_shaped_hinge(x: &[Vector3<f64>; 4]) -> bool {
        (x[1] - x[0]).norm() >= 0.2
            && relative_height(&x[0], &x[1], &x[2]) >= 0.1
            && relative_height(&x[0], &x[1], &x[3]) >= 0.1
    }

    /// A flat hinge: edge (0,0,0)–(L,0,0), wings at heights h0, h1 in the plane.
    fn flat_hinge(l: f64, h0: f64, h1: f64) -> [Vector3<f64>; 4] {
        [
            Vector3::zeros(),
            Vector3::new(l, 0.0, 0.0),
            Vector3::new(0.3 * l, h0, 0.0),
            Vector3::new(0.6 * l, -h1, 0.0),
        ]
    }

    /// Rotates wing x₃ about the shared edge (the x axis) by `phi`; positive
    /// `phi` moves it to −z, away from the normals (+z).
    fn fold(x: &[Vector3<f64>; 4], phi: f64) -> [Vector3<f64>; 4] {
        let r = Rotation3::from_axis_angle(&Vector3::x_axis(), phi);
        [x[0], x[1], x[2], r * x[3]]
    }

    proptest! {
        #![proptest_config(config())]

        #[test]
        fn derivatives_invariance_and_rest_state(
            rest in proptest::array::uniform4(point()),
            x in proptest::array::uniform4(point()),
            k in stiffness(),
            (ax, ang, t) in (axis(), -PI..PI, point()),
        ) {
            prop_assume!(well_shaped_hinge(&rest) && well_shaped_hinge(&x));
            let s = DihedralBending::new(&rest).unwrap().with_stiffness(k).unwrap();
            // Away from the kink at the opposite fold θ = θ̄ ± π.
            prop_assume!(s.constraint(&x).abs() < PI - 1e-3);
            check_constraint_stencil(&s, s.constraint_stiffness(), &x, &rest, k, (&ax, ang, &t))?;
            // ∇C against AD of the generic `constraint`.
            let (_, gc) = s.constraint_gradient(&x);
            let (_, gc_ad) = num_dual::gradient(|q| s.constraint(&unflatten(&q)), &flatten::<f64, 4, 12>(&x));
            prop_assert!(rel_err(gc.iter(), gc_ad.iter()) <= 1e-10);
        }
    }

    #[test]
    fn folded_hinge_closed_form() {
        let (l, h0, h1) = (1.5, 0.8, 1.2);
        let rest = flat_hinge(l, h0, h1);
        let k = 0.7;
        let s = DihedralBending::new(&rest)
            .unwrap()
            .with_stiffness(k)
            .unwrap();
        assert_eq!(s.rest_angle(), 0.0);
        // ‖ē‖/h̄ₑ = 3‖ē‖²/(Ā₀ + Ā₁), Āᵢ = L hᵢ / 2.
        let weight = 3.0 * l * l / (0.5 * l * h0 + 0.5 * l * h1);
        assert!(close(s.weight(), weight, 1e-14));
        for phi in [0.1, -0.1, 1.0, -1.0, 2.5, -2.5, 3.1, -3.1] {
            let x = fold(&rest, phi);
            assert!(
                close(s.angle(&x), phi, 1e-13),
                "φ = {phi}: θ = {}",
                s.angle(&x)
            );
            assert!(
                close(s.energy(&x), k * phi * phi * weight, 1e-13),
                "φ = {phi}"
            );
        }
        // Folding x₂ instead gives the same angle (rotating the wing of n₀ by
        // −φ about the edge moves it away from the normals too).
        let r = Rotation3::from_axis_angle(&Vector3::x_axis(), -0.4);
        let x = [rest[0], rest[1], r * rest[2], rest[3]];
        assert!(close(s.angle(&x), 0.4, 1e-13));
    }

    #[test]
    fn distinguishes_fold_direction() {
        let rest = fold(&flat_hinge(1.0, 1.0, 1.0), 0.6); // θ̄ = +0.6
        let s = DihedralBending::new(&rest).unwrap();
        assert!(close(s.rest_angle(), 0.6, 1e-13));
        let w = s.weight();
        // The same fold the other way has the same unsigned angle but
        // C = −1.2, so energy k (2 · 0.6)² w; the lecture's unsigned θ would say 0.
        let other_way = fold(&flat_hinge(1.0, 1.0, 1.0), -0.6);
        assert!(close(s.energy(&other_way), 1.2 * 1.2 * w, 1e-13));
        assert!(s.energy(&rest).abs() < 1e-24);
        // Through flat the energy is smooth: E(θ) = k (θ − 0.6)² w.
        for phi in [-0.01, 0.0, 0.01] {
            let x = fold(&flat_hinge(1.0, 1.0, 1.0), phi);
            assert!(close(s.energy(&x), (phi - 0.6) * (phi - 0.6) * w, 1e-12));
            let g = s.gradient(&x);
            // ∂E/∂x₃ = k_C C ∂θ/∂x₃, ∂θ/∂x₃ = −‖e‖/‖n₁‖² n₁ (|∂θ/∂x₃| = 1/h₁ = 1).
            let c = phi - 0.6;
            let kc = s.constraint_stiffness();
            assert!(close(g.fixed_rows::<3>(9).norm(), kc * c.abs(), 1e-12));
        }
    }

    #[test]
    fn wraps_at_the_opposite_fold() {
        // Rest fold 3.0 rad; deformed fold −3.0 rad is only 2π − 6 rad away.
        let rest = fold(&flat_hinge(1.0, 1.0, 1.0), 3.0);
        let s = DihedralBending::new(&rest).unwrap();
        let x = fold(&flat_hinge(1.0, 1.0, 1.0), -3.0);
        let c = 2.0 * PI - 6.0;
        assert!(close(s.constraint(&x), c, 1e-12));
        assert!(close(s.energy(&x), c * c * s.weight(), 1e-12));
        assert_ok(check_derivatives_with(&s, &x, 1.0, Some(1.0)));
    }

    #[test]
    fn no_nan_at_flat_folded_and_degenerate_hinges() {
        let flat = flat_hinge(1.0, 0.7, 0.9);
        let folded_rest = fold(&flat, 0.8);
        for s in [
            DihedralBending::new(&flat).unwrap(),
            DihedralBending::new(&folded_rest).unwrap(),
            DihedralBending::new(&flat)
                .unwrap()
                .with_rest_angle(-2.0)
                .unwrap(),
        ] {
            // Exactly flat, folded both ways, nearly fully folded both ways.
            for phi in [0.0, 1e-300, -1e-300, 0.5, -0.5, PI - 1e-9, -(PI - 1e-9), PI] {
                let x = fold(&flat, phi);
                assert_no_nan(&s, &x, &format!("fold {phi}"));
                if phi.abs() < PI - 1e-6 {
                    assert_ok(check_derivatives_with(&s, &x, 1.0, Some(1.0)));
                }
            }
            // Nearly collinear wing (above the 1e-12 collapse threshold) ...
            for h in [1e-6, 1e-9, 1e-11] {
                let mut x = flat;
                x[2] = Vector3::new(0.3, h, 0.2 * h);
                assert_no_nan(&s, &x, &format!("wing height {h}"));
            }
            // ... exactly collinear, below the threshold, and coincident points.
            let mut cases = Vec::new();
            let mut x = flat;
            x[2] = Vector3::new(0.3, 0.0, 0.0);
            cases.push(("collinear wing", x));
            let mut x = flat;
            x[3] = Vector3::new(0.5, -1e-14, 0.0);
            cases.push(("wing below threshold", x));
            let mut x = flat;
            x[1] = x[0];
            cases.push(("collapsed edge", x));
            let mut x = flat;
            x[2] = x[0];
            cases.push(("wing on edge vertex", x));
            cases.push(("all coincident", [Vector3::new(0.1, 0.2, 0.3); 4]));
            for (what, x) in cases {
                assert_no_nan(&s, &x, what);
                // Documented value: no bending.
                let (e, g, h) = s.energy_gradient_hessian(&x);
                assert_eq!((e, g.norm(), h.norm()), (0.0, 0.0, 0.0), "{what}");
                assert_eq!(s.constraint(&x), 0.0);
            }
        }
    }

    #[test]
    fn bad_input_is_rejected_with_typed_errors() {
        let inf = Vector3::new(0.0, f64::INFINITY, 0.0);
        let hinge = flat_hinge(1.0, 1.0, 1.0);
        let mut collinear = hinge;
        collinear[2] = Vector3::new(2.0, 0.0, 0.0);
        assert!(is_degenerate(DihedralBending::new(&collinear)));
        let mut collinear = hinge;
        collinear[3] = Vector3::new(0.5, 1e-14, 0.0);
        assert!(is_degenerate(DihedralBending::new(&collinear)));
        let mut no_edge = hinge;
        no_edge[1] = no_edge[0];
        assert!(is_degenerate(DihedralBending::new(&no_edge)));
        let mut bad = hinge;
        bad[3] = inf;
        assert!(is_non_finite(DihedralBending::new(&bad)));
        let b = DihedralBending::new(&hinge).unwrap();
        assert!(is_invalid(b.with_stiffness(0.0), "stiffness"));
        for t in [4.0, -3.2, f64::NAN] {
            assert!(is_invalid(b.with_rest_angle(t), "rest_angle"), "θ̄ = {t}");
        }
        assert!(b.with_rest_angle(PI).is_ok() && b.with_rest_angle(-PI).is_ok());
    }
}

// ---------------------------------------------------------------------------
// Spring
// ---------------------------------------------------------------------------

mod spring {
    use super::*;

    proptest! {
        #![proptest_config(config())]

        #[test]
        fn derivatives_invariance_and_rest_state(
            rest in proptest::array::uniform2(point()),
            x in proptest::array::uniform2(point()),
            k in stiffness(),
            explicit in prop::option::of(0.0..2.0f64),
            (ax, ang, t) in (axis(), -PI..PI, point()),
        ) {
            prop_assume!((x[1] - x[0]).norm() > 0.05);
            let mut s = Spring::new(&rest).unwrap().with_stiffness(k).unwrap();
            if let Some(l) = explicit {
                s = s.with_rest_length(l).unwrap();
            }
            check_derivatives(&s, &x, 1.0)?;
            let (e, g, _) = s.energy_gradient_hessian(&x);
            check_invariance(&x, &g)?;
            let c = s.constraint(&x);
            prop_assert!(close(e, 0.5 * k * c * c, 1e-12));
            let (_, gc) = s.constraint_gradient(&x);
            prop_assert!(rel_err((gc * (k * c)).iter(), g.iter()) <= 1e-12);
            // A rest state: the spring at its rest length along some direction.
            let dir = (rest[1] - rest[0]).try_normalize(1e-3).unwrap_or(Vector3::x());
            let at_rest = [rest[0], rest[0] + dir * s.rest_length()];
            check_rest(&s, &at_rest, k)?;
            check_rest(&s, &at_rest.map(|p| rigid(&p, &ax, ang, &t)), k)?;
        }
    }

    #[test]
    fn closed_forms() {
        let rest = [Vector3::zeros(), Vector3::new(0.0, 0.0, 2.0)];
        let s = Spring::new(&rest).unwrap().with_stiffness(4.0).unwrap();
        assert_eq!(s.rest_length(), 2.0);
        let x = [Vector3::zeros(), Vector3::new(0.0, 0.0, 3.0)];
        assert!(close(s.energy(&x), 0.5 * 4.0 * 1.0, 1e-15));
        assert!(close(s.gradient(&x)[5], 4.0, 1e-15));
        // Transverse stiffness k (1 − L/‖e‖), axial k.
        let h = s.hessian(&x);
        assert!(close(h[(5, 5)], 4.0, 1e-14));
        assert!(close(h[(3, 3)], 4.0 * (1.0 - 2.0 / 3.0), 1e-14));
        // Explicit rest length, zero-length spring.
        let s0 = s.with_rest_length(0.0).unwrap();
        let x = [Vector3::new(1.0, 1.0, 1.0), Vector3::new(2.0, 3.0, 1.0)];
        assert!(close(s0.energy(&x), 0.5 * 4.0 * 5.0, 1e-15));
        let h = s0.hessian(&x);
        assert!(close(h[(0, 0)], 4.0, 1e-15) && close(h[(0, 3)], -4.0, 1e-15));
        assert!(h[(0, 1)] == 0.0);
        let s3 = s.with_rest_length(3.0).unwrap();
        assert!(close(
            s3.energy(&[Vector3::zeros(), Vector3::new(0.0, 0.0, 1.0)]),
            0.5 * 4.0 * 4.0,
            1e-15
        ));
    }

    #[test]
    fn no_nan_when_coincident() {
        let rest = [Vector3::zeros(), Vector3::new(0.0, 1.0, 1.0)];
        let sp = Spring::new(&rest).unwrap();
        let sp0 = sp.with_rest_length(0.0).unwrap();
        let p = Vector3::new(0.3, 0.1, -0.2);
        for eps in [0.0, 1e-300, 1e-14, 1e-9] {
            let x = [p, p + Vector3::new(eps, 0.0, 0.0)];
            assert_no_nan(&sp, &x, &format!("spring, ‖e‖ = {eps}"));
            assert_no_nan(&sp0, &x, &format!("zero-length spring, ‖e‖ = {eps}"));
        }
        // Coincident: the cusp value with zero derivatives.
        let x = [p, p];
        let l = 2f64.sqrt();
        let (e, g, h) = sp.energy_gradient_hessian(&x);
        assert!(close(e, 0.5 * l * l, 1e-15) && g.norm() == 0.0 && h.norm() == 0.0);
        // The zero-length spring is smooth there: H = k [[I, −I], [−I, I]].
        let (e, g, h) = sp0.energy_gradient_hessian(&x);
        assert!(e == 0.0 && g.norm() == 0.0 && close(h[(0, 0)], 1.0, 0.0));
        assert_ok(check_derivatives_with(&sp0, &x, 1.0, Some(1.0)));
    }

    #[test]
    fn bad_input_is_rejected_with_typed_errors() {
        // Zero rest length is allowed, negative or non-finite is not.
        let p = Vector3::new(0.1, 0.2, 0.3);
        let nan = Vector3::new(f64::NAN, 0.0, 0.0);
        assert!(Spring::new(&[p, p]).is_ok());
        assert!(is_non_finite(Spring::new(&[p, nan])));
        let s = Spring::new(&[p, Vector3::zeros()]).unwrap();
        for l in [-1e-3, f64::NAN, f64::INFINITY] {
            assert!(is_invalid(s.with_rest_length(l), "rest_length"));
        }
        assert!(is_invalid(s.with_stiffness(f64::NAN), "stiffness"));
    }
}

// ---------------------------------------------------------------------------
// Volume preservation
// ---------------------------------------------------------------------------

mod volume_preservation {
    use super::*;

    fn well_shaped_tet(x: &[Vector3<f64>; 4]) -> bool {
        let longest = (0..4)
            .flat_map(|a| (a + 1..4).map(move |b| (x[b] - x[a]).norm()))
            .fold(0.0, f64::max);
        let v6 = (x[1] - x[0]).dot(&(x[2] - x[0]).cross(&(x[3] - x[0])));
        longest > 0.1 && v6.abs() >= 0.05 * longest.powi(3)
    }

    proptest! {
        #![proptest_config(config())]

        #[test]
        fn derivatives_invariance_and_rest_state(
            rest in proptest::array::uniform4(point()),
            x in proptest::array::uniform4(point()),
            k in stiffness(),
            (ax, ang, t) in (axis(), -PI..PI, point()),
        ) {
            prop_assume!(well_shaped_tet(&rest));
            let s = VolumePreservation::new(&rest).unwrap().with_stiffness(k).unwrap();
            check_constraint_stencil(&s, s.constraint_stiffness(), &x, &rest, k, (&ax, ang, &t))?;
        }
    }

    #[test]
    fn closed_forms() {
        let rest = [
            Vector3::zeros(),
            Vector3::x() * 2.0,
            Vector3::y(),
            Vector3::z() * 3.0,
        ]; // V̄ = 1
        let s = VolumePreservation::new(&rest)
            .unwrap()
            .with_stiffness(2.0)
            .unwrap();
        assert!(close(s.rest_volume(), 1.0, 1e-15));
        for f in [0.5, 1.1, 2.0] {
            let x =
                rest.map(|p| rigid(&(p * f), &Vector3::new(1.0, -2.0, 0.5), 1.3, &Vector3::y()));
            let v = f * f * f;
            assert!(
                close(s.energy(&x), 2.0 * (v - 1.0) * (v - 1.0), 1e-13),
                "f = {f}"
            );
        }
        // Inverted (mirrored): V = −V̄, E = 4k|V̄|.
        let mirrored = rest.map(|p| Vector3::new(-p.x, p.y, p.z));
        assert!(close(s.energy(&mirrored), 8.0, 1e-14));
        // A negatively oriented rest tet is accepted and at rest.
        let neg = VolumePreservation::new(&mirrored).unwrap();
        assert!(close(neg.rest_volume(), -1.0, 1e-15));
        assert!(neg.energy(&mirrored).abs() < 1e-30);
        assert!(close(neg.energy(&rest), 4.0, 1e-14));
    }

    #[test]
    fn no_nan_at_degenerate_states() {
        let rest = [Vector3::zeros(), Vector3::x(), Vector3::y(), Vector3::z()];
        let v = VolumePreservation::new(&rest).unwrap();
        assert_no_nan(
            &v,
            &[
                Vector3::zeros(),
                Vector3::x(),
                Vector3::y(),
                Vector3::x() + Vector3::y(),
            ],
            "flat tet",
        );
        assert_no_nan(&v, &[Vector3::new(1.0, 1.0, 1.0); 4], "coincident tet");
    }

    #[test]
    fn bad_input_is_rejected_with_typed_errors() {
        let p = Vector3::new(0.1, 0.2, 0.3);
        let nan = Vector3::new(f64::NAN, 0.0, 0.0);
        let (x, y) = (Vector3::x(), Vector3::y());
        let flat = [Vector3::zeros(), x, y, x + y * 2.0];
        assert!(is_degenerate(VolumePreservation::new(&flat)));
        assert!(is_degenerate(VolumePreservation::new(&[p; 4])));
        assert!(is_non_finite(VolumePreservation::new(&[
            Vector3::zeros(),
            x,
            y,
            nan
        ])));
        let tet = VolumePreservation::new(&[Vector3::zeros(), x, y, Vector3::z()]).unwrap();
        assert!(is_invalid(tet.with_stiffness(0.0), "stiffness"));
    }
}

// ---------------------------------------------------------------------------
// Anchor
// ---------------------------------------------------------------------------

mod anchor {
    use super::*;

    proptest! {
        #![proptest_config(config())]

        #[test]
        fn derivatives_closed_form_and_rest_state(p in point(), x in point(), k in stiffness()) {
            let s = Anchor::new(p).unwrap().with_stiffness(k).unwrap();
            check_derivatives(&s, &[x], 1.0)?;
            let (e, g, h) = s.energy_gradient_hessian(&[x]);
            prop_assert!(close(e, 0.5 * k * (x - p).norm_squared(), 1e-12));
            prop_assert!(rel_err(g.iter(), ((x - p) * k).iter()) <= 1e-14);
            prop_assert!(rel_err(h.iter(), (Matrix3::identity() * k).iter()) == 0.0);
            check_rest(&s, &[p], k)?;
        }
    }

    #[test]
    fn closed_form_and_set_target() {
        let mut a = Anchor::new(Vector3::new(1.0, 2.0, 3.0))
            .unwrap()
            .with_stiffness(5.0)
            .unwrap();
        let x = [Vector3::new(1.0, 2.0, 5.0)];
        assert!(close(a.energy(&x), 0.5 * 5.0 * 4.0, 1e-15));
        assert_eq!(a.gradient(&x), Vector3::new(0.0, 0.0, 10.0));
        a.set_target(Vector3::new(1.0, 2.0, 5.0)).unwrap();
        assert_eq!(a.energy(&x), 0.0);
        assert_eq!(a.gradient(&x), Vector3::zeros());
        assert_eq!(a.hessian(&x), Matrix3::identity() * 5.0);
    }

    #[test]
    fn no_nan_at_the_target() {
        let a = Anchor::new(Vector3::x()).unwrap();
        assert_no_nan(&a, &[Vector3::x()], "anchor at target");
    }

    #[test]
    fn bad_input_is_rejected_with_typed_errors() {
        let p = Vector3::new(0.1, 0.2, 0.3);
        let nan = Vector3::new(f64::NAN, 0.0, 0.0);
        let inf = Vector3::new(0.0, f64::INFINITY, 0.0);
        assert!(is_non_finite(Anchor::new(nan)));
        let mut a = Anchor::new(p).unwrap();
        assert!(is_non_finite(a.set_target(inf)));
        assert_eq!(
            a.target(),
            p,
            "a rejected target leaves the anchor unchanged"
        );
        assert!(is_invalid(a.with_stiffness(-1.0), "stiffness"));
    }
}

// ---------------------------------------------------------------------------
// Half-space barrier
// ---------------------------------------------------------------------------

mod half_space_barrier {
    use super::*;

    proptest! {
        #![proptest_config(config())]

        #[test]
        fn derivatives_and_convexity_near_the_plane(
            n in axis(),
            o in -1.0..1.0f64,
            d_hat in (-2.0..0.0f64).prop_map(|p| 10f64.powf(p)),
            rel_d in 0.01..1.5f64,
            tangential in point(),
            k in stiffness(),
        ) {
            let s = HalfSpaceBarrier::new(n, o, d_hat).unwrap().with_stiffness(k).unwrap();
            let (nu, ou) = (s.normal(), s.offset());
            prop_assert!((nu.norm() - 1.0).abs() < 1e-15);
            let d = rel_d * d_hat;
            let x = nu * (ou + d) + (tangential - nu * nu.dot(&tangential));
            prop_assert!((s.distance(&x) - d).abs() <= 1e-12);
            check_derivatives(&s, &[x], d_hat.min(d))?;
            let (e, _, h) = s.energy_gradient_hessian(&[x]);
            prop_assert!(e >= 0.0);
            let lo = eigenvalues(&h).into_iter().fold(f64::INFINITY, f64::min);
            prop_assert!(lo >= -1e-9 * max_abs(h.iter()), "barrier Hessian not PSD: {lo:e}");
            // Beyond d̂ ("rest"): exactly zero.
            let far = x + nu * d_hat * 1.5;
            check_rest(&s, &[far], k)?;
        }
    }

    #[test]
    fn closed_form_at_known_distance() {
        // Plane z ≥ 1 given with a non-unit normal: 2z ≥ 2.
        let s = HalfSpaceBarrier::new(Vector3::new(0.0, 0.0, 2.0), 2.0, 0.5)
            .unwrap()
            .with_stiffness(10.0)
            .unwrap();
        assert_eq!(s.normal(), Vector3::z());
        assert_eq!(s.offset(), 1.0);
        let (k, dh) = (10.0f64, 0.5f64);
        for d in [0.01f64, 0.1, 0.25, 0.49] {
            let x = [Vector3::new(0.3, -0.2, 1.0 + d)];
            let b = -k * (d - dh) * (d - dh) * (d / dh).ln();
            let b1 = -k * (2.0 * (d - dh) * (d / dh).ln() + (d - dh) * (d - dh) / d);
            let b2 =
                -k * (2.0 * (d / dh).ln() + 4.0 * (d - dh) / d - (d - dh) * (d - dh) / (d * d));
            let (e, g, h) = s.energy_gradient_hessian(&x);
            assert!(close(e, b, 1e-13), "d = {d}");
            assert!(close(g[2], b1, 1e-13) && g[0] == 0.0 && g[1] == 0.0);
            assert!(close(h[(2, 2)], b2, 1e-13) && h[(0, 0)] == 0.0);
            assert!(g[2] < 0.0, "pushes out of the ground");
        }
        // Zero beyond d̂, C² at d̂.
        let at = |d: f64| s.energy_gradient_hessian(&[Vector3::new(0.0, 0.0, 1.0 + d)]);
        assert_eq!(at(0.5), (0.0, Vector3::zeros(), Matrix3::zeros()));
        assert_eq!(at(0.7).0, 0.0);
        let (e, g, h) = at(0.5 - 1e-7);
        assert!(e < 1e-12 && g.norm() < 1e-5 && h.norm() < 1e-4);
        // Inadmissible at and below the plane.
        for d in [0.0, -0.1, -5.0] {
            let (e, g, h) = at(d);
            assert_eq!(e, f64::INFINITY);
            assert_eq!(g, Vector3::zeros());
            assert_eq!(h, Matrix3::zeros());
            assert_eq!(s.energy(&[Vector3::new(0.0, 0.0, 1.0 + d)]), f64::INFINITY);
        }
    }

    #[test]
    fn no_nan_near_and_below_the_plane() {
        let b = HalfSpaceBarrier::new(Vector3::y(), 0.0, 1e-3).unwrap();
        for d in [0.0, -1.0, 1e-300, 1e-200, 1e-160, 1e-12, 1e-3, 1.0] {
            assert_no_nan(
                &b,
                &[Vector3::new(0.0, d, 0.0)],
                &format!("barrier at d = {d}"),
            );
        }
        // d so small that b″ overflows: reported as penetrated.
        assert_eq!(b.energy(&[Vector3::new(0.0, 1e-300, 0.0)]), f64::INFINITY);
    }

    #[test]
    fn bad_input_is_rejected_with_typed_errors() {
        let nan = Vector3::new(f64::NAN, 0.0, 0.0);
        let y = Vector3::y();
        assert!(is_invalid(
            HalfSpaceBarrier::new(Vector3::zeros(), 0.0, 0.1),
            "normal"
        ));
        assert!(is_non_finite(HalfSpaceBarrier::new(nan, 0.0, 0.1)));
        assert!(is_non_finite(HalfSpaceBarrier::new(y, f64::NAN, 0.1)));
        for dh in [0.0, -0.1, f64::NAN, f64::INFINITY] {
            assert!(
                is_invalid(HalfSpaceBarrier::new(y, 0.0, dh), "d_hat"),
                "d̂ = {dh}"
            );
        }
        let g = HalfSpaceBarrier::new(y, 0.0, 0.1).unwrap();
        assert!(is_invalid(g.with_stiffness(0.0), "stiffness"));
    }
}
