//! Isotropic energies written in the principal stretches σᵢ (the signed
//! singular values of F), and differentiated there.
//!
//! Write ψ̂(σ₁, σ₂, σ₃) (ψ̂(σ₁, σ₂) in 2D) once as a [`StretchDensity`] and
//! add `stretch_kernels!();` to an `impl EnergyDensity` block: AD then works
//! over 2 or 3 numbers instead of the D² entries of F, and the stress,
//! tangent and projected tangent follow in closed form from the
//! rotation-variant SVD F = U diag(σ) Vᵀ (U, V rotations, |σ₁| ≥ |σ₂| ≥ |σ₃|,
//! σ_D < 0 exactly when det F < 0, so an inverted element keeps a defined
//! energy):
//!
//! - P = U diag(ψ̂ᵢ) Vᵀ, ψ̂ᵢ = ∂ψ̂/∂σᵢ;
//! - ∂P/∂F has the eigensystem of Smith, De Goes and Kim (2019)
//!   ([`StretchHessian`](crate::projection::StretchHessian)): the D
//!   *scaling* modes vec(U diag(e) Vᵀ) with the D × D block ψ̂ᵢⱼ, and per
//!   pair (i, j) a *shear* mode vec(U (eᵢeⱼᵀ + eⱼeᵢᵀ) Vᵀ)/√2 with eigenvalue
//!   (ψ̂ᵢ − ψ̂ⱼ)/(σᵢ − σⱼ) and a *rotation* mode vec(U (eᵢeⱼᵀ − eⱼeᵢᵀ) Vᵀ)/√2
//!   with eigenvalue (ψ̂ᵢ + ψ̂ⱼ)/(σᵢ + σⱼ);
//! - the projected tangent is the same sum with every eigenvalue λ replaced
//!   by f(λ) ([`Projection`]) — exact, with no 9 × 9 eigen-solve (a 3 × 3
//!   Jacobi for the scaling block only when it is indefinite).
//!
//! **Repeated singular values.** ψ̂ is given as a black box, so the pair
//! quotients are difference quotients of its gradient. They are evaluated
//! as such only where the two stretches are well separated,
//! |σᵢ ∓ σⱼ| > 10⁻⁵ (|σᵢ| + |σⱼ|) (rounding error ≲ 10⁻¹¹ relative); closer
//! than that they take their limit from the stretch Hessian,
//! (ψ̂ᵢ − ψ̂ⱼ)/(σᵢ − σⱼ) → ½(ψ̂ᵢᵢ + ψ̂ⱼⱼ) − ψ̂ᵢⱼ and
//! (ψ̂ᵢ + ψ̂ⱼ)/(σᵢ + σⱼ) → ½(ψ̂ᵢᵢ + ψ̂ⱼⱼ) + ψ̂ᵢⱼ (truncation error
//! O(10⁻¹⁰) relative). So F = I and any repeated or sign-paired stretches
//! give finite, continuous tangents, and nothing divides by a vanishing
//! σᵢ ∓ σⱼ.
//!
//! **What ψ̂ must satisfy.** Isotropy makes ψ̂ symmetric under permutations
//! of the σᵢ; the signed SVD adds invariance under flipping the signs of
//! any two of them (diag(1, −1, −1) is a rotation), otherwise ψ(F) would
//! jump where the two smallest stretches swap on an inverted element. Write
//! stretch powers as (σ²)^(α/2) = |σ|^α and use J = Πσᵢ for the volume:
//! both are invariant. Return +∞ where the model is undefined.
//!
//! **Unsigned stretches.** A model defined through the polar decomposition
//! F = R S (R orthogonal, S = √(FᵀF)), such as corotated elasticity, is a
//! function of S's eigenvalues, the singular values σᵢ ≥ 0, and is not
//! invariant under the signed SVD's sign flips. It sets
//! [`StretchDensity::STRETCHES`] to [`Stretches::Unsigned`]: the kernels
//! then use F = U diag(σ) Vᵀ with σᵢ ≥ 0 (U a reflection when det F < 0);
//! the eigensystem above holds for any orthogonal U and V.
//!
//! ψ(F) itself ([`psi`], what AD over F and [`crate::check`] see) takes the
//! stretches' values from the same SVD and their derivatives from the
//! closed-form eigenvalues of C = FᵀF: exact away from repeated singular
//! values, where eigenvalues are not differentiable one by one (the kernels
//! above never differentiate through them).
//!
//! References: Smith, De Goes, Kim, "Analytic Eigensystems for Isotropic
//! Distortion Energies", TOG 38(1), 2019; Xu, Sin, Zhu, Barbič, "Nonlinear
//! Material Design Using Principal Stretches", TOG 34(4), 2015; Irving,
//! Teran, Fedkiw, "Invertible Finite Elements for Robust Simulation of
//! Large Deformation", SCA 2004 (rotation-variant SVD).
//!
//! ```
//! use ergon::prelude::*;
//!
//! /// ψ = μ/4 Σ (σᵢ² − 1)² + λ/2 (J − 1)² (even in each σᵢ, so it is
//! /// also invariant under the sign flips of the signed SVD).
//! struct MyModel { mu: f64, lambda: f64 }
//!
//! impl StretchDensity for MyModel {
//!     fn psi_stretches<T: Real, const D: usize>(&self, s: &SVector<T, D>) -> T {
//!         let j = s.iter().fold(T::one(), |p, &x| p * x);
//!         s.iter().fold(T::zero(), |acc, &x| acc + (x * x - 1.0) * (x * x - 1.0)) * (0.25 * self.mu)
//!             + (j - 1.0) * (j - 1.0) * (0.5 * self.lambda)
//!     }
//! }
//! impl EnergyDensity for MyModel {
//!     stretch_kernels!();
//! }
//!
//! let m = MyModel { mu: 1.0, lambda: 2.0 };
//! let f = Matrix3::new(1.1, 0.1, 0.0, 0.0, 0.9, 0.0, 0.0, 0.0, 1.0);
//! let (psi, p, a) = m.psi_stress_tangent::<3, 9>(&f); // AD over 3 stretches
//! let (psi_f, p_f, a_f) = ergon::ad::psi_stress_tangent::<_, 3, 9>(&m, &f); // AD over F
//! assert!((psi - psi_f).abs() < 1e-14 && (p - p_f).norm() < 1e-12);
//! assert!((a - a_f).norm() < 1e-10 * a.norm());
//! ```

