//! Energy terms: collections of stencils of one type with their vertex
//! indices, behind one object-safe trait.
//!
//! A [`Term`] is a sum of small dense *blocks* W = Σₑ Wₑ(x_{dofs(e)}): every
//! element e acts on [`block_size`](Term::block_size) global degrees of
//! freedom, listed once by [`dofs`](Term::dofs). The assembler
//! ([`crate::assembly::Assembly`]) asks each term for
//!
//! - the total energy ([`value`](Term::value)),
//! - the per-element gradients ∂Wₑ/∂x ([`gradients`](Term::gradients)),
//! - the per-element Hessians ∂²Wₑ/∂x², optionally projected to be positive
//!   semi-definite ([`hessians`](Term::hessians)),
//!
//! written into flat buffers in element order, and gathers them into the
//! global gradient and sparse Hessian itself, in a fixed order. Terms never
//! touch global arrays, so they can run their elements in parallel freely and
//! the result stays bit-identical for any number of threads.
//!
//! [`Elements`] implements [`Term`] for any [`Stencil<N, K>`] (TinyAD's
//! `add_elements`): a `Vec` of stencils and a `Vec` of `N` vertex indices per
//! stencil, evaluated with rayon.

use crate::error::{Error, Result};
use crate::evaluation::{Need, VertexEvaluation};
use crate::projection::Projection;
use crate::stencil::{AssertCoords, Stencil};
use nalgebra::Vector3;
use rayon::prelude::*;

/// A sum of element energies over a few degrees of freedom each, seen by the
/// assembler as dense blocks. Object safe: a system holds `Box<dyn Term>`.
///
/// Implementations must be deterministic: [`value`](Self::value) must
/// return the same bits for any number of rayon threads (use
/// [`deterministic_sum`]), and the per-element outputs must depend only on
/// the element.
pub trait Term: Send + Sync {
    /// A name for error messages and reports (`"tets"`, `"ground"`, ...).
    fn name(&self) -> &str;

    /// Number of elements (blocks).
    fn len(&self) -> usize;

    /// `true` when the term has no elements.
    fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Degrees of freedom per element, `K` (3 per vertex for stencils).
    fn block_size(&self) -> usize;

    /// Writes the global DOF indices of every element, element-major:
    /// `out[K e + a]` is the global DOF of local coordinate `a` of element
    /// `e` (for a vertex `v` and axis `i`, the DOF is `3 v + i`).
    /// `out.len() == len() * block_size()`.
    fn dofs(&self, out: &mut [usize]);

    /// Checks every index against the number of vertices `num_vertices`,
    /// reporting the first offending element by number and term name
    /// ([`Error::IndexOutOfRange`]).
    fn validate(&self, num_vertices: usize) -> Result<()>;

    /// W(x) = Σₑ Wₑ for the flat coordinates `x` (`x[3 v + i]`). `+∞` where
    /// some element is inadmissible.
    fn value(&self, x: &[f64]) -> f64;

    /// Per-element gradients ∂Wₑ/∂x_{dofs(e)} into `out` (`len() * K`
    /// entries, element-major, same order as [`dofs`](Self::dofs)).
    fn gradients(&self, x: &[f64], out: &mut [f64]);

    /// Per-element gradients (as [`gradients`](Self::gradients)) and
    /// Hessians ∂²Wₑ/∂x² into `hessians`, each block projected as
    /// `projection` says. The blocks are symmetric, so only their lower
    /// triangle is stored, packed column by column: element e's block is
    /// `hessians[P e ..][..P]` with P = [`packed_len`]`(K)` = K(K+1)/2, and
    /// entry (a, b), a ≥ b, is at [`packed_index`]`(K, a, b)`.
    fn hessians(
        &self,
        x: &[f64],
        gradients: &mut [f64],
        hessians: &mut [f64],
        projection: Projection,
    );

    /// The first element (in element order) whose energy or gradient at
    /// `x` is not finite, with what was found there, e.g.
    /// `(17, "energy inf")`. Diagnostics only (Newton names the culprit of
    /// a non-finite objective with it): sequential, may allocate. The
    /// default reports nothing.
    fn locate_non_finite(&self, x: &[f64]) -> Option<(usize, String)> {
        let _ = x;
        None
    }

    /// Element `element`'s energy and the blocks of its local vertex `local`
    /// (coordinates `3 local .. 3 local + 3` in [`dofs`](Self::dofs) order):
    /// ∂Wₑ/∂x_v and the 3 × 3 diagonal block ∂²Wₑ/∂x_v² of the element
    /// Hessian projected as `projection` says. This is what a per-vertex
    /// solver ([`Vbd`](crate::integrate::vbd::Vbd)) sums over the elements
    /// around a vertex. `None` (the default) when the term has no per-element
    /// evaluation; [`Elements`] answers with [`Stencil::evaluate_vertex`]
    /// (by default the block of the same fused [`Stencil::evaluate`] as
    /// [`hessians`](Self::hessians)), so every stencil and material
    /// supports it. The value is `+∞`, the blocks zero, where the element
    /// is inadmissible.
    fn vertex_block(
        &self,
        x: &[f64],
        element: usize,
        local: usize,
        projection: Projection,
    ) -> Option<VertexEvaluation> {
        let _ = (x, element, local, projection);
        None
    }
}

