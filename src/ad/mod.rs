//! Derivatives by automatic differentiation.
//!
//! These free functions ALWAYS use AD, whatever a type overrides, so that a
//! hand-coded kernel can be compared with them (see [`crate::check`]).
//! [`evaluate`] and [`evaluate_stencil`] are the defaults of the one fused
//! element call ([`EnergyDensity::evaluate`], [`Stencil::evaluate`]): for a
//! Hessian request, ONE second-order tape pass gives the value, the
//! gradient and the Hessian together, and the projection then first tries
//! the exact LDLᵀ PSD test ([`crate::projection::psd_above`]) so that a
//! definite block costs no eigen-decomposition.
//!
//! # Strategy
//!
//! First derivatives (`first_piola`, `stencil_gradient`, and a
//! `Need::Gradient` request) use one forward pass of a dense gradient dual
//! (`src/ad/forward.rs`: the value and `[f64; K]`, no tape, no `Option`).
//! Second derivatives (`psi_stress_tangent`,
//! `tangent`, `stencil_energy_gradient_hessian`, `stencil_hessian`) use a
//! tape (`src/ad/tape.rs`): the energy runs once on a 16-byte scalar that
//! records every operation on non-constant numbers (except adding a
//! constant, or multiplying by 0 or 1) with its local first and second
//! derivatives on a thread-local tape; a reverse sweep gives the adjoints v̄ₙ and the
//! gradient, and the Hessian is accumulated as
//! ∇²y = Σₙ v̄ₙ Σ_{p,q} (∂²φₙ/∂v_p∂v_q) ∇v_p ∇v_qᵀ over the nonlinear
//! nodes only, with one-variable gradients (entries of F, x) kept sparse.
//! Sums and products with constants contribute nothing, so the generic code
//! users write (nalgebra products that multiply by `T::one()`, folds from
//! `T::zero()`) costs little, and small values keep user-code copies cheap.
//! The helpers [`crate::math::det`], [`crate::math::norm_squared`] (so
//! `first_invariant`, `ln_det`) and [`crate::math::fourth_invariant`] of a
//! matrix of the pass's variables record ONE node each, with their
//! closed-form first and second derivatives (`src/ad/compound.rs`), instead
//! of the dozen or more operations of their arithmetic: writing ψ with them is what makes a ψ(F)-only Neo-Hookean
//! cost 2× the hand-coded kernel rather than 3×.
//!
//! The material families differentiate ψ̂ over their own few numbers
//! instead: (I₁, I₂, J) for [`crate::IsotropicDensity`], the stretches for
//! [`crate::StretchDensity`], the fiber invariants for
//! [`crate::AnisotropicDensity`]. For 3 to 7 variables a dense
//! second-order forward dual (`src/ad/hess_dual.rs`: value, gradient and
//! the Hessian's upper triangle in fixed arrays, every operation inlined)
//! costs less than recording a tape.
//!
//! # Cost
//!
//! The tape's values are 16 bytes and linear operations cost only
//! bookkeeping, so it beats a dense second-order dual (whose every
//! intermediate carries the full packed Hessian) on the copies generic user
//! code makes. Isotropic models written in invariants
//! ([`crate::IsotropicDensity`]) avoid most of the cost: AD runs over three
//! numbers and the chain rule to F is closed form. The measured times and
//! instruction counts of every strategy, hand-coded kernels included, are in
//! `BENCHMARKS.md` ("AD strategies"; `cargo bench --bench ad`), not here,
//! where they would go stale.

use crate::density::EnergyDensity;
use crate::evaluation::{DensityEvaluation, Evaluation, Need, StencilEvaluation};
use crate::math::{AssertDim, AssertSquare};
use crate::projection::{Projection, project_symmetric_in_place};
use crate::stencil::{AssertCoords, Stencil};
use nalgebra::{SMatrix, SVector, Vector3};

pub(crate) mod compound;
mod elementary;
mod forward;
mod hess_dual;
mod scalar_traits;
mod tape;
use forward::GradDual;
pub(crate) use forward::gradient as forward_gradient_of;
pub(crate) use hess_dual::hessian as forward_hessian;
use tape::{Pass, TapeDual};

/// ψ and, as `need` says, P and the projected tangent, by AD over the
/// entries of F — the default of [`EnergyDensity::evaluate`], whatever the
/// material overrides:
///
/// - `Energy`: ψ on `f64`;
/// - `Gradient`: ψ and P from one forward pass of a D²-wide dense gradient
///   dual (`src/ad/forward.rs`; what MPM and the explicit integrators
///   call), equal to the P of a Hessian request to rounding;
/// - `Hessian(p)`: ψ, P and ∂P/∂F from ONE second-order pass
///   ([`psi_stress_tangent`]), then
///   [`project_symmetric`](crate::projection::project_symmetric) (its
///   Gershgorin and Cholesky tests return a definite tangent untouched, so
///   only an indefinite one pays for an eigen-decomposition).
///
/// Inlined (it only dispatches), so that a caller with a constant `need`
/// keeps just its branch: [`first_piola`](crate::EnergyDensityExt::first_piola)
/// (MPM's stress) then never writes the zero tangent it would discard.
#[inline(always)]
pub fn evaluate<M: EnergyDensity + ?Sized, const D: usize, const DD: usize>(
    m: &M,
    f: &SMatrix<f64, D, D>,
    need: Need,
) -> DensityEvaluation<D, DD> {
    match need {
        Need::Energy => Evaluation::value_only(m.psi(f)),
        Need::Gradient => {
            let (psi, p) = psi_gradient::<M, D, DD>(m, f);
            Evaluation::with_gradient(psi, p)
        }
        Need::Hessian(projection) => projected_evaluation(m, f, projection),
    }
}

