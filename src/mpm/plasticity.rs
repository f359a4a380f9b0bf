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
        Matrix3::from_diagonal_element(cbrt(f_trial.determinant()))
    }
}

/// The real cube root x^{1/3}, faithfully rounded (within 1 ulp of the
/// correctly rounded `f64::cbrt`, equal to it for ≈ 90 % of inputs), in
/// about a third of its time: the exponent divided by 3 in the bits (an
/// estimate within 4 %), two Halley steps t ← t (t³ + 2x)/(2t³ + x) (error
/// cubed each: ≈ 10⁻¹³), then one Newton step written as a small correction,
/// t − (t − x/t²)/3, so that its rounding error is that of the last
/// addition. Only IEEE operations: the same bits on every platform. Zero,
/// subnormal and non-finite inputs go to `f64::cbrt`.
///
/// Why not `f64::cbrt`: the Liquid projection takes one cube root per
/// particle and substep, and the correctly rounded one was 12 % of the
/// fluid scene's substep (BENCHMARKS.md, "MPM").
#[inline]
fn cbrt(x: f64) -> f64 {
    // 2⁵² (2/3 · 1023 − 0.0331): bits(x)/3 plus this is the bit pattern of
    // ≈ x^{1/3}; the 0.0331 centres the estimate's error.
    const BIAS: u64 = 0x2a9f_7893_9b40_fa00;
    let a = x.abs();
    if !(f64::MIN_POSITIVE..f64::INFINITY).contains(&a) {
        return x.cbrt();
    }
    let mut t = f64::from_bits(a.to_bits() / 3 + BIAS);
    for _ in 0..2 {
        let t3 = t * t * t;
        t *= (t3 + 2.0 * a) / (2.0 * t3 + a);
    }
    (t - (t - a / (t * t)) / 3.0).copysign(x)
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

#[cfg(test)]
mod tests {
    use super::*;

    /// Within 1 ulp of the correctly rounded cube root over the whole
    /// normal range (and around J = 1, where the fluid lives), exact on
    /// cubes, odd, and `f64::cbrt` itself where the fast path does not go.
    #[test]
    fn the_cube_root_is_faithful() {
        let ulps = |a: f64, b: f64| (a.to_bits() as i64 - b.to_bits() as i64).abs();
        let mut s = 0x9e37_79b9_7f4a_7c15u64;
        let mut next = || {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            s
        };
        let mut exact = 0;
        let n = 200_000;
        for i in 0..n {
            let x = if i % 2 == 0 {
                0.5 + (next() >> 11) as f64 / (1u64 << 53) as f64
            } else {
                f64::from_bits(next() >> 2)
            };
            let (fast, reference) = (cbrt(x), x.cbrt());
            assert!(
                ulps(fast, reference) <= 1,
                "{x:e}: {fast:e} vs {reference:e}"
            );
            assert_eq!(cbrt(-x).to_bits(), (-fast).to_bits());
            exact += usize::from(fast == reference);
        }
        assert!(exact > n * 8 / 10, "{exact} of {n} correctly rounded");
        for k in -300..300 {
            let c = f64::from(k) * 0.25;
            assert_eq!(cbrt(c * c * c), c, "cube of {c}");
        }
        for x in [0.0, -0.0, 1e-310, -1e-320, f64::INFINITY, f64::NEG_INFINITY] {
            assert_eq!(cbrt(x).to_bits(), x.cbrt().to_bits());
        }
        assert!(cbrt(f64::NAN).is_nan());
    }
}