use crate::evaluation::{DensityEvaluation, Evaluation, Need};
use crate::math::{
    AssertDim, AssertSquare, det, finite_entries, overflow_to_inadmissible, overflow_to_infinity,
};
use crate::projection::{Projection, jacobi_eigen_inlined, svd3_inlined};
use crate::scalar::Real;
use nalgebra::{Matrix3, SMatrix, SVector};

/// nalgebra's `SMatrix`, named by the kernel macros ([`stretch_kernels!`](crate::stretch_kernels),
/// [`fiber_kernels!`](crate::fiber_kernels)) without going through the prelude.
#[doc(hidden)]
pub use nalgebra::SMatrix as KernelMatrix;

/// An isotropic hyperelastic energy density written as ψ̂(σ) in the signed
/// principal stretches (see the [module documentation](self)).
///
/// A type implementing it becomes an [`EnergyDensity`](crate::EnergyDensity) with one line,
/// `impl EnergyDensity for MyModel { stretch_kernels!(); }`
/// ([`stretch_kernels!`](crate::stretch_kernels)), which routes ψ, P, the
/// tangent and the projected tangent through the stretch kernels. (A
/// blanket impl, as for [`IsotropicDensity`](crate::IsotropicDensity), is
/// not possible a second time: Rust would reject two blanket impls of
/// [`EnergyDensity`](crate::EnergyDensity).)
pub trait StretchDensity: Send + Sync {
    /// Which stretches ψ̂ is written in (default [`Stretches::Signed`]).
    const STRETCHES: Stretches = Stretches::Signed;

