//! Isotropic energies written in the invariants of C = FᵀF, and
//! differentiated there.
//!
//! An isotropic hyperelastic energy depends on F only through three
//! invariants,
//!
//! I₁ = tr C = ‖F‖²_F,  I₂ = ½(I₁² − tr C²),  J = det F
//!
//! (I₂ = ‖cof F‖²_F in 3D and J² in 2D; I₃ = det C = J²). Write
//! ψ̂(I₁, I₂, J) once as an [`IsotropicDensity`] and the type is an
//! [`EnergyDensity`]: AD then works over 3 numbers instead of the D² entries
//! of F, and the chain rule to F is closed form,
//!
//! P = Σₐ ψ̂ₐ ∂Iₐ/∂F,
//! ∂P/∂F = Σₐ ψ̂ₐ ∂²Iₐ/∂F² + Σₐ Σ_b ψ̂ₐ_b vec(∂Iₐ/∂F) vec(∂I_b/∂F)ᵀ,
//!
//! with ψ̂ₐ = ∂ψ̂/∂Iₐ and
//!
//! - ∂I₁/∂F = 2F, ∂²I₁/∂F_ij∂F_kl = 2 δᵢₖδⱼₗ;
//! - ∂I₂/∂F = 2(I₁F − FC), ∂²I₂/∂F_ij∂F_kl = 4 F_ij F_kl + 2 I₁ δᵢₖδⱼₗ
//!   − 2 (δᵢₖ C_jl + F_il F_kj + B_ik δⱼₗ), B = FFᵀ;
//! - ∂J/∂F = cof F, ∂²J/∂F_ij∂F_kl = Σ εᵢₖₘ εⱼₗₙ F_mn in 3D, εᵢₖεⱼₗ in 2D
//!   ([`det_hessian`](crate::math::det_hessian)).
//!
//! Terms whose ψ̂ derivative is zero are skipped, so a model that ignores
//! I₂ does not pay for it. The projected tangent uses the analytic
//! eigensystem of Smith, De Goes and Kim (2019) in 3D
//! ([`project_isotropic_tangent`](crate::projection::project_isotropic_tangent)), with the singular-value quotients in
//! closed form from the same three derivatives (one AD pass serves the
//! tangent and its projection; no division by σᵢ − σⱼ):
//! shear (ψ̂ᵢ − ψ̂ⱼ)/(σᵢ − σⱼ) = 2ψ̂₁ + 2ψ̂₂(σₖ² − σᵢσⱼ) − ψ̂_J σₖ and
//! rotation (ψ̂ᵢ + ψ̂ⱼ)/(σᵢ + σⱼ) = 2ψ̂₁ + 2ψ̂₂(σₖ² + σᵢσⱼ) + ψ̂_J σₖ,
//! {i, j, k} = {0, 1, 2}.
//! For a model that ignores I₂ (Neo-Hookean, Yeoh, Gent, …) these give a
//! test without singular values that passes a tangent above the
//! projection's floor unchanged, from ψ̂'s derivatives and two eigenvalue
//! bounds of C; only the tangents it cannot clear go on to the projection's
//! 9 × 9 LDLᵀ test and, if indefinite, to the SVD.
//!
//! Reference: Bonet & Wood, *Nonlinear Continuum Mechanics for Finite
//! Element Analysis* (2008), §6.4; Smith, De Goes, Kim, "Analytic
//! Eigensystems for Isotropic Distortion Energies", TOG 38(1), 2019.
//!
//! ```
//! use ergon::prelude::*;
//!
//! /// Neo-Hookean, ψ = μ/2 (I₁ − D) − μ ln J + λ/2 ln² J.
//! struct MyNeoHookean { mu: f64, lambda: f64 }
//!
//! impl IsotropicDensity for MyNeoHookean {
//!     fn psi_invariants<T: Real>(&self, inv: &Invariants<T>) -> T {
//!         if inv.j <= 0.0 { return T::from(f64::INFINITY); }
//!         let ln_j = inv.j.ln();
//!         (inv.i1 - inv.dim as f64) * (0.5 * self.mu) - ln_j * self.mu
//!             + ln_j * ln_j * (0.5 * self.lambda)
//!     }
//! }
//!
//! let m = MyNeoHookean { mu: 1.0, lambda: 2.0 };
//! let f = Matrix3::new(1.1, 0.1, 0.0, 0.0, 0.9, 0.0, 0.0, 0.0, 1.0);
//! let (psi, p, a) = m.psi_stress_tangent::<3, 9>(&f); // invariant-space AD (`evaluate`)
//! let (psi_f, p_f, a_f) = ergon::ad::psi_stress_tangent::<_, 3, 9>(&m, &f); // AD over F
//! assert!((psi - psi_f).abs() < 1e-14 && (p - p_f).norm() < 1e-13);
//! assert!((a - a_f).norm() < 1e-12 * a.norm());
//! ```

