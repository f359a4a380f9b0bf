//! Symmetric Dirichlet, written in principal stretches.

use crate::prelude::*;

/// Symmetric Dirichlet energy, scaled to shear modulus μ:
///
/// ψ = μ/4 (‖F‖²_F + ‖F⁻¹‖²_F − 2D) = μ/4 Σᵢ (σᵢ² + σᵢ⁻² − 2),
///
/// in the signed principal stretches (a [`StretchDensity`]). It is zero
/// exactly on rotations and reflections, grows without bound as any σᵢ → 0
/// (a barrier against flattening: ψ = +∞ at σᵢ = 0), and is finite for
/// inverted elements (σ₃ < 0), which it cannot tell from their mirror
/// images. At rest it linearizes to shear modulus μ and λ = 0 (no volume
/// stiffness of its own). In 2D the third stretch is 1 and contributes 0.
///
/// Reference: Schüller, Kavan, Panozzo, Sorkine-Hornung, "Locally Injective
/// Mappings", SGP 2013; Smith & Schaefer, "Bijective Parameterization with
/// Free Boundaries", TOG 34(4), 2015; Smith, De Goes, Kim, "Analytic
/// Eigensystems for Isotropic Distortion Energies", TOG 2019, §6.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SymmetricDirichlet {
    mu: f64,
}

impl SymmetricDirichlet {
    /// The model with shear modulus `mu` at rest (finite, > 0; else
    /// [`Error::InvalidParameter`]).
    pub fn new(mu: f64) -> Result<Self> {
        Ok(Self {
            mu: positive_parameter("mu", mu)?,
        })
    }
}

impl StretchDensity for SymmetricDirichlet {
    #[inline]
    fn psi_stretches<T: Real, const D: usize>(&self, s: &SVector<T, D>) -> T {
        if s.iter().any(|x| x.re() == 0.0) {
            return T::from(f64::INFINITY);
        }
        s.iter().fold(T::zero(), |acc, &x| {
            let x2 = x * x;
            acc + x2 + x2.recip() - 2.0
        }) * (0.25 * self.mu)
    }
}

impl EnergyDensity for SymmetricDirichlet {
    stretch_kernels!();
}
