//! Energies written in principal stretches ([`StretchDensity`]): the
//! stretch kernels against AD over the 9 (4) entries of F of independent
//! ψ(F) formulas, in 2D and 3D, at random F including F = I, repeated and
//! nearly repeated singular values and inverted F; the signed SVD; the
//! analytic projection against the numeric one; the rest tangent; one
//! Newton solve per built-in.

use ergon::System;
use ergon::ad;
use ergon::energies::{Ogden, SymmetricDirichlet};
use ergon::mesh::tet_box;
use ergon::newton::NewtonSettings;
use ergon::prelude::*;
use ergon::quasi_static::QuasiStatic;
use ergon::stretch::signed_svd;
use proptest::prelude::*;

use crate::common::deformation::{self, deformation2, deformation3, rotation3};
use crate::common::invariant_models::linear_tangent;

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

/// The three tolerances of the issue: ψ 1e-12, P 1e-10, tangent 1e-9
/// (relative to the largest entry, at least 1).
fn agree<M: EnergyDensity, const D: usize, const DD: usize>(
    m: &M,
    f: &SMatrix<f64, D, D>,
    reference: (f64, SMatrix<f64, D, D>, SMatrix<f64, DD, DD>),
) -> Result<(), TestCaseError> {
    let (psi, p, a) = m.psi_stress_tangent::<D, DD>(f);
    let (psi_r, p_r, a_r) = reference;
    close(&[psi], &[psi_r], 1e-12, 1.0)?;
    close(p.as_slice(), p_r.as_slice(), 1e-10, 1.0)?;
    close(a.as_slice(), a_r.as_slice(), 1e-9, 1.0)?;
    prop_assert_eq!(a, a.transpose());
    prop_assert_eq!(m.first_piola(f), p);
    prop_assert_eq!(m.tangent::<D, DD>(f), a);
    close(&[m.psi(f)], &[psi], 1e-13, 1.0)?;
    Ok(())
}

/// Ogden with even integer exponents, written directly in F:
/// Σ|σ|² = tr C, Σ|σ|⁻² = tr C⁻¹, Σ|σ|⁴ = tr C² (plus the plane-strain
/// third stretch in 2D), −μ̃(J − 1) + κ/2 (J − 1)².
struct EvenOgdenInF {
    terms: Vec<(f64, i32)>,
    kappa: f64,
}

impl EvenOgdenInF {
    fn model(&self) -> Ogden {
        let terms: Vec<(f64, f64)> = self.terms.iter().map(|&(m, a)| (m, a as f64)).collect();
        Ogden::new(&terms, self.kappa).unwrap()
    }
}

fn tr_c2<T: Real, const D: usize>(f: &SMatrix<T, D, D>) -> T {
    let mut s = T::zero();
    for i in 0..D {
        for j in 0..D {
            let cij = (0..D).fold(T::zero(), |acc, k| acc + f[(k, i)] * f[(k, j)]);
            s += cij * cij;
        }
    }
    s
}

impl EnergyDensity for EvenOgdenInF {
    fn psi<T: Real, const D: usize>(&self, f: &SMatrix<T, D, D>) -> T {
        let j = det(f);
        let extra = 3.0 - D as f64;
        let mut psi = T::zero();
        let mut mu_sum = 0.0;
        for &(mu, alpha) in &self.terms {
            let sum = match alpha {
                2 => first_invariant(f),
                -2 => norm_squared(&inverse(f).unwrap()),
                4 => tr_c2(f),
                _ => unreachable!(),
            };
            psi += (sum + extra - 3.0) * (mu / alpha as f64);
            mu_sum += mu;
        }
        psi + (j - 1.0) * (j - 1.0) * (0.5 * self.kappa) - (j - 1.0) * mu_sum
    }
}

fn even_ogden() -> EvenOgdenInF {
    EvenOgdenInF {
        terms: vec![(0.7, 2), (-0.2, -2), (0.05, 4)],
        kappa: 3.0,
    }
}

