//! The Hessian of an objective plus contact: the base sparse matrix merged
//! with the 12 × 12 blocks of pairs that change between Newton iterations.
//!
//! The merged pattern is the base pattern ∪ the DOF couplings of the
//! contact pairs. It is rebuilt only when the set of *coupled vertex pairs*
//! changes (or the base pattern does); when only the pair list changes
//! (same couplings), only the map from pair-block entries to matrix slots
//! is rebuilt; otherwise values are refilled in place. The linear solver's
//! symbolic analysis is keyed on the pattern, so it is redone exactly when
//! the pattern changes. Values are summed sequentially in a fixed order:
//! bit-identical for any thread count.

use super::collisions::Pairs;
use super::ipc::PAIR_BLOCK;
use crate::term::packed_index;
use faer::sparse::{SparseColMat, SparseColMatRef, SymbolicSparseColMat};

/// Counters of [`ContactHessian`] (how often each path ran).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct ContactHessianStats {
    /// Merged pattern (re)builds.
    pub pattern_builds: usize,
    /// Pair-slot map rebuilds (pair list changed).
    pub slot_builds: usize,
    /// Value refills (every assembly).
    pub refills: usize,
}

/// Base Hessian + contact blocks (see the [module docs](self)).
#[derive(Debug, Default)]
pub struct ContactHessian {
    base_col_ptr: Vec<usize>,
    base_row_idx: Vec<usize>,
    couplings: Vec<[u32; 2]>,
    matrix: Option<SparseColMat<usize, f64>>,
    base_map: Vec<u32>,
    pairs: Pairs,
    slots: Vec<[u32; 2]>,
    /// How often each path ran.
    pub stats: ContactHessianStats,
}

const NONE: u32 = u32::MAX;

fn couplings_of(pairs: &Pairs) -> Vec<[u32; 2]> {
    let mut c: Vec<[u32; 2]> = pairs
        .point_triangle
        .iter()
        .chain(&pairs.edge_edge)
        .flat_map(|p| {
            let mut out = [[0u32; 2]; 6];
            let mut k = 0;
            for a in 0..4 {
                for b in a + 1..4 {
                    let (u, v) = (p[a].min(p[b]) as u32, p[a].max(p[b]) as u32);
                    out[k] = [u, v];
                    k += 1;
                }
            }
            out
        })
        .collect();
    c.sort_unstable();
    c.dedup();
    c
}

impl ContactHessian {
    /// An empty merger.
    pub fn new() -> Self {
        Self::default()
    }

