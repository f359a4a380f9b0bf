//! Hyperelastic energy densities ψ(F).

use crate::ad;
use crate::evaluation::{DensityEvaluation, Evaluation, Need};
use crate::math::AssertDim;
use crate::projection::Projection;
use crate::scalar::Real;
use nalgebra::{SMatrix, SVector};

/// A hyperelastic strain-energy density ψ(F): energy per unit rest volume
/// as a function of the deformation gradient F = ∂x/∂X.
///
/// # The shape of the trait: ψ, and at most one fused override
///
/// - [`psi`](Self::psi) (required) is ψ(F), written once, generic over the
///   scalar `T` and the dimension `D` (2 for plane-strain triangles, 3 for
///   tetrahedra).
/// - [`evaluate`](Self::evaluate) (optional) is the one call elements make:
///   given F and a [`Need`] (`Energy`, `Gradient`, or `Hessian(projection)`)
///   it returns ψ and, as far as asked, P = ∂ψ/∂F and the tangent ∂P/∂F,
///   projected positive semi-definite as asked, all together in a
///   [`DensityEvaluation`]. The default is ONE AD pass over the D² entries
///   of F (a tape giving ψ, P and ∂P/∂F together, [`ad::evaluate`]) and a
///   numeric projection that first tries a cheap exact PSD test
///   ([`crate::projection::project_symmetric`]). A hand-coded material
///   overrides this single method, sharing J, F⁻¹, … between the parts.
///
/// Apart from [`evaluate_vertex`](Self::evaluate_vertex) (one vertex's
/// blocks for per-vertex solvers, by default from `evaluate`), there is
/// nothing else to override, so a material cannot get a slow path by
/// forgetting a method: the conveniences `first_piola`, `tangent`,
/// `psi_stress_tangent` and `projected_tangent` live in [`EnergyDensityExt`]
/// (implemented for every density, not overridable) and all go through
/// `evaluate`. An explicit or MPM path that needs only P calls
/// `first_piola`, i.e. `evaluate(f, Need::Gradient)`, which for the AD
/// default is a first-order pass only.
///
/// Wrappers (`IsotropicDensity` models via their blanket impl, and any
/// other family of densities that is differentiated elsewhere — principal
/// stretches, anisotropic invariants) implement `evaluate` once for the
/// whole family.
///
/// Matrices are indexed as in nalgebra; the tangent uses nalgebra's
/// column-major `vec`: `tangent[(i + D j, k + D l)] = ∂P_ij/∂F_kl`.
///
/// States where the model is undefined (J = det F ≤ 0 for a model with
/// ln J) must return ψ = +∞ rather than NaN, so that a line search can reject
/// them. Derivatives at such states are not defined; `evaluate` returns
/// zeros there, as AD of the constant +∞ does.
///
/// ```
/// use ergon::prelude::*;
///
/// /// ψ = μ/2 (I₁ − D) − μ ln J + λ/2 ln² J, written once.
/// struct MyNeoHookean { mu: f64, lambda: f64 }
///
/// impl EnergyDensity for MyNeoHookean {
///     fn psi<T: Real, const D: usize>(&self, f: &SMatrix<T, D, D>) -> T {
///         let j = det(f);
///         if j <= 0.0 { return T::from(f64::INFINITY); }
///         let ln_j = j.ln();
///         (first_invariant(f) - D as f64) * (0.5 * self.mu) - ln_j * self.mu
///             + ln_j * ln_j * (0.5 * self.lambda)
///     }
/// }
///
/// let m = MyNeoHookean { mu: 1.0, lambda: 2.0 };
/// let f = Matrix3::new(1.1, 0.1, 0.0, 0.0, 0.9, 0.0, 0.0, 0.0, 1.0);
/// // What an element calls: ψ, P and the Abs-projected tangent, one AD pass.
/// let e = m.evaluate::<3, 9>(&f, Need::Hessian(Projection::Abs));
/// let p = m.first_piola(&f);                        // P alone (first-order AD)
/// assert!((e.gradient - p).norm() < 1e-12 * p.norm());
/// // Symmetric to round-off (an indefinite block goes through Q f(Λ) Qᵀ).
/// assert!((e.hessian - e.hessian.transpose()).norm() <= 1e-12 * e.hessian.norm());
/// ```
pub trait EnergyDensity: Send + Sync {
    /// The energy density ψ(F) (per unit rest volume or area).
    fn psi<T: Real, const D: usize>(&self, f: &SMatrix<T, D, D>) -> T;

    /// ψ and, as `need` says, P = ∂ψ/∂F and the (projected) tangent ∂P/∂F
    /// (`DD` must be `D * D`): the one call elements make. The default is
    /// [`ad::evaluate`]: one AD pass, then the numeric projection with its
    /// PSD test. Parts not asked for are zero.
    #[inline(always)]
    fn evaluate<const D: usize, const DD: usize>(
        &self,
        f: &SMatrix<f64, D, D>,
        need: Need,
    ) -> DensityEvaluation<D, DD>
    where
        Self: Sized,
    {
        ad::evaluate(self, f, need)
    }

