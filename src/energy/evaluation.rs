//! What one element evaluation must produce ([`Need`]) and what it returns
//! ([`Evaluation`]): the vocabulary of the one fused call
//! [`EnergyDensity::evaluate`](crate::EnergyDensity::evaluate) /
//! [`Stencil::evaluate`](crate::Stencil::evaluate) that the assembly makes.
//!
//! The shape follows TinyAD's `eval`, `eval_with_gradient` and
//! `eval_with_hessian_proj`: one call per element, told how far to go, that
//! returns the value and every derivative it was asked for together, so that
//! an AD default needs one pass and a hand-coded kernel shares its
//! intermediate results (J, F⁻¹, ln J, …) between the energy, the gradient
//! and the (projected) Hessian.

use crate::projection::{Projection, project_symmetric_in_place};
use nalgebra::{SMatrix, SVector};

/// What an evaluation must produce. Each level includes the ones before it:
/// `Gradient` means value and gradient, `Hessian(p)` value, gradient and
/// Hessian, the Hessian made positive semi-definite as `p` says
/// (`Hessian(Projection::None)` is the exact Hessian).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Need {
    /// The value only.
    Energy,
    /// The value and the gradient.
    Gradient,
    /// The value, the gradient and the Hessian, projected as given.
    Hessian(Projection),
}

impl Need {
    /// `true` unless only the value is needed.
    #[inline]
    pub fn gradient(self) -> bool {
        !matches!(self, Need::Energy)
    }

    /// The projection of the Hessian, if a Hessian is needed.
    #[inline]
    pub fn hessian(self) -> Option<Projection> {
        match self {
            Need::Hessian(p) => Some(p),
            _ => None,
        }
    }
}

/// The result of one evaluation: the value and, as far as the [`Need`]
/// asked, the gradient and the (projected) Hessian. Parts that were not
/// asked for are zero.
///
/// For a density ([`DensityEvaluation`]) the value is ψ, the gradient the
/// first Piola–Kirchhoff stress P = ∂ψ/∂F (D × D) and the Hessian the
/// tangent ∂P/∂F (D² × D², column-major `vec`: `[(i + D j, k + D l)] =
/// ∂²ψ/∂F_ij∂F_kl`). For a stencil ([`StencilEvaluation`]) they are E,
/// ∂E/∂x and ∂²E/∂x² over the K = 3N coordinates.
///
/// Where the energy is +∞ (an inadmissible state) the derivatives are zero.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Evaluation<G, H> {
    /// The energy (density).
    pub value: f64,
    /// The gradient (P for a density), zero unless [`Need::gradient`].
    pub gradient: G,
    /// The Hessian (∂P/∂F for a density), projected as the [`Need`] said;
    /// zero unless [`Need::hessian`] is `Some`.
    pub hessian: H,
}

/// ψ, P and ∂P/∂F of a density in dimension `D` (`DD = D²`).
pub type DensityEvaluation<const D: usize, const DD: usize> =
    Evaluation<SMatrix<f64, D, D>, SMatrix<f64, DD, DD>>;

/// E, ∂E/∂x and ∂²E/∂x² of a stencil with `K` coordinates.
pub type StencilEvaluation<const K: usize> = Evaluation<SVector<f64, K>, SMatrix<f64, K, K>>;

/// E with ONE vertex's blocks ∂E/∂x_a (3) and ∂²E/∂x_a² (3 × 3), the
/// diagonal block of the (projected) Hessian: what a per-vertex solver
/// needs ([`Stencil::evaluate_vertex`](crate::Stencil::evaluate_vertex)).
pub type VertexEvaluation = Evaluation<SVector<f64, 3>, SMatrix<f64, 3, 3>>;

impl<G: Zeroed, H: Zeroed> Evaluation<G, H> {
    /// The value `value` with zero derivatives (what a +∞ state, or a
    /// value-only request, returns).
    #[inline]
    pub fn value_only(value: f64) -> Self {
        Self {
            value,
            gradient: G::zeroed(),
            hessian: H::zeroed(),
        }
    }

    /// The value and gradient, with a zero Hessian.
    #[inline]
    pub fn with_gradient(value: f64, gradient: G) -> Self {
        Self {
            value,
            gradient,
            hessian: H::zeroed(),
        }
    }
}

impl<const K: usize> StencilEvaluation<K> {
    /// What `need` asks for, from a stencil's closed forms: `energy()` for
    /// [`Need::Energy`], `energy()` and `gradient()` for [`Need::Gradient`],
    /// and for [`Need::Hessian`] `energy_gradient_hessian()` (E, ∂E/∂x and
    /// the exact ∂²E/∂x²) with the Hessian projected numerically
    /// ([`project_symmetric`](crate::projection::project_symmetric)). A
    /// hand-coded stencil's `evaluate` is this one call.
    #[inline]
    pub fn from_exact_hessian(
        need: Need,
        energy: impl FnOnce() -> f64,
        gradient: impl FnOnce() -> SVector<f64, K>,
        energy_gradient_hessian: impl FnOnce() -> (f64, SVector<f64, K>, SMatrix<f64, K, K>),
    ) -> Self {
        match need {
            Need::Energy => Self::value_only(energy()),
            Need::Gradient => Self::with_gradient(energy(), gradient()),
            Need::Hessian(projection) => {
                let (value, gradient, mut hessian) = energy_gradient_hessian();
                project_symmetric_in_place(&mut hessian, projection);
                Self {
                    value,
                    gradient,
                    hessian,
                }
            }
        }
    }
}

/// Matrices that have a zero (the parts of an [`Evaluation`]).
pub trait Zeroed {
    /// The zero value.
    fn zeroed() -> Self;
}

impl<const R: usize, const C: usize> Zeroed for SMatrix<f64, R, C> {
    #[inline]
    fn zeroed() -> Self {
        Self::zeros()
    }
}

/// Panics unless `a` and `b` have the same bits in every number (the
/// AVX2-vs-baseline tests of the material families).
#[cfg(test)]
pub(crate) fn assert_same_bits<const D: usize, const DD: usize>(
    a: &DensityEvaluation<D, DD>,
    b: &DensityEvaluation<D, DD>,
) {
    let bits = |e: &DensityEvaluation<D, DD>| -> Vec<u64> {
        std::iter::once(e.value)
            .chain(e.gradient.iter().copied())
            .chain(e.hessian.iter().copied())
            .map(f64::to_bits)
            .collect()
    };
    assert_eq!(bits(a), bits(b), "{a:?}\nvs\n{b:?}");
}
