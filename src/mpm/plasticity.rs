//! Plasticity: the hook that splits the trial deformation gradient into its
//! elastic part (kept in the particle) and a plastic state.

use crate::error::{Error, Result, positive_parameter};
use nalgebra::{Matrix3, Vector3};

/// A plasticity model: after the elastic update F ← (I + Δt C) F, MPM calls
/// [`project`](Self::project) and keeps the elastic part it returns; the
/// rest is recorded in one scalar plastic state per particle.
///
/// The stress of a particle is `hardening(state) · P(Fₑ) Fₑᵀ` with P from
/// the material's [`EnergyDensity`](crate::EnergyDensity): hardening scales
/// ψ, which for ψ linear in the Lamé parameters (Neo-Hookean, corotated,
/// StVK, …) is the usual μ, λ ← h μ, h λ.
pub trait Plasticity: Send + Sync {
    /// The plastic state of a freshly seeded particle.
    fn initial_state(&self) -> f64 {
        1.0
    }

    /// The elastic part of the trial gradient `f_trial`; updates `state`.
    fn project(&self, f_trial: &Matrix3<f64>, state: &mut f64) -> Matrix3<f64>;

    /// The factor h(state) ≥ 0 on the elastic stress (1 without hardening).
    fn hardening(&self, _state: f64) -> f64 {
        1.0
    }
}

/// No plasticity: F stays elastic, the state is never touched.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Elastic;

impl Plasticity for Elastic {
    #[inline]
    fn project(&self, f_trial: &Matrix3<f64>, _state: &mut f64) -> Matrix3<f64> {
        *f_trial
    }
}

/// A liquid: all shear is plastic flow. The elastic part keeps only the
/// volume change, Fₑ = J^{1/3} I with J = det F_trial (the state is not
/// used).
///
/// Use it with a ψ of J (a weakly compressible fluid, ψ = k/2 (J − 1)²):
/// such a ψ has no shear stiffness, so with [`Elastic`] the particles' F
/// would accumulate shear without bound while J stays near 1, until det F
/// is lost to rounding and the step blows up (the 8k-particle scene of
/// `benches/mpm.rs` does so after ≈ 1,500 steps). Keeping J alone is also
/// what Taichi's `mpm3d` fluid does; for a ψ of J the stress is unchanged.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Liquid;

impl Plasticity for Liquid {
    #[inline]
    fn project(&self, f_trial: &Matrix3<f64>, _state: &mut f64) -> Matrix3<f64> {
        Matrix3::from_diagonal_element(f_trial.determinant().cbrt())
    }
}

/// The snow model of Stomakhin, Schroeder, Chai, Teran and Selle, "A
/// Material Point Method for Snow Simulation" (SIGGRAPH 2013): the singular
/// values of the trial Fₑ are clamped to [1 − θ_c, 1 + θ_s]; what is cut off
/// goes into the plastic volume ratio Jₚ (the state), and the stress hardens
/// as h = exp(ξ (1 − Jₚ)).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Snow {
    theta_c: f64,
    theta_s: f64,
    xi: f64,
}

impl Default for Snow {
    /// The paper's reference snow: θ_c = 2.5·10⁻², θ_s = 7.5·10⁻³, ξ = 10.
    fn default() -> Self {
        Self {
            theta_c: 2.5e-2,
            theta_s: 7.5e-3,
            xi: 10.0,
        }
    }
}

impl Snow {
    /// Critical compression θ_c ∈ (0, 1), critical stretch θ_s > 0 and
    /// hardening coefficient ξ ≥ 0.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] naming the first value out of range.
    pub fn new(theta_c: f64, theta_s: f64, xi: f64) -> Result<Self> {
        positive_parameter("theta_c", theta_c)?;
        if theta_c >= 1.0 {
            return Err(Error::InvalidParameter {
                name: "theta_c",
                value: theta_c,
                reason: "the critical compression must be < 1",
            });
        }
        positive_parameter("theta_s", theta_s)?;
        if !(xi.is_finite() && xi >= 0.0) {
            return Err(Error::InvalidParameter {
                name: "xi",
                value: xi,
                reason: "the hardening coefficient must be finite and >= 0",
            });
        }
        Ok(Self {
            theta_c,
            theta_s,
            xi,
        })
    }
}

impl Plasticity for Snow {
    fn project(&self, f_trial: &Matrix3<f64>, state: &mut f64) -> Matrix3<f64> {
        let svd = f_trial.svd(true, true);
        let (Some(u), Some(v_t)) = (svd.u, svd.v_t) else {
            return *f_trial;
        };
        let s = svd.singular_values;
        let clamped: Vector3<f64> = s.map(|si| si.clamp(1.0 - self.theta_c, 1.0 + self.theta_s));
        // F = Fₑ Fₚ: Jₚ takes the volume the clamp removed from Fₑ.
        *state *= s.product() / clamped.product();
        u * Matrix3::from_diagonal(&clamped) * v_t
    }

    fn hardening(&self, state: f64) -> f64 {
        (self.xi * (1.0 - state)).exp()
    }
}
