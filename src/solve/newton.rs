//! Newton's method with a projected Hessian and a backtracking line search.
//!
//! Minimizes an [`Objective`] e(z) over z ∈ ℝᵐ. Each iteration
//!
//! 1. assembles g = ∇e(z) and the (element-wise PSD-projected) Hessian H;
//! 2. solves H d = −g with a [`LinearSolver`] (if the result is not a
//!    descent direction, gᵀd ≥ 0, it falls back to d = −g);
//! 3. stops if the criterion holds for d: [`Convergence::StepNorm`]
//!    ‖d‖∞ / s ≤ tol, with s = [`Objective::step_scale`] (h for implicit
//!    Euler, so the test is on a velocity), or [`Convergence::Decrement`]
//!    λ²/2 = −gᵀd/2 ≤ tol (an energy). The final step is still taken when
//!    the line search accepts it;
//! 4. otherwise runs the [`LineSearch`] and moves to z + αd. The energy
//!    strictly decreases in every accepted iteration (Armijo).
//!
//! Round-off: energy differences drown in the rounding error of e long
//! before the gradient does (ψ(F) near rest sums cancelling terms, I₁ − 3).
//! So when the predicted decrease ½λ² is below the rounding error of e
//! (½λ² ≤ 64 ε |e|), no line search is run, and when the line search fails
//! although ½λ² is tiny (≤ √ε |e|), its failure is attributed to round-off:
//! in both cases the full step is taken if it reduces ‖∇e‖ (flagged as
//! `residual_step` in the report), and Newton goes on towards the
//! tolerance. When the full step no longer reduces ‖∇e‖ either, the iterate
//! is as converged as floating point allows: the solve ends with
//! [`Termination::RoundOff`] and the criterion's value reached in
//! [`NewtonReport::residual`], never with `Converged` for a tolerance it did
//! not reach.
//!
//! Failures are reported, not raised: the iteration limit, a failed line
//! search or a failed linear solve end with `converged = false` and z at the
//! last accepted iterate. Only an inadmissible starting point (e = ±∞ or
//! NaN, or a non-finite gradient) is an error.

use crate::error::{Error, Result};
use crate::line_search::LineSearch;
use crate::linear_solver::{Auto, LinearSolveInfo, LinearSolver};
use crate::projection::Projection;
use crate::report::{NewtonIteration, NewtonReport, Termination};
use faer::sparse::SparseColMatRef;
use std::time::Instant;

/// Relative rounding level of e below which no line search is run (the
/// predicted decrease cannot be measured): ½λ² ≤ 64 ε |e|.
const ROUNDOFF: f64 = 64.0 * f64::EPSILON;

/// What Newton's method minimizes: a C² function of z ∈ ℝᵐ with a sparse
/// symmetric Hessian.
pub trait Objective {
    /// m, the number of unknowns.
    fn dimension(&self) -> usize;

    /// e(z); `+∞` (or NaN) where inadmissible.
    fn value(&mut self, z: &[f64]) -> f64;

    /// Writes ∇e(z) into `g`.
    fn gradient(&mut self, z: &[f64], g: &mut [f64]);

    /// Writes ∇e(z) into `g` and returns the Hessian, its element blocks
    /// projected as `projection` says (both triangles stored).
    fn gradient_hessian(
        &mut self,
        z: &[f64],
        g: &mut [f64],
        projection: Projection,
    ) -> Result<SparseColMatRef<'_, usize, f64>>;

    /// Scale s of the step-norm criterion ‖d‖∞ / s ≤ tol (default 1).
    fn step_scale(&self) -> f64 {
        1.0
    }
}

/// Stopping criterion of [`Newton`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Convergence {
    /// ‖d‖∞ / s ≤ tolerance (s = [`Objective::step_scale`]).
    #[default]
    StepNorm,
    /// Half the squared Newton decrement, −gᵀd / 2 ≤ tolerance.
    Decrement,
}

/// Settings of [`Newton`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NewtonSettings {
    /// Tolerance of the criterion (default 10⁻⁶).
    pub tolerance: f64,
    /// The criterion (default [`Convergence::StepNorm`]).
    pub convergence: Convergence,
    /// Iteration limit (default 50).
    pub max_iterations: usize,
    /// Element Hessian projection (default [`Projection::Abs`]).
    pub projection: Projection,
    /// Line search settings.
    pub line_search: LineSearch,
}

