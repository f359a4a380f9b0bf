//! Implicit Euler with IPC contact: Newton on the incremental potential plus
//! the contact barrier, every line search capped by CCD.

use super::collisions::{
    Pairs, active_pairs, max_step_over, min_squared_distance, swept_candidates_within,
};
use super::hessian::{ContactHessian, ContactHessianStats};
use super::ipc::IpcContact;
use super::stiffness::{initial_stiffness, stiffness_bounds, update_stiffness};
use crate::error::{Error, Result};
use crate::integrate::potential::{BoundPotential, IncrementalPotential, Start};
use crate::integrator::{Dynamics, Integrator, check_time_step};
use crate::newton::{Newton, NewtonSettings, Objective};
use crate::projection::Projection;
use crate::report::StepReport;
use crate::system::System;
use faer::sparse::SparseColMatRef;

/// Scratch buffers of [`ContactPotential`].
#[derive(Debug, Default)]
pub struct ContactWorkspace {
    x: Vec<f64>,
    dx: Vec<f64>,
    g: Vec<f64>,
    pair_gradients: Vec<f64>,
    pair_hessians: Vec<f64>,
    free: Vec<usize>,
    reduced: Vec<usize>,
    /// The line-search segment of the last `max_step` (full coordinates):
    /// start, direction, and the candidates of its swept boxes grown by
    /// d̂/2 + [`SEGMENT_SLACK`], which contain every pair closer than d̂ at
    /// any point of it. `None` before the first `max_step` of a solve.
    segment: Option<(Vec<f64>, Vec<f64>, Pairs)>,
}

/// Per-coordinate distance (relative to d̂) within which a point counts as
/// on the cached line-search segment; the candidate boxes are grown by as
/// much, so the pairs found are exact.
const SEGMENT_SLACK: f64 = 1e-6;

/// The incremental potential plus the IPC barrier,
/// e(z) = w/2 ‖x − x̂‖²_M + W(x) + B(x), over the free DOFs z; its
/// [`max_step`](Self::max_step) is the CCD bound along a direction.
pub struct ContactPotential<'a> {
    ip: BoundPotential<'a>,
    contact: &'a IpcContact,
    hessian: &'a mut ContactHessian,
    work: &'a mut ContactWorkspace,
    observer: Option<&'a mut Observer>,
    /// The pairs of the last Hessian evaluation.
    pub pairs: Pairs,
}

/// A callback on the full positions of every accepted Newton iterate.
pub type Observer = dyn FnMut(&[f64]) + Send;

impl<'a> ContactPotential<'a> {
    /// The potential `ip` plus `contact`'s barrier. `x_fixed` holds the
    /// full coordinates with fixed DOFs at their targets (free DOFs are
    /// overwritten from z); `free` lists the free DOFs in z's order.
    pub fn new(
        ip: BoundPotential<'a>,
        contact: &'a IpcContact,
        hessian: &'a mut ContactHessian,
        work: &'a mut ContactWorkspace,
        x_fixed: &[f64],
        free: &[usize],
    ) -> Self {
        let n = x_fixed.len();
        work.x.clear();
        work.x.extend_from_slice(x_fixed);
        work.dx.clear();
        work.dx.resize(n, 0.0);
        work.g.resize(n, 0.0);
        work.free.clear();
        work.free.extend_from_slice(free);
        work.reduced.clear();
        work.reduced.resize(n, usize::MAX);
        for (i, &d) in free.iter().enumerate() {
            work.reduced[d] = i;
        }
        work.segment = None;
        Self {
            ip,
            contact,
            hessian,
            work,
            observer: None,
            pairs: Pairs::default(),
        }
    }

    /// Calls `observer` with the full positions at every point where the
    /// Hessian is evaluated: the start and every accepted Newton iterate.
    pub fn with_observer(mut self, observer: &'a mut Observer) -> Self {
        self.observer = Some(observer);
        self
    }

    fn embed(&mut self, z: &[f64]) {
        for (&d, &zi) in self.work.free.iter().zip(z) {
            self.work.x[d] = zi;
        }
    }

    /// The full coordinates of the last evaluated point.
    pub fn positions(&self) -> &[f64] {
        &self.work.x
    }