/// ψ and P from one forward pass over the DD entries of F (what MPM and
/// the explicit integrators call); P equals the tape's of a Hessian
/// request to rounding. Not inlined: its caller inlines the dispatch, and
/// this pass compiles best on its own (inlined into MPM's stress, it ran
/// ≈ 10 % slower in `benches/mpm.rs`).
#[inline(never)]
fn psi_gradient<M: EnergyDensity + ?Sized, const D: usize, const DD: usize>(
    m: &M,
    f: &SMatrix<f64, D, D>,
) -> (f64, SMatrix<f64, D, D>) {
    let () = AssertSquare::<D, DD>::OK;
    let x: [f64; DD] = std::array::from_fn(|k| f.as_slice()[k]);
    let (psi, p) = forward_gradient(&x, |v| {
        m.psi(&SMatrix::<GradDual<DD>, D, D>::from_fn(|i, j| v[i + D * j]))
    });
    (psi, SMatrix::from_column_slice(&p))
}

/// ψ, P and the projected tangent from one second-order pass, filled in
/// place: the tangent is not copied on its way out.
fn projected_evaluation<M: EnergyDensity + ?Sized, const D: usize, const DD: usize>(
    m: &M,
    f: &SMatrix<f64, D, D>,
    projection: Projection,
) -> DensityEvaluation<D, DD> {
    let mut e = Evaluation {
        value: 0.0,
        gradient: SMatrix::zeros(),
        hessian: SMatrix::zeros(),
    };
    e.value = psi_stress_tangent_into(m, f, &mut e.gradient, &mut e.hessian);
    project_symmetric_in_place(&mut e.hessian, projection);
    e
}

/// E and, as `need` says, ∂E/∂x and the projected ∂²E/∂x² of a stencil by
/// AD over its `K` coordinates — the default of [`Stencil::evaluate`]:
/// `Gradient` is one forward pass of a K-wide dense gradient dual (equal
/// to the gradient of a Hessian request to rounding), `Hessian(p)` one
/// second-order tape pass ([`stencil_energy_gradient_hessian`]) then
/// [`project_symmetric`](crate::projection::project_symmetric).
pub fn evaluate_stencil<S: Stencil<N, K> + ?Sized, const N: usize, const K: usize>(
    s: &S,
    x: &[Vector3<f64>; N],
    need: Need,
) -> StencilEvaluation<K> {
    let () = AssertCoords::<N, K>::OK;
    match need {
        Need::Energy => Evaluation::value_only(s.energy(x)),
        Need::Gradient => {
            let (e, g) = stencil_energy_gradient(s, x);
            Evaluation::with_gradient(e, g)
        }
        Need::Hessian(projection) => {
            let (value, gradient, mut hessian) = stencil_energy_gradient_hessian(s, x);
            project_symmetric_in_place(&mut hessian, projection);
            Evaluation {
                value,
                gradient,
                hessian,
            }
        }
    }
}

/// P = ∂ψ/∂F by forward AD, one pass per column of F with a `D`-wide dual.
pub fn first_piola<M: EnergyDensity + ?Sized, const D: usize>(
    m: &M,
    f: &SMatrix<f64, D, D>,
) -> SMatrix<f64, D, D> {
    psi_first_piola(m, f).1
}

/// ψ and P = ∂ψ/∂F by forward AD (see [`first_piola`]); P = 0 where ψ is
/// not finite.
fn psi_first_piola<M: EnergyDensity + ?Sized, const D: usize>(
    m: &M,
    f: &SMatrix<f64, D, D>,
) -> (f64, SMatrix<f64, D, D>) {
    let () = AssertDim::<D>::OK;
    let (psi, p) = if D == 2 {
        let e = evaluate::<M, 2, 4>(m, &SMatrix::from_column_slice(f.as_slice()), Need::Gradient);
        (e.value, SMatrix::from_column_slice(e.gradient.as_slice()))
    } else {
        let e = evaluate::<M, 3, 9>(m, &SMatrix::from_column_slice(f.as_slice()), Need::Gradient);
        (e.value, SMatrix::from_column_slice(e.gradient.as_slice()))
    };
    if psi.is_finite() {
        (psi, p)
    } else {
        (psi, SMatrix::zeros())
    }
}

