//! `ergon::check`: every built-in passes, planted bugs fail with a report
//! that names the wrong entry, and bad energies are reported, not panicked on.

use ergon::Tri3;
use ergon::check::{self, Options, Report, Status};
use ergon::energies::{
    Arap, Corotated, LinearElastic, MooneyRivlin, NeoHookean, StVK, StableNeoHookean,
};
use ergon::prelude::*;
use ergon::stencil::flatten;

fn lame() -> Lame {
    Lame::from_young_poisson(1e5, 0.3).unwrap()
}

/// Deformation gradients in 3D: rest, stretch + shear, compression + rotation.
fn gradients_3d() -> [Matrix3<f64>; 3] {
    let (c, s) = (0.6f64.cos(), 0.6f64.sin());
    let rot = Matrix3::new(c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0);
    [
        Matrix3::identity(),
        Matrix3::new(1.2, 0.15, -0.05, 0.1, 0.95, 0.2, 0.0, -0.1, 1.1),
        rot * Matrix3::new(0.8, 0.05, 0.0, 0.0, 0.7, 0.1, 0.02, 0.0, 0.9),
    ]
}

fn gradients_2d() -> [Matrix2<f64>; 3] {
    let (c, s) = (0.6f64.cos(), 0.6f64.sin());
    [
        Matrix2::identity(),
        Matrix2::new(1.2, 0.15, 0.1, 0.95),
        Matrix2::new(c, -s, s, c) * Matrix2::new(0.8, 0.05, 0.0, 0.7),
    ]
}

fn tet_rest() -> [Vector3<f64>; 4] {
    [Vector3::zeros(), Vector3::x(), Vector3::y(), Vector3::z()]
}

/// A deformed tet: x = A X + t plus a per-vertex perturbation.
fn tet_deformed() -> [Vector3<f64>; 4] {
    let a = Matrix3::new(1.1, 0.1, 0.0, -0.05, 0.9, 0.1, 0.0, 0.05, 1.05);
    let t = Vector3::new(3.0, -2.0, 0.5);
    let noise = [
        Vector3::new(0.01, -0.02, 0.0),
        Vector3::new(0.0, 0.03, -0.01),
        Vector3::new(-0.02, 0.0, 0.02),
        Vector3::new(0.01, 0.01, -0.03),
    ];
    let rest = tet_rest();
    std::array::from_fn(|i| a * rest[i] + t + noise[i])
}

fn tri_rest() -> [Vector2<f64>; 3] {
    [Vector2::zeros(), Vector2::x(), Vector2::y()]
}

fn tri_deformed() -> [Vector2<f64>; 3] {
    [
        Vector2::new(1.0, 2.0),
        Vector2::new(2.15, 2.1),
        Vector2::new(0.9, 2.95),
    ]
}

fn check_material<M: EnergyDensity + Clone>(m: &M) {
    for f in gradients_3d() {
        let r = check::density(m, &f);
        println!("{r}");
        r.assert();
        for t in [&r.gradient_taylor, &r.hessian_taylor] {
            if let Some(o) = t.observed_order {
                assert!(o > 1.8, "{r:#}");
            }
        }
    }
    for f in gradients_2d() {
        check::density(m, &f).assert();
    }
    let tet = Tet4::new(&tet_rest(), m.clone()).unwrap();
    let r = check::stencil(&tet, &tet_deformed());
    println!("{r}");
    r.assert();
    check::stencil(&tet, &tet_rest()).assert();
    let tri = Tri3::new(&tri_rest(), m.clone()).unwrap();
    let r = check::tri3(&tri, &tri_deformed());
    println!("{r}");
    r.assert();
    check::tri3(&tri, &tri_rest()).assert();
}

#[test]
fn every_builtin_material_passes_in_2d_3d_tet4_and_tri3() {
    check_material(&LinearElastic::new(lame()));
    check_material(&StVK::new(lame()));
    check_material(&Corotated::new(lame()));
    check_material(&NeoHookean::new(lame()));
    check_material(&StableNeoHookean::new(lame()).unwrap());
    check_material(&Arap::new(lame()));
    check_material(&MooneyRivlin::from_lame(lame(), 0.3).unwrap());
}

