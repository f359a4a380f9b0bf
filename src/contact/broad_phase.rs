//! Broad phase: a uniform spatial hash over axis-aligned boxes.
//!
//! The boxes of one primitive set (triangles or edges) are binned into a
//! dense grid over their bounding box (counting sort, cell size ≈ the mean
//! box extent, grown until the grid has at most ~4 cells per box); every
//! query box visits the cells it overlaps and tests the boxes found there.
//! Queries run in parallel and their results are concatenated in query
//! order, each sorted, so the candidate list is identical for any number
//! of threads. No external crate: the grid is ~100 lines, deterministic and
//! fast for the roughly uniform primitive sizes of simulation meshes.

use nalgebra::Vector3;
use rayon::prelude::*;

/// An axis-aligned box.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Aabb {
    /// Lower corner.
    pub min: Vector3<f64>,
    /// Upper corner.
    pub max: Vector3<f64>,
}

impl Aabb {
    /// The box of `points`, grown by `margin` on every side.
    pub fn of(points: &[Vector3<f64>], margin: f64) -> Self {
        let mut min = points[0];
        let mut max = points[0];
        for p in &points[1..] {
            min = min.inf(p);
            max = max.sup(p);
        }
        let m = Vector3::repeat(margin);
        Self {
            min: min - m,
            max: max + m,
        }
    }

    /// `true` when the boxes overlap (closed intervals).
    #[inline]
    pub fn overlaps(&self, other: &Aabb) -> bool {
        (0..3).all(|i| self.min[i] <= other.max[i] && other.min[i] <= self.max[i])
    }
}

/// A uniform grid over a set of boxes (see the [module docs](self)).
#[derive(Debug, Clone)]
pub struct SpatialHash {
    origin: Vector3<f64>,
    inv_cell: f64,
    dims: [usize; 3],
    cell_start: Vec<u32>,
    items: Vec<u32>,
    boxes: Vec<Aabb>,
}

impl SpatialHash {
    /// Bins `boxes` (their index is the item id).
    pub fn new(boxes: Vec<Aabb>) -> Self {
        if boxes.is_empty() {
            return Self {
                origin: Vector3::zeros(),
                inv_cell: 1.0,
                dims: [1, 1, 1],
                cell_start: vec![0, 0],
                items: Vec::new(),
                boxes,
            };
        }
        let mut lo = boxes[0].min;
        let mut hi = boxes[0].max;
        let mut mean = 0.0;
        for b in &boxes {
            lo = lo.inf(&b.min);
            hi = hi.sup(&b.max);
            mean += (b.max - b.min).max();
        }
        mean /= boxes.len() as f64;
        let extent = (hi - lo).map(|v| v.max(1e-300));
        let mut cell = mean.max(extent.max() * 1e-6).max(1e-300);
        let dims = loop {
            let d = extent.map(|e| ((e / cell).floor() as usize + 1).max(1));
            if d.x.saturating_mul(d.y).saturating_mul(d.z) <= 4 * boxes.len() + 64 {
                break [d.x, d.y, d.z];
            }
            cell *= 1.5;
        };
        let mut grid = Self {
            origin: lo,
            inv_cell: 1.0 / cell,
            dims,
            cell_start: Vec::new(),
            items: Vec::new(),
            boxes,
        };
        let ncells = dims[0] * dims[1] * dims[2];
        let mut count = vec![0u32; ncells + 1];
        for b in &grid.boxes {
            grid.for_cells(b, |c| count[c + 1] += 1);
        }
        for c in 0..ncells {
            count[c + 1] += count[c];
        }
        let mut next = count.clone();
        let mut items = vec![0u32; count[ncells] as usize];
        for (i, b) in grid.boxes.iter().enumerate() {
            grid.for_cells(b, |c| {
                items[next[c] as usize] = i as u32;
                next[c] += 1;
            });
        }
        grid.cell_start = count;
        grid.items = items;
        grid
    }

    fn cell_range(&self, b: &Aabb) -> Option<[[usize; 2]; 3]> {
        let mut r = [[0usize; 2]; 3];
        for (i, ri) in r.iter_mut().enumerate() {
            let lo = ((b.min[i] - self.origin[i]) * self.inv_cell).floor();
            let hi = ((b.max[i] - self.origin[i]) * self.inv_cell).floor();
            if hi < 0.0 || lo >= self.dims[i] as f64 || lo.is_nan() || hi.is_nan() {
                return None;
            }
            *ri = [lo.max(0.0) as usize, (hi as usize).min(self.dims[i] - 1)];
        }
        Some(r)
    }

    fn for_cells(&self, b: &Aabb, mut f: impl FnMut(usize)) {
        if let Some(r) = self.cell_range(b) {
            for z in r[2][0]..=r[2][1] {
                for y in r[1][0]..=r[1][1] {
                    for x in r[0][0]..=r[0][1] {
                        f(x + self.dims[0] * (y + self.dims[1] * z));
                    }
                }
            }
        }
    }

    /// The ids of the boxes overlapping `query` for which `keep(id)` holds,
    /// sorted, into `out` (cleared first).
    pub fn query(&self, query: &Aabb, keep: impl Fn(usize) -> bool, out: &mut Vec<u32>) {
        out.clear();
        self.for_cells(query, |c| {
            for &i in &self.items[self.cell_start[c] as usize..self.cell_start[c + 1] as usize] {
                if self.boxes[i as usize].overlaps(query) && keep(i as usize) {
                    out.push(i);
                }
            }
        });
        out.sort_unstable();
        out.dedup();
    }

    /// All pairs (q, id) with `queries[q]` overlapping box `id` and
    /// `keep(q, id)`, in (q, id) order, computed in parallel.
    pub fn pairs(
        &self,
        queries: &[Aabb],
        keep: impl Fn(usize, usize) -> bool + Sync,
    ) -> Vec<[u32; 2]> {
        let chunks: Vec<Vec<[u32; 2]>> = queries
            .par_chunks(256)
            .enumerate()
            .map(|(c, chunk)| {
                let mut out = Vec::new();
                let mut hits = Vec::new();
                for (k, b) in chunk.iter().enumerate() {
                    let q = c * 256 + k;
                    self.query(b, |i| keep(q, i), &mut hits);
                    out.extend(hits.iter().map(|&i| [q as u32, i]));
                }
                out
            })
            .collect();
        chunks.concat()
    }
}
