//! Squared edge–edge distance, with its closest-feature classification.

use crate::prelude::*;

/// The squared distance s = d² between the segments x₀–x₁ and x₂–x₃, a
/// 4-vertex stencil (E = s).
///
/// The closest features are classified first ([`edge_edge_type`]): both
/// closest points are interior (edge–edge,
/// s = ((x₀ − x₂)·n)²/‖n‖², n = (x₁ − x₀) × (x₃ − x₂)), or one of them is an
/// endpoint (point–edge or point–point). Parallel and nearly parallel edges
/// (‖n‖² ≤ 10⁻¹⁰ ‖x₁ − x₀‖²‖x₃ − x₂‖²) are measured by their point–segment
/// distances, which are exact there; the edge–edge barrier fades out in
/// that regime through IPC's mollifier ([`EdgeEdgeBarrier`](crate::energies::EdgeEdgeBarrier)).
/// [`energy`](Stencil::energy) is the closed form, generic over the scalar;
/// gradient and Hessian are the hand-coded [`squared_distance_kernel`].
///
/// ```
/// use ergon::prelude::*;
/// use ergon::energies::EdgeEdgeDistance;
///
/// // Crossing edges 0.5 apart along z.
/// let x: [Vector3<f64>; 4] = [
///     Vector3::new(-1.0, 0.0, 0.0), Vector3::new(1.0, 0.0, 0.0),
///     Vector3::new(0.0, -1.0, 0.5), Vector3::new(0.0, 1.0, 0.5),
/// ];
/// assert!((EdgeEdgeDistance.energy(&x) - 0.25).abs() < 1e-15);
/// ```
///
/// Reference: Li et al., "Incremental Potential Contact" (TOG 39(4), 2020),
/// §4 and supplementary.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct EdgeEdgeDistance;

impl Stencil<4, 12> for EdgeEdgeDistance {
    fn energy<T: Real>(&self, x: &[Vector3<T>; 4]) -> T {
        let re = x.map(|v| v.map(|c| c.re()));
        squared_distance(edge_edge_type(&re), x)
    }

    /// One call for what the assembly needs, from the hand-coded
    /// [`squared_distance_kernel`] (its Hessian then goes through the PSD
    /// test of [`project_symmetric`]).
    fn evaluate(&self, x: &[Vector3<f64>; 4], need: Need) -> StencilEvaluation<12> {
        if need == Need::Energy {
            return Evaluation::value_only(self.energy(x));
        }
        let ty = edge_edge_type(x);
        let Some(projection) = need.hessian() else {
            let (value, gradient) = squared_distance_gradient(ty, x);
            return Evaluation::with_gradient(value, gradient);
        };
        let k = squared_distance_kernel(ty, x);
        Evaluation {
            value: k.value,
            gradient: k.gradient,
            hessian: project_symmetric(&k.hessian, projection),
        }
    }
}