/// Uniform in [lo, hi) from a SplitMix64 state.
fn uniform(state: &mut u64, lo: f64, hi: f64) -> f64 {
    *state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
    let mut z = *state;
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^= z >> 31;
    lo + (hi - lo) * ((z >> 11) as f64 / (1u64 << 53) as f64)
}

/// F = R₁ diag(σ) R₂ with random rotations and σ ∈ [0.5, 1.6).
fn random_gradient(state: &mut u64) -> Matrix3<f64> {
    let mut rotation = || {
        let axis = Vector3::from_fn(|_, _| uniform(state, -2.0, 2.0));
        nalgebra::Rotation3::from_scaled_axis(axis).into_inner()
    };
    let (r1, r2) = (rotation(), rotation());
    let sigma = Matrix3::from_diagonal(&Vector3::from_fn(|_, _| uniform(state, 0.5, 1.6)));
    r1 * sigma * r2
}

fn random_gradient_2d(state: &mut u64) -> Matrix2<f64> {
    let mut rotation = || nalgebra::Rotation2::new(uniform(state, -3.0, 3.0)).into_inner();
    let (r1, r2) = (rotation(), rotation());
    let sigma = Matrix2::from_diagonal(&Vector2::from_fn(|_, _| uniform(state, 0.5, 1.6)));
    r1 * sigma * r2
}

fn random_states_pass<M: EnergyDensity>(m: &M, seed: u64) {
    let mut state = seed;
    for _ in 0..10 {
        check::density(m, &random_gradient(&mut state)).assert();
        check::density(m, &random_gradient_2d(&mut state)).assert();
    }
}

#[test]
fn every_builtin_material_passes_at_random_deformations() {
    random_states_pass(&LinearElastic::new(lame()), 1);
    random_states_pass(&StVK::new(lame()), 2);
    random_states_pass(&Corotated::new(lame()), 3);
    random_states_pass(&NeoHookean::new(lame()), 4);
    random_states_pass(&StableNeoHookean::new(lame()).unwrap(), 5);
    random_states_pass(&Arap::new(lame()), 6);
}

#[test]
fn a_stencil_far_from_the_origin_is_not_judged_on_round_off() {
    let tet = Tet4::new(&tet_rest(), NeoHookean::new(lame())).unwrap();
    let offset = Vector3::new(1e3, -2e3, 5e2);
    let x = tet_deformed().map(|p| p + offset);
    let r = check::stencil(&tet, &x);
    r.assert();
    println!("{r:#}");
}

#[test]
fn correct_derivatives_show_second_order_taylor_remainders() {
    let f = gradients_3d()[1];
    let r = check::density(&NeoHookean::new(lame()), &f);
    r.assert();
    for t in [&r.gradient_taylor, &r.hessian_taylor] {
        let o = t.observed_order.expect("measurable");
        assert!((o - 2.0).abs() < 0.05, "{r:#}");
        assert_eq!(t.steps.len(), Options::default().epsilons.len());
    }
    // At this accuracy the hand-coded closed forms match AD to round-off.
    assert!(r.gradient.ad.error.unwrap() < 1e-13, "{r:#}");
    assert!(r.hessian.ad.error.unwrap() < 1e-13, "{r:#}");
}

// ---------------------------------------------------------------------------
// Planted bug 1: a density whose P drops the factor J of ∂J/∂F = J F⁻ᵀ.
// ---------------------------------------------------------------------------

/// ψ = μ/2 (I₁ − D) + λ/2 (J − 1)²; `buggy` uses F⁻ᵀ instead of cof F = J F⁻ᵀ.
#[derive(Clone)]
struct VolumeSpring {
    mu: f64,
    lambda: f64,
    buggy: bool,
}

impl VolumeSpring {
    fn correct_p<const D: usize>(&self, f: &SMatrix<f64, D, D>) -> SMatrix<f64, D, D> {
        f * self.mu + cofactor(f) * (self.lambda * (det(f) - 1.0))
    }
}

impl EnergyDensity for VolumeSpring {
    fn psi<T: Real, const D: usize>(&self, f: &SMatrix<T, D, D>) -> T {
        let dj = det(f) - 1.0;
        (first_invariant(f) - D as f64) * (0.5 * self.mu) + dj * dj * (0.5 * self.lambda)
    }

