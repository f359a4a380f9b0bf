//! A symmetric sparse matrix re-stored in 3×3 blocks, for the products
//! with A that dominate CG.
//!
//! The Hessian of a deformable body couples vertices, not coordinates: its
//! nonzeros come in 3×3 blocks. Scalar CSC stores one 8-byte row index per
//! value (16 bytes per nonzero); [`BlockCsc3`] stores one 4-byte block-row
//! index per 9 values (≈ 8.4 bytes per nonzero) and reads x three entries
//! at a time, so a product streams about half the memory. Blocks are cut at
//! consecutive index triples (3J, 3J+1, 3J+2), whatever the vertices are: a
//! partly fixed vertex only shifts the cut, and missing entries of a block
//! are stored as zeros. The product ([`mat_vec_dot`](BlockCsc3::mat_vec_dot))
//! adds each block's three terms first and then the block's sum to the
//! row's accumulator, so each block puts one add on the accumulator's
//! dependency chain instead of three (≈ 10 % of a 48k-tet implicit step at
//! 1 thread): it equals the scalar CSC product up to the rounding of a
//! reordered sum, and, chunked in fixed ranges, is bit-identical for any
//! thread count.
//!
//! Each block is stored row by row, so its part of column J's three
//! entries is three row vectors scaled by x's entries: on CPUs with AVX2
//! one 256-bit register per row (a runtime check picks that build; without
//! FMA it rounds as the baseline build does and gives the same bits). On
//! the 48k-tet benchmark cube's Hessian (26k unknowns, 1.1 M nonzeros) a
//! product took 590 µs with column-major blocks, 295 µs row by row (the
//! baseline build) and 227 µs with AVX2, one thread (BENCHMARKS.md,
//! session 8).
//!
//! The pattern is analyzed once ([`BlockCsc3::update`] compares it with the
//! last one) and the values are refilled in place on every update.

use super::Pattern;
use faer::sparse::SparseColMatRef;
use rayon::prelude::*;

/// Block columns per parallel chunk: fixed, so the split (and the order of
/// every partial sum) never depends on the thread count.
const CHUNK: usize = 1024;

/// Refills the chunks `c0..c1` of block columns (each `CHUNK` wide, the
/// last cut at `nb`), whose blocks are `blocks`: halves by `rayon::join`
/// until one chunk is left, so no work list is allocated and the split is
/// the same for any thread count (the chunks' slices are disjoint anyway).
fn split_fill<F: Fn(usize, usize, &mut [f64]) + Sync>(
    c0: usize,
    c1: usize,
    nb: usize,
    bptr: &[usize],
    blocks: &mut [f64],
    fill: &F,
) {
    let column = |c: usize| (c * CHUNK).min(nb);
    if c1 <= c0 + 1 {
        if c1 > c0 {
            fill(column(c0), column(c1), blocks);
        }
        return;
    }
    let mid = (c0 + c1) / 2;
    let (left, right) = blocks.split_at_mut(9 * (bptr[column(mid)] - bptr[column(c0)]));
    rayon::join(
        || split_fill(c0, mid, nb, bptr, left, fill),
        || split_fill(mid, c1, nb, bptr, right, fill),
    );
}

/// A symmetric matrix with both triangles stored, in 3×3 blocks by block
/// column (see the [module docs](self)).
#[derive(Debug, Clone, Default)]
pub struct BlockCsc3 {
    n: usize,
    /// The scalar pattern this structure was built from.
    source: Pattern,
    /// Block column J holds blocks `col_ptr[J]..col_ptr[J + 1]`.
    col_ptr: Vec<usize>,
    /// The block row of each block, ascending within a block column.
    row_idx: Vec<u32>,
    /// Block k row-major at `val[9 k..9 k + 9]`: `val[9 k + 3 r + c] =
    /// A[3 I + r, 3 J + c]`, so the block's contribution to the three
    /// entries of column J is three row vectors times x's entries. One
    /// padding zero follows the last block: the AVX2 product reads each
    /// row as four lanes.
    val: Vec<f64>,
}

