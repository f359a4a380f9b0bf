//! Newton's method with a projected Hessian and a backtracking line search.
//!
//! Minimizes an [`Objective`] e(z) over z ∈ ℝᵐ. Each iteration
//!
//! 1. assembles g = ∇e(z) and the Hessian H: under the default
//!    [`ProjectionPolicy::WhenIndefinite`] the exact Hessian first, and
//!    the element-wise PSD-projected one ([`NewtonSettings::projection`])
//!    only if the exact one is not positive definite (see below); under
//!    [`ProjectionPolicy::Always`] the projected one;
//! 2. solves H d = −g with a [`LinearSolver`] (if the result is not a
//!    descent direction, gᵀd ≥ 0, it falls back to d = −g);
//! 3. stops if the criterion holds for d: [`Convergence::StepNorm`]
//!    ‖d‖∞ / s ≤ tol, with s = [`Objective::step_scale`] (h for implicit
//!    Euler, so the test is on a velocity), or [`Convergence::Decrement`]
//!    λ²/2 = −gᵀd/2 ≤ tol (an energy). The final step is still taken when
//!    the line search accepts it;
//! 4. otherwise runs the [`LineSearch`] and moves to z + αd. The energy
//!    strictly decreases in every accepted iteration (Armijo). The search
//!    starts from min(1, [`Objective::max_step`]) and backtracks from trial
//!    points that fail [`Objective::is_step_valid`] without evaluating them,
//!    so a step-limiting term (a CCD bound for contact) needs no change here.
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
//! Projection on demand: an incremental potential's Hessian M/h² + K is
//! usually positive definite although many element tangents are not (near
//! rest, the rotation modes of a tangent carry a small curvature of either
//! sign), and projecting every element costs an eigen-analysis per element
//! and changes the Newton direction. So by default each iteration solves
//! with the exact Hessian, and falls back to the projected one when that
//! solve shows the exact Hessian is not positive definite: negative
//! curvature in CG, a failed Cholesky factorization (tried without the
//! shifted retries), or a non-descent direction. The iteration then
//! re-assembles with the projection and solves again, and the remaining
//! iterations of that solve project from the start (the report flags
//! `projected` per iteration).
//! The minimizer is the same either way; only the path to it differs. See
//! Longva, Löschner, Fernández-Fernández, Bender, "Pitfalls of Projection:
//! A Study of Newton-type Solvers for Incremental Potentials" (2023).
//!
//! Failures are reported, not raised: the iteration limit, a failed line
//! search or a failed linear solve end with `converged = false` and z at the
//! last accepted iterate. Only an inadmissible starting point (e = ±∞ or
//! NaN, or a non-finite gradient) is an error.

use crate::error::{Error, Result};
use crate::line_search::{LineSearch, LineSearchResult};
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

    /// The largest admissible step fraction ᾱ along the Newton direction `d`
    /// from the accepted iterate `z`: the line search tries no α > ᾱ
    /// (PolyFEM's `max_step_size`). A continuous-collision term returns its
    /// time of impact here (it may build its candidate set first, hence
    /// `&mut`); ᾱ ≥ 1 means no cap, ᾱ ≤ 0 or NaN admits no step. Default 1.
    fn max_step(&mut self, z: &[f64], d: &[f64]) -> f64 {
        let _ = (z, d);
        1.0
    }

    /// Whether the move from the accepted iterate `z_old` to the trial
    /// point `z_new` is admissible (PolyFEM's `is_step_valid`, e.g. no
    /// intersection along the segment). Newton does not evaluate the
    /// objective at a rejected point: the line search backtracks. Default
    /// `true`.
    fn is_step_valid(&mut self, z_old: &[f64], z_new: &[f64]) -> bool {
        let _ = (z_old, z_new);
        true
    }

    /// Where a non-finite value or gradient at `z` comes from (which term,
    /// which element), for the error Newton returns then. Diagnostics
    /// only, called once on the way out. Default: nothing known.
    fn locate_non_finite(&mut self, z: &[f64]) -> Option<String> {
        let _ = z;
        None
    }
}