    /// A hand-coded P (the energy and the tangent by AD).
    fn evaluate<const D: usize, const DD: usize>(
        &self,
        f: &SMatrix<f64, D, D>,
        need: Need,
    ) -> DensityEvaluation<D, DD> {
        if need != Need::Gradient {
            return ergon::ad::evaluate(self, f, need);
        }
        let p = if self.buggy {
            let f_inv_t = inverse(f).unwrap().transpose();
            f * self.mu + f_inv_t * (self.lambda * (det(f) - 1.0))
        } else {
            self.correct_p(f)
        };
        Evaluation::with_gradient(self.psi(f), p)
    }
}

fn argmax_abs(v: impl Iterator<Item = f64>) -> usize {
    v.enumerate()
        .fold((0, -1.0), |(bi, bv), (i, x)| {
            if x.abs() > bv { (i, x.abs()) } else { (bi, bv) }
        })
        .0
}

#[test]
fn dropped_chain_rule_factor_in_p_fails_and_names_the_entry() {
    let ok = VolumeSpring {
        mu: 1.0,
        lambda: 10.0,
        buggy: false,
    };
    let bug = VolumeSpring { buggy: true, ..ok };
    let f = gradients_3d()[1];
    check::density(&ok, &f).assert();

    let r = check::density(&bug, &f);
    assert!(!r.passed());
    assert_eq!(r.status, Status::Failed);
    // The worst entry is where the buggy P differs most from the true P.
    let p_bug = bug.first_piola(&f);
    let p_true = ok.correct_p(&f);
    let k = argmax_abs((p_bug - p_true).iter().copied());
    let (i, j) = (k % 3, k / 3);
    let w = r.gradient.ad.worst.as_ref().unwrap();
    assert_eq!((w.row, w.col), (k, None));
    assert_eq!(w.name, format!("P[({i},{j})]"));
    assert_eq!(w.provided, p_bug[(i, j)]);
    assert!((w.ad - p_true[(i, j)]).abs() < 1e-12 * p_true.norm());
    let fd = w.fd.unwrap();
    assert!((fd - p_true[(i, j)]).abs() < 1e-6 * p_true.norm());
    // FD catches it too, and the Taylor test sees first order.
    assert!(!r.gradient.fd.within(Options::default().fd_tolerance));
    let order = r.gradient_taylor.observed_order.unwrap();
    assert!(order < 1.2, "{r:#}");
    assert!(!r.gradient_taylor.passed);
    // The printed report says which entry, with the three values.
    let text = r.to_string();
    println!("{text}");
    assert!(text.contains("FAILED"));
    assert!(text.contains(&format!("P[({i},{j})]: provided")));
    assert!(text.contains("AD") && text.contains("FD"));
    assert!(text.contains("gradient vs AD"));

    // 2D: same bug, same verdict.
    let r2 = check::density(&bug, &gradients_2d()[1]);
    assert!(!r2.passed());
    assert!(r2.gradient.ad.worst.unwrap().name.starts_with("P[("));
}

#[test]
fn a_material_bug_is_reported_per_vertex_coordinate_through_tet4_and_tri3() {
    let bug = VolumeSpring {
        mu: 1.0,
        lambda: 10.0,
        buggy: true,
    };
    let tet = Tet4::new(&tet_rest(), bug.clone()).unwrap();
    let x = tet_deformed();
    let r = check::stencil(&tet, &x);
    assert!(!r.passed());
    let ad = ergon::ad::stencil_gradient(&tet, &x);
    let k = argmax_abs((tet.gradient(&x) - ad).iter().copied());
    let w = r.gradient.ad.worst.as_ref().unwrap();
    let axis = ["x", "y", "z"][k % 3];
    assert_eq!(w.name, format!("gradient[{k}] (x{}.{axis})", k / 3));
    assert!(r.to_string().contains(&w.name));

    let tri = Tri3::new(&tri_rest(), bug).unwrap();
    let r = check::tri3(&tri, &tri_deformed());
    assert!(!r.passed());
    let name = &r.gradient.ad.worst.as_ref().unwrap().name;
    assert!(name.starts_with("gradient[") && (name.contains(".x)") || name.contains(".y)")));
}

