//! Transversely isotropic (fiber-reinforced) energies written in the
//! anisotropic invariants, and differentiated there.
//!
//! A material with a unit fiber direction a in the rest configuration (and
//! optionally a second one, b) depends on F through
//!
//! I₁, I₂, J (as for [`IsotropicDensity`](crate::IsotropicDensity)),
//! I₄ = a·Ca = ‖Fa‖², I₅ = a·C²a = ‖Ca‖², I₆ = b·Cb, I₇ = b·C²b,
//!
//! with C = FᵀF. Write ψ̂(I₁, I₂, J, I₄, I₅ [, I₆, I₇]) once as an
//! [`AnisotropicDensity`] and add `fiber_kernels!();` to an
//! `impl EnergyDensity` block: AD then works over 5 (7 with a second fiber)
//! numbers, and the chain rule to F is closed form,
//! P = Σₐ ψ̂ₐ ∂Iₐ/∂F, ∂P/∂F = Σₐ ψ̂ₐ ∂²Iₐ/∂F² + Σₐ_b ψ̂ₐ_b vec(∂Iₐ/∂F) vec(∂I_b/∂F)ᵀ,
//! with, besides the isotropic terms of [`crate::isotropic`],
//!
//! - ∂I₄/∂F = 2 (Fa) aᵀ, ∂²I₄/∂F_ij∂F_kl = 2 δᵢₖ a_j a_l;
//! - ∂I₅/∂F = 2 [(F c) aᵀ + (F a) cᵀ] with c = Ca;
//!   ∂²I₅(δ, Δ) = 2 Dg(δ)·Dg(Δ) + 2 c·(δᵀΔa + Δᵀδa) for g(F) = FᵀFa,
//!   i.e. 2 GᵀG + 2 δᵢₖ (c_j a_l + a_j c_l) with G = ∂g/∂vec F,
//!   ∂g_m/∂F_ij = δ_jm (Fa)_i + F_im a_j;
//! - I₆, I₇ likewise with b.
//!
//! Terms whose ψ̂ derivative is zero are skipped (a model without I₂ or I₅
//! does not pay for them). The projected tangent is numeric
//! ([`project_symmetric`](crate::projection::project_symmetric): a definite
//! block passes its early-out test and is returned as is); the anisotropic
//! terms break the isotropic eigensystem, so there is no analytic one here.
//!
//! In 2D, the fiber directions are the (x, y) parts of the 3-vectors
//! returned by [`AnisotropicDensity::fibers`] (give unit vectors in the
//! plane).
//!
//! Reference: Holzapfel, Gasser, Ogden, "A new constitutive framework for
//! arterial wall mechanics", J. Elasticity 61 (2000); Bonet & Wood,
//! *Nonlinear Continuum Mechanics for Finite Element Analysis* (2008), §6.6
//! (transversely isotropic materials).
//!
//! ```
//! use ergon::prelude::*;
//!
//! /// Neo-Hookean matrix plus a quadratic fiber, ψ += k/2 (I₄ − 1)².
//! struct Fibered { mu: f64, lambda: f64, k: f64, a: Vector3<f64> }
//!
//! impl AnisotropicDensity for Fibered {
//!     fn fibers(&self) -> Fibers { Fibers::one(self.a) }
//!     fn psi_fibers<T: Real>(&self, inv: &FiberInvariants<T>) -> T {
//!         if inv.j <= 0.0 { return T::from(f64::INFINITY); }
//!         let ln_j = inv.j.ln();
//!         (inv.i1 - inv.dim as f64) * (0.5 * self.mu) - ln_j * self.mu
//!             + ln_j * ln_j * (0.5 * self.lambda)
//!             + (inv.i4 - 1.0) * (inv.i4 - 1.0) * (0.5 * self.k)
//!     }
//! }
//! impl EnergyDensity for Fibered {
//!     fiber_kernels!();
//! }
//!
//! let m = Fibered { mu: 1.0, lambda: 2.0, k: 5.0, a: Vector3::x() };
//! let f = Matrix3::new(1.1, 0.1, 0.0, 0.0, 0.9, 0.0, 0.0, 0.0, 1.0);
//! let (psi, p, a) = m.psi_stress_tangent::<3, 9>(&f); // AD over 5 invariants
//! let (psi_f, p_f, a_f) = ergon::ad::psi_stress_tangent::<_, 3, 9>(&m, &f); // AD over F
//! assert!((psi - psi_f).abs() < 1e-14 && (p - p_f).norm() < 1e-12);
//! assert!((a - a_f).norm() < 1e-12 * a.norm());
//! ```

