//! Sparse symmetric linear solvers behind one small trait.
//!
//! - [`Cholesky`]: faer's sparse LLᵀ. The symbolic analysis (nested
//!   dissection or AMD ordering, elimination tree, supernodes) is computed
//!   once per sparsity pattern and reused; each solve refactors numerically
//!   into preallocated storage, split for a fixed number of tasks
//!   ([`Cholesky::factor_threads`]), so the factor is bit-identical for any
//!   rayon pool. When the matrix is not numerically positive definite
//!   (projection off, or rigid modes in a quasi-static problem), it retries
//!   with a diagonal shift A + τI, τ = 10⁻⁸ · max|Aᵢᵢ| multiplied by 100 per
//!   retry (at most 8 retries); the shift used is reported. A + τI is
//!   positive definite for τ > −λ_min, so the Newton direction stays a
//!   descent direction.
//! - [`Pcg`]: conjugate gradients on the symmetric CSC matrix (both
//!   triangles stored), preconditioned by 3×3 block Jacobi ([`BlockJacobi`])
//!   or point Jacobi, warm started, with a fixed or an Eisenstat–Walker
//!   ([`Forcing`]) tolerance, and deterministic parallel kernels (fixed
//!   chunks, partial sums added in order). On negative curvature (pᵀAp ≤ 0)
//!   it stops and returns the current iterate, or the preconditioned
//!   gradient direction M⁻¹b on the first iteration (truncated-Newton CG,
//!   Nocedal & Wright §7.1), which is still a descent direction for Newton.
//! - [`Auto`], the default of [`crate::newton::Newton`]: Cholesky below
//!   [`AUTO_PCG_FROM`] unknowns, inexact-Newton PCG from there.

use super::Pattern;
pub use super::block_csc::BlockCsc3;
pub use super::block_jacobi::BlockJacobi;
use crate::error::{Error, LinearSolveFailure, Result};
use faer::dyn_stack::{MemBuffer, MemStack, StackReq};
use faer::linalg::cholesky::llt::factor::LltRegularization;
use faer::sparse::SparseColMatRef;
use faer::sparse::linalg::cholesky::{
    CholeskySymbolicParams, SymbolicCholesky, SymmetricOrdering, factorize_symbolic_cholesky,
};
use faer::{Conj, MatMut, Side};
use rayon::prelude::*;
use std::time::{Duration, Instant};

/// What one linear solve did.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct LinearSolveInfo {
    /// Iterations (CG) or factorization attempts (Cholesky: 1 + retries).
    pub iterations: usize,
    /// Diagonal shift τ added before the successful factorization (0 when
    /// none was needed).
    pub shift: f64,
    /// Relative residual ‖b − A x‖ / ‖b‖ reached (CG; 0 for Cholesky, which
    /// is direct).
    pub residual: f64,
    /// Relative tolerance the solve was asked to reach (CG: fixed, or the
    /// Eisenstat–Walker η of this Newton iteration; 0 for Cholesky).
    pub tolerance: f64,
    /// `false` when CG hit its iteration limit or negative curvature.
    pub converged: bool,
    /// `true` when CG met a direction of non-positive curvature (pᵀAp ≤ 0):
    /// A is not positive definite, and x is the truncated iterate.
    pub negative_curvature: bool,
    /// Wall time of the solve (factorization included).
    pub time: Duration,
}

/// A solver for A x = b with A sparse symmetric (both triangles stored).
pub trait LinearSolver: Send {
    /// Short name for reports.
    fn name(&self) -> &str;

    /// Solves A x = b into `x`. Implementations keep any pattern-dependent
    /// analysis between calls while the pattern of `a` is unchanged.
    fn solve(
        &mut self,
        a: SparseColMatRef<'_, usize, f64>,
        b: &[f64],
        x: &mut [f64],
    ) -> Result<LinearSolveInfo>;

    /// Announces that the systems solved next belong to a new nonlinear
    /// solve (a new time step or load step); [`crate::newton::Newton`]
    /// calls it at the start of every minimization. Iterative solvers reset
    /// their forcing term and pick their warm start by it; the default does
    /// nothing.
    fn begin_sequence(&mut self) {}

    /// Whether a matrix that is not positive definite may be regularized
    /// and solved anyway (Cholesky's diagonal shift; `true` by default) or
    /// should fail at once. [`crate::newton::Newton`] turns it off while it
    /// probes the exact Hessian (projection on demand), so that a failed
    /// probe costs one factorization, not a ladder of shifted retries. The
    /// default does nothing (CG reports negative curvature either way).
    fn set_regularization(&mut self, _allowed: bool) {}
}

/// Fill-reducing ordering of [`Cholesky`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum FillOrdering {
    /// faer's approximate minimum degree.
    Amd,
    /// Nested dissection by BFS level structures ([`nested_dissection`]),
    /// usually less fill than AMD on volume meshes.
    #[default]
    NestedDissection,
}

