//! Built-in materials, in 2D (2×2 F, plane strain) and 3D:
//!
//! - hand-coded P and ∂P/∂F checked by [`ergon::check`] (against AD,
//!   central differences, Taylor orders; see [`check_density`]) over random
//!   F = U diag(σ) Vᵀ (proptest; det F ∈ [0.2, 5], random rotations, σ
//!   sometimes nearly or exactly equal), one proptest per material and
//!   dimension (`linear_elastic_3d_matches_ad`, …);
//! - ψ against its reference formula (invariants, singular values);
//! - physics: ψ(I) = 0, P(I) = 0, frame indifference (and its failure for
//!   linear elasticity), the tangent at rest equals linear elasticity's,
//!   symmetry of the tangent;
//! - closed-form uniaxial strain F = diag(s, 1, 1);
//! - inadmissible states (ψ = +∞, never NaN, finite derivatives);
//! - AD through the polar decomposition (Corotated, Arap) against their
//!   stretch kernels and central differences of the kernels' P, including
//!   det F < 0 and repeated singular values;
//! - typed errors for bad parameters.
//!
//! The file is grouped by property, each test running over every material
//! (`each_material!`, tables of closed forms): one material's tests are
//! found by its name in those tables.

use crate::report_gaps::worst_gap;
use ergon::ad;
use ergon::check::{self, DeformationGradient, Options, Report};
use ergon::energies::*;
use ergon::prelude::*;
use nalgebra::Rotation2;
use proptest::prelude::*;

use crate::common::deformation::{
    deformation2, deformation3, rotation2, rotation3, rotation3_about,
};
use crate::common::invariant_models::linear_tangent;

// ---------------------------------------------------------------------------
// Helpers
// ---------------------------------------------------------------------------

/// Young's modulus of every test material (deliberately not 1, so that a
/// missing factor of a modulus cannot hide).
const YOUNG: f64 = 2.5e3;

fn lame(poisson: f64) -> Lame {
    Lame::from_young_poisson(YOUNG, poisson).expect("admissible test parameters")
}

/// ‖a − b‖ / max(‖b‖, floor): the relative error of `a` against `b`, with a
/// stress scale `floor` of the material for states where `b` itself vanishes
/// (e.g. P at a pure rotation), where only rounding noise is left.
fn rel_err<const R: usize, const C: usize>(
    a: &SMatrix<f64, R, C>,
    b: &SMatrix<f64, R, C>,
    floor: f64,
) -> f64 {
    (a - b).norm() / b.norm().max(floor)
}

fn delta(i: usize, j: usize) -> f64 {
    if i == j { 1.0 } else { 0.0 }
}

/// The `DD × DD` matrix of X ↦ R X acting on column-major `vec(X)`: I ⊗ R.
fn left_multiplication<const D: usize, const DD: usize>(
    r: &SMatrix<f64, D, D>,
) -> SMatrix<f64, DD, DD> {
    SMatrix::from_fn(|row, col| {
        let (i, j, k, l) = (row % D, row / D, col % D, col / D);
        delta(j, l) * r[(i, k)]
    })
}

fn diag3(a: f64, b: f64, c: f64) -> Matrix3<f64> {
    Matrix3::from_diagonal(&Vector3::new(a, b, c))
}

/// The singular values of F (nalgebra's SVD, independent of ergon's polar
/// iteration).
fn singular_values<const D: usize>(f: &SMatrix<f64, D, D>) -> Vec<f64> {
    let f = nalgebra::DMatrix::from_column_slice(D, D, f.as_slice());
    f.svd(false, false)
        .singular_values
        .iter()
        .copied()
        .collect()
}

// ---------------------------------------------------------------------------
// Strategies (F = U diag(σ) Vᵀ with det F ∈ [0.2, 5]: tests/common/deformation.rs)
// ---------------------------------------------------------------------------

/// Poisson's ratio of the random test material (auxetic to nearly
/// incompressible).
fn poisson() -> impl Strategy<Value = f64> {
    -0.4..0.49f64
}

// ---------------------------------------------------------------------------
// Hand-coded derivatives against AD
// ---------------------------------------------------------------------------

/// Relative tolerance of a hand-coded derivative against AD.
const AD_TOL: f64 = 1e-10;

/// `ergon::check` of `m` at `f` (P and ∂P/∂F as `evaluate` returns them,
/// against AD and central differences, Taylor orders, the full evaluation),
/// required to pass with `options`, and each row against AD also held to
/// this file's bound ‖provided − AD‖_F ≤ `AD_TOL` max(‖AD‖_F, μ): `check`
/// measures a max-norm gap relative to its own scales, and a max-norm gap
/// ≤ bound / √n (n entries) implies the Frobenius one. Returns the report.
fn check_density<M: EnergyDensity, const D: usize, const DD: usize>(
    m: &M,
    f: &SMatrix<f64, D, D>,
    mu: f64,
    options: &Options,
) -> Result<Report, TestCaseError>
where
    SMatrix<f64, D, D>: DeformationGradient,
{
    let r = check::density_with(m, f, options);
    prop_assert!(r.passed(), "{r}F = {f}");
    let p_ad = ad::first_piola(m, f);
    let a_ad: SMatrix<f64, DD, DD> = ad::tangent(m, f);
    let n = DD as f64;
    let (gap_p, bound_p) = (
        worst_gap(&r.gradient.ad, false),
        AD_TOL * p_ad.norm().max(mu) / n.sqrt(),
    );
    let (gap_a, bound_a) = (
        worst_gap(&r.hessian.ad, false),
        AD_TOL * a_ad.norm().max(mu) / n,
    );
    prop_assert!(
        gap_p <= bound_p,
        "P vs AD: gap {gap_p:.2e} > {bound_p:.2e}\n{r}F = {f}"
    );
    prop_assert!(
        gap_a <= bound_a,
        "tangent vs AD: gap {gap_a:.2e} > {bound_a:.2e}\n{r}F = {f}"
    );
    Ok(r)
}