    /// ψ̂(σ₁, …, σ_D), energy per unit rest volume (area in 2D), for
    /// stretches sorted by magnitude; with [`Stretches::Signed`] the last
    /// one carries the sign of det F, with [`Stretches::Unsigned`] all are
    /// ≥ 0.
    fn psi_stretches<T: Real, const D: usize>(&self, sigma: &SVector<T, D>) -> T;
}

/// The singular values a [`StretchDensity`] is written in.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Stretches {
    /// The signed singular values of the rotation-variant SVD (U, V
    /// rotations, σ_D < 0 exactly when det F < 0): an inverted element has
    /// its own energy, which a model can use to push it back (module
    /// documentation).
    Signed,
    /// The singular values σᵢ ≥ 0, the eigenvalues of the polar factor
    /// S = √(FᵀF) (F = U diag(σ) Vᵀ with U a reflection when det F < 0): ψ
    /// depends on FᵀF alone, so a mirrored element costs what the unmirrored
    /// one does. For models defined through the polar decomposition
    /// F = R S, such as corotated elasticity and ARAP, whose ψ̂ in signed
    /// stretches, Σ(σᵢ − 1)², would not be invariant under the signed SVD's
    /// sign flips.
    ///
    /// ```
    /// use ergon::prelude::*;
    ///
    /// /// ψ = μ Σ (σᵢ − 1)²: the distance to the nearest rotation (ARAP).
    /// struct NearestRotation { mu: f64 }
    ///
    /// impl StretchDensity for NearestRotation {
    ///     const STRETCHES: Stretches = Stretches::Unsigned;
    ///     fn psi_stretches<T: Real, const D: usize>(&self, s: &SVector<T, D>) -> T {
    ///         s.iter().fold(T::zero(), |acc, &x| acc + (x - 1.0) * (x - 1.0)) * self.mu
    ///     }
    /// }
    /// impl EnergyDensity for NearestRotation {
    ///     stretch_kernels!();
    /// }
    ///
    /// let m = NearestRotation { mu: 1.0 };
    /// let f = Matrix3::new(1.2, 0.1, 0.0, 0.0, 0.9, 0.1, 0.0, 0.0, 1.1);
    /// let mirrored = f * Matrix3::from_diagonal(&Vector3::new(1.0, 1.0, -1.0));
    /// // A mirrored element costs what the element does (in signed
    /// // stretches its last term would be μ (σ₃ + 1)², not μ (σ₃ − 1)²).
    /// let (psi, psi_mirrored): (f64, f64) = (m.psi(&f), m.psi(&mirrored));
    /// assert!((psi_mirrored - psi).abs() < 1e-14);
    /// let (_, p, _) = m.psi_stress_tangent::<3, 9>(&f); // AD over 3 stretches
    /// let (_, p_f, _) = ergon::ad::psi_stress_tangent::<_, 3, 9>(&m, &f); // AD over F
    /// assert!((p - p_f).norm() < 1e-12);
    /// ```
    Unsigned,
}

/// Implements every [`EnergyDensity`](crate::EnergyDensity) method of a [`StretchDensity`] type by
/// the principal-stretch kernels ([`crate::stretch`]). Use it as the whole
/// body of the impl:
///
/// ```
/// use ergon::prelude::*;
/// struct Quadratic;
/// impl StretchDensity for Quadratic {
///     fn psi_stretches<T: Real, const D: usize>(&self, s: &SVector<T, D>) -> T {
///         s.iter().fold(T::zero(), |a, &x| a + (x * x - 1.0) * (x * x - 1.0))
///     }
/// }
/// impl EnergyDensity for Quadratic {
///     stretch_kernels!();
/// }
/// assert_eq!(Quadratic.psi(&Matrix3::<f64>::identity()), 0.0);
/// ```
#[macro_export]
macro_rules! stretch_kernels {
    () => {
        fn psi<T: $crate::Real, const D: usize>(
            &self,
            f: &$crate::stretch::KernelMatrix<T, D, D>,
        ) -> T {
            $crate::stretch::psi(self, f)
        }

        #[inline(always)]
        fn evaluate<const D: usize, const DD: usize>(
            &self,
            f: &$crate::stretch::KernelMatrix<f64, D, D>,
            need: $crate::Need,
        ) -> $crate::DensityEvaluation<D, DD> {
            $crate::stretch::evaluate(self, f, need)
        }
    };
}

