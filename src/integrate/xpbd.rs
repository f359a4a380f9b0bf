//! Extended position-based dynamics (Macklin, Müller, Chentanez,
//! "XPBD: Position-Based Simulation of Compliant Constrained Dynamics",
//! MIG 2016), with substepping (Macklin et al., "Small Steps in Physics
//! Simulation", SCA 2019).
//!
//! Per substep of length hₛ = h/n:
//!
//! 1. predict: v ← v + hₛ M⁻¹ f_ext, x ← x + hₛ v (free DOFs; fixed DOFs
//!    move linearly to their targets over the step);
//! 2. λ ← 0, then `iterations` Gauss–Seidel sweeps over every constraint j
//!    in insertion order: with α̃ = αⱼ/hₛ²,
//!    Δλ = (−Cⱼ(x) − α̃ λⱼ) / (Σ_d w_d (∂Cⱼ/∂x_d)² + α̃),
//!    x_d ← x_d + w_d ∂Cⱼ/∂x_d Δλ, λⱼ ← λⱼ + Δλ
//!    (w_d = 1/m on free DOFs, 0 on fixed ones; an inequality constraint
//!    C ≥ 0 is skipped while satisfied and keeps λ ≥ 0);
//! 3. v ← (x − x_prev)/hₛ.
//!
//! External forces (gravity, per-vertex forces) come from the
//! [`System`]; its energy terms are NOT used: XPBD projects the
//! [`Constraint`]s added to the integrator (the built-in stencils are both
//! energies and constraints, so the same values can be added to both).
//! The loop order is deterministic (sets in insertion order, constraints in
//! index order).
//!
//! Convergence is reported honestly: after the sweeps of each substep the
//! residual of the XPBD equations, max |Cⱼ(x) + α̃ⱼ λⱼ|, is measured, and a
//! step is `converged` when the largest over its substeps is within
//! [`Xpbd::with_tolerance`] (default 10⁻⁶); [`Xpbd::last_residual`] gives
//! the value.

use crate::constraint::{Constraint, ConstraintKind};
use crate::error::{Error, Result};
use crate::integrator::{Integrator, check_time_step};
use crate::report::StepReport;
use crate::system::System;
use crate::term::gather_vertices;
use nalgebra::Vector3;

/// A set of constraints of one type with their vertex indices, seen by the
/// XPBD loop. Object safe; implemented by [`Constraints`].
pub trait ConstraintSet: Send + Sync {
    /// Name for error messages.
    fn name(&self) -> &str;
    /// Number of constraints.
    fn len(&self) -> usize;
    /// `true` when empty.
    fn is_empty(&self) -> bool {
        self.len() == 0
    }
    /// Checks the vertex indices against `num_vertices`.
    fn validate(&self, num_vertices: usize) -> Result<()>;
    /// Sets every Lagrange multiplier to 0.
    fn reset(&mut self);
    /// One Gauss–Seidel sweep over the set, in index order, updating `x`
    /// in place; returns max |C| over the equality constraints before
    /// projection.
    fn project(&mut self, x: &mut [f64], inv_mass: &[f64], h: f64) -> f64;
    /// The residual of the XPBD equations at `x` with the current
    /// multipliers, for substep length `h`: max over the set of
    /// |Cⱼ(x) + α̃ⱼ λⱼ| (α̃ = αⱼ/h²) for equality constraints and of the
    /// violation max(0, −Cⱼ(x)) for inequality ones; +∞ when a constraint
    /// is not finite at `x`. 0 for an empty set.
    fn residual(&self, x: &[f64], h: f64) -> f64;
}

/// Constraints of one type `C` with `N` vertex indices each, and their
/// Lagrange multipliers.
#[derive(Debug, Clone)]
pub struct Constraints<C, const N: usize, const K: usize> {
    name: String,
    indices: Vec<[usize; N]>,
    constraints: Vec<C>,
    lambda: Vec<f64>,
}

impl<C: Constraint<N, K>, const N: usize, const K: usize> Constraints<C, N, K> {
    /// Constraint e is `constraints[e]` on vertices `indices[e]`.
    /// Errors: different lengths ([`Error::SizeMismatch`]), a negative or
    /// non-finite compliance ([`Error::InvalidParameter`]).
    pub fn new(
        name: impl Into<String>,
        indices: Vec<[usize; N]>,
        constraints: Vec<C>,
    ) -> Result<Self> {
        let name = name.into();
        if indices.len() != constraints.len() {
            return Err(Error::SizeMismatch {
                context: format!("constraint set `{name}`: indices vs constraints"),
                expected: indices.len(),
                got: constraints.len(),
            });
        }
        for c in &constraints {
            let a = c.compliance();
            if !(a >= 0.0 && a.is_finite()) {
                return Err(Error::InvalidParameter {
                    name: "compliance",
                    value: a,
                    reason: "must be finite and >= 0",
                });
            }
        }
        let lambda = vec![0.0; indices.len()];
        Ok(Self {
            name,
            indices,
            constraints,
            lambda,
        })
    }