/// The Taylor direction for a check at a random F: the eigenvector of the
/// largest |eigenvalue| of the tangent (`None`, check's random direction,
/// when it is 0). Along a random d, the first-order remainder
/// ε²/2 dᵀAd + O(ε³) changes sign at small ε when dᵀAd happens to be ≈ 0,
/// which gives a false order for a few random F in thousands.
fn steepest_curvature<const DD: usize>(a: &SMatrix<f64, DD, DD>) -> Option<Vec<f64>> {
    let eig = nalgebra::DMatrix::from_column_slice(DD, DD, a.as_slice()).symmetric_eigen();
    let i = eig.eigenvalues.iamax();
    (eig.eigenvalues[i] != 0.0).then(|| eig.eigenvectors.column(i).iter().copied().collect())
}

/// [`check_density`] with AD tolerance `AD_TOL`, `check`'s default FD
/// tolerance 10⁻⁶ and steps (this file had no FD test of P at random F), the
/// Taylor direction of [`steepest_curvature`],
/// plus what `check` does not cover at this file's tolerances: the tangent
/// symmetric to 10⁻¹² (`check`: `AD_TOL`) and the bundled
/// `psi_stress_tangent` equal to the separate calls to 10⁻¹⁴.
fn check_against_ad<M: EnergyDensity, const D: usize, const DD: usize>(
    m: &M,
    f: &SMatrix<f64, D, D>,
    mu: f64,
) -> Result<(), TestCaseError>
where
    SMatrix<f64, D, D>: DeformationGradient,
{
    let a_ad: SMatrix<f64, DD, DD> = ad::tangent(m, f);
    let options = Options {
        direction: steepest_curvature(&a_ad),
        ..Options::default().with_tolerances(AD_TOL, 1e-6)
    };
    check_density::<M, D, DD>(m, f, mu, &options)?;
    let p = m.first_piola(f);
    let a: SMatrix<f64, DD, DD> = m.tangent(f);
    // ∂P/∂F is a second derivative: symmetric.
    let asym = (a - a.transpose()).norm() / a.norm().max(mu);
    prop_assert!(asym <= 1e-12, "tangent not symmetric: {asym:.2e}\nF = {f}");
    // The bundled call agrees with the three separate ones.
    let (psi3, p3, a3) = m.psi_stress_tangent::<D, DD>(f);
    let psi = m.psi(f);
    prop_assert!((psi3 - psi).abs() <= 1e-14 * psi.abs().max(mu));
    prop_assert!(rel_err(&p3, &p, mu) <= 1e-14 && rel_err(&a3, &a, mu) <= 1e-14);
    Ok(())
}

macro_rules! against_ad {
    ($($name:ident: $d:literal, $dd:literal, $strategy:expr, |$l:ident| $make:expr;)*) => {
        proptest! {
            $(
                #[test]
                fn $name(f in $strategy, nu in poisson()) {
                    let $l = lame(nu);
                    check_against_ad::<_, $d, $dd>(&$make, &f, $l.mu)?;
                }
            )*
        }
    };
}

against_ad! {
    linear_elastic_3d_matches_ad: 3, 9, deformation3(), |l| LinearElastic::new(l);
    linear_elastic_2d_matches_ad: 2, 4, deformation2(), |l| LinearElastic::new(l);
    stvk_3d_matches_ad: 3, 9, deformation3(), |l| StVK::new(l);
    stvk_2d_matches_ad: 2, 4, deformation2(), |l| StVK::new(l);
    corotated_3d_matches_ad: 3, 9, deformation3(), |l| Corotated::new(l);
    corotated_2d_matches_ad: 2, 4, deformation2(), |l| Corotated::new(l);
    neo_hookean_3d_matches_ad: 3, 9, deformation3(), |l| NeoHookean::new(l);
    neo_hookean_2d_matches_ad: 2, 4, deformation2(), |l| NeoHookean::new(l);
    stable_neo_hookean_3d_matches_ad: 3, 9, deformation3(), |l| StableNeoHookean::new(l).unwrap();
    stable_neo_hookean_2d_matches_ad: 2, 4, deformation2(), |l| StableNeoHookean::new(l).unwrap();
    arap_3d_matches_ad: 3, 9, deformation3(), |l| Arap::new(l);
    arap_2d_matches_ad: 2, 4, deformation2(), |l| Arap::new(l);
}

// ---------------------------------------------------------------------------
// ψ against its reference formula
// ---------------------------------------------------------------------------

/// (μ', λ') of Stable Neo-Hookean, derived independently of the crate: the
/// paper's 3D mapping μ' = 4μ/3, λ' = λ + 5μ/6, and in 2D the values that
/// make the tangent at rest equal linear elasticity's: with
/// ∂²J/∂F² = δᵢⱼδₖₗ − δᵢₗδⱼₖ at F = I the tangent is
/// (2μ'/3)(δᵢₖδⱼₗ + δᵢₗδⱼₖ) + (λ' − 4μ'/9) δᵢⱼδₖₗ, so μ' = 3μ/2, λ' = λ + 2μ/3.
fn snh_parameters(d: usize, l: Lame) -> (f64, f64) {
    if d == 3 {
        (4.0 * l.mu / 3.0, l.lambda + 5.0 * l.mu / 6.0)
    } else {
        (1.5 * l.mu, l.lambda + 2.0 * l.mu / 3.0)
    }
}

