//! The simulated system: degrees of freedom, masses, energy terms, external
//! forces and Dirichlet conditions.
//!
//! # Model
//!
//! n vertices with flat coordinates x ∈ ℝ³ⁿ (`x[3 v + i]`, axis i of vertex
//! v), velocities v ∈ ℝ³ⁿ and lumped masses mᵥ. The potential energy is
//!
//! W(x) = Σ_terms W_t(x) − Σᵥ (mᵥ g + fᵥ) · xᵥ
//!
//! with the [`Term`]s (tets with a material, springs, bending hinges,
//! barriers, user stencils; heterogeneous terms coexist), the gravity
//! acceleration g and constant per-vertex forces fᵥ (both as the linear
//! potentials −f·x). Dirichlet conditions fix single DOFs or whole vertices
//! at *targets*; the integrators set fixed DOFs to their targets at the end
//! of a step (moving targets = kinematic boundary conditions: call
//! [`System::set_target`] before each step with the position at the end of
//! that step) and eliminate them from the linear systems.
//!
//! # API summary (for integrators)
//!
//! - state: [`positions`](System::positions) /
//!   [`positions_mut`](System::positions_mut),
//!   [`velocities`](System::velocities) /
//!   [`velocities_mut`](System::velocities_mut), [`masses`](System::masses),
//!   [`time`](System::time) / [`set_time`](System::set_time);
//! - Dirichlet data: [`fixed`](System::fixed) (per-DOF mask),
//!   [`targets`](System::targets) (per-DOF target values, meaningful where
//!   fixed), [`free_dofs`](System::free_dofs);
//! - energy: [`energy`](System::energy) (W at any x, deterministic),
//!   [`gradient`](System::gradient) (∇W at any x, parallel, into a 3n
//!   buffer; forces are −∇W), [`external_force`](System::external_force);
//!   Hessians through [`crate::assembly::Assembly`];
//! - checks: [`validate`](System::validate) before stepping.
//!
//! # The simulation pipeline
//!
//! | piece | role |
//! |---|---|
//! | [`System`] | DOFs, masses, [`Term`]s, external forces, Dirichlet data |
//! | [`Term`] / [`Elements`] | a collection of stencils with their vertex indices (TinyAD's `add_elements`) |
//! | [`crate::assembly::Assembly`] | pattern once; parallel, deterministic ∇W and sparse ∇²W (free DOFs) per evaluation |
//! | [`crate::projection::Projection`] | per-element PSD projection (none, clamp, abs), analytic for built-in materials |
//! | [`crate::newton::Newton`] | Newton + Armijo line search on any [`crate::newton::Objective`] |
//! | [`crate::linear_solver`] | [`Cholesky`](crate::linear_solver::Cholesky) (symbolic once, shift fallback), block-Jacobi [`Pcg`](crate::linear_solver::Pcg) and the default [`Auto`](crate::linear_solver::Auto) |
//! | [`crate::implicit_euler::ImplicitEuler`] | one step = Newton on the incremental potential |
//! | [`crate::quasi_static::QuasiStatic`] | equilibrium W_int − f·x → min, with load steps |
//! | [`crate::integrator::Integrator`] | `step(&mut System, h) -> Result<StepReport>`, shared with explicit schemes |
//! | [`crate::report`] | per-step and per-iteration reports (Debug + Display) |
//!
//! ```
//! use ergon::prelude::*;
//! use ergon::{energies::NeoHookean, mesh::tet_box, System};
//!
//! let mut sys = System::new();
//! let mesh = tet_box([4, 1, 1], Vector3::new(4.0, 1.0, 1.0));
//! let material = NeoHookean::new(Lame::from_young_poisson(1e5, 0.3)?);
//! let body = sys.add_tet_mesh("beam", &mesh, material, 1000.0)?;
//! sys.set_gravity(Vector3::new(0.0, 0.0, -9.81))?;
//! for v in body.clone() {
//!     if sys.position(v).x == 0.0 {
//!         sys.fix_vertex(v)?;             // clamp the left end
//!     }
//! }
//! let mass: f64 = sys.masses().iter().sum();
//! assert!((mass - 4000.0).abs() < 1e-9);  // density × volume
//! let mut g = vec![0.0; sys.num_dofs()];
//! sys.gradient(sys.positions(), &mut g)?;
//! assert!((g.iter().skip(2).step_by(3).sum::<f64>() - 9.81 * mass).abs() < 1e-6);
//! # Ok::<(), ergon::Error>(())
//! ```