/// A signed (rotation-variant) singular value decomposition
/// F = U diag(σ) Vᵀ of a D × D matrix.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SignedSvd<const D: usize> {
    /// Left singular vectors (columns), a rotation.
    pub u: SMatrix<f64, D, D>,
    /// Singular values, descending in magnitude; the last one carries the
    /// sign of det F.
    pub sigma: SVector<f64, D>,
    /// Right singular vectors (columns), a rotation.
    pub v: SMatrix<f64, D, D>,
}

/// The rotation-variant SVD of F (D = 2 in closed form, D = 3 by
/// [`svd3`](crate::projection::svd3)); `None` for a non-finite F. F = 0
/// gives U = V = I, σ = 0. Inlined, so that the stretch kernels' AVX2 build
/// covers it.
#[inline(always)]
pub fn signed_svd<const D: usize>(f: &SMatrix<f64, D, D>) -> Option<SignedSvd<D>> {
    let () = AssertDim::<D>::OK;
    if !f.iter().all(|x| x.is_finite()) {
        return None;
    }
    if f.iter().all(|&x| x == 0.0) {
        return Some(SignedSvd {
            u: SMatrix::identity(),
            sigma: SVector::zeros(),
            v: SMatrix::identity(),
        });
    }
    if D == 2 {
        // F = R(φ) diag(σ₁, σ₂) R(θ)ᵀ from the rotation + reflection split
        // of a 2 × 2 matrix (Blinn, "Consider the lowly 2×2 matrix", 1996).
        let (a, b, c, d) = (f[(0, 0)], f[(0, 1)], f[(1, 0)], f[(1, 1)]);
        let (e, fh, g, h) = ((a + d) / 2.0, (a - d) / 2.0, (c + b) / 2.0, (c - b) / 2.0);
        let (q, r) = (e.hypot(h), fh.hypot(g));
        let (a1, a2) = (g.atan2(fh), h.atan2(e));
        let (theta, phi) = ((a2 - a1) / 2.0, (a2 + a1) / 2.0);
        let rot = |t: f64| {
            SMatrix::<f64, D, D>::from_fn(|i, j| match (i, j) {
                (0, 0) | (1, 1) => t.cos(),
                (1, 0) => t.sin(),
                _ => -t.sin(),
            })
        };
        return Some(SignedSvd {
            u: rot(phi),
            sigma: SVector::from_fn(|i, _| if i == 0 { q + r } else { q - r }),
            v: rot(-theta),
        });
    }
    let f3 = Matrix3::from_column_slice(f.as_slice());
    let s = svd3_inlined(&f3, true)?;
    Some(SignedSvd {
        u: SMatrix::from_column_slice(s.u.as_slice()),
        sigma: SVector::from_column_slice(s.sigma.as_slice()),
        v: SMatrix::from_column_slice(s.v.as_slice()),
    })
}

/// The SVD of F in the stretches `M` is written in: the signed SVD, with
/// the last singular value and the last column of U negated for
/// [`Stretches::Unsigned`] where it is negative.
#[inline(always)]
fn svd_for<M: StretchDensity + ?Sized, const D: usize>(
    f: &SMatrix<f64, D, D>,
) -> Option<SignedSvd<D>> {
    let mut svd = signed_svd(f)?;
    if M::STRETCHES == Stretches::Unsigned && svd.sigma[D - 1] < 0.0 {
        svd.sigma[D - 1] = -svd.sigma[D - 1];
        for r in 0..D {
            svd.u[(r, D - 1)] = -svd.u[(r, D - 1)];
        }
    }
    Some(svd)
}

