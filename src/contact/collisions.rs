//! Candidate pairs (broad phase), active pairs (narrow phase) and the
//! largest collision-free step (CCD) over a [`ContactSurface`].

use super::broad_phase::{Aabb, SpatialHash};
use super::ccd::AdditiveCcd;
use super::surface::ContactSurface;
use crate::energy::closest_point::{edge_edge_squared_distance, point_triangle_squared_distance};
use nalgebra::Vector3;
use rayon::prelude::*;

/// Pairs of primitives, in global vertex indices: point–triangle pairs
/// `[p, t₀, t₁, t₂]` and edge–edge pairs `[a₀, a₁, b₀, b₁]`, each list
/// sorted (deterministic).
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct Pairs {
    /// Point–triangle pairs.
    pub point_triangle: Vec<[usize; 4]>,
    /// Edge–edge pairs.
    pub edge_edge: Vec<[usize; 4]>,
}

impl Pairs {
    /// Total number of pairs.
    pub fn len(&self) -> usize {
        self.point_triangle.len() + self.edge_edge.len()
    }

    /// `true` without pairs.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

#[inline]
fn vertex(x: &[f64], v: usize) -> Vector3<f64> {
    Vector3::new(x[3 * v], x[3 * v + 1], x[3 * v + 2])
}

/// The positions of the 4 vertices of a pair.
#[inline]
pub fn gather(x: &[f64], pair: &[usize; 4]) -> [Vector3<f64>; 4] {
    pair.map(|v| vertex(x, v))
}

/// The box [lo, hi] grown by `margin` on every side (no allocation: the
/// broad phase builds one per primitive per call).
#[inline]
fn grown(lo: Vector3<f64>, hi: Vector3<f64>, margin: f64) -> Aabb {
    let m = Vector3::repeat(margin);
    Aabb {
        min: lo - m,
        max: hi + m,
    }
}

/// Candidate pairs whose boxes overlap. `boxes(vertices)` gives the box of
/// a primitive from its vertex indices.
fn candidates(surface: &ContactSurface, boxes: impl Fn(&[usize]) -> Aabb + Sync) -> Pairs {
    let tris = surface.triangles();
    let edges = surface.edges();
    let verts = surface.vertices();
    let tri_grid = SpatialHash::new(tris.par_iter().map(|t| boxes(t)).collect());
    let vert_boxes: Vec<Aabb> = verts.par_iter().map(|&v| boxes(&[v])).collect();
    let point_triangle = tri_grid
        .pairs(&vert_boxes, |q, t| !tris[t].contains(&verts[q]))
        .into_iter()
        .map(|[q, t]| {
            let t = tris[t as usize];
            [verts[q as usize], t[0], t[1], t[2]]
        })
        .collect();
    let edge_boxes: Vec<Aabb> = edges.par_iter().map(|e| boxes(e)).collect();
    let edge_grid = SpatialHash::new(edge_boxes.clone());
    let edge_edge = edge_grid
        .pairs(&edge_boxes, |q, e| {
            let (a, b) = (edges[q], edges[e]);
            q < e && !a.contains(&b[0]) && !a.contains(&b[1])
        })
        .into_iter()
        .map(|[q, e]| {
            let (a, b) = (edges[q as usize], edges[e as usize]);
            [a[0], a[1], b[0], b[1]]
        })
        .collect();
    Pairs {
        point_triangle,
        edge_edge,
    }
}

/// Broad phase for proximity: pairs whose boxes, grown by d̂/2, overlap (a
/// superset of the pairs closer than d̂).
pub fn proximity_candidates(surface: &ContactSurface, x: &[f64], d_hat: f64) -> Pairs {
    candidates(surface, |vs| {
        let (mut lo, mut hi) = (vertex(x, vs[0]), vertex(x, vs[0]));
        for &v in &vs[1..] {
            let p = vertex(x, v);
            lo = lo.inf(&p);
            hi = hi.sup(&p);
        }
        grown(lo, hi, 0.5 * d_hat)
    })
}

/// Broad phase for motion along `x + t dx`, t ∈ [0, 1]: pairs whose swept
/// boxes overlap.
pub fn swept_candidates(surface: &ContactSurface, x: &[f64], dx: &[f64]) -> Pairs {
    swept_candidates_within(surface, x, dx, 0.0)
}

/// Pairs whose swept boxes along `x + t dx`, t ∈ [0, 1], grown by
/// `margin`, overlap: with `margin` = d̂/2 a superset of the pairs closer
/// than d̂ at any point of the segment (and of the pairs that may touch on
/// it).
pub fn swept_candidates_within(
    surface: &ContactSurface,
    x: &[f64],
    dx: &[f64],
    margin: f64,
) -> Pairs {
    candidates(surface, |vs| {
        let (mut lo, mut hi) = (vertex(x, vs[0]), vertex(x, vs[0]));
        for &v in vs {
            let (a, b) = (vertex(x, v), vertex(x, v) + vertex(dx, v));
            lo = lo.inf(&a).inf(&b);
            hi = hi.sup(&a).sup(&b);
        }
        grown(lo, hi, margin)
    })
}

/// `true` when the boxes of the vertices `v[..split]` and `v[split..]` are
/// at least `d` apart along some axis (then so are the primitives).
#[inline]
fn separated(v: &[Vector3<f64>; 4], split: usize, d: f64) -> bool {
    (0..3).any(|i| {
        let (mut lo_a, mut hi_a) = (f64::INFINITY, f64::NEG_INFINITY);
        let (mut lo_b, mut hi_b) = (f64::INFINITY, f64::NEG_INFINITY);
        for (k, p) in v.iter().enumerate() {
            if k < split {
                lo_a = lo_a.min(p[i]);
                hi_a = hi_a.max(p[i]);
            } else {
                lo_b = lo_b.min(p[i]);
                hi_b = hi_b.max(p[i]);
            }
        }
        lo_b - hi_a >= d || lo_a - hi_b >= d
    })
}

/// Narrow phase: the pairs of `candidates` with squared distance < d̂²
/// (pairs whose primitive boxes are ≥ d̂ apart are skipped unclassified).
pub fn active_pairs(candidates: &Pairs, x: &[f64], d_hat: f64) -> Pairs {
    let s_hat = d_hat * d_hat;
    let keep = |pairs: &[[usize; 4]],
                split: usize,
                dist2: fn(&[Vector3<f64>; 4]) -> f64|
     -> Vec<[usize; 4]> {
        pairs
            .par_iter()
            .filter(|p| {
                let v = gather(x, p);
                !separated(&v, split, d_hat) && dist2(&v) < s_hat
            })
            .copied()
            .collect()
    };
    Pairs {
        point_triangle: keep(
            &candidates.point_triangle,
            1,
            point_triangle_squared_distance,
        ),
        edge_edge: keep(&candidates.edge_edge, 2, edge_edge_squared_distance),
    }
}

/// The smallest squared distance over `pairs` at `x` (∞ without pairs).
pub fn min_squared_distance(pairs: &Pairs, x: &[f64]) -> f64 {
    let pt = pairs
        .point_triangle
        .par_iter()
        .map(|p| point_triangle_squared_distance(&gather(x, p)))
        .reduce(|| f64::INFINITY, f64::min);
    let ee = pairs
        .edge_edge
        .par_iter()
        .map(|p| edge_edge_squared_distance(&gather(x, p)))
        .reduce(|| f64::INFINITY, f64::min);
    pt.min(ee)
}

/// The largest step α ∈ [0, 1] such that no candidate pair of `surface`
/// touches along x + t dx for t ∈ [0, α] (additive CCD over the swept
/// broad phase). The minimum is exact, so the result is the same for any
/// number of threads.
pub fn max_step(surface: &ContactSurface, x: &[f64], dx: &[f64], ccd: &AdditiveCcd) -> f64 {
    let pairs = swept_candidates(surface, x, dx);
    max_step_over(&pairs, x, dx, ccd)
}

/// [`max_step`] over given candidate pairs.
pub fn max_step_over(pairs: &Pairs, x: &[f64], dx: &[f64], ccd: &AdditiveCcd) -> f64 {
    let pt = pairs
        .point_triangle
        .par_iter()
        .map(|p| ccd.point_triangle(&gather(x, p), &gather(dx, p), 1.0))
        .reduce(|| 1.0, f64::min);
    let ee = pairs
        .edge_edge
        .par_iter()
        .map(|p| ccd.edge_edge(&gather(x, p), &gather(dx, p), 1.0))
        .reduce(|| 1.0, f64::min);
    pt.min(ee)
}
