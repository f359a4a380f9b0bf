//! Vertex Block Descent (Chen, Kim and Kaufman, "Vertex Block Descent",
//! SIGGRAPH 2024): a second minimizer of the implicit Euler step's
//! incremental potential.
//!
//! e(x) = 1/(2h²) (x − x̂)ᵀ M (x − x̂) + W(x) − f_ext·x is the SAME potential
//! [`ImplicitEuler`](crate::implicit_euler::ImplicitEuler) minimizes with
//! Newton ([`IncrementalPotential`]). Instead of one global linear solve per
//! iteration, VBD sweeps over the vertices (block coordinate descent) and
//! moves each vertex i by one 3 × 3 Newton step of e in x_i alone, the others
//! held:
//!
//! g_i = mᵢ/h² (x_i − x̂_i) − f_ext,i + Σₑ ∂Wₑ/∂x_i,
//! H_i = mᵢ/h² I + Σₑ ∂²Wₑ/∂x_i²,   x_i ← x_i − H_i⁻¹ g_i,
//!
//! the sums over the elements e touching i, each block from the element's
//! one fused evaluation ([`Term::vertex_block`], the kernel the Newton
//! assembly uses: every energy written once drives VBD too).
//!
//! - **Parallel and deterministic.** The vertices are coloured greedily in
//!   index order (no two vertices of one element share a colour); the
//!   vertices of one colour do not interact, so each colour is updated in
//!   parallel with rayon, and every vertex sums its elements in a fixed
//!   order: the result is bit-identical for any number of threads.
//! - **Safeguard.** When H_i is not positive definite (a 3 × 3 Cholesky
//!   fails), its eigenvalues are replaced by their absolute values; when the
//!   smallest is below 10⁻¹² of the largest, the vertex is skipped for this
//!   sweep (the paper's "skip when det H_i is tiny").
//! - **Chebyshev acceleration** (the paper's §3.7, after Wang 2015): after
//!   sweep n ≥ 2, x⁽ⁿ⁾ ← ωₙ (x̄⁽ⁿ⁾ − x⁽ⁿ⁻²⁾) + x⁽ⁿ⁻²⁾ with ω₁ = 1,
//!   ω₂ = 2/(2 − ρ²), ωₙ = 4/(4 − ρ² ωₙ₋₁); ρ ∈ [0, 1) estimates the spectral
//!   radius of the sweep (ρ = 0: no acceleration).
//! - **Initial guess** ([`InitialGuess`], default the paper's adaptive
//!   one): x = x_n + h v_n + h² ã with ã the external acceleration a_ext
//!   scaled by the part of the last step's acceleration along it,
//!   ã = clamp(a_t·â_ext, 0, ‖a_ext‖) â_ext, a_t = (v_n − v_{n−1})/h: free
//!   fall starts at the inertial position, a body resting on its supports
//!   at x_n + h v_n. The first step (no v_{n−1}: nothing says the body is
//!   supported) assumes free fall, ã = a_ext.
//! - **Stopping**: a fixed number of sweeps, or ‖∇e‖₂ ≤ a tolerance checked
//!   after every sweep (at the cost of one gradient assembly per sweep).
//!
//! Fixed DOFs are at their targets and never move. VBD needs every term to
//! answer [`Term::vertex_block`] with the vertex-major DOF layout of
//! stencils; other terms are rejected with [`Error::InvalidInput`].

use crate::error::{Error, Result};
use crate::integrate::potential::{IncrementalPotential, Start};
use crate::integrator::{Dynamics, Integrator, check_time_step};
use crate::newton::Objective;
use crate::projection::Projection;
use crate::report::StepReport;
use crate::system::System;
use crate::term::Term;
use nalgebra::{Matrix3, Vector3};
use rayon::prelude::*;
use std::fmt;
use std::time::{Duration, Instant};

/// Where the free DOFs start a VBD step (the paper's §3.6).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum InitialGuess {
    /// x_n + h v_n + h² ã, ã the external acceleration scaled by the last
    /// step's acceleration along it (see the [module docs](self)).
    #[default]
    Adaptive,
    /// The inertial position x_n + h v_n + h² a_ext.
    Inertia,
    /// The prediction x̂ = x_n + h v_n (Newton's start).
    Prediction,
    /// The current positions x_n.
    Current,
}

