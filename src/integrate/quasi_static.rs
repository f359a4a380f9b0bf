//! Quasi-static equilibrium: minimize W(x) = W_int(x) − f_ext·x without
//! inertia, with the same Newton machinery, optionally in load steps.

use crate::error::Result;
use crate::integrate::potential::IncrementalPotential;
use crate::newton::{Newton, NewtonSettings};
use crate::report::QuasiStaticReport;
use crate::system::System;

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
    potential: IncrementalPotential,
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
            potential: IncrementalPotential::new(),
        }
    }

    /// A quasi-static solver with Newton settings `settings`.
    pub fn with_settings(settings: NewtonSettings) -> Self {
        Self::new(Newton::new(settings))
    }

    /// Solves for static equilibrium from the current positions.
    pub fn solve(&mut self, system: &mut System) -> Result<QuasiStaticReport> {
        system.validate(false)?;
        let steps = self.load_steps.max(1);
        // Earlier load steps write positions; a later failure restores them.
        let start = if steps > 1 {
            system.positions().to_vec()
        } else {
            Vec::new()
        };
        let mut report = QuasiStaticReport {
            converged: true,
            load_steps: Vec::with_capacity(steps),
        };
        for k in 1..=steps {
            let s = k as f64 / steps as f64;
            let pot = &mut self.potential;
            pot.begin_static(system, s, k == 1)?;
            let (mut objective, z) = pot.objective(system);
            let r = match self.newton.minimize(&mut objective, z) {
                Ok(r) => r,
                Err(e) => {
                    // The rule of every integrator: an error leaves the
                    // system as it was before the call (load step 1 has not
                    // written it yet).
                    if k > 1 {
                        system.positions_mut().copy_from_slice(&start);
                    }
                    return Err(e.in_context(format_args!(
                        "quasi-static load step {k}/{steps} (load factor {s})"
                    )));
                }
            };
            log::debug!("quasi-static load step {k}/{steps} (factor {s}): {r}");
            pot.finish_static(system);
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