    /// The pairs closer than d̂ at the embedded point: the narrow phase over
    /// the cached candidates of the line-search segment when the point is
    /// on it (Newton's trial points and the accepted iterate), else the full
    /// broad + narrow phase. Both give the same pairs.
    fn active(&self) -> Pairs {
        let x = &self.work.x;
        if let Some((x0, dx, candidates)) = &self.work.segment {
            let slack = SEGMENT_SLACK * self.contact.d_hat();
            if on_segment(x, x0, dx, slack) {
                return active_pairs(candidates, x, self.contact.d_hat());
            }
        }
        self.contact.active(x)
    }
}

/// Whether `x` is within `slack` (per coordinate) of x0 + α dx for some
/// α ∈ [0, 1] (α from the coordinate that moves most).
fn on_segment(x: &[f64], x0: &[f64], dx: &[f64], slack: f64) -> bool {
    let (k, big) =
        dx.iter().enumerate().fold(
            (0, 0.0f64),
            |(k, m), (i, v)| {
                if v.abs() > m { (i, v.abs()) } else { (k, m) }
            },
        );
    let alpha = if big > 0.0 {
        ((x[k] - x0[k]) / dx[k]).clamp(0.0, 1.0)
    } else {
        0.0
    };
    x.iter()
        .zip(x0)
        .zip(dx)
        .all(|((xi, ai), di)| (xi - (ai + alpha * di)).abs() <= slack)
}

/// Adds the per-pair gradients in `work.pair_gradients` to the free-DOF
/// gradient `g`, in pair order.
fn add_pair_gradients(work: &ContactWorkspace, pairs: &Pairs, g: &mut [f64]) {
    for (pair, ge) in pairs
        .point_triangle
        .iter()
        .chain(&pairs.edge_edge)
        .zip(work.pair_gradients.chunks_exact(12))
    {
        for (a, &v) in pair.iter().enumerate() {
            for k in 0..3 {
                let r = work.reduced[3 * v + k];
                if r != usize::MAX {
                    g[r] += ge[3 * a + k];
                }
            }
        }
    }
}

impl Objective for ContactPotential<'_> {
    fn dimension(&self) -> usize {
        self.ip.dimension()
    }

    fn value(&mut self, z: &[f64]) -> f64 {
        let e = self.ip.value(z);
        if !e.is_finite() {
            return e;
        }
        self.embed(z);
        let pairs = self.active();
        e + self.contact.energy_over(&pairs, &self.work.x)
    }

    fn gradient(&mut self, z: &[f64], g: &mut [f64]) {
        self.ip.gradient(z, g);
        self.embed(z);
        let pairs = self.active();
        let mut grads = std::mem::take(&mut self.work.pair_gradients);
        self.contact.gradients(&pairs, &self.work.x, &mut grads);
        self.work.pair_gradients = grads;
        add_pair_gradients(self.work, &pairs, g);
    }

    fn gradient_hessian(
        &mut self,
        z: &[f64],
        g: &mut [f64],
        projection: Projection,
    ) -> Result<SparseColMatRef<'_, usize, f64>> {
        self.embed(z);
        if let Some(f) = self.observer.as_mut() {
            f(&self.work.x);
        }
        let pairs = self.active();
        let (mut grads, mut hess) = (
            std::mem::take(&mut self.work.pair_gradients),
            std::mem::take(&mut self.work.pair_hessians),
        );
        self.contact
            .blocks(&pairs, &self.work.x, projection, &mut grads, &mut hess);
        self.work.pair_gradients = grads;
        self.work.pair_hessians = hess;
        let base = self.ip.gradient_hessian(z, g, projection)?;
        let merged = self.hessian.assemble(
            base,
            &self.work.free,
            &self.work.reduced,
            &pairs,
            &self.work.pair_hessians,
        );
        add_pair_gradients(self.work, &pairs, g);
        self.pairs = pairs;
        Ok(merged)
    }

    fn step_scale(&self) -> f64 {
        self.ip.step_scale()
    }

    /// The incremental potential's terms first, then the contact pairs.
    fn locate_non_finite(&mut self, z: &[f64]) -> Option<String> {
        if let Some(place) = self.ip.locate_non_finite(z) {
            return Some(place);
        }
        self.embed(z);
        let pairs = self.contact.active(&self.work.x);
        self.contact.locate_non_finite(&pairs, &self.work.x)
    }

    /// The CCD bound: the largest α ∈ [0, 1] such that no surface pair
    /// touches between z and z + α d (additive CCD).
    ///
    /// Its swept broad phase (boxes grown by d̂/2) is kept: the pairs of the
    /// line search's trial points and of the accepted iterate are then found
    /// by the narrow phase alone.
    fn max_step(&mut self, z: &[f64], d: &[f64]) -> f64 {
        self.embed(z);
        for (&dof, &di) in self.work.free.iter().zip(d) {
            self.work.dx[dof] = di;
        }
        let d_hat = self.contact.d_hat();
        let margin = 0.5 * d_hat + 2.0 * SEGMENT_SLACK * d_hat;
        let (mut x0, mut dx) = self
            .work
            .segment
            .take()
            .map_or_else(Default::default, |(a, b, _)| (a, b));
        x0.clear();
        x0.extend_from_slice(&self.work.x);
        dx.clear();
        dx.extend_from_slice(&self.work.dx);
        let candidates = swept_candidates_within(self.contact.surface(), &x0, &dx, margin);
        let alpha = max_step_over(&candidates, &x0, &dx, &self.contact.ccd);
        self.work.segment = Some((x0, dx, candidates));
        alpha
    }
}

