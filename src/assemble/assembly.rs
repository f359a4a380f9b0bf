//! Assembly of the global gradient and sparse Hessian from the element
//! blocks of a [`System`]'s terms.
//!
//! # How
//!
//! 1. Once ([`Assembly::new`], and lazily on the first Hessian request):
//!    collect every term's element DOFs; build the CSC pattern of the
//!    Hessian over the *free* DOFs (fixed DOFs are eliminated: rows and
//!    columns of fixed DOFs are dropped, and every free DOF has its diagonal
//!    entry, so masses can be added); and build two *gather maps* — for each
//!    global gradient entry and for each CSC value, the list of element-block
//!    entries that sum into it, in ascending element order.
//! 2. Each evaluation: every term writes its per-element gradients/Hessian
//!    blocks (packed lower triangles) into flat buffers (in parallel, [`Term::gradients`](crate::term::Term::gradients) /
//!    [`Term::hessians`](crate::term::Term::hessians)); then each output entry sums its sources in the
//!    fixed order of the gather map (in parallel over output entries; the
//!    upper triangle is then copied from the lower one). No
//!    allocation after the first evaluation, no atomics, no colouring, and
//!    the result is bit-identical for any number of threads.
//!
//! The Hessian is stored with both triangles (a plain symmetric CSC matrix,
//! usable by faer's Cholesky with either side and by matrix–vector
//! products). Its row/column `i` is free DOF [`free_dofs`](Assembly::free_dofs)`[i]`.

use crate::error::{Error, Result};
use crate::projection::Projection;
use crate::system::System;
use crate::term::{packed_index, packed_len};
use faer::sparse::{SparseColMat, SparseColMatRef, SymbolicSparseColMat};
use rayon::prelude::*;

/// Output entries per parallel task of a gather.
const GATHER_CHUNK: usize = 2048;

/// For each output entry i, the sources `src[ptr[i]..ptr[i + 1]]` (indices
/// into a block buffer) summed in that order.
#[derive(Debug, Clone, Default)]
struct Gather {
    ptr: Vec<usize>,
    src: Vec<u32>,
}

impl Gather {
    /// Builds the map from (source, output) pairs; each output sums its
    /// sources in the order the pairs come.
    fn new(num_outputs: usize, pairs: impl Iterator<Item = (usize, usize)> + Clone) -> Self {
        let mut ptr = vec![0usize; num_outputs + 1];
        for (_, t) in pairs.clone() {
            ptr[t + 1] += 1;
        }
        for i in 0..num_outputs {
            ptr[i + 1] += ptr[i];
        }
        let mut next = ptr.clone();
        let mut src = vec![0u32; ptr[num_outputs]];
        for (s, t) in pairs {
            src[next[t]] = s as u32;
            next[t] += 1;
        }
        Self { ptr, src }
    }

    /// out[i] = Σ buffer[src] over i's sources.
    fn apply(&self, buffer: &[f64], out: &mut [f64]) {
        debug_assert_eq!(out.len() + 1, self.ptr.len());
        out.par_chunks_mut(GATHER_CHUNK)
            .enumerate()
            .for_each(|(c, chunk)| {
                let base = c * GATHER_CHUNK;
                for (k, o) in chunk.iter_mut().enumerate() {
                    let i = base + k;
                    let mut s = 0.0;
                    for &j in &self.src[self.ptr[i]..self.ptr[i + 1]] {
                        s += buffer[j as usize];
                    }
                    *o = s;
                }
            });
    }
}

/// The Hessian part of an [`Assembly`], built on first use.
#[derive(Clone)]
struct HessianAssembly {
    /// Start of each term's blocks in `blocks` (len terms + 1).
    offsets: Vec<usize>,
    blocks: Vec<f64>,
    /// Gathers the lower triangle (and diagonal) of the CSC values.
    gather: Gather,
    /// (upper slot, lower slot): the upper triangle copied from the lower.
    mirror: Vec<(u32, u32)>,
    matrix: SparseColMat<usize, f64>,
    /// Position of each free DOF's diagonal entry in the CSC values.
    diagonal: Vec<usize>,
}