/// Symmetric Dirichlet in F: μ/4 (‖F‖² + ‖F⁻¹‖² − 2D).
struct SymmetricDirichletInF(f64);

impl EnergyDensity for SymmetricDirichletInF {
    fn psi<T: Real, const D: usize>(&self, f: &SMatrix<T, D, D>) -> T {
        (first_invariant(f) + norm_squared(&inverse(f).unwrap()) - 2.0 * D as f64) * (0.25 * self.0)
    }
}

/// Ogden with real exponents in F through the eigenvalues λ of C
/// (closed-form cubic, written here independently of the crate):
/// Σᵢ |σᵢ|^α = Σᵢ λᵢ^(α/2). Differentiable only for distinct σ.
struct RealOgdenInF {
    terms: Vec<(f64, f64)>,
    kappa: f64,
}

fn eigenvalues_of_c<T: Real>(f: &Matrix3<T>) -> [T; 3] {
    let c = Matrix3::<T>::from_fn(|i, j| (0..3).fold(T::zero(), |s, k| s + f[(k, i)] * f[(k, j)]));
    // Characteristic polynomial λ³ − c₂λ² + c₁λ − c₀ with invariants of C.
    let c2 = c[(0, 0)] + c[(1, 1)] + c[(2, 2)];
    let c1 = (c2 * c2 - tr_c2(f)) * 0.5;
    let c0 = det(&c);
    // Depressed cubic by λ = t + c₂/3: t³ + p t + q = 0.
    let p = c1 - c2 * c2 * (1.0 / 3.0);
    let q = -(c2 * c2 * c2) * (2.0 / 27.0) + c2 * c1 * (1.0 / 3.0) - c0;
    let m = (-p * (1.0 / 3.0)).sqrt() * 2.0;
    let theta = ((q * 3.0) / (p * m)).acos() * (1.0 / 3.0);
    let k = [0.0, 1.0, 2.0].map(|k: f64| k * 2.0 * std::f64::consts::PI / 3.0);
    k.map(|k| m * (theta - k).cos() + c2 * (1.0 / 3.0))
}

impl EnergyDensity for RealOgdenInF {
    fn psi<T: Real, const D: usize>(&self, f: &SMatrix<T, D, D>) -> T {
        assert_eq!(D, 3);
        let f3 = Matrix3::from_fn(|i, j| f[(i, j)]);
        let l = eigenvalues_of_c(&f3);
        let j = det(f);
        let mut psi = (j - 1.0) * (j - 1.0) * (0.5 * self.kappa);
        for &(mu, alpha) in &self.terms {
            let sum = l.iter().fold(T::zero(), |s, &x| s + x.powf(0.5 * alpha));
            psi += (sum - 3.0) * (mu / alpha) - (j - 1.0) * mu;
        }
        psi
    }
}

fn real_ogden() -> RealOgdenInF {
    RealOgdenInF {
        terms: vec![(1.2, 1.7), (-0.03, -2.4), (0.004, 5.3)],
        kappa: 4.0,
    }
}

/// `f`, or `f` with its third column negated (det F < 0).
/// A model in unsigned stretches that no built-in covers:
/// ψ̂ = Σ (σᵢ − 1)⁴ + (Σσᵢ − D)³ (σᵢ ≥ 0; odd in the stretches, so the
/// signed SVD's flips would change it).
struct QuarticUnsigned;

impl StretchDensity for QuarticUnsigned {
    const STRETCHES: Stretches = Stretches::Unsigned;

    fn psi_stretches<T: Real, const D: usize>(&self, s: &SVector<T, D>) -> T {
        let tr = s.iter().fold(T::from(-(D as f64)), |acc, &x| acc + x);
        let d4 = s.iter().fold(T::zero(), |acc, &x| {
            let d = x - 1.0;
            acc + d * d * d * d
        });
        d4 + tr * tr * tr
    }
}

impl EnergyDensity for QuarticUnsigned {
    stretch_kernels!();
}

