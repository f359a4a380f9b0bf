//! Block-Jacobi preconditioner with 3×3 diagonal blocks (one per vertex).
//!
//! A = the Hessian of a deformable body, its unknowns ordered vertex by
//! vertex (x, y, z): the 3×3 diagonal blocks A_bb couple the three
//! coordinates of one vertex, which point-Jacobi ignores. M = blockdiag(A_bb)
//! is symmetric positive definite when A is (principal submatrices of an SPD
//! matrix are SPD), whatever the alignment of the blocks with the vertices
//! (a partly fixed vertex shifts it: M is then still a valid, only weaker,
//! preconditioner). A block that is not positive definite (an indefinite A:
//! projection off) falls back to the point-Jacobi 1/|Aᵢᵢ| on its diagonal,
//! so M stays SPD and CG's direction stays a descent direction.

use faer::sparse::SparseColMatRef;
use rayon::prelude::*;

/// Rows per parallel chunk of [`BlockJacobi::apply`]: a multiple of 3, fixed,
/// so that the work split never depends on the thread count (no reductions
/// happen here anyway).
const CHUNK: usize = 3 * 1024;

/// The inverses of the 3×3 diagonal blocks of a symmetric CSC matrix.
#[derive(Debug, Clone, Default)]
pub struct BlockJacobi {
    /// Per block, the symmetric inverse stored as its 9 entries (row major).
    inverse: Vec<[f64; 9]>,
    n: usize,
}

impl BlockJacobi {
    /// An empty preconditioner (call [`Self::update`] before applying it).
    pub fn new() -> Self {
        Self::default()
    }

    /// Recomputes the block inverses from `a` (square, symmetric, both
    /// triangles stored; only the diagonal blocks are read).
    pub fn update(&mut self, a: SparseColMatRef<'_, usize, f64>) {
        let n = a.nrows();
        self.n = n;
        let blocks = n.div_ceil(3);
        self.inverse.resize(blocks, [0.0; 9]);
        let s = a.symbolic();
        let (col_ptr, row_idx, val) = (s.col_ptr(), s.row_idx(), a.val());
        self.inverse
            .par_chunks_mut(CHUNK / 3)
            .enumerate()
            .for_each(|(c, chunk)| {
                for (k, inv) in chunk.iter_mut().enumerate() {
                    let b = c * (CHUNK / 3) + k;
                    let lo = 3 * b;
                    let size = (n - lo).min(3);
                    let mut m = [[0.0f64; 3]; 3];
                    for (jj, col) in m.iter_mut().enumerate().take(size) {
                        let j = lo + jj;
                        for p in col_ptr[j]..col_ptr[j + 1] {
                            let i = row_idx[p];
                            if i >= lo && i < lo + size {
                                col[i - lo] = val[p];
                            }
                        }
                    }
                    *inv = invert_spd(&m, size);
                }
            });
    }

    /// z = M⁻¹ r.
    pub fn apply(&self, r: &[f64], z: &mut [f64]) {
        debug_assert_eq!(r.len(), self.n);
        z.par_chunks_mut(CHUNK)
            .zip(r.par_chunks(CHUNK))
            .enumerate()
            .for_each(|(c, (z, r))| {
                let first = c * (CHUNK / 3);
                for (k, (zb, rb)) in z.chunks_mut(3).zip(r.chunks(3)).enumerate() {
                    apply_block(&self.inverse[first + k], rb, zb);
                }
            });
    }

    /// z_b = M_b⁻¹ r_b for the rows `rows` (a whole number of blocks, or a
    /// tail): used by fused CG kernels on their own chunk.
    #[inline]
    pub fn apply_range(&self, first_row: usize, r: &[f64], z: &mut [f64]) {
        debug_assert_eq!(first_row % 3, 0);
        let first = first_row / 3;
        for (k, (zb, rb)) in z.chunks_mut(3).zip(r.chunks(3)).enumerate() {
            apply_block(&self.inverse[first + k], rb, zb);
        }
    }
}