/// Sparse Cholesky LLᵀ (faer), symbolic analysis once per pattern, with a
/// shift-and-retry fallback for matrices that are not positive definite
/// (see the [module docs](self)).
pub struct Cholesky {
    /// Fill-reducing ordering used by the next symbolic analysis (default
    /// [`FillOrdering::NestedDissection`]).
    pub ordering: FillOrdering,
    pattern: Pattern,
    symbolic: Option<SymbolicCholesky<usize>>,
    factor: Vec<f64>,
    shifted: Vec<f64>,
    diagonal: Vec<usize>,
    stack: MemBuffer,
    rhs: Vec<f64>,
    /// Initial relative shift τ₀ / max|Aᵢᵢ| (default 10⁻⁸).
    pub initial_shift: f64,
    /// Factor by which τ grows per retry (default 100).
    pub shift_growth: f64,
    /// Maximum number of shifted retries (default 8).
    pub max_retries: usize,
    /// Threads the numeric factorization and the triangular solves are
    /// split for (default 1: sequential). faer splits its dense supernode
    /// kernels into this many tasks whatever the size of the rayon pool that
    /// runs them, so the result depends on this number only, never on the
    /// pool: bit-identical for any thread count.
    pub factor_threads: usize,
    /// See [`LinearSolver::set_regularization`].
    regularize: bool,
}

impl std::fmt::Debug for Cholesky {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Cholesky")
            .field("n", &self.pattern.n)
            .field("factor_len", &self.factor.len())
            .field("initial_shift", &self.initial_shift)
            .finish()
    }
}

impl Default for Cholesky {
    fn default() -> Self {
        Self::new()
    }
}

impl Cholesky {
    /// A solver with no analysis yet (done on the first solve).
    pub fn new() -> Self {
        Self {
            ordering: FillOrdering::default(),
            pattern: Pattern::default(),
            symbolic: None,
            factor: Vec::new(),
            shifted: Vec::new(),
            diagonal: Vec::new(),
            stack: MemBuffer::new(StackReq::empty()),
            rhs: Vec::new(),
            initial_shift: 1e-8,
            shift_growth: 100.0,
            max_retries: 8,
            factor_threads: 1,
            regularize: true,
        }
    }

    /// The faer parallelism of the numeric phase (see
    /// [`Cholesky::factor_threads`]).
    fn par(&self) -> faer::Par {
        match self.factor_threads {
            0 | 1 => faer::Par::Seq,
            k => faer::Par::rayon(k),
        }
    }

    fn analyze(&mut self, a: SparseColMatRef<'_, usize, f64>) -> Result<()> {
        let s = a.symbolic();
        let (fwd, inv);
        let ordering = match self.ordering {
            FillOrdering::Amd => SymmetricOrdering::Amd,
            FillOrdering::NestedDissection => {
                fwd = nested_dissection(a.nrows(), s.col_ptr(), s.row_idx());
                let mut i = vec![0usize; fwd.len()];
                for (k, &v) in fwd.iter().enumerate() {
                    i[v] = k;
                }
                inv = i;
                SymmetricOrdering::Custom(faer::perm::PermRef::new_checked(&fwd, &inv, a.nrows()))
            }
        };
        let symbolic = factorize_symbolic_cholesky(
            s,
            Side::Lower,
            ordering,
            CholeskySymbolicParams::default(),
        )
        .map_err(LinearSolveFailure::Symbolic)?;
        let par = self.par();
        let req = StackReq::any_of(&[
            symbolic.factorize_numeric_llt_scratch::<f64>(par, Default::default()),
            symbolic.solve_in_place_scratch::<f64>(1, par),
        ]);
        self.stack =
            MemBuffer::try_new(req).map_err(|_| LinearSolveFailure::OutOfMemory("Cholesky"))?;
        self.factor = vec![0.0; symbolic.len_val()];
        self.shifted = vec![0.0; a.symbolic().row_idx().len()];
        self.diagonal = (0..a.ncols())
            .map(|j| {
                let rows = a.symbolic().row_idx_of_col_raw(j);
                let start = a.symbolic().col_ptr()[j];
                rows.iter()
                    .position(|&i| i == j)
                    .map(|p| start + p)
                    .ok_or_else(|| LinearSolveFailure::MissingDiagonal { column: j }.into())
            })
            .collect::<Result<_>>()?;
        self.rhs = vec![0.0; a.nrows()];
        self.pattern = Pattern::of(a);
        self.symbolic = Some(symbolic);
        Ok(())
    }

    /// Number of stored values of the factor L (after the first solve).
    pub fn factor_len(&self) -> usize {
        self.factor.len()
    }