use crate::density::EnergyDensity;
use crate::evaluation::{DensityEvaluation, Evaluation, Need};
use crate::math::{
    AssertDim, AssertSquare, cofactor, det, eigenvalues_within3, finite_entries,
    overflow_to_inadmissible, overflow_to_infinity,
};
use crate::projection::{Projection, StretchHessian, project_isotropic_in_place};
use crate::scalar::Real;
use nalgebra::{Matrix3, SMatrix, SVector, Vector3};

/// The invariants an isotropic energy depends on, for a D × D deformation
/// gradient F with C = FᵀF.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Invariants<T> {
    /// I₁ = tr C = ‖F‖²_F.
    pub i1: T,
    /// I₂ = ½(I₁² − tr C²) (‖cof F‖²_F in 3D, J² in 2D).
    pub i2: T,
    /// J = det F.
    pub j: T,
    /// The dimension D (2 or 3), for terms such as I₁ − D.
    pub dim: usize,
}

impl<T: Real> Invariants<T> {
    /// The invariants of F.
    pub fn of<const D: usize>(f: &SMatrix<T, D, D>) -> Self {
        let () = AssertDim::<D>::OK;
        // C = FᵀF entry by entry (nalgebra's generic product is slow for
        // dual scalars); tr C² = ‖C‖²_F as C is symmetric.
        let mut i1 = T::zero();
        let mut tr_c2 = T::zero();
        for j in 0..D {
            for i in 0..=j {
                let cij = (0..D).fold(T::zero(), |s, k| s + f[(k, i)] * f[(k, j)]);
                if i == j {
                    i1 += cij;
                    tr_c2 += cij * cij;
                } else {
                    tr_c2 += cij * cij * 2.0;
                }
            }
        }
        Self {
            i1,
            i2: (i1 * i1 - tr_c2) * 0.5,
            j: det(f),
            dim: D,
        }
    }

    /// I₃ = det C = J².
    pub fn i3(&self) -> T {
        self.j * self.j
    }
}

/// An isotropic hyperelastic energy density written as ψ̂(I₁, I₂, J) (see
/// the [module documentation](self)). Every `IsotropicDensity` is an
/// [`EnergyDensity`] whose stress and tangent come from AD over the three
/// invariants and the closed-form chain rule.
///
/// Return +∞ where the model is undefined (J ≤ 0 for a model with ln J):
/// P and the tangent are then zero, as for every [`EnergyDensity`].
///
/// The [`EnergyDensity`] impl is a blanket one, so a type implements one
/// trait or the other: a material that wants hand-coded kernels implements
/// [`EnergyDensity`] directly. (For the same reason ergon cannot offer
/// `impl EnergyDensity for &M`; wrap a reference in a newtype.)
pub trait IsotropicDensity: Send + Sync {
    /// ψ̂(I₁, I₂, J), energy per unit rest volume (or area in 2D).
    fn psi_invariants<T: Real>(&self, inv: &Invariants<T>) -> T;
}

/// ψ̂ and its first and second derivatives w.r.t. (I₁, I₂, J) at `inv`, by
/// second-order AD (one forward pass of a dense second-order dual over 3
/// numbers).
fn invariant_derivatives<M: IsotropicDensity + ?Sized>(
    m: &M,
    inv: &Invariants<f64>,
) -> (f64, Vector3<f64>, Matrix3<f64>) {
    crate::ad::forward_hessian(
        |x| psi_at(m, x, inv.dim),
        &Vector3::new(inv.i1, inv.i2, inv.j),
    )
}

/// ψ̂ at the invariants x = (I₁, I₂, J) of a `dim`-dimensional F, for the
/// AD passes over those three numbers.
fn psi_at<M: IsotropicDensity + ?Sized, T: Real>(m: &M, x: &Vector3<T>, dim: usize) -> T {
    m.psi_invariants(&Invariants {
        i1: x[0],
        i2: x[1],
        j: x[2],
        dim,
    })
}

/// ∂I₁/∂F, ∂I₂/∂F and ∂J/∂F; ∂I₂/∂F = 2(I₁F − FFᵀF) only if `with_i2`
/// (zero otherwise: ψ̂ does not depend on I₂).
fn invariant_gradients<const D: usize>(
    f: &SMatrix<f64, D, D>,
    i1: f64,
    with_i2: bool,
) -> [SMatrix<f64, D, D>; 3] {
    let g2 = if with_i2 {
        (f * i1 - f * (f.transpose() * f)) * 2.0
    } else {
        SMatrix::zeros()
    };
    [f * 2.0, g2, cofactor(f)]
}