/// `" (where)"` for an error message, from [`Objective::locate_non_finite`].
fn located(objective: &mut dyn Objective, z: &[f64]) -> String {
    objective
        .locate_non_finite(z)
        .map(|w| format!(" ({w})"))
        .unwrap_or_default()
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
    /// When the projection is applied (default
    /// [`ProjectionPolicy::WhenIndefinite`]).
    pub projection_policy: ProjectionPolicy,
    /// Line search settings.
    pub line_search: LineSearch,
}

/// When Newton projects the element Hessians with
/// [`NewtonSettings::projection`] (see the [module docs](self)).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum ProjectionPolicy {
    /// In every iteration (projected Newton).
    Always,
    /// Only once the exact Hessian has failed: each iteration first solves
    /// with the exact Hessian; if that solve meets negative curvature (CG),
    /// fails (Cholesky, tried without its shifted retries), or gives no descent
    /// direction, the iteration re-assembles with the projection and solves
    /// again, and the rest of the solve projects from the start.
    ///
    /// Cholesky certifies positive definiteness; CG only detects the
    /// negative curvature its Krylov space meets, and may stop (at a loose
    /// Eisenstat–Walker tolerance) before meeting a small negative
    /// eigenvalue. Near a static instability (a column past buckling, where
    /// the unbuckled state is a saddle) use [`ProjectionPolicy::Always`]:
    /// the mass term M/h² of a dynamic step keeps such cases rare.
    #[default]
    WhenIndefinite,
}

