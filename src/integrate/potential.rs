//! The one incremental potential of the implicit integrators and statics.
//!
//! e(x) = w/2 (x − x̂)ᵀ M (x − x̂) + W_int(x) − s f_ext·x over the free DOFs
//! z (fixed DOFs held at their targets), with
//!
//! | integrator | w | x̂ | s |
//! |---|---|---|---|
//! | [`ImplicitEuler`](crate::implicit_euler::ImplicitEuler), Newtonian | 1/h² | x_n + h v_n | 1 |
//! | [`ImplicitEuler`](crate::implicit_euler::ImplicitEuler), overdamped | 1/h | x_n | 1 |
//! | [`LinearizedImplicitEuler`](crate::linearized_implicit_euler::LinearizedImplicitEuler) | 1/h² | x_n + h v_n | 1 |
//! | [`QuasiStatic`](crate::quasi_static::QuasiStatic), load step | 0 | — | k/L |
//!
//! [`IncrementalPotential`] owns the evaluator (an [`Assembly`], rebuilt
//! when the system's [revision](System::revision) changes) and every buffer:
//! the full coordinates, x_n, x̂, the full gradient and the free unknowns z.
//! An integrator prepares it ([`begin_step`](IncrementalPotential::begin_step)
//! or [`begin_static`](IncrementalPotential::begin_static)), minimizes
//! [`objective`](IncrementalPotential::objective) over
//! [`unknowns`](IncrementalPotential::objective), and writes the result back
//! ([`finish_step`](IncrementalPotential::finish_step) or
//! [`finish_static`](IncrementalPotential::finish_static)).

use crate::assembly::Assembly;
use crate::error::Result;
use crate::integrator::Dynamics;
use crate::newton::Objective;
use crate::projection::Projection;
use crate::system::System;
use faer::sparse::SparseColMatRef;

/// Where the free DOFs start a dynamic step.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Start {
    /// At the inertial prediction x̂.
    Prediction,
    /// At the current positions x_n.
    Current,
}

/// The incremental potential with its evaluator and buffers (see the
/// [module docs](self)).
#[derive(Debug, Default)]
pub struct IncrementalPotential {
    evaluator: Option<Assembly>,
    x_prev: Vec<f64>,
    x_hat: Vec<f64>,
    x: Vec<f64>,
    g_full: Vec<f64>,
    z: Vec<f64>,
    weight: f64,
    load: f64,
    h: f64,
}

/// [`IncrementalPotential`] bound to its [`System`]: the [`Objective`]
/// Newton minimizes over the free DOFs.
pub struct BoundPotential<'a> {
    system: &'a System,
    assembly: &'a mut Assembly,
    x_hat: &'a [f64],
    x: &'a mut [f64],
    g_full: &'a mut [f64],
    weight: f64,
    load: f64,
    h: f64,
}

impl IncrementalPotential {
    /// An empty potential (buffers and evaluator are built on first use).
    pub fn new() -> Self {
        Self::default()
    }

    fn prepare(&mut self, system: &System) -> Result<()> {
        Assembly::current(&mut self.evaluator, system)?;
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
        Ok(())
    }

    /// Prepares one time step of size `h` of `dynamics` from the system's
    /// state: x̂ and w as in the [module docs](self), fixed DOFs at their
    /// targets, the free ones at `start`.
    pub fn begin_step(
        &mut self,
        system: &System,
        h: f64,
        dynamics: Dynamics,
        start: Start,
    ) -> Result<()> {
        self.prepare(system)?;
        let (fixed, targets, v) = (system.fixed(), system.targets(), system.velocities());
        for d in 0..system.num_dofs() {
            self.x_hat[d] = match dynamics {
                Dynamics::Newtonian => self.x_prev[d] + h * v[d],
                Dynamics::Overdamped => self.x_prev[d],
            };
            self.x[d] = if fixed[d] {
                targets[d]
            } else {
                match start {
                    Start::Prediction => self.x_hat[d],
                    Start::Current => self.x_prev[d],
                }
            };
        }
        self.weight = match dynamics {
            Dynamics::Newtonian => 1.0 / (h * h),
            Dynamics::Overdamped => 1.0 / h,
        };
        self.load = 1.0;
        self.h = h;
        self.gather();
        Ok(())
    }

    /// Prepares a load step of [`QuasiStatic`](crate::quasi_static::QuasiStatic):
    /// no inertia, external forces scaled by `load`, fixed DOFs at
    /// `x₀ + load (target − x₀)` where x₀ is the system's positions when
    /// `first` (the start of the load path) and the free DOFs continue from
    /// the previous load step otherwise.
    pub fn begin_static(&mut self, system: &System, load: f64, first: bool) -> Result<()> {
        if first {
            self.prepare(system)?;
            self.x.copy_from_slice(system.positions());
        }
        let (fixed, targets) = (system.fixed(), system.targets());
        for d in 0..system.num_dofs() {
            if fixed[d] {
                self.x[d] = self.x_prev[d] + load * (targets[d] - self.x_prev[d]);
            }
        }
        self.weight = 0.0;
        self.load = load;
        self.h = 1.0;
        self.gather();
        Ok(())
    }