/// Settings of [`Vbd`]; checked by [`validate`](Self::validate) at every
/// step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VbdSettings {
    /// Sweeps per step (≥ 1): exactly this many without a tolerance, at
    /// most this many with one. Default 10.
    pub sweeps: usize,
    /// Stop once ‖∇e‖₂ over the free DOFs is at most this (finite, > 0);
    /// `None` (default) runs the fixed number of sweeps.
    pub tolerance: Option<f64>,
    /// Chebyshev ρ ∈ [0, 1) (0: no acceleration). Default 0.
    pub rho: f64,
    /// Projection of the element Hessian blocks (default
    /// [`Projection::None`], the exact blocks; the 3 × 3 safeguard handles
    /// an indefinite sum).
    pub projection: Projection,
    /// Initial guess (default [`InitialGuess::Adaptive`]).
    pub initial_guess: InitialGuess,
    /// Record e(x) at the start and after every sweep in
    /// [`VbdReport::energies`] (one energy evaluation per sweep). Default
    /// `false`.
    pub record_energy: bool,
}

impl Default for VbdSettings {
    fn default() -> Self {
        Self {
            sweeps: 10,
            tolerance: None,
            rho: 0.0,
            projection: Projection::None,
            initial_guess: InitialGuess::Adaptive,
            record_energy: false,
        }
    }
}

impl VbdSettings {
    /// `sweeps` sweeps per step, accelerated with Chebyshev `rho`.
    pub fn new(sweeps: usize, rho: f64) -> Self {
        Self {
            sweeps,
            rho,
            ..Self::default()
        }
    }

    /// Checks the settings: [`Error::InvalidParameter`] for 0 sweeps, ρ
    /// outside [0, 1) and a tolerance that is not finite and > 0.
    pub fn validate(&self) -> Result<()> {
        if self.sweeps == 0 {
            return Err(Error::InvalidParameter {
                name: "sweeps",
                value: 0.0,
                reason: "VBD needs at least one sweep per step",
            });
        }
        if !(self.rho >= 0.0 && self.rho < 1.0) {
            return Err(Error::InvalidParameter {
                name: "rho",
                value: self.rho,
                reason: "Chebyshev rho must be in [0, 1)",
            });
        }
        if let Some(tol) = self.tolerance {
            if !(tol.is_finite() && tol > 0.0) {
                return Err(Error::InvalidParameter {
                    name: "tolerance",
                    value: tol,
                    reason: "VBD gradient tolerance must be finite and > 0",
                });
            }
        }
        if let Projection::Clamp(floor) = self.projection {
            if !floor.is_finite() {
                return Err(Error::InvalidParameter {
                    name: "projection",
                    value: floor,
                    reason: "the clamp floor must be finite",
                });
            }
        }
        Ok(())
    }
}

/// What one [`Vbd`] step did.
#[derive(Debug, Clone, PartialEq)]
pub struct VbdReport {
    /// Sweeps run.
    pub sweeps: usize,
    /// `true` when the tolerance was met; with no tolerance, `true` once the
    /// fixed number of sweeps ran (nothing was asked beyond it).
    pub converged: bool,
    /// ‖∇e‖₂ over the free DOFs at the returned positions.
    pub gradient_norm: f64,
    /// e at the returned positions.
    pub final_energy: f64,
    /// e at the start and after every sweep, when
    /// [`VbdSettings::record_energy`]; empty otherwise.
    pub energies: Vec<f64>,
    /// Number of colours (vertex sets updated in parallel).
    pub colors: usize,
    /// Vertex updates whose H_i was not positive definite and was
    /// eigen-projected.
    pub projected: usize,
    /// Vertex updates skipped (H_i singular after projection, or a
    /// non-finite step).
    pub skipped: usize,
    /// `true` when the initial guess was inadmissible and the step started
    /// at x_n instead.
    pub restarted: bool,
    /// Wall time of the step.
    pub time: Duration,
}

impl fmt::Display for VbdReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "VBD: {} sweeps over {} colours, |grad e| = {:.3e}, e = {:.6e}, {} projected, {} skipped, {:.3?}",
            self.sweeps,
            self.colors,
            self.gradient_norm,
            self.final_energy,
            self.projected,
            self.skipped,
            self.time
        )
    }
}