/// The value and gradient of `y(v)` at `x` by one forward pass of a
/// `K`-wide [`GradDual`] (`v` the `K` variables).
#[inline(always)]
fn forward_gradient<const K: usize>(
    x: &[f64; K],
    y: impl FnOnce(&[GradDual<K>; K]) -> GradDual<K>,
) -> (f64, [f64; K]) {
    let v: [GradDual<K>; K] = std::array::from_fn(|k| GradDual::variable(x[k], k));
    let y = y(&v);
    (y.value(), *y.gradient())
}

/// ∂P/∂F = ∂²ψ/∂F² by second-order AD over the `DD = D²` entries of F
/// (column-major `vec`; see [`psi_stress_tangent`]).
pub fn tangent<M: EnergyDensity + ?Sized, const D: usize, const DD: usize>(
    m: &M,
    f: &SMatrix<f64, D, D>,
) -> SMatrix<f64, DD, DD> {
    psi_stress_tangent(m, f).2
}

/// ψ, P = ∂ψ/∂F and ∂P/∂F = ∂²ψ/∂F² (column-major `vec`,
/// `[(i + D j, k + D l)] = ∂²ψ/∂F_ij∂F_kl`) in one second-order AD pass over
/// the `DD = D²` entries of F (the tape strategy of the module docs).
#[inline]
pub fn psi_stress_tangent<M: EnergyDensity + ?Sized, const D: usize, const DD: usize>(
    m: &M,
    f: &SMatrix<f64, D, D>,
) -> (f64, SMatrix<f64, D, D>, SMatrix<f64, DD, DD>) {
    let mut p = SMatrix::<f64, D, D>::zeros();
    let mut a = SMatrix::<f64, DD, DD>::zeros();
    let psi = psi_stress_tangent_into(m, f, &mut p, &mut a);
    (psi, p, a)
}

/// [`psi_stress_tangent`] into `p` and `a`, which must be zero; returns ψ.
#[inline]
fn psi_stress_tangent_into<M: EnergyDensity + ?Sized, const D: usize, const DD: usize>(
    m: &M,
    f: &SMatrix<f64, D, D>,
    p: &mut SMatrix<f64, D, D>,
    a: &mut SMatrix<f64, DD, DD>,
) -> f64 {
    let () = AssertDim::<D>::OK;
    let () = AssertSquare::<D, DD>::OK;
    let x: [f64; DD] = std::array::from_fn(|k| f.as_slice()[k]);
    let (pass, v) = Pass::begin(&x);
    let psi = m.psi(&SMatrix::<TapeDual, D, D>::from_fn(|i, j| v[i + D * j]));
    pass.hessian(psi, p.as_mut_slice(), a)
}

/// ∂E/∂x of a stencil by forward AD over its `K` coordinates (one pass of a
/// `K`-wide dual).
pub fn stencil_gradient<S: Stencil<N, K> + ?Sized, const N: usize, const K: usize>(
    s: &S,
    x: &[Vector3<f64>; N],
) -> SVector<f64, K> {
    stencil_energy_gradient(s, x).1
}

/// E and ∂E/∂x of a stencil by one forward pass over its `K` coordinates.
fn stencil_energy_gradient<S: Stencil<N, K> + ?Sized, const N: usize, const K: usize>(
    s: &S,
    x: &[Vector3<f64>; N],
) -> (f64, SVector<f64, K>) {
    let () = AssertCoords::<N, K>::OK;
    let q: [f64; K] = std::array::from_fn(|i| x[i / 3][i % 3]);
    let (e, g) = forward_gradient(&q, |v| {
        s.energy(&std::array::from_fn(|a| {
            Vector3::new(v[3 * a], v[3 * a + 1], v[3 * a + 2])
        }))
    });
    (e, SVector::from(g))
}

/// ∂²E/∂x² of a stencil by second-order AD over its `K` coordinates.
pub fn stencil_hessian<S: Stencil<N, K> + ?Sized, const N: usize, const K: usize>(
    s: &S,
    x: &[Vector3<f64>; N],
) -> SMatrix<f64, K, K> {
    stencil_energy_gradient_hessian(s, x).2
}

/// Energy, gradient and Hessian of a stencil in one second-order AD pass over
/// its `K = 3N` coordinates (the tape strategy of the module docs).
pub fn stencil_energy_gradient_hessian<
    S: Stencil<N, K> + ?Sized,
    const N: usize,
    const K: usize,
>(
    s: &S,
    x: &[Vector3<f64>; N],
) -> (f64, SVector<f64, K>, SMatrix<f64, K, K>) {
    let () = AssertCoords::<N, K>::OK;
    let q: [f64; K] = std::array::from_fn(|i| x[i / 3][i % 3]);
    let (pass, v) = Pass::begin(&q);
    let e = s.energy(&std::array::from_fn(|a| {
        Vector3::new(v[3 * a], v[3 * a + 1], v[3 * a + 2])
    }));
    let mut g = SVector::<f64, K>::zeros();
    let mut h = SMatrix::<f64, K, K>::zeros();
    let e = pass.hessian(e, g.as_mut_slice(), &mut h);
    (e, g, h)
}