    /// Numeric factorization of `values` (on the analyzed pattern).
    fn factorize(&mut self, values: Option<&[f64]>, a: SparseColMatRef<'_, usize, f64>) -> bool {
        let par = self.par();
        let symbolic = self.symbolic.as_ref().expect("analyzed");
        let m = match values {
            Some(v) => SparseColMatRef::new(a.symbolic(), v),
            None => a,
        };
        symbolic
            .factorize_numeric_llt::<f64>(
                &mut self.factor,
                m,
                Side::Lower,
                LltRegularization::default(),
                par,
                MemStack::new(&mut self.stack),
                Default::default(),
            )
            .is_ok()
    }
}

impl LinearSolver for Cholesky {
    fn name(&self) -> &str {
        "cholesky"
    }

    fn set_regularization(&mut self, allowed: bool) {
        self.regularize = allowed;
    }

    fn solve(
        &mut self,
        a: SparseColMatRef<'_, usize, f64>,
        b: &[f64],
        x: &mut [f64],
    ) -> Result<LinearSolveInfo> {
        let start = Instant::now();
        let n = a.nrows();
        if b.len() != n || x.len() != n || a.ncols() != n {
            return Err(Error::SizeMismatch {
                context: "Cholesky::solve".into(),
                expected: n,
                got: b.len(),
            });
        }
        if n == 0 {
            return Ok(LinearSolveInfo {
                converged: true,
                time: start.elapsed(),
                ..Default::default()
            });
        }
        if self.symbolic.is_none() || !self.pattern.matches(a) {
            self.analyze(a)?;
        }
        let mut attempts = 1;
        let mut shift = 0.0;
        if !self.factorize(None, a) {
            if !self.regularize {
                return Err(LinearSolveFailure::NotPositiveDefinite { shift: 0.0 }.into());
            }
            let max_diag = self
                .diagonal
                .iter()
                .map(|&p| a.val()[p].abs())
                .fold(0.0, f64::max)
                .max(f64::MIN_POSITIVE);
            shift = self.initial_shift * max_diag;
            let mut ok = false;
            for _ in 0..self.max_retries {
                attempts += 1;
                self.shifted.copy_from_slice(a.val());
                for &p in &self.diagonal {
                    self.shifted[p] += shift;
                }
                let shifted = std::mem::take(&mut self.shifted);
                ok = self.factorize(Some(&shifted), a);
                self.shifted = shifted;
                if ok {
                    break;
                }
                shift *= self.shift_growth;
            }
            if !ok {
                return Err(LinearSolveFailure::NotPositiveDefinite { shift }.into());
            }
        }
        let par = self.par();
        let symbolic = self.symbolic.as_ref().expect("analyzed");
        let llt = faer::sparse::linalg::cholesky::LltRef::new(symbolic, &self.factor);
        self.rhs.copy_from_slice(b);
        let rhs = MatMut::from_column_major_slice_mut(&mut self.rhs, n, 1);
        llt.solve_in_place_with_conj(Conj::No, rhs, par, MemStack::new(&mut self.stack));
        x.copy_from_slice(&self.rhs);
        if !x.iter().all(|v| v.is_finite()) {
            return Err(LinearSolveFailure::NonFinite("Cholesky solution").into());
        }
        Ok(LinearSolveInfo {
            iterations: attempts,
            shift,
            residual: 0.0,
            tolerance: 0.0,
            converged: true,
            negative_curvature: false,
            time: start.elapsed(),
        })
    }
}

/// Sets of at most this many nodes are not dissected further.
const DISSECTION_LEAF: usize = 128;