/// Reusable assembly state for one [`System`] (see the [module docs](self)).
///
/// ```
/// use ergon::prelude::*;
/// use ergon::{assembly::Assembly, energies::NeoHookean, mesh::tet_box, projection::Projection, System};
///
/// let mut sys = System::new();
/// let mesh = tet_box([2, 2, 2], Vector3::new(1.0, 1.0, 1.0));
/// sys.add_tet_mesh("cube", &mesh, NeoHookean::new(Lame::from_young_poisson(1e4, 0.3)?), 1.0)?;
/// sys.fix_vertex(0)?;
/// let mut asm = Assembly::new(&sys)?;
/// let mut g = vec![0.0; sys.num_dofs()];
/// let x = sys.positions().to_vec();
/// asm.gradient_hessian(&sys, &x, &mut g, Projection::Abs)?;
/// let h = asm.hessian();
/// assert_eq!(h.nrows(), sys.num_dofs() - 3);   // vertex 0 eliminated
/// # Ok::<(), ergon::Error>(())
/// ```
#[derive(Clone)]
pub struct Assembly {
    revision: u64,
    num_dofs: usize,
    /// Element DOFs of all terms, concatenated (term-major, element-major).
    dofs: Vec<usize>,
    /// Start of each term's entries in `dofs` / `gradients` (len terms + 1).
    offsets: Vec<usize>,
    gradients: Vec<f64>,
    gradient_gather: Gather,
    free: Vec<usize>,
    /// Full DOF → row of the reduced system (`usize::MAX` when fixed).
    reduced: Vec<usize>,
    hessian: Option<HessianAssembly>,
}

impl std::fmt::Debug for Assembly {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Assembly")
            .field("revision", &self.revision)
            .field("num_dofs", &self.num_dofs)
            .field("free", &self.free.len())
            .field("gradient_entries", &self.dofs.len())
            .field(
                "hessian_nnz",
                &self.hessian.as_ref().map(|h| h.matrix.val().len()),
            )
            .finish()
    }
}

impl Assembly {
    /// Collects the element DOFs of `system`'s terms and builds the gradient
    /// gather map (the Hessian pattern is built on first use). Errors with
    /// [`Error::IndexOverflow`] when there are more than 2³² block entries.
    pub fn new(system: &System) -> Result<Self> {
        let num_dofs = system.num_dofs();
        let mut offsets = vec![0usize];
        for t in system.terms() {
            offsets.push(offsets.last().unwrap() + t.len() * t.block_size());
        }
        let total = *offsets.last().unwrap();
        check_u32(total, "gradient entries")?;
        let mut dofs = vec![0usize; total];
        for (t, term) in system.terms().iter().enumerate() {
            term.dofs(&mut dofs[offsets[t]..offsets[t + 1]]);
        }
        if let Some(&d) = dofs.iter().find(|&&d| d >= num_dofs) {
            return Err(Error::IndexOutOfRange {
                index: d,
                len: num_dofs,
                context: "element DOF of a term".into(),
            });
        }
        let gradient_gather = Gather::new(num_dofs, dofs.iter().copied().enumerate());
        let free = system.free_dofs();
        let mut reduced = vec![usize::MAX; num_dofs];
        for (i, &d) in free.iter().enumerate() {
            reduced[d] = i;
        }
        Ok(Self {
            revision: system.revision(),
            num_dofs,
            gradients: vec![0.0; total],
            dofs,
            offsets,
            gradient_gather,
            free,
            reduced,
            hessian: None,
        })
    }

    /// `true` while `system`'s [`revision`](System::revision) matches the
    /// one this assembly was built for.
    pub fn is_current(&self, system: &System) -> bool {
        self.revision == system.revision() && self.num_dofs == system.num_dofs()
    }

