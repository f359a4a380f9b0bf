//! The IPC contact potential over a surface: barrier energy, gradient and
//! per-pair Hessian blocks over the pairs active at x, and the CCD step
//! bound.

use super::ccd::AdditiveCcd;
use super::collisions::{self, Pairs, gather};
use super::surface::ContactSurface;
use crate::energies::{EdgeEdgeBarrier, PointTriangleBarrier};
use crate::error::{Error, Result};
use crate::evaluation::{Need, StencilEvaluation};
use crate::projection::Projection;
use crate::stencil::Stencil;
use crate::term::{deterministic_sum, pack_lower, packed_len};
use rayon::prelude::*;

/// Entries of one packed 12 × 12 pair block.
pub const PAIR_BLOCK: usize = packed_len(12);

/// IPC contact of a [`ContactSurface`]: B(x) = Σ_{pairs with d < d̂} b, with
/// [`PointTriangleBarrier`] for point–triangle and [`EdgeEdgeBarrier`]
/// (mollified with the rest edges) for edge–edge pairs, all with one
/// activation distance d̂ and stiffness κ.
///
/// The pairs are those closer than d̂ at the evaluated x ([`active`](Self::active):
/// spatial-hash broad phase, then exact distances), recomputed at every
/// point, so B is the same function of x whatever the history. A vertex
/// near an edge shared by two triangles counts in both pairs (no
/// deduplication by closest feature): the barrier is then up to twice as
/// stiff there, which changes no equilibrium condition's sign.
#[derive(Debug, Clone)]
pub struct IpcContact {
    surface: ContactSurface,
    d_hat: f64,
    stiffness: f64,
    rest: Vec<f64>,
    /// The CCD used by [`max_step`](Self::max_step). Default: additive CCD
    /// with a single run (no restarts), as IPC Toolkit uses it in the line
    /// search: the step then keeps every pair at ≥ 10% of its current
    /// distance, so iterates never come arbitrarily close to contact (where
    /// sliding pairs would pin the next CCD bound near 0).
    pub ccd: AdditiveCcd,
}

impl IpcContact {
    /// Contact of `surface` with activation distance `d_hat`, stiffness 1;
    /// `rest` (flat positions, 3 per vertex) defines the mollifier
    /// thresholds of edge–edge pairs.
    ///
    /// Errors: [`Error::InvalidParameter`] for d̂ not finite and > 0,
    /// [`Error::IndexOutOfRange`] when the surface refers past `rest`,
    /// [`Error::NonFinite`] for a NaN/∞ rest coordinate of the surface,
    /// [`Error::Degenerate`] for a zero-length surface edge at rest.
    pub fn new(surface: ContactSurface, rest: &[f64], d_hat: f64) -> Result<Self> {
        crate::energy::barrier::squared_activation(d_hat)?;
        let n = rest.len() / 3;
        if surface.vertex_bound() > n {
            return Err(Error::IndexOutOfRange {
                index: surface.vertex_bound() - 1,
                len: n,
                context: "contact surface vertex".into(),
            });
        }
        for &v in surface.vertices() {
            if !rest[3 * v..3 * v + 3].iter().all(|c| c.is_finite()) {
                return Err(Error::NonFinite(format!(
                    "rest position of contact vertex {v}"
                )));
            }
        }
        for (i, e) in surface.edges().iter().enumerate() {
            let d: f64 = (0..3)
                .map(|k| (rest[3 * e[0] + k] - rest[3 * e[1] + k]).powi(2))
                .sum();
            if d.is_nan() || d <= 0.0 {
                return Err(Error::Degenerate(format!(
                    "contact edge {i} ({}, {}) has zero rest length",
                    e[0], e[1]
                )));
            }
        }
        Ok(Self {
            surface,
            d_hat,
            stiffness: 1.0,
            rest: rest.to_vec(),
            ccd: AdditiveCcd {
                max_restarts: 0,
                ..AdditiveCcd::default()
            },
        })
    }

    /// Sets the stiffness κ (finite, > 0).
    pub fn set_stiffness(&mut self, kappa: f64) -> Result<()> {
        self.stiffness = crate::error::positive_parameter("stiffness", kappa)?;
        Ok(())
    }

    /// The stiffness κ.
    pub fn stiffness(&self) -> f64 {
        self.stiffness
    }

    /// The activation distance d̂.
    pub fn d_hat(&self) -> f64 {
        self.d_hat
    }

    /// The surface.
    pub fn surface(&self) -> &ContactSurface {
        &self.surface
    }

    /// The pairs closer than d̂ at `x` (broad and narrow phase).
    pub fn active(&self, x: &[f64]) -> Pairs {
        let candidates = collisions::proximity_candidates(&self.surface, x, self.d_hat);
        collisions::active_pairs(&candidates, x, self.d_hat)
    }

    fn point_triangle(&self) -> PointTriangleBarrier {
        PointTriangleBarrier::new(self.d_hat)
            .and_then(|b| b.with_stiffness(self.stiffness))
            .expect("validated parameters")
    }