/// Number of entries of the packed lower triangle of a K × K matrix,
/// K(K+1)/2.
pub const fn packed_len(k: usize) -> usize {
    k * (k + 1) / 2
}

/// Position of entry (a, b), a ≥ b, of a K × K matrix in its packed lower
/// triangle (column by column): b K − b(b−1)/2 + (a − b).
#[inline]
pub const fn packed_index(k: usize, a: usize, b: usize) -> usize {
    debug_assert!(a >= b && a < k);
    b * k - b * b.saturating_sub(1) / 2 + (a - b)
}

/// Copies the lower triangle of a K × K column-major matrix into `out`
/// (packed, see [`packed_index`]).
#[inline]
pub fn pack_lower<const K: usize>(h: &nalgebra::SMatrix<f64, K, K>, out: &mut [f64]) {
    let mut p = 0;
    for b in 0..K {
        let col = &h.as_slice()[b * K + b..(b + 1) * K];
        out[p..p + col.len()].copy_from_slice(col);
        p += col.len();
    }
}

/// Leaf size of [`deterministic_sum`].
const SUM_LEAF: usize = 512;

/// Σᵢ f(i) for i in 0..n, in parallel, with a summation tree that depends on
/// `n` only (halving down to leaves of 512 terms summed left to right), so
/// that the result is bit-identical for any number of threads — unlike
/// rayon's `sum`, whose grouping follows the work splitting.
pub fn deterministic_sum<F: Fn(usize) -> f64 + Sync>(n: usize, f: &F) -> f64 {
    fn sum_range<F: Fn(usize) -> f64 + Sync>(lo: usize, hi: usize, f: &F) -> f64 {
        if hi - lo <= SUM_LEAF {
            (lo..hi).fold(0.0, |s, i| s + f(i))
        } else {
            let mid = lo + (hi - lo) / 2;
            let (a, b) = rayon::join(|| sum_range(lo, mid, f), || sum_range(mid, hi, f));
            a + b
        }
    }
    sum_range(0, n, f)
}

/// Positions `x[3 v ..][..3]` of the `N` vertices of one element.
#[inline]
pub fn gather_vertices<const N: usize>(x: &[f64], vertices: &[usize; N]) -> [Vector3<f64>; N] {
    std::array::from_fn(|a| {
        let v = 3 * vertices[a];
        Vector3::new(x[v], x[v + 1], x[v + 2])
    })
}

/// A collection of stencils of one type with their vertex indices: the
/// generic [`Term`] (TinyAD's `add_elements`).
///
/// Element e is `stencils[e]` acting on vertices `indices[e]`; its local
/// coordinates are ordered vertex-major (x of `indices[e][0]`, y, z, x of
/// `indices[e][1]`, …), as [`Stencil`] expects. Gradients and (projected)
/// Hessians come from one [`Stencil::evaluate`] call per element (AD, or
/// the stencil's hand-coded kernel).
///
/// ```
/// use ergon::prelude::*;
/// use ergon::term::{Elements, Term};
///
/// /// E = k/2 (‖x1 − x0‖ − L)².
/// struct MySpring { k: f64, rest: f64 }
/// impl Stencil<2, 6> for MySpring {
///     fn energy<T: Real>(&self, x: &[Vector3<T>; 2]) -> T {
///         let s = norm(&(x[1] - x[0])) - self.rest;
///         s * s * (0.5 * self.k)
///     }
/// }
///
/// let springs = Elements::new("springs", vec![[0, 1]], vec![MySpring { k: 2.0, rest: 1.0 }])?;
/// let x = [0.0, 0.0, 0.0, 3.0, 0.0, 0.0];
/// assert!((springs.value(&x) - 4.0).abs() < 1e-12);   // 2/2 (3 − 1)²
/// # Ok::<(), ergon::Error>(())
/// ```
pub struct Elements<S, const N: usize, const K: usize> {
    name: String,
    indices: Vec<[usize; N]>,
    stencils: Vec<S>,
}

impl<S: Stencil<N, K>, const N: usize, const K: usize> Elements<S, N, K> {
    /// The term named `name` with stencil `stencils[e]` on vertices
    /// `indices[e]`. Errors with [`Error::SizeMismatch`] when the two
    /// vectors differ in length, and with [`Error::Degenerate`] when an
    /// element repeats a vertex (its Hessian block would overlap itself).
    /// Indices are checked against the vertex count when the term is added
    /// to a [`crate::System`].
    pub fn new(
        name: impl Into<String>,
        indices: Vec<[usize; N]>,
        stencils: Vec<S>,
    ) -> Result<Self> {
        let () = AssertCoords::<N, K>::OK;
        let name = name.into();
        if indices.len() != stencils.len() {
            return Err(Error::SizeMismatch {
                context: format!("term `{name}`: number of index arrays vs stencils"),
                expected: stencils.len(),
                got: indices.len(),
            });
        }
        for (e, idx) in indices.iter().enumerate() {
            for a in 0..N {
                if idx[..a].contains(&idx[a]) {
                    return Err(Error::Degenerate(format!(
                        "element {e} of term `{name}` repeats vertex {}",
                        idx[a]
                    )));
                }
            }
        }
        Ok(Self {
            name,
            indices,
            stencils,
        })
    }