// ---------------------------------------------------------------------------
// Planted bug 2: a spring whose gradient drops the 1/‖e‖ of ∂‖e‖/∂e; and a
// hand-coded spring Hessian with one wrong entry.
// ---------------------------------------------------------------------------

/// E = k/2 (‖x1 − x0‖ − L)², with hand-coded gradient and Hessian.
#[derive(Clone, Copy)]
struct Spring {
    k: f64,
    rest: f64,
    drop_norm: bool,
    wrong_entry: Option<(usize, usize)>,
}

impl Spring {
    fn new() -> Self {
        Self {
            k: 10.0,
            rest: 1.0,
            drop_norm: false,
            wrong_entry: None,
        }
    }

    fn correct_gradient(&self, x: &[Vector3<f64>; 2]) -> SVector<f64, 6> {
        let e = x[1] - x[0];
        let l = e.norm();
        let f = e * (self.k * (l - self.rest) / l);
        SVector::from_fn(|i, _| if i < 3 { -f[i] } else { f[i - 3] })
    }
}

impl Stencil<2, 6> for Spring {
    fn energy<T: Real>(&self, x: &[Vector3<T>; 2]) -> T {
        let s = norm(&(x[1] - x[0])) - self.rest;
        s * s * (0.5 * self.k)
    }

    fn evaluate(&self, x: &[Vector3<f64>; 2], need: Need) -> StencilEvaluation<6> {
        let value = self.energy(x);
        match need {
            Need::Energy => Evaluation::value_only(value),
            Need::Gradient => Evaluation::with_gradient(value, self.hand_gradient(x)),
            Need::Hessian(p) => Evaluation {
                value,
                gradient: self.hand_gradient(x),
                hessian: project_symmetric(&self.hand_hessian(x), p),
            },
        }
    }
}

impl Spring {
    fn hand_gradient(&self, x: &[Vector3<f64>; 2]) -> SVector<f64, 6> {
        if !self.drop_norm {
            return self.correct_gradient(x);
        }
        let e = x[1] - x[0];
        let f = e * (self.k * (e.norm() - self.rest)); // missing / ‖e‖
        SVector::from_fn(|i, _| if i < 3 { -f[i] } else { f[i - 3] })
    }

    fn hand_hessian(&self, x: &[Vector3<f64>; 2]) -> SMatrix<f64, 6, 6> {
        let e = x[1] - x[0];
        let l = e.norm();
        let n = e / l;
        let nn = n * n.transpose();
        let block = (Matrix3::identity() - nn) * (self.k * (1.0 - self.rest / l)) + nn * self.k;
        let mut h = SMatrix::<f64, 6, 6>::from_fn(|i, j| {
            let sign = if (i < 3) == (j < 3) { 1.0 } else { -1.0 };
            sign * block[(i % 3, j % 3)]
        });
        if let Some((i, j)) = self.wrong_entry {
            h[(i, j)] = -h[(i, j)]; // a sign typo in one entry
        }
        h
    }
}

fn spring_x() -> [Vector3<f64>; 2] {
    [Vector3::new(0.1, -0.2, 0.3), Vector3::new(1.3, 0.5, 0.9)]
}

#[test]
fn hand_coded_spring_passes() {
    let r = check::stencil(&Spring::new(), &spring_x());
    r.assert();
    println!("{r:#}");
}

#[test]
fn dropped_norm_derivative_in_spring_gradient_fails_and_names_the_coordinate() {
    let s = Spring {
        drop_norm: true,
        ..Spring::new()
    };
    let x = spring_x();
    let r = check::stencil(&s, &x);
    assert!(!r.passed());
    let k = argmax_abs((s.gradient(&x) - s.correct_gradient(&x)).iter().copied());
    let w = r.gradient.ad.worst.as_ref().unwrap();
    let axis = ["x", "y", "z"][k % 3];
    assert_eq!(w.name, format!("gradient[{k}] (x{}.{axis})", k / 3));
    assert_eq!(w.provided, s.gradient(&x)[k]);
    assert!((w.ad - s.correct_gradient(&x)[k]).abs() < 1e-12);
    assert!((w.fd.unwrap() - s.correct_gradient(&x)[k]).abs() < 1e-6);
    assert!(r.gradient_taylor.observed_order.unwrap() < 1.2);
    let text = r.to_string();
    assert!(text.contains(&format!("{}: provided", w.name)), "{text}");
}