/// H += s ∂²J/∂F² on the lower triangle: in 3D ∂²J/∂F_ij∂F_kl =
/// Σ εᵢₖₘ εⱼₗₙ F_mn (nonzero for i ≠ k and j ≠ l), in 2D εᵢₖ εⱼₗ.
pub(crate) fn add_det_hessian<const D: usize, const DD: usize>(
    h: &mut SMatrix<f64, DD, DD>,
    f: &SMatrix<f64, D, D>,
    s: f64,
) {
    if D == 2 {
        // vec order (0,0), (1,0), (0,1), (1,1): J = F₀₀F₁₁ − F₁₀F₀₁.
        h[(3, 0)] += s;
        h[(2, 1)] -= s;
        return;
    }
    // ε(i, k, m) for distinct i, k (m = 3 − i − k): +1 for cyclic order.
    let eps = |i: usize, k: usize| if (k + 3 - i) % 3 == 1 { 1.0 } else { -1.0 };
    for l in 0..3 {
        for k in 0..3 {
            let col = k + 3 * l;
            for j in 0..3 {
                if j == l {
                    continue;
                }
                for i in 0..3 {
                    let row = i + 3 * j;
                    if i == k || row < col {
                        continue;
                    }
                    let v = eps(i, k) * eps(j, l) * f[(3 - i - k, 3 - j - l)];
                    h[(row, col)] += s * v;
                }
            }
        }
    }
}

/// H += Σₐ Σ_b cₐ_b vec(Gₐ) vec(G_b)ᵀ on the lower triangle (r ≥ c), for
/// the symmetric c: one rank-one update vec(Gₐ) vec(Σ_b cₐ_b G_b)ᵀ per
/// nonzero row a of c (instead of two per nonzero pair). Inlined, so that
/// it is compiled for the caller's target features.
#[inline(always)]
pub(crate) fn add_gram<const D: usize, const DD: usize, const N: usize>(
    h: &mut SMatrix<f64, DD, DD>,
    g: &[SMatrix<f64, D, D>; N],
    c: &SMatrix<f64, N, N>,
) {
    for (x, gx) in g.iter().enumerate() {
        if c.row(x).iter().all(|&v| v == 0.0) {
            continue;
        }
        let mut w = SMatrix::<f64, D, D>::zeros();
        for (y, gy) in g.iter().enumerate() {
            let s = c[(x, y)];
            if s != 0.0 {
                w += gy * s;
            }
        }
        let (u, w) = (gx.as_slice(), w.as_slice());
        for col in 0..DD {
            let wc = w[col];
            for r in col..DD {
                h[(r, col)] += u[r] * wc;
            }
        }
    }
}

/// H += s ∂²I₂/∂F² on the lower triangle (module documentation).
pub(crate) fn add_i2_hessian<const D: usize, const DD: usize>(
    h: &mut SMatrix<f64, DD, DD>,
    f: &SMatrix<f64, D, D>,
    i1: f64,
    s: f64,
) {
    let c = f.transpose() * f;
    let b = f * f.transpose();
    for l in 0..D {
        for k in 0..D {
            let col = k + D * l;
            for j in 0..D {
                for i in 0..D {
                    let row = i + D * j;
                    if row < col {
                        continue;
                    }
                    let mut v = 4.0 * f[(i, j)] * f[(k, l)] - 2.0 * f[(i, l)] * f[(k, j)];
                    if i == k {
                        v -= 2.0 * c[(j, l)];
                    }
                    if j == l {
                        v -= 2.0 * b[(i, k)];
                        if i == k {
                            v += 2.0 * i1;
                        }
                    }
                    h[(row, col)] += s * v;
                }
            }
        }
    }
}

impl<M: IsotropicDensity> EnergyDensity for M {
    /// ψ̂ at the invariants of F; for finite F, +∞ rather than NaN where an
    /// invariant or ψ̂ overflows ([`overflow_to_infinity`]).
    fn psi<T: Real, const D: usize>(&self, f: &SMatrix<T, D, D>) -> T {
        overflow_to_infinity(self.psi_invariants(&Invariants::of(f)), || {
            finite_entries(f)
        })
    }

    /// AD over (I₁, I₂, J) and the closed-form chain rule: first-order for
    /// `Gradient`; for `Hessian(p)` one second-order pass shared by the
    /// tangent and its analytic projection (3D; the numeric projection in
    /// 2D). Inlined: it only dispatches, so a caller asking for P alone
    /// (MPM) never writes the tangent.
    #[inline(always)]
    fn evaluate<const D: usize, const DD: usize>(
        &self,
        f: &SMatrix<f64, D, D>,
        need: Need,
    ) -> DensityEvaluation<D, DD> {
        let mut e = Evaluation::value_only(0.0);
        match need {
            Need::Energy => {
                let psi = self.psi_invariants(&Invariants::of(f));
                e.value = overflow_to_infinity(psi, || finite_entries(f));
            }
            Need::Gradient => (e.value, e.gradient) = psi_stress(self, f),
            Need::Hessian(projection) => hessian_into(self, f, projection, &mut e),
        }
        e
    }
}

/// ψ and P by first-order AD over (I₁, I₂, J) and the chain rule.
fn psi_stress<M: IsotropicDensity, const D: usize>(
    m: &M,
    f: &SMatrix<f64, D, D>,
) -> (f64, SMatrix<f64, D, D>) {
    let inv = Invariants::of(f);
    let (psi, d) = crate::ad::forward_gradient_of(
        |x| psi_at(m, x, inv.dim),
        &Vector3::new(inv.i1, inv.i2, inv.j),
    );
    let mut p = combine(&invariant_gradients(f, inv.i1, d[1] != 0.0), &d);
    let psi = overflow_to_inadmissible(psi, &mut [p.as_mut_slice()], || finite_entries(f));
    (psi, p)
}

