//! Hyperelastic energy densities ψ(F).

use crate::ad;
use crate::projection::{project_symmetric, Projection};
use crate::scalar::Real;
use nalgebra::SMatrix;

/// A hyperelastic strain-energy density ψ(F): energy per unit rest volume
/// as a function of the deformation gradient F = ∂x/∂X.
///
/// Implement [`psi`](Self::psi) once, generic over the scalar `T` and the
/// dimension `D` (2 for plane-strain triangles, 3 for tetrahedra). The first
/// Piola–Kirchhoff stress P = ∂ψ/∂F and the tangent ∂P/∂F then come from
/// dual-number AD ([`crate::ad`]); override them with closed forms when speed
/// matters and verify the overrides with [`crate::check`].
///
/// Matrices are indexed as in nalgebra; the tangent uses nalgebra's
/// column-major `vec`: `tangent[(i + D j, k + D l)] = ∂P_ij/∂F_kl`.
///
/// States where the model is undefined (J = det F ≤ 0 for a model with
/// ln J) must return ψ = +∞ rather than NaN, so that a line search can reject
/// them. Derivatives at such states are not defined; the built-in closed forms
/// return zeros there, as AD of the constant +∞ does.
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
/// let p = m.first_piola(&f);                        // AD
/// let a: SMatrix<f64, 9, 9> = m.tangent(&f);        // AD
/// assert!((a - a.transpose()).norm() < 1e-12 && p.norm() > 0.0);
/// ```
pub trait EnergyDensity: Send + Sync {
    /// The energy density ψ(F) (per unit rest volume or area).
    fn psi<T: Real, const D: usize>(&self, f: &SMatrix<T, D, D>) -> T;

    /// First Piola–Kirchhoff stress P = ∂ψ/∂F. AD unless overridden.
    fn first_piola<const D: usize>(&self, f: &SMatrix<f64, D, D>) -> SMatrix<f64, D, D>
    where
        Self: Sized,
    {
        ad::first_piola(self, f)
    }

    /// Tangent ∂P/∂F = ∂²ψ/∂F² as a `D² × D²` matrix in column-major `vec`
    /// order (`DD` must be `D * D`). AD unless overridden.
    fn tangent<const D: usize, const DD: usize>(
        &self,
        f: &SMatrix<f64, D, D>,
    ) -> SMatrix<f64, DD, DD>
    where
        Self: Sized,
    {
        ad::tangent(self, f)
    }

    /// ψ, P and ∂P/∂F together: what elements call to build a Hessian. The
    /// default is one second-order AD pass ([`ad::psi_stress_tangent`]),
    /// whatever the methods above do, so that a material written as ψ alone
    /// pays for one pass, not three.
    ///
    /// A material with a hand-coded [`tangent`](Self::tangent) overrides
    /// this method too (with its closed forms, or simply
    /// `(self.psi(f), self.first_piola(f), self.tangent(f))`); otherwise
    /// its Hessians keep coming from AD — still correct, only slower.
    fn psi_stress_tangent<const D: usize, const DD: usize>(
        &self,
        f: &SMatrix<f64, D, D>,
    ) -> (f64, SMatrix<f64, D, D>, SMatrix<f64, DD, DD>)
    where
        Self: Sized,
    {
        ad::psi_stress_tangent(self, f)
    }

    /// The tangent ∂P/∂F made positive semi-definite as `projection` says
    /// (then every element Hessian V Bᵀ A B built from it is PSD too). The
    /// default projects the `D² × D²` [`tangent`](Self::tangent) numerically
    /// ([`project_symmetric`]); the built-in isotropic materials override it
    /// with their analytic eigensystems
    /// ([`crate::projection::project_isotropic_tangent`]).
    fn projected_tangent<const D: usize, const DD: usize>(
        &self,
        f: &SMatrix<f64, D, D>,
        projection: Projection,
    ) -> SMatrix<f64, DD, DD>
    where
        Self: Sized,
    {
        project_symmetric(&self.tangent::<D, DD>(f), projection)
    }
}