/// A nested-dissection ordering of the graph of a symmetric sparsity
/// pattern (CSC, both triangles): `order[k]` is the node eliminated k-th.
///
/// George & Liu's automatic nested dissection: from a pseudo-peripheral
/// node (found by repeated BFS), the BFS level structure is cut at its
/// smallest level that leaves ≥ 30 % of the nodes on each side (the median
/// level otherwise); that level is a separator, ordered after the two
/// halves, which are dissected recursively down to 128 nodes. Disconnected
/// parts are handled one component at a time.
pub fn nested_dissection(n: usize, col_ptr: &[usize], row_idx: &[usize]) -> Vec<usize> {
    struct Graph<'a> {
        col_ptr: &'a [usize],
        row_idx: &'a [usize],
        part: Vec<u32>,
        level: Vec<u32>,
        next_part: u32,
        order: Vec<usize>,
        queue: Vec<usize>,
    }
    impl Graph<'_> {
        fn neighbors(&self, v: usize) -> &[usize] {
            &self.row_idx[self.col_ptr[v]..self.col_ptr[v + 1]]
        }
        /// BFS inside part `p` from `start`; fills `level` and `queue`
        /// (visit order); returns the number of levels.
        fn bfs(&mut self, p: u32, start: usize, visited: u32) -> u32 {
            self.queue.clear();
            self.queue.push(start);
            self.level[start] = 0;
            self.part[start] = visited;
            let mut head = 0;
            let mut depth = 0;
            while head < self.queue.len() {
                let v = self.queue[head];
                head += 1;
                let lv = self.level[v];
                depth = depth.max(lv + 1);
                for k in self.col_ptr[v]..self.col_ptr[v + 1] {
                    let w = self.row_idx[k];
                    if self.part[w] == p {
                        self.part[w] = visited;
                        self.level[w] = lv + 1;
                        self.queue.push(w);
                    }
                }
            }
            depth
        }
        fn dissect(&mut self, nodes: Vec<usize>) {
            if nodes.len() <= DISSECTION_LEAF {
                self.order.extend_from_slice(&nodes);
                return;
            }
            let p = self.fresh();
            for &v in &nodes {
                self.part[v] = p;
            }
            // Pseudo-peripheral start: repeat BFS from a min-degree node of
            // the last level while the depth grows.
            let mut start = nodes[0];
            let mut depth = 0;
            let mut reached;
            loop {
                let visited = self.fresh();
                let d = self.bfs(p, start, visited);
                reached = self.queue.clone();
                for &v in &reached {
                    self.part[v] = p;
                }
                if d <= depth {
                    break;
                }
                depth = d;
                let last = reached
                    .iter()
                    .copied()
                    .filter(|&v| self.level[v] + 1 == d)
                    .min_by_key(|&v| self.neighbors(v).len())
                    .expect("non-empty level");
                if last == start {
                    break;
                }
                start = last;
            }
            let visited = self.fresh();
            let depth = self.bfs(p, start, visited);
            let reached = self.queue.clone();
            if reached.len() < nodes.len() {
                // Disconnected: this component, then the rest.
                let rest: Vec<usize> = nodes
                    .iter()
                    .copied()
                    .filter(|&v| self.part[v] == p)
                    .collect();
                for &v in &reached {
                    self.part[v] = p;
                }
                self.dissect(reached);
                self.dissect(rest);
                return;
            }
            // Separator: the smallest level whose cut leaves at least 30 %
            // of the nodes on either side (the median level if none).
            let mut count = vec![0usize; depth as usize];
            for &v in &reached {
                count[self.level[v] as usize] += 1;
            }
            let total = reached.len();
            let (mut below, mut best, mut median) = (0usize, None::<(usize, usize)>, None);
            for (l, &c) in count.iter().enumerate() {
                let above = total - below - c;
                if median.is_none() && below + c > total / 2 {
                    median = Some(l);
                }
                if 10 * below >= 3 * total
                    && 10 * above >= 3 * total
                    && best.is_none_or(|(_, bc)| c < bc)
                {
                    best = Some((l, c));
                }
                below += c;
            }
            let m = best.map(|(l, _)| l).or(median).unwrap_or(0) as u32;
            if m == 0 || m + 1 >= depth {
                self.order.extend_from_slice(&nodes);
                return;
            }
            let (mut a, mut b, mut sep) = (Vec::new(), Vec::new(), Vec::new());
            for &v in &reached {
                match self.level[v].cmp(&m) {
                    std::cmp::Ordering::Less => a.push(v),
                    std::cmp::Ordering::Equal => sep.push(v),
                    std::cmp::Ordering::Greater => b.push(v),
                }
            }
            self.dissect(a);
            self.dissect(b);
            self.order.extend_from_slice(&sep);
        }
        fn fresh(&mut self) -> u32 {
            self.next_part += 1;
            self.next_part
        }
    }
    let mut g = Graph {
        col_ptr,
        row_idx,
        part: vec![0; n],
        level: vec![0; n],
        next_part: 0,
        order: Vec::with_capacity(n),
        queue: Vec::with_capacity(n),
    };
    g.dissect((0..n).collect());
    debug_assert_eq!(g.order.len(), n);
    g.order
}

/// Preconditioner of [`Pcg`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Preconditioner {
    /// Point Jacobi, M = diag(A).
    Jacobi,
    /// 3×3 block Jacobi, one block per vertex ([`BlockJacobi`]).
    #[default]
    BlockJacobi,
}

/// How [`Pcg`] picks the relative tolerance η of each solve.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Forcing {
    /// Every solve to [`Pcg::tolerance`].
    Fixed,
    /// Eisenstat–Walker (1996), choice 2, for inexact Newton: the first
    /// solve of a sequence (see [`LinearSolver::begin_sequence`]) uses
    /// η₀ = `eta_max`, then η_k = γ (‖b_k‖ / ‖b_{k−1}‖)^α (b = −∇e, so this
    /// is the gradient reduction of the last Newton step), safeguarded by
    /// η_k ≥ γ η_{k−1}^α when γ η_{k−1}^α > 0.1, and clamped to
    /// [[`Pcg::tolerance`], `eta_max`]. Early Newton iterations, far from
    /// the solution, are solved loosely; the last ones tightly.
    EisenstatWalker {
        /// γ ∈ (0, 1] (EW recommend 0.9).
        gamma: f64,
        /// α ∈ (1, 2] (EW recommend 2).
        alpha: f64,
        /// Largest η (EW recommend < 1).
        eta_max: f64,
    },
}