/// ψ(F) = ψ̂(σ(F)) for any scalar (module documentation: values from the
/// SVD, derivatives from the closed-form eigenvalues of C).
pub fn psi<M: StretchDensity + ?Sized, T: Real, const D: usize>(m: &M, f: &SMatrix<T, D, D>) -> T {
    let f_re = f.map(|x| x.re());
    let Some(svd) = svd_for::<M, D>(&f_re) else {
        return T::from(f64::NAN);
    };
    // For finite F, +∞ rather than NaN where ψ̂ overflows, as for the
    // isotropic family.
    overflow_to_infinity(m.psi_stretches(&stretches_for_ad(f, &svd.sigma)), || {
        finite_entries(f)
    })
}

/// The signed stretches as `T`: the derivative parts from the eigenvalues
/// of C = FᵀF in closed form, the values replaced by the SVD's `sigma`.
fn stretches_for_ad<T: Real, const D: usize>(
    f: &SMatrix<T, D, D>,
    sigma: &SVector<f64, D>,
) -> SVector<T, D> {
    if T::NDERIV == 0 {
        // Plain numbers: the values are all there is (the cubic below would
        // overflow for entries of F beyond 10⁷⁷ and lose the values to NaN).
        return sigma.map(T::from);
    }
    let c = SMatrix::<T, D, D>::from_fn(|i, j| {
        (0..D).fold(T::zero(), |s, k| s + f[(k, i)] * f[(k, j)])
    });
    let mut lambda = [T::zero(); 3];
    if D == 2 {
        let (m, d) = ((c[(0, 0)] + c[(1, 1)]) * 0.5, (c[(0, 0)] - c[(1, 1)]) * 0.5);
        let r = (d * d + c[(0, 1)] * c[(0, 1)]).sqrt();
        lambda[0] = m + r;
        lambda[1] = m - r;
    } else {
        // Trigonometric solution of the characteristic cubic (descending).
        let p1 = c[(0, 1)] * c[(0, 1)] + c[(0, 2)] * c[(0, 2)] + c[(1, 2)] * c[(1, 2)];
        let q = (c[(0, 0)] + c[(1, 1)] + c[(2, 2)]) * (1.0 / 3.0);
        let (d0, d1, d2) = (c[(0, 0)] - q, c[(1, 1)] - q, c[(2, 2)] - q);
        let p2 = d0 * d0 + d1 * d1 + d2 * d2 + p1 * 2.0;
        if p2.re() == 0.0 {
            lambda = [q; 3];
        } else {
            let p = (p2 * (1.0 / 6.0)).sqrt();
            let b = SMatrix::<T, D, D>::from_fn(|i, j| {
                if i == j {
                    (c[(i, j)] - q) / p
                } else {
                    c[(i, j)] / p
                }
            });
            let mut r = det(&b) * 0.5;
            if r.re() > 1.0 {
                r = T::one();
            } else if r.re() < -1.0 {
                r = -T::one();
            }
            let phi = r.acos() * (1.0 / 3.0);
            let e0 = q + p * phi.cos() * 2.0;
            let e2 = q + p * (phi + 2.0 * std::f64::consts::FRAC_PI_3).cos() * 2.0;
            lambda = [e0, q * 3.0 - e0 - e2, e2];
        }
    }
    SVector::from_fn(|i, _| {
        let l = lambda[i];
        if l.re() <= 0.0 {
            return T::from(sigma[i]);
        }
        let s = l.sqrt();
        let s = if sigma[i] < 0.0 { -s } else { s };
        s - s.re() + sigma[i]
    })
}

/// ψ̂ and its stretch gradient and Hessian at `sigma`, by second-order AD
/// (one forward pass of a dense second-order dual over D numbers).
fn stretch_derivatives<M: StretchDensity + ?Sized, const D: usize>(
    m: &M,
    sigma: &SVector<f64, D>,
) -> (f64, SVector<f64, D>, SMatrix<f64, D, D>) {
    crate::ad::forward_hessian(|x| m.psi_stretches(x), sigma)
}