impl BlockCsc3 {
    /// An empty matrix (call [`Self::update`] before a product).
    pub fn new() -> Self {
        Self::default()
    }

    /// The number of rows (and columns).
    pub fn nrows(&self) -> usize {
        self.n
    }

    /// Takes the values of `a` (square, both triangles stored, row indices
    /// ascending in each column), rebuilding the block structure only when
    /// its pattern differs from the last one. `None` if the block rows do
    /// not fit in 32 bits.
    pub fn update(&mut self, a: SparseColMatRef<'_, usize, f64>) -> Option<()> {
        let s = a.symbolic();
        let (col_ptr, row_idx, val) = (s.col_ptr(), s.row_idx(), a.val());
        if !self.source.matches(a) {
            self.analyze(a.nrows(), col_ptr, row_idx)?;
            self.source = Pattern::of(a);
        }
        let nb = self.n.div_ceil(3);
        let (n, bptr, brow) = (self.n, self.col_ptr.as_slice(), self.row_idx.as_slice());
        // One chunk of block columns: its blocks are `blocks`.
        let fill = |lo: usize, hi: usize, blocks: &mut [f64]| {
            let base = bptr[lo];
            for jb in lo..hi {
                let slots = bptr[jb] - base..bptr[jb + 1] - base;
                blocks[9 * slots.start..9 * slots.end].fill(0.0);
                for c in 0..3.min(n - 3 * jb) {
                    let j = 3 * jb + c;
                    let mut k = slots.start;
                    for p in col_ptr[j]..col_ptr[j + 1] {
                        let ib = (row_idx[p] / 3) as u32;
                        while brow[base + k] != ib {
                            k += 1;
                        }
                        blocks[9 * k + 3 * (row_idx[p] % 3) + c] = val[p];
                    }
                }
            }
        };
        split_fill(0, nb.div_ceil(CHUNK), nb, bptr, &mut self.val, &fill);
        Some(())
    }

    /// The block structure of a scalar pattern.
    fn analyze(&mut self, n: usize, col_ptr: &[usize], row_idx: &[usize]) -> Option<()> {
        let nb = n.div_ceil(3);
        u32::try_from(nb).ok()?;
        self.n = n;
        self.col_ptr.clear();
        self.row_idx.clear();
        self.col_ptr.push(0);
        let mut rows = Vec::new();
        for jb in 0..nb {
            rows.clear();
            for j in 3 * jb..(3 * jb + 3).min(n) {
                rows.extend(
                    row_idx[col_ptr[j]..col_ptr[j + 1]]
                        .iter()
                        .map(|&i| (i / 3) as u32),
                );
            }
            rows.sort_unstable();
            rows.dedup();
            self.row_idx.extend_from_slice(&rows);
            self.col_ptr.push(self.row_idx.len());
        }
        self.val.clear();
        self.val.resize(9 * self.row_idx.len() + 1, 0.0);
        Some(())
    }

    /// q = A p, with pᵀq returned: by symmetry q_j = Σᵢ Aᵢⱼ pᵢ over block
    /// column J in ascending block row, each block's three terms summed
    /// before they join the accumulator (see the [module docs](self)). The partial
    /// sums of pᵀq are taken over fixed chunks of `3 · 1024` rows (one per
    /// entry of `partial`, which must have `n.div_ceil(3072)` of them) and
    /// added in order: deterministic for any thread count.
    ///
    /// On x86-64 CPUs with AVX2 a block's three columns are one 256-bit
    /// register (the fourth lane is discarded); AVX2 without FMA rounds
    /// every operation as the baseline build does, so both give the same
    /// bits (tested).
    pub fn mat_vec_dot(&self, p: &[f64], q: &mut [f64], partial: &mut [[f64; 2]]) -> f64 {
        let n = self.n;
        assert!(p.len() == n && q.len() == n && partial.len() == n.div_ceil(3 * CHUNK));
        q.par_chunks_mut(3 * CHUNK)
            .zip(partial.par_iter_mut())
            .enumerate()
            .for_each(|(c, (chunk, part))| part[0] = self.chunk_product(c, p, chunk));
        partial.iter().map(|p| p[0]).sum()
    }