    /// z ← the free DOFs of the full coordinates.
    fn gather(&mut self) {
        let free = self
            .evaluator
            .as_ref()
            .expect("built by prepare")
            .free_dofs();
        self.z.clear();
        self.z.extend(free.iter().map(|&d| self.x[d]));
    }

    /// Restarts the free unknowns at x_n (e.g. when x̂ is inadmissible).
    pub fn restart_at_current(&mut self) {
        let free = self
            .evaluator
            .as_ref()
            .expect("begin_step or begin_static first")
            .free_dofs();
        for (zi, &d) in self.z.iter_mut().zip(free) {
            *zi = self.x_prev[d];
        }
    }

    /// The objective over the free DOFs and the unknowns z to minimize it
    /// over (z starts where `begin_*` put it).
    pub fn objective<'a>(
        &'a mut self,
        system: &'a System,
    ) -> (BoundPotential<'a>, &'a mut Vec<f64>) {
        let assembly = self
            .evaluator
            .as_mut()
            .expect("begin_step or begin_static first");
        (
            BoundPotential {
                system,
                assembly,
                x_hat: &self.x_hat,
                x: &mut self.x,
                g_full: &mut self.g_full,
                weight: self.weight,
                load: self.load,
                h: self.h,
            },
            &mut self.z,
        )
    }

    /// Full coordinates ← z (free DOFs; fixed ones stay at their targets).
    fn scatter(&mut self) {
        let free = self
            .evaluator
            .as_ref()
            .expect("built by prepare")
            .free_dofs();
        for (&d, &zi) in free.iter().zip(&self.z) {
            self.x[d] = zi;
        }
    }

    /// The free unknowns z.
    pub fn unknowns(&self) -> &[f64] {
        &self.z
    }

    /// The free unknowns z, for a minimizer that iterates on them itself
    /// (e.g. [`Vbd`](crate::integrate::vbd::Vbd)) before
    /// [`finish_step`](Self::finish_step).
    pub fn unknowns_mut(&mut self) -> &mut [f64] {
        &mut self.z
    }

    /// The inertial prediction x̂ of the prepared step (all DOFs).
    pub fn prediction(&self) -> &[f64] {
        &self.x_hat
    }

    /// The inertia weight w of the prepared step (1/h², 1/h, or 0 for statics).
    pub fn weight(&self) -> f64 {
        self.weight
    }

    /// Ends a time step of size `h`: positions ← the full coordinates of z,
    /// velocities ← (x − x_n)/h, t ← t + h.
    pub fn finish_step(&mut self, system: &mut System, h: f64) {
        self.scatter();
        let (x, v) = system.state_mut();
        for d in 0..x.len() {
            x[d] = self.x[d];
            v[d] = (self.x[d] - self.x_prev[d]) / h;
        }
        system.set_time(system.time() + h);
    }

    /// Ends a load step: positions ← the full coordinates of z.
    pub fn finish_static(&mut self, system: &mut System) {
        self.scatter();
        system.positions_mut().copy_from_slice(&self.x);
    }
}

impl BoundPotential<'_> {
    fn embed(&mut self, z: &[f64]) {
        for (&d, &zi) in self.assembly.free_dofs().iter().zip(z) {
            self.x[d] = zi;
        }
    }

    /// g = ∇e over the free DOFs, from the full ∇W in `g_full`.
    fn reduce_gradient(&self, g: &mut [f64]) {
        let masses = self.system.masses();
        let (w, s) = (self.weight, self.load);
        for (i, &d) in self.assembly.free_dofs().iter().enumerate() {
            let mut gi = self.g_full[d];
            if s != 1.0 {
                // g_full = ∇W_int − f_ext; scale the external part by s.
                gi += (1.0 - s) * self.system.external_force(d);
            }
            if w != 0.0 {
                gi += masses[d / 3] * w * (self.x[d] - self.x_hat[d]);
            }
            g[i] = gi;
        }
    }

    /// The full coordinates of the last evaluated point.
    pub fn positions(&self) -> &[f64] {
        self.x
    }
}

impl Objective for BoundPotential<'_> {
    fn dimension(&self) -> usize {
        self.assembly.free_dofs().len()
    }

    fn value(&mut self, z: &[f64]) -> f64 {
        self.embed(z);
        let potential = if self.load == 1.0 {
            self.system.energy(self.x)
        } else {
            let internal: f64 = self.system.terms().iter().map(|t| t.value(self.x)).sum();
            internal + self.load * self.system.external_energy(self.x)
        };
        if self.weight == 0.0 {
            return potential;
        }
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
        0.5 * self.weight * inertia + potential
    }

    fn gradient(&mut self, z: &[f64], g: &mut [f64]) {
        self.embed(z);
        self.assembly.gradient(self.system, self.x, self.g_full);
        self.reduce_gradient(g);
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
        self.reduce_gradient(g);
        if self.weight != 0.0 {
            let (w, masses) = (self.weight, self.system.masses());
            self.assembly.add_diagonal(|d| masses[d / 3] * w);
        }
        Ok(self.assembly.hessian())
    }

    fn step_scale(&self) -> f64 {
        self.h
    }

    fn locate_non_finite(&mut self, z: &[f64]) -> Option<String> {
        self.embed(z);
        self.system.locate_non_finite(self.x)
    }
}