#[inline]
fn apply_block(inv: &[f64; 9], r: &[f64], z: &mut [f64]) {
    match r.len() {
        3 => {
            z[0] = inv[0] * r[0] + inv[1] * r[1] + inv[2] * r[2];
            z[1] = inv[3] * r[0] + inv[4] * r[1] + inv[5] * r[2];
            z[2] = inv[6] * r[0] + inv[7] * r[1] + inv[8] * r[2];
        }
        size => {
            for i in 0..size {
                z[i] = (0..size).map(|j| inv[3 * i + j] * r[j]).sum();
            }
        }
    }
}

/// The inverse of the leading `size`×`size` block of the symmetric `m`
/// by Cholesky, or the point-Jacobi inverse 1/|mᵢᵢ| (1 for a zero or
/// non-finite diagonal) when that block is not positive definite.
// Index loops read as the Cholesky formulas.
#[allow(clippy::needless_range_loop)]
fn invert_spd(m: &[[f64; 3]; 3], size: usize) -> [f64; 9] {
    // Cholesky m = L Lᵀ.
    let mut l = [[0.0f64; 3]; 3];
    let mut ok = true;
    'outer: for j in 0..size {
        let mut d = m[j][j];
        for k in 0..j {
            d -= l[j][k] * l[j][k];
        }
        if !(d > 0.0 && d.is_finite()) {
            ok = false;
            break 'outer;
        }
        let djj = d.sqrt();
        l[j][j] = djj;
        for i in j + 1..size {
            let mut s = m[i][j];
            for k in 0..j {
                s -= l[i][k] * l[j][k];
            }
            l[i][j] = s / djj;
        }
    }
    let mut inv = [0.0; 9];
    if !ok {
        for i in 0..size {
            let d = m[i][i].abs();
            inv[4 * i] = if d > 0.0 && d.is_finite() {
                1.0 / d
            } else {
                1.0
            };
        }
        return inv;
    }
    // inv = L⁻ᵀ L⁻¹, column by column: solve L Lᵀ x = e_c.
    for c in 0..size {
        let mut y = [0.0f64; 3];
        for i in 0..size {
            let mut s = if i == c { 1.0 } else { 0.0 };
            for k in 0..i {
                s -= l[i][k] * y[k];
            }
            y[i] = s / l[i][i];
        }
        let mut x = [0.0f64; 3];
        for i in (0..size).rev() {
            let mut s = y[i];
            for k in i + 1..size {
                s -= l[k][i] * x[k];
            }
            x[i] = s / l[i][i];
        }
        for i in 0..size {
            inv[3 * i + c] = x[i];
        }
    }
    inv
}

#[cfg(test)]
mod tests {
    use super::*;
    use faer::sparse::{SparseColMat, Triplet};

    #[test]
    #[allow(clippy::needless_range_loop)]
    fn blocks_are_inverted_and_indefinite_ones_fall_back_to_jacobi() {
        // Two SPD 3×3 blocks coupled off-diagonally, an indefinite 1×1 tail.
        let b = [[4.0, 1.0, 0.5], [1.0, 3.0, 0.2], [0.5, 0.2, 2.0]];
        let mut t = Vec::new();
        for (o, s) in [(0usize, 1.0), (3, 2.0)] {
            for i in 0..3 {
                for j in 0..3 {
                    t.push(Triplet::new(o + i, o + j, s * b[i][j]));
                }
            }
        }
        t.push(Triplet::new(0, 4, 0.7));
        t.push(Triplet::new(4, 0, 0.7));
        t.push(Triplet::new(6, 6, -5.0));
        let a = SparseColMat::<usize, f64>::try_new_from_triplets(7, 7, &t).unwrap();
        let mut m = BlockJacobi::new();
        m.update(a.as_ref());
        let r: Vec<f64> = (0..7).map(|i| 1.0 + i as f64).collect();
        let mut z = vec![0.0; 7];
        m.apply(&r, &mut z);
        // M z = r block by block (the coupling 0.7 is not in M).
        for (o, s) in [(0usize, 1.0), (3, 2.0)] {
            for i in 0..3 {
                let mz: f64 = (0..3).map(|j| s * b[i][j] * z[o + j]).sum();
                assert!((mz - r[o + i]).abs() < 1e-12, "{mz} vs {}", r[o + i]);
            }
        }
        assert!((z[6] - 7.0 / 5.0).abs() < 1e-15);
    }
}
