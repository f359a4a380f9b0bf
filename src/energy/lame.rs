//! Material parameters.

use crate::error::{Error, Result};

/// Lamé parameters of an isotropic material: shear modulus `mu` (μ) and
/// first parameter `lambda` (λ), both in pascal.
///
/// Every value comes from a validating constructor,
/// [`from_young_poisson`](Self::from_young_poisson) or [`new`](Self::new)
/// (the struct is `#[non_exhaustive]`: outside ergon it cannot be built as a
/// literal, so a material never sees unchecked parameters). Read the fields
/// directly, or destructure with `let Lame { mu, lambda, .. } = lame;`.
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub struct Lame {
    /// Shear modulus μ.
    pub mu: f64,
    /// First Lamé parameter λ.
    pub lambda: f64,
}

impl Lame {
    /// Lamé parameters from Young's modulus Y and Poisson's ratio ν:
    ///
    /// λ = νY / ((1 + ν)(1 − 2ν)),  μ = Y / (2(1 + ν)).
    ///
    /// Rejects Y ≤ 0, ν ≤ −1, ν ≥ 0.5 (incompressible: λ = ∞) and non-finite
    /// values with [`Error::InvalidParameter`], and so are valid inputs whose
    /// λ or μ overflows or underflows (λ = ∞, μ = 0): the computed values pass
    /// the checks of [`new`](Self::new), named `"young"`.
    ///
    /// ```
    /// let l = ergon::Lame::from_young_poisson(1e5, 0.25).unwrap();
    /// assert!((l.mu - 4e4).abs() < 1e-9 && (l.lambda - 4e4).abs() < 1e-9);
    /// assert!(ergon::Lame::from_young_poisson(1e5, 0.5).is_err());
    /// ```
    pub fn from_young_poisson(young: f64, poisson: f64) -> Result<Self> {
        if !young.is_finite() {
            return Err(Error::InvalidParameter {
                name: "young",
                value: young,
                reason: "must be finite",
            });
        }
        if young <= 0.0 {
            return Err(Error::InvalidParameter {
                name: "young",
                value: young,
                reason: "Young's modulus must be > 0",
            });
        }
        if !poisson.is_finite() || poisson <= -1.0 || poisson >= 0.5 {
            return Err(Error::InvalidParameter {
                name: "poisson",
                value: poisson,
                reason: "Poisson's ratio must lie in (-1, 0.5)",
            });
        }
        let mu = young / (2.0 * (1.0 + poisson));
        let lambda = poisson * young / ((1.0 + poisson) * (1.0 - 2.0 * poisson));
        // The inputs can be valid while the results are not: (1e308, 0.49)
        // overflows λ, (5e-324, 0.3) underflows μ and λ to 0.
        Self::new(mu, lambda).map_err(|_| Error::InvalidParameter {
            name: "young",
            value: young,
            reason: "the Lame parameters it gives with this poisson overflow or underflow \
                     (mu must be finite and > 0, lambda finite)",
        })
    }

    /// Lamé parameters given directly. Rejects non-finite values, μ ≤ 0 and
    /// a negative bulk modulus (λ + 2μ/3 < 0).
    pub fn new(mu: f64, lambda: f64) -> Result<Self> {
        if !mu.is_finite() || mu <= 0.0 {
            return Err(Error::InvalidParameter {
                name: "mu",
                value: mu,
                reason: "shear modulus must be finite and > 0",
            });
        }
        if !lambda.is_finite() || lambda + 2.0 * mu / 3.0 < 0.0 {
            return Err(Error::InvalidParameter {
                name: "lambda",
                value: lambda,
                reason: "must be finite with bulk modulus lambda + 2 mu / 3 >= 0",
            });
        }
        Ok(Self { mu, lambda })
    }

    /// Young's modulus Y = μ(3λ + 2μ)/(λ + μ).
    pub fn young(&self) -> f64 {
        self.mu * (3.0 * self.lambda + 2.0 * self.mu) / (self.lambda + self.mu)
    }

    /// Poisson's ratio ν = λ / (2(λ + μ)).
    pub fn poisson(&self) -> f64 {
        self.lambda / (2.0 * (self.lambda + self.mu))
    }
}