/// The same ψ written in F through the polar decomposition F = R S:
/// tr (S − I)⁴ + tr³(S − I), differentiated by AD through the polar
/// iteration (exact at repeated singular values, and for det F < 0 where
/// R is a reflection).
struct QuarticInF;

impl EnergyDensity for QuarticInF {
    fn psi<T: Real, const D: usize>(&self, f: &SMatrix<T, D, D>) -> T {
        let (_, s) = polar(f).expect("nonsingular");
        let e = s - SMatrix::<T, D, D>::identity();
        let e2 = e * e;
        let tr = e.trace();
        (e2 * e2).trace() + tr * tr * tr
    }
}

fn maybe_inverted<const D: usize>(f: SMatrix<f64, D, D>, flip: bool) -> SMatrix<f64, D, D> {
    let mut f = f;
    if flip {
        f.column_mut(D - 1).neg_mut();
    }
    f
}

/// U diag(σ) Vᵀ with clearly distinct σ (relative gaps ≥ 5 %).
fn distinct_deformation3() -> impl Strategy<Value = Matrix3<f64>> {
    (
        rotation3(),
        rotation3(),
        -0.6..0.6f64,
        0.05..0.5f64,
        0.05..0.5f64,
    )
        .prop_map(|(u, v, a, g1, g2)| {
            let s = Vector3::new(a.exp(), (a - g1).exp(), (a - g1 - g2).exp());
            u * Matrix3::from_diagonal(&s) * v.transpose()
        })
}

/// Exactly repeated singular values (two or three equal, sometimes F = I).
fn repeated_deformation3() -> impl Strategy<Value = Matrix3<f64>> {
    (rotation3(), rotation3(), 0.6..1.6f64, 0.6..1.6f64, 0u8..4).prop_map(|(u, v, a, b, mode)| {
        match mode {
            0 => Matrix3::identity(),
            1 => u * v.transpose() * a,
            2 => u * Matrix3::from_diagonal(&Vector3::new(a, a, b)) * v.transpose(),
            _ => u * Matrix3::from_diagonal(&Vector3::new(b, a, a)) * v.transpose(),
        }
    })
}

/// The tangent by 4th-order central differences of P (an independent
/// check where the eigenvalue-based reference ψ(F) is not differentiable).
fn tangent_by_differences<M: EnergyDensity>(m: &M, f: &Matrix3<f64>) -> SMatrix<f64, 9, 9> {
    let h = 1e-3;
    let mut a = SMatrix::<f64, 9, 9>::zeros();
    for k in 0..9 {
        let p = |t: f64| {
            let mut g = *f;
            g[k] += t;
            m.first_piola(&g)
        };
        let d = (p(-2.0 * h) - p(2.0 * h) + (p(h) - p(-h)) * 8.0) / (12.0 * h);
        a.set_column(k, &SVector::<f64, 9>::from_column_slice(d.as_slice()));
    }
    a
}

