//! The background grid: a regular lattice of nodes stored block by block.
//!
//! Nodes sit at `origin + (i, j, k) dx` for `0 ≤ i < n[0]`, … . They are
//! stored in blocks of [`BLOCK`]³ nodes, each block contiguous, so that the
//! parallel grid update writes disjoint slices (one block per task) and a
//! particle's 3 × 3 × 3 stencil touches at most 8 blocks.

use crate::error::{Error, Result, ensure_finite};
use nalgebra::Vector3;

/// Nodes per block edge. A particle of block `b` (its stencil's lowest node
/// in `b`) reaches nodes of blocks `b` and `b + 1` only (`BLOCK ≥ 2`).
pub const BLOCK: usize = 4;
/// Nodes of one block.
pub(crate) const BLOCK3: usize = BLOCK * BLOCK * BLOCK;
/// Nodes per edge of a block's particle footprint (its stencils' union).
pub(crate) const HALO: usize = BLOCK + 2;
/// Nodes of one footprint.
pub(crate) const HALO3: usize = HALO * HALO * HALO;

/// A node's mass and momentum (after the grid update: mass and velocity).
pub(crate) type Node = [f64; 4];

/// A regular grid of `n[0] × n[1] × n[2]` nodes with spacing `dx`.
#[derive(Debug, Clone, PartialEq)]
pub struct Grid {
    origin: Vector3<f64>,
    dx: f64,
    n: [usize; 3],
    blocks: [usize; 3],
    /// Mass and momentum, then mass and velocity, block-major.
    pub(crate) nodes: Vec<Node>,
    /// Blocks that the last step's particles reached (others are stale).
    pub(crate) touched: Vec<bool>,
}

impl Grid {
    /// A grid of `n` nodes per axis, spacing `dx`, node (0, 0, 0) at
    /// `origin`. Every axis needs at least 3 nodes (one particle stencil).
    ///
    /// # Errors
    /// [`Error::NonFinite`] for a non-finite origin,
    /// [`Error::InvalidParameter`] for `dx` not finite and > 0 (`"dx"`) or
    /// an axis with fewer than 3 nodes or more than 2²⁰ (`"nodes"`).
    pub fn new(origin: Vector3<f64>, dx: f64, n: [usize; 3]) -> Result<Self> {
        ensure_finite(origin.iter(), || format!("grid origin {origin:?}"))?;
        crate::error::positive_parameter("dx", dx)?;
        for &na in &n {
            if !(3..=1 << 20).contains(&na) {
                return Err(Error::InvalidParameter {
                    name: "nodes",
                    value: na as f64,
                    reason: "every grid axis needs between 3 and 2^20 nodes",
                });
            }
        }
        let blocks = n.map(|na| na.div_ceil(BLOCK));
        Ok(Self {
            origin,
            dx,
            n,
            blocks,
            nodes: vec![[0.0; 4]; blocks.iter().product::<usize>() * BLOCK3],
            touched: vec![false; blocks.iter().product::<usize>()],
        })
    }

    /// A cube `[0, size]³` with `cells` cells per axis (`cells + 1` nodes).
    ///
    /// # Errors
    /// As [`Grid::new`] (`size` must be finite and > 0: `"size"`).
    pub fn cube(size: f64, cells: usize) -> Result<Self> {
        crate::error::positive_parameter("size", size)?;
        Self::new(Vector3::zeros(), size / cells.max(1) as f64, [cells + 1; 3])
    }

    /// The node spacing.
    pub fn dx(&self) -> f64 {
        self.dx
    }

    /// The position of node (0, 0, 0).
    pub fn origin(&self) -> Vector3<f64> {
        self.origin
    }

    /// Nodes per axis.
    pub fn nodes_per_axis(&self) -> [usize; 3] {
        self.n
    }

    /// The corner of the box the nodes span opposite to the origin.
    pub fn upper(&self) -> Vector3<f64> {
        self.origin
            + Vector3::new(self.n[0] as f64, self.n[1] as f64, self.n[2] as f64)
                .map(|v| (v - 1.0) * self.dx)
    }

    /// Blocks per axis.
    pub(crate) fn blocks(&self) -> [usize; 3] {
        self.blocks
    }

    /// Number of blocks.
    pub(crate) fn num_blocks(&self) -> usize {
        self.blocks.iter().product()
    }

    /// Linear index of block (bx, by, bz).
    #[inline]
    pub(crate) fn block_index(&self, b: [usize; 3]) -> usize {
        (b[0] * self.blocks[1] + b[1]) * self.blocks[2] + b[2]
    }

    /// Block coordinates of linear block index `b`.
    #[inline]
    pub(crate) fn block_coords(&self, b: usize) -> [usize; 3] {
        let z = b % self.blocks[2];
        let y = (b / self.blocks[2]) % self.blocks[1];
        [b / (self.blocks[1] * self.blocks[2]), y, z]
    }

    /// Storage strides of node coordinate `a`: (per block, per node within
    /// a block), so that node (i, j, k) lives at
    /// `Σ_a (i_a / BLOCK) block_stride[a] + (i_a % BLOCK) local_stride[a]`.
    pub(crate) fn strides(&self) -> ([usize; 3], [usize; 3]) {
        (
            [
                self.blocks[1] * self.blocks[2] * BLOCK3,
                self.blocks[2] * BLOCK3,
                BLOCK3,
            ],
            [BLOCK * BLOCK, BLOCK, 1],
        )
    }

    /// The lowest node of the quadratic B-spline stencil of a point at `x`
    /// and the point's offset from it in cells (each in [0.5, 1.5)), or
    /// `None` when the stencil leaves the grid or `x` is not finite.
    #[inline]
    pub(crate) fn stencil(&self, x: &Vector3<f64>) -> Option<([usize; 3], Vector3<f64>)> {
        let inv_dx = 1.0 / self.dx;
        let mut base = [0usize; 3];
        let mut fx = Vector3::zeros();
        for a in 0..3 {
            let xl = (x[a] - self.origin[a]) * inv_dx;
            let t = xl - 0.5;
            // `!(t >= 0)` also catches NaN; for t ≥ 0 truncation is floor
            // (and avoids a libm call on baseline x86-64).
            if !(t >= 0.0 && t + 2.0 < self.n[a] as f64) {
                return None;
            }
            let b = t as usize;
            base[a] = b;
            fx[a] = xl - b as f64;
        }
        Some((base, fx))
    }

    /// The node index per axis of node `local` of block `block`.
    pub(crate) fn node_coords(block: [usize; 3], local: [usize; 3]) -> [usize; 3] {
        [0, 1, 2].map(|a| block[a] * BLOCK + local[a])
    }

    /// Mass and velocity of node (i, j, k) after the last step's grid update:
    /// `None` outside the grid or in a block no particle reached (mass 0).
    pub fn node(&self, ijk: [usize; 3]) -> Option<(f64, Vector3<f64>)> {
        if (0..3).any(|a| ijk[a] >= self.n[a])
            || !self.touched[self.block_index(ijk.map(|i| i / BLOCK))]
        {
            return None;
        }
        let (bs, ls) = self.strides();
        let i: usize = (0..3)
            .map(|a| (ijk[a] / BLOCK) * bs[a] + (ijk[a] % BLOCK) * ls[a])
            .sum();
        let [m, vx, vy, vz] = self.nodes[i];
        Some((m, Vector3::new(vx, vy, vz)))
    }
}
