//! Linear algebra for the solvers: PSD projection of element Hessians and the sparse linear
//! solvers.

pub mod block_csc;
pub mod block_jacobi;
pub mod linear_solver;
pub mod projection;

use faer::sparse::SparseColMatRef;

/// A small deterministic generator for the unit tests (no dependency,
/// reproducible): Knuth's MMIX linear congruential step, 53 bits of it.
#[cfg(test)]
pub(crate) struct Lcg(pub u64);

#[cfg(test)]
impl Lcg {
    /// The next number, uniform in [0, 1).
    pub(crate) fn unit(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// Whether this CPU has AVX2, for the kernels that carry an AVX2 build of
/// their own code (the block product, the element Hessian contraction, the
/// MPM transfers). Those builds enable AVX2 without FMA: no operation is
/// fused, so both builds round alike and give the same bits (each kernel's
/// unit test compares them). Checked once per process, then a cached load.
#[cfg(target_arch = "x86_64")]
#[inline]
pub(crate) fn has_avx2() -> bool {
    std::arch::is_x86_feature_detected!("avx2")
}

/// The sparsity pattern a solver (or a re-stored matrix) was built for:
/// rebuilt only when a new matrix's pattern differs.
#[derive(Debug, Default, Clone, PartialEq)]
pub(crate) struct Pattern {
    n: usize,
    col_ptr: Vec<usize>,
    row_idx: Vec<usize>,
}

impl Pattern {
    /// `true` if `a` has this pattern.
    pub(crate) fn matches(&self, a: SparseColMatRef<'_, usize, f64>) -> bool {
        let s = a.symbolic();
        self.n == a.nrows() && self.col_ptr == s.col_ptr() && self.row_idx == s.row_idx()
    }

    /// The pattern of `a`.
    pub(crate) fn of(a: SparseColMatRef<'_, usize, f64>) -> Self {
        let s = a.symbolic();
        Self {
            n: a.nrows(),
            col_ptr: s.col_ptr().to_vec(),
            row_idx: s.row_idx().to_vec(),
        }
    }
}