/// The vertex colouring and the element incidences of a system revision.
#[derive(Debug, Clone, Default)]
struct Graph {
    revision: u64,
    num_dofs: usize,
    /// Vertices of each colour, ascending.
    colors: Vec<Vec<u32>>,
    /// Incidences of vertex v: `inc[ptr[v]..ptr[v + 1]]`, ascending by
    /// (term, element).
    ptr: Vec<usize>,
    inc: Vec<Incidence>,
}

/// Local vertex `local` of element `element` of term `term`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct Incidence {
    term: u32,
    element: u32,
    local: u32,
}

impl Graph {
    fn is_current(&self, system: &System) -> bool {
        self.revision == system.revision() && self.num_dofs == system.num_dofs()
    }

    /// Incidences and a greedy colouring of the vertices with a free DOF.
    fn new(system: &System) -> Result<Self> {
        let nv = system.num_vertices();
        // Every element's vertices, term by term.
        let mut elements: Vec<(usize, Vec<u32>)> = Vec::new();
        let mut dofs = Vec::new();
        for (t, term) in system.terms().iter().enumerate() {
            let k = term.block_size();
            let bad = |why: &str| {
                Error::InvalidInput(format!("VBD: term `{}` (#{t}) {why}", term.name()))
            };
            if k % 3 != 0 {
                return Err(bad("does not act on whole vertices (block size not 3 N)"));
            }
            if !term.is_empty()
                && term
                    .vertex_block(system.positions(), 0, 0, Projection::None)
                    .is_none()
            {
                return Err(bad("has no per-vertex evaluation (Term::vertex_block)"));
            }
            dofs.resize(term.len() * k, 0);
            term.dofs(&mut dofs);
            let mut verts = Vec::with_capacity(term.len() * k / 3);
            for block in dofs.chunks_exact(3) {
                let v = block[0] / 3;
                if block[0] % 3 != 0 || block[1] != block[0] + 1 || block[2] != block[0] + 2 {
                    return Err(bad(
                        "does not list its DOFs vertex by vertex (3 v, 3 v + 1, 3 v + 2)",
                    ));
                }
                verts.push(v as u32);
            }
            elements.push((k / 3, verts));
        }
        let fixed = system.fixed();
        let free = |v: usize| !(fixed[3 * v] && fixed[3 * v + 1] && fixed[3 * v + 2]);
        // Incidences of the free vertices.
        let mut ptr = vec![0usize; nv + 1];
        for (n, verts) in &elements {
            let _ = n;
            for &v in verts {
                if free(v as usize) {
                    ptr[v as usize + 1] += 1;
                }
            }
        }
        for v in 0..nv {
            ptr[v + 1] += ptr[v];
        }
        let mut next = ptr.clone();
        let mut inc = vec![
            Incidence {
                term: 0,
                element: 0,
                local: 0
            };
            ptr[nv]
        ];
        for (t, (n, verts)) in elements.iter().enumerate() {
            for (i, &v) in verts.iter().enumerate() {
                if free(v as usize) {
                    inc[next[v as usize]] = Incidence {
                        term: t as u32,
                        element: (i / n) as u32,
                        local: (i % n) as u32,
                    };
                    next[v as usize] += 1;
                }
            }
        }
        // Greedy colouring in vertex order: the smallest colour no coloured
        // neighbour (a vertex sharing an element) has.
        const NONE: u32 = u32::MAX;
        let mut color = vec![NONE; nv];
        let mut seen: Vec<usize> = Vec::new(); // seen[c] == v + 1: c taken around v
        let mut colors: Vec<Vec<u32>> = Vec::new();
        for v in (0..nv).filter(|&v| free(v)) {
            for c in &inc[ptr[v]..ptr[v + 1]] {
                let (n, verts) = &elements[c.term as usize];
                let e = c.element as usize;
                for &u in &verts[n * e..n * (e + 1)] {
                    let cu = color[u as usize];
                    if cu != NONE {
                        seen[cu as usize] = v + 1;
                    }
                }
            }
            let c = (0..seen.len())
                .find(|&c| seen[c] != v + 1)
                .unwrap_or_else(|| {
                    seen.push(0);
                    colors.push(Vec::new());
                    seen.len() - 1
                });
            color[v] = c as u32;
            colors[c].push(v as u32);
        }
        Ok(Self {
            revision: system.revision(),
            num_dofs: system.num_dofs(),
            colors,
            ptr,
            inc,
        })
    }
}