use crate::evaluation::{DensityEvaluation, Evaluation, Need};
use crate::isotropic::{Invariants, add_det_hessian, add_gram, add_i2_hessian};
use crate::math::{
    AssertSquare, cofactor, finite_entries, overflow_to_inadmissible, overflow_to_infinity,
};
use crate::projection::project_symmetric_in_place;
use crate::scalar::Real;
use nalgebra::{SMatrix, SVector, Vector3};

/// The fiber directions of an [`AnisotropicDensity`] (rest configuration,
/// unit length).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Fibers {
    /// The first fiber direction a (for I₄, I₅).
    pub a: Vector3<f64>,
    /// The optional second direction b (for I₆, I₇).
    pub b: Option<Vector3<f64>>,
}

impl Fibers {
    /// One fiber family along `a`.
    pub fn one(a: Vector3<f64>) -> Self {
        Self { a, b: None }
    }

    /// Two fiber families along `a` and `b`.
    pub fn two(a: Vector3<f64>, b: Vector3<f64>) -> Self {
        Self { a, b: Some(b) }
    }
}

/// The invariants a transversely isotropic energy depends on (module
/// documentation); I₆ = I₇ = 0 without a second fiber.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FiberInvariants<T> {
    /// I₁ = tr C.
    pub i1: T,
    /// I₂ = ½(I₁² − tr C²).
    pub i2: T,
    /// J = det F.
    pub j: T,
    /// I₄ = a·Ca, the squared fiber stretch.
    pub i4: T,
    /// I₅ = a·C²a.
    pub i5: T,
    /// I₆ = b·Cb (0 without a second fiber).
    pub i6: T,
    /// I₇ = b·C²b (0 without a second fiber).
    pub i7: T,
    /// The dimension D (2 or 3).
    pub dim: usize,
}

impl<T: Real> FiberInvariants<T> {
    /// The invariants of F for the fibers `fibers`.
    pub fn of<const D: usize>(f: &SMatrix<T, D, D>, fibers: &Fibers) -> Self {
        let iso = Invariants::of(f);
        let (i4, i5) = fiber_pair(f, &fibers.a);
        let (i6, i7) = match &fibers.b {
            Some(b) => fiber_pair(f, b),
            None => (T::zero(), T::zero()),
        };
        Self {
            i1: iso.i1,
            i2: iso.i2,
            j: iso.j,
            i4,
            i5,
            i6,
            i7,
            dim: D,
        }
    }
}

/// (a·Ca, a·C²a) = (‖Fa‖², ‖FᵀFa‖²).
fn fiber_pair<T: Real, const D: usize>(f: &SMatrix<T, D, D>, a: &Vector3<f64>) -> (T, T) {
    let w = SVector::<T, D>::from_fn(|i, _| (0..D).fold(T::zero(), |s, k| s + f[(i, k)] * a[k]));
    let c = SVector::<T, D>::from_fn(|m, _| (0..D).fold(T::zero(), |s, k| s + f[(k, m)] * w[k]));
    (
        w.iter().fold(T::zero(), |s, &x| s + x * x),
        c.iter().fold(T::zero(), |s, &x| s + x * x),
    )
}

/// A fiber-reinforced hyperelastic energy density written as
/// ψ̂(I₁, I₂, J, I₄, I₅, I₆, I₇) (see the [module documentation](self)).
///
/// `impl EnergyDensity for MyModel { fiber_kernels!(); }`
/// ([`fiber_kernels!`](crate::fiber_kernels)) makes it an
/// [`EnergyDensity`](crate::EnergyDensity). Return +∞ where the model is undefined. A per-element
/// fiber field is a per-element material: build each element's material
/// with its own direction (see
/// [`System::add_tets_per_element`](crate::System::add_tets_per_element)).
pub trait AnisotropicDensity: Send + Sync {
    /// The fiber direction(s), unit vectors in the rest configuration.
    fn fibers(&self) -> Fibers;

