//! Squared point–triangle distance, with its closest-feature classification.

use crate::prelude::*;

/// The squared distance s = d² between a point x₀ and the triangle
/// (x₁, x₂, x₃), a 4-vertex stencil (E = s).
///
/// The closest features are classified first ([`point_triangle_type`]):
/// the point projects inside the triangle (point–triangle,
/// s = ((x₀ − x₁)·n)²/‖n‖², n = (x₂ − x₁) × (x₃ − x₁)), or the closest point
/// is on an edge (point–edge, s = ‖(x₀ − a) × (b − a)‖²/‖b − a‖²) or a
/// vertex (point–point, s = ‖x₀ − xᵢ‖²). [`energy`](Stencil::energy) is
/// that closed form, generic over the scalar; the gradient and Hessian are
/// the hand-coded [`squared_distance_kernel`] (one formula for all types,
/// see the `closest_point` module). s is C¹ across region
/// boundaries, C^∞ inside them.
///
/// Degenerate input gives a defined value: a zero-area triangle is measured
/// through its edges, coincident points give s = 0 with a zero gradient.
///
/// ```
/// use ergon::prelude::*;
/// use ergon::energies::PointTriangleDistance;
///
/// let tri = [Vector3::zeros(), Vector3::x(), Vector3::y()];
/// let above: [Vector3<f64>; 4] = [Vector3::new(0.2, 0.2, 0.5), tri[0], tri[1], tri[2]];
/// assert!((PointTriangleDistance.energy(&above) - 0.25).abs() < 1e-15);
/// let beside: [Vector3<f64>; 4] = [Vector3::new(-1.0, -1.0, 0.0), tri[0], tri[1], tri[2]];
/// assert!((PointTriangleDistance.energy(&beside) - 2.0).abs() < 1e-15); // vertex region
/// ```
///
/// Reference: Li et al., "Incremental Potential Contact" (TOG 39(4), 2020),
/// §4 and supplementary.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct PointTriangleDistance;

impl Stencil<4, 12> for PointTriangleDistance {
    fn energy<T: Real>(&self, x: &[Vector3<T>; 4]) -> T {
        let re = x.map(|v| v.map(|c| c.re()));
        squared_distance(point_triangle_type(&re), x)
    }

    /// One call for what the assembly needs, from the hand-coded
    /// [`squared_distance_kernel`] (its Hessian then goes through the PSD
    /// test of [`project_symmetric`]).
    fn evaluate(&self, x: &[Vector3<f64>; 4], need: Need) -> StencilEvaluation<12> {
        if need == Need::Energy {
            return Evaluation::value_only(self.energy(x));
        }
        let ty = point_triangle_type(x);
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