impl Forcing {
    /// Eisenstat–Walker with γ = 0.9, α = 2 and η_max = `eta_max`.
    pub fn eisenstat_walker(eta_max: f64) -> Self {
        Forcing::EisenstatWalker {
            gamma: 0.9,
            alpha: 2.0,
            eta_max,
        }
    }
}

/// Rows per parallel chunk of the CG kernels: fixed (a multiple of 3, the
/// block size), so partial sums are formed over the same index ranges and
/// added in the same order for any thread count.
const CG_CHUNK: usize = 3 * 1024;

/// Restarts of [`Pcg`] from the true residual when the recurrence residual
/// has converged but b − A x has not.
const MAX_RESTARTS: usize = 3;

/// Preconditioned conjugate gradients (see the [module docs](self)):
/// [`Preconditioner::BlockJacobi`] by default, warm started from the
/// previous solution scaled to minimize the quadratic model, with a fixed
/// or an [Eisenstat–Walker](Forcing::EisenstatWalker) relative tolerance.
///
/// Every reduction is a sum of per-chunk partial sums over fixed index
/// ranges, added in order: the iterates are bit-identical for any number
/// of threads.
#[derive(Debug, Clone)]
pub struct Pcg {
    /// Relative residual tolerance ‖b − A x‖ ≤ tol ‖b‖ (default 10⁻⁸); with
    /// [`Forcing::EisenstatWalker`] the smallest η used.
    pub tolerance: f64,
    /// Iteration limit (default 10 000).
    pub max_iterations: usize,
    /// The preconditioner (default [`Preconditioner::BlockJacobi`]).
    pub preconditioner: Preconditioner,
    /// The tolerance rule (default [`Forcing::Fixed`]).
    pub forcing: Forcing,
    /// Start from α x_prev, with x_prev the previous solution (the previous
    /// Newton direction; at the start of a sequence, the first solution of
    /// the previous sequence: the previous time step's first direction) and
    /// α = bᵀx_prev / x_prevᵀA x_prev the minimizer of the quadratic model
    /// along it, when α > 0 (default `true`). Costs one product with A.
    pub warm_start: bool,
    r: Vec<f64>,
    z: Vec<f64>,
    p: Vec<f64>,
    q: Vec<f64>,
    inv_diag: Vec<f64>,
    blocks: BlockJacobi,
    matrix: BlockCsc3,
    partial: Vec<[f64; 2]>,
    last: Vec<f64>,
    first: Vec<f64>,
    previous_first: Vec<f64>,
    at_first: bool,
    previous_b_norm: f64,
    previous_eta: f64,
}

impl Default for Pcg {
    fn default() -> Self {
        Self::new(1e-8, 10_000)
    }
}

impl Pcg {
    /// Block-Jacobi CG to relative tolerance `tolerance` ([`Forcing::Fixed`])
    /// in at most `max_iterations`, warm started, checked: the settings
    /// [`solve`](LinearSolver::solve) would reject are rejected here already.
    ///
    /// Errors: [`Error::InvalidParameter`] (`"tolerance"` unless finite and
    /// ≥ 0, `"max_iterations"` if 0).
    pub fn try_new(tolerance: f64, max_iterations: usize) -> Result<Self> {
        let pcg = Self::new(tolerance, max_iterations);
        pcg.validate()?;
        Ok(pcg)
    }

    /// The settings check of [`try_new`](Self::try_new), run by every solve
    /// (the fields are public): the tolerance, the iteration limit and the
    /// [`Forcing`] parameters.
    fn validate(&self) -> Result<()> {
        if !(self.tolerance.is_finite() && self.tolerance >= 0.0) {
            return Err(Error::InvalidParameter {
                name: "tolerance",
                value: self.tolerance,
                reason: "the PCG tolerance must be finite and >= 0",
            });
        }
        if self.max_iterations == 0 {
            return Err(Error::InvalidParameter {
                name: "max_iterations",
                value: 0.0,
                reason: "PCG needs at least one iteration",
            });
        }
        if let Forcing::EisenstatWalker {
            gamma,
            alpha,
            eta_max,
        } = self.forcing
        {
            if !(gamma > 0.0 && gamma <= 1.0) {
                return Err(Error::InvalidParameter {
                    name: "forcing.gamma",
                    value: gamma,
                    reason: "the Eisenstat-Walker gamma must lie in (0, 1]",
                });
            }
            if !(alpha > 1.0 && alpha <= 2.0) {
                return Err(Error::InvalidParameter {
                    name: "forcing.alpha",
                    value: alpha,
                    reason: "the Eisenstat-Walker alpha must lie in (1, 2]",
                });
            }
            if !(eta_max.is_finite() && eta_max > 0.0) {
                return Err(Error::InvalidParameter {
                    name: "forcing.eta_max",
                    value: eta_max,
                    reason: "the Eisenstat-Walker eta_max must be finite and > 0",
                });
            }
        }
        Ok(())
    }