/// What a [`ContactEuler`] step saw (besides its [`StepReport`]).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ContactStepInfo {
    /// Active pairs at the end of the step.
    pub active_pairs: usize,
    /// Smallest surface distance at the end of the step (∞ without pairs).
    pub min_distance: f64,
    /// The stiffness κ used in the step.
    pub stiffness: f64,
    /// Hessian pattern and slot-map rebuilds so far.
    pub hessian: ContactHessianStats,
}

/// Variational implicit Euler with IPC contact (Li et al. 2020): every step
/// minimizes e(x) = 1/(2h²)‖x − x̂‖²_M + W(x) + B(x) by Newton, from x_n
/// (intersection-free), with each line search started at the CCD bound so
/// that no iterate ever intersects.
///
/// The stiffness κ is set by the rule of [`super::stiffness`] at the first
/// step and updated after every step when
/// [`adaptive_stiffness`](Self::adaptive_stiffness) is on (default), else
/// left at the contact's own κ.
pub struct ContactEuler {
    /// The Newton solver.
    pub newton: Newton,
    /// The contact model (surface, d̂, κ, CCD).
    pub contact: IpcContact,
    /// Set and update κ automatically (default `true`).
    pub adaptive_stiffness: bool,
    /// Information on the last step.
    pub info: ContactStepInfo,
    /// Called with the full positions of every accepted Newton iterate
    /// (and the start of every step): for checks and visualization.
    pub observer: Option<Box<Observer>>,
    k_max: Option<f64>,
    prev_min_s: f64,
    potential: IncrementalPotential,
    hessian: ContactHessian,
    work: ContactWorkspace,
}

impl std::fmt::Debug for ContactEuler {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ContactEuler")
            .field("newton", &self.newton)
            .field("contact", &self.contact)
            .field("info", &self.info)
            .finish()
    }
}

impl ContactEuler {
    /// Contact implicit Euler with Newton settings `settings`.
    pub fn new(contact: IpcContact, settings: NewtonSettings) -> Self {
        Self {
            newton: Newton::new(settings),
            contact,
            adaptive_stiffness: true,
            info: ContactStepInfo::default(),
            observer: None,
            k_max: None,
            prev_min_s: f64::INFINITY,
            potential: IncrementalPotential::new(),
            hessian: ContactHessian::new(),
            work: ContactWorkspace::default(),
        }
    }

    fn bounding_diagonal(contact: &IpcContact, x: &[f64]) -> f64 {
        let verts = contact.surface().vertices();
        if verts.is_empty() {
            return 1.0;
        }
        let mut lo = [f64::INFINITY; 3];
        let mut hi = [f64::NEG_INFINITY; 3];
        for &v in verts {
            for k in 0..3 {
                lo[k] = lo[k].min(x[3 * v + k]);
                hi[k] = hi[k].max(x[3 * v + k]);
            }
        }
        (0..3).map(|k| (hi[k] - lo[k]).powi(2)).sum::<f64>().sqrt()
    }
}