impl NewtonSettings {
    /// Checks every setting where it enters a solve (the fields are
    /// public): `tolerance` finite and ≥ 0, `max_iterations` ≥ 1, the
    /// projection ([`Projection::validate`]) and the line search
    /// ([`LineSearch::validate`]). [`Newton::minimize`] calls it first, so a
    /// NaN tolerance is an error instead of a solve that reports
    /// `Converged`.
    ///
    /// Errors: [`Error::InvalidParameter`] naming the field.
    pub fn validate(&self) -> Result<()> {
        if !(self.tolerance.is_finite() && self.tolerance >= 0.0) {
            return Err(Error::InvalidParameter {
                name: "tolerance",
                value: self.tolerance,
                reason: "the Newton tolerance must be finite and >= 0",
            });
        }
        if self.max_iterations == 0 {
            return Err(Error::InvalidParameter {
                name: "max_iterations",
                value: 0.0,
                reason: "Newton needs at least one iteration",
            });
        }
        self.projection.validate()?;
        self.line_search.validate()
    }
}

impl Default for NewtonSettings {
    fn default() -> Self {
        Self {
            tolerance: 1e-6,
            convergence: Convergence::StepNorm,
            max_iterations: 50,
            projection: Projection::Abs,
            line_search: LineSearch::default(),
        }
    }
}

/// Newton's method with reusable workspace and linear solver (see the
/// [module docs](self)).
pub struct Newton {
    /// The settings; may be changed between solves.
    pub settings: NewtonSettings,
    solver: Box<dyn LinearSolver>,
    g: Vec<f64>,
    d: Vec<f64>,
    rhs: Vec<f64>,
    trial: Vec<f64>,
}

impl std::fmt::Debug for Newton {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Newton")
            .field("settings", &self.settings)
            .field("solver", &self.solver.name())
            .finish()
    }
}

impl Default for Newton {
    fn default() -> Self {
        Self::new(NewtonSettings::default())
    }
}

impl Newton {
    /// Newton with the default linear solver, [`Auto`] (sparse Cholesky
    /// for small systems, inexact-Newton PCG for large ones).
    pub fn new(settings: NewtonSettings) -> Self {
        Self::with_solver(settings, Box::new(Auto::new()))
    }

    /// Newton with any linear solver (e.g. [`crate::linear_solver::Pcg`]).
    pub fn with_solver(settings: NewtonSettings, solver: Box<dyn LinearSolver>) -> Self {
        Self {
            settings,
            solver,
            g: Vec::new(),
            d: Vec::new(),
            rhs: Vec::new(),
            trial: Vec::new(),
        }
    }

    /// The linear solver.
    pub fn solver(&self) -> &dyn LinearSolver {
        self.solver.as_ref()
    }

