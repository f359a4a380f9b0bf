//! Quasi-static equilibrium: minimize W(x) = W_int(x) − f_ext·x without
//! inertia, with the same Newton machinery, optionally in load steps.

use crate::assembly::Assembly;
use crate::error::Result;
use crate::newton::{Newton, NewtonSettings, Objective};
use crate::projection::Projection;
use crate::report::QuasiStaticReport;
use crate::system::System;
use faer::sparse::SparseColMatRef;

/// W_int(x) − s f_ext·x over the free DOFs, for a load factor s ∈ (0, 1].
pub struct StaticPotential<'a> {
    system: &'a System,
    assembly: &'a mut Assembly,
    load: f64,
    x: &'a mut [f64],
    g_full: &'a mut [f64],
}

impl<'a> StaticPotential<'a> {
    /// The potential at load factor `load`; `x` (3n, fixed DOFs already at
    /// their prescribed values) and `g_full` (3n) are scratch buffers.
    pub fn new(
        system: &'a System,
        assembly: &'a mut Assembly,
        load: f64,
        x: &'a mut [f64],
        g_full: &'a mut [f64],
    ) -> Self {
        Self {
            system,
            assembly,
            load,
            x,
            g_full,
        }
    }

    fn embed(&mut self, z: &[f64]) {
        for (&d, &zi) in self.assembly.free_dofs().iter().zip(z) {
            self.x[d] = zi;
        }
    }
}

impl Objective for StaticPotential<'_> {
    fn dimension(&self) -> usize {
        self.assembly.free_dofs().len()
    }

    fn value(&mut self, z: &[f64]) -> f64 {
        self.embed(z);
        let internal: f64 = self.system.terms().iter().map(|t| t.value(self.x)).sum();
        internal + self.load * self.system.external_energy(self.x)
    }

    fn gradient(&mut self, z: &[f64], g: &mut [f64]) {
        self.embed(z);
        self.assembly.gradient(self.system, self.x, self.g_full);
        for (i, &d) in self.assembly.free_dofs().iter().enumerate() {
            g[i] = self.g_full[d] + (1.0 - self.load) * self.system.external_force(d);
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
        for (i, &d) in self.assembly.free_dofs().iter().enumerate() {
            // g_full = ∇W_int − f_ext; scale the external part by s.
            g[i] = self.g_full[d] + (1.0 - self.load) * self.system.external_force(d);
        }
        Ok(self.assembly.hessian())
    }
}

/// Quasi-static solver (see the [module docs](self)).
///
/// With `load_steps` = L > 1, the external forces are scaled by s = k/L and
/// the fixed DOFs move linearly from their current values to their targets,
/// for k = 1..L; each load step starts from the previous equilibrium. The
/// system's positions are updated to the last accepted iterate (velocities
/// and time are not touched). An unconverged load step ends the solve with
/// `converged = false` at that iterate; an error (an inadmissible state, a
/// non-finite objective) restores the positions to those before the call,
/// as for every [`crate::integrator::Integrator`], and names the load step
/// and its load factor.
pub struct QuasiStatic {
    /// The Newton solver.
    pub newton: Newton,
    /// Number of load steps L ≥ 1 (default 1).
    pub load_steps: usize,
    assembly: Option<Assembly>,
    x0: Vec<f64>,
    x: Vec<f64>,
    g_full: Vec<f64>,
    z: Vec<f64>,
}

impl std::fmt::Debug for QuasiStatic {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("QuasiStatic")
            .field("newton", &self.newton)
            .field("load_steps", &self.load_steps)
            .finish()
    }
}

impl Default for QuasiStatic {
    fn default() -> Self {
        Self::new(Newton::default())
    }
}

impl QuasiStatic {
    /// A quasi-static solver with one load step.
    pub fn new(newton: Newton) -> Self {
        Self {
            newton,
            load_steps: 1,
            assembly: None,
            x0: Vec::new(),
            x: Vec::new(),
            g_full: Vec::new(),
            z: Vec::new(),
        }
    }

    /// A quasi-static solver with Newton settings `settings`.
    pub fn with_settings(settings: NewtonSettings) -> Self {
        Self::new(Newton::new(settings))
    }

    /// Solves for static equilibrium from the current positions.
    pub fn solve(&mut self, system: &mut System) -> Result<QuasiStaticReport> {
        system.validate(false)?;
        Assembly::current(&mut self.assembly, system)?;
        let n = system.num_dofs();
        self.x0.clear();
        self.x0.extend_from_slice(system.positions());
        self.x.clear();
        self.x.extend_from_slice(system.positions());
        self.g_full.resize(n, 0.0);
        let steps = self.load_steps.max(1);
        let mut report = QuasiStaticReport {
            converged: true,
            load_steps: Vec::with_capacity(steps),
        };
        for k in 1..=steps {
            let s = k as f64 / steps as f64;
            for d in 0..n {
                if system.fixed()[d] {
                    self.x[d] = self.x0[d] + s * (system.targets()[d] - self.x0[d]);
                }
            }
            let assembly = self.assembly.as_mut().expect("built above");
            self.z.clear();
            self.z
                .extend(assembly.free_dofs().iter().map(|&d| self.x[d]));
            let mut pot = StaticPotential::new(system, assembly, s, &mut self.x, &mut self.g_full);
            let r = match self.newton.minimize(&mut pot, &mut self.z) {
                Ok(r) => r,
                Err(e) => {
                    // The rule of every integrator: an error leaves the
                    // system as it was before the call.
                    system.positions_mut().copy_from_slice(&self.x0);
                    return Err(e.in_context(format_args!(
                        "quasi-static load step {k}/{steps} (load factor {s})"
                    )));
                }
            };
            log::debug!("quasi-static load step {k}/{steps} (factor {s}): {r}");
            let assembly = self.assembly.as_ref().expect("built above");
            for (&d, &zi) in assembly.free_dofs().iter().zip(&self.z) {
                self.x[d] = zi;
            }
            system.positions_mut().copy_from_slice(&self.x);
            let ok = r.converged;
            report.load_steps.push((s, r));
            if !ok {
                report.converged = false;
                break;
            }
        }
        Ok(report)
    }
}