/// The analytic projection against nalgebra's eigen-decomposition of the
/// same tangent (independent of the crate's projection code), and PSD.
macro_rules! check_projection {
    ($m:expr, $f:expr, $projection:expr, $d:literal, $dd:literal) => {{
        let (m, f, projection) = ($m, $f, $projection);
        let analytic = m.projected_tangent::<$d, $dd>(f, projection);
        let tangent = m.tangent::<$d, $dd>(f);
        let e = tangent.symmetric_eigen();
        let numeric = e.eigenvectors
            * SMatrix::<f64, $dd, $dd>::from_diagonal(&e.eigenvalues.map(|l| projection.apply(l)))
            * e.eigenvectors.transpose();
        let scale = tangent.norm().max(1.0);
        close(analytic.as_slice(), numeric.as_slice(), 1e-9, scale)?;
        let min = analytic.symmetric_eigenvalues().min();
        prop_assert!(min >= -1e-12 * scale, "min eigenvalue {min:e}");
        prop_assert_eq!(m.projected_tangent::<$d, $dd>(f, Projection::None), tangent);
    }};
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(96))]

    #[test]
    fn signed_svd_reconstructs_f_with_rotations(f in deformation3(), g in deformation2(), flip in any::<bool>()) {
        let f = maybe_inverted(f, flip);
        let s = signed_svd(&f).unwrap();
        let back = s.u * Matrix3::from_diagonal(&s.sigma) * s.v.transpose();
        close(back.as_slice(), f.as_slice(), 1e-12, 1.0)?;
        prop_assert!((s.u.determinant() - 1.0).abs() < 1e-12 && (s.v.determinant() - 1.0).abs() < 1e-12);
        // Sorted by magnitude (equal ones may swap at rounding level).
        let tol = 1e-12 * s.sigma[0];
        prop_assert!(s.sigma[0] >= s.sigma[1].abs() - tol && s.sigma[1] >= s.sigma[2].abs() - tol, "{}", s.sigma);
        prop_assert_eq!(s.sigma[2] < 0.0, flip);
        let g = maybe_inverted(g, flip);
        let s = signed_svd(&g).unwrap();
        let back = s.u * Matrix2::from_diagonal(&s.sigma) * s.v.transpose();
        close(back.as_slice(), g.as_slice(), 1e-12, 1.0)?;
        prop_assert!((s.u.determinant() - 1.0).abs() < 1e-12 && (s.v.determinant() - 1.0).abs() < 1e-12);
        prop_assert!(s.sigma[0] >= s.sigma[1].abs());
        prop_assert_eq!(s.sigma[1] < 0.0, flip);
    }

    /// Even-exponent Ogden and symmetric Dirichlet against AD over F of
    /// their closed forms in F, including F = I, (nearly) repeated σ and
    /// inverted F, in 3D and 2D.
    #[test]
    fn stretch_kernels_match_ad_over_f(
        f in deformation3(), g in deformation2(), flip in any::<bool>(),
    ) {
        let f = maybe_inverted(f, flip);
        let g = maybe_inverted(g, flip);
        let reference = even_ogden();
        let ogden = reference.model();
        agree::<_, 3, 9>(&ogden, &f, ad::psi_stress_tangent(&reference, &f))?;
        agree::<_, 2, 4>(&ogden, &g, ad::psi_stress_tangent(&reference, &g))?;
        let sd = SymmetricDirichlet::new(0.8).unwrap();
        let sd_f = SymmetricDirichletInF(0.8);
        agree::<_, 3, 9>(&sd, &f, ad::psi_stress_tangent(&sd_f, &f))?;
        agree::<_, 2, 4>(&sd, &g, ad::psi_stress_tangent(&sd_f, &g))?;
    }

    /// The same at exactly repeated singular values and F = I.
    #[test]
    fn stretch_kernels_match_ad_over_f_at_repeated_stretches(f in repeated_deformation3(), flip in any::<bool>()) {
        let f = maybe_inverted(f, flip);
        let reference = even_ogden();
        agree::<_, 3, 9>(&reference.model(), &f, ad::psi_stress_tangent(&reference, &f))?;
        let sd = SymmetricDirichlet::new(0.8).unwrap();
        agree::<_, 3, 9>(&sd, &f, ad::psi_stress_tangent(&SymmetricDirichletInF(0.8), &f))?;
    }

    /// Real exponents against AD over F through the eigenvalues of C
    /// (distinct σ, inverted or not).
    #[test]
    fn real_exponent_ogden_matches_ad_over_f(f in distinct_deformation3(), flip in any::<bool>()) {
        let f = maybe_inverted(f, flip);
        let reference = real_ogden();
        let ogden = Ogden::new(&reference.terms, reference.kappa).unwrap();
        agree::<_, 3, 9>(&ogden, &f, ad::psi_stress_tangent(&reference, &f))?;
    }

    /// A model in unsigned stretches ([`Stretches::Unsigned`]) against AD
    /// over F through the polar decomposition, at distinct and exactly
    /// repeated σ (F = I included), inverted or not, in 3D and 2D.
    #[test]
    fn unsigned_stretch_kernels_match_ad_through_the_polar_factor(
        f in distinct_deformation3(), r in repeated_deformation3(), g in deformation2(), flip in any::<bool>(),
    ) {
        for f in [f, r] {
            let f = maybe_inverted(f, flip);
            agree::<_, 3, 9>(&QuarticUnsigned, &f, ad::psi_stress_tangent(&QuarticInF, &f))?;
        }
        let g = maybe_inverted(g, flip);
        agree::<_, 2, 4>(&QuarticUnsigned, &g, ad::psi_stress_tangent(&QuarticInF, &g))?;
        // A mirrored F costs what F does.
        let mirrored = maybe_inverted(f, !flip);
        close(&[QuarticUnsigned.psi(&mirrored)], &[QuarticUnsigned.psi(&f)], 1e-13, 1.0)?;
    }

    /// Real exponents at repeated σ: the tangent against differences of P
    /// (P itself is checked against AD above), finite everywhere.
    #[test]
    fn real_exponent_ogden_tangent_at_repeated_stretches(f in repeated_deformation3(), flip in any::<bool>()) {
        let f = maybe_inverted(f, flip);
        let r = real_ogden();
        let ogden = Ogden::new(&r.terms, r.kappa).unwrap();
        let (psi, _, a) = ogden.psi_stress_tangent::<3, 9>(&f);
        prop_assert!(psi.is_finite());
        close(a.as_slice(), tangent_by_differences(&ogden, &f).as_slice(), 1e-9, 1.0)?;
    }

    /// The analytic projection (Abs and Clamp(0)) equals the numeric
    /// projection of the same tangent and is PSD.
    #[test]
    fn analytic_projection_matches_the_numeric_one(
        f in deformation3(), g in deformation2(), flip in any::<bool>(), squash in 0.3..1.0f64,
    ) {
        let f = maybe_inverted(f * Matrix3::from_diagonal(&Vector3::new(squash, 1.0, 1.0)), flip);
        let g = maybe_inverted(g * Matrix2::from_diagonal(&Vector2::new(squash, 1.0)), flip);
        let r = real_ogden();
        let ogden = Ogden::new(&r.terms, r.kappa).unwrap();
        let sd = SymmetricDirichlet::new(0.8).unwrap();
        for projection in [Projection::Abs, Projection::Clamp(0.0)] {
            check_projection!(&ogden, &f, projection, 3, 9);
            check_projection!(&sd, &f, projection, 3, 9);
            check_projection!(&ogden, &g, projection, 2, 4);
            check_projection!(&sd, &g, projection, 2, 4);
        }
    }
}

