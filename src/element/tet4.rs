//! The linear tetrahedron carrying any [`EnergyDensity`].

use crate::density::EnergyDensity;
use crate::error::Result;
use crate::evaluation::{Need, StencilEvaluation, VertexEvaluation};
use crate::projection::Projection;
use crate::scalar::Real;
use crate::simplex::Simplex;
use crate::stencil::Stencil;
use nalgebra::{Matrix3, Vector3};

/// A linear (4-node) tetrahedron with material `M`: W(x) = V ψ(F(x)),
/// F = Ds Dm⁻¹, Ds = [x₁ − x₀, x₂ − x₀, x₃ − x₀], V the rest volume.
///
/// As a [`Stencil<4, 12>`] its gradient is V Bᵀ vec(P) and its Hessian
/// V Bᵀ (∂P/∂F) B with the constant map B = ∂vec(F)/∂x, so AD (if the
/// material uses it) runs over the 9 entries of F, never over 12 coordinates.
///
/// ```
/// use ergon::prelude::*;
/// use ergon::{energies::NeoHookean, Tet4};
///
/// let rest = [Vector3::zeros(), Vector3::x(), Vector3::y(), Vector3::z()];
/// let tet = Tet4::new(&rest, NeoHookean::new(Lame::from_young_poisson(1e5, 0.3)?))?;
/// let mut x = rest;
/// x[3].z = 1.1;                                    // stretch along z
/// let forces = -tet.gradient(&x);
/// assert!(forces[11] < 0.0);                       // pulls x₃ back down
/// assert!(forces.iter().step_by(3).sum::<f64>().abs() < 1e-9); // Σ f = 0
/// # Ok::<(), ergon::Error>(())
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct Tet4<M> {
    simplex: Simplex<3, 4>,
    material: M,
}

impl<M: EnergyDensity> Tet4<M> {
    /// Builds the element from its 4 rest positions.
    ///
    /// Errors: [`crate::Error::NonFinite`] for NaN/∞ coordinates,
    /// [`crate::Error::Degenerate`] when |det Dm| ≤ 10⁻¹² L³ (L the longest
    /// rest edge). A negatively oriented vertex order is accepted: F does not
    /// depend on orientation and the volume is |det Dm| / 6.
    pub fn new(rest: &[Vector3<f64>; 4], material: M) -> Result<Self> {
        Ok(Self {
            simplex: Simplex::new(rest)?,
            material,
        })
    }

    /// The material.
    pub fn material(&self) -> &M {
        &self.material
    }

    /// Rest volume V > 0.
    pub fn rest_volume(&self) -> f64 {
        self.simplex.measure
    }

    /// Dm⁻¹, the inverse rest edge matrix.
    pub fn rest_edges_inverse(&self) -> &Matrix3<f64> {
        &self.simplex.dm_inv
    }

    /// F = Ds Dm⁻¹ at positions `x` (any scalar type).
    pub fn deformation_gradient<T: Real>(&self, x: &[Vector3<T>; 4]) -> Matrix3<T> {
        self.simplex.deformation_gradient(x)
    }
}

impl<M: EnergyDensity> Stencil<4, 12> for Tet4<M> {
    fn energy<T: Real>(&self, x: &[Vector3<T>; 4]) -> T {
        self.material.psi(&self.deformation_gradient(x)) * self.simplex.measure
    }

    /// One call to the material's [`EnergyDensity::evaluate`] at F, mapped
    /// to the 12 coordinates: W = V ψ, ∂W/∂x = V Bᵀ vec(P) and
    /// ∂²W/∂x² = V Bᵀ Ã B with Ã the material's (projected) tangent — PSD
    /// when Ã is, so the projection costs a 9 × 9 test (analytic for the
    /// built-in materials) instead of a 12 × 12 eigenproblem.
    fn evaluate(&self, x: &[Vector3<f64>; 4], need: Need) -> StencilEvaluation<12> {
        self.simplex
            .evaluate::<M, 9, 12>(&self.material, &self.deformation_gradient(x), need)
    }

    /// Vertex `a`'s blocks from the same material call: V P g_a and
    /// V Σⱼₗ Ã[(·,j),(·,l)] g_aj g_al, without the other 15 blocks.
    fn evaluate_vertex(
        &self,
        x: &[Vector3<f64>; 4],
        a: usize,
        projection: Projection,
    ) -> VertexEvaluation {
        self.simplex.evaluate_vertex::<M, 9>(
            &self.material,
            &self.deformation_gradient(x),
            a,
            projection,
        )
    }
}