    /// The accumulated Lagrange multipliers of the last substep.
    pub fn multipliers(&self) -> &[f64] {
        &self.lambda
    }
}

impl<C: Constraint<N, K>, const N: usize, const K: usize> ConstraintSet for Constraints<C, N, K> {
    fn name(&self) -> &str {
        &self.name
    }

    fn len(&self) -> usize {
        self.indices.len()
    }

    fn validate(&self, num_vertices: usize) -> Result<()> {
        for (e, idx) in self.indices.iter().enumerate() {
            if let Some(&v) = idx.iter().find(|&&v| v >= num_vertices) {
                return Err(Error::IndexOutOfRange {
                    index: v,
                    len: num_vertices,
                    context: format!("constraint {e} of set `{}`", self.name),
                });
            }
        }
        Ok(())
    }

    fn reset(&mut self) {
        self.lambda.iter_mut().for_each(|l| *l = 0.0);
    }

    fn residual(&self, x: &[f64], h: f64) -> f64 {
        let mut residual = 0.0f64;
        for ((idx, c), lambda) in self.indices.iter().zip(&self.constraints).zip(&self.lambda) {
            let p: [Vector3<f64>; N] = gather_vertices(x, idx);
            let value = c.constraint(&p);
            let r = match c.kind() {
                ConstraintKind::Inequality => (-value).max(0.0),
                ConstraintKind::Equality => (value + c.compliance() / (h * h) * lambda).abs(),
            };
            if !r.is_finite() {
                return f64::INFINITY;
            }
            residual = residual.max(r);
        }
        residual
    }

    fn project(&mut self, x: &mut [f64], inv_mass: &[f64], h: f64) -> f64 {
        let mut residual = 0.0f64;
        for ((idx, c), lambda) in self
            .indices
            .iter()
            .zip(&self.constraints)
            .zip(self.lambda.iter_mut())
        {
            let p: [Vector3<f64>; N] = gather_vertices(x, idx);
            let (value, grad) = c.constraint_gradient(&p);
            if !value.is_finite() || !grad.iter().all(|g| g.is_finite()) {
                continue;
            }
            let inequality = c.kind() == ConstraintKind::Inequality;
            if inequality && value >= 0.0 {
                continue;
            }
            if !inequality {
                residual = residual.max(value.abs());
            }
            let alpha = c.compliance() / (h * h);
            let mut denom = alpha;
            for (a, &vertex) in idx.iter().enumerate() {
                for i in 0..3 {
                    denom += inv_mass[3 * vertex + i] * grad[3 * a + i] * grad[3 * a + i];
                }
            }
            if denom <= 0.0 {
                continue;
            }
            let mut dl = (-value - alpha * *lambda) / denom;
            if inequality && *lambda + dl < 0.0 {
                dl = -*lambda;
            }
            *lambda += dl;
            for (a, &vertex) in idx.iter().enumerate() {
                for i in 0..3 {
                    let d = 3 * vertex + i;
                    x[d] += inv_mass[d] * grad[3 * a + i] * dl;
                }
            }
        }
        residual
    }
}

/// The XPBD integrator (see the [module docs](self)).
///
/// ```
/// use ergon::energies::Distance;
/// use ergon::integrator::Integrator;
/// use ergon::prelude::*;
/// use ergon::{xpbd::Xpbd, System};
///
/// // A pendulum: vertex 0 pinned, vertex 1 hanging on a hard rod.
/// let mut sys = System::new();
/// sys.add_particles(&[Vector3::zeros(), Vector3::new(1.0, 0.0, 0.0)], 1.0)?;
/// sys.fix_vertex(0)?;
/// sys.set_gravity(Vector3::new(0.0, 0.0, -9.81))?;
/// let rod = Distance::new(&[sys.position(0), sys.position(1)])?.with_stiffness(1e9)?;
/// let mut xpbd = Xpbd::new(10, 1);
/// xpbd.add_constraints("rod", vec![[0, 1]], vec![rod])?;
/// for _ in 0..60 {
///     xpbd.step(&mut sys, 1.0 / 60.0)?;
/// }
/// assert!(((sys.position(1) - sys.position(0)).norm() - 1.0).abs() < 1e-3);
/// # Ok::<(), ergon::Error>(())
/// ```
pub struct Xpbd {
    substeps: usize,
    iterations: usize,
    sets: Vec<Box<dyn ConstraintSet>>,
    x_prev: Vec<f64>,
    x0: Vec<f64>,
    x: Vec<f64>,
    v: Vec<f64>,
    accel: Vec<f64>,
    inv_mass: Vec<f64>,
    residual: f64,
    tolerance: f64,
}

impl std::fmt::Debug for Xpbd {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Xpbd")
            .field("substeps", &self.substeps)
            .field("iterations", &self.iterations)
            .field(
                "sets",
                &self
                    .sets
                    .iter()
                    .map(|s| (s.name(), s.len()))
                    .collect::<Vec<_>>(),
            )
            .finish()
    }
}