use crate::error::{Error, Result, ensure_finite};
use crate::stencil::Stencil;
use crate::term::{Elements, Term};
use nalgebra::Vector3;
use std::ops::Range;

/// Degrees of freedom, masses, energy terms, external forces and Dirichlet
/// conditions of a simulation (see the [module docs](self)).
pub struct System {
    positions: Vec<f64>,
    velocities: Vec<f64>,
    masses: Vec<f64>,
    fixed: Vec<bool>,
    targets: Vec<f64>,
    forces: Vec<f64>,
    gravity: Vector3<f64>,
    terms: Vec<Box<dyn Term>>,
    time: f64,
    revision: u64,
}

impl Default for System {
    fn default() -> Self {
        Self::new()
    }
}

impl std::fmt::Debug for System {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("System")
            .field("vertices", &self.num_vertices())
            .field("fixed_dofs", &self.fixed.iter().filter(|&&b| b).count())
            .field(
                "terms",
                &self
                    .terms
                    .iter()
                    .map(|t| (t.name(), t.len()))
                    .collect::<Vec<_>>(),
            )
            .field("gravity", &self.gravity)
            .field("time", &self.time)
            .finish()
    }
}

impl System {
    /// An empty system (no vertices, no terms, no gravity, t = 0).
    pub fn new() -> Self {
        Self {
            positions: Vec::new(),
            velocities: Vec::new(),
            masses: Vec::new(),
            fixed: Vec::new(),
            targets: Vec::new(),
            forces: Vec::new(),
            gravity: Vector3::zeros(),
            terms: Vec::new(),
            time: 0.0,
            revision: 0,
        }
    }

    fn touch(&mut self) {
        self.revision += 1;
    }

    // ------------------------------------------------------------------
    // Building
    // ------------------------------------------------------------------

    /// Appends vertices at `positions` (zero mass, zero velocity, free) and
    /// returns their index range. Errors with [`Error::NonFinite`] naming the
    /// first non-finite vertex.
    pub fn add_vertices(&mut self, positions: &[Vector3<f64>]) -> Result<Range<usize>> {
        let first = self.num_vertices();
        for (a, p) in positions.iter().enumerate() {
            ensure_finite(p.iter(), || {
                format!("position of new vertex {}: {p:?}", first + a)
            })?;
        }
        for p in positions {
            self.positions.extend_from_slice(p.as_slice());
        }
        let n = self.positions.len();
        self.velocities.resize(n, 0.0);
        self.fixed.resize(n, false);
        self.targets.extend_from_slice(&self.positions[3 * first..]);
        self.forces.resize(n, 0.0);
        self.masses.resize(n / 3, 0.0);
        self.touch();
        Ok(first..first + positions.len())
    }

    /// Appends particles of mass `mass` each at `positions`.
    pub fn add_particles(&mut self, positions: &[Vector3<f64>], mass: f64) -> Result<Range<usize>> {
        check_mass(self.num_vertices(), mass)?;
        let range = self.add_vertices(positions)?;
        for v in range.clone() {
            self.masses[v] = mass;
        }
        Ok(range)
    }

    /// Drops the vertices from `n` on (undoing a failed mesh insertion).
    pub(crate) fn truncate_vertices(&mut self, n: usize) {
        for v in [
            &mut self.positions,
            &mut self.velocities,
            &mut self.targets,
            &mut self.forces,
        ] {
            v.truncate(3 * n);
        }
        self.fixed.truncate(3 * n);
        self.masses.truncate(n);
        self.touch();
    }

