//! The time step: the CFL bound, its enforcement and what a step reports.

use crate::error::{Error, Result};

/// The CFL condition of explicit MPM:
///
/// Δt ≤ C Δx / (c + |v|ₘₐₓ),  c = maxₚ √(M hₚ / ρₚ),
///
/// with M the material's rest P-wave modulus (λ + 2μ), hₚ its plastic
/// hardening and ρₚ = mₚ/Vₚ: the elastic wave and the fastest particle may
/// cross at most C cells per step. C = 0.5 by default, a margin of about
/// two below where the jelly scene (`tests/mpm.rs`) turns unstable.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Cfl {
    /// The Courant number C.
    pub courant: f64,
    /// Refuse a step above the bound ([`Error::TimeStepTooLarge`]); on by
    /// default. Off, the step only reports the bound.
    pub enforce: bool,
}

impl Default for Cfl {
    fn default() -> Self {
        Self {
            courant: 0.5,
            enforce: true,
        }
    }
}

impl Cfl {
    /// The bound C Δx / (c + |v|ₘₐₓ) (+∞ for an empty, still scene).
    pub fn bound(&self, dx: f64, wave_speed: f64, max_speed: f64) -> f64 {
        self.courant * dx / (wave_speed + max_speed)
    }

    /// `Ok` if `dt` is finite, > 0 and (when enforced) ≤ `bound` (a NaN
    /// bound, from a NaN state, refuses every step).
    pub(crate) fn check(&self, dt: f64, bound: f64) -> Result<()> {
        if !(dt.is_finite() && dt > 0.0) {
            return Err(Error::InvalidParameter {
                name: "dt",
                value: dt,
                reason: "the MPM time step must be finite and > 0",
            });
        }
        if self.enforce && (dt > bound || bound.is_nan()) {
            return Err(Error::TimeStepTooLarge { dt, bound });
        }
        Ok(())
    }
}

/// What one MPM step did.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepReport {
    /// The time step taken.
    pub dt: f64,
    /// The time after the step.
    pub time: f64,
    /// The CFL bound the step was checked against (from the state before
    /// the step).
    pub bound: f64,
    /// The CFL bound for the next step (from the state after it).
    pub suggested_dt: f64,
    /// The largest particle speed after the step.
    pub max_speed: f64,
    /// Grid blocks holding particles during the step.
    pub active_blocks: usize,
}

impl std::fmt::Display for StepReport {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "MPM step dt = {:.3e} to t = {:.5} (bound {:.3e}, next {:.3e}), max speed {:.3} m/s, {} blocks",
            self.dt, self.time, self.bound, self.suggested_dt, self.max_speed, self.active_blocks
        )
    }
}