#[test]
fn one_wrong_hessian_entry_fails_and_names_the_entry() {
    let s = Spring {
        wrong_entry: Some((4, 1)),
        ..Spring::new()
    };
    let x = spring_x();
    let r = check::stencil(&s, &x);
    assert!(!r.passed());
    // The gradient is right.
    assert!(
        r.gradient.ad.within(1e-12) && r.gradient.fd.within(1e-6),
        "{r}"
    );
    assert!(r.gradient_taylor.passed);
    // The Hessian is wrong at (4, 1) and only there.
    let w = r.hessian.ad.worst.as_ref().unwrap();
    assert_eq!((w.row, w.col), (4, Some(1)));
    assert_eq!(w.name, "hessian[(4,1)] (x1.y, x0.y)");
    assert!((w.provided + w.ad).abs() < 1e-12 * w.ad.abs());
    assert!((w.fd.unwrap() - w.ad).abs() < 1e-6 * w.ad.abs());
    assert!(!r.hessian_asymmetry.within(1e-8));
    assert!(!r.hessian_taylor.passed);
    assert!(r.hessian_taylor.observed_order.unwrap() < 1.2);
    let text = r.to_string();
    assert!(
        text.contains("Hessian vs AD") && text.contains("hessian[(4,1)] (x1.y, x0.y): provided")
    );
    // into_result carries the printed report.
    match r.into_result() {
        Err(Error::DerivativeCheck(report)) => {
            assert!(report.to_string().contains("hessian[(4,1)]"))
        }
        other => panic!("expected a DerivativeCheck error, got {other:?}"),
    }
}

#[test]
fn a_psi_only_material_is_told_its_ad_rows_are_not_independent() {
    let f = gradients_3d()[1];
    let r = check::density(&ergon::ad::AdOnly(NeoHookean::new(lame())), &f);
    assert!(r.passed(), "{r}");
    assert!(r.ad_default, "{r}");
    assert!(
        r.to_string().contains("NOT an independent check"),
        "the report says it plainly: {r}"
    );
    // The finite-difference and Taylor rows still run.
    assert!(
        r.gradient.fd.within(1e-6) && r.hessian.fd.within(1e-6),
        "{r}"
    );
    assert!(r.gradient_taylor.observed_order.is_some(), "{r}");
    assert!(r.hessian_taylor.observed_order.is_some(), "{r}");
    // Hand-coded and invariant-space kernels are independent of AD over F.
    for r in [
        check::density(&NeoHookean::new(lame()), &f),
        check::density(&MooneyRivlin::from_lame(lame(), 0.3).unwrap(), &f),
    ] {
        assert!(r.passed() && !r.ad_default && r.notes.is_empty(), "{r}");
    }
    // The same for an E-only stencil and a ψ-only triangle.
    let x = [Vector3::new(0.0, 0.1, 0.0), Vector3::new(1.3, 0.2, -0.1)];
    let r = check::stencil(&EnergyOnlySpring, &x);
    assert!(r.passed() && r.ad_default, "{r}");
    assert!(r.to_string().contains("NOT an independent check"), "{r}");
}

/// E = (‖x₁ − x₀‖ − 1)², E only.
struct EnergyOnlySpring;

impl Stencil<2, 6> for EnergyOnlySpring {
    fn energy<T: Real>(&self, x: &[Vector3<T>; 2]) -> T {
        let s = norm(&(x[1] - x[0])) - 1.0;
        s * s
    }
}

/// NeoHookean's kernel with `edit` applied to what a Hessian request
/// returns (ψ, P, ∂P/∂F before projection).
struct Edited<E>(NeoHookean, E);

type Parts<const D: usize, const DD: usize> = (f64, SMatrix<f64, D, D>, SMatrix<f64, DD, DD>);

/// The edits, one per test (a generic closure cannot be written over D).
trait Edit: Send + Sync {
    fn edit<const D: usize, const DD: usize>(&self, parts: &mut Parts<D, DD>);
}

