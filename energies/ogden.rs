//! Compressible Ogden rubber, written in principal stretches.

use crate::prelude::*;

/// Compressible Ogden model with n terms of real exponent:
///
/// ψ = Σₚ μₚ/αₚ (|σ₁|^αₚ + |σ₂|^αₚ + |σ₃|^αₚ − 3) − μ̃ (J − 1) + κ/2 (J − 1)²,
/// μ̃ = Σₚ μₚ, J = σ₁σ₂σ₃,
///
/// in the signed principal stretches σᵢ (a [`StretchDensity`]; |σ|^α is
/// computed as exp(α ln|σ|), see `abs_pow`). The term −μ̃ (J − 1) cancels
/// the stress of the stretch terms at rest, so P(I) = 0 and ψ(I) = 0; the
/// volumetric part is a polynomial in J, so ψ stays finite for inverted
/// elements (J < 0), where κ/2 (J − 1)² pushes them back (this is not a
/// barrier: an element can be driven through J = 0 by a large enough
/// force). At rest the model linearizes to μ = ½ Σₚ μₚαₚ and λ = κ − μ̃.
/// Each term needs μₚαₚ > 0.
/// A negative αₚ makes ψ = +∞ at σᵢ = 0. In 2D it is the plane-strain
/// restriction (σ₃ = 1).
///
/// Reference: Ogden, "Large deformation isotropic elasticity — on the
/// correlation of theory and experiment for incompressible rubberlike
/// solids", Proc. R. Soc. A 326 (1972); Xu, Sin, Zhu, Barbič, "Nonlinear
/// Material Design Using Principal Stretches", TOG 34(4), 2015.
#[derive(Debug, Clone, PartialEq)]
pub struct Ogden {
    /// (μₚ, αₚ) per term.
    terms: Vec<(f64, f64)>,
    kappa: f64,
    mu_sum: f64,
}

impl Ogden {
    /// The model with terms (μₚ, αₚ) and volumetric coefficient κ.
    ///
    /// Errors ([`Error::InvalidParameter`]): no term, a non-finite μₚ or
    /// αₚ, αₚ = 0 or μₚαₚ ≤ 0, a non-finite κ, or a non-positive bulk
    /// modulus at rest, λ + 2μ/3 = κ − μ̃ + ⅓ Σ μₚαₚ ≤ 0.
    pub fn new(terms: &[(f64, f64)], kappa: f64) -> Result<Self> {
        if terms.is_empty() {
            return Err(Error::InvalidParameter {
                name: "terms",
                value: 0.0,
                reason: "an Ogden model needs at least one (mu, alpha) term",
            });
        }
        for &(mu, alpha) in terms {
            if !mu.is_finite() {
                return Err(Error::InvalidParameter {
                    name: "mu",
                    value: mu,
                    reason: "must be finite",
                });
            }
            if !alpha.is_finite() || alpha == 0.0 {
                return Err(Error::InvalidParameter {
                    name: "alpha",
                    value: alpha,
                    reason: "must be finite and nonzero",
                });
            }
            if mu * alpha <= 0.0 {
                return Err(Error::InvalidParameter {
                    name: "mu",
                    value: mu,
                    reason: "each term needs mu * alpha > 0",
                });
            }
        }
        let mu_sum: f64 = terms.iter().map(|t| t.0).sum();
        let shear: f64 = 0.5 * terms.iter().map(|t| t.0 * t.1).sum::<f64>();
        if !kappa.is_finite() || kappa - mu_sum + 2.0 * shear / 3.0 <= 0.0 {
            return Err(Error::InvalidParameter {
                name: "kappa",
                value: kappa,
                reason: "must be finite with a positive bulk modulus kappa - sum(mu) + sum(mu alpha)/3",
            });
        }
        Ok(Self {
            terms: terms.to_vec(),
            kappa,
            mu_sum,
        })
    }

    /// One term of exponent `alpha` whose linearization at rest has Lamé
    /// parameters `lame`: μ₁ = 2μ/α, κ = λ + μ₁.
    pub fn from_lame(lame: Lame, alpha: f64) -> Result<Self> {
        let mu1 = 2.0 * lame.mu / alpha;
        Self::new(&[(mu1, alpha)], lame.lambda + mu1)
    }
}

impl StretchDensity for Ogden {
    #[inline]
    fn psi_stretches<T: Real, const D: usize>(&self, s: &SVector<T, D>) -> T {
        let j = s.iter().fold(T::one(), |p, &x| p * x);
        // κ/2 (J − 1)² − μ̃ (J − 1) as one product, so that an overflowing J
        // gives +∞ instead of ∞ − ∞.
        let mut psi = (j - 1.0) * ((j - 1.0) * (0.5 * self.kappa) - self.mu_sum);
        for &(mu, alpha) in &self.terms {
            // Plane strain in 2D: the third stretch is 1 and adds 1.
            let sum = s
                .iter()
                .fold(T::from(3.0 - D as f64), |acc, &x| acc + abs_pow(x, alpha));
            psi += (sum - 3.0) * (mu / alpha);
        }
        psi
    }
}

/// |x|^α as exp(α ln|x|). The power form (x²)^(α/2) loses its derivatives
/// to NaN near and at 0 through num-dual's `powf` (x^{n−3}·x³: ∞·0), which
/// the stretch derivatives go through; ln and exp keep every derivative
/// finite down to |x| = 10⁻¹⁵⁰. Below that (a stretch no simulation means)
/// the term is its limit at 0: 0 for α > 0, +∞ for α < 0.
#[inline]
fn abs_pow<T: Real>(x: T, alpha: f64) -> T {
    if x.re().abs() < 1e-150 {
        return T::from(if alpha > 0.0 { 0.0 } else { f64::INFINITY });
    }
    (x.abs().ln() * alpha).exp()
}

impl EnergyDensity for Ogden {
    stretch_kernels!();
}