/// The Stable Neo-Hookean energy as in the paper (eq. 14 with the
/// rest-stress-free α), shifted by a constant so that ψ(I) = 0.
fn snh_reference<const D: usize>(l: Lame, f: &SMatrix<f64, D, D>) -> f64 {
    let (mu, lambda) = snh_parameters(D, l);
    let d = D as f64;
    let alpha = 1.0 + d / (d + 1.0) * mu / lambda;
    let raw = |i1: f64, j: f64| {
        0.5 * mu * (i1 - d) + 0.5 * lambda * (j - alpha).powi(2) - 0.5 * mu * (i1 + 1.0).ln()
    };
    let c = f.transpose() * f;
    let j = nalgebra::DMatrix::from_column_slice(D, D, f.as_slice()).determinant();
    raw(c.trace(), j) - raw(d, 1.0)
}

fn check_psi_formulas<const D: usize>(
    l: Lame,
    f: &SMatrix<f64, D, D>,
) -> Result<(), TestCaseError> {
    let Lame { mu, lambda, .. } = l;
    let id = SMatrix::<f64, D, D>::identity();
    let sigma = singular_values(f);
    let sum_sq = |v: &SMatrix<f64, D, D>| v.component_mul(v).sum();
    // Linear: ε = ½(Fᵀ + F) − I (the lecture's "linear Cauchy" strain).
    let eps = (f + f.transpose()) * 0.5 - id;
    let linear = mu * sum_sq(&eps) + 0.5 * lambda * eps.trace().powi(2);
    // StVK: E = ½(FᵀF − I).
    let e = (f.transpose() * f - id) * 0.5;
    let stvk = mu * sum_sq(&e) + 0.5 * lambda * e.trace().powi(2);
    // Corotated: the eigenvalues of S (F = RS) are the singular values of F.
    let dev: f64 = sigma.iter().map(|s| (s - 1.0).powi(2)).sum();
    let tr: f64 = sigma.iter().map(|s| s - 1.0).sum();
    let corotated = mu * dev + 0.5 * lambda * tr * tr;
    // Neo-Hookean, the lecture's invariant form.
    let c = f.transpose() * f;
    let i1 = c.trace();
    let i3 = nalgebra::DMatrix::from_column_slice(D, D, c.as_slice()).determinant();
    let neo = 0.5 * mu * (i1 - i3.ln() - D as f64) + lambda / 8.0 * i3.ln().powi(2);
    // ARAP: ‖F − R‖² = ‖S − I‖² = Σ (σᵢ − 1)².
    let arap = mu * dev;
    let cases = [
        ("LinearElastic", LinearElastic::new(l).psi(f), linear),
        ("StVK", StVK::new(l).psi(f), stvk),
        ("Corotated", Corotated::new(l).psi(f), corotated),
        ("NeoHookean", NeoHookean::new(l).psi(f), neo),
        (
            "StableNeoHookean",
            StableNeoHookean::new(l).unwrap().psi(f),
            snh_reference(l, f),
        ),
        ("Arap", Arap::new(l).psi(f), arap),
    ];
    for (name, got, want) in cases {
        prop_assert!(
            (got - want).abs() <= 1e-11 * want.abs().max(mu),
            "{name}: psi = {got}, formula = {want}, F = {f}"
        );
    }
    Ok(())
}

proptest! {
    #[test]
    fn psi_matches_reference_formulas_3d(f in deformation3(), nu in poisson()) {
        check_psi_formulas(lame(nu), &f)?;
    }

    #[test]
    fn psi_matches_reference_formulas_2d(f in deformation2(), nu in poisson()) {
        check_psi_formulas(lame(nu), &f)?;
    }
}

// ---------------------------------------------------------------------------
// Physics
// ---------------------------------------------------------------------------

/// Runs `$body` once per built-in material, with the Lamé parameters `$l`,
/// the model name `$name: &str` and the model `$m` bound.
macro_rules! each_material {
    ($lame:expr, |$l:ident, $name:ident, $m:ident| $body:block) => {{
        let $l: Lame = $lame;
        {
            let $name = "LinearElastic";
            let $m = LinearElastic::new($l);
            $body
        }
        {
            let $name = "StVK";
            let $m = StVK::new($l);
            $body
        }
        {
            let $name = "Corotated";
            let $m = Corotated::new($l);
            $body
        }
        {
            let $name = "NeoHookean";
            let $m = NeoHookean::new($l);
            $body
        }
        {
            let $name = "StableNeoHookean";
            let $m = StableNeoHookean::new($l).unwrap();
            $body
        }
        {
            let $name = "Arap";
            let $m = Arap::new($l);
            $body
        }
    }};
}

fn check_rest_state<M: EnergyDensity, const D: usize, const DD: usize>(name: &str, m: &M, l: Lame) {
    let id = SMatrix::<f64, D, D>::identity();
    let scale = l.mu + l.lambda.abs();
    let psi = m.psi(&id);
    assert!(psi.abs() <= 1e-13 * scale, "{name} {D}D: psi(I) = {psi:e}");
    for (how, p) in [
        ("hand", m.first_piola(&id)),
        ("AD", ad::first_piola(m, &id)),
    ] {
        assert!(p.norm() <= 1e-13 * scale, "{name} {D}D: P(I) ({how}) = {p}");
    }
}

#[test]
fn rest_state_is_stress_free_with_zero_energy() {
    for nu in [-0.3, 0.0, 0.3, 0.45] {
        each_material!(lame(nu), |l, name, m| {
            check_rest_state::<_, 3, 9>(name, &m, l);
            check_rest_state::<_, 2, 4>(name, &m, l);
        });
    }
}

fn check_rest_tangent<M: EnergyDensity, const D: usize, const DD: usize>(
    name: &str,
    m: &M,
    mu: f64,
    lambda: f64,
) {
    let id = SMatrix::<f64, D, D>::identity();
    let want = linear_tangent::<D, DD>(mu, lambda);
    let hand: SMatrix<f64, DD, DD> = m.tangent(&id);
    let by_ad: SMatrix<f64, DD, DD> = ad::tangent(m, &id);
    for (how, a) in [("hand", hand), ("AD", by_ad)] {
        let e = rel_err(&a, &want, mu);
        assert!(
            e <= 1e-12,
            "{name} {D}D ({how}): tangent at I off by {e:.2e}:\n{a}{want}"
        );
    }
}