impl<E: Edit> EnergyDensity for Edited<E> {
    fn psi<T: Real, const D: usize>(&self, f: &SMatrix<T, D, D>) -> T {
        self.0.psi(f)
    }
    fn evaluate<const D: usize, const DD: usize>(
        &self,
        f: &SMatrix<f64, D, D>,
        need: Need,
    ) -> DensityEvaluation<D, DD> {
        let Some(p) = need.hessian() else {
            return self.0.evaluate(f, need);
        };
        let mut parts = self.0.psi_stress_tangent::<D, DD>(f);
        self.1.edit(&mut parts);
        Evaluation {
            value: parts.0,
            gradient: parts.1,
            hessian: project_symmetric(&parts.2, p),
        }
    }
}

/// One entry of the tangent wrong.
struct WrongTangentEntry;
impl Edit for WrongTangentEntry {
    fn edit<const D: usize, const DD: usize>(&self, parts: &mut Parts<D, DD>) {
        let c = vec_index::<D>(1, 0);
        parts.2[(c, c)] *= 1.01; // wrong ∂P₁₀/∂F₁₀
    }
}

#[test]
fn one_wrong_tangent_entry_fails_and_names_the_entry() {
    let m = Edited(NeoHookean::new(lame()), WrongTangentEntry);
    let r = check::density(&m, &gradients_3d()[1]);
    assert!(!r.passed());
    assert!(r.gradient.ad.within(1e-12));
    let w = r.hessian.ad.worst.as_ref().unwrap();
    assert_eq!(w.name, "dP[(1,0)]/dF[(1,0)]");
    assert!((w.provided / w.ad - 1.01).abs() < 1e-12);
    assert!(r.to_string().contains("dP[(1,0)]/dF[(1,0)]: provided"));
}

/// A Hessian request that returns a stale P.
struct StaleStress;
impl Edit for StaleStress {
    fn edit<const D: usize, const DD: usize>(&self, parts: &mut Parts<D, DD>) {
        parts.1 *= 1.001;
    }
}

#[test]
fn an_inconsistent_full_evaluation_fails() {
    let r = check::density(
        &Edited(NeoHookean::new(lame()), StaleStress),
        &gradients_3d()[1],
    );
    assert!(!r.passed());
    assert!(r.gradient.ad.within(1e-12) && r.hessian.ad.within(1e-12));
    assert!(r.combined.unwrap() > 1e-4);
    assert!(
        r.failures
            .iter()
            .any(|l| l.contains("evaluate(Need::Hessian")),
        "{r}"
    );
}

/// A Hessian request that leaks a NaN into P.
struct NanStress;
impl Edit for NanStress {
    fn edit<const D: usize, const DD: usize>(&self, parts: &mut Parts<D, DD>) {
        parts.1[(0, 1)] = f64::NAN;
    }
}

#[test]
fn a_nan_from_the_full_evaluation_is_reported_as_nan() {
    let r = check::density(
        &Edited(NeoHookean::new(lame()), NanStress),
        &gradients_3d()[1],
    );
    let Status::NaN(what) = &r.status else {
        panic!("expected NaN, got {r}");
    };
    assert!(
        what.contains("evaluate(Need::Hessian") && what.contains("gradient"),
        "{what}"
    );
}

// ---------------------------------------------------------------------------
// Bad energies: NaN, +∞, panics; bad input.
// ---------------------------------------------------------------------------

/// E = sqrt(x0.x − 1): NaN for x0.x < 1.
struct SqrtBelowOne;

impl Stencil<1, 3> for SqrtBelowOne {
    fn energy<T: Real>(&self, x: &[Vector3<T>; 1]) -> T {
        (x[0].x - 1.0).sqrt()
    }
}

#[test]
fn nan_energy_at_the_test_point_is_reported_as_nan() {
    let r = check::stencil(&SqrtBelowOne, &[Vector3::zeros()]);
    assert!(!r.passed());
    assert!(matches!(r.status, Status::NaN(_)), "{r}");
    assert!(r.energy.is_nan());
    let text = r.to_string();
    assert!(text.contains("NaN") && text.contains("FAILED"), "{text}");
    assert!(r.clone().into_result().is_err());
}

/// E = x0.x² for x0.x ≤ 0, NaN beyond: fine at 0, NaN one FD step away.
struct NanToTheRight;

