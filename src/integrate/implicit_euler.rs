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
//! instead (the seed's particle-on-line, Baraff & Witkin 1997): then
//! e(x) = 1/(2h) (x − x_n)ᵀ M (x − x_n) + W(x), whose stationarity condition
//! is M (x_{n+1} − x_n)/h = f(x_{n+1}), and the stored velocity is ẋ_{n+1}.

use crate::assembly::Assembly;
use crate::error::Result;
use crate::integrator::{check_time_step, Integrator};
use crate::newton::{Newton, NewtonSettings, Objective};
use crate::projection::Projection;
use crate::report::StepReport;
use crate::system::System;
use faer::sparse::SparseColMatRef;

/// Which equation of motion [`ImplicitEuler`] integrates.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Dynamics {
    /// M ẍ = f: e(x) = 1/(2h²) ‖x − x_n − h v_n‖²_M + W(x).
    #[default]
    Newtonian,
    /// M ẋ = f (overdamped, first order): e(x) = 1/(2h) ‖x − x_n‖²_M + W(x).
    Overdamped,
}

/// The incremental potential e(x) = w/2 (x − x̂)ᵀ M (x − x̂) + W(x) of one
/// implicit Euler step over the free DOFs z (fixed DOFs held at their
/// targets), with w = 1/h² and x̂ = x_n + h v_n (Newtonian) or w = 1/h and
/// x̂ = x_n (overdamped).
pub struct IncrementalPotential<'a> {
    system: &'a System,
    assembly: &'a mut Assembly,
    x_hat: &'a [f64],
    weight: f64,
    h: f64,
    x: &'a mut [f64],
    g_full: &'a mut [f64],
}

impl<'a> IncrementalPotential<'a> {
    /// The potential with inertia weight `weight` (w above), target
    /// `x_hat` (3n entries) and step `h` (the scale of the step-norm
    /// criterion); `x` and `g_full` are 3n scratch buffers, and `x`'s fixed
    /// DOFs must already hold their targets.
    pub fn new(
        system: &'a System,
        assembly: &'a mut Assembly,
        x_hat: &'a [f64],
        weight: f64,
        h: f64,
        x: &'a mut [f64],
        g_full: &'a mut [f64],
    ) -> Self {
        Self {
            system,
            assembly,
            x_hat,
            weight,
            h,
            x,
            g_full,
        }
    }

    fn embed(&mut self, z: &[f64]) {
        for (&d, &zi) in self.assembly.free_dofs().iter().zip(z) {
            self.x[d] = zi;
        }
    }

    /// The full coordinates of the last evaluated point.
    pub fn positions(&self) -> &[f64] {
        self.x
    }
}

impl Objective for IncrementalPotential<'_> {
    fn dimension(&self) -> usize {
        self.assembly.free_dofs().len()
    }

    fn value(&mut self, z: &[f64]) -> f64 {
        self.embed(z);
        let masses = self.system.masses();
        let inertia: f64 = self
            .assembly
            .free_dofs()
            .iter()
            .map(|&d| {
                let dx = self.x[d] - self.x_hat[d];
                masses[d / 3] * dx * dx
            })
            .sum();
        0.5 * self.weight * inertia + self.system.energy(self.x)
    }

    fn gradient(&mut self, z: &[f64], g: &mut [f64]) {
        self.embed(z);
        self.assembly.gradient(self.system, self.x, self.g_full);
        let masses = self.system.masses();
        for (i, &d) in self.assembly.free_dofs().iter().enumerate() {
            g[i] = self.g_full[d] + masses[d / 3] * self.weight * (self.x[d] - self.x_hat[d]);
        }
    }

    fn gradient_hessian(
        &mut self,
        z: &[f64],
        g: &mut [f64],
        projection: Projection,
    ) -> Result<SparseColMatRef<'_, usize, f64>> {
        self.embed(z);
        self.assembly
            .gradient_hessian(self.system, self.x, self.g_full, projection)?;
        let w = self.weight;
        let masses = self.system.masses();
        for (i, &d) in self.assembly.free_dofs().iter().enumerate() {
            g[i] = self.g_full[d] + masses[d / 3] * w * (self.x[d] - self.x_hat[d]);
        }
        self.assembly.add_diagonal(|d| masses[d / 3] * w);
        Ok(self.assembly.hessian())
    }

    fn step_scale(&self) -> f64 {
        self.h
    }
}

/// Variational implicit Euler (see the [module docs](self)).
///
/// ```
/// use ergon::prelude::*;
/// use ergon::{implicit_euler::ImplicitEuler, integrator::Integrator, System};
///
/// let mut sys = System::new();
/// sys.add_particles(&[Vector3::zeros()], 2.0)?;
/// sys.set_gravity(Vector3::new(0.0, 0.0, -10.0));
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
    /// The equation of motion (default [`Dynamics::Newtonian`]).
    pub dynamics: Dynamics,
    assembly: Option<Assembly>,
    x_prev: Vec<f64>,
    x_hat: Vec<f64>,
    x: Vec<f64>,
    g_full: Vec<f64>,
    z: Vec<f64>,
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
            assembly: None,
            x_prev: Vec::new(),
            x_hat: Vec::new(),
            x: Vec::new(),
            g_full: Vec::new(),
            z: Vec::new(),
        }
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
        let assembly = Assembly::current(&mut self.assembly, system)?;
        let n = system.num_dofs();
        for v in [
            &mut self.x_prev,
            &mut self.x_hat,
            &mut self.x,
            &mut self.g_full,
        ] {
            v.resize(n, 0.0);
        }
        self.x_prev.copy_from_slice(system.positions());
        for d in 0..n {
            self.x_hat[d] = match self.dynamics {
                Dynamics::Newtonian => self.x_prev[d] + h * system.velocities()[d],
                Dynamics::Overdamped => self.x_prev[d],
            };
            self.x[d] = if system.fixed()[d] {
                system.targets()[d]
            } else {
                self.x_hat[d]
            };
        }
        self.z.clear();
        self.z
            .extend(assembly.free_dofs().iter().map(|&d| self.x_hat[d]));
        let mut ip = IncrementalPotential::new(
            system,
            assembly,
            &self.x_hat,
            match self.dynamics {
                Dynamics::Newtonian => 1.0 / (h * h),
                Dynamics::Overdamped => 1.0 / h,
            },
            h,
            &mut self.x,
            &mut self.g_full,
        );
        if !ip.value(&self.z).is_finite() {
            // x̂ is inadmissible (inverted, through a barrier): start at x_n.
            for (zi, &d) in self.z.iter_mut().zip(ip.assembly.free_dofs()) {
                *zi = self.x_prev[d];
            }
        }
        let report = self.newton.minimize(&mut ip, &mut self.z)?;
        // Write back the last accepted iterate.
        let free = self.assembly.as_ref().expect("built above").free_dofs();
        for (&d, &zi) in free.iter().zip(&self.z) {
            self.x[d] = zi;
        }
        let (x, v) = system.state_mut();
        for d in 0..n {
            x[d] = self.x[d];
            v[d] = (self.x[d] - self.x_prev[d]) / h;
        }
        system.set_time(system.time() + h);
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