    /// ψ̂, energy per unit rest volume (or area in 2D).
    fn psi_fibers<T: Real>(&self, inv: &FiberInvariants<T>) -> T;
}

/// Implements every [`EnergyDensity`](crate::EnergyDensity) method of an [`AnisotropicDensity`]
/// type by the fiber-invariant kernels ([`crate::anisotropic`]). Use it as
/// the whole body of the impl (example in the module documentation).
#[macro_export]
macro_rules! fiber_kernels {
    () => {
        fn psi<T: $crate::Real, const D: usize>(
            &self,
            f: &$crate::stretch::KernelMatrix<T, D, D>,
        ) -> T {
            $crate::anisotropic::psi(self, f)
        }

        #[inline(always)]
        fn evaluate<const D: usize, const DD: usize>(
            &self,
            f: &$crate::stretch::KernelMatrix<f64, D, D>,
            need: $crate::Need,
        ) -> $crate::DensityEvaluation<D, DD> {
            $crate::anisotropic::evaluate(self, f, need)
        }
    };
}

/// ψ(F) = ψ̂(I(F)) for any scalar.
pub fn psi<M: AnisotropicDensity + ?Sized, T: Real, const D: usize>(
    m: &M,
    f: &SMatrix<T, D, D>,
) -> T {
    // For finite F, +∞ rather than NaN where an invariant or ψ̂ overflows
    // (ln J = ∞ in −μ ln J + λ/2 ln² J), as for the isotropic family.
    overflow_to_infinity(m.psi_fibers(&FiberInvariants::of(f, &m.fibers())), || {
        finite_entries(f)
    })
}

/// The invariants from the first N (5 or 7) entries of `x`.
fn unpack<T: Real>(x: &[T], dim: usize) -> FiberInvariants<T> {
    let (i6, i7) = if x.len() > 5 {
        (x[5], x[6])
    } else {
        (T::zero(), T::zero())
    };
    FiberInvariants {
        i1: x[0],
        i2: x[1],
        j: x[2],
        i4: x[3],
        i5: x[4],
        i6,
        i7,
        dim,
    }
}

/// ψ̂ and its derivatives w.r.t. the N invariants (5 or 7) by AD (second
/// order if `hessian`), padded to 7.
fn derivatives<M: AnisotropicDensity + ?Sized, const N: usize>(
    m: &M,
    inv: &FiberInvariants<f64>,
    hessian: bool,
) -> (f64, SVector<f64, 7>, SMatrix<f64, 7, 7>) {
    let dim = inv.dim;
    let all = [inv.i1, inv.i2, inv.j, inv.i4, inv.i5, inv.i6, inv.i7];
    let x = SVector::<f64, N>::from_fn(|i, _| all[i]);
    let mut d = SVector::<f64, 7>::zeros();
    let mut dd = SMatrix::<f64, 7, 7>::zeros();
    let psi = if hessian {
        let (psi, g, h) =
            crate::ad::forward_hessian(|x| m.psi_fibers(&unpack(x.as_slice(), dim)), &x);
        for i in 0..N {
            d[i] = g[i];
            for j in 0..N {
                dd[(i, j)] = h[(i, j)];
            }
        }
        psi
    } else {
        let (psi, g) =
            crate::ad::forward_gradient_of(|x| m.psi_fibers(&unpack(x.as_slice(), dim)), &x);
        for i in 0..N {
            d[i] = g[i];
        }
        psi
    };
    (psi, d, dd)
}

/// Everything the chain rule needs at one F.
struct Prepared<const D: usize> {
    psi: f64,
    d: SVector<f64, 7>,
    dd: SMatrix<f64, 7, 7>,
    i1: f64,
    /// ∂Iₖ/∂F (zero where unused).
    g: [SMatrix<f64, D, D>; 7],
    /// a, Fa, Ca and b, Fb, Cb.
    dirs: [[SVector<f64, D>; 3]; 2],
}