    fn edge_edge(&self, pair: &[usize; 4]) -> EdgeEdgeBarrier {
        EdgeEdgeBarrier::new(&gather(&self.rest, pair), self.d_hat)
            .and_then(|b| b.with_stiffness(self.stiffness))
            .expect("rest edges validated in IpcContact::new")
    }

    /// B(x) over the pairs active at `x` (+∞ when some pair touches).
    pub fn energy(&self, x: &[f64]) -> f64 {
        self.energy_over(&self.active(x), x)
    }

    /// B(x) over the given pairs, summed in a fixed order.
    pub fn energy_over(&self, pairs: &Pairs, x: &[f64]) -> f64 {
        let pt = self.point_triangle();
        let n = pairs.point_triangle.len();
        deterministic_sum(pairs.len(), &|i| {
            if i < n {
                pt.energy(&gather(x, &pairs.point_triangle[i]))
            } else {
                let p = &pairs.edge_edge[i - n];
                self.edge_edge(p).energy(&gather(x, p))
            }
        })
    }

    /// Per-pair gradients (12 each, point–triangle pairs first) and packed
    /// projected Hessian blocks ([`PAIR_BLOCK`] each) over `pairs` at `x`,
    /// into `gradients` and `hessians` (resized), in parallel.
    pub fn blocks(
        &self,
        pairs: &Pairs,
        x: &[f64],
        projection: Projection,
        gradients: &mut Vec<f64>,
        hessians: &mut Vec<f64>,
    ) {
        let n = pairs.len();
        gradients.resize(12 * n, 0.0);
        hessians.resize(PAIR_BLOCK * n, 0.0);
        let pt = self.point_triangle();
        let npt = pairs.point_triangle.len();
        gradients
            .par_chunks_exact_mut(12)
            .zip(hessians.par_chunks_exact_mut(PAIR_BLOCK))
            .enumerate()
            .for_each(|(i, (g, h))| {
                let need = Need::Hessian(projection);
                let e = if i < npt {
                    pt.evaluate(&gather(x, &pairs.point_triangle[i]), need)
                } else {
                    let p = &pairs.edge_edge[i - npt];
                    self.edge_edge(p).evaluate(&gather(x, p), need)
                };
                g.copy_from_slice(e.gradient.as_slice());
                pack_lower(&e.hessian, h);
            });
    }

    /// The first pair of `pairs` (point–triangle first) whose barrier or
    /// gradient is non-finite at `x` (+∞: the pair touches), named with its
    /// vertices.
    pub fn locate_non_finite(&self, pairs: &Pairs, x: &[f64]) -> Option<String> {
        let pt = self.point_triangle();
        let what = |e: StencilEvaluation<12>| {
            if e.value == f64::INFINITY {
                Some("touches (barrier +∞)")
            } else if e.value.is_nan() || e.gradient.iter().any(|v| !v.is_finite()) {
                Some("has a non-finite barrier or gradient")
            } else {
                None
            }
        };
        for p in &pairs.point_triangle {
            if let Some(w) = what(pt.evaluate(&gather(x, p), Need::Gradient)) {
                return Some(format!("contact point–triangle pair {p:?} {w}"));
            }
        }
        for p in &pairs.edge_edge {
            if let Some(w) = what(self.edge_edge(p).evaluate(&gather(x, p), Need::Gradient)) {
                return Some(format!("contact edge–edge pair {p:?} {w}"));
            }
        }
        None
    }

    /// Per-pair gradients only (see [`blocks`](Self::blocks)).
    pub fn gradients(&self, pairs: &Pairs, x: &[f64], gradients: &mut Vec<f64>) {
        gradients.resize(12 * pairs.len(), 0.0);
        let pt = self.point_triangle();
        let npt = pairs.point_triangle.len();
        gradients
            .par_chunks_exact_mut(12)
            .enumerate()
            .for_each(|(i, g)| {
                let e = if i < npt {
                    pt.evaluate(&gather(x, &pairs.point_triangle[i]), Need::Gradient)
                } else {
                    let p = &pairs.edge_edge[i - npt];
                    self.edge_edge(p).evaluate(&gather(x, p), Need::Gradient)
                };
                g.copy_from_slice(e.gradient.as_slice());
            });
    }

    /// Adds ∇B(x) (over the pairs active at `x`) to `g` (3n entries), in a
    /// fixed order.
    pub fn add_gradient(&self, x: &[f64], g: &mut [f64]) {
        let pairs = self.active(x);
        let mut grads = Vec::new();
        self.gradients(&pairs, x, &mut grads);
        for (pair, ge) in pairs
            .point_triangle
            .iter()
            .chain(&pairs.edge_edge)
            .zip(grads.chunks_exact(12))
        {
            for (a, &v) in pair.iter().enumerate() {
                for k in 0..3 {
                    g[3 * v + k] += ge[3 * a + k];
                }
            }
        }
    }

    /// The largest α ∈ [0, 1] such that no surface pair touches along
    /// x + t dx, t ∈ [0, α] (swept broad phase + additive CCD).
    pub fn max_step(&self, x: &[f64], dx: &[f64]) -> f64 {
        collisions::max_step(&self.surface, x, dx, &self.ccd)
    }
}