    /// The rows of chunk `c` of q = A p (`chunk`), and their part of pᵀq:
    /// the AVX2 build where the CPU has it (a cached check), else the
    /// baseline one.
    fn chunk_product(&self, c: usize, p: &[f64], chunk: &mut [f64]) -> f64 {
        #[cfg(target_arch = "x86_64")]
        if super::has_avx2() {
            // SAFETY: checked at run time that this CPU has AVX2.
            return unsafe { self.chunk_product_avx2(c, p, chunk) };
        }
        self.chunk_product_baseline(c, p, chunk)
    }

    /// [`Self::chunk_product_baseline`] with each block row one 256-bit
    /// register (its fourth lane the next value in memory, computed and
    /// dropped): the same multiplications and additions on lanes 0–2, in
    /// the same order, without FMA, so the same bits.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    fn chunk_product_avx2(&self, c: usize, p: &[f64], chunk: &mut [f64]) -> f64 {
        use std::arch::x86_64::*;
        let mut dot = 0.0;
        for (jj, qs) in chunk.chunks_mut(3).enumerate() {
            let jb = c * CHUNK + jj;
            let (lo, hi) = (self.col_ptr[jb], self.col_ptr[jb + 1]);
            // The column's blocks, and the padding value after them.
            let vals = &self.val[9 * lo..9 * hi + 1];
            let rows = &self.row_idx[lo..hi];
            // Block t's three rows times x's entries, summed.
            let block = |t: usize| {
                let ib: u32 = rows[t];
                let x = block_of(p, 3 * ib as usize);
                // SAFETY: rows 0, 1, 2 of block t start at 9t, 9t + 3 and
                // 9t + 6, and each load reads 4 values: the last one ends
                // at 9t + 9 < vals.len() = 9 (hi − lo) + 1, as t < hi − lo
                // (`rows[t]` above checked it).
                let (r0, r1, r2) = unsafe {
                    let b = vals.as_ptr().add(9 * t);
                    (
                        _mm256_loadu_pd(b),
                        _mm256_loadu_pd(b.add(3)),
                        _mm256_loadu_pd(b.add(6)),
                    )
                };
                _mm256_add_pd(
                    _mm256_add_pd(
                        _mm256_mul_pd(r0, _mm256_set1_pd(x[0])),
                        _mm256_mul_pd(r1, _mm256_set1_pd(x[1])),
                    ),
                    _mm256_mul_pd(r2, _mm256_set1_pd(x[2])),
                )
            };
            // One add on the accumulator's chain per block.
            let acc =
                (0..rows.len()).fold(_mm256_setzero_pd(), |acc, t| _mm256_add_pd(acc, block(t)));
            let mut lanes = [0.0; 4];
            // SAFETY: stores 4 values into `lanes`.
            unsafe { _mm256_storeu_pd(lanes.as_mut_ptr(), acc) };
            for (cc, qj) in qs.iter_mut().enumerate() {
                *qj = lanes[cc];
                dot += *qj * p[3 * jb + cc];
            }
        }
        dot
    }

    /// [`Self::chunk_product`] on the x86-64 baseline (and elsewhere).
    fn chunk_product_baseline(&self, c: usize, p: &[f64], chunk: &mut [f64]) -> f64 {
        let mut dot = 0.0;
        for (jj, qs) in chunk.chunks_mut(3).enumerate() {
            let jb = c * CHUNK + jj;
            let (lo, hi) = (self.col_ptr[jb], self.col_ptr[jb + 1]);
            let vals = &self.val[9 * lo..9 * hi];
            let rows = &self.row_idx[lo..hi];
            let block = |t: usize| {
                let x = block_of(p, 3 * rows[t] as usize);
                let b = &vals[9 * t..9 * t + 9];
                let mut sum = [0.0; 3];
                for (l, s) in sum.iter_mut().enumerate() {
                    *s = b[l] * x[0] + b[3 + l] * x[1] + b[6 + l] * x[2];
                }
                sum
            };
            // One add on the accumulator's chain per block.
            let mut acc = [0.0f64; 3];
            for t in 0..rows.len() {
                for (a, s) in acc.iter_mut().zip(block(t)) {
                    *a += s;
                }
            }
            for (cc, qj) in qs.iter_mut().enumerate() {
                *qj = acc[cc];
                dot += *qj * p[3 * jb + cc];
            }
        }
        dot
    }
}