fn lame() -> Lame {
    Lame::from_young_poisson(2.5e3, 0.37).unwrap()
}

#[test]
fn the_rest_state_is_stress_free_with_the_linear_elastic_tangent() {
    let l = lame();
    let r = real_ogden();
    let ogden = Ogden::new(&r.terms, r.kappa).unwrap();
    let mu: f64 = 0.5 * r.terms.iter().map(|t| t.0 * t.1).sum::<f64>();
    let lambda = r.kappa - r.terms.iter().map(|t| t.0).sum::<f64>();
    for (m, mu, lambda) in [
        (ogden, mu, lambda),
        (Ogden::from_lame(l, 2.7).unwrap(), l.mu, l.lambda),
        (Ogden::from_lame(l, -1.3).unwrap(), l.mu, l.lambda),
    ] {
        let (psi, p, a) = m.psi_stress_tangent::<3, 9>(&Matrix3::identity());
        assert!(psi.abs() < 1e-14 && p.norm() < 1e-12 * mu, "{psi} {p}");
        let lin = linear_tangent::<3, 9>(mu, lambda);
        assert!((a - lin).norm() < 1e-12 * lin.norm(), "{a} vs {lin}");
        let (_, p2, a2) = m.psi_stress_tangent::<2, 4>(&Matrix2::identity());
        let lin2 = linear_tangent::<2, 4>(mu, lambda);
        assert!(p2.norm() < 1e-12 * mu && (a2 - lin2).norm() < 1e-12 * lin2.norm());
    }
    let sd = SymmetricDirichlet::new(l.mu).unwrap();
    let (psi, p, a) = sd.psi_stress_tangent::<3, 9>(&Matrix3::identity());
    let lin = linear_tangent::<3, 9>(l.mu, 0.0);
    assert!(psi == 0.0 && p.norm() < 1e-12 && (a - lin).norm() < 1e-12 * lin.norm());
}