    /// The assembly in `slot`, (re)built for `system` when missing or no
    /// longer [current](Self::is_current): what every solver keeps between
    /// steps so the pattern is built once per system revision.
    pub fn current<'a>(slot: &'a mut Option<Self>, system: &System) -> Result<&'a mut Self> {
        if !slot.as_ref().is_some_and(|a| a.is_current(system)) {
            *slot = Some(Self::new(system)?);
        }
        Ok(slot.as_mut().expect("built above"))
    }

    fn check_current(&self, system: &System) -> Result<()> {
        if self.is_current(system) {
            Ok(())
        } else {
            Err(Error::StaleEvaluator {
                built_for: self.revision,
                current: system.revision(),
            })
        }
    }

    /// The free DOFs, ascending: row/column i of the Hessian is DOF
    /// `free_dofs()[i]`.
    pub fn free_dofs(&self) -> &[usize] {
        &self.free
    }

    /// Full DOF → its row in the reduced system, `None` when fixed.
    pub fn reduced_index(&self, dof: usize) -> Option<usize> {
        self.reduced.get(dof).copied().filter(|&i| i != usize::MAX)
    }

    /// W(x) (same as [`System::energy`]).
    pub fn energy(&self, system: &System, x: &[f64]) -> f64 {
        system.energy(x)
    }

    /// ∇W(x) into `g` (all 3n DOFs, fixed ones included).
    ///
    /// Panics when `system` is not the one this assembly was built for
    /// (see [`is_current`](Self::is_current)) or on wrong buffer lengths.
    pub fn gradient(&mut self, system: &System, x: &[f64], g: &mut [f64]) {
        assert!(self.is_current(system), "stale assembly");
        assert_eq!(x.len(), self.num_dofs, "x length");
        assert_eq!(g.len(), self.num_dofs, "gradient length");
        for (t, term) in system.terms().iter().enumerate() {
            term.gradients(x, &mut self.gradients[self.offsets[t]..self.offsets[t + 1]]);
        }
        self.gather_gradient(system, g);
    }

    fn gather_gradient(&self, system: &System, g: &mut [f64]) {
        self.gradient_gather.apply(&self.gradients, g);
        for (d, gd) in g.iter_mut().enumerate() {
            *gd -= system.external_force(d);
        }
    }

    /// ∇W(x) into `g` (all 3n DOFs) and the Hessian ∇²W(x) over the free
    /// DOFs, every element block projected as `projection` says, into the
    /// matrix returned by [`hessian`](Self::hessian). The sparsity pattern is
    /// built on the first call; later calls only refill values.
    ///
    /// Errors when `system` changed structurally since
    /// [`new`](Self::new).
    pub fn gradient_hessian(
        &mut self,
        system: &System,
        x: &[f64],
        g: &mut [f64],
        projection: Projection,
    ) -> Result<()> {
        self.check_current(system)?;
        assert_eq!(x.len(), self.num_dofs, "x length");
        assert_eq!(g.len(), self.num_dofs, "gradient length");
        if self.hessian.is_none() {
            self.hessian = Some(self.build_hessian(system)?);
        }
        let hess = self.hessian.as_mut().expect("built above");
        for (t, term) in system.terms().iter().enumerate() {
            term.hessians(
                x,
                &mut self.gradients[self.offsets[t]..self.offsets[t + 1]],
                &mut hess.blocks[hess.offsets[t]..hess.offsets[t + 1]],
                projection,
            );
        }
        let hess = self.hessian.as_mut().expect("built above");
        let values = hess.matrix.val_mut();
        hess.gather.apply(&hess.blocks, values);
        for &(upper, lower) in &hess.mirror {
            values[upper as usize] = values[lower as usize];
        }
        self.gather_gradient(system, g);
        Ok(())
    }

    /// The Hessian assembled by the last
    /// [`gradient_hessian`](Self::gradient_hessian) (zeros before the first).
    ///
    /// Panics if no Hessian was ever requested.
    pub fn hessian(&self) -> SparseColMatRef<'_, usize, f64> {
        self.hessian
            .as_ref()
            .expect("call gradient_hessian first")
            .matrix
            .as_ref()
    }

    /// The Hessian's values and the position of each free DOF's diagonal
    /// entry in them, for adding a diagonal (masses, regularization) after
    /// assembly. Panics if no Hessian was ever requested.
    pub fn hessian_mut(&mut self) -> (&mut [f64], &[usize]) {
        let h = self.hessian.as_mut().expect("call gradient_hessian first");
        (h.matrix.val_mut(), &h.diagonal)
    }

    /// Adds `f(d)` to the Hessian's diagonal entry of every free DOF `d`
    /// (masses M/h², regularization). Panics if no Hessian was ever
    /// requested.
    pub fn add_diagonal(&mut self, f: impl Fn(usize) -> f64) {
        let h = self.hessian.as_mut().expect("call gradient_hessian first");
        let values = h.matrix.val_mut();
        for (&p, &d) in h.diagonal.iter().zip(&self.free) {
            values[p] += f(d);
        }
    }

    /// Number of stored Hessian entries (both triangles), once built.
    pub fn hessian_nnz(&self) -> Option<usize> {
        self.hessian.as_ref().map(|h| h.matrix.val().len())
    }

    fn build_hessian(&self, system: &System) -> Result<HessianAssembly> {
        let terms = system.terms();
        let nfree = self.free.len();
        let mut offsets = vec![0usize];
        for t in terms {
            offsets.push(offsets.last().unwrap() + t.len() * packed_len(t.block_size()));
        }
        let total = *offsets.last().unwrap();
        check_u32(total, "Hessian block entries")?;

        // Incidence: free DOF → elements (global element ids) touching it.
        // Element ids run over all terms; element g of term t has its DOFs at
        // dofs[elem_start[g]..][..k].
        let mut elem_start = Vec::new();
        let mut elem_k = Vec::new();
        for (t, term) in terms.iter().enumerate() {
            let k = term.block_size();
            for e in 0..term.len() {
                elem_start.push(self.offsets[t] + e * k);
                elem_k.push(k);
            }
        }
        let mut inc_ptr = vec![0usize; nfree + 1];
        for (&s, &k) in elem_start.iter().zip(&elem_k) {
            for &d in &self.dofs[s..s + k] {
                if let Some(r) = self.reduced_index(d) {
                    inc_ptr[r + 1] += 1;
                }
            }
        }
        for i in 0..nfree {
            inc_ptr[i + 1] += inc_ptr[i];
        }
        let mut inc = vec![0usize; inc_ptr[nfree]];
        let mut next = inc_ptr.clone();
        for (g, (&s, &k)) in elem_start.iter().zip(&elem_k).enumerate() {
            for &d in &self.dofs[s..s + k] {
                if let Some(r) = self.reduced_index(d) {
                    inc[next[r]] = g;
                    next[r] += 1;
                }
            }
        }

        // Column c's rows: c itself plus every free DOF of an element that
        // touches c, sorted and deduplicated.
        let mut col_ptr = Vec::with_capacity(nfree + 1);
        col_ptr.push(0usize);
        let mut row_idx = Vec::new();
        let mut rows = Vec::new();
        let mut diagonal = Vec::with_capacity(nfree);
        for c in 0..nfree {
            rows.clear();
            rows.push(c);
            for &g in &inc[inc_ptr[c]..inc_ptr[c + 1]] {
                let s = elem_start[g];
                rows.extend(
                    self.dofs[s..s + elem_k[g]]
                        .iter()
                        .filter_map(|&d| self.reduced_index(d)),
                );
            }
            rows.sort_unstable();
            rows.dedup();
            let start = row_idx.len();
            diagonal.push(start + rows.binary_search(&c).expect("diagonal present"));
            row_idx.extend_from_slice(&rows);
            col_ptr.push(row_idx.len());
        }
        let nnz = row_idx.len();
        check_u32(nnz, "Hessian nonzeros")?;

        // (block entry, CSC slot) pairs: entry (a, b) of an element block
        // goes to slot (row dof a, column dof b) when both are free; the
        // upper triangle reads the packed lower entry (b, a).
        let slot = |row: usize, col: usize| -> usize {
            let (a, b) = (col_ptr[col], col_ptr[col + 1]);
            a + row_idx[a..b].binary_search(&row).expect("entry in pattern")
        };
        let mut pairs: Vec<(u32, u32)> = Vec::new();
        let mut block_start = 0usize;
        for (&s, &k) in elem_start.iter().zip(&elem_k) {
            let ed = &self.dofs[s..s + k];
            for (b, &db) in ed.iter().enumerate() {
                let Some(cb) = self.reduced_index(db) else {
                    continue;
                };
                for (a, &da) in ed.iter().enumerate() {
                    match self.reduced_index(da) {
                        // Lower triangle (and diagonal) only; the upper one
                        // is mirrored after the gather.
                        Some(ra) if ra >= cb => {
                            let src = block_start + packed_index(k, a.max(b), a.min(b));
                            pairs.push((src as u32, slot(ra, cb) as u32));
                        }
                        _ => {}
                    }
                }
            }
            block_start += packed_len(k);
        }
        let gather = Gather::new(nnz, pairs.iter().map(|&(s, t)| (s as usize, t as usize)));
        drop(pairs);
        let mut mirror = Vec::with_capacity((nnz - nfree) / 2);
        for j in 0..nfree {
            for (p, &i) in row_idx
                .iter()
                .enumerate()
                .take(col_ptr[j + 1])
                .skip(col_ptr[j])
            {
                if i < j {
                    mirror.push((p as u32, slot(j, i) as u32));
                }
            }
        }
        let symbolic = SymbolicSparseColMat::new_checked(nfree, nfree, col_ptr, None, row_idx);
        Ok(HessianAssembly {
            offsets,
            mirror,
            blocks: vec![0.0; total],
            gather,
            matrix: SparseColMat::new(symbolic, vec![0.0; nnz]),
            diagonal,
        })
    }
}

fn check_u32(n: usize, what: &'static str) -> Result<()> {
    if n > u32::MAX as usize {
        return Err(Error::IndexOverflow { what, count: n });
    }
    Ok(())
}
