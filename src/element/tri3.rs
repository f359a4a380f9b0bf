//! The linear plane-strain triangle carrying any [`EnergyDensity`].

use crate::density::EnergyDensity;
use crate::error::Result;
use crate::evaluation::{Need, StencilEvaluation};
use crate::projection::Projection;
use crate::scalar::Real;
use crate::simplex::Simplex;
use nalgebra::{Matrix2, SMatrix, SVector, Vector2};

/// A linear (3-node) triangle in the plane with material `M` evaluated on
/// the 2×2 deformation gradient (plane strain, unit thickness):
/// W(x) = A ψ(F), F = Ds Dm⁻¹, Ds = [x₁ − x₀, x₂ − x₀], A the rest area.
/// Coordinates are ordered x0.x, x0.y, x1.x, …; forces are −gradient.
///
/// Not simulated yet: [`System`](crate::System) is 3D only, so `Tri3` serves
/// derivative checks ([`crate::check`]) and 2D experiments with its own
/// energy, gradient and Hessian. It is therefore not in the
/// [prelude](crate::prelude); import it as `ergon::Tri3`.
#[derive(Debug, Clone, PartialEq)]
pub struct Tri3<M> {
    simplex: Simplex<2, 3>,
    material: M,
}

impl<M: EnergyDensity> Tri3<M> {
    /// Builds the element from its 3 rest positions; errors as for
    /// [`crate::Tet4::new`] (relative tolerance 10⁻¹² L²).
    pub fn new(rest: &[Vector2<f64>; 3], material: M) -> Result<Self> {
        Ok(Self {
            simplex: Simplex::new(rest)?,
            material,
        })
    }

    /// The material.
    pub fn material(&self) -> &M {
        &self.material
    }

    /// Rest area A > 0.
    pub fn rest_area(&self) -> f64 {
        self.simplex.measure
    }

    /// F = Ds Dm⁻¹ at positions `x` (any scalar type).
    pub fn deformation_gradient<T: Real>(&self, x: &[Vector2<T>; 3]) -> Matrix2<T> {
        self.simplex.deformation_gradient(x)
    }

    /// W = A ψ(F).
    pub fn energy<T: Real>(&self, x: &[Vector2<T>; 3]) -> T {
        self.material.psi(&self.deformation_gradient(x)) * self.simplex.measure
    }

    /// W, ∂W/∂x and the (projected) ∂²W/∂x² as `need` says, from one
    /// call to the material's [`EnergyDensity::evaluate`] (as for
    /// [`crate::Tet4`]).
    pub fn evaluate(&self, x: &[Vector2<f64>; 3], need: Need) -> StencilEvaluation<6> {
        self.simplex
            .evaluate::<M, 4, 6>(&self.material, &self.deformation_gradient(x), need)
    }

    /// ∂W/∂x (6 entries).
    pub fn gradient(&self, x: &[Vector2<f64>; 3]) -> SVector<f64, 6> {
        self.evaluate(x, Need::Gradient).gradient
    }

    /// ∂²W/∂x² (6 × 6).
    pub fn hessian(&self, x: &[Vector2<f64>; 3]) -> SMatrix<f64, 6, 6> {
        self.evaluate(x, Need::Hessian(Projection::None)).hessian
    }
}