/// p[i0], p[i0 + 1], p[i0 + 2], zero past the end (the last block row,
/// cut short by n).
#[inline(always)]
fn block_of(p: &[f64], i0: usize) -> [f64; 3] {
    match p.get(i0..i0 + 3) {
        Some(x) => [x[0], x[1], x[2]],
        None => std::array::from_fn(|r| p.get(i0 + r).copied().unwrap_or(0.0)),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::linear_solver::symmetric_mat_vec;
    use faer::sparse::{SparseColMat, Triplet};

    /// A symmetric matrix of `n` rows with pseudo-random entries on a
    /// pseudo-random pattern (blocks cut anywhere: n need not be 3k).
    fn random_symmetric(n: usize, seed: u64) -> SparseColMat<usize, f64> {
        let mut r = crate::linalg::Lcg(seed);
        let mut next = move || r.unit();
        let mut t = Vec::new();
        for i in 0..n {
            t.push(Triplet::new(i, i, 4.0 + next()));
            for _ in 0..4 {
                let j = (next() * n as f64) as usize % n;
                if j != i {
                    let v = next() - 0.5;
                    t.push(Triplet::new(i, j, v));
                    t.push(Triplet::new(j, i, v));
                }
            }
        }
        SparseColMat::try_new_from_triplets(n, n, &t).unwrap()
    }

    #[test]
    fn products_equal_the_scalar_product_to_the_rounding_of_a_reordered_sum() {
        for (n, seed) in [(1, 1), (2, 2), (7, 3), (300, 4), (3 * 3072 + 2, 5)] {
            let a = random_symmetric(n, seed);
            let mut b = BlockCsc3::new();
            b.update(a.as_ref()).unwrap();
            // |a| for the error bound of a sum of m terms in another order:
            // |Δyᵢ| ≤ 2 m ε Σⱼ |aᵢⱼ xⱼ|, m the stored entries of row i.
            let abs = SparseColMat::<usize, f64>::new(
                a.symbolic().to_owned().unwrap(),
                a.val().iter().map(|v| v.abs()).collect(),
            );
            let count = SparseColMat::<usize, f64>::new(
                a.symbolic().to_owned().unwrap(),
                vec![1.0; a.val().len()],
            );
            for round in 0..2 {
                let x: Vec<f64> = (0..n)
                    .map(|i| ((i * 7 + round) % 11) as f64 - 5.3)
                    .collect();
                let mut y_scalar = vec![0.0; n];
                symmetric_mat_vec(a.as_ref(), &x, &mut y_scalar);
                let mut y = vec![0.0; n];
                let mut partial = vec![[0.0; 2]; n.div_ceil(3 * CHUNK)];
                let dot = b.mat_vec_dot(&x, &mut y, &mut partial);
                let x_abs: Vec<f64> = x.iter().map(|v| v.abs()).collect();
                let (mut bound, mut m) = (vec![0.0; n], vec![0.0; n]);
                symmetric_mat_vec(abs.as_ref(), &x_abs, &mut bound);
                symmetric_mat_vec(count.as_ref(), &vec![1.0; n], &mut m);
                for i in 0..n {
                    let tol = 2.0 * m[i] * f64::EPSILON * bound[i];
                    assert!((y[i] - y_scalar[i]).abs() <= tol, "n = {n}, row {i}");
                }
                // The product is deterministic: the same bits again.
                let mut again = vec![0.0; n];
                b.mat_vec_dot(&x, &mut again, &mut partial);
                assert_eq!(again, y);
                let expected: f64 = y_scalar.iter().zip(&x).map(|(y, x)| y * x).sum();
                assert!((dot - expected).abs() <= 1e-12 * expected.abs().max(1.0));
            }
        }
    }

    /// The AVX2 product (four lanes, the fourth dropped) and the baseline
    /// one (three lanes) give the same bits, including the
    /// last block row cut short by n.
    #[cfg(target_arch = "x86_64")]
    #[test]
    fn the_avx2_product_has_the_baseline_bits() {
        if !crate::linalg::has_avx2() {
            eprintln!("no AVX2 on this CPU: nothing to compare");
            return;
        }
        for (n, seed) in [(1, 11), (5, 12), (301, 13), (3 * 3072 + 1, 14)] {
            let a = random_symmetric(n, seed);
            let mut b = BlockCsc3::new();
            b.update(a.as_ref()).unwrap();
            let x: Vec<f64> = (0..n)
                .map(|i| ((i * 13) % 17) as f64 * 0.37 - 2.9)
                .collect();
            for (c, _) in x.chunks(3 * CHUNK).enumerate() {
                let len = (n - c * 3 * CHUNK).min(3 * CHUNK);
                let (mut narrow, mut wide) = (vec![0.0; len], vec![0.0; len]);
                let d3 = b.chunk_product_baseline(c, &x, &mut narrow);
                // SAFETY: AVX2 checked above.
                let d4 = unsafe { b.chunk_product_avx2(c, &x, &mut wide) };
                assert_eq!(d3.to_bits(), d4.to_bits(), "n = {n}, chunk {c}");
                let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
                assert_eq!(bits(&narrow), bits(&wide), "n = {n}, chunk {c}");
            }
        }
    }

    #[test]
    fn new_values_on_the_same_pattern_are_refilled_and_a_new_pattern_is_analyzed() {
        let a = random_symmetric(50, 7);
        let mut b = BlockCsc3::new();
        b.update(a.as_ref()).unwrap();
        // Same pattern, doubled values.
        let doubled = SparseColMat::<usize, f64>::new(
            a.symbolic().to_owned().unwrap(),
            a.val().iter().map(|v| 2.0 * v).collect(),
        );
        b.update(doubled.as_ref()).unwrap();
        let x: Vec<f64> = (0..50).map(|i| i as f64 * 0.1 - 2.0).collect();
        let (mut y, mut y_ref) = (vec![0.0; 50], vec![0.0; 50]);
        let mut partial = vec![[0.0; 2]; 1];
        // The refilled copy multiplies exactly as a fresh copy of the new
        // values does (the same blocks in the same order, bit for bit).
        let fresh = |m: &SparseColMat<usize, f64>, x: &[f64]| {
            let mut f = BlockCsc3::new();
            f.update(m.as_ref()).unwrap();
            let mut y = vec![0.0; x.len()];
            f.mat_vec_dot(x, &mut y, &mut [[0.0; 2]; 1]);
            y
        };
        b.mat_vec_dot(&x, &mut y, &mut partial);
        assert_eq!(y, fresh(&doubled, &x));
        // And it is the doubled matrix's product (to rounding).
        symmetric_mat_vec(doubled.as_ref(), &x, &mut y_ref);
        for (y, r) in y.iter().zip(&y_ref) {
            assert!((y - r).abs() <= 1e-12 * r.abs().max(1.0), "{y} vs {r}");
        }
        // Another pattern and size.
        let c = random_symmetric(31, 8);
        b.update(c.as_ref()).unwrap();
        assert_eq!(b.nrows(), 31);
        let x = vec![1.0; 31];
        let mut y = vec![0.0; 31];
        b.mat_vec_dot(&x, &mut y, &mut partial);
        assert_eq!(y, fresh(&c, &x));
    }
}