/// The material `M` with every derivative taken by AD from its ψ, whatever
/// `M` overrides: `AdOnly(m).tangent(f) == ad::tangent(&m, f)`.
///
/// Use it to compare a hand-coded kernel with AD inside an element
/// (`Tet4<AdOnly<M>>` against `Tet4<M>`), or to switch a kernel off. For
/// an [`crate::IsotropicDensity`] it bypasses the invariant-space chain rule
/// too: AD over the entries of F, through ψ(F) = ψ̂(I₁(F), I₂(F), J(F)).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AdOnly<M>(pub M);

impl<M: EnergyDensity> EnergyDensity for AdOnly<M> {
    fn psi<T: crate::Real, const D: usize>(&self, f: &SMatrix<T, D, D>) -> T {
        self.0.psi(f)
    }
    // `evaluate` keeps its default: `ad::evaluate`.
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::density::EnergyDensityExt;
    use crate::energies::{Arap, Corotated, LinearElastic, NeoHookean, StVK, StableNeoHookean};
    use crate::{Lame, Real};
    use nalgebra::{Matrix2, Matrix3, SMatrix, SVector, Vector3};

    /// Forwards only ψ, so that every derivative comes from AD.
    struct PsiOnly<M>(M);

    impl<M: EnergyDensity> EnergyDensity for PsiOnly<M> {
        fn psi<T: Real, const D: usize>(&self, f: &SMatrix<T, D, D>) -> T {
            self.0.psi(f)
        }
    }

    /// The reference: num-dual's Hessian over vec(F).
    fn reference<M: EnergyDensity, const D: usize, const DD: usize>(
        m: &M,
        f: &SMatrix<f64, D, D>,
    ) -> (f64, SVector<f64, DD>, SMatrix<f64, DD, DD>) {
        let v = SVector::<f64, DD>::from_column_slice(f.as_slice());
        num_dual::hessian(
            |v| m.psi(&SMatrix::<_, D, D>::from_column_slice(v.as_slice())),
            &v,
        )
    }

    /// max |a − b| ≤ tol · max(|b|), entrywise over the slices (no NaN).
    fn assert_close(what: &str, a: &[f64], b: &[f64], tol: f64) {
        assert!(
            a.iter().chain(b).all(|v| !v.is_nan()),
            "{what}: NaN in {a:?} or {b:?}"
        );
        let scale = b.iter().fold(0.0f64, |s, x| s.max(x.abs()));
        let err = a
            .iter()
            .zip(b)
            .fold(0.0f64, |s, (x, y)| s.max((x - y).abs()));
        assert!(
            err <= tol * scale.max(f64::MIN_POSITIVE),
            "{what}: max error {err:e} vs scale {scale:e}"
        );
    }

    use crate::linalg::Lcg;

    /// Uniform in [−1, 1).
    fn next(r: &mut Lcg) -> f64 {
        r.unit() * 2.0 - 1.0
    }

    /// Random deformation gradients I + 0.3 R with det F > 0, plus one with
    /// det F < 0 (a reflection) when `inverted`.
    fn samples<const D: usize>(seed: u64, inverted: bool) -> Vec<SMatrix<f64, D, D>> {
        let mut r = Lcg(seed);
        let mut out: Vec<_> = (0..4)
            .map(|_| SMatrix::<f64, D, D>::identity() + SMatrix::from_fn(|_, _| 0.3 * next(&mut r)))
            .collect();
        assert!(out.iter().all(|f| crate::math::det(f) > 0.0));
        if inverted {
            let mut f = out[0];
            f.row_mut(0).neg_mut();
            out.push(f);
        }
        out
    }

    fn check_material<M: EnergyDensity, const D: usize, const DD: usize>(
        name: &str,
        m: M,
        inverted: bool,
    ) {
        let m = PsiOnly(m);
        for (s, f) in samples::<D>(D as u64 * 7919, inverted).iter().enumerate() {
            let (psi, g, h) = reference::<_, D, DD>(&m, f);
            let (psi_ad, p, a) = psi_stress_tangent::<_, D, DD>(&m, f);
            let what = format!("{name} D={D} sample {s}");
            assert_close(&format!("{what} ψ"), &[psi_ad], &[psi], 1e-12);
            assert_close(&format!("{what} P"), p.as_slice(), g.as_slice(), 1e-12);
            assert_close(&format!("{what} ∂P/∂F"), a.as_slice(), h.as_slice(), 1e-12);
            assert_close(
                &format!("{what} sym"),
                a.as_slice(),
                a.transpose().as_slice(),
                0.0,
            );
            let t: SMatrix<f64, DD, DD> = tangent(&m, f);
            assert_eq!(t, a);
            let p1 = first_piola(&m, f);
            assert_close(
                &format!("{what} first_piola"),
                p1.as_slice(),
                g.as_slice(),
                1e-12,
            );
            // The trait defaults and AdOnly agree with the free functions:
            // a gradient request is the forward pass of `first_piola`, bit
            // for bit, and equals the tape's P of a Hessian request to
            // rounding (a few ulps of the largest term).
            assert_eq!(m.first_piola(f), p1);
            assert_close(
                &format!("{what} P fwd/tape"),
                p1.as_slice(),
                p.as_slice(),
                1e-14,
            );
            assert_eq!(m.psi_stress_tangent::<D, DD>(f), (psi_ad, p, a));
            assert_eq!(
                AdOnly(PsiOnly(Borrowed(&m)))
                    .psi_stress_tangent::<D, DD>(f)
                    .2,
                a
            );
        }
    }