    /// Minimizes `objective` from `z` (updated in place to the last accepted
    /// iterate). Errors only for an inadmissible start or wrong sizes.
    pub fn minimize(
        &mut self,
        objective: &mut dyn Objective,
        z: &mut [f64],
    ) -> Result<NewtonReport> {
        let start = Instant::now();
        self.settings.validate()?;
        let m = objective.dimension();
        if z.len() != m {
            return Err(Error::SizeMismatch {
                context: "Newton::minimize: z".into(),
                expected: m,
                got: z.len(),
            });
        }
        for v in [&mut self.g, &mut self.d, &mut self.rhs, &mut self.trial] {
            v.resize(m, 0.0);
        }
        let s = self.settings;
        let scale = objective.step_scale();
        let mut energy = objective.value(z);
        if !energy.is_finite() {
            return Err(Error::Inadmissible(format!(
                "Newton start: objective = {energy}"
            )));
        }
        let initial_energy = energy;
        self.solver.begin_sequence();
        let mut iterations = Vec::with_capacity(s.max_iterations);
        let mut termination = Termination::MaxIterations;
        let mut residual = f64::NAN;
        let mut linear_solver_error = None;
        for _ in 0..s.max_iterations {
            let t0 = Instant::now();
            let h = objective.gradient_hessian(z, &mut self.g, s.projection)?;
            let assembly_time = t0.elapsed();
            if !self.g.iter().all(|v| v.is_finite()) {
                return Err(Error::Inadmissible(
                    "non-finite gradient at an accepted Newton iterate".into(),
                ));
            }
            let gradient_norm = self.g.iter().map(|v| v * v).sum::<f64>().sqrt();
            for (r, g) in self.rhs.iter_mut().zip(&self.g) {
                *r = -g;
            }
            let linear = match self.solver.solve(h, &self.rhs, &mut self.d) {
                Ok(info) => info,
                Err(e) => {
                    termination = Termination::LinearSolverFailed;
                    linear_solver_error = Some(e);
                    iterations.push(NewtonIteration {
                        energy,
                        gradient_norm,
                        step_norm: f64::NAN,
                        decrement: f64::NAN,
                        alpha: 0.0,
                        backtracks: 0,
                        steepest_descent: false,
                        residual_step: false,
                        linear: LinearSolveInfo::default(),
                        assembly_time,
                    });
                    break;
                }
            };
            let mut slope: f64 = self.g.iter().zip(&self.d).map(|(g, d)| g * d).sum();
            let mut steepest_descent = false;
            if (slope.is_nan() || slope >= 0.0) && gradient_norm > 0.0 {
                self.d.copy_from_slice(&self.rhs);
                slope = -gradient_norm * gradient_norm;
                steepest_descent = true;
            }
            let step_norm = self.d.iter().fold(0.0f64, |a, v| a.max(v.abs()));
            let decrement = -slope;
            residual = match s.convergence {
                Convergence::StepNorm => step_norm / scale,
                Convergence::Decrement => 0.5 * decrement,
            };
            let converged = residual <= s.tolerance || gradient_norm == 0.0;
            // Below the rounding error of e no line search can measure
            // progress: go straight to the round-off fallback below.
            let at_roundoff = 0.5 * decrement <= ROUNDOFF * energy.abs();
            let (d, trial) = (&self.d, &mut self.trial);
            let result = if gradient_norm == 0.0 || (at_roundoff && !converged) {
                crate::line_search::LineSearchResult {
                    alpha: None,
                    value: energy,
                    backtracks: 0,
                }
            } else {
                s.line_search.search(energy, slope, step_norm, |alpha| {
                    for ((t, zi), di) in trial.iter_mut().zip(z.iter()).zip(d) {
                        *t = zi + alpha * di;
                    }
                    objective.value(trial)
                })
            };
            let mut it = NewtonIteration {
                energy,
                gradient_norm,
                step_norm,
                decrement,
                alpha: 0.0,
                backtracks: result.backtracks,
                steepest_descent,
                residual_step: false,
                linear,
                assembly_time,
            };
            if let Some(alpha) = result.alpha {
                // The last value() call was at this α: `trial` holds it.
                it.alpha = alpha;
                z.copy_from_slice(&self.trial);
                energy = result.value;
            }
            iterations.push(it);
            if converged {
                termination = Termination::Converged;
                break;
            }
            if result.alpha.is_none() {
                // Round-off fallback: once the predicted decrease ½λ² is
                // tiny relative to e (≤ √ε |e|), energy differences drown in
                // the rounding error of e, while gradients stay accurate.
                // Take the full step if it reduces the gradient norm.
                let tiny = 0.5 * decrement <= f64::EPSILON.sqrt() * energy.abs();
                if tiny {
                    for ((t, zi), di) in self.trial.iter_mut().zip(z.iter()).zip(&self.d) {
                        *t = zi + di;
                    }
                    let e1 = objective.value(&self.trial);
                    if e1.is_finite() {
                        objective.gradient(&self.trial, &mut self.rhs);
                        let g1 = self.rhs.iter().map(|v| v * v).sum::<f64>().sqrt();
                        if g1 < gradient_norm {
                            let last = iterations.last_mut().expect("pushed above");
                            last.alpha = 1.0;
                            last.residual_step = true;
                            z.copy_from_slice(&self.trial);
                            energy = e1;
                            continue;
                        }
                    }
                }
                termination = if tiny {
                    Termination::RoundOff
                } else {
                    Termination::LineSearchFailed
                };
                break;
            }
        }
        Ok(NewtonReport {
            converged: termination == Termination::Converged,
            termination,
            residual,
            iterations,
            initial_energy,
            final_energy: energy,
            time: start.elapsed(),
            linear_solver_error,
        })
    }
}