#[test]
fn tangent_at_rest_is_linear_elasticity() {
    // ν = −0.45 is included on purpose: Stable Neo-Hookean's Lamé mapping
    // still matches there (its λ' = λ + 5μ/6 > 0, see `bad_input` below).
    for nu in [-0.45, -0.2, 0.0, 0.25, 0.49] {
        let l = lame(nu);
        let (mu, lambda) = (l.mu, l.lambda);
        let snh = StableNeoHookean::new(l).unwrap();
        check_rest_tangent::<_, 3, 9>("LinearElastic", &LinearElastic::new(l), mu, lambda);
        check_rest_tangent::<_, 2, 4>("LinearElastic", &LinearElastic::new(l), mu, lambda);
        check_rest_tangent::<_, 3, 9>("StVK", &StVK::new(l), mu, lambda);
        check_rest_tangent::<_, 2, 4>("StVK", &StVK::new(l), mu, lambda);
        check_rest_tangent::<_, 3, 9>("Corotated", &Corotated::new(l), mu, lambda);
        check_rest_tangent::<_, 2, 4>("Corotated", &Corotated::new(l), mu, lambda);
        check_rest_tangent::<_, 3, 9>("NeoHookean", &NeoHookean::new(l), mu, lambda);
        check_rest_tangent::<_, 2, 4>("NeoHookean", &NeoHookean::new(l), mu, lambda);
        check_rest_tangent::<_, 3, 9>("StableNeoHookean", &snh, mu, lambda);
        check_rest_tangent::<_, 2, 4>("StableNeoHookean", &snh, mu, lambda);
        // ARAP has no volume term: its rest tangent is linear elasticity's
        // with λ = 0 (‖F − R‖² ≈ ‖sym(F − I)‖² near I).
        check_rest_tangent::<_, 3, 9>("Arap", &Arap::new(l), mu, 0.0);
        check_rest_tangent::<_, 2, 4>("Arap", &Arap::new(l), mu, 0.0);
    }
}

fn check_frame_indifference<M: EnergyDensity, const D: usize, const DD: usize>(
    name: &str,
    m: &M,
    mu: f64,
    f: &SMatrix<f64, D, D>,
    r: &SMatrix<f64, D, D>,
) -> Result<(), TestCaseError> {
    let rf = r * f;
    let (psi, psi_r) = (m.psi(f), m.psi(&rf));
    prop_assert!(
        (psi_r - psi).abs() <= 1e-12 * psi.abs().max(mu),
        "{name}: psi(RF) = {psi_r} != psi(F) = {psi}"
    );
    let (p, p_r) = (m.first_piola(f), m.first_piola(&rf));
    let e = rel_err(&p_r, &(r * p), mu);
    prop_assert!(e <= 1e-11, "{name}: P(RF) != R P(F), rel. {e:.2e}");
    // Differentiating P(RF) = R P(F): A(RF) (I ⊗ R) = (I ⊗ R) A(F).
    let q = left_multiplication::<D, DD>(r);
    let (a, a_r): (SMatrix<f64, DD, DD>, SMatrix<f64, DD, DD>) = (m.tangent(f), m.tangent(&rf));
    let e = rel_err(&(a_r * q), &(q * a), mu);
    prop_assert!(
        e <= 1e-11,
        "{name}: tangent not frame indifferent, rel. {e:.2e}"
    );
    Ok(())
}

proptest! {
    #[test]
    fn rotation_invariant_models_are_frame_indifferent_3d(
        f in deformation3(), r in rotation3(), nu in poisson()
    ) {
        let l = lame(nu);
        check_frame_indifference::<_, 3, 9>("StVK", &StVK::new(l), l.mu, &f, &r)?;
        check_frame_indifference::<_, 3, 9>("Corotated", &Corotated::new(l), l.mu, &f, &r)?;
        check_frame_indifference::<_, 3, 9>("NeoHookean", &NeoHookean::new(l), l.mu, &f, &r)?;
        let snh = StableNeoHookean::new(l).unwrap();
        check_frame_indifference::<_, 3, 9>("StableNeoHookean", &snh, l.mu, &f, &r)?;
        check_frame_indifference::<_, 3, 9>("Arap", &Arap::new(l), l.mu, &f, &r)?;
    }

    #[test]
    fn rotation_invariant_models_are_frame_indifferent_2d(
        f in deformation2(), r in rotation2(), nu in poisson()
    ) {
        let l = lame(nu);
        check_frame_indifference::<_, 2, 4>("StVK", &StVK::new(l), l.mu, &f, &r)?;
        check_frame_indifference::<_, 2, 4>("Corotated", &Corotated::new(l), l.mu, &f, &r)?;
        check_frame_indifference::<_, 2, 4>("NeoHookean", &NeoHookean::new(l), l.mu, &f, &r)?;
        let snh = StableNeoHookean::new(l).unwrap();
        check_frame_indifference::<_, 2, 4>("StableNeoHookean", &snh, l.mu, &f, &r)?;
        check_frame_indifference::<_, 2, 4>("Arap", &Arap::new(l), l.mu, &f, &r)?;
    }
}