    /// ψ with P and the tangent contracted with one shape-function gradient
    /// `g`: P g and the D × D block Σⱼₗ Ã[(i + D j, k + D l)] gⱼ gₗ of the
    /// tangent Ã projected as `projection` says. Times the rest measure
    /// these are a linear element's ∂W/∂x_a and ∂²W/∂x_a² for the vertex
    /// whose shape gradient is g: what a per-vertex solver
    /// ([`Vbd`](crate::integrate::vbd::Vbd)) needs. The default contracts
    /// [`evaluate`](Self::evaluate)`(f, Need::Hessian(projection))`
    /// ([`EnergyDensityExt::vertex_from_tangent`]), so every density
    /// supports it; a hand-coded material may override it
    /// with a cheaper closed form that agrees to round-off (this is the one
    /// exception to "one override": forgetting it costs VBD speed, never
    /// correctness). +∞ with zero blocks where ψ is.
    fn evaluate_vertex<const D: usize, const DD: usize>(
        &self,
        f: &SMatrix<f64, D, D>,
        g: &SVector<f64, D>,
        projection: Projection,
    ) -> Evaluation<SVector<f64, D>, SMatrix<f64, D, D>>
    where
        Self: Sized,
    {
        EnergyDensityExt::vertex_from_tangent::<D, DD>(self, f, g, projection)
    }
}

/// Conveniences over [`EnergyDensity::evaluate`], implemented for every
/// density (and not overridable, so that they always agree with what
/// elements use).
pub trait EnergyDensityExt: EnergyDensity + Sized {
    /// What [`EnergyDensity::evaluate_vertex`] returns by default: ψ, P g
    /// and the tangent block Σⱼₗ Ã[(i + D j, k + D l)] gⱼ gₗ contracted from
    /// `evaluate(f, Need::Hessian(projection))` (the reference a closed-form
    /// override is tested against, and its fallback for projected blocks).
    fn vertex_from_tangent<const D: usize, const DD: usize>(
        &self,
        f: &SMatrix<f64, D, D>,
        g: &SVector<f64, D>,
        projection: Projection,
    ) -> Evaluation<SVector<f64, D>, SMatrix<f64, D, D>> {
        let () = AssertDim::<D>::OK;
        let e = self.evaluate::<D, DD>(f, Need::Hessian(projection));
        let mut h = SMatrix::<f64, D, D>::zeros();
        for k in 0..D {
            // w = Σ_l Ã[:, k + D l] g_l
            let mut w = SVector::<f64, DD>::zeros();
            for l in 0..D {
                w.axpy(g[l], &e.hessian.column(k + D * l), 1.0);
            }
            for i in k..D {
                let mut s = 0.0;
                for j in 0..D {
                    s += w[i + D * j] * g[j];
                }
                h[(i, k)] = s;
                h[(k, i)] = s;
            }
        }
        Evaluation {
            value: e.value,
            gradient: e.gradient * g,
            hessian: h,
        }
    }

    /// First Piola–Kirchhoff stress P = ∂ψ/∂F: `evaluate(f, Need::Gradient)`.
    fn first_piola<const D: usize>(&self, f: &SMatrix<f64, D, D>) -> SMatrix<f64, D, D> {
        let () = AssertDim::<D>::OK;
        if D == 2 {
            let f2 = SMatrix::<f64, 2, 2>::from_column_slice(f.as_slice());
            let p = self.evaluate::<2, 4>(&f2, Need::Gradient).gradient;
            SMatrix::from_column_slice(p.as_slice())
        } else {
            let f3 = SMatrix::<f64, 3, 3>::from_column_slice(f.as_slice());
            let p = self.evaluate::<3, 9>(&f3, Need::Gradient).gradient;
            SMatrix::from_column_slice(p.as_slice())
        }
    }

    /// Tangent ∂P/∂F = ∂²ψ/∂F² as a `D² × D²` matrix in column-major `vec`
    /// order (`DD` must be `D * D`): `evaluate(f, Need::Hessian(None))`.
    fn tangent<const D: usize, const DD: usize>(
        &self,
        f: &SMatrix<f64, D, D>,
    ) -> SMatrix<f64, DD, DD> {
        self.evaluate::<D, DD>(f, Need::Hessian(Projection::None))
            .hessian
    }

    /// ψ, P and ∂P/∂F together: `evaluate(f, Need::Hessian(None))`.
    fn psi_stress_tangent<const D: usize, const DD: usize>(
        &self,
        f: &SMatrix<f64, D, D>,
    ) -> (f64, SMatrix<f64, D, D>, SMatrix<f64, DD, DD>) {
        let e = self.evaluate::<D, DD>(f, Need::Hessian(Projection::None));
        (e.value, e.gradient, e.hessian)
    }

    /// The tangent made positive semi-definite as `projection` says (then
    /// every element Hessian V Bᵀ A B built from it is PSD too):
    /// `evaluate(f, Need::Hessian(projection))`.
    fn projected_tangent<const D: usize, const DD: usize>(
        &self,
        f: &SMatrix<f64, D, D>,
        projection: Projection,
    ) -> SMatrix<f64, DD, DD> {
        self.evaluate::<D, DD>(f, Need::Hessian(projection)).hessian
    }
}

impl<M: EnergyDensity> EnergyDensityExt for M {}