    /// base + Σ pair blocks over the free DOFs. `free[i]` is the full DOF of
    /// row/column i of `base`, `reduced[d]` the row of full DOF d
    /// (`usize::MAX` when fixed); `blocks` holds the packed 12 × 12 block of
    /// every pair of `pairs` (point–triangle first, as
    /// [`IpcContact::blocks`](super::ipc::IpcContact::blocks) writes them).
    pub fn assemble(
        &mut self,
        base: SparseColMatRef<'_, usize, f64>,
        free: &[usize],
        reduced: &[usize],
        pairs: &Pairs,
        blocks: &[f64],
    ) -> SparseColMatRef<'_, usize, f64> {
        assert_eq!(blocks.len(), PAIR_BLOCK * pairs.len(), "pair blocks");
        let sym = base.symbolic();
        let base_changed = self.matrix.is_none()
            || sym.col_ptr() != self.base_col_ptr.as_slice()
            || sym.row_idx() != self.base_row_idx.as_slice();
        let pairs_changed = base_changed || *pairs != self.pairs;
        if pairs_changed {
            let couplings = couplings_of(pairs);
            if base_changed || couplings != self.couplings {
                self.couplings = couplings;
                self.base_col_ptr = sym.col_ptr().to_vec();
                self.base_row_idx = sym.row_idx().to_vec();
                self.build_pattern(free, reduced);
            }
            self.pairs = pairs.clone();
            self.build_slots(reduced);
        }
        let matrix = self.matrix.as_mut().expect("built above");
        let values = matrix.val_mut();
        values.fill(0.0);
        for (k, &v) in base.val().iter().enumerate() {
            values[self.base_map[k] as usize] += v;
        }
        for (h, s) in blocks.iter().zip(&self.slots) {
            if s[0] != NONE {
                values[s[0] as usize] += h;
                if s[1] != s[0] {
                    values[s[1] as usize] += h;
                }
            }
        }
        self.stats.refills += 1;
        self.matrix.as_ref().expect("built above").as_ref()
    }

    fn build_pattern(&mut self, free: &[usize], reduced: &[usize]) {
        self.stats.pattern_builds += 1;
        let n = free.len();
        let nv = reduced.len() / 3;
        // Vertex adjacency (both directions) from the couplings.
        let mut ptr = vec![0usize; nv + 1];
        for &[u, v] in &self.couplings {
            ptr[u as usize + 1] += 1;
            ptr[v as usize + 1] += 1;
        }
        for i in 0..nv {
            ptr[i + 1] += ptr[i];
        }
        let mut adj = vec![0usize; ptr[nv]];
        let mut next = ptr.clone();
        for &[u, v] in &self.couplings {
            adj[next[u as usize]] = v as usize;
            next[u as usize] += 1;
            adj[next[v as usize]] = u as usize;
            next[v as usize] += 1;
        }
        let mut col_ptr = Vec::with_capacity(n + 1);
        col_ptr.push(0usize);
        let mut row_idx = Vec::new();
        let mut rows = Vec::new();
        for (c, &dof) in free.iter().enumerate() {
            rows.clear();
            rows.extend_from_slice(
                &self.base_row_idx[self.base_col_ptr[c]..self.base_col_ptr[c + 1]],
            );
            let v = dof / 3;
            if ptr[v + 1] > ptr[v] {
                for w in std::iter::once(v).chain(adj[ptr[v]..ptr[v + 1]].iter().copied()) {
                    for k in 0..3 {
                        let r = reduced[3 * w + k];
                        if r != usize::MAX {
                            rows.push(r);
                        }
                    }
                }
                rows.sort_unstable();
                rows.dedup();
            }
            row_idx.extend_from_slice(&rows);
            col_ptr.push(row_idx.len());
        }
        // Base entry k → merged slot.
        self.base_map.clear();
        for c in 0..n {
            let merged = &row_idx[col_ptr[c]..col_ptr[c + 1]];
            for &r in &self.base_row_idx[self.base_col_ptr[c]..self.base_col_ptr[c + 1]] {
                let p = merged
                    .binary_search(&r)
                    .expect("base rows are in the merged pattern");
                self.base_map.push((col_ptr[c] + p) as u32);
            }
        }
        let nnz = row_idx.len();
        let symbolic = SymbolicSparseColMat::new_checked(n, n, col_ptr, None, row_idx);
        self.matrix = Some(SparseColMat::new(symbolic, vec![0.0; nnz]));
    }

    fn build_slots(&mut self, reduced: &[usize]) {
        self.stats.slot_builds += 1;
        let matrix = self.matrix.as_ref().expect("pattern built");
        let sym = matrix.symbolic();
        let (col_ptr, row_idx) = (sym.col_ptr(), sym.row_idx());
        let slot = |r: usize, c: usize| -> u32 {
            let rows = &row_idx[col_ptr[c]..col_ptr[c + 1]];
            (col_ptr[c] + rows.binary_search(&r).expect("coupling in the pattern")) as u32
        };
        self.slots.clear();
        self.slots.resize(PAIR_BLOCK * self.pairs.len(), [NONE; 2]);
        for (i, p) in self
            .pairs
            .point_triangle
            .iter()
            .chain(&self.pairs.edge_edge)
            .enumerate()
        {
            let base = PAIR_BLOCK * i;
            for b in 0..12 {
                let rb = reduced[3 * p[b / 3] + b % 3];
                for a in b..12 {
                    let ra = reduced[3 * p[a / 3] + a % 3];
                    if ra == usize::MAX || rb == usize::MAX {
                        continue;
                    }
                    self.slots[base + packed_index(12, a, b)] = [slot(ra, rb), slot(rb, ra)];
                }
            }
        }
    }
}