    /// Block-Jacobi CG to relative tolerance `tolerance` ([`Forcing::Fixed`])
    /// in at most `max_iterations`, warm started (unchecked until the first
    /// solve; see [`try_new`](Self::try_new)).
    pub fn new(tolerance: f64, max_iterations: usize) -> Self {
        Self {
            tolerance,
            max_iterations,
            preconditioner: Preconditioner::default(),
            forcing: Forcing::Fixed,
            warm_start: true,
            r: Vec::new(),
            z: Vec::new(),
            p: Vec::new(),
            q: Vec::new(),
            inv_diag: Vec::new(),
            blocks: BlockJacobi::new(),
            matrix: BlockCsc3::new(),
            partial: Vec::new(),
            last: Vec::new(),
            first: Vec::new(),
            previous_first: Vec::new(),
            at_first: true,
            previous_b_norm: 0.0,
            previous_eta: 0.0,
        }
    }

    /// The inexact-Newton configuration used by [`Auto`] for large systems:
    /// block Jacobi, warm starts, [`Forcing::eisenstat_walker`] with
    /// η_max = 0.1, down to η = 10⁻⁸.
    pub fn inexact_newton() -> Self {
        let mut pcg = Self::new(1e-8, 10_000);
        pcg.forcing = Forcing::eisenstat_walker(0.1);
        pcg
    }

    /// The relative tolerance of the next solve, for a right-hand side of
    /// norm `b_norm`.
    fn next_eta(&mut self, b_norm: f64) -> f64 {
        let eta = match self.forcing {
            Forcing::Fixed => self.tolerance,
            Forcing::EisenstatWalker {
                gamma,
                alpha,
                eta_max,
            } => {
                let eta = if self.at_first || self.previous_b_norm <= 0.0 {
                    eta_max
                } else {
                    let mut eta = gamma * (b_norm / self.previous_b_norm).powf(alpha);
                    let guard = gamma * self.previous_eta.powf(alpha);
                    if guard > 0.1 {
                        eta = eta.max(guard);
                    }
                    eta.min(eta_max)
                };
                eta.max(self.tolerance)
            }
        };
        self.previous_b_norm = b_norm;
        self.previous_eta = eta;
        eta
    }
}

/// z = M⁻¹ r on the rows from `first_row` (a multiple of 3).
fn precondition(
    kind: Preconditioner,
    blocks: &BlockJacobi,
    inv_diag: &[f64],
    first_row: usize,
    r: &[f64],
    z: &mut [f64],
) {
    match kind {
        Preconditioner::BlockJacobi => blocks.apply_range(first_row, r, z),
        Preconditioner::Jacobi => {
            for ((z, r), d) in z.iter_mut().zip(r).zip(&inv_diag[first_row..]) {
                *z = d * r;
            }
        }
    }
}

/// y = A x for a symmetric CSC matrix with both triangles stored, computed
/// as yⱼ = Σᵢ Aᵢⱼ xᵢ (column j = row j), in parallel over j: deterministic.
pub fn symmetric_mat_vec(a: SparseColMatRef<'_, usize, f64>, x: &[f64], y: &mut [f64]) {
    let s = a.symbolic();
    let (col_ptr, row_idx, val) = (s.col_ptr(), s.row_idx(), a.val());
    y.par_chunks_mut(1024).enumerate().for_each(|(c, chunk)| {
        for (k, yj) in chunk.iter_mut().enumerate() {
            let j = c * 1024 + k;
            let mut acc = 0.0;
            for p in col_ptr[j]..col_ptr[j + 1] {
                acc += val[p] * x[row_idx[p]];
            }
            *yj = acc;
        }
    });
}

/// Σ aᵢbᵢ and Σ bᵢ² by fixed chunks, added in order.
fn dot2(a: &[f64], b: &[f64], partial: &mut [[f64; 2]]) -> (f64, f64) {
    partial
        .par_iter_mut()
        .zip(a.par_chunks(CG_CHUNK).zip(b.par_chunks(CG_CHUNK)))
        .for_each(|(part, (a, b))| {
            let (mut ab, mut bb) = (0.0, 0.0);
            for (x, y) in a.iter().zip(b) {
                ab += x * y;
                bb += y * y;
            }
            *part = [ab, bb];
        });
    partial
        .iter()
        .fold((0.0, 0.0), |(s, t), p| (s + p[0], t + p[1]))
}

impl LinearSolver for Pcg {
    fn name(&self) -> &str {
        "pcg"
    }

    fn begin_sequence(&mut self) {
        std::mem::swap(&mut self.first, &mut self.previous_first);
        self.at_first = true;
    }