#[test]
fn linear_elasticity_is_not_rotation_invariant() {
    // Sanity check that the frame-indifference test can fail: a rigid
    // rotation R by θ about z has the small strain ε = sym(R) − I =
    // diag(c − 1, c − 1, 0) ≠ 0 (c = cos θ), so
    // ψ(R) = μ 2(c − 1)² + λ/2 (2(c − 1))² = (c − 1)²(2μ + 2λ) > 0.
    let l = lame(0.3);
    let m = LinearElastic::new(l);
    let theta: f64 = 0.5;
    let r = rotation3_about(Vector3::z(), theta);
    let c1 = theta.cos() - 1.0;
    let want = c1 * c1 * (2.0 * l.mu + 2.0 * l.lambda);
    assert!((m.psi(&r) - want).abs() <= 1e-12 * want);
    assert!(m.psi(&r) > 1e-3 * l.mu, "psi(R) = {}", m.psi(&r));
    let f = diag3(1.1, 0.95, 1.02);
    assert!((m.psi(&(r * f)) - m.psi(&f)).abs() > 1e-3 * l.mu);
    assert!(rel_err(&m.first_piola(&(r * f)), &(r * m.first_piola(&f)), l.mu) > 1e-2);
    // 2D as well.
    let r2 = Rotation2::new(theta).into_inner();
    assert!(LinearElastic::new(l).psi(&r2) > 1e-3 * l.mu);
}

// ---------------------------------------------------------------------------
// Uniaxial strain F = diag(s, 1, 1): closed forms derived by hand
// ---------------------------------------------------------------------------

/// (ψ, P₁₁, P₂₂) of each model under F = diag(s, 1[, 1]); P is diagonal and
/// P₃₃ = P₂₂.
fn uniaxial_closed_form(name: &str, d: usize, l: Lame, s: f64) -> (f64, f64, f64) {
    let Lame { mu, lambda, .. } = l;
    match name {
        // ε₁₁ = s − 1, P = σ = 2με + λ tr(ε) I.
        "LinearElastic" => {
            let e = s - 1.0;
            (
                (mu + 0.5 * lambda) * e * e,
                (2.0 * mu + lambda) * e,
                lambda * e,
            )
        }
        // E₁₁ = (s² − 1)/2, S = 2μE + λ tr(E) I, P = F S.
        "StVK" => {
            let e = 0.5 * (s * s - 1.0);
            (
                (mu + 0.5 * lambda) * e * e,
                s * (2.0 * mu + lambda) * e,
                lambda * e,
            )
        }
        // R = I, S = F: P = 2μ(F − I) + λ tr(F − I) I.
        "Corotated" => {
            let e = s - 1.0;
            (
                (mu + 0.5 * lambda) * e * e,
                (2.0 * mu + lambda) * e,
                lambda * e,
            )
        }
        // J = s, F⁻ᵀ = diag(1/s, 1, 1): P = μ(F − F⁻ᵀ) + λ ln J F⁻ᵀ.
        "NeoHookean" => {
            let ln = s.ln();
            (
                0.5 * mu * (s * s - 1.0) - mu * ln + 0.5 * lambda * ln * ln,
                mu * (s - 1.0 / s) + lambda * ln / s,
                lambda * ln,
            )
        }
        // I₁ = s² + D − 1, J = s, cof F = diag(1, s, s):
        // P = μ'(1 − 1/(I₁ + 1)) F + λ'(J − α) cof F.
        "StableNeoHookean" => {
            let (mu, lambda) = snh_parameters(d, l);
            let df = d as f64;
            let alpha = 1.0 + df / (df + 1.0) * mu / lambda;
            let i1 = s * s + df - 1.0;
            let g = mu * (1.0 - 1.0 / (i1 + 1.0));
            let raw = |i1: f64, j: f64| {
                0.5 * mu * (i1 - df) + 0.5 * lambda * (j - alpha).powi(2)
                    - 0.5 * mu * (i1 + 1.0).ln()
            };
            (
                raw(i1, s) - raw(df, 1.0),
                g * s + lambda * (s - alpha),
                g + lambda * (s - alpha) * s,
            )
        }
        // R = I: ψ = μ(s − 1)², P = 2μ(F − I).
        "Arap" => (mu * (s - 1.0).powi(2), 2.0 * mu * (s - 1.0), 0.0),
        _ => unreachable!(),
    }
}

fn check_uniaxial<M: EnergyDensity, const D: usize>(name: &str, m: &M, l: Lame, s: f64) {
    let f = SMatrix::<f64, D, D>::from_fn(|i, j| {
        if i != j {
            0.0
        } else if i == 0 {
            s
        } else {
            1.0
        }
    });
    let (psi, p11, p22) = uniaxial_closed_form(name, D, l, s);
    let want = SMatrix::<f64, D, D>::from_fn(|i, j| {
        if i != j {
            0.0
        } else if i == 0 {
            p11
        } else {
            p22
        }
    });
    let scale = l.mu + l.lambda.abs();
    assert!(
        (m.psi(&f) - psi).abs() <= 1e-12 * psi.abs().max(scale),
        "{name} {D}D s = {s}: psi = {}, closed form {psi}",
        m.psi(&f)
    );
    for (how, p) in [("hand", m.first_piola(&f)), ("AD", ad::first_piola(m, &f))] {
        let e = rel_err(&p, &want, scale);
        assert!(
            e <= 1e-12,
            "{name} {D}D s = {s} ({how}): P = {p}closed form {want}"
        );
    }
}

#[test]
fn uniaxial_strain_matches_closed_forms() {
    for nu in [-0.2, 0.3, 0.45] {
        for s in [0.3, 0.7, 0.95, 1.0, 1.05, 1.5, 3.0] {
            each_material!(lame(nu), |l, name, m| {
                check_uniaxial::<_, 3>(name, &m, l, s);
                check_uniaxial::<_, 2>(name, &m, l, s);
            });
        }
    }
}