/// Relative separation below which a pair quotient takes its limit.
const CLOSE: f64 = 1e-5;

/// The shear and rotation eigenvalues of pair (i, j) (module
/// documentation).
fn pair_quotients<const D: usize>(
    s: &SVector<f64, D>,
    g: &SVector<f64, D>,
    h: &SMatrix<f64, D, D>,
    i: usize,
    j: usize,
) -> (f64, f64) {
    let scale = CLOSE * (s[i].abs() + s[j].abs());
    let mean = 0.5 * (h[(i, i)] + h[(j, j)]);
    let (diff, sum) = (s[i] - s[j], s[i] + s[j]);
    let shear = if diff.abs() > scale {
        (g[i] - g[j]) / diff
    } else {
        mean - h[(i, j)]
    };
    let rotation = if sum.abs() > scale {
        (g[i] + g[j]) / sum
    } else {
        mean + h[(i, j)]
    };
    (shear, rotation)
}

fn stress<const D: usize>(svd: &SignedSvd<D>, g: &SVector<f64, D>) -> SMatrix<f64, D, D> {
    SMatrix::from_fn(|r, c| (0..D).fold(0.0, |s, k| s + svd.u[(r, k)] * g[k] * svd.v[(c, k)]))
}

/// What [`EnergyDensity::evaluate`](crate::EnergyDensity::evaluate) returns
/// for a [`StretchDensity`]: ψ for `Energy`; ψ and P = U diag(ψ̂ᵢ) Vᵀ from
/// first-order AD over the stretches for `Gradient`; for `Hessian(p)` ψ, P
/// and the tangent from one second-order AD pass, each eigenvalue of its
/// analytic eigensystem mapped by `p` (module documentation). Zero
/// derivatives where ψ is not finite.
#[inline(always)]
pub fn evaluate<M: StretchDensity + ?Sized, const D: usize, const DD: usize>(
    m: &M,
    f: &SMatrix<f64, D, D>,
    need: Need,
) -> DensityEvaluation<D, DD> {
    let mut e = Evaluation::value_only(0.0);
    match need {
        Need::Energy => e.value = psi(m, f),
        Need::Gradient => (e.value, e.gradient) = psi_stress(m, f),
        Need::Hessian(projection) => hessian_into(m, f, projection, &mut e),
    }
    e
}

/// ψ and P by first-order AD over the stretches (NaN for a non-finite F,
/// P = 0 where ψ is not finite).
fn psi_stress<M: StretchDensity + ?Sized, const D: usize>(
    m: &M,
    f: &SMatrix<f64, D, D>,
) -> (f64, SMatrix<f64, D, D>) {
    let Some(svd) = svd_for::<M, D>(f) else {
        return (f64::NAN, SMatrix::zeros());
    };
    let (psi, g) = crate::ad::forward_gradient_of(|x| m.psi_stretches(x), &svd.sigma);
    if !psi.is_finite() {
        return (psi, SMatrix::zeros());
    }
    let mut p = stress(&svd, &g);
    let psi = overflow_to_inadmissible(psi, &mut [p.as_mut_slice()], || finite_entries(f));
    (psi, p)
}