    fn solve(
        &mut self,
        a: SparseColMatRef<'_, usize, f64>,
        b: &[f64],
        x: &mut [f64],
    ) -> Result<LinearSolveInfo> {
        let start = Instant::now();
        self.validate()?;
        let n = a.nrows();
        if b.len() != n || x.len() != n || a.ncols() != n {
            return Err(Error::SizeMismatch {
                context: "Pcg::solve".into(),
                expected: n,
                got: b.len(),
            });
        }
        for v in [&mut self.r, &mut self.z, &mut self.p, &mut self.q] {
            v.resize(n, 0.0);
        }
        self.partial.resize(n.div_ceil(CG_CHUNK), [0.0; 2]);
        // The products with A run on its 3×3-block copy (about half the
        // memory traffic of the scalar product).
        self.matrix.update(a).ok_or(Error::IndexOverflow {
            what: "PCG block rows",
            count: n.div_ceil(3),
        })?;
        match self.preconditioner {
            Preconditioner::BlockJacobi => self.blocks.update(a),
            Preconditioner::Jacobi => {
                self.inv_diag.resize(n, 0.0);
                let s = a.symbolic();
                for j in 0..n {
                    let rows = s.row_idx_of_col_raw(j);
                    let d = rows
                        .iter()
                        .position(|&i| i == j)
                        .map(|p| a.val()[s.col_ptr()[j] + p])
                        .unwrap_or(0.0);
                    self.inv_diag[j] = if d > 0.0 && d.is_finite() {
                        1.0 / d
                    } else {
                        1.0
                    };
                }
            }
        }
        let (_, bb) = dot2(b, b, &mut self.partial);
        let b_norm = bb.sqrt();
        let eta = self.next_eta(b_norm);
        let mut info = LinearSolveInfo {
            converged: true,
            ..Default::default()
        };
        x.fill(0.0);
        self.r.copy_from_slice(b);
        if b_norm == 0.0 {
            info.time = start.elapsed();
            return Ok(info);
        }
        // Warm start: x₀ = α x_prev along the previous solution.
        let guess = if self.at_first {
            &self.previous_first
        } else {
            &self.last
        };
        if self.warm_start && guess.len() == n {
            self.p.copy_from_slice(guess);
            let pap = self
                .matrix
                .mat_vec_dot(&self.p, &mut self.q, &mut self.partial);
            let (bp, _) = dot2(b, &self.p, &mut self.partial);
            let alpha = bp / pap;
            if pap > 0.0 && alpha > 0.0 && alpha.is_finite() {
                for j in 0..n {
                    x[j] = alpha * self.p[j];
                    self.r[j] = b[j] - alpha * self.q[j];
                }
            }
        }
        {
            let (blocks, inv_diag, kind) = (&self.blocks, &self.inv_diag, self.preconditioner);
            self.z
                .par_chunks_mut(CG_CHUNK)
                .zip(self.r.par_chunks(CG_CHUNK))
                .enumerate()
                .for_each(|(c, (z, r))| precondition(kind, blocks, inv_diag, c * CG_CHUNK, r, z));
        }
        self.p.copy_from_slice(&self.z);
        let (mut rz, rr) = dot2(&self.z, &self.r, &mut self.partial);
        let mut r_norm = rr.sqrt();
        let mut k = 0;
        let mut restarts = 0;
        while k < self.max_iterations {
            if r_norm <= eta * b_norm {
                // The recurrence residual drifts from b − A x on
                // ill-conditioned systems: check the true one, and restart
                // CG from it if it is not there yet.
                self.matrix.mat_vec_dot(x, &mut self.q, &mut self.partial);
                for ((r, b), q) in self.r.iter_mut().zip(b).zip(&self.q) {
                    *r = b - q;
                }
                let (_, rr) = dot2(&self.r, &self.r, &mut self.partial);
                r_norm = rr.sqrt();
                if r_norm <= eta * b_norm || restarts == MAX_RESTARTS {
                    break;
                }
                restarts += 1;
                let (blocks, inv_diag, kind) = (&self.blocks, &self.inv_diag, self.preconditioner);
                self.z
                    .par_chunks_mut(CG_CHUNK)
                    .zip(self.r.par_chunks(CG_CHUNK))
                    .enumerate()
                    .for_each(|(c, (z, r))| {
                        precondition(kind, blocks, inv_diag, c * CG_CHUNK, r, z)
                    });
                self.p.copy_from_slice(&self.z);
                rz = dot2(&self.z, &self.r, &mut self.partial).0;
            }
            let pq = self
                .matrix
                .mat_vec_dot(&self.p, &mut self.q, &mut self.partial);
            if pq.is_nan() || pq <= 0.0 {
                // Negative curvature: truncated CG.
                if k == 0 && x.iter().all(|&v| v == 0.0) {
                    x.copy_from_slice(&self.z);
                }
                info.converged = false;
                info.negative_curvature = true;
                break;
            }
            let alpha = rz / pq;
            // x += α p, r −= α q, z = M⁻¹ r, with rᵀz and rᵀr per chunk.
            let (p, q) = (&self.p, &self.q);
            let (blocks, inv_diag, kind) = (&self.blocks, &self.inv_diag, self.preconditioner);
            self.partial
                .par_iter_mut()
                .zip(x.par_chunks_mut(CG_CHUNK))
                .zip(self.r.par_chunks_mut(CG_CHUNK))
                .zip(self.z.par_chunks_mut(CG_CHUNK))
                .enumerate()
                .for_each(|(c, (((part, x), r), z))| {
                    let lo = c * CG_CHUNK;
                    for (i, (x, r)) in x.iter_mut().zip(r.iter_mut()).enumerate() {
                        *x += alpha * p[lo + i];
                        *r -= alpha * q[lo + i];
                    }
                    precondition(kind, blocks, inv_diag, lo, r, z);
                    let (mut rz, mut rr) = (0.0, 0.0);
                    for (r, z) in r.iter().zip(z.iter()) {
                        rz += r * z;
                        rr += r * r;
                    }
                    *part = [rz, rr];
                });
            let (rz_new, rr) = self
                .partial
                .iter()
                .fold((0.0, 0.0), |(s, t), p| (s + p[0], t + p[1]));
            let beta = rz_new / rz;
            rz = rz_new;
            let z = &self.z;
            self.p
                .par_chunks_mut(CG_CHUNK)
                .enumerate()
                .for_each(|(c, p)| {
                    for (i, p) in p.iter_mut().enumerate() {
                        *p = z[c * CG_CHUNK + i] + beta * *p;
                    }
                });
            r_norm = rr.sqrt();
            k += 1;
        }
        if r_norm > eta * b_norm {
            info.converged = false;
        }
        info.iterations = k;
        info.residual = r_norm / b_norm;
        info.tolerance = eta;
        info.time = start.elapsed();
        if !x.iter().all(|v| v.is_finite()) {
            return Err(LinearSolveFailure::NonFinite("CG iterate").into());
        }
        self.last.clear();
        self.last.extend_from_slice(x);
        if self.at_first {
            self.first.clear();
            self.first.extend_from_slice(x);
            self.at_first = false;
        }
        Ok(info)
    }
}