#[test]
fn uniaxial_strain_closed_form_can_fail() {
    // The closed forms distinguish the models: StVK's P₁₁ is not Neo-Hookean's.
    let l = lame(0.3);
    let (_, stvk, _) = uniaxial_closed_form("StVK", 3, l, 1.5);
    let (_, neo, _) = uniaxial_closed_form("NeoHookean", 3, l, 1.5);
    let p = NeoHookean::new(l).first_piola(&diag3(1.5, 1.0, 1.0));
    assert!((p[(0, 0)] - neo).abs() <= 1e-12 * neo.abs());
    assert!((p[(0, 0)] - stvk).abs() > 0.1 * neo.abs());
}

// ---------------------------------------------------------------------------
// Inadmissible states
// ---------------------------------------------------------------------------

fn check_inadmissible<M: EnergyDensity, const D: usize, const DD: usize>(
    name: &str,
    m: &M,
    f: &SMatrix<f64, D, D>,
) {
    let psi = m.psi(f);
    assert!(
        psi == f64::INFINITY,
        "{name}: psi = {psi} at det F = {}",
        det(f)
    );
    let p = m.first_piola(f);
    let a: SMatrix<f64, DD, DD> = m.tangent(f);
    let (psi3, p3, a3) = m.psi_stress_tangent::<D, DD>(f);
    let p_ad = ad::first_piola(m, f);
    let (psi_ad, p2_ad, a_ad) = ad::psi_stress_tangent::<_, D, DD>(m, f);
    assert!(
        psi3 == f64::INFINITY && psi_ad == f64::INFINITY,
        "{name}: {psi3}, {psi_ad}"
    );
    for (what, v) in [
        ("P", p.as_slice()),
        ("P bundled", p3.as_slice()),
        ("P AD", p_ad.as_slice()),
        ("P AD2", p2_ad.as_slice()),
    ] {
        assert!(v.iter().all(|x| *x == 0.0), "{name}: {what} = {v:?}");
    }
    for (what, v) in [
        ("tangent", a.as_slice()),
        ("tangent bundled", a3.as_slice()),
        ("tangent AD", a_ad.as_slice()),
    ] {
        assert!(v.iter().all(|x| *x == 0.0), "{name}: {what} not zero");
    }
}

#[test]
fn neo_hookean_is_infinite_not_nan_when_inverted() {
    let m = NeoHookean::new(lame(0.3));
    let r = rotation3_about(Vector3::new(1.0, 2.0, -0.5), 0.7);
    for f in [
        diag3(-1.0, 1.0, 1.0),
        diag3(1.0, 1.0, 0.0),
        Matrix3::zeros(),
        -Matrix3::identity(),
        r * diag3(1.2, 0.8, -0.3),
        diag3(2.0, 2.0, -1e-300),
    ] {
        assert!(det(&f) <= 0.0);
        check_inadmissible::<_, 3, 9>("NeoHookean 3D", &m, &f);
    }
    for f in [
        Matrix2::new(-1.0, 0.0, 0.0, 1.0),
        Matrix2::new(1.0, 2.0, 0.5, 1.0),
        Matrix2::zeros(),
    ] {
        assert!(det(&f) <= 0.0);
        check_inadmissible::<_, 2, 4>("NeoHookean 2D", &m, &f);
    }
    // Just inside: finite.
    assert!(m.psi(&diag3(1.0, 1.0, 1e-8)).is_finite());
}

#[test]
fn polar_models_are_infinite_at_singular_f() {
    // The polar factor needs det F ≠ 0 (documented): ψ = +∞, zero derivatives.
    let l = lame(0.3);
    for f in [diag3(1.0, 1.0, 0.0), Matrix3::zeros()] {
        check_inadmissible::<_, 3, 9>("Corotated", &Corotated::new(l), &f);
        check_inadmissible::<_, 3, 9>("Arap", &Arap::new(l), &f);
    }
    let f = Matrix2::new(1.0, 2.0, 0.5, 1.0);
    check_inadmissible::<_, 2, 4>("Corotated 2D", &Corotated::new(l), &f);
    check_inadmissible::<_, 2, 4>("Arap 2D", &Arap::new(l), &f);
}

#[test]
fn models_without_ln_j_stay_finite_and_match_ad_when_inverted() {
    let l = lame(0.3);
    let r = rotation3_about(Vector3::new(-1.0, 0.5, 2.0), 1.1);
    let fs = [
        diag3(-1.0, 1.0, 1.0),
        r * diag3(1.3, 0.7, -0.4),
        diag3(1.0, 1.0, 0.0),
    ];
    for f in fs {
        for (name, psi) in [
            ("LinearElastic", LinearElastic::new(l).psi(&f)),
            ("StVK", StVK::new(l).psi(&f)),
            (
                "StableNeoHookean",
                StableNeoHookean::new(l).unwrap().psi(&f),
            ),
        ] {
            assert!(psi.is_finite() && psi >= 0.0, "{name}: psi = {psi}");
        }
        check_against_ad::<_, 3, 9>(&LinearElastic::new(l), &f, l.mu).unwrap();
        check_against_ad::<_, 3, 9>(&StVK::new(l), &f, l.mu).unwrap();
        check_against_ad::<_, 3, 9>(&StableNeoHookean::new(l).unwrap(), &f, l.mu).unwrap();
    }
    let f2 = Matrix2::new(1.0, 2.0, 0.5, 0.3);
    check_against_ad::<_, 2, 4>(&StableNeoHookean::new(l).unwrap(), &f2, l.mu).unwrap();
    // StVK sees only C = FᵀF: a reflection costs nothing (its known failure
    // under inversion), while Stable Neo-Hookean penalizes it.
    let reflection = diag3(-1.0, 1.0, 1.0);
    assert_eq!(StVK::new(l).psi(&reflection), 0.0);
    assert!(StableNeoHookean::new(l).unwrap().psi(&reflection) > 0.1 * l.mu);
}

// ---------------------------------------------------------------------------
// AD through the polar decomposition
// ---------------------------------------------------------------------------