impl Xpbd {
    /// XPBD with `substeps` substeps per step and `iterations` Gauss–Seidel
    /// sweeps per substep (both at least 1).
    pub fn new(substeps: usize, iterations: usize) -> Self {
        Self {
            substeps: substeps.max(1),
            iterations: iterations.max(1),
            sets: Vec::new(),
            x_prev: Vec::new(),
            x0: Vec::new(),
            x: Vec::new(),
            v: Vec::new(),
            accel: Vec::new(),
            inv_mass: Vec::new(),
            residual: 0.0,
            tolerance: Self::DEFAULT_TOLERANCE,
        }
    }

    /// The default [`tolerance`](Self::with_tolerance), 10⁻⁶.
    pub const DEFAULT_TOLERANCE: f64 = 1e-6;

    /// The same integrator with convergence tolerance `tolerance` on the
    /// residual of the XPBD equations ([`last_residual`](Self::last_residual),
    /// in the constraints' own units: length for distances, radians for
    /// angles): a step reports `converged` only when every substep ends with
    /// a residual ≤ `tolerance`. XPBD takes the step either way (its
    /// iteration count is fixed), so an unconverged step is a warning about
    /// accuracy, not an error.
    ///
    /// Errors: [`Error::InvalidParameter`] (`"tolerance"`) unless
    /// `tolerance` is finite and > 0.
    pub fn with_tolerance(mut self, tolerance: f64) -> Result<Self> {
        self.tolerance = crate::error::positive_parameter("tolerance", tolerance)?;
        Ok(self)
    }

    /// The convergence tolerance (see [`with_tolerance`](Self::with_tolerance)).
    pub fn tolerance(&self) -> f64 {
        self.tolerance
    }

    /// Adds constraints of one type: `constraints[e]` acts on vertices
    /// `indices[e]`. Indices are checked against the system at each step.
    pub fn add_constraints<C: Constraint<N, K> + 'static, const N: usize, const K: usize>(
        &mut self,
        name: impl Into<String>,
        indices: Vec<[usize; N]>,
        constraints: Vec<C>,
    ) -> Result<()> {
        self.add_set(Box::new(Constraints::new(name, indices, constraints)?));
        Ok(())
    }

    /// Adds a type-erased constraint set.
    pub fn add_set(&mut self, set: Box<dyn ConstraintSet>) {
        self.sets.push(set);
    }

    /// The residual of the last step: the largest, over its substeps, of
    /// the XPBD residual after the substep's last sweep (see
    /// [`ConstraintSet::residual`]). The step's `converged` is
    /// `last_residual() <= tolerance()`.
    pub fn last_residual(&self) -> f64 {
        self.residual
    }
}

impl Integrator for Xpbd {
    fn name(&self) -> &str {
        "XPBD"
    }

    fn step(&mut self, system: &mut System, h: f64) -> Result<StepReport> {
        check_time_step(h)?;
        system.validate(true)?;
        for s in &self.sets {
            s.validate(system.num_vertices())?;
        }
        let n = system.num_dofs();
        let hs = h / self.substeps as f64;
        let (fixed, targets, masses) = (system.fixed(), system.targets(), system.masses());
        self.inv_mass.resize(n, 0.0);
        self.accel.resize(n, 0.0);
        for d in 0..n {
            self.inv_mass[d] = if fixed[d] { 0.0 } else { 1.0 / masses[d / 3] };
            self.accel[d] = system.external_force(d) * self.inv_mass[d];
        }
        for (buffer, source) in [
            (&mut self.x0, system.positions()),
            (&mut self.x, system.positions()),
            (&mut self.v, system.velocities()),
        ] {
            buffer.clear();
            buffer.extend_from_slice(source);
        }
        let (x, v) = (&mut self.x, &mut self.v);
        let mut step_residual = 0.0f64;
        for s in 0..self.substeps {
            self.x_prev.clear();
            self.x_prev.extend_from_slice(x);
            let frac = (s + 1) as f64 / self.substeps as f64;
            for d in 0..n {
                if fixed[d] {
                    x[d] = self.x0[d] + frac * (targets[d] - self.x0[d]);
                } else {
                    v[d] += hs * self.accel[d];
                    x[d] += hs * v[d];
                }
            }
            for set in &mut self.sets {
                set.reset();
            }
            for _ in 0..self.iterations {
                for set in &mut self.sets {
                    set.project(x, &self.inv_mass, hs);
                }
            }
            for set in &self.sets {
                step_residual = step_residual.max(set.residual(x, hs));
            }
            for d in 0..n {
                v[d] = (x[d] - self.x_prev[d]) / hs;
            }
        }
        if !x.iter().chain(v.iter()).all(|c| c.is_finite()) {
            return Err(Error::NonFinite(format!(
                "state after an XPBD step of h = {h:e}"
            )));
        }
        self.residual = step_residual;
        let (xs, vs) = system.state_mut();
        xs.copy_from_slice(&self.x);
        vs.copy_from_slice(&self.v);
        let time = system.time() + h;
        system.set_time(time);
        Ok(StepReport {
            time,
            h,
            converged: step_residual <= self.tolerance,
            newton: None,
        })
    }
}