/// Outcome of one vertex's 3 × 3 Newton step.
#[derive(Debug, Clone, Copy)]
enum Local {
    Moved([f64; 3]),
    Projected([f64; 3]),
    Skipped,
}

/// Vertex Block Descent on the implicit Euler potential (see the
/// [module docs](self)).
///
/// ```
/// use ergon::prelude::*;
/// use ergon::{energies::NeoHookean, integrator::Integrator, mesh::tet_box, System};
/// use ergon::integrate::vbd::{Vbd, VbdSettings};
///
/// let mut sys = System::new();
/// let mesh = tet_box([4, 2, 2], Vector3::new(0.4, 0.2, 0.2));
/// let body = sys.add_tet_mesh("beam", &mesh, NeoHookean::new(Lame::from_young_poisson(1e5, 0.3)?), 1000.0)?;
/// for v in body { if sys.position(v).x == 0.0 { sys.fix_vertex(v)?; } }
/// sys.set_gravity(Vector3::new(0.0, 0.0, -9.81))?;
/// let mut vbd = Vbd::new(VbdSettings::new(20, 0.9));
/// let r = vbd.advance(&mut sys, 1.0 / 60.0)?;
/// assert_eq!(r.sweeps, 20);
/// assert!(r.gradient_norm.is_finite());
/// vbd.step(&mut sys, 1.0 / 60.0)?;          // or through the Integrator trait
/// assert!(sys.position(0).x == 0.0);         // fixed vertices stay fixed
/// # Ok::<(), ergon::Error>(())
/// ```
#[derive(Debug, Default)]
pub struct Vbd {
    /// The settings; may be changed between steps.
    pub settings: VbdSettings,
    potential: IncrementalPotential,
    graph: Graph,
    x: Vec<f64>,
    x_hat: Vec<f64>,
    /// x⁽ⁿ⁻¹⁾ and x⁽ⁿ⁻²⁾ of the Chebyshev recurrence.
    prev1: Vec<f64>,
    prev2: Vec<f64>,
    g: Vec<f64>,
    updates: Vec<Local>,
    /// v_n of the last step and the time it ended at (for a_t).
    last_velocities: Vec<f64>,
    last_end: Option<f64>,
    last: Option<VbdReport>,
}

impl Vbd {
    /// VBD with `settings`.
    pub fn new(settings: VbdSettings) -> Self {
        Self {
            settings,
            ..Self::default()
        }
    }

    /// The report of the last step, if any.
    pub fn last_report(&self) -> Option<&VbdReport> {
        self.last.as_ref()
    }