#[inline(always)]
fn prepare<M: AnisotropicDensity + ?Sized, const D: usize>(
    m: &M,
    f: &SMatrix<f64, D, D>,
    hessian: bool,
) -> Option<Prepared<D>> {
    let fibers = m.fibers();
    let inv = FiberInvariants::of(f, &fibers);
    let (psi, d, dd) = if fibers.b.is_some() {
        derivatives::<M, 7>(m, &inv, hessian)
    } else {
        derivatives::<M, 5>(m, &inv, hessian)
    };
    if !psi.is_finite() {
        return None;
    }
    let uses = |k: usize| d[k] != 0.0 || dd.row(k).iter().any(|&x| x != 0.0);
    let b = fibers.b.unwrap_or_else(Vector3::zeros);
    let c = f.transpose() * f;
    let dir = |a: &Vector3<f64>| {
        let av = SVector::<f64, D>::from_fn(|i, _| a[i]);
        [av, f * av, c * av]
    };
    let dirs = [dir(&fibers.a), dir(&b)];
    let zero = SMatrix::<f64, D, D>::zeros();
    let i5_gradient = |k: usize, [a, fa, ca]: &[SVector<f64, D>; 3]| {
        if uses(k) {
            ((f * ca) * a.transpose() + fa * ca.transpose()) * 2.0
        } else {
            zero
        }
    };
    let g = [
        f * 2.0,
        if uses(1) {
            (f * inv.i1 - f * c) * 2.0
        } else {
            zero
        },
        cofactor(f),
        dirs[0][1] * dirs[0][0].transpose() * 2.0,
        i5_gradient(4, &dirs[0]),
        dirs[1][1] * dirs[1][0].transpose() * 2.0,
        i5_gradient(6, &dirs[1]),
    ];
    Some(Prepared {
        psi,
        d,
        dd,
        i1: inv.i1,
        g,
        dirs,
    })
}

/// Σₖ ψ̂ₖ ∂Iₖ/∂F, skipping zero coefficients.
fn stress<const D: usize>(p: &Prepared<D>) -> SMatrix<f64, D, D> {
    let mut out = SMatrix::<f64, D, D>::zeros();
    for (gk, &dk) in p.g.iter().zip(p.d.iter()) {
        if dk != 0.0 {
            out += gk * dk;
        }
    }
    out
}

/// What [`EnergyDensity::evaluate`](crate::EnergyDensity::evaluate) returns
/// for an [`AnisotropicDensity`]: ψ for `Energy`; ψ and P = Σₖ ψ̂ₖ ∂Iₖ/∂F
/// from first-order AD over the invariants for `Gradient`; for
/// `Hessian(p)` ψ, P and the tangent from one second-order AD pass
/// ([`psi_stress_tangent`]), projected by
/// [`project_symmetric`](crate::projection::project_symmetric) (which
/// returns definite tangents as is: fiber tangents often fail its
/// Gershgorin test but pass its LDLᵀ one). Zero derivatives where ψ is not
/// finite.
#[inline(always)]
pub fn evaluate<M: AnisotropicDensity + ?Sized, const D: usize, const DD: usize>(
    m: &M,
    f: &SMatrix<f64, D, D>,
    need: Need,
) -> DensityEvaluation<D, DD> {
    let mut e = Evaluation::value_only(0.0);
    match need {
        Need::Energy => e.value = psi(m, f),
        Need::Gradient => (e.value, e.gradient) = psi_stress(m, f),
        Need::Hessian(projection) => {
            e.value = psi_stress_tangent_into(m, f, &mut e.gradient, &mut e.hessian);
            project_symmetric_in_place(&mut e.hessian, projection);
        }
    }
    e
}

/// ψ and P by first-order AD over the invariants (P = 0 where ψ is not
/// finite).
fn psi_stress<M: AnisotropicDensity + ?Sized, const D: usize>(
    m: &M,
    f: &SMatrix<f64, D, D>,
) -> (f64, SMatrix<f64, D, D>) {
    match prepare(m, f, false) {
        None => (psi(m, f), SMatrix::zeros()),
        Some(p) => {
            let mut stress = stress(&p);
            let psi =
                overflow_to_inadmissible(p.psi, &mut [stress.as_mut_slice()], || finite_entries(f));
            (psi, stress)
        }
    }
}