impl Integrator for ContactEuler {
    fn name(&self) -> &str {
        "implicit Euler + IPC contact"
    }

    fn step(&mut self, system: &mut System, h: f64) -> Result<StepReport> {
        check_time_step(h)?;
        system.validate(true)?;
        if self.contact.surface().vertex_bound() > system.num_vertices() {
            return Err(Error::IndexOutOfRange {
                index: self.contact.surface().vertex_bound() - 1,
                len: system.num_vertices(),
                context: "contact surface vertex (ContactEuler::step)".into(),
            });
        }
        // The incremental potential of implicit Euler, started at x_n (the
        // intersection-free state; x̂ may intersect).
        self.potential
            .begin_step(system, h, Dynamics::Newtonian, Start::Current)?;
        let free = system.free_dofs();
        let (mut ip, z) = self.potential.objective(system);
        let start = ip.positions().to_vec();
        if !self.contact.energy(&start).is_finite() {
            return Err(Error::Inadmissible(
                "contact: surfaces touch or intersect at the start of the step".into(),
            ));
        }
        let diagonal = Self::bounding_diagonal(&self.contact, &start);
        if self.adaptive_stiffness && self.k_max.is_none() {
            let verts = self.contact.surface().vertices();
            let masses: Vec<f64> = verts
                .iter()
                .map(|&v| system.masses()[v])
                .filter(|&m| m > 0.0)
                .collect();
            let mean_mass = masses.iter().sum::<f64>() / masses.len().max(1) as f64;
            let d_hat = self.contact.d_hat();
            let acceleration = system.gravity().norm() + d_hat / (h * h);
            let (k_min, k_max) = stiffness_bounds(mean_mass, acceleration, d_hat);
            if !(k_min > 0.0 && k_min.is_finite()) {
                return Err(Error::InvalidMass {
                    vertex: verts.first().copied().unwrap_or(0),
                    mass: mean_mass,
                });
            }
            let mut g_e = vec![0.0; free.len()];
            ip.gradient(z, &mut g_e);
            let saved = self.contact.stiffness();
            self.contact.set_stiffness(1.0)?;
            let mut gb_full = vec![0.0; start.len()];
            self.contact.add_gradient(&start, &mut gb_full);
            self.contact.set_stiffness(saved)?;
            let g_b: Vec<f64> = free.iter().map(|&d| gb_full[d]).collect();
            self.contact
                .set_stiffness(initial_stiffness(&g_e, &g_b, k_min, k_max))?;
            self.k_max = Some(k_max);
        }
        let mut cp = ContactPotential::new(
            ip,
            &self.contact,
            &mut self.hessian,
            &mut self.work,
            &start,
            &free,
        );
        if let Some(f) = self.observer.as_deref_mut() {
            cp = cp.with_observer(f);
        }
        let report = self.newton.minimize(&mut cp, z)?;
        drop(cp);
        self.potential.finish_step(system, h);
        if let Some(f) = self.observer.as_deref_mut() {
            f(system.positions());
        }
        let pairs = self.contact.active(system.positions());
        let min_s = min_squared_distance(&pairs, system.positions());
        self.info = ContactStepInfo {
            active_pairs: pairs.len(),
            min_distance: min_s.sqrt(),
            stiffness: self.contact.stiffness(),
            hessian: self.hessian.stats,
        };
        if self.adaptive_stiffness {
            if let Some(k_max) = self.k_max {
                let k = update_stiffness(
                    self.contact.stiffness(),
                    k_max,
                    self.prev_min_s,
                    min_s,
                    diagonal,
                );
                self.contact.set_stiffness(k)?;
            }
        }
        self.prev_min_s = min_s;
        let step = StepReport {
            time: system.time(),
            h,
            converged: report.converged,
            newton: Some(report),
        };
        if !step.converged {
            log::warn!(
                "contact implicit Euler step to t = {} did not converge",
                step.time
            );
        }
        Ok(step)
    }
}
