//! Plain reports returned by the solvers and integrators.

use crate::linear_solver::LinearSolveInfo;
use std::fmt;
use std::time::Duration;

/// Why Newton's method stopped.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Termination {
    /// The convergence criterion was met.
    Converged,
    /// The iteration limit was reached.
    MaxIterations,
    /// No step length satisfied the Armijo condition with a finite energy.
    LineSearchFailed,
    /// The linear solver failed (even after its fallback).
    LinearSolverFailed,
    /// Stalled at round-off before the tolerance was reached: the energy
    /// could no longer measure a decrease and the full Newton step no
    /// longer reduced ‖∇e‖. [`NewtonReport::residual`] is the criterion's
    /// value reached (above the tolerance).
    RoundOff,
}

/// One Newton iteration at iterate x_k.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NewtonIteration {
    /// Objective e(x_k).
    pub energy: f64,
    /// Euclidean norm ‖∇e(x_k)‖₂ over the free DOFs.
    pub gradient_norm: f64,
    /// ‖d‖∞ of the Newton direction (before the line search).
    pub step_norm: f64,
    /// Newton decrement squared, λ² = −∇eᵀd (= dᵀHd for an exact solve).
    pub decrement: f64,
    /// Accepted step length α (0 when the step was not taken).
    pub alpha: f64,
    /// Halvings of α in the line search.
    pub backtracks: usize,
    /// `true` when the direction was replaced by −∇e (the solver returned
    /// a non-descent direction).
    pub steepest_descent: bool,
    /// `true` when the Armijo search failed at round-off level and the full
    /// step was taken because it reduced ‖∇e‖ (see [`crate::newton`]); the
    /// energy may then change by rounding noise only.
    pub residual_step: bool,
    /// `true` when this iteration's Hessian was assembled with the
    /// settings' element projection; `false` when it was the exact Hessian
    /// (see [`crate::newton::ProjectionPolicy`]).
    pub projected: bool,
    /// The linear solve (the second one, with the projected Hessian, when
    /// the exact Hessian's solve failed).
    pub linear: LinearSolveInfo,
    /// Wall time of gradient + Hessian assembly (both assemblies when the
    /// exact Hessian was tried first and then projected).
    pub assembly_time: Duration,
}

impl NewtonIteration {
    /// The record of an iteration at energy `energy` and gradient norm
    /// `gradient_norm` before its direction and step are known: zero
    /// step, no backtracks, no fallbacks, a default linear solve.
    pub(crate) fn at(energy: f64, gradient_norm: f64, assembly_time: Duration) -> Self {
        Self {
            energy,
            gradient_norm,
            step_norm: 0.0,
            decrement: 0.0,
            alpha: 0.0,
            backtracks: 0,
            steepest_descent: false,
            residual_step: false,
            projected: false,
            linear: LinearSolveInfo::default(),
            assembly_time,
        }
    }
}

/// The result of one Newton minimization.
#[derive(Debug, Clone, PartialEq)]
pub struct NewtonReport {
    /// `true` when the convergence criterion was met.
    pub converged: bool,
    /// Why the iteration stopped.
    pub termination: Termination,
    /// The convergence criterion's value at the last Newton direction
    /// computed: ‖d‖∞ / s ([`crate::newton::Convergence::StepNorm`]) or ½λ²
    /// ([`crate::newton::Convergence::Decrement`]); ≤ the tolerance when
    /// converged (NaN if no direction was computed).
    pub residual: f64,
    /// One entry per iteration, in order.
    pub iterations: Vec<NewtonIteration>,
    /// e at the starting point.
    pub initial_energy: f64,
    /// e at the returned (last accepted) iterate.
    pub final_energy: f64,
    /// Total wall time.
    pub time: Duration,
    /// Why the linear solver failed, when `termination` is
    /// [`Termination::LinearSolverFailed`] (the solver's own error, kept).
    pub linear_solver_error: Option<crate::error::Error>,
}

impl NewtonReport {
    /// Number of Newton iterations (Hessian assemblies).
    pub fn num_iterations(&self) -> usize {
        self.iterations.len()
    }

    /// Total line-search backtracks.
    pub fn backtracks(&self) -> usize {
        self.iterations.iter().map(|i| i.backtracks).sum()
    }

    /// Total linear-solver time.
    pub fn linear_time(&self) -> Duration {
        self.iterations.iter().map(|i| i.linear.time).sum()
    }

    /// Total linear-solver iterations (CG iterations or factorizations).
    pub fn linear_iterations(&self) -> usize {
        self.iterations.iter().map(|i| i.linear.iterations).sum()
    }

    /// Total assembly time.
    pub fn assembly_time(&self) -> Duration {
        self.iterations.iter().map(|i| i.assembly_time).sum()
    }
}

impl fmt::Display for NewtonReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(
            f,
            "Newton {:?} (residual {:.3e}) after {} iterations ({} backtracks), e: {:.6e} -> {:.6e}, {:.3?} (assembly {:.3?}, linear {:.3?})",
            self.termination,
            self.residual,
            self.num_iterations(),
            self.backtracks(),
            self.initial_energy,
            self.final_energy,
            self.time,
            self.assembly_time(),
            self.linear_time()
        )?;
        if let Some(e) = &self.linear_solver_error {
            writeln!(f, "  linear solver: {e}")?;
        }
        for (k, it) in self.iterations.iter().enumerate() {
            writeln!(
                f,
                "  {k:3}: e {:.9e}  |g| {:.3e}  |d|inf {:.3e}  dec {:.3e}  alpha {:.3}  bt {}{}  lin {}it shift {:.1e}{}",
                it.energy,
                it.gradient_norm,
                it.step_norm,
                it.decrement,
                it.alpha,
                it.backtracks,
                match (it.steepest_descent, it.residual_step) {
                    (true, _) => " (sd)",
                    (_, true) => " (res)",
                    _ => "",
                },
                it.linear.iterations,
                it.linear.shift,
                if it.projected { "  projected" } else { "" }
            )?;
        }
        Ok(())
    }
}

/// The result of one time step.
#[derive(Debug, Clone, PartialEq)]
pub struct StepReport {
    /// Time at the end of the step.
    pub time: f64,
    /// Step size h.
    pub h: f64,
    /// `false` when an iterative solver inside the step did not converge
    /// (the state is then the last accepted iterate). Always `true` for
    /// explicit integrators.
    pub converged: bool,
    /// The Newton solve of an implicit step (`None` for explicit steps).
    pub newton: Option<NewtonReport>,
}

impl fmt::Display for StepReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(
            f,
            "step h = {:.3e} to t = {:.6} ({})",
            self.h,
            self.time,
            if self.converged {
                "converged"
            } else {
                "NOT converged"
            }
        )?;
        if let Some(n) = &self.newton {
            write!(f, "{n}")?;
        }
        Ok(())
    }
}

/// The result of a quasi-static solve: one Newton solve per load step.
#[derive(Debug, Clone, PartialEq)]
pub struct QuasiStaticReport {
    /// `true` when every load step converged.
    pub converged: bool,
    /// Load factor and Newton report of each load step, in order.
    pub load_steps: Vec<(f64, NewtonReport)>,
}

impl fmt::Display for QuasiStaticReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(
            f,
            "quasi-static: {} load steps ({})",
            self.load_steps.len(),
            if self.converged {
                "converged"
            } else {
                "NOT converged"
            }
        )?;
        for (s, r) in &self.load_steps {
            write!(f, "load {s:.3}: {r}")?;
        }
        Ok(())
    }
}