    /// Adds a term of `stencils[e]` on vertices `indices[e]` (TinyAD's
    /// `add_elements`); returns its index. Errors name the offending element.
    pub fn add_elements<S: Stencil<N, K> + 'static, const N: usize, const K: usize>(
        &mut self,
        name: impl Into<String>,
        indices: Vec<[usize; N]>,
        stencils: Vec<S>,
    ) -> Result<usize> {
        self.add_term(Box::new(Elements::new(name, indices, stencils)?))
    }

    /// Adds any [`Term`] after [`Term::validate`]; returns its index.
    pub fn add_term(&mut self, term: Box<dyn Term>) -> Result<usize> {
        term.validate(self.num_vertices())?;
        self.terms.push(term);
        self.touch();
        Ok(self.terms.len() - 1)
    }

    fn check_vertex(&self, v: usize, context: &str) -> Result<()> {
        if v >= self.num_vertices() {
            return Err(Error::IndexOutOfRange {
                index: v,
                len: self.num_vertices(),
                context: context.to_string(),
            });
        }
        Ok(())
    }

    /// Sets the lumped mass of vertex `v` (finite, ≥ 0).
    pub fn set_mass(&mut self, v: usize, mass: f64) -> Result<()> {
        self.check_vertex(v, "set_mass")?;
        check_mass(v, mass)?;
        self.masses[v] = mass;
        Ok(())
    }

    /// Adds `mass` (finite, ≥ 0) to vertex `v`; the sum must stay finite
    /// ([`Error::InvalidMass`] with the overflowed total otherwise, the mass
    /// left unchanged).
    pub fn add_mass(&mut self, v: usize, mass: f64) -> Result<()> {
        self.check_vertex(v, "add_mass")?;
        check_mass(v, mass)?;
        let total = self.masses[v] + mass;
        check_mass(v, total)?;
        self.masses[v] = total;
        Ok(())
    }

    /// Sets the gravity acceleration g (potential −Σ mᵥ g·xᵥ): finite, or
    /// [`Error::NonFinite`] naming the gravity and g left unchanged.
    pub fn set_gravity(&mut self, g: Vector3<f64>) -> Result<()> {
        ensure_finite(g.iter(), || format!("set_gravity: g = {g:?}"))?;
        self.gravity = g;
        Ok(())
    }

    /// Sets the constant external force on vertex `v` (potential −f·xᵥ),
    /// replacing any force set or added before; see
    /// [`add_force`](Self::add_force) to accumulate loads.
    pub fn set_force(&mut self, v: usize, f: Vector3<f64>) -> Result<()> {
        self.check_vertex(v, "set_force")?;
        ensure_finite(f.iter(), || format!("force on vertex {v}: {f:?}"))?;
        self.forces[3 * v..3 * v + 3].copy_from_slice(f.as_slice());
        Ok(())
    }

    /// Adds `f` to the constant external force on vertex `v` (several loads
    /// on one vertex sum); [`set_force`](Self::set_force) replaces instead.
    ///
    /// ```
    /// use ergon::{prelude::*, System};
    ///
    /// let mut sys = System::new();
    /// sys.add_particles(&[Vector3::zeros()], 1.0)?;
    /// sys.add_force(0, Vector3::new(1.0, 0.0, 0.0))?;
    /// sys.add_force(0, Vector3::new(0.0, 2.0, 0.0))?;
    /// assert_eq!(sys.forces(), &[1.0, 2.0, 0.0]);
    /// sys.set_force(0, Vector3::new(0.0, 0.0, 3.0))?;
    /// assert_eq!(sys.forces(), &[0.0, 0.0, 3.0]);
    /// # Ok::<(), ergon::Error>(())
    /// ```
    pub fn add_force(&mut self, v: usize, f: Vector3<f64>) -> Result<()> {
        self.check_vertex(v, "add_force")?;
        ensure_finite(f.iter(), || format!("force on vertex {v}: {f:?}"))?;
        for (fd, fi) in self.forces[3 * v..3 * v + 3].iter_mut().zip(f.iter()) {
            *fd += fi;
        }
        Ok(())
    }

    /// Fixes the three DOFs of vertex `v` at its current position.
    pub fn fix_vertex(&mut self, v: usize) -> Result<()> {
        let p = self.position(self.checked(v, "fix_vertex")?);
        self.set_target(v, p)
    }

    /// Fixes DOF `axis` (0, 1, 2) of vertex `v` at its current value.
    pub fn fix_dof(&mut self, v: usize, axis: usize) -> Result<()> {
        self.check_vertex(v, "fix_dof")?;
        let value =
            self.positions
                .get(3 * v + axis)
                .copied()
                .ok_or_else(|| Error::IndexOutOfRange {
                    index: axis,
                    len: 3,
                    context: format!("axis of fix_dof on vertex {v}"),
                })?;
        self.set_dof_target(v, axis, value)
    }

    /// Fixes all three DOFs of vertex `v` with target `p`: the position the
    /// vertex reaches at the end of the next step (moving targets are set
    /// again before each step).
    pub fn set_target(&mut self, v: usize, p: Vector3<f64>) -> Result<()> {
        for axis in 0..3 {
            self.set_dof_target(v, axis, p[axis])?;
        }
        Ok(())
    }

    /// Fixes DOF `axis` of vertex `v` with target `value`.
    pub fn set_dof_target(&mut self, v: usize, axis: usize, value: f64) -> Result<()> {
        self.check_vertex(v, "set_dof_target")?;
        if axis >= 3 {
            return Err(Error::IndexOutOfRange {
                index: axis,
                len: 3,
                context: format!("axis of target on vertex {v}"),
            });
        }
        ensure_finite([&value], || format!("target of vertex {v}, axis {axis}"))?;
        let d = 3 * v + axis;
        self.targets[d] = value;
        if !self.fixed[d] {
            self.fixed[d] = true;
            self.touch();
        }
        Ok(())
    }

    /// Frees the three DOFs of vertex `v`.
    pub fn unfix_vertex(&mut self, v: usize) -> Result<()> {
        self.check_vertex(v, "unfix_vertex")?;
        if self.fixed[3 * v..3 * v + 3].iter().any(|&b| b) {
            self.fixed[3 * v..3 * v + 3].fill(false);
            self.touch();
        }
        Ok(())
    }

    fn checked(&self, v: usize, context: &str) -> Result<usize> {
        self.check_vertex(v, context).map(|()| v)
    }

    // ------------------------------------------------------------------
    // State
    // ------------------------------------------------------------------

    /// Number of vertices n.
    pub fn num_vertices(&self) -> usize {
        self.masses.len()
    }

    /// Number of degrees of freedom 3n.
    pub fn num_dofs(&self) -> usize {
        self.positions.len()
    }

    /// Flat positions x (`x[3 v + i]`).
    pub fn positions(&self) -> &[f64] {
        &self.positions
    }

    /// Mutable flat positions.
    pub fn positions_mut(&mut self) -> &mut [f64] {
        &mut self.positions
    }

    /// Position of vertex `v`.
    ///
    /// # Panics
    /// If `v` is out of range; [`get_position`](Self::get_position) is the
    /// checked twin.
    pub fn position(&self, v: usize) -> Vector3<f64> {
        self.get_position(v).unwrap_or_else(|| {
            panic!(
                "vertex {v} out of range (the system has {} vertices)",
                self.num_vertices()
            )
        })
    }

    /// Position of vertex `v`, or `None` if out of range.
    pub fn get_position(&self, v: usize) -> Option<Vector3<f64>> {
        (v < self.num_vertices())
            .then(|| Vector3::from_column_slice(&self.positions[3 * v..3 * v + 3]))
    }

    /// Flat velocities.
    pub fn velocities(&self) -> &[f64] {
        &self.velocities
    }

    /// Mutable flat velocities.
    pub fn velocities_mut(&mut self) -> &mut [f64] {
        &mut self.velocities
    }

    /// Velocity of vertex `v`. Panics if out of range.
    pub fn velocity(&self, v: usize) -> Vector3<f64> {
        Vector3::from_column_slice(&self.velocities[3 * v..3 * v + 3])
    }

    /// Sets the velocity of vertex `v`.
    pub fn set_velocity(&mut self, v: usize, vel: Vector3<f64>) -> Result<()> {
        self.check_vertex(v, "set_velocity")?;
        ensure_finite(vel.iter(), || format!("velocity of vertex {v}"))?;
        self.velocities[3 * v..3 * v + 3].copy_from_slice(vel.as_slice());
        Ok(())
    }

    /// Positions and velocities at once (for integrators that update both).
    pub fn state_mut(&mut self) -> (&mut [f64], &mut [f64]) {
        (&mut self.positions, &mut self.velocities)
    }

    /// Lumped vertex masses.
    pub fn masses(&self) -> &[f64] {
        &self.masses
    }

    /// Per-DOF Dirichlet mask.
    pub fn fixed(&self) -> &[bool] {
        &self.fixed
    }

    /// Per-DOF targets (meaningful where [`fixed`](Self::fixed)).
    pub fn targets(&self) -> &[f64] {
        &self.targets
    }

    /// Indices of the free DOFs, ascending.
    pub fn free_dofs(&self) -> Vec<usize> {
        (0..self.num_dofs()).filter(|&d| !self.fixed[d]).collect()
    }

    /// Gravity acceleration g.
    pub fn gravity(&self) -> Vector3<f64> {
        self.gravity
    }

    /// Flat constant per-vertex external forces (without gravity).
    pub fn forces(&self) -> &[f64] {
        &self.forces
    }

    /// Total external force on DOF d: mᵥ gᵢ + fᵥᵢ (d = 3 v + i).
    #[inline]
    pub fn external_force(&self, d: usize) -> f64 {
        self.masses[d / 3] * self.gravity[d % 3] + self.forces[d]
    }

    /// The energy terms.
    pub fn terms(&self) -> &[Box<dyn Term>] {
        &self.terms
    }

    /// Simulated time t.
    pub fn time(&self) -> f64 {
        self.time
    }

    /// Sets the simulated time (integrators advance it by h per step).
    pub fn set_time(&mut self, t: f64) {
        self.time = t;
    }

    /// A counter that changes whenever vertices, terms or the Dirichlet mask
    /// change (not on state, mass or force updates): assembled sparsity
    /// patterns stay valid while it is unchanged.
    pub fn revision(&self) -> u64 {
        self.revision
    }

    // ------------------------------------------------------------------
    // Energy
    // ------------------------------------------------------------------

    /// Potential energy of the external forces, −Σ_d (mᵥ gᵢ + fᵥᵢ) x_d.
    pub fn external_energy(&self, x: &[f64]) -> f64 {
        -(0..self.num_dofs())
            .map(|d| self.external_force(d) * x[d])
            .sum::<f64>()
    }

    /// W(x): the terms plus the external potential, summed in a fixed order
    /// (bit-identical for any number of threads). `+∞` when some element is
    /// inadmissible.
    ///
    /// # Panics
    /// If `x` does not have 3n entries; [`checked_energy`](Self::checked_energy)
    /// is the checked twin (this one sits in the line search's inner loop).
    pub fn energy(&self, x: &[f64]) -> f64 {
        assert_eq!(x.len(), self.num_dofs(), "energy: x has the wrong length");
        self.terms.iter().map(|t| t.value(x)).sum::<f64>() + self.external_energy(x)
    }

    /// W(x) as [`energy`](Self::energy), with its inputs checked:
    /// [`Error::SizeMismatch`] when `x` does not have 3n entries,
    /// [`Error::NonFinite`] naming the first non-finite coordinate.
    pub fn checked_energy(&self, x: &[f64]) -> Result<f64> {
        self.check_coordinates("System::checked_energy", x)?;
        Ok(self.energy(x))
    }

    /// `x` has 3n finite entries, or the error naming `context` and the DOF.
    fn check_coordinates(&self, context: &str, x: &[f64]) -> Result<()> {
        if x.len() != self.num_dofs() {
            return Err(Error::SizeMismatch {
                context: format!("{context}: x"),
                expected: self.num_dofs(),
                got: x.len(),
            });
        }
        match x.iter().position(|v| !v.is_finite()) {
            Some(d) => Err(Error::NonFinite(format!(
                "{context}: x[{d}] = {} (vertex {}, axis {})",
                x[d],
                d / 3,
                d % 3
            ))),
            None => Ok(()),
        }
    }

    /// The first term and element whose energy or gradient at `x` is not
    /// finite, described for an error message (`"term `tets`, element 17:
    /// energy inf"`), or the external potential when it is the culprit.
    /// Diagnostics only: sequential, allocates.
    pub fn locate_non_finite(&self, x: &[f64]) -> Option<String> {
        if x.len() != self.num_dofs() {
            return None;
        }
        if let Some(d) = x.iter().position(|v| !v.is_finite()) {
            return Some(format!("x[{d}] = {} (vertex {})", x[d], d / 3));
        }
        for term in &self.terms {
            if let Some((e, what)) = term.locate_non_finite(x) {
                return Some(format!("term `{}`, element {e}: {what}", term.name()));
            }
        }
        let external = self.external_energy(x);
        (!external.is_finite()).then(|| format!("external potential = {external}"))
    }

    /// W at the current positions.
    pub fn potential_energy(&self) -> f64 {
        self.energy(&self.positions)
    }

    /// ∇W(x) into `g` (3n entries, fixed DOFs included; forces are −g).
    ///
    /// A convenience that allocates its element buffers on every call: the
    /// result is bit-identical to [`Assembly::gradient`](crate::assembly::Assembly::gradient)
    /// (each entry sums its element contributions in the same order), which
    /// solvers that evaluate repeatedly own instead (with its parallel
    /// gather and no allocation). Errors with [`Error::SizeMismatch`] when
    /// `x` or `g` does not have 3n entries, and with [`Error::NonFinite`]
    /// when `x` has a non-finite entry (named) or the gradient comes out
    /// non-finite (naming the term and element): NaN never becomes a force.
    pub fn gradient(&self, x: &[f64], g: &mut [f64]) -> Result<()> {
        if g.len() != self.num_dofs() {
            return Err(Error::SizeMismatch {
                context: "System::gradient: g".into(),
                expected: self.num_dofs(),
                got: g.len(),
            });
        }
        self.check_coordinates("System::gradient", x)?;
        g.fill(0.0);
        let (mut dofs, mut blocks) = (Vec::new(), Vec::new());
        for term in &self.terms {
            let len = term.len() * term.block_size();
            dofs.resize(len, 0);
            blocks.resize(len, 0.0);
            term.dofs(&mut dofs);
            term.gradients(x, &mut blocks);
            for (&d, &b) in dofs.iter().zip(&blocks) {
                g[d] += b;
            }
        }
        for (d, gd) in g.iter_mut().enumerate() {
            *gd -= self.external_force(d);
        }
        if g.iter().all(|v| v.is_finite()) {
            Ok(())
        } else {
            let at = self.locate_non_finite(x).unwrap_or_default();
            Err(Error::NonFinite(format!("System::gradient: {at}")))
        }
    }

    /// Kinetic energy ½ Σ mᵥ ‖vᵥ‖².
    pub fn kinetic_energy(&self) -> f64 {
        0.5 * (0..self.num_dofs())
            .map(|d| self.masses[d / 3] * self.velocities[d] * self.velocities[d])
            .sum::<f64>()
    }

    /// Total mass Σ mᵥ.
    pub fn total_mass(&self) -> f64 {
        self.masses.iter().sum()
    }

    /// Linear momentum p = Σ mᵥ vᵥ.
    pub fn momentum(&self) -> Vector3<f64> {
        (0..self.num_vertices()).fold(Vector3::zeros(), |p, v| {
            p + self.velocity(v) * self.masses[v]
        })
    }

    /// Angular momentum about the origin, L = Σ mᵥ xᵥ × vᵥ.
    pub fn angular_momentum(&self) -> Vector3<f64> {
        (0..self.num_vertices()).fold(Vector3::zeros(), |l, v| {
            l + self.position(v).cross(&self.velocity(v)) * self.masses[v]
        })
    }

    /// Center of mass Σ mᵥ xᵥ / Σ mᵥ (NaN for a massless system).
    pub fn center_of_mass(&self) -> Vector3<f64> {
        (0..self.num_vertices()).fold(Vector3::zeros(), |c, v| {
            c + self.position(v) * self.masses[v]
        }) / self.total_mass()
    }

    /// Checks the state before a step: finite positions, velocities and
    /// targets ([`Error::NonFinite`] naming the vertex), and, when `dynamic`,
    /// a positive mass on every vertex with a free DOF
    /// ([`Error::InvalidMass`]).
    pub fn validate(&self, dynamic: bool) -> Result<()> {
        ensure_finite(self.gravity.iter(), || {
            format!("gravity {:?}", self.gravity)
        })?;
        for v in 0..self.num_vertices() {
            let r = 3 * v..3 * v + 3;
            ensure_finite(&self.positions[r.clone()], || {
                format!("position of vertex {v}")
            })?;
            ensure_finite(&self.velocities[r.clone()], || {
                format!("velocity of vertex {v}")
            })?;
            ensure_finite(&self.targets[r.clone()], || format!("target of vertex {v}"))?;
            let m = self.masses[v];
            if dynamic
                && m.partial_cmp(&0.0) != Some(std::cmp::Ordering::Greater)
                && self.fixed[r].iter().any(|&f| !f)
            {
                return Err(Error::InvalidMass { vertex: v, mass: m });
            }
        }
        Ok(())
    }
}

fn check_mass(v: usize, mass: f64) -> Result<()> {
    if !mass.is_finite() || mass < 0.0 {
        return Err(Error::InvalidMass { vertex: v, mass });
    }
    Ok(())
}
