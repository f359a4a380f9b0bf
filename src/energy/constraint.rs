//! Constraints C(x): what position-based dynamics projects.
//!
//! A stencil energy of the form E = ½ k C(x)² is, for XPBD, the constraint
//! C(x) = 0 with compliance α = 1/k (Macklin, Müller, Chentanez 2016). The
//! built-in Distance, Area, DihedralBending, Spring and VolumePreservation
//! stencils implement [`Constraint`] with exactly that mapping, so the same
//! stencil values can be added to a [`System`](crate::System) as energies
//! (for Newton and the explicit integrators) and to [`Xpbd`](crate::xpbd::Xpbd)
//! as constraints. [`EnergyConstraint`] turns ANY non-negative stencil
//! energy (a Neo-Hookean tet, a user energy) into the constraint
//! C = √(2E) with α = 1, which reproduces E = ½ C²/α.

use crate::scalar::Real;
use crate::stencil::{AssertCoords, Stencil, StencilExt, flatten, unflatten};
use nalgebra::{SVector, Vector3};

/// Whether a constraint is an equality C(x) = 0 or a one-sided contact
/// C(x) ≥ 0 (projected only while violated, with λ ≥ 0).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ConstraintKind {
    /// C(x) = 0.
    Equality,
    /// C(x) ≥ 0.
    Inequality,
}

/// A scalar constraint C(x) over `N` vertices (`K = 3N` coordinates) with
/// compliance α (inverse stiffness; 0 for a hard constraint).
///
/// Implement [`constraint`](Self::constraint) generically; its gradient
/// ∇C comes from forward AD unless
/// [`constraint_gradient`](Self::constraint_gradient) is overridden.
pub trait Constraint<const N: usize, const K: usize>: Send + Sync {
    /// C(x).
    fn constraint<T: Real>(&self, x: &[Vector3<T>; N]) -> T;

    /// Compliance α = 1/k ≥ 0 of the associated energy E = ½ C²/α.
    fn compliance(&self) -> f64;

    /// Equality (default) or one-sided contact.
    fn kind(&self) -> ConstraintKind {
        ConstraintKind::Equality
    }

    /// C(x) and ∇C(x) (`K` entries, vertex-major). AD unless overridden.
    fn constraint_gradient(&self, x: &[Vector3<f64>; N]) -> (f64, SVector<f64, K>)
    where
        Self: Sized,
    {
        let () = AssertCoords::<N, K>::OK;
        num_dual::gradient(|q| self.constraint(&unflatten(&q)), &flatten(x))
    }
}

/// Any non-negative stencil energy E as the constraint C = √(2E) with
/// compliance 1, so that ½ C²/α = E: XPBD for FEM tets or user energies.
///
/// ∇C = ∇E / C is taken from the stencil's (possibly hand-coded) gradient;
/// at C = 0 (rest) the constraint is satisfied and is skipped, and a state
/// with E = +∞ or NaN is skipped too (XPBD cannot project it).
#[derive(Debug, Clone, PartialEq)]
pub struct EnergyConstraint<S>(pub S);

impl<S: Stencil<N, K>, const N: usize, const K: usize> Constraint<N, K> for EnergyConstraint<S> {
    fn constraint<T: Real>(&self, x: &[Vector3<T>; N]) -> T {
        (self.0.energy(x) * 2.0).sqrt()
    }

    fn compliance(&self) -> f64 {
        1.0
    }

    fn constraint_gradient(&self, x: &[Vector3<f64>; N]) -> (f64, SVector<f64, K>) {
        let e = self.0.energy(x);
        if !(e.is_finite() && e > 1e-300) {
            return (0.0, SVector::zeros());
        }
        let c = (2.0 * e).sqrt();
        (c, self.0.gradient(x) / c)
    }
}
