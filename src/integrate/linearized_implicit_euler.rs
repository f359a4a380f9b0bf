//! Linearized implicit (backward) Euler: one Newton step of the implicit
//! system per time step (Baraff & Witkin, "Large steps in cloth
//! simulation", SIGGRAPH 1998), the classic baseline next to the fully
//! converged [`ImplicitEuler`](crate::implicit_euler::ImplicitEuler).
//!
//! Linearizing f(x_n + Δx) ≈ f_n − K Δx (K = ∇²W(x_n)) with
//! Δx = h v_{n+1} turns backward Euler into one linear solve,
//!
//! (M + h² K) v_{n+1} = M v_n + h f_n,  x_{n+1} = x_n + h v_{n+1},
//!
//! which is exactly one full Newton step on the incremental potential
//! e(x) = 1/(2h²)‖x − x_n − h v_n‖²_M + W(x) started at x_n (no line
//! search). It is stable for large steps on mildly nonlinear problems but,
//! unlike the converged minimization, gives no energy-decrease guarantee.
//! K is used as is by default ([`Projection::None`]; the Cholesky solver
//! shifts it when M + h²K is indefinite); per-element projection can be
//! chosen instead.

use crate::error::{Error, Result};
use crate::integrate::potential::{IncrementalPotential, Start};
use crate::integrator::{Dynamics, Integrator, check_time_step};
use crate::linear_solver::{Cholesky, LinearSolver};
use crate::newton::Objective;
use crate::projection::Projection;
use crate::report::StepReport;
use crate::system::System;

/// One Newton step of backward Euler per time step (see the
/// [module docs](self)).
pub struct LinearizedImplicitEuler {
    /// Element Hessian projection (default [`Projection::None`]).
    pub projection: Projection,
    solver: Box<dyn LinearSolver>,
    potential: IncrementalPotential,
    g: Vec<f64>,
    d: Vec<f64>,
}

impl std::fmt::Debug for LinearizedImplicitEuler {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("LinearizedImplicitEuler")
            .field("projection", &self.projection)
            .field("solver", &self.solver.name())
            .finish()
    }
}

impl Default for LinearizedImplicitEuler {
    fn default() -> Self {
        Self::new(Box::new(Cholesky::new()))
    }
}

impl LinearizedImplicitEuler {
    /// The integrator with linear solver `solver`.
    pub fn new(solver: Box<dyn LinearSolver>) -> Self {
        Self {
            projection: Projection::None,
            solver,
            potential: IncrementalPotential::new(),
            g: Vec::new(),
            d: Vec::new(),
        }
    }
}

impl Integrator for LinearizedImplicitEuler {
    fn name(&self) -> &str {
        "linearized implicit Euler"
    }

    fn step(&mut self, system: &mut System, h: f64) -> Result<StepReport> {
        check_time_step(h)?;
        system.validate(true)?;
        // Linearize at x_n (free DOFs), fixed DOFs at their targets.
        let pot = &mut self.potential;
        pot.begin_step(system, h, Dynamics::Newtonian, Start::Current)?;
        let (mut ip, z) = pot.objective(system);
        let m = z.len();
        self.g.resize(m, 0.0);
        self.d.resize(m, 0.0);
        let hessian = ip.gradient_hessian(z, &mut self.g, self.projection)?;
        if !self.g.iter().all(|g| g.is_finite()) {
            return Err(Error::Inadmissible(
                "the energy gradient at x_n is not finite".into(),
            ));
        }
        self.g.iter_mut().for_each(|g| *g = -*g);
        let info = self.solver.solve(hessian, &self.g, &mut self.d)?;
        for (zi, di) in z.iter_mut().zip(&self.d) {
            *zi += di;
        }
        let energy = ip.value(z);
        if !z.iter().all(|z| z.is_finite()) {
            return Err(Error::NonFinite(format!(
                "state after a linearized implicit Euler step of h = {h:e}"
            )));
        }
        if !energy.is_finite() {
            return Err(Error::Inadmissible(format!(
                "the linearized step of h = {h:e} reached a state of infinite energy \
                 (an element inverted or a barrier was crossed)"
            )));
        }
        pot.finish_step(system, h);
        log::debug!("linearized implicit Euler: h = {h:e}, linear solve {info:?}");
        Ok(StepReport {
            time: system.time(),
            h,
            converged: info.converged,
            newton: None,
        })
    }
}