    /// Advances `system` by one step of size `h` (as
    /// [`Integrator::step`]) and returns VBD's own report. On an error
    /// (bad settings or state, a term without per-vertex evaluation, an
    /// inadmissible end state) the system is left unchanged.
    pub fn advance(&mut self, system: &mut System, h: f64) -> Result<VbdReport> {
        let start = Instant::now();
        check_time_step(h)?;
        self.settings.validate()?;
        system.validate(true)?;
        if !self.graph.is_current(system) {
            self.graph = Graph::new(system)?;
        }
        let s = self.settings;
        let pot = &mut self.potential;
        pot.begin_step(system, h, Dynamics::Newtonian, Start::Prediction)?;
        let n = system.num_dofs();
        let free: Vec<usize> = system.free_dofs();
        self.x.clear();
        self.x.extend_from_slice(system.positions());
        let (fixed, targets) = (system.fixed(), system.targets());
        for d in 0..n {
            if fixed[d] {
                self.x[d] = targets[d];
            }
        }
        self.x_hat.clear();
        self.x_hat.extend_from_slice(pot.prediction());
        let x_hat = &self.x_hat;
        let w = pot.weight();
        let have_last = self.last_end == Some(system.time()) && self.last_velocities.len() == n;
        for v in 0..system.num_vertices() {
            let r = 3 * v..3 * v + 3;
            if fixed[r.clone()].iter().all(|&f| f) {
                continue;
            }
            let m = system.masses()[v];
            let a_ext = Vector3::from_fn(|i, _| system.external_force(3 * v + i) / m);
            let shift = match s.initial_guess {
                InitialGuess::Current => None,
                InitialGuess::Prediction => Some(Vector3::zeros()),
                InitialGuess::Inertia => Some(a_ext * (h * h)),
                InitialGuess::Adaptive => {
                    let norm = a_ext.norm();
                    // Without a previous step, assume free fall (ã = a_ext).
                    let a_t = if have_last {
                        Vector3::from_fn(|i, _| {
                            (system.velocities()[3 * v + i] - self.last_velocities[3 * v + i]) / h
                        })
                    } else {
                        a_ext
                    };
                    Some(if norm > 0.0 {
                        let dir = a_ext / norm;
                        dir * (a_t.dot(&dir).clamp(0.0, norm) * h * h)
                    } else {
                        Vector3::zeros()
                    })
                }
            };
            for i in 0..3 {
                let d = 3 * v + i;
                if !fixed[d] {
                    self.x[d] = match shift {
                        None => system.positions()[d],
                        Some(a) => x_hat[d] + a[i],
                    };
                }
            }
        }
        // An inadmissible guess (an inverted element) starts at x_n.
        let mut restarted = false;
        if !energy(pot, system, &free, &self.x).is_finite() {
            restarted = true;
            for &d in &free {
                self.x[d] = system.positions()[d];
            }
        }
        let mut energies = Vec::new();
        if s.record_energy {
            energies.push(energy(pot, system, &free, &self.x));
        }
        self.prev1.clone_from(&self.x);
        self.prev2.clone_from(&self.x);
        let (mut projected, mut skipped) = (0, 0);
        let mut omega = 1.0;
        let mut sweeps = 0;
        let mut converged = s.tolerance.is_none();
        let mut gradient_norm = f64::NAN;
        self.g.resize(free.len(), 0.0);
        while sweeps < s.sweeps {
            sweeps += 1;
            for color in &self.graph.colors {
                let x = &self.x;
                let graph = &self.graph;
                let x_hat = &self.x_hat;
                color
                    .par_iter()
                    .map(|&v| vertex_step(system, graph, x, x_hat, w, v as usize, s.projection))
                    .collect_into_vec(&mut self.updates);
                for (&v, u) in color.iter().zip(&self.updates) {
                    let p = match *u {
                        Local::Moved(p) => p,
                        Local::Projected(p) => {
                            projected += 1;
                            p
                        }
                        Local::Skipped => {
                            skipped += 1;
                            continue;
                        }
                    };
                    let v = v as usize;
                    self.x[3 * v..3 * v + 3].copy_from_slice(&p);
                }
            }
            if s.rho > 0.0 {
                omega = match sweeps {
                    1 => 1.0,
                    2 => 2.0 / (2.0 - s.rho * s.rho),
                    _ => 4.0 / (4.0 - s.rho * s.rho * omega),
                };
                if sweeps >= 2 {
                    let (x, p2) = (&mut self.x, &self.prev2);
                    x.par_chunks_mut(1024)
                        .zip(p2.par_chunks(1024))
                        .for_each(|(x, p2)| {
                            for (xi, &pi) in x.iter_mut().zip(p2) {
                                *xi = omega * (*xi - pi) + pi;
                            }
                        });
                }
                std::mem::swap(&mut self.prev1, &mut self.prev2);
                self.prev1.copy_from_slice(&self.x);
            }
            if s.record_energy {
                energies.push(energy(pot, system, &free, &self.x));
            }
            if let Some(tol) = s.tolerance {
                gradient_norm = self::gradient_norm(pot, system, &free, &self.x, &mut self.g);
                if gradient_norm <= tol {
                    converged = true;
                    break;
                }
            }
        }
        if s.tolerance.is_none() {
            gradient_norm = self::gradient_norm(pot, system, &free, &self.x, &mut self.g);
        }
        let final_energy = energy(pot, system, &free, &self.x);
        if !final_energy.is_finite() {
            return Err(Error::Inadmissible(format!(
                "VBD step to t = {} ended with e = {final_energy} after {sweeps} sweeps \
                 (an inverted element: more sweeps, a smaller rho or a smaller step)",
                system.time() + h
            )));
        }
        // Write back: z ← x, then positions, velocities and time.
        for (zi, &d) in pot.unknowns_mut().iter_mut().zip(&free) {
            *zi = self.x[d];
        }
        self.last_velocities.clear();
        self.last_velocities.extend_from_slice(system.velocities());
        pot.finish_step(system, h);
        self.last_end = Some(system.time());
        let report = VbdReport {
            sweeps,
            converged,
            gradient_norm,
            final_energy,
            energies,
            colors: self.graph.colors.len(),
            projected,
            skipped,
            restarted,
            time: start.elapsed(),
        };
        log::debug!("{report}");
        self.last = Some(report.clone());
        Ok(report)
    }
}