    /// A borrowed material (`&M` cannot implement `EnergyDensity`: the
    /// blanket impl for `IsotropicDensity` types reserves it).
    struct Borrowed<'a, M>(&'a M);

    impl<M: EnergyDensity> EnergyDensity for Borrowed<'_, M> {
        fn psi<T: Real, const D: usize>(&self, f: &SMatrix<T, D, D>) -> T {
            self.0.psi(f)
        }
    }

    fn lame() -> Lame {
        Lame::from_young_poisson(1e5, 0.3).unwrap()
    }

    /// Every elementary function of `DualNum`, coupled across entries of F
    /// so that cross derivatives matter.
    struct Elementary;

    impl EnergyDensity for Elementary {
        fn psi<T: Real, const D: usize>(&self, f: &SMatrix<T, D, D>) -> T {
            let (a, b, c) = (f[(0, 0)], f[(1, 1)], f[(0, 1)]);
            let u = a * b; // ≈ 1, positive
            let s = c * a * 0.5; // small: |s| < 1
            let (sin, cos) = s.sin_cos();
            let terms = [
                u.recip(),
                u.powi(3),
                u.powi(-2),
                u.powf(2.5),
                u.sqrt(),
                u.cbrt(),
                s.exp(),
                s.exp2(),
                s.exp_m1(),
                u.ln(),
                u.log(3.0),
                u.log2(),
                u.log10(),
                s.ln_1p(),
                s.sin() * a,
                s.cos() * b,
                s.tan(),
                sin * cos * u,
                s.asin(),
                s.acos() * a,
                s.atan(),
                s.atan2(u),
                u.atan2(s),
                s.sinh(),
                s.cosh() * b,
                s.tanh(),
                s.asinh(),
                (u + 1.0).acosh(),
                s.atanh(),
                s.sph_j0(),
                s.sph_j1(),
                s.sph_j2(),
            ];
            terms.iter().fold(T::zero(), |acc, t| acc + *t * b)
        }
    }

    /// The tape's ψ, P and ∂P/∂F against num-dual's at `f` (ψ to 1e-13,
    /// the derivatives to 1e-12 relative); returns num-dual's P.
    fn tape_matches_num_dual<M: EnergyDensity, const D: usize, const DD: usize>(
        what: &str,
        m: &M,
        f: &SMatrix<f64, D, D>,
    ) -> SVector<f64, DD> {
        let (psi, g, h) = reference::<_, D, DD>(m, f);
        let (e, p, a) = psi_stress_tangent::<_, D, DD>(m, f);
        assert_close(&format!("{what} D={D} ψ"), &[e], &[psi], 1e-13);
        assert_close(
            &format!("{what} D={D} P"),
            p.as_slice(),
            g.as_slice(),
            1e-12,
        );
        assert_close(
            &format!("{what} D={D} ∂P/∂F"),
            a.as_slice(),
            h.as_slice(),
            1e-12,
        );
        g
    }

    #[test]
    fn every_elementary_function_of_the_tape_matches_num_dual() {
        fn one<const D: usize, const DD: usize>(f: &SMatrix<f64, D, D>) {
            tape_matches_num_dual::<_, D, DD>("tape", &Elementary, f);
        }
        one::<2, 4>(&Matrix2::new(1.1, 0.3, -0.1, 0.9));
        one::<3, 9>(&Matrix3::new(
            1.1, 0.3, 0.05, -0.1, 0.9, 0.1, 0.2, -0.05, 1.02,
        ));
    }

    #[test]
    fn materials_match_num_dual_in_2d_and_3d() {
        let l = lame();
        check_material::<_, 2, 4>("NeoHookean", NeoHookean::new(l), false);
        check_material::<_, 3, 9>("NeoHookean", NeoHookean::new(l), false);
        check_material::<_, 2, 4>("StVK", StVK::new(l), true);
        check_material::<_, 3, 9>("StVK", StVK::new(l), true);
        check_material::<_, 2, 4>("LinearElastic", LinearElastic::new(l), true);
        check_material::<_, 3, 9>("LinearElastic", LinearElastic::new(l), true);
        let snh = StableNeoHookean::new(l).unwrap();
        check_material::<_, 2, 4>("StableNeoHookean", snh, true);
        check_material::<_, 3, 9>("StableNeoHookean", snh, true);
        check_material::<_, 2, 4>("Corotated", Corotated::new(l), true);
        check_material::<_, 3, 9>("Corotated", Corotated::new(l), true);
        check_material::<_, 2, 4>("Arap", Arap::new(l), true);
        check_material::<_, 3, 9>("Arap", Arap::new(l), true);
    }

    /// det, ‖·‖² and I₄ (one compound tape node each where their arguments
    /// are the variables or their scalings) on every pattern of arguments:
    /// F itself, a scaled and shifted F, Fᵀ (the variables permuted),
    /// entries repeated, constants mixed in, and F² (dense arguments: the
    /// plain arithmetic).
    struct Compounds;

    impl EnergyDensity for Compounds {
        fn psi<T: Real, const D: usize>(&self, f: &SMatrix<T, D, D>) -> T {
            use crate::math::{det, fourth_invariant, norm_squared};
            let a = Vector3::new(0.6, -0.48, 0.64); // unit
            let scaled = f * T::from(2.0) - SMatrix::<T, D, D>::identity() * T::from(0.5);
            let mut mixed = f.transpose();
            mixed[(0, 0)] = f[(1, 1)]; // F₁₁ twice, at (0, 0) and (1, 1)
            mixed[(D - 1, 0)] = T::from(0.25);
            let product = f * f;
            let terms = [
                det(f).ln(),
                det(&scaled) * norm_squared(f),
                det(&f.transpose()).powi(2),
                det(&mixed) * det(f),
                norm_squared(&mixed).sqrt(),
                norm_squared(&scaled) * det(&scaled),
                det(&product).ln() * norm_squared(&product),
                (fourth_invariant(f, &a) - 1.0).powi(2) * 3.0,
                fourth_invariant(&scaled, &a).sqrt() * det(f),
                fourth_invariant(&mixed, &a) * fourth_invariant(&product, &a),
            ];
            terms.iter().fold(T::zero(), |acc, t| acc + *t)
        }
    }

    #[test]
    fn compound_nodes_match_num_dual_for_every_argument_pattern() {
        fn one<const D: usize, const DD: usize>(f: &SMatrix<f64, D, D>) {
            let g = tape_matches_num_dual::<_, D, DD>("compounds", &Compounds, f);
            // The first-order chain rules of the same helpers (the forward
            // pass of a gradient request).
            let p_fwd = first_piola(&Compounds, f);
            assert_close(
                &format!("compounds D={D} P forward"),
                p_fwd.as_slice(),
                g.as_slice(),
                1e-12,
            );
        }
        for f in samples::<2>(11, false) {
            one::<2, 4>(&f);
        }
        for f in samples::<3>(13, false) {
            one::<3, 9>(&f);
        }
    }

    #[test]
    fn inadmissible_state_gives_infinite_energy_and_zero_derivatives() {
        let m = PsiOnly(NeoHookean::new(lame()));
        let f = Matrix3::new(-1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0);
        let (psi, p, a) = psi_stress_tangent::<_, 3, 9>(&m, &f);
        assert_eq!(psi, f64::INFINITY);
        assert!(p.iter().chain(a.iter()).all(|v| *v == 0.0));
    }

    /// E(x) for a stencil over one vertex, exercising every operation of the
    /// scalar type (each term is smooth at the sample points, all of whose
    /// coordinates lie in (0.3, 1.8)).
    struct AllOps;

    impl Stencil<1, 3> for AllOps {
        fn energy<T: Real>(&self, x: &[Vector3<T>; 1]) -> T {
            let [a, b, c] = [x[0][0], x[0][1], x[0][2]];
            let half = T::from(0.5);
            let mut e = a * b + a / c - b * 2.0 + c / 3.0 + (a - 1.0) * (c + 0.5);
            e += a.recip() + b.powi(3) + c.powi(-2) + a.powf(1.7) + b.powf(2.0);
            e -= a.sqrt() * c.cbrt();
            e += (a * 0.3).exp() + b.exp2() + c.exp_m1();
            e += a.ln() * b + b.log(3.0) + c.log2() + a.log10() + b.ln_1p();
            e += (a + b).sin() * c.cos() + (a * 0.5).tan();
            let (s, co) = (b * c).sin_cos();
            e += s * co;
            e += (a * 0.5).asin() + (b * 0.5).acos() + (c - a).atan() + a.atan2(b);
            e += (a * 0.5).sinh() + b.cosh() + (c * 0.5).tanh();
            e += a.asinh() + (b + 1.5).acosh() + (c * 0.5).atanh();
            e += a.sph_j0() + b.sph_j1() + c.sph_j2();
            e += (a - 2.0).abs() * b + (-c) * a + a.mul_add(b, c) + a.powd(half * b);
            let mut acc = a;
            acc *= b;
            acc /= c;
            acc -= a;
            acc += b;
            acc *= 2.0;
            acc /= 3.0;
            acc -= 1.0;
            acc += 0.25;
            e + acc + [a, b, c].into_iter().sum::<T>() * [a, b, c].into_iter().product::<T>()
        }
    }

    fn check_stencil<S: Stencil<N, K>, const N: usize, const K: usize>(
        name: &str,
        s: &S,
        x: &[Vector3<f64>; N],
    ) {
        let (e, g, h): (f64, SVector<f64, K>, SMatrix<f64, K, K>) = num_dual::hessian(
            |q| s.energy(&crate::stencil::unflatten(&q)),
            &crate::stencil::flatten(x),
        );
        let (e_ad, g_ad, h_ad) = stencil_energy_gradient_hessian(s, x);
        assert_close(&format!("{name} E"), &[e_ad], &[e], 1e-12);
        assert_close(&format!("{name} ∇E"), g_ad.as_slice(), g.as_slice(), 1e-12);
        assert_close(&format!("{name} ∇²E"), h_ad.as_slice(), h.as_slice(), 1e-12);
        assert_eq!(stencil_hessian(s, x), h_ad);
        let g1 = stencil_gradient(s, x);
        assert_close(
            &format!("{name} gradient"),
            g1.as_slice(),
            g.as_slice(),
            1e-12,
        );
    }

    /// a mod b (num-dual does not implement it): value a − b trunc(a/b),
    /// derivatives those of a − q b with q = trunc(a/b) held fixed.
    struct Modulo;
    impl Stencil<1, 3> for Modulo {
        fn energy<T: Real>(&self, x: &[Vector3<T>; 1]) -> T {
            let [a, b, c] = [x[0][0], x[0][1], x[0][2]];
            (a * b) % c + (a * c) % 0.5
        }
    }

    #[test]
    fn remainder_is_differentiated_piecewise() {
        let x = [Vector3::new(1.3, 2.1, 0.7)];
        let (e, g, h) = stencil_energy_gradient_hessian(&Modulo, &x);
        let [a, b, c]: [f64; 3] = [1.3, 2.1, 0.7];
        let q1 = (a * b / c).trunc();
        assert_close("value", &[e], &[(a * b) % c + (a * c) % 0.5], 1e-15);
        let g_ref = [b + c, a, -q1 + a];
        assert_close("gradient", g.as_slice(), &g_ref, 1e-15);
        // ∂²/∂a∂b = 1 (from a b), ∂²/∂a∂c = 1 (from a c), the rest 0.
        let h_ref = [0.0, 1.0, 1.0, 1.0, 0.0, 0.0, 1.0, 0.0, 0.0];
        assert_close("Hessian", h.as_slice(), &h_ref, 1e-15);
    }

    #[test]
    fn every_scalar_operation_matches_num_dual() {
        for x in [
            Vector3::new(0.7, 0.4, 1.3),
            Vector3::new(1.1, 0.6, 0.9),
            Vector3::new(0.35, 1.2, 1.7),
        ] {
            check_stencil("all ops", &AllOps, &[x]);
        }
    }

    /// E = k/2 (‖x₁ − x₀‖ − L)².
    struct Spring;
    impl Stencil<2, 6> for Spring {
        fn energy<T: Real>(&self, x: &[Vector3<T>; 2]) -> T {
            let s = crate::math::norm(&(x[1] - x[0])) - 1.0;
            s * s * 5.0
        }
    }

    /// (Area − A₀)² of a triangle.
    struct Area;
    impl Stencil<3, 9> for Area {
        fn energy<T: Real>(&self, x: &[Vector3<T>; 3]) -> T {
            let n = crate::math::cross(&(x[1] - x[0]), &(x[2] - x[0]));
            let a = crate::math::norm(&n) * 0.5 - 0.4;
            a * a
        }
    }

    /// Dihedral-angle bending on the hinge (x₀, x₁).
    struct Hinge;
    impl Stencil<4, 12> for Hinge {
        fn energy<T: Real>(&self, x: &[Vector3<T>; 4]) -> T {
            use crate::math::{cross, dot, norm};
            let e = x[1] - x[0];
            let n1 = cross(&e, &(x[2] - x[0]));
            let n2 = cross(&(x[3] - x[0]), &e);
            let sin = dot(&cross(&n1, &n2), &e) / norm(&e);
            let d = sin.atan2(dot(&n1, &n2)) - 0.3;
            d * d * 2.0
        }
    }

    /// A polynomial coupling five vertices (K = 15).
    struct Five;
    impl Stencil<5, 15> for Five {
        fn energy<T: Real>(&self, x: &[Vector3<T>; 5]) -> T {
            let c = (x[0] + x[1] + x[2] + x[3] + x[4]) * T::from(0.2);
            x.iter().fold(T::zero(), |s, p| {
                let d = p - c;
                let r2 = crate::math::dot(&d, &d);
                s + r2 * r2 + d[0] * d[1] * d[2]
            })
        }
    }

    #[test]
    fn stencils_match_num_dual() {
        let p = |a: f64, b: f64, c: f64| Vector3::new(a, b, c);
        check_stencil("spring", &Spring, &[p(0.1, -0.2, 0.3), p(1.2, 0.4, -0.1)]);
        let tri = [p(0.0, 0.0, 0.1), p(1.0, 0.2, 0.0), p(0.3, 0.9, -0.2)];
        check_stencil("area", &Area, &tri);
        let hinge = [
            p(0.0, 0.0, 0.0),
            p(1.0, 0.1, 0.0),
            p(0.4, 0.9, 0.2),
            p(0.5, -0.8, 0.3),
        ];
        check_stencil("hinge", &Hinge, &hinge);
        let mut r = Lcg(42);
        let five: [Vector3<f64>; 5] =
            std::array::from_fn(|_| p(next(&mut r), next(&mut r), next(&mut r)));
        check_stencil("five", &Five, &five);
        let rest = [
            p(0.0, 0.0, 0.0),
            p(1.0, 0.0, 0.0),
            p(0.0, 1.0, 0.0),
            p(0.0, 0.0, 1.0),
        ];
        let tet = crate::Tet4::new(&rest, NeoHookean::new(lame())).unwrap();
        let x = [
            p(0.1, 0.0, 0.0),
            p(1.1, 0.1, 0.0),
            p(0.0, 0.9, 0.1),
            p(0.1, 0.0, 1.2),
        ];
        check_stencil("tet4 over 12 coordinates", &tet, &x);
    }

    /// Constant, affine and single-variable outputs.
    struct Degenerate(u8);
    impl Stencil<1, 3> for Degenerate {
        fn energy<T: Real>(&self, x: &[Vector3<T>; 1]) -> T {
            match self.0 {
                0 => T::from(2.5),
                1 => x[0][0] * 2.0 - x[0][2] + 1.0,
                2 => x[0][1] + 0.0,
                _ => (x[0][2] * x[0][2]).sin(),
            }
        }
    }

    #[test]
    fn constant_affine_and_single_variable_outputs() {
        let x = [Vector3::new(0.3, -0.7, 1.1)];
        for k in 0..4 {
            check_stencil(&format!("degenerate {k}"), &Degenerate(k), &x);
        }
        let (e, g, h) = stencil_energy_gradient_hessian(&Degenerate(0), &x);
        assert_eq!(e, 2.5);
        assert!(g.iter().chain(h.iter()).all(|v| *v == 0.0));
    }

    /// A material whose ψ itself runs an AD pass (on f64 data): passes nest.
    struct Nested;
    impl EnergyDensity for Nested {
        fn psi<T: Real, const D: usize>(&self, f: &SMatrix<T, D, D>) -> T {
            let inner = NeoHookean::new(lame());
            let f0 = f.map(|v| v.re());
            let (psi0, _, _) = psi_stress_tangent::<_, D, 9>(&PsiOnly(inner), &f0);
            inner.psi(f) * 2.0 + psi0
        }
    }

    #[test]
    fn nested_passes_do_not_disturb_each_other() {
        let f = samples::<3>(5, false)[1];
        let (psi, p, a) = psi_stress_tangent::<_, 3, 9>(&Nested, &f);
        let (psi1, p1, a1) = psi_stress_tangent::<_, 3, 9>(&PsiOnly(NeoHookean::new(lame())), &f);
        assert_close("ψ", &[psi], &[3.0 * psi1], 1e-14);
        assert_close("P", p.as_slice(), (p1 * 2.0).as_slice(), 1e-14);
        assert_close("A", a.as_slice(), (a1 * 2.0).as_slice(), 1e-14);
    }

    /// Keeps the first dual number it sees and reuses it in later passes.
    struct Leaky(std::sync::Mutex<Option<Box<dyn std::any::Any + Send>>>);
    impl EnergyDensity for Leaky {
        fn psi<T: Real, const D: usize>(&self, f: &SMatrix<T, D, D>) -> T {
            let mut kept = self.0.lock().unwrap();
            let old = kept.get_or_insert_with(|| Box::new(f[(0, 0)]));
            let old: T = *old.downcast_ref::<T>().unwrap();
            f[(0, 0)] * old
        }
    }

    #[test]
    #[should_panic(expected = "outside the AD pass")]
    fn a_number_from_another_pass_is_rejected() {
        let m = Leaky(std::sync::Mutex::new(None));
        let f = Matrix3::identity();
        let _ = psi_stress_tangent::<_, 3, 9>(&m, &f);
        let _ = psi_stress_tangent::<_, 3, 9>(&m, &f);
    }

    #[test]
    fn passes_on_several_threads_agree() {
        let m = PsiOnly(Corotated::new(lame()));
        let fs = samples::<3>(11, true);
        let serial: Vec<_> = fs
            .iter()
            .map(|f| psi_stress_tangent::<_, 3, 9>(&m, f))
            .collect();
        std::thread::scope(|s| {
            let handles: Vec<_> = fs
                .iter()
                .map(|f| s.spawn(|| psi_stress_tangent::<_, 3, 9>(&m, f)))
                .collect();
            for (h, r) in handles.into_iter().zip(&serial) {
                assert_eq!(&h.join().unwrap(), r);
            }
        });
    }
}