impl NewtonSettings {
    /// The projection of a solve's first assembly.
    fn first_projection(&self) -> Projection {
        match self.projection_policy {
            ProjectionPolicy::Always => self.projection,
            ProjectionPolicy::WhenIndefinite => Projection::None,
        }
    }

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
            projection_policy: ProjectionPolicy::default(),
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
        let mut energy = self.begin(objective, z)?;
        let s = self.settings;
        let scale = objective.step_scale();
        let initial_energy = energy;
        self.solver.begin_sequence();
        let mut iterations = Vec::with_capacity(s.max_iterations);
        let mut termination = Termination::MaxIterations;
        let mut residual = f64::NAN;
        let mut linear_solver_error = None;
        let mut projection = s.first_projection();
        for _ in 0..s.max_iterations {
            let t0 = Instant::now();
            let probing = projection != s.projection;
            let h = objective.gradient_hessian(z, &mut self.g, projection)?;
            let mut assembly_time = t0.elapsed();
            if !self.g.iter().all(|v| v.is_finite()) {
                let at = located(objective, z);
                return Err(Error::Inadmissible(format!(
                    "non-finite gradient at an accepted Newton iterate{at}"
                )));
            }
            let gradient_norm = self.g.iter().map(|v| v * v).sum::<f64>().sqrt();
            for (r, g) in self.rhs.iter_mut().zip(&self.g) {
                *r = -g;
            }
            // Probing the exact Hessian: no shifted retries, a failure is
            // the answer.
            self.solver.set_regularization(!probing);
            let mut solved = self.solver.solve(h, &self.rhs, &mut self.d);
            self.solver.set_regularization(true);
            if probing && gradient_norm > 0.0 && !self.is_positive_definite_solve(&solved) {
                // The exact Hessian is not positive definite here: project,
                // in this iteration and the rest of the solve.
                projection = s.projection;
                let t1 = Instant::now();
                let h = objective.gradient_hessian(z, &mut self.g, projection)?;
                assembly_time += t1.elapsed();
                solved = self.solver.solve(h, &self.rhs, &mut self.d);
            }
            let projected = projection != Projection::None;
            let linear = match solved {
                Ok(info) => info,
                Err(e) => {
                    termination = Termination::LinearSolverFailed;
                    linear_solver_error = Some(e);
                    iterations.push(NewtonIteration {
                        step_norm: f64::NAN,
                        decrement: f64::NAN,
                        projected,
                        ..NewtonIteration::at(energy, gradient_norm, assembly_time)
                    });
                    break;
                }
            };
            let (slope, steepest_descent) = self.descent_direction(gradient_norm);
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
            let alpha_max = if gradient_norm == 0.0 {
                0.0
            } else {
                // NaN admits no step (f64::min would turn it into 1).
                let bound = objective.max_step(z, &self.d);
                if bound.is_nan() { 0.0 } else { bound.min(1.0) }
            };
            let result = if gradient_norm == 0.0 || (at_roundoff && !converged) {
                LineSearchResult {
                    alpha: None,
                    value: energy,
                    backtracks: 0,
                }
            } else {
                self.line_search(objective, z, energy, slope, step_norm, alpha_max)
            };
            let mut it = NewtonIteration {
                step_norm,
                decrement,
                backtracks: result.backtracks,
                steepest_descent,
                projected,
                linear,
                ..NewtonIteration::at(energy, gradient_norm, assembly_time)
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
                // Take the full step if it reduces the gradient norm, both
                // measured on one path, so that the sequence of residual
                // steps strictly decreases one function and must end.
                let tiny = 0.5 * decrement <= f64::EPSILON.sqrt() * energy.abs();
                // (Only when the full step is admissible: ᾱ = 1 and valid.)
                if tiny && alpha_max >= 1.0 {
                    if let Some(e1) = self.residual_step(objective, z) {
                        let last = iterations.last_mut().expect("pushed above");
                        last.alpha = 1.0;
                        last.residual_step = true;
                        energy = e1;
                        continue;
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

impl Newton {
    /// Checks the settings and the sizes, sizes the buffers, and returns the
    /// energy at the start `z`, which must be finite.
    fn begin(&mut self, objective: &mut dyn Objective, z: &[f64]) -> Result<f64> {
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
        let energy = objective.value(z);
        if !energy.is_finite() {
            let at = located(objective, z);
            return Err(Error::Inadmissible(format!(
                "Newton start: objective = {energy}{at}"
            )));
        }
        Ok(energy)
    }

    /// gᵀd.
    fn slope(&self) -> f64 {
        self.g.iter().zip(&self.d).map(|(g, d)| g * d).sum()
    }

    /// `true` when a solve with the exact Hessian shows nothing against its
    /// positive definiteness: it succeeded without a diagonal shift, CG met
    /// no negative curvature, and d = H⁻¹(−g) is a descent direction.
    fn is_positive_definite_solve(&self, solved: &Result<LinearSolveInfo>) -> bool {
        let Ok(info) = solved else {
            return false;
        };
        info.shift == 0.0 && !info.negative_curvature && self.slope() < 0.0
    }

    /// Makes `d` (the linear solve's answer to H d = −g) a descent
    /// direction: if gᵀd is not negative it becomes −g (steepest descent).
    /// Returns gᵀd and whether it fell back.
    fn descent_direction(&mut self, gradient_norm: f64) -> (f64, bool) {
        let slope = self.slope();
        if (slope.is_nan() || slope >= 0.0) && gradient_norm > 0.0 {
            self.d.copy_from_slice(&self.rhs);
            return (-gradient_norm * gradient_norm, true);
        }
        (slope, false)
    }

    /// The settings' line search along `d` from `z` (energy `energy`,
    /// slope gᵀd), up to `alpha_max`; invalid trial steps
    /// ([`Objective::is_step_valid`]) count as +∞. `trial` holds the last
    /// point evaluated.
    fn line_search(
        &mut self,
        objective: &mut dyn Objective,
        z: &[f64],
        energy: f64,
        slope: f64,
        step_norm: f64,
        alpha_max: f64,
    ) -> LineSearchResult {
        let (d, trial) = (&self.d, &mut self.trial);
        self.settings
            .line_search
            .search(energy, slope, step_norm, alpha_max, |alpha| {
                for ((t, zi), di) in trial.iter_mut().zip(z.iter()).zip(d) {
                    *t = zi + alpha * di;
                }
                if objective.is_step_valid(z, trial) {
                    objective.value(trial)
                } else {
                    f64::INFINITY
                }
            })
    }

    /// The round-off fallback's full step z + d, taken (z updated, the new
    /// energy returned) if it is valid, finite, and reduces ‖∇e‖. Both norms
    /// come from `gradient`: the assembled one may differ from it in the
    /// last bits, and at round-off that difference alone could pass for
    /// progress.
    fn residual_step(&mut self, objective: &mut dyn Objective, z: &mut [f64]) -> Option<f64> {
        for ((t, zi), di) in self.trial.iter_mut().zip(z.iter()).zip(&self.d) {
            *t = zi + di;
        }
        if !objective.is_step_valid(z, &self.trial) {
            return None;
        }
        let e1 = objective.value(&self.trial);
        if !e1.is_finite() {
            return None;
        }
        objective.gradient(&self.trial, &mut self.rhs);
        let g1 = self.rhs.iter().map(|v| v * v).sum::<f64>().sqrt();
        objective.gradient(z, &mut self.rhs);
        let g0 = self.rhs.iter().map(|v| v * v).sum::<f64>().sqrt();
        if g1 < g0 {
            z.copy_from_slice(&self.trial);
            Some(e1)
        } else {
            None
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::linear_solver::{Cholesky, Pcg};
    use faer::sparse::{SparseColMat, Triplet};

    /// The n × n identity, as the diagonal pattern the test objectives
    /// refill.
    fn diagonal(n: usize) -> SparseColMat<usize, f64> {
        let t: Vec<_> = (0..n).map(|i| Triplet::new(i, i, 1.0)).collect();
        SparseColMat::try_new_from_triplets(n, n, &t).unwrap()
    }

    /// e(z) = Σ rᵢ⁴/4 + q rᵢ²/2, rᵢ = zᵢ − cᵢ, with a step hook that caps
    /// α at `cap` and a validity rule ‖z_new − z_old‖∞ ≤ `radius`; records
    /// every point the objective is evaluated at, relative to the iterate,
    /// and the projection of every assembly. q = 1 is convex; q = −1 is a
    /// double well per coordinate (minima at rᵢ = ±1, Hessian 3rᵢ² − 1
    /// indefinite for |rᵢ| < 1/√3), each coordinate one "element" whose
    /// entry the projection acts on.
    struct Capped {
        c: Vec<f64>,
        quadratic: f64,
        requested: Vec<Projection>,
        cap: f64,
        radius: f64,
        hessian: SparseColMat<usize, f64>,
        /// (iterate, d) of the current line search.
        current: Option<(Vec<f64>, Vec<f64>)>,
        /// Largest ‖z − z_old‖∞ − cap ‖d‖∞ at a value() call, in units of
        /// the rounding of z (≤ 1: never beyond the cap).
        worst_fraction: f64,
        /// Largest ‖z − z_old‖∞ at which value() was called.
        worst_move: f64,
        max_step_calls: usize,
        rejected: usize,
    }

    impl Capped {
        fn new(c: Vec<f64>, cap: f64, radius: f64) -> Self {
            Self {
                hessian: diagonal(c.len()),
                c,
                quadratic: 1.0,
                requested: Vec::new(),
                cap,
                radius,
                current: None,
                worst_fraction: f64::NEG_INFINITY,
                worst_move: 0.0,
                max_step_calls: 0,
                rejected: 0,
            }
        }
    }

    impl Objective for Capped {
        fn dimension(&self) -> usize {
            self.c.len()
        }
        fn value(&mut self, z: &[f64]) -> f64 {
            if let Some((z0, d)) = &self.current {
                // z = z0 + α d with α ≤ cap: ‖z − z0‖∞ ≤ cap ‖d‖∞ up to the
                // rounding of z0 + α d.
                let inf = |v: &mut dyn Iterator<Item = f64>| v.fold(0.0f64, |m, x| m.max(x.abs()));
                let mv = inf(&mut z.iter().zip(z0).map(|(a, b)| a - b));
                let dn = inf(&mut d.iter().copied());
                let zn = inf(&mut z0.iter().copied());
                let excess = (mv - self.cap.min(1.0) * dn) / (4.0 * f64::EPSILON * zn.max(1.0));
                self.worst_fraction = self.worst_fraction.max(excess);
                self.worst_move = self.worst_move.max(mv);
            }
            z.iter()
                .zip(&self.c)
                .map(|(z, c)| {
                    let r = z - c;
                    0.25 * r.powi(4) + 0.5 * self.quadratic * r * r
                })
                .sum()
        }
        fn gradient(&mut self, z: &[f64], g: &mut [f64]) {
            for ((g, z), c) in g.iter_mut().zip(z).zip(&self.c) {
                let r = z - c;
                *g = r * r * r + self.quadratic * r;
            }
        }
        fn gradient_hessian(
            &mut self,
            z: &[f64],
            g: &mut [f64],
            projection: Projection,
        ) -> Result<SparseColMatRef<'_, usize, f64>> {
            self.requested.push(projection);
            self.gradient(z, g);
            let q = self.quadratic;
            for ((h, z), c) in self.hessian.val_mut().iter_mut().zip(z).zip(&self.c) {
                *h = projection.apply(3.0 * (z - c) * (z - c) + q);
            }
            Ok(self.hessian.as_ref())
        }
        fn max_step(&mut self, z: &[f64], d: &[f64]) -> f64 {
            self.max_step_calls += 1;
            self.current = Some((z.to_vec(), d.to_vec()));
            self.cap
        }
        fn is_step_valid(&mut self, z_old: &[f64], z_new: &[f64]) -> bool {
            let mv = z_new
                .iter()
                .zip(z_old)
                .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
            let ok = mv <= self.radius;
            self.rejected += usize::from(!ok);
            ok
        }
    }

    fn solve(objective: &mut Capped) -> (NewtonReport, Vec<f64>) {
        let mut newton = Newton::new(NewtonSettings {
            tolerance: 1e-10,
            max_iterations: 200,
            ..Default::default()
        });
        let mut z = vec![0.0; objective.dimension()];
        let report = newton.minimize(objective, &mut z).unwrap();
        (report, z)
    }

    #[test]
    fn max_step_caps_every_trial_point_and_newton_still_converges() {
        let c = vec![3.0, -2.0, 1.0];
        let mut free = Capped::new(c.clone(), f64::INFINITY, f64::INFINITY);
        let (free_report, _) = solve(&mut free);
        assert!(free_report.converged, "{free_report}");
        let mut capped = Capped::new(c.clone(), 0.25, f64::INFINITY);
        let (report, z) = solve(&mut capped);
        assert!(report.converged, "{report}");
        for (z, c) in z.iter().zip(&c) {
            assert!((z - c).abs() < 1e-8, "{z} vs {c}");
        }
        // Never evaluated beyond α = cap, and the cap was actually binding.
        assert!(capped.worst_fraction <= 1.0, "{}", capped.worst_fraction);
        assert!(report.iterations.iter().all(|it| it.alpha <= 0.25));
        assert!(
            report
                .iterations
                .iter()
                .filter(|it| it.alpha == 0.25)
                .count()
                > 10
        );
        assert!(report.iterations.len() > free_report.iterations.len());
        assert!(capped.max_step_calls >= report.iterations.len() - 1);
    }

    #[test]
    fn invalid_steps_are_never_evaluated() {
        let c = vec![3.0, -2.0, 1.0];
        let mut obj = Capped::new(c.clone(), 1.0, 0.4);
        let (report, z) = solve(&mut obj);
        assert!(report.converged, "{report}");
        for (z, c) in z.iter().zip(&c) {
            assert!((z - c).abs() < 1e-8, "{z} vs {c}");
        }
        assert!(obj.rejected > 0);
        assert!(obj.worst_move <= 0.4, "{}", obj.worst_move);
        assert!(report.iterations.iter().any(|it| it.backtracks > 0));
    }

    #[test]
    fn a_zero_step_bound_admits_no_step() {
        let mut obj = Capped::new(vec![1.0], 0.0, f64::INFINITY);
        let (report, z) = solve(&mut obj);
        assert!(!report.converged);
        assert_eq!(report.termination, Termination::LineSearchFailed);
        assert_eq!(z, vec![0.0]);
    }

    fn minimize_well(
        start: &[f64],
        policy: ProjectionPolicy,
        solver: Box<dyn LinearSolver>,
    ) -> (NewtonReport, Vec<f64>, Vec<Projection>) {
        let mut objective = Capped {
            quadratic: -1.0,
            ..Capped::new(vec![0.5; start.len()], f64::INFINITY, f64::INFINITY)
        };
        let mut newton = Newton::with_solver(
            NewtonSettings {
                tolerance: 1e-12,
                projection_policy: policy,
                ..Default::default()
            },
            solver,
        );
        let mut z = start.to_vec();
        let report = newton.minimize(&mut objective, &mut z).unwrap();
        (report, z, objective.requested)
    }

    #[test]
    fn a_positive_definite_exact_hessian_is_never_projected() {
        // Every |rᵢ| > 1/√3 on the way to rᵢ = 1: the exact Hessian stays
        // positive definite, so no iteration projects.
        let start = [2.5, 3.0, 1.9];
        for solver in [
            Box::new(Cholesky::new()) as Box<dyn LinearSolver>,
            Box::new(Pcg::new(1e-14, 100)),
        ] {
            let (report, z, requested) =
                minimize_well(&start, ProjectionPolicy::WhenIndefinite, solver);
            assert!(report.converged, "{report}");
            assert!(requested.iter().all(|&p| p == Projection::None));
            assert!(report.iterations.iter().all(|it| !it.projected));
            for z in &z {
                assert!((z - 1.5).abs() < 1e-10, "{z}");
            }
        }
    }

    #[test]
    fn an_indefinite_exact_hessian_falls_back_to_the_projection() {
        // r₁ = 0.5 starts in the concave part of its well (h = −0.25), and
        // it dominates: gᵀH⁻¹g < 0, so CG meets the negative curvature at
        // once and Cholesky needs a shift. The first iteration re-assembles
        // with Abs, the rest of the solve projects, and it ends in a
        // minimum (|rᵢ| = 1), where projected Newton ends too.
        let start = [1.6, 1.0, 1.55];
        let solvers = || {
            [
                Box::new(Cholesky::new()) as Box<dyn LinearSolver>,
                Box::new(Pcg::new(1e-14, 100)),
            ]
        };
        for (solver, reference) in solvers().into_iter().zip(solvers()) {
            let (report, z, requested) =
                minimize_well(&start, ProjectionPolicy::WhenIndefinite, solver);
            assert!(report.converged, "{report}");
            assert_eq!(requested[0], Projection::None);
            assert!(requested[1..].iter().all(|&p| p == Projection::Abs));
            assert!(report.iterations.iter().all(|it| it.projected), "{report}");
            let (always, z_always, requested) =
                minimize_well(&start, ProjectionPolicy::Always, reference);
            assert!(always.converged, "{always}");
            assert!(requested.iter().all(|&p| p == Projection::Abs));
            for (z, za) in z.iter().zip(&z_always) {
                let r: f64 = z - 0.5;
                assert!((r.abs() - 1.0).abs() < 1e-10, "{z}");
                assert!((z - za).abs() < 1e-10, "{z} vs {za}");
            }
        }
    }
}