/// ψ, P and the tangent assembled from its eigenmodes, each eigenvalue
/// mapped by `projection`, written into the zero evaluation `e` (NaN for a
/// non-finite F, zero derivatives where ψ is not finite).
///
/// Where the CPU has AVX2, all of it (the SVD and ψ̂'s AD pass included) is
/// compiled for AVX2: the same operations in the same order (no fused
/// multiply-add), so the same bits, with wider vectors for the tangent's
/// 9 × 9 products.
fn hessian_into<M: StretchDensity + ?Sized, const D: usize, const DD: usize>(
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
fn hessian_into_avx2<M: StretchDensity + ?Sized, const D: usize, const DD: usize>(
    m: &M,
    f: &SMatrix<f64, D, D>,
    projection: Projection,
    e: &mut DensityEvaluation<D, DD>,
) {
    hessian_into_baseline(m, f, projection, e);
}

#[inline(always)]
fn hessian_into_baseline<M: StretchDensity + ?Sized, const D: usize, const DD: usize>(
    m: &M,
    f: &SMatrix<f64, D, D>,
    projection: Projection,
    e: &mut DensityEvaluation<D, DD>,
) {
    let () = AssertSquare::<D, DD>::OK;
    let Some(svd) = svd_for::<M, D>(f) else {
        e.value = f64::NAN;
        return;
    };
    let (value, g, h) = stretch_derivatives(m, &svd.sigma);
    e.value = value;
    if !value.is_finite() {
        return;
    }
    e.gradient = stress(&svd, &g);
    tangent_from_modes_into(&svd, &g, &h, projection, &mut e.hessian);
    // A stress or tangent beyond f64 at a finite ψ (σ⁻⁴ of symmetric
    // Dirichlet at σ = 10⁻¹⁰²): +∞ and zero derivatives, as every built-in.
    e.value = overflow_to_inadmissible(
        e.value,
        &mut [e.gradient.as_mut_slice(), e.hessian.as_mut_slice()],
        || finite_entries(f),
    );
}

/// 3 × 3 (or 2 × 2) symmetric block with eigenvalues λ replaced by f(λ).
fn project_block<const D: usize>(
    h: &SMatrix<f64, D, D>,
    projection: Projection,
) -> SMatrix<f64, D, D> {
    if projection == Projection::None || cholesky_above(h, projection.floor()) {
        return *h;
    }
    let (q, l) = jacobi_eigen_inlined(h);
    let mut out = SMatrix::<f64, D, D>::zeros();
    for k in 0..D {
        let fk = projection.apply(l[k]);
        for c in 0..D {
            for r in 0..D {
                out[(r, c)] += fk * q[(r, k)] * q[(c, k)];
            }
        }
    }
    out
}

/// `true` when the Cholesky factorization of h − floor·I succeeds with
/// positive pivots (every eigenvalue > floor, up to rounding).
fn cholesky_above<const D: usize>(h: &SMatrix<f64, D, D>, floor: f64) -> bool {
    let mut l = SMatrix::<f64, D, D>::zeros();
    for j in 0..D {
        let mut d = h[(j, j)] - floor;
        for k in 0..j {
            d -= l[(j, k)] * l[(j, k)];
        }
        if d.is_nan() || d <= 0.0 {
            return false;
        }
        let d = d.sqrt();
        l[(j, j)] = d;
        for i in j + 1..D {
            let mut s = h[(i, j)];
            for k in 0..j {
                s -= l[(i, k)] * l[(j, k)];
            }
            l[(i, j)] = s / d;
        }
    }
    true
}

/// Σ over the eigenmodes of the tangent (module documentation), each
/// eigenvalue mapped by `projection`: the scaling block ψ̂ᵢⱼ and the pair
/// quotients, in the frame of the SVD; written over `a`.
///
/// In the basis X_(a,b) = vec(u_a v_bᵀ) of the frame the tangent is sparse:
/// the (projected) scaling block couples the X_(i,i), and a pair (i, j)
/// with shear and rotation eigenvalues λ₊, λ₋ couples X_(i,j) and X_(j,i)
/// by ½(λ₊ + λ₋) on the diagonal and ½(λ₊ − λ₋) across (the modes
/// (X_(i,j) ± X_(j,i))/√2 diagonalize that 2 × 2 block). So A = Σ_k X_k W_kᵀ
/// with each W_k a combination of at most D basis vectors, one DD × DD
/// product with contiguous columns.
#[inline(always)]
fn tangent_from_modes_into<const D: usize, const DD: usize>(
    svd: &SignedSvd<D>,
    g: &SVector<f64, D>,
    h: &SMatrix<f64, D, D>,
    projection: Projection,
    a: &mut SMatrix<f64, DD, DD>,
) {
    let (u, v, s) = (&svd.u, &svd.v, &svd.sigma);
    // x[a + D b] = vec(u_a v_bᵀ).
    let mut x = [[0.0; DD]; DD];
    for b in 0..D {
        for i in 0..D {
            let xk = &mut x[i + D * b];
            for c in 0..D {
                for r in 0..D {
                    xk[r + D * c] = u[(r, i)] * v[(c, b)];
                }
            }
        }
    }
    let mut w = [[0.0; DD]; DD];
    let hs = project_block(h, projection);
    for i in 0..D {
        for e in 0..DD {
            w[i * (D + 1)][e] = (0..D).fold(0.0, |acc, j| acc + hs[(j, i)] * x[j * (D + 1)][e]);
        }
    }
    for i in 0..D {
        for j in i + 1..D {
            let (shear, rotation) = pair_quotients(s, g, h, i, j);
            let (plus, minus) = (projection.apply(shear), projection.apply(rotation));
            let (diagonal, across) = (0.5 * (plus + minus), 0.5 * (plus - minus));
            let (ij, ji) = (i + D * j, j + D * i);
            for e in 0..DD {
                w[ij][e] = diagonal * x[ij][e] + across * x[ji][e];
                w[ji][e] = across * x[ij][e] + diagonal * x[ji][e];
            }
        }
    }
    basis_product(&x, &w, a);
}

/// a = Σ_k x_k w_kᵀ, its lower triangle mirrored so that `a` is exactly
/// symmetric.
#[inline(always)]
fn basis_product<const DD: usize>(
    x: &[[f64; DD]; DD],
    w: &[[f64; DD]; DD],
    a: &mut SMatrix<f64, DD, DD>,
) {
    for c in 0..DD {
        let mut column = [0.0; DD];
        for k in 0..DD {
            let wk = w[k][c];
            for (out, &xk) in column.iter_mut().zip(&x[k]) {
                *out += xk * wk;
            }
        }
        for r in c..DD {
            a[(r, c)] = column[r];
            a[(c, r)] = column[r];
        }
    }
}

#[cfg(all(test, target_arch = "x86_64"))]
mod tests {
    use super::*;

    /// An Ogden-type model, |σ|^1.7 and |σ|^−2 terms with a polynomial
    /// volume term, finite for inverted F (the layer rules keep `energies/`
    /// out of this module's tests).
    struct Model;

    impl StretchDensity for Model {
        fn psi_stretches<T: Real, const D: usize>(&self, s: &SVector<T, D>) -> T {
            let j = s.iter().fold(T::one(), |p, &x| p * x);
            let terms = s.iter().fold(T::zero(), |acc, &x| {
                let ln = x.abs().ln();
                acc + (ln * 1.7).exp() * 2.0 + (ln * -2.0).exp() * 0.05
            });
            terms + (j - 1.0) * ((j - 1.0) * 2.5 - 1.0)
        }
    }

    /// The AVX2 build of the Hessian kernel has the baseline's bits (ψ, P
    /// and the projected tangent), at rest, with a repeated stretch and
    /// inverted.
    #[test]
    fn the_avx2_kernel_has_the_baseline_bits() {
        if !crate::linalg::has_avx2() {
            return;
        }
        for f in [
            Matrix3::new(1.1, 0.2, -0.05, 0.1, 0.95, 0.08, -0.03, 0.12, 1.05),
            Matrix3::new(0.6, -0.3, 0.2, 0.4, -1.5, 0.1, 0.0, -0.2, 0.8),
            Matrix3::from_diagonal(&nalgebra::Vector3::new(1.2, 1.2, 0.9)),
            Matrix3::identity(),
        ] {
            for projection in [Projection::None, Projection::Clamp(0.0), Projection::Abs] {
                let mut base = Evaluation::value_only(0.0);
                hessian_into_baseline::<_, 3, 9>(&Model, &f, projection, &mut base);
                let mut avx2 = Evaluation::value_only(0.0);
                // SAFETY: the CPU has AVX2 (checked above).
                unsafe { hessian_into_avx2::<_, 3, 9>(&Model, &f, projection, &mut avx2) };
                crate::evaluation::assert_same_bits(&base, &avx2);
            }
        }
    }
}