/// e(x) for the full coordinates `x` (through z, the free DOFs).
fn energy(pot: &mut IncrementalPotential, system: &System, free: &[usize], x: &[f64]) -> f64 {
    for (zi, &d) in pot.unknowns_mut().iter_mut().zip(free) {
        *zi = x[d];
    }
    let (mut objective, z) = pot.objective(system);
    objective.value(z)
}

/// ‖∇e(x)‖₂ over the free DOFs (`g` is the workspace).
fn gradient_norm(
    pot: &mut IncrementalPotential,
    system: &System,
    free: &[usize],
    x: &[f64],
    g: &mut [f64],
) -> f64 {
    for (zi, &d) in pot.unknowns_mut().iter_mut().zip(free) {
        *zi = x[d];
    }
    let (mut objective, z) = pot.objective(system);
    objective.gradient(z, g);
    g.iter().map(|gi| gi * gi).sum::<f64>().sqrt()
}

/// One vertex's 3 × 3 Newton step on e with the other vertices held.
fn vertex_step(
    system: &System,
    graph: &Graph,
    x: &[f64],
    x_hat: &[f64],
    w: f64,
    v: usize,
    projection: Projection,
) -> Local {
    let m = system.masses()[v];
    let xv = Vector3::new(x[3 * v], x[3 * v + 1], x[3 * v + 2]);
    let mut g = Vector3::from_fn(|i, _| {
        m * w * (xv[i] - x_hat[3 * v + i]) - system.external_force(3 * v + i)
    });
    let mut h = Matrix3::identity() * (m * w);
    let terms: &[Box<dyn Term>] = system.terms();
    for c in &graph.inc[graph.ptr[v]..graph.ptr[v + 1]] {
        let b = terms[c.term as usize]
            .vertex_block(x, c.element as usize, c.local as usize, projection)
            .expect("checked when the graph was built");
        g += b.gradient;
        h += b.hessian;
    }
    let fixed = &system.fixed()[3 * v..3 * v + 3];
    for i in 0..3 {
        if fixed[i] {
            g[i] = 0.0;
            for j in 0..3 {
                h[(i, j)] = 0.0;
                h[(j, i)] = 0.0;
            }
            h[(i, i)] = 1.0;
        }
    }
    let (d, was_projected) = match h.cholesky() {
        Some(llt) => (llt.solve(&g), false),
        None => {
            let eig = h.symmetric_eigen();
            let lambda = eig.eigenvalues.map(f64::abs);
            let (lo, hi) = (lambda.min(), lambda.max());
            if !(hi > 0.0 && lo > 1e-12 * hi) {
                return Local::Skipped;
            }
            let q = eig.eigenvectors;
            let y = q.transpose() * g;
            (q * y.component_div(&lambda), true)
        }
    };
    if !d.iter().all(|di| di.is_finite()) {
        return Local::Skipped;
    }
    let p = xv - d;
    if was_projected {
        Local::Projected([p.x, p.y, p.z])
    } else {
        Local::Moved([p.x, p.y, p.z])
    }
}

impl Integrator for Vbd {
    fn name(&self) -> &str {
        "Vertex Block Descent"
    }

    fn step(&mut self, system: &mut System, h: f64) -> Result<StepReport> {
        let r = self.advance(system, h)?;
        if !r.converged {
            log::warn!(
                "VBD step to t = {} did not reach its tolerance",
                system.time()
            );
        }
        Ok(StepReport {
            time: system.time(),
            h,
            converged: r.converged,
            newton: None,
        })
    }
}