impl Stencil<1, 3> for NanToTheRight {
    fn energy<T: Real>(&self, x: &[Vector3<T>; 1]) -> T {
        if x[0].x > 0.0 {
            T::from(f64::NAN)
        } else {
            x[0].x * x[0].x
        }
    }
}

#[test]
fn nan_away_from_the_test_point_is_reported_as_nan_with_where() {
    let r = check::stencil(&NanToTheRight, &[Vector3::zeros()]);
    assert!(!r.passed());
    let Status::NaN(what) = &r.status else {
        panic!("expected NaN, got {r}");
    };
    assert!(
        what.contains("x0.x") && what.contains("finite-difference"),
        "{what}"
    );
}

#[test]
fn nan_in_a_provided_derivative_is_reported_as_nan() {
    // Zero-length spring: the hand-coded gradient divides by ‖e‖ = 0.
    let x = [Vector3::new(1.0, 2.0, 3.0); 2];
    let r = check::stencil(&Spring::new(), &x);
    let Status::NaN(what) = &r.status else {
        panic!("expected NaN, got {r}");
    };
    assert!(what.contains("gradient[0] (x0.x)"), "{what}");
}

#[test]
fn infinite_energy_is_reported_as_inadmissible() {
    let inverted = Matrix3::new(1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, -0.5);
    let r = check::density(&NeoHookean::new(lame()), &inverted);
    assert_eq!(r.status, Status::Inadmissible);
    assert!(!r.passed());
    assert!(r.to_string().contains("inadmissible"));

    let tet = Tet4::new(&tet_rest(), NeoHookean::new(lame())).unwrap();
    let mut x = tet_rest();
    x[3].z = -1.0;
    assert_eq!(check::stencil(&tet, &x).status, Status::Inadmissible);
}

#[test]
fn fd_steps_that_leave_the_admissible_set_are_reported() {
    // J = 10⁻⁶: the default FD step (10⁻⁵ ℓ) inverts the element.
    let f = Matrix3::new(1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1e-6);
    let r = check::density(&NeoHookean::new(lame()), &f);
    assert_eq!(r.status, Status::Failed, "{r}");
    assert!(
        r.failures
            .iter()
            .any(|l| l.contains("F[(2,2)]") && l.contains("fd_step")),
        "{r}"
    );
}

struct Panics;

impl Stencil<1, 3> for Panics {
    fn energy<T: Real>(&self, _: &[Vector3<T>; 1]) -> T {
        panic!("energy not implemented")
    }
}

#[test]
fn a_panicking_energy_is_reported_not_propagated() {
    let r = check::stencil(&Panics, &[Vector3::zeros()]);
    assert_eq!(r.status, Status::Panicked("energy not implemented".into()));
    assert!(r.to_string().contains("energy not implemented"));
}

#[test]
fn invalid_input_gives_typed_errors() {
    let s = Spring::new();
    let mut x = spring_x();
    x[1].y = f64::NAN;
    let r = check::stencil(&s, &x);
    assert!(
        matches!(r.status, Status::InvalidInput(Error::NonFinite(_))),
        "{r}"
    );
    assert!(matches!(r.into_result(), Err(Error::NonFinite(m)) if m.contains("x1.y")));

    let x = spring_x();
    let o = Options::default().with_direction(vec![1.0; 5]);
    let r = check::stencil_with(&s, &x, &o);
    assert!(matches!(
        r.into_result(),
        Err(Error::SizeMismatch {
            expected: 6,
            got: 5,
            ..
        })
    ));

    let o = Options {
        epsilons: vec![1e-3, 1e-2],
        ..Options::default()
    };
    let r = check::stencil_with(&s, &x, &o);
    assert!(matches!(
        r.status,
        Status::InvalidInput(Error::InvalidParameter {
            name: "epsilons",
            ..
        })
    ));
    let o = Options {
        fd_step: 0.0,
        ..Options::default()
    };
    assert!(!check::stencil_with(&s, &x, &o).passed());
    let o = Options::default().with_direction(vec![0.0; 6]);
    assert!(!check::stencil_with(&s, &x, &o).passed());
}

// ---------------------------------------------------------------------------
// Round-off plateaus are passes; options and reproducibility.
// ---------------------------------------------------------------------------