/// Checks, for Corotated and Arap at F, with `ergon::check`: the kernels'
/// P and tangent (unsigned stretches, analytic eigensystem) against AD (dual numbers
/// through the Newton polar iteration) and central differences of the
/// kernels' P (step 10⁻⁵, as before), plus Taylor orders.
///
/// The bound kept from before is ‖FD − AD‖_F ≤ 10⁻⁷ max(‖AD‖_F, μ) for the
/// tangent; `check` reports FD − hand and hand − AD, so it is enforced as
/// (max-norm gap FD − hand + max-norm gap hand − AD) ≤ that bound / n, which
/// implies it (triangle inequality, ‖·‖_F ≤ n max|·| for n × n).
fn check_polar_ad<const D: usize, const DD: usize>(l: Lame, f: &SMatrix<f64, D, D>)
where
    SMatrix<f64, D, D>: DeformationGradient,
{
    fn one<M: EnergyDensity, const D: usize, const DD: usize>(
        name: &str,
        m: &M,
        mu: f64,
        f: &SMatrix<f64, D, D>,
    ) where
        SMatrix<f64, D, D>: DeformationGradient,
    {
        let l = f.amax();
        // Central differences: truncation O(h²) ≈ 1e-10, rounding ε/h ≈ 1e-11.
        let options = Options {
            fd_step: 1e-5 / l,
            ..Options::default().with_tolerances(AD_TOL, 1e-7)
        };
        let r = match check_density::<M, D, DD>(m, f, mu, &options) {
            Ok(r) => r,
            Err(e) => panic!("{name}: {e}"),
        };
        let by_ad: SMatrix<f64, DD, DD> = ad::tangent(m, f);
        let bound = 1e-7 * by_ad.norm().max(mu) / DD as f64;
        let gap = worst_gap(&r.hessian.fd, true) + worst_gap(&r.hessian.ad, false);
        assert!(
            gap <= bound,
            "{name}: FD vs AD tangent gap {gap:.2e} > {bound:.2e} at F = {f}"
        );
    }
    one::<_, D, DD>("Corotated", &Corotated::new(l), l.mu, f);
    one::<_, D, DD>("Arap", &Arap::new(l), l.mu, f);
}

#[test]
fn ad_through_polar_decomposition_matches_finite_differences() {
    let l = lame(0.35);
    let u = rotation3_about(Vector3::new(0.3, -1.0, 0.8), 2.1);
    let v = rotation3_about(Vector3::new(1.0, 0.2, 0.1), -0.9);
    let svd = |a: f64, b: f64, c: f64| u * diag3(a, b, c) * v.transpose();
    for f in [
        svd(1.4, 0.9, 0.6),
        svd(1.2, 1.2 * (1.0 + 1e-9), 0.7), // nearly equal pair
        svd(1.1, 1.1 * (1.0 + 1e-6), 1.1 * (1.0 - 1e-7)), // nearly equal triple
        svd(1.3, 1.3, 1.3),                // exactly equal: scaled rotation
        u,                                 // pure rotation
        svd(3.0, 0.25, 0.5),               // strongly anisotropic
        Matrix3::new(1.1, 0.3, -0.2, 0.05, 0.9, 0.4, 0.1, -0.3, 1.2),
    ] {
        check_polar_ad::<3, 9>(l, &f);
    }
    let r = Rotation2::new(0.8).into_inner();
    let w = Rotation2::new(-2.0).into_inner();
    for s in [
        [1.4, 0.6],
        [1.2, 1.2 * (1.0 + 1e-9)],
        [1.0, 1.0],
        [0.3, 2.5],
    ] {
        check_polar_ad::<2, 4>(l, &(r * Matrix2::new(s[0], 0.0, 0.0, s[1]) * w.transpose()));
    }
}

#[test]
fn corotated_with_negative_det_uses_the_orthogonal_polar_factor() {
    // Documented behaviour for det F < 0: R is the orthogonal polar factor
    // (det R = −1) and S = RᵀF is symmetric positive definite, so ψ depends
    // on the singular values only, ψ = μ Σ(σᵢ − 1)² + λ/2 (Σ(σᵢ − 1))²,
    // and a reflection of F does not change it. Derivatives stay consistent.
    let l = lame(0.3);
    let m = Corotated::new(l);
    let u = rotation3_about(Vector3::new(0.3, -1.0, 0.8), 2.1);
    let v = rotation3_about(Vector3::new(1.0, 0.2, 0.1), -0.9);
    let reflect = diag3(1.0, 1.0, -1.0);
    for sigma in [
        [1.4, 0.9, 0.6],
        [1.2, 1.2 * (1.0 + 1e-9), 0.7],
        [0.5, 0.5, 0.5],
    ] {
        let f_plus = u * diag3(sigma[0], sigma[1], sigma[2]) * v.transpose();
        let f = f_plus * reflect;
        assert!(det(&f) < 0.0);
        let (r, s) = polar(&f).expect("nonsingular");
        assert!((r.transpose() * r - Matrix3::identity()).norm() < 1e-13);
        assert!((det(&r) + 1.0).abs() < 1e-13, "det R = {}", det(&r));
        assert!((s - s.transpose()).norm() < 1e-13 * s.norm());
        assert!(s.symmetric_eigenvalues().iter().all(|e| *e > 0.0));
        assert!((r * s - f).norm() < 1e-13 * f.norm());
        let dev: f64 = sigma.iter().map(|x| (x - 1.0).powi(2)).sum();
        let tr: f64 = sigma.iter().map(|x| x - 1.0).sum();
        let want = l.mu * dev + 0.5 * l.lambda * tr * tr;
        assert!((m.psi(&f) - want).abs() <= 1e-12 * want);
        assert!((m.psi(&f) - m.psi(&f_plus)).abs() <= 1e-12 * want);
        check_polar_ad::<3, 9>(l, &f);
    }
    let f2 = Matrix2::new(1.2, 0.3, 0.4, -0.9);
    assert!(det(&f2) < 0.0);
    check_polar_ad::<2, 4>(l, &f2);
}

