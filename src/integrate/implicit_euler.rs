//! The variational implicit Euler step.
//!
//! x_{n+1} = argmin e(x),  e(x) = 1/(2h²) (x − x̂)ᵀ M (x − x̂) + W(x),
//! x̂ = x_n + h v_n,  then v_{n+1} = (x_{n+1} − x_n) / h.
//!
//! The stationarity condition M (x − x̂)/h² = −∇W(x) is exactly backward
//! Euler, M (v_{n+1} − v_n)/h = f(x_{n+1}); minimizing e instead of solving
//! it makes the step robust (any descent method with a line search
//! converges) and lets W be any sum of energies. Fixed DOFs are set to their
//! targets and eliminated; the minimization is [`Newton`] over the free
//! DOFs, started from x̂ (or from x_n when x̂ is inadmissible, e.g. inverted).
//!
//! [`Dynamics::Overdamped`] integrates the first-order system M ẋ = f
//! instead (the lecture's particle-on-line, Baraff & Witkin 1997): then
//! e(x) = 1/(2h) (x − x_n)ᵀ M (x − x_n) + W(x), whose stationarity condition
//! is M (x_{n+1} − x_n)/h = f(x_{n+1}), and the stored velocity is ẋ_{n+1}.

use crate::error::Result;
pub use crate::integrate::potential::IncrementalPotential;
use crate::integrate::potential::Start;
pub use crate::integrator::Dynamics;
use crate::integrator::{Integrator, check_time_step};
use crate::newton::{Newton, NewtonSettings, Objective};
use crate::report::StepReport;
use crate::system::System;

/// Variational implicit Euler (see the [module docs](self)).
///
/// ```
/// use ergon::prelude::*;
/// use ergon::{implicit_euler::ImplicitEuler, integrator::Integrator, System};
///
/// let mut sys = System::new();
/// sys.add_particles(&[Vector3::zeros()], 2.0)?;
/// sys.set_gravity(Vector3::new(0.0, 0.0, -10.0))?;
/// let mut euler = ImplicitEuler::default();
/// let report = euler.step(&mut sys, 0.1)?;
/// assert!(report.converged);
/// // Free fall: v₁ = h g, x₁ = h² g (backward Euler).
/// assert!((sys.velocity(0).z + 1.0).abs() < 1e-9);
/// assert!((sys.position(0).z + 0.1).abs() < 1e-9);
/// # Ok::<(), ergon::Error>(())
/// ```
pub struct ImplicitEuler {
    /// The Newton solver (settings, linear solver, workspace).
    pub newton: Newton,
    dynamics: Dynamics,
    potential: IncrementalPotential,
}

impl std::fmt::Debug for ImplicitEuler {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ImplicitEuler")
            .field("newton", &self.newton)
            .field("dynamics", &self.dynamics)
            .finish()
    }
}

impl Default for ImplicitEuler {
    fn default() -> Self {
        Self::new(Newton::default())
    }
}

impl ImplicitEuler {
    /// Implicit Euler with the given Newton solver.
    pub fn new(newton: Newton) -> Self {
        Self {
            newton,
            dynamics: Dynamics::Newtonian,
            potential: IncrementalPotential::new(),
        }
    }

    /// The same integrator for the equation of motion `dynamics` (default
    /// [`Dynamics::Newtonian`]), as [`RungeKutta::with_dynamics`](crate::explicit::RungeKutta::with_dynamics).
    pub fn with_dynamics(mut self, dynamics: Dynamics) -> Self {
        self.dynamics = dynamics;
        self
    }

    /// The equation of motion.
    pub fn dynamics(&self) -> Dynamics {
        self.dynamics
    }

    /// Implicit Euler with Newton settings `settings` and sparse Cholesky.
    pub fn with_settings(settings: NewtonSettings) -> Self {
        Self::new(Newton::new(settings))
    }
}

impl Integrator for ImplicitEuler {
    fn name(&self) -> &str {
        "implicit Euler"
    }

    fn step(&mut self, system: &mut System, h: f64) -> Result<StepReport> {
        check_time_step(h)?;
        system.validate(true)?;
        let pot = &mut self.potential;
        pot.begin_step(system, h, self.dynamics, Start::Prediction)?;
        let (mut objective, z) = pot.objective(system);
        let start_admissible = objective.value(z).is_finite();
        if !start_admissible {
            // x̂ is inadmissible (inverted, through a barrier): start at x_n.
            pot.restart_at_current();
        }
        let (mut objective, z) = pot.objective(system);
        let report = self.newton.minimize(&mut objective, z)?;
        // Write back the last accepted iterate.
        pot.finish_step(system, h);
        let step = StepReport {
            time: system.time(),
            h,
            converged: report.converged,
            newton: Some(report),
        };
        log::debug!("implicit Euler: {step}");
        if !step.converged {
            log::warn!("implicit Euler step to t = {} did not converge", step.time);
        }
        Ok(step)
    }
}
