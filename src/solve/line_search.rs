//! Backtracking (Armijo) line search that also backs off from +∞ and NaN.

use crate::error::{Error, Result};

/// Backtracking line search on φ(α) = e(x + α d).
///
/// Starting from α₀ = min(1, ᾱ, `max_step` / ‖d‖∞), where ᾱ is the caller's
/// bound on the step fraction (Newton passes [`Objective::max_step`], e.g.
/// a continuous-collision bound), α is multiplied by
/// `shrink` until φ(α) is finite and satisfies the Armijo condition
///
/// φ(α) ≤ φ(0) + c α ∇eᵀd,  c = `armijo`,
///
/// (and strictly decreases φ, which matters at round-off), or
/// `max_backtracks` is exhausted. A non-finite φ (inverted element with a
/// ln J model, penetrated barrier, NaN from the state) is treated as "too
/// far"; so is a trial point the caller rejects (Newton returns +∞ for a
/// step that fails [`Objective::is_step_valid`]). Capping the step
/// (`max_step`, ᾱ) keeps a Newton step from jumping across a barrier or an
/// inversion in one go.
///
/// [`Objective::max_step`]: crate::newton::Objective::max_step
/// [`Objective::is_step_valid`]: crate::newton::Objective::is_step_valid
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LineSearch {
    /// Sufficient-decrease constant c ∈ (0, 1) (default 10⁻⁴).
    pub armijo: f64,
    /// Step shrink factor ∈ (0, 1) (default ½).
    pub shrink: f64,
    /// Maximum number of shrinks (default 40, down to α ≈ 10⁻¹²).
    pub max_backtracks: usize,
    /// Largest allowed ‖α d‖∞ in DOF units (default ∞: no cap).
    pub max_step: f64,
}

impl Default for LineSearch {
    fn default() -> Self {
        Self {
            armijo: 1e-4,
            shrink: 0.5,
            max_backtracks: 40,
            max_step: f64::INFINITY,
        }
    }
}

impl LineSearch {
    /// Checks the settings: `armijo` and `shrink` in (0, 1), `max_step` > 0
    /// (∞ allowed: no cap), `max_backtracks` anything. Newton calls this
    /// before every solve, so bad settings fail up front instead of as a
    /// line search that never accepts (or always does).
    ///
    /// Errors: [`Error::InvalidParameter`] naming the field
    /// (`"line_search.shrink"`, ...).
    pub fn validate(&self) -> Result<()> {
        for (name, value) in [
            ("line_search.armijo", self.armijo),
            ("line_search.shrink", self.shrink),
        ] {
            if !(value > 0.0 && value < 1.0) {
                return Err(Error::InvalidParameter {
                    name,
                    value,
                    reason: "must lie in (0, 1)",
                });
            }
        }
        if self.max_step.is_nan() || self.max_step <= 0.0 {
            return Err(Error::InvalidParameter {
                name: "line_search.max_step",
                value: self.max_step,
                reason: "must be > 0 (infinity for no cap)",
            });
        }
        Ok(())
    }
}

/// Outcome of a line search.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LineSearchResult {
    /// The accepted α, or `None` if none was found.
    pub alpha: Option<f64>,
    /// φ at the accepted α (or at the last tried one).
    pub value: f64,
    /// Number of shrinks performed.
    pub backtracks: usize,
}

impl LineSearch {
    /// Searches along a direction with slope `slope` = ∇eᵀd < 0 and
    /// ‖d‖∞ = `step_norm`, from φ(0) = `value`, with no α above
    /// `alpha_max` (a NaN or non-positive bound admits no step); `phi(α)`
    /// evaluates the objective at x + α d (and may stash that point for the
    /// caller), +∞ for a point it rejects.
    pub fn search(
        &self,
        value: f64,
        slope: f64,
        step_norm: f64,
        alpha_max: f64,
        mut phi: impl FnMut(f64) -> f64,
    ) -> LineSearchResult {
        let mut alpha = if step_norm > self.max_step {
            self.max_step / step_norm
        } else {
            1.0
        };
        if alpha_max.is_nan() || alpha_max <= 0.0 {
            return LineSearchResult {
                alpha: None,
                value: f64::NAN,
                backtracks: 0,
            };
        }
        alpha = alpha.min(alpha_max);
        let mut last = f64::NAN;
        for backtracks in 0..=self.max_backtracks {
            let trial = phi(alpha);
            last = trial;
            // `trial < value` as well: when c α ∇eᵀd is below the rounding
            // error of `value`, Armijo alone would accept an equal energy.
            if trial.is_finite() && trial <= value + self.armijo * alpha * slope && trial < value {
                return LineSearchResult {
                    alpha: Some(alpha),
                    value: trial,
                    backtracks,
                };
            }
            alpha *= self.shrink;
        }
        LineSearchResult {
            alpha: None,
            value: last,
            backtracks: self.max_backtracks,
        }
    }
}