#[test]
fn inverted_and_degenerate_states() {
    let r = real_ogden();
    let ogden = Ogden::new(&r.terms, r.kappa).unwrap();
    // Inverted: finite energy, and the volume term pushes back (ψ grows as
    // the element is inverted further).
    let inverted = |t: f64| Matrix3::from_diagonal(&Vector3::new(1.0, 1.0, -t));
    let (psi, p, a) = ogden.psi_stress_tangent::<3, 9>(&inverted(0.5));
    assert!(psi.is_finite() && p.iter().all(|x| x.is_finite()) && a.iter().all(|x| x.is_finite()));
    assert!(ogden.psi(&inverted(0.6)) > ogden.psi(&inverted(0.5)));
    // Mirror-symmetric: both orders of the two smallest magnitudes give the
    // same energy on an inverted element.
    let a1: Matrix3<f64> = Matrix3::from_diagonal(&Vector3::new(2.0, 0.7, -0.5));
    let a2: Matrix3<f64> = Matrix3::from_diagonal(&Vector3::new(2.0, 0.5, -0.7));
    assert!((ogden.psi(&a1) - ogden.psi(&a2)).abs() < 1e-14 * ogden.psi(&a1).abs());
    // Symmetric Dirichlet: +∞ with zero derivatives on a flat element.
    let sd = SymmetricDirichlet::new(1.0).unwrap();
    let flat = Matrix3::from_diagonal(&Vector3::new(1.0, 1.0, 0.0));
    let (psi, p, a) = sd.psi_stress_tangent::<3, 9>(&flat);
    assert!(psi == f64::INFINITY && p == Matrix3::zeros() && a == SMatrix::<f64, 9, 9>::zeros());
    assert_eq!(sd.psi(&flat), f64::INFINITY);
}

/// Far from unit size (F = 10⁻³⁰⁰ … 10³⁰⁰ times a generic, a graded and an
/// inverted F, where FᵀF under- or overflows) the signed SVD keeps its
/// relative accuracy (the NaN rule at those sizes is
/// `adversarial::densities_never_nan_far_from_unit_size`).
#[test]
fn the_signed_svd_is_scale_safe() {
    let generic = Matrix3::new(1.2, 0.1, -0.05, 0.02, 0.9, 0.1, 0.03, -0.1, 1.05);
    let graded = Matrix3::new(1e-3, 0.2, 0.0, 0.0, 1.0, 0.0, 0.0, 0.1, 3e2);
    for base in [generic, graded, -generic] {
        let reference = signed_svd(&base).unwrap().sigma;
        for k in (-300..=300).step_by(10) {
            let s = 10f64.powi(k);
            let svd = signed_svd(&(base * s)).unwrap();
            let err = (svd.sigma / s - reference).component_div(&reference).amax();
            assert!(err < 1e-14, "10^{k}: σ relative error {err:e}");
            let back = svd.u * Matrix3::from_diagonal(&svd.sigma) * svd.v.transpose();
            assert!(
                (back - base * s).norm() <= 1e-14 * (base * s).norm(),
                "10^{k}"
            );
        }
    }
}