/// E = c · (x0 + 2 x1): linear, so every Taylor remainder is round-off.
struct Linear;

impl Stencil<2, 6> for Linear {
    fn energy<T: Real>(&self, x: &[Vector3<T>; 2]) -> T {
        let c = [0.3, -1.2, 2.5];
        (0..3).fold(T::zero(), |s, i| s + (x[0][i] + x[1][i] * 2.0) * c[i])
    }
}

/// E = k/2 ‖x1 − x0‖²: quadratic, so the Hessian remainder is round-off
/// and the gradient remainder is exactly ε²/2 dᵀHd.
struct ZeroLengthSpring;

impl Stencil<2, 6> for ZeroLengthSpring {
    fn energy<T: Real>(&self, x: &[Vector3<T>; 2]) -> T {
        let e = x[1] - x[0];
        e.dot(&e) * 50.0
    }
}

#[test]
fn remainders_at_round_off_are_a_pass() {
    let x = spring_x();
    let r = check::stencil(&Linear, &x);
    r.assert();
    for t in [&r.gradient_taylor, &r.hessian_taylor] {
        assert!(t.observed_order.is_none() && t.passed, "{r:#}");
        assert!(t.steps.iter().all(|s| s.round_off));
    }

    let r = check::stencil(&ZeroLengthSpring, &x);
    r.assert();
    let o = r.gradient_taylor.observed_order.unwrap();
    assert!((o - 2.0).abs() < 1e-6, "{r:#}");
    assert!(r.hessian_taylor.observed_order.is_none() && r.hessian_taylor.passed);
    println!("{r:#}");
}

#[test]
fn checks_are_reproducible_and_take_a_direction() {
    let tet = Tet4::new(&tet_rest(), StVK::new(lame())).unwrap();
    let x = tet_deformed();
    let a = check::stencil(&tet, &x);
    let b = check::stencil(&tet, &x);
    assert_eq!(a, b);
    let c = check::stencil_with(&tet, &x, &Options::default().with_seed(7));
    c.assert();
    assert_ne!(a.gradient_taylor, c.gradient_taylor);
    let mut d = [0.0; 12];
    d[11] = -1.0; // push x3 down
    let o = Options::default().with_direction(d);
    check::stencil_with(&tet, &x, &o).assert();
    // The direction is in flat coordinates.
    assert_eq!(flatten::<f64, 4, 12>(&x)[11], x[3].z);
}

#[test]
fn a_passing_report_prints_one_line_per_check() {
    let r: Report = check::density(&StVK::new(lame()), &gradients_3d()[2]);
    let text = r.to_string();
    assert!(
        text.starts_with("derivative check PASSED: energy density StVK in 3D"),
        "{text}"
    );
    for label in [
        "gradient vs AD",
        "gradient vs FD",
        "Hessian vs AD",
        "Hessian vs FD",
        "Hessian asymmetry",
        "evaluate(Hessian) vs separate",
        "Taylor gradient",
        "Taylor Hessian",
    ] {
        assert!(text.contains(label), "{label} missing in\n{text}");
    }
    assert!(!text.contains("epsilon"), "{text}");
    assert!(format!("{r:#}").contains("epsilon"));
}

/// `min_order = −∞` turns the Taylor rows off, as `Options` documents: a
/// single step (no two remainders to take an order from) fails with the
/// default order and passes with the test off; the other rows still run.
#[test]
fn min_order_minus_infinity_disables_the_taylor_rows() {
    let s = Spring::new();
    let single = Options {
        epsilons: vec![0.1],
        ..Options::default()
    };
    let on = check::stencil_with(&s, &spring_x(), &single);
    assert!(!on.gradient_taylor.passed, "{on}");
    let off = Options {
        min_order: f64::NEG_INFINITY,
        ..single
    };
    let report = check::stencil_with(&s, &spring_x(), &off);
    assert!(
        report.gradient_taylor.passed && report.hessian_taylor.passed,
        "{report}"
    );
    assert!(report.passed(), "{report}");
    // The derivative rows still run: a wrong Hessian entry fails.
    let wrong = Spring {
        wrong_entry: Some((0, 1)),
        ..Spring::new()
    };
    assert!(!check::stencil_with(&wrong, &spring_x(), &off).passed());
}