// ---------------------------------------------------------------------------
// Bad input
// ---------------------------------------------------------------------------

fn invalid_parameter(r: Result<impl std::fmt::Debug>) -> &'static str {
    match r {
        Err(Error::InvalidParameter { name, .. }) => name,
        other => panic!("expected Error::InvalidParameter, got {other:?}"),
    }
}

#[test]
fn lame_from_young_poisson_matches_formula() {
    let l = Lame::from_young_poisson(1e5, 0.25).unwrap();
    // μ = Y / (2(1 + ν)) = 4e4, λ = νY / ((1 + ν)(1 − 2ν)) = 4e4.
    assert!((l.mu - 4e4).abs() < 1e-9 && (l.lambda - 4e4).abs() < 1e-9);
    assert!((l.young() - 1e5).abs() < 1e-9 && (l.poisson() - 0.25).abs() < 1e-15);
    // Y = 3, ν = −½: μ = 3 / 1 = 3, λ = −1.5 / (½ · 2) = −1.5.
    let l = Lame::from_young_poisson(3.0, -0.5).unwrap();
    assert!((l.mu - 3.0).abs() < 1e-15 && (l.lambda + 1.5).abs() < 1e-15);
}

#[test]
fn lame_rejects_bad_young_and_poisson() {
    assert_eq!(
        invalid_parameter(Lame::from_young_poisson(0.0, 0.3)),
        "young"
    );
    assert_eq!(
        invalid_parameter(Lame::from_young_poisson(-1.0, 0.3)),
        "young"
    );
    assert_eq!(
        invalid_parameter(Lame::from_young_poisson(f64::NAN, 0.3)),
        "young"
    );
    assert_eq!(
        invalid_parameter(Lame::from_young_poisson(f64::INFINITY, 0.3)),
        "young"
    );
    assert_eq!(
        invalid_parameter(Lame::from_young_poisson(1.0, 0.5)),
        "poisson"
    );
    assert_eq!(
        invalid_parameter(Lame::from_young_poisson(1.0, 0.7)),
        "poisson"
    );
    assert_eq!(
        invalid_parameter(Lame::from_young_poisson(1.0, -1.0)),
        "poisson"
    );
    assert_eq!(
        invalid_parameter(Lame::from_young_poisson(1.0, -1.5)),
        "poisson"
    );
    assert_eq!(
        invalid_parameter(Lame::from_young_poisson(1.0, f64::NAN)),
        "poisson"
    );
    assert_eq!(
        invalid_parameter(Lame::from_young_poisson(1.0, f64::NEG_INFINITY)),
        "poisson"
    );
    // Just inside the bounds is fine.
    assert!(Lame::from_young_poisson(1e-12, 0.4999).is_ok());
    assert!(Lame::from_young_poisson(1.0, -0.9999).is_ok());
}

#[test]
fn lame_new_rejects_bad_moduli() {
    assert_eq!(invalid_parameter(Lame::new(0.0, 1.0)), "mu");
    assert_eq!(invalid_parameter(Lame::new(f64::NAN, 1.0)), "mu");
    assert_eq!(invalid_parameter(Lame::new(1.0, f64::NAN)), "lambda");
    assert_eq!(invalid_parameter(Lame::new(1.0, -1.0)), "lambda"); // bulk modulus < 0
    assert!(Lame::new(1.0, -0.5).is_ok());
}

#[test]
fn stable_neo_hookean_rejects_parameters_without_a_positive_lambda_prime() {
    // λ' > 0 is needed in 2D and 3D: λ > −2μ/3 (2D, the stricter) and
    // λ > −5μ/6 (3D). `Lame` (non-exhaustive, built only by validating
    // constructors) already rejects a negative bulk modulus λ + 2μ/3 < 0 and
    // non-finite or non-positive μ; a zero bulk modulus passes `Lame::new`
    // and must be rejected here.
    let zero_bulk = Lame::new(1.0, -2.0 / 3.0).expect("λ + 2μ/3 = 0 is a Lamé pair");
    assert_eq!(
        invalid_parameter(StableNeoHookean::new(zero_bulk)),
        "lambda"
    );
    assert!(StableNeoHookean::new(Lame::new(1.0, -0.6).unwrap()).is_ok());
    for (mu, lambda, name) in [
        (1.0, -0.7, "lambda"),
        (1.0, -1.0, "lambda"),
        (1.0, f64::NAN, "lambda"),
        (f64::NAN, 1.0, "mu"),
        (0.0, 1.0, "mu"),
        (-1.0, 3.0, "mu"),
    ] {
        assert_eq!(invalid_parameter(Lame::new(mu, lambda)), name);
    }
}

#[test]
fn stable_neo_hookean_accepts_every_admissible_young_poisson_pair() {
    // With λ = 2νμ/(1 − 2ν), λ' = λ + 2μ/3 = 2μ(1 + ν)/(3(1 − 2ν)) > 0 for
    // all ν ∈ (−1, ½): strongly auxetic materials such as ν = −0.45 are
    // valid (and match linear elasticity at rest, see
    // `tangent_at_rest_is_linear_elasticity`).
    for nu in [-0.99, -0.45, -5.0 / 14.0 - 1e-3, 0.0, 0.499] {
        let l = lame(nu);
        let lambda_2d = l.lambda + 2.0 * l.mu / 3.0;
        let want = 2.0 * l.mu * (1.0 + nu) / (3.0 * (1.0 - 2.0 * nu));
        assert!((lambda_2d - want).abs() <= 1e-12 * want && want > 0.0);
        assert!(StableNeoHookean::new(l).is_ok(), "nu = {nu}");
    }
}
