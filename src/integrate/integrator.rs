//! The time-integrator interface shared by implicit and explicit schemes.
//!
//! An integrator reads and writes a [`System`] through its public state
//! accessors and evaluates forces with [`System::gradient`] (f = −∇W,
//! parallel and deterministic) or, when it needs Hessians, with its own
//! [`crate::assembly::Assembly`]. The implicit schemes in ergon are
//! [`crate::implicit_euler::ImplicitEuler`] (Newton on the incremental
//! potential) and, for statics, [`crate::quasi_static::QuasiStatic`].
//!
//! A minimal explicit scheme (symplectic Euler, v ← v + h M⁻¹f(x),
//! x ← x + h v, fixed DOFs moved to their targets) shows the pattern:
//!
//! ```
//! use ergon::prelude::*;
//! use ergon::integrator::{check_time_step, Integrator};
//! use ergon::report::StepReport;
//! use ergon::System;
//!
//! struct SymplecticEuler { grad: Vec<f64> }
//!
//! impl Integrator for SymplecticEuler {
//!     fn name(&self) -> &str { "symplectic Euler" }
//!     fn step(&mut self, sys: &mut System, h: f64) -> Result<StepReport> {
//!         check_time_step(h)?;
//!         sys.validate(true)?;
//!         self.grad.resize(sys.num_dofs(), 0.0);
//!         sys.gradient(sys.positions(), &mut self.grad)?;
//!         let masses = sys.masses().to_vec();
//!         let (fixed, targets) = (sys.fixed().to_vec(), sys.targets().to_vec());
//!         let (x, v) = sys.state_mut();
//!         for d in 0..x.len() {
//!             if fixed[d] {
//!                 v[d] = (targets[d] - x[d]) / h;
//!                 x[d] = targets[d];
//!             } else {
//!                 v[d] -= h * self.grad[d] / masses[d / 3];
//!                 x[d] += h * v[d];
//!             }
//!         }
//!         sys.set_time(sys.time() + h);
//!         Ok(StepReport { time: sys.time(), h, converged: true, newton: None })
//!     }
//! }
//!
//! let mut sys = System::new();
//! sys.add_particles(&[Vector3::zeros()], 1.0)?;
//! sys.set_gravity(Vector3::new(0.0, 0.0, -10.0))?;
//! let mut euler = SymplecticEuler { grad: Vec::new() };
//! euler.step(&mut sys, 0.1)?;
//! assert!((sys.velocity(0).z + 1.0).abs() < 1e-12);
//! assert!((sys.position(0).z + 0.1).abs() < 1e-12);
//! # Ok::<(), ergon::Error>(())
//! ```

use crate::error::{Error, Result};
use crate::report::StepReport;
use crate::system::System;

/// Advances a [`System`] by one time step.
///
/// An integrator owns its reusable state (assembly, factorizations,
/// buffers) and takes the system by `&mut` for the step: it reads positions,
/// velocities, masses, forces and targets, and writes back positions,
/// velocities and time (`t += h`). Fixed DOFs end the step at their targets.
/// A non-converged inner solve is reported (`converged = false`), never a
/// panic; an invalid state (non-finite values, inadmissible energy) is an
/// [`Error`] with the system left unchanged.
pub trait Integrator {
    /// Short name for reports.
    fn name(&self) -> &str;

    /// Advances `system` from t to t + h.
    fn step(&mut self, system: &mut System, h: f64) -> Result<StepReport>;
}

/// Which equation of motion [`ImplicitEuler`](crate::implicit_euler::ImplicitEuler) and
/// the explicit [`RungeKutta`](crate::explicit::RungeKutta) integrates.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Dynamics {
    /// M ẍ = f: e(x) = 1/(2h²) ‖x − x_n − h v_n‖²_M + W(x).
    #[default]
    Newtonian,
    /// M ẋ = f (overdamped, first order): e(x) = 1/(2h) ‖x − x_n‖²_M + W(x).
    Overdamped,
}

/// Checks a time step: finite, > 0, and large enough that 1/h² (the
/// inertia scale of implicit schemes) is finite, i.e. h ≳ 10⁻¹⁵⁴
/// ([`Error::InvalidParameter`] named `"h"`).
pub fn check_time_step(h: f64) -> Result<()> {
    if h.is_finite() && h > 0.0 && (1.0 / (h * h)).is_finite() {
        Ok(())
    } else {
        Err(Error::InvalidParameter {
            name: "h",
            value: h,
            reason: "time step must be finite and > 0",
        })
    }
}