/// ψ, P and the tangent projected as `projection` says, written into the
/// zero evaluation `e`: one second-order pass over (I₁, I₂, J), the chain
/// rule, then the analytic projection from the same derivatives. Where the
/// CPU has AVX2, all of it (ψ̂'s AD pass included) is compiled for AVX2:
/// the same operations in the same order (no fused multiply-add), so the
/// same bits, with wider vectors for the chain rule's 9 × 9 updates.
fn hessian_into<M: IsotropicDensity, const D: usize, const DD: usize>(
    m: &M,
    f: &SMatrix<f64, D, D>,
    projection: Projection,
    e: &mut DensityEvaluation<D, DD>,
) {
    #[cfg(target_arch = "x86_64")]
    if crate::linalg::has_avx2() {
        // SAFETY: the CPU has AVX2 (checked just above).
        return unsafe { hessian_into_avx2(m, f, projection, e) };
    }
    hessian_into_baseline(m, f, projection, e);
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn hessian_into_avx2<M: IsotropicDensity, const D: usize, const DD: usize>(
    m: &M,
    f: &SMatrix<f64, D, D>,
    projection: Projection,
    e: &mut DensityEvaluation<D, DD>,
) {
    hessian_into_baseline(m, f, projection, e);
}

#[inline(always)]
fn hessian_into_baseline<M: IsotropicDensity, const D: usize, const DD: usize>(
    m: &M,
    f: &SMatrix<f64, D, D>,
    projection: Projection,
    e: &mut DensityEvaluation<D, DD>,
) {
    let inv = Invariants::of(f);
    let derivatives = invariant_derivatives(m, &inv);
    let psi = chain_rule_into(f, &inv, derivatives, &mut e.gradient, &mut e.hessian);
    e.value = overflow_to_inadmissible(
        psi,
        &mut [e.gradient.as_mut_slice(), e.hessian.as_mut_slice()],
        || finite_entries(f),
    );
    if !e.value.is_finite() {
        return;
    }
    let (_, d, dd) = &derivatives;
    let cleared = D == 3
        && projection != Projection::None
        && without_i2_clears_floor(
            &Matrix3::from_column_slice(f.as_slice()),
            &inv,
            d,
            dd,
            projection.floor(),
        );
    if !cleared {
        project_isotropic_in_place(f, &mut e.hessian, projection, true, |s| {
            stretch_hessian(&derivatives, s)
        });
        overflow_to_inadmissible(0.0, &mut [e.hessian.as_mut_slice()], || finite_entries(f));
    }
}

/// ψ, with P and ∂P/∂F written over `p` and added to the zero `a`, from
/// ψ̂'s derivatives (module documentation). Inlined, so that it is
/// compiled for the caller's target features.
#[inline(always)]
fn chain_rule_into<const D: usize, const DD: usize>(
    f: &SMatrix<f64, D, D>,
    inv: &Invariants<f64>,
    (psi, d, dd): (f64, Vector3<f64>, Matrix3<f64>),
    p: &mut SMatrix<f64, D, D>,
    a: &mut SMatrix<f64, DD, DD>,
) -> f64 {
    let () = AssertSquare::<D, DD>::OK;
    let uses_i2 = d[1] != 0.0 || dd.row(1).iter().any(|&x| x != 0.0);
    let g = invariant_gradients(f, inv.i1, uses_i2);
    *p = combine(&g, &d);
    // Σₐ ψ̂ₐ ∂²Iₐ/∂F²
    if d[0] != 0.0 {
        for r in 0..DD {
            a[(r, r)] += 2.0 * d[0];
        }
    }
    if d[1] != 0.0 {
        add_i2_hessian(a, f, inv.i1, d[1]);
    }
    if d[2] != 0.0 {
        add_det_hessian(a, f, d[2]);
    }
    // Σₐ Σ_b ψ̂ₐ_b vec(∂Iₐ) vec(∂I_b)ᵀ = Σₐ vec(∂Iₐ) vec(Σ_b ψ̂ₐ_b ∂I_b)ᵀ
    add_gram(a, &g, &dd);
    for c in 0..DD {
        for r in 0..c {
            a[(r, c)] = a[(c, r)];
        }
    }
    psi
}

/// Σₐ dₐ gₐ, skipping zero coefficients.
fn combine<const D: usize>(g: &[SMatrix<f64, D, D>; 3], d: &SVector<f64, 3>) -> SMatrix<f64, D, D> {
    let mut p = SMatrix::zeros();
    for (ga, &da) in g.iter().zip(d.iter()) {
        if da != 0.0 {
            p += ga * da;
        }
    }
    p
}

/// [`I1JDerivatives::tangent_above`] for ψ̂'s derivatives `d`, `dd` (over
/// I₁, I₂, J) at `inv`; `false` for a ψ̂ that uses I₂ (ψ̂₂ or any ψ̂₂ₓ
/// nonzero).
#[inline(always)]
fn without_i2_clears_floor(
    f: &Matrix3<f64>,
    inv: &Invariants<f64>,
    d: &Vector3<f64>,
    dd: &Matrix3<f64>,
    floor: f64,
) -> bool {
    if d[1] != 0.0 || dd.row(1).iter().any(|&x| x != 0.0) {
        return false;
    }
    I1JDerivatives {
        invariants: *inv,
        d1: d[0],
        dj: d[2],
        d11: dd[(0, 0)],
        d1j: dd[(0, 2)],
        djj: dd[(2, 2)],
    }
    .tangent_above(f, floor)
}

/// The first and second derivatives of an isotropic energy ψ̂(I₁, J) (one
/// that ignores I₂) at the invariants of a 3 × 3 F: what
/// [`tangent_above`](Self::tangent_above) reads to show, without singular
/// values, that the tangent ∂²ψ/∂F² needs no projection. The invariant
/// family uses it for every model that ignores I₂; a hand-coded kernel of
/// such a ψ (the built-in stable Neo-Hookean) fills it from its closed
/// forms and skips the projection where it answers `true`.
///
/// In the singular-value basis the tangent's eigenvalues are (module
/// documentation) the pair modes 2ψ̂₁ ∓ ψ̂_J σₖ and
/// those of the scaling block
///
/// S = 2ψ̂₁ I + ψ̂_J M + U K Uᵀ, M the 3 × 3 with zero diagonal and
/// Mᵢⱼ = σₖ, U = (u v) with uᵢ = σᵢ, vᵢ = J/σᵢ, and
/// K = ((4ψ̂₁₁, 2ψ̂₁_J), (2ψ̂₁_J, ψ̂_JJ)).
///
/// With M = vvᵀ/J − diag(J/σᵢ²) this is the sum of
/// diag(2ψ̂₁ − ψ̂_J J/σᵢ²) and the rank-2 part U K′ Uᵀ,
/// K′ = K + diag(0, ψ̂_J/J). The rank-2 part's smallest eigenvalue is
/// min(0, λ_min(K′G)) with the Gram matrix G = UᵀU =
/// ((I₁, 3J), (3J, I₂)), all invariants. So with a = 2ψ̂₁ − floor − margin
/// and s = a + min(0, λ_min(K′G)) (Weyl's inequality), every eigenvalue
/// clears the floor if a > 0, s > 0 and
///
/// - |ψ̂_J| σ_max ≤ a (the pairs), i.e. λ_max(C) ≤ (a/|ψ̂_J|)²;
/// - where ψ̂_J J > 0, ψ̂_J J/σ_min² < s, i.e. λ_min(C) > ψ̂_J J/s,
///
/// both by Sylvester's criterion ([`eigenvalues_within3`]). For the
/// Neo-Hookean (K′ = diag(0, λ/J²) ⪰ 0) these are exactly the conditions of
/// the hand-coded kernel's test.
///
/// The margin, 10⁻⁸ of a bound on the tangent's spectral radius (from the
/// same derivatives and invariants), keeps the block's condition number
/// above the floor below 10⁸, where [`psd_above`](crate::projection::psd_above)
/// cannot fail in f64: `true` here implies that test's `true`, so the
/// tangent returned unchanged is the one the analytic projection would
/// have returned. `false` leaves the decision to it.
///
/// ```
/// use ergon::prelude::*;
/// use ergon::projection::psd_above;
///
/// // Neo-Hookean, ψ̂ = μ/2 (I₁ − 3) − μ ln J + λ/2 ln² J, at a stretched F.
/// let (mu, lambda) = (1.0_f64, 4.0_f64);
/// let f = Matrix3::<f64>::new(1.2, 0.1, -0.05, 0.02, 0.9, 0.1, 0.03, -0.1, 1.05);
/// let invariants = Invariants::of(&f);
/// let (j, ln_j) = (invariants.j, invariants.j.ln());
/// let d = I1JDerivatives {
///     invariants,
///     d1: 0.5 * mu,
///     dj: (lambda * ln_j - mu) / j,
///     d11: 0.0,
///     d1j: 0.0,
///     djj: (mu + lambda - lambda * ln_j) / (j * j),
/// };
/// assert!(d.tangent_above(&f, 0.0));
/// // The tangent itself (AD over the 9 entries of F) agrees.
/// struct Nh(f64, f64);
/// impl IsotropicDensity for Nh {
///     fn psi_invariants<T: Real>(&self, inv: &Invariants<T>) -> T {
///         let ln_j = inv.j.ln();
///         (inv.i1 - 3.0) * (0.5 * self.0) - ln_j * self.0 + ln_j * ln_j * (0.5 * self.1)
///     }
/// }
/// let (_, _, a) = ergon::ad::psi_stress_tangent::<_, 3, 9>(&Nh(mu, lambda), &f);
/// assert!(psd_above(&a, 0.0));
/// // Under strong compression the rotation modes go negative: no claim.
/// let g = Matrix3::from_diagonal(&Vector3::<f64>::new(0.3, 1.0, 1.0));
/// let inv = Invariants::of(&g);
/// let ln_j = inv.j.ln();
/// let d = I1JDerivatives {
///     invariants: inv,
///     dj: (lambda * ln_j - mu) / inv.j,
///     djj: (mu + lambda - lambda * ln_j) / (inv.j * inv.j),
///     ..d
/// };
/// assert!(!d.tangent_above(&g, 0.0));
/// let (_, _, a) = ergon::ad::psi_stress_tangent::<_, 3, 9>(&Nh(mu, lambda), &g);
/// assert!(!psd_above(&a, 0.0));
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct I1JDerivatives {
    /// I₁, I₂ and J of F (3D).
    pub invariants: Invariants<f64>,
    /// ψ̂₁ = ∂ψ̂/∂I₁.
    pub d1: f64,
    /// ψ̂_J = ∂ψ̂/∂J.
    pub dj: f64,
    /// ψ̂₁₁ = ∂²ψ̂/∂I₁².
    pub d11: f64,
    /// ψ̂₁_J = ∂²ψ̂/∂I₁∂J.
    pub d1j: f64,
    /// ψ̂_JJ = ∂²ψ̂/∂J².
    pub djj: f64,
}

impl I1JDerivatives {
    /// `true` when every eigenvalue of ∂²ψ/∂F² at the 3 × 3 `f` (the F of
    /// [`Self::invariants`]) is at least `floor` plus the margin (type
    /// documentation); `false` when that cannot be shown this way (then
    /// test the tangent itself, e.g. with [`project_isotropic_in_place`]).
    /// Inlined, so that it is compiled for the caller's target features.
    #[inline(always)]
    pub fn tangent_above(&self, f: &Matrix3<f64>, floor: f64) -> bool {
        let Invariants { i1, i2, j, .. } = self.invariants;
        let radius = self.radius();
        let lowest = 2.0 * self.d1 - floor - 1e-8 * radius;
        if !(lowest > 0.0 && radius.is_finite() && j.is_normal()) {
            return false;
        }
        let (k11, k12, k22) = (4.0 * self.d11, 2.0 * self.d1j, self.djj + self.dj / j);
        let rank2 = if k11 >= 0.0 && k22 >= 0.0 && k11 * k22 >= k12 * k12 {
            0.0
        } else {
            // λ_min(K′G) = (t − √(t² − 4δ))/2, t = tr(K′G), δ = det K′ det G
            // (det G ≥ 0: Cauchy–Schwarz), in the form without cancellation.
            let t = k11 * i1 + 6.0 * k12 * j + k22 * i2;
            let delta = (k11 * k22 - k12 * k12) * (i1 * i2 - 9.0 * j * j);
            let root = (t * t - 4.0 * delta).max(0.0).sqrt();
            let low = if t >= 0.0 {
                2.0 * delta / (t + root)
            } else {
                0.5 * (t - root)
            };
            low.min(0.0)
        };
        let scaling = lowest + rank2;
        if scaling.is_nan() || scaling <= 0.0 {
            return false;
        }
        let hi = if self.dj == 0.0 {
            f64::INFINITY
        } else {
            let s = lowest / self.dj.abs();
            s * s
        };
        let lo = if self.dj * j > 0.0 {
            self.dj * j / scaling
        } else {
            f64::NEG_INFINITY
        };
        eigenvalues_within3(&(f.transpose() * f), lo, hi)
    }

    /// A bound on the tangent's spectral radius: ρ ≤ 2|ψ̂₁| + |ψ̂_J|
    /// ‖∂²J/∂F²‖ + Σₐ_b |ψ̂ₐ_b| ‖∂Iₐ/∂F‖ ‖∂I_b/∂F‖, with ‖∂²J/∂F²‖²_F = 4 I₁,
    /// ‖∂I₁/∂F‖² = 4 I₁, ‖∂J/∂F‖² = ‖cof F‖² = I₂ and 2√(I₁I₂) ≤ I₁ + I₂:
    /// no pass over the 81 entries.
    #[inline(always)]
    fn radius(&self) -> f64 {
        let Invariants { i1, i2, .. } = self.invariants;
        2.0 * self.d1.abs()
            + 2.0 * self.dj.abs() * i1.sqrt()
            + 4.0 * self.d11.abs() * i1
            + 2.0 * self.d1j.abs() * (i1 + i2)
            + self.djj.abs() * i2
    }
}

/// ∂²ψ̂/∂σᵢ∂σⱼ and the pair quotients of [`StretchHessian`] from ψ̂'s
/// derivatives in invariant space, at signed singular values σ.
fn stretch_hessian(
    (_, d, dd): &(f64, Vector3<f64>, Matrix3<f64>),
    s: &Vector3<f64>,
) -> StretchHessian {
    let (s0, s1, s2) = (s[0], s[1], s[2]);
    let sq = s.map(|x| x * x);
    let i1 = sq.sum();
    // ∂Iₐ/∂σᵢ as the columns of a 3 × 3 (row i, column a).
    let other = |i: usize| match i {
        0 => s1 * s2,
        1 => s0 * s2,
        _ => s0 * s1,
    };
    let di = Matrix3::from_fn(|i, a| match a {
        0 => 2.0 * s[i],
        1 => 2.0 * s[i] * (i1 - sq[i]),
        _ => other(i),
    });
    let third = |i: usize, j: usize| s[3 - i - j];
    // (∂I/∂σ) ψ̂'' (∂I/∂σ)ᵀ, the Gram part of the scaling block.
    let gram = di * dd * di.transpose();
    let mut scaling = Matrix3::zeros();
    for j in 0..3 {
        for i in 0..3 {
            let second = if i == j {
                2.0 * d[0] + 2.0 * d[1] * (i1 - sq[i])
            } else {
                4.0 * d[1] * s[i] * s[j] + d[2] * third(i, j)
            };
            scaling[(i, j)] = second + gram[(i, j)];
        }
    }
    let (mut shear, mut rotation) = ([0.0; 3], [0.0; 3]);
    for (p, (i, j)) in [(0, 1), (0, 2), (1, 2)].into_iter().enumerate() {
        let k = third(i, j);
        let (kk, ij) = (k * k, s[i] * s[j]);
        shear[p] = 2.0 * d[0] + 2.0 * d[1] * (kk - ij) - d[2] * k;
        rotation[p] = 2.0 * d[0] + 2.0 * d[1] * (kk + ij) + d[2] * k;
    }
    StretchHessian {
        scaling,
        shear,
        rotation,
    }
}

#[cfg(all(test, target_arch = "x86_64"))]
mod tests {
    use super::*;

    /// A compressible Mooney–Rivlin-type model: every invariant, curved in
    /// each (the layer rules keep `energies/` out of this module's tests).
    struct Model;

    impl IsotropicDensity for Model {
        fn psi_invariants<T: Real>(&self, inv: &Invariants<T>) -> T {
            if inv.j <= 0.0 {
                return T::from(f64::INFINITY);
            }
            let ln_j = inv.j.ln();
            let (x1, x2) = (inv.i1 - 3.0, inv.i2 - 3.0);
            x1 * 3.0 + x1 * x1 * 0.4 + x2 * 1.5 + x1 * x2 * 0.2 - ln_j * 9.0 + ln_j * ln_j * 20.0
        }
    }

    /// Isochoric Yeoh-type: ψ̂ of Ī₁ = J^(−2/3) I₁ and J (a ψ̂₁_J cross
    /// term, an indefinite K′ of [`without_i2_clears_floor`] at many F).
    struct Isochoric;

    impl IsotropicDensity for Isochoric {
        fn psi_invariants<T: Real>(&self, inv: &Invariants<T>) -> T {
            if inv.j <= 0.0 {
                return T::from(f64::INFINITY);
            }
            let x = inv.i1 * inv.j.powf(-2.0 / 3.0) - 3.0;
            let dj = inv.j - 1.0;
            x * 5.0 + x * x * 1.0 + x * x * x * 0.1 + dj * dj * 40.0
        }
    }

    /// Neo-Hookean in I₁ and ln J (K′ ⪰ 0), and a compressible model
    /// defined for inverted F (J < 0: ψ̂_J J of either sign).
    struct Plain {
        inverted: bool,
    }

    impl IsotropicDensity for Plain {
        fn psi_invariants<T: Real>(&self, inv: &Invariants<T>) -> T {
            if self.inverted {
                let dj = inv.j - 1.0;
                return (inv.i1 - 3.0) * 2.0
                    + (inv.i1 - 3.0) * (inv.i1 - 3.0) * 0.3
                    + dj * dj * 6.0;
            }
            if inv.j <= 0.0 {
                return T::from(f64::INFINITY);
            }
            let ln_j = inv.j.ln();
            (inv.i1 - 3.0) * 0.5 - ln_j + ln_j * ln_j * 2.0
        }
    }

    /// ψ̂ = 2(I₁ − 3) + 10 (J − 1)² + (I₁ − 3)(J − 1): K′ indefinite
    /// everywhere (ψ̂₁₁ = 0, ψ̂₁_J ≠ 0), defined for inverted F.
    struct Coupled;

    impl IsotropicDensity for Coupled {
        fn psi_invariants<T: Real>(&self, inv: &Invariants<T>) -> T {
            let (x, dj) = (inv.i1 - 3.0, inv.j - 1.0);
            x * 2.0 + dj * dj * 10.0 + x * dj
        }
    }

    /// Pseudo-random F = I + `scale` · noise.
    fn deformations(seed: u64, count: usize, scale: f64) -> Vec<Matrix3<f64>> {
        let mut r = crate::linalg::Lcg(seed);
        let mut next = || r.unit() - 0.5;
        (0..count)
            .map(|_| Matrix3::identity() + Matrix3::from_fn(|_, _| scale * next()))
            .collect()
    }

    /// Every tangent [`without_i2_clears_floor`] passes has its smallest
    /// eigenvalue above the floor, and the route through it returns the
    /// bits of the analytic projection of the same tangent, whose spectral
    /// radius is within [`I1JDerivatives::radius`]; it passes most
    /// of the tangents that are above the floor (≥ 85 %: it is not
    /// vacuous), and none of a model that uses I₂. (Near rest the
    /// Neo-Hookean's rotation modes are ≈ 0, on either side of the floor 0.)
    #[test]
    fn the_sigma_free_test_passes_only_tangents_above_the_floor() {
        fn check<M: IsotropicDensity>(m: &M, allow_inverted: bool) -> (usize, usize) {
            let (mut passed, mut above) = (0, 0);
            for (seed, scale) in [(1, 0.1), (2, 0.4), (3, 0.8), (4, 1.6)] {
                for f in deformations(seed, 400, scale) {
                    if f.determinant() <= 0.0 && !allow_inverted {
                        continue;
                    }
                    let mut raw = Evaluation::value_only(0.0);
                    hessian_into_baseline::<_, 3, 9>(m, &f, Projection::None, &mut raw);
                    if !raw.value.is_finite() {
                        continue;
                    }
                    let inv = Invariants::of(&f);
                    let (_, d, dd) = invariant_derivatives(m, &inv);
                    let eigenvalues = raw.hessian.symmetric_eigen().eigenvalues;
                    let lowest = eigenvalues.min();
                    if d[1] == 0.0 && dd.row(1).iter().all(|&x| x == 0.0) {
                        let radius = eigenvalues.amax();
                        let bound = I1JDerivatives {
                            invariants: inv,
                            d1: d[0],
                            dj: d[2],
                            d11: dd[(0, 0)],
                            d1j: dd[(0, 2)],
                            djj: dd[(2, 2)],
                        }
                        .radius();
                        assert!(radius <= bound, "F = {f}");
                    }
                    for projection in [
                        Projection::Clamp(0.0),
                        Projection::Abs,
                        Projection::Clamp(3.0),
                    ] {
                        let floor = projection.floor();
                        let pass = without_i2_clears_floor(&f, &inv, &d, &dd, floor);
                        above += usize::from(lowest >= floor);
                        if pass {
                            passed += 1;
                            assert!(lowest >= floor, "F = {f}, λ_min {lowest} < floor {floor}");
                        }
                        let mut fused = Evaluation::value_only(0.0);
                        hessian_into_baseline::<_, 3, 9>(m, &f, projection, &mut fused);
                        let analytic = crate::projection::project_isotropic(
                            &f,
                            &raw.hessian,
                            projection,
                            true,
                            |s| stretch_hessian(&(0.0, d, dd), s),
                        );
                        assert_eq!(fused.hessian, analytic, "F = {f}, {projection:?}");
                    }
                }
            }
            (passed, above)
        }
        let nh = Plain { inverted: false };
        // Of the tangents above the floor, the test passes 93–95 %.
        for (name, (passed, above)) in [
            ("Neo-Hookean", check(&nh, false)),
            ("inverted", check(&Plain { inverted: true }, true)),
            ("isochoric", check(&Isochoric, false)),
            ("coupled", check(&Coupled, true)),
        ] {
            assert!(20 * passed >= 17 * above, "{name}: {passed} of {above}");
        }
        // A model that uses I₂ is never passed.
        assert_eq!(check(&Model, false).0, 0);
    }

    /// The AVX2 build of the Hessian kernel has the baseline's bits (ψ, P
    /// and the projected tangent), inverted F included.
    #[test]
    fn the_avx2_kernel_has_the_baseline_bits() {
        if !crate::linalg::has_avx2() {
            return;
        }
        let m = Model;
        for f in [
            Matrix3::new(1.1, 0.2, -0.05, 0.1, 0.95, 0.08, -0.03, 0.12, 1.05),
            Matrix3::new(0.6, -0.3, 0.2, 0.4, 1.5, 0.1, 0.0, -0.2, 0.8),
            Matrix3::from_diagonal(&Vector3::new(1.0, 1.1, -0.9)),
            Matrix3::identity(),
        ] {
            for projection in [Projection::None, Projection::Clamp(0.0), Projection::Abs] {
                let mut base = Evaluation::value_only(0.0);
                hessian_into_baseline::<_, 3, 9>(&m, &f, projection, &mut base);
                let mut avx2 = Evaluation::value_only(0.0);
                // SAFETY: the CPU has AVX2 (checked above).
                unsafe { hessian_into_avx2::<_, 3, 9>(&m, &f, projection, &mut avx2) };
                crate::evaluation::assert_same_bits(&base, &avx2);
            }
        }
    }
}