#[test]
fn bad_parameters_are_rejected() {
    assert!(Ogden::new(&[], 1.0).is_err());
    assert!(Ogden::new(&[(1.0, 0.0)], 1.0).is_err());
    assert!(Ogden::new(&[(1.0, -2.0)], 1.0).is_err());
    assert!(Ogden::new(&[(f64::NAN, 2.0)], 1.0).is_err());
    assert!(Ogden::new(&[(1.0, 2.0)], f64::INFINITY).is_err());
    assert!(Ogden::new(&[(1.0, 2.0)], 0.0).is_err()); // bulk 0 − 1 + 2/3 < 0
    assert!(Ogden::new(&[(1.0, 2.0)], 1.0).is_ok());
    assert!(SymmetricDirichlet::new(0.0).is_err());
    assert!(SymmetricDirichlet::new(f64::NAN).is_err());
}

/// A clamped beam sags under gravity: a full Newton solve (quasi-static,
/// Abs-projected Hessians) converges for each built-in stretch model.
#[test]
fn newton_solves_a_sagging_beam_with_each_stretch_model() {
    fn solve<M: EnergyDensity + Clone + 'static>(m: M) -> f64 {
        let mesh = tet_box([6, 2, 2], Vector3::new(3.0, 1.0, 1.0));
        let mut sys = System::new();
        sys.add_tet_mesh("beam", &mesh, m, 1000.0).unwrap();
        sys.set_gravity(Vector3::new(0.0, 0.0, -9.81)).unwrap();
        for (v, p) in mesh.vertices.iter().enumerate() {
            if p.x == 0.0 {
                sys.fix_vertex(v).unwrap();
            }
        }
        let mut solver = QuasiStatic::with_settings(NewtonSettings {
            tolerance: 1e-9,
            ..Default::default()
        });
        solver.load_steps = 2;
        let report = solver.solve(&mut sys).unwrap();
        assert!(report.converged, "{report}");
        let tip = mesh
            .vertices
            .iter()
            .enumerate()
            .filter(|(_, p)| p.x == 3.0)
            .map(|(v, p)| sys.position(v).z - p.z)
            .sum::<f64>();
        assert!(tip < 0.0, "the beam sags");
        tip
    }
    let l = Lame::from_young_poisson(2e5, 0.3).unwrap();
    solve(Ogden::from_lame(l, 1.7).unwrap());
    let mu1 = 2.0 * l.mu / 1.7 * 0.9;
    solve(
        Ogden::new(
            &[(mu1, 1.7), (-0.1 * l.mu, -2.0)],
            l.lambda + mu1 - 0.1 * l.mu,
        )
        .unwrap(),
    );
    solve(SymmetricDirichlet::new(l.mu).unwrap());
}

#[test]
fn elements_and_the_checker_use_the_stretch_path() {
    let r = real_ogden();
    let ogden = Ogden::new(&r.terms, r.kappa).unwrap();
    let rest = [Vector3::zeros(), Vector3::x(), Vector3::y(), Vector3::z()];
    let tet = Tet4::new(&rest, ogden.clone()).unwrap();
    let f = Matrix3::new(1.1, 0.2, 0.0, -0.1, 0.9, 0.05, 0.0, 0.1, 1.2);
    let x = rest.map(|p| f * p);
    let (e, g, h) = tet.energy_gradient_hessian(&x);
    let (psi, p, a) = ogden.psi_stress_tangent::<3, 9>(&f);
    assert!((e - psi / 6.0).abs() < 1e-14);
    let (g2, h2) = tet.gradient_projected_hessian(&x, Projection::None);
    assert_eq!(g, g2);
    assert!((h - h2).norm() < 1e-12 * h.norm());
    assert!(p.norm() > 0.0 && a.norm() > 0.0);
    // Rotations: ψ invariant, P rotates with the frame.
    let q = deformation::rotation3_about(Vector3::new(0.3, -1.0, 0.2), 0.8);
    assert!((ogden.psi(&(q * f)) - psi).abs() < 1e-13);
    assert!((ogden.first_piola(&(q * f)) - q * p).norm() < 1e-12);
}