/// ψ, P and ∂P/∂F from one second-order AD pass over the invariants and the
/// closed-form chain rule (module documentation). Zero derivatives where ψ
/// is not finite.
pub fn psi_stress_tangent<M: AnisotropicDensity + ?Sized, const D: usize, const DD: usize>(
    m: &M,
    f: &SMatrix<f64, D, D>,
) -> (f64, SMatrix<f64, D, D>, SMatrix<f64, DD, DD>) {
    let (mut p, mut t) = (SMatrix::zeros(), SMatrix::zeros());
    let psi = psi_stress_tangent_into(m, f, &mut p, &mut t);
    (psi, p, t)
}

/// [`psi_stress_tangent`] written into `p` and the zero `t`, where they are
/// returned (the tangent is not copied on its way out). Where the CPU has
/// AVX2, all of it (ψ̂'s AD pass included) is compiled for AVX2: the same
/// operations in the same order (no fused multiply-add), so the same bits.
fn psi_stress_tangent_into<M: AnisotropicDensity + ?Sized, const D: usize, const DD: usize>(
    m: &M,
    f: &SMatrix<f64, D, D>,
    p: &mut SMatrix<f64, D, D>,
    t: &mut SMatrix<f64, DD, DD>,
) -> f64 {
    #[cfg(target_arch = "x86_64")]
    if crate::linalg::has_avx2() {
        // SAFETY: the CPU has AVX2 (checked just above).
        return unsafe { psi_stress_tangent_avx2(m, f, p, t) };
    }
    psi_stress_tangent_baseline(m, f, p, t)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn psi_stress_tangent_avx2<M: AnisotropicDensity + ?Sized, const D: usize, const DD: usize>(
    m: &M,
    f: &SMatrix<f64, D, D>,
    p: &mut SMatrix<f64, D, D>,
    t: &mut SMatrix<f64, DD, DD>,
) -> f64 {
    psi_stress_tangent_baseline(m, f, p, t)
}

#[inline(always)]
fn psi_stress_tangent_baseline<M: AnisotropicDensity + ?Sized, const D: usize, const DD: usize>(
    m: &M,
    f: &SMatrix<f64, D, D>,
    p: &mut SMatrix<f64, D, D>,
    t: &mut SMatrix<f64, DD, DD>,
) -> f64 {
    let () = AssertSquare::<D, DD>::OK;
    let Some(pre) = prepare(m, f, true) else {
        return psi(m, f);
    };
    let Prepared { d, dd, g, dirs, .. } = &pre;
    if d[0] != 0.0 {
        for r in 0..DD {
            t[(r, r)] = 2.0 * d[0];
        }
    }
    if d[1] != 0.0 {
        add_i2_hessian(t, f, pre.i1, d[1]);
    }
    if d[2] != 0.0 {
        add_det_hessian(t, f, d[2]);
    }
    for (k, [a, fa, ca]) in [(3, &dirs[0]), (5, &dirs[1])] {
        if d[k] != 0.0 {
            add_i4_hessian(t, a, 2.0 * d[k]);
        }
        if d[k + 1] != 0.0 {
            add_i5_hessian(t, f, a, fa, ca, d[k + 1]);
        }
    }
    add_gram(t, g, dd);
    for col in 0..DD {
        for r in 0..col {
            t[(r, col)] = t[(col, r)];
        }
    }
    // A stress or tangent beyond f64 at a finite ψ (near-singular F, where
    // ∂²J/∂F² and the F⁻¹ of the invariants overflow): +∞ and zero
    // derivatives, as every built-in.
    *p = stress(&pre);
    overflow_to_inadmissible(pre.psi, &mut [p.as_mut_slice(), t.as_mut_slice()], || {
        finite_entries(f)
    })
}

/// H += s δᵢₖ a_j a_l on the lower triangle (s = 2ψ̂₄ gives ψ̂₄ ∂²I₄).
fn add_i4_hessian<const D: usize, const DD: usize>(
    h: &mut SMatrix<f64, DD, DD>,
    a: &SVector<f64, D>,
    s: f64,
) {
    for l in 0..D {
        for j in 0..D {
            let v = s * a[j] * a[l];
            for i in 0..D {
                let (row, col) = (i + D * j, i + D * l);
                if row >= col {
                    h[(row, col)] += v;
                }
            }
        }
    }
}

/// H += s ∂²I₅/∂F² = s [2 GᵀG + 2 δᵢₖ (c_j a_l + a_j c_l)] on the lower
/// triangle, with w = Fa, c = Ca (module documentation).
fn add_i5_hessian<const D: usize, const DD: usize>(
    h: &mut SMatrix<f64, DD, DD>,
    f: &SMatrix<f64, D, D>,
    a: &SVector<f64, D>,
    w: &SVector<f64, D>,
    c: &SVector<f64, D>,
    s: f64,
) {
    // G[m][(i, j)] = δ_jm w_i + F_im a_j.
    let mut gm = [[0.0; 9]; 3];
    for (m, row) in gm.iter_mut().enumerate().take(D) {
        for j in 0..D {
            for i in 0..D {
                row[i + D * j] = (if j == m { w[i] } else { 0.0 }) + f[(i, m)] * a[j];
            }
        }
    }
    for col in 0..DD {
        for row in col..DD {
            let mut v = 0.0;
            for gmr in gm.iter().take(D) {
                v += gmr[row] * gmr[col];
            }
            let (i, j, k, l) = (row % D, row / D, col % D, col / D);
            if i == k {
                v += c[j] * a[l] + a[j] * c[l];
            }
            h[(row, col)] += 2.0 * s * v;
        }
    }
}

#[cfg(all(test, target_arch = "x86_64"))]
mod tests {
    use super::*;

    /// A Holzapfel–Gasser–Ogden-type model with dispersion (I₁ and I₄
    /// coupled) and an I₅ term (the layer rules keep `energies/` out of
    /// this module's tests).
    struct Model(Vector3<f64>);

    impl AnisotropicDensity for Model {
        fn fibers(&self) -> Fibers {
            Fibers::one(self.0)
        }

        fn psi_fibers<T: Real>(&self, inv: &FiberInvariants<T>) -> T {
            if inv.j <= 0.0 {
                return T::from(f64::INFINITY);
            }
            let ln_j = inv.j.ln();
            let e = (inv.i1 - 3.0) * 0.1 + (inv.i4 - 1.0) * 0.7;
            let fiber = if e <= 0.0 {
                T::zero()
            } else {
                ((e * e * 5.0).exp() - 1.0) * 200.0
            };
            (inv.i1 - 3.0) * 1.5e3 - ln_j * 3e3
                + ln_j * ln_j * 2e4
                + fiber
                + (inv.i5 - 1.0) * (inv.i5 - 1.0) * 50.0
        }
    }

    /// The AVX2 build of the tangent kernel has the baseline's bits, with
    /// the fibers stretched (I₄ > 1) and compressed (I₄ < 1).
    #[test]
    fn the_avx2_kernel_has_the_baseline_bits() {
        if !crate::linalg::has_avx2() {
            return;
        }
        let m = Model(Vector3::new(1.0, 0.3, -0.2).normalize());
        for f in [
            nalgebra::Matrix3::new(1.3, 0.2, -0.05, 0.1, 0.95, 0.08, -0.03, 0.12, 1.05),
            nalgebra::Matrix3::new(0.8, -0.1, 0.05, 0.02, 1.1, 0.1, 0.0, -0.05, 1.0),
        ] {
            let run = |avx2: bool| {
                let mut e: DensityEvaluation<3, 9> = Evaluation::value_only(0.0);
                e.value = if avx2 {
                    // SAFETY: the CPU has AVX2 (checked above).
                    unsafe { psi_stress_tangent_avx2(&m, &f, &mut e.gradient, &mut e.hessian) }
                } else {
                    psi_stress_tangent_baseline(&m, &f, &mut e.gradient, &mut e.hessian)
                };
                e
            };
            crate::evaluation::assert_same_bits(&run(false), &run(true));
        }
    }
}
