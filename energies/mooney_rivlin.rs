//! Compressible Mooney–Rivlin, written in invariants.

use crate::prelude::*;

/// Compressible Mooney–Rivlin (rubber-like solids):
///
/// ψ = C₁₀ (Ī₁ − 3) + C₀₁ (Ī₂ − 3) + κ/2 (J − 1)²,
/// Ī₁ = J^(−2/3) I₁,  Ī₂ = J^(−4/3) I₂,
///
/// with the 3D invariants of C = FᵀF. In 2D it is the plane-strain
/// restriction (F₃₃ = 1): I₁ = I₁²ᴰ + 1 and I₂ = I₂²ᴰ + I₁²ᴰ. At rest it
/// linearizes to shear modulus μ = 2(C₁₀ + C₀₁) and bulk modulus κ.
/// C₀₁ = 0 is the compressible neo-Hookean of the deviatoric split.
/// Inverted or flat states (J ≤ 0) are inadmissible: ψ = +∞.
///
/// Written as an [`IsotropicDensity`]: no hand-coded derivative; P, the
/// tangent and its analytic projection come from AD over (I₁, I₂, J) and
/// the closed-form chain rule (close to hand-coded speed).
///
/// Reference: Mooney, "A theory of large elastic deformation", J. Appl.
/// Phys. 11 (1940); Rivlin (1948); Bonet & Wood, *Nonlinear Continuum
/// Mechanics for Finite Element Analysis* (2008), §6.5.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MooneyRivlin {
    c10: f64,
    c01: f64,
    kappa: f64,
}

impl MooneyRivlin {
    /// The model with coefficients C₁₀, C₀₁ and bulk modulus κ (pascal).
    /// Rejects non-finite values, C₁₀ + C₀₁ ≤ 0 (no shear stiffness) and
    /// κ ≤ 0 with [`Error::InvalidParameter`].
    pub fn new(c10: f64, c01: f64, kappa: f64) -> Result<Self> {
        for (name, value) in [("c10", c10), ("c01", c01)] {
            if !value.is_finite() {
                return Err(Error::InvalidParameter {
                    name,
                    value,
                    reason: "must be finite",
                });
            }
        }
        if c10 + c01 <= 0.0 {
            return Err(Error::InvalidParameter {
                name: "c10",
                value: c10,
                reason: "the shear modulus 2 (c10 + c01) must be > 0",
            });
        }
        positive_parameter("kappa", kappa)?;
        Ok(Self { c10, c01, kappa })
    }

    /// The model whose linearization at rest has Lamé parameters `lame`,
    /// with a fraction `c01_share` ∈ [0, 1] of the shear modulus carried by
    /// C₀₁: C₁₀ + C₀₁ = μ/2, κ = λ + 2μ/3.
    pub fn from_lame(lame: Lame, c01_share: f64) -> Result<Self> {
        if !(0.0..=1.0).contains(&c01_share) {
            return Err(Error::InvalidParameter {
                name: "c01_share",
                value: c01_share,
                reason: "must lie in [0, 1]",
            });
        }
        let half_mu = 0.5 * lame.mu;
        Self::new(
            half_mu * (1.0 - c01_share),
            half_mu * c01_share,
            lame.lambda + 2.0 * lame.mu / 3.0,
        )
    }
}

impl IsotropicDensity for MooneyRivlin {
    fn psi_invariants<T: Real>(&self, inv: &Invariants<T>) -> T {
        let j = inv.j;
        if j <= 0.0 {
            return T::from(f64::INFINITY);
        }
        // The 3D invariants (plane strain in 2D: a third stretch of 1).
        let (i1, i2) = if inv.dim == 3 {
            (inv.i1, inv.i2)
        } else {
            (inv.i1 + 1.0, inv.i2 + inv.i1)
        };
        // J^{−2/3} as (J^{−1/3})²: num-dual's `powf` builds its value from
        // J^{n−3} (here J^{−11/3}), which underflows at J ≈ 10⁸⁴ while
        // J^{−2/3} is still an ordinary number.
        let j13 = j.cbrt().recip();
        let j23 = j13 * j13;
        (i1 * j23 - 3.0) * self.c10
            + (i2 * j23 * j23 - 3.0) * self.c01
            + (j - 1.0) * (j - 1.0) * (0.5 * self.kappa)
    }
}