/// Systems with at least this many unknowns go to [`Pcg`] in [`Auto`].
///
/// Measured (BENCHMARKS.md, session 5): on the Neo-Hookean benchmark cube,
/// one thread, PCG's step is 1.2× faster than Cholesky's at 2k unknowns and
/// 2–2.8× from 9k on. The threshold stays above the first crossover
/// because CG's iteration count grows with the condition number (stiff
/// contact barriers, cloth, 10⁴ modulus ratios), a direct solve's cost does
/// not, and below 10k unknowns a step costs tens of milliseconds either way.
pub const AUTO_PCG_FROM: usize = 10_000;

/// The default linear solver of [`crate::newton::Newton`]: sparse
/// [`Cholesky`] for systems of fewer than [`Auto::pcg_from`] unknowns,
/// inexact-Newton [`Pcg`] ([`Pcg::inexact_newton`]: block Jacobi, warm
/// starts, Eisenstat–Walker forcing) from there ([`AUTO_PCG_FROM`] says
/// why there).
#[derive(Debug)]
pub struct Auto {
    /// Size from which PCG is used (default [`AUTO_PCG_FROM`]).
    pub pcg_from: usize,
    /// The direct solver (its settings may be changed).
    pub cholesky: Cholesky,
    /// The iterative solver (its settings may be changed).
    pub pcg: Pcg,
    last_pcg: bool,
}

impl Default for Auto {
    fn default() -> Self {
        Self {
            pcg_from: AUTO_PCG_FROM,
            cholesky: Cholesky::new(),
            pcg: Pcg::inexact_newton(),
            last_pcg: false,
        }
    }
}

impl Auto {
    /// The automatic choice with the default threshold.
    pub fn new() -> Self {
        Self::default()
    }
}

impl LinearSolver for Auto {
    fn name(&self) -> &str {
        if self.last_pcg {
            "auto: pcg"
        } else {
            "auto: cholesky"
        }
    }

    fn begin_sequence(&mut self) {
        self.pcg.begin_sequence();
        self.cholesky.begin_sequence();
    }

    fn set_regularization(&mut self, allowed: bool) {
        self.pcg.set_regularization(allowed);
        self.cholesky.set_regularization(allowed);
    }

    fn solve(
        &mut self,
        a: SparseColMatRef<'_, usize, f64>,
        b: &[f64],
        x: &mut [f64],
    ) -> Result<LinearSolveInfo> {
        self.last_pcg = a.nrows() >= self.pcg_from;
        if self.last_pcg {
            self.pcg.solve(a, b, x)
        } else {
            self.cholesky.solve(a, b, x)
        }
    }
}