    /// The stencils, in element order.
    pub fn stencils(&self) -> &[S] {
        &self.stencils
    }

    /// The vertex indices, in element order.
    pub fn indices(&self) -> &[[usize; N]] {
        &self.indices
    }
}

impl<S: Stencil<N, K>, const N: usize, const K: usize> Term for Elements<S, N, K> {
    fn name(&self) -> &str {
        &self.name
    }

    fn len(&self) -> usize {
        self.stencils.len()
    }

    fn block_size(&self) -> usize {
        K
    }

    fn dofs(&self, out: &mut [usize]) {
        assert_eq!(out.len(), self.len() * K, "dofs buffer size");
        for (chunk, idx) in out.chunks_exact_mut(K).zip(&self.indices) {
            for (k, d) in chunk.iter_mut().enumerate() {
                *d = 3 * idx[k / 3] + k % 3;
            }
        }
    }

    fn validate(&self, num_vertices: usize) -> Result<()> {
        for (e, idx) in self.indices.iter().enumerate() {
            if let Some(&v) = idx.iter().find(|&&v| v >= num_vertices) {
                return Err(Error::IndexOutOfRange {
                    index: v,
                    len: num_vertices,
                    context: format!("element {e} of term `{}`", self.name),
                });
            }
        }
        Ok(())
    }

    fn value(&self, x: &[f64]) -> f64 {
        deterministic_sum(self.len(), &|e| {
            self.stencils[e].energy(&gather_vertices(x, &self.indices[e]))
        })
    }

    fn gradients(&self, x: &[f64], out: &mut [f64]) {
        assert_eq!(out.len(), self.len() * K, "gradient buffer size");
        out.par_chunks_exact_mut(K)
            .zip(self.stencils.par_iter().zip(self.indices.par_iter()))
            .for_each(|(g, (s, idx))| {
                let e = s.evaluate(&gather_vertices(x, idx), Need::Gradient);
                g.copy_from_slice(e.gradient.as_slice());
            });
    }

    fn locate_non_finite(&self, x: &[f64]) -> Option<(usize, String)> {
        self.stencils
            .iter()
            .zip(&self.indices)
            .enumerate()
            .find_map(|(e, (s, idx))| {
                let ev = s.evaluate(&gather_vertices(x, idx), Need::Gradient);
                if !ev.value.is_finite() {
                    Some((e, format!("energy {}", ev.value)))
                } else if !ev.gradient.iter().all(|g| g.is_finite()) {
                    Some((e, "non-finite gradient".to_string()))
                } else {
                    None
                }
            })
    }

    fn hessians(
        &self,
        x: &[f64],
        gradients: &mut [f64],
        hessians: &mut [f64],
        projection: Projection,
    ) {
        assert_eq!(gradients.len(), self.len() * K, "gradient buffer size");
        let p = packed_len(K);
        assert_eq!(hessians.len(), self.len() * p, "Hessian buffer size");
        gradients
            .par_chunks_exact_mut(K)
            .zip(hessians.par_chunks_exact_mut(p))
            .zip(self.stencils.par_iter().zip(self.indices.par_iter()))
            .for_each(|((g, h), (s, idx))| {
                let e = s.evaluate(&gather_vertices(x, idx), Need::Hessian(projection));
                g.copy_from_slice(e.gradient.as_slice());
                pack_lower(&e.hessian, h);
            });
    }

    fn vertex_block(
        &self,
        x: &[f64],
        element: usize,
        local: usize,
        projection: Projection,
    ) -> Option<VertexEvaluation> {
        Some(self.stencils[element].evaluate_vertex(
            &gather_vertices(x, &self.indices[element]),
            local,
            projection,
        ))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn packed_lower_layout() {
        let k = 4;
        let mut expected = 0;
        for b in 0..k {
            for a in b..k {
                assert_eq!(packed_index(k, a, b), expected);
                expected += 1;
            }
        }
        assert_eq!(expected, packed_len(k));
        let h = nalgebra::SMatrix::<f64, 3, 3>::from_fn(|i, j| (10 * i + j) as f64);
        let mut out = [0.0; 6];
        pack_lower(&h, &mut out);
        assert_eq!(out, [0.0, 10.0, 20.0, 11.0, 21.0, 22.0]);
    }

    #[test]
    fn deterministic_sum_is_exact_on_integers() {
        let n = 10_000;
        assert_eq!(
            deterministic_sum(n, &|i| i as f64),
            (n * (n - 1) / 2) as f64
        );
    }
}
