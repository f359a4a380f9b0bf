//! Discrete energies over a few vertices.

use crate::ad;
use crate::evaluation::{Evaluation, Need, StencilEvaluation, VertexEvaluation};
use crate::projection::Projection;
use crate::scalar::Real;
use nalgebra::{SMatrix, SVector, Vector3};

/// A discrete energy over `N` vertices in 3D, with `K = 3N` coordinates
/// (stable Rust cannot write `3 * N` in a type, hence two parameters).
///
/// # The shape of the trait: E, and at most one fused override
///
/// - [`energy`](Self::energy) (required) is E(x), written once, generic
///   over the scalar `T`.
/// - [`evaluate`](Self::evaluate) (optional) is the one call the assembly
///   makes: given the positions and a [`Need`] (`Energy`, `Gradient`, or
///   `Hessian(projection)`) it returns E and, as far as asked, ∂E/∂x and
///   ∂²E/∂x² (projected positive semi-definite as asked) together in a
///   [`StencilEvaluation`]. The default is ONE AD pass over the K
///   coordinates ([`ad::evaluate_stencil`]: a tape giving E, gradient and
///   Hessian together) and the numeric projection with its cheap exact PSD
///   test ([`crate::projection::project_symmetric`]). A hand-coded stencil
///   overrides this single method.
///
/// For per-vertex solvers ([`Vbd`](crate::integrate::vbd::Vbd)),
/// [`evaluate_vertex`](Self::evaluate_vertex) returns E with one vertex's
/// gradient and Hessian blocks; its default extracts them from `evaluate`,
/// and an element that can form one block for less (the tetrahedron)
/// overrides it, agreeing with `evaluate` to round-off.
///
/// Nothing else can be overridden: `gradient`, `hessian`,
/// `energy_gradient_hessian`, `projected_hessian` and
/// `gradient_projected_hessian` are conveniences in [`StencilExt`]
/// (implemented for every stencil) that call `evaluate`.
///
/// Coordinates are ordered x0.x, x0.y, x0.z, x1.x, …; the forces on the
/// vertices are the negative gradient.
///
/// A stencil knows nothing about meshes: the vertex indices it acts on are
/// stored by whoever holds the collection of stencils.
///
/// ```
/// use ergon::prelude::*;
///
/// /// E = k/2 (‖x1 − x0‖ − L)², a classic spring.
/// struct MySpring { k: f64, rest: f64 }
///
/// impl Stencil<2, 6> for MySpring {
///     fn energy<T: Real>(&self, x: &[Vector3<T>; 2]) -> T {
///         let stretch = norm(&(x[1] - x[0])) - self.rest;
///         stretch * stretch * (0.5 * self.k)
///     }
/// }
///
/// let s = MySpring { k: 10.0, rest: 1.0 };
/// let x = [Vector3::zeros(), Vector3::new(2.0, 0.0, 0.0)];
/// let g = s.gradient(&x);                 // AD
/// assert!((g[3] - 10.0).abs() < 1e-12);   // k (‖e‖ − L) along e
/// // What Newton assembles: E, gradient and projected Hessian, one AD pass.
/// let e = s.evaluate(&x, Need::Hessian(Projection::Abs));
/// assert_eq!(e.gradient, g);
/// ```
pub trait Stencil<const N: usize, const K: usize>: Send + Sync {
    /// The energy of the stencil at vertex positions `x`.
    fn energy<T: Real>(&self, x: &[Vector3<T>; N]) -> T;

    /// E and, as `need` says, ∂E/∂x and the (projected) ∂²E/∂x²: the one
    /// call the assembly makes. The default is [`ad::evaluate_stencil`]: one
    /// AD pass, then the numeric projection with its PSD test. Parts not
    /// asked for are zero.
    fn evaluate(&self, x: &[Vector3<f64>; N], need: Need) -> StencilEvaluation<K>
    where
        Self: Sized,
    {
        ad::evaluate_stencil(self, x, need)
    }

    /// E, ∂E/∂x_a and ∂²E/∂x_a² (the 3 × 3 diagonal block of the Hessian
    /// projected as `projection` says) for vertex `a < N`. The default is
    /// [`evaluate`](Self::evaluate) with `Need::Hessian(projection)`, the
    /// blocks extracted.
    fn evaluate_vertex(
        &self,
        x: &[Vector3<f64>; N],
        a: usize,
        projection: Projection,
    ) -> VertexEvaluation
    where
        Self: Sized,
    {
        let e = self.evaluate(x, Need::Hessian(projection));
        let o = 3 * a;
        Evaluation {
            value: e.value,
            gradient: e.gradient.fixed_rows::<3>(o).into_owned(),
            hessian: e.hessian.fixed_view::<3, 3>(o, o).into_owned(),
        }
    }
}

/// Conveniences over [`Stencil::evaluate`], implemented for every stencil
/// (and not overridable, so that they always agree with what the assembly
/// uses).
pub trait StencilExt<const N: usize, const K: usize>: Stencil<N, K> + Sized {
    /// ∂E/∂x as a `K`-vector: `evaluate(x, Need::Gradient)`.
    fn gradient(&self, x: &[Vector3<f64>; N]) -> SVector<f64, K> {
        self.evaluate(x, Need::Gradient).gradient
    }

    /// ∂²E/∂x² as a `K × K` matrix: `evaluate(x, Need::Hessian(None))`.
    fn hessian(&self, x: &[Vector3<f64>; N]) -> SMatrix<f64, K, K> {
        self.evaluate(x, Need::Hessian(Projection::None)).hessian
    }

    /// Energy, gradient and Hessian together.
    fn energy_gradient_hessian(
        &self,
        x: &[Vector3<f64>; N],
    ) -> (f64, SVector<f64, K>, SMatrix<f64, K, K>) {
        let e = self.evaluate(x, Need::Hessian(Projection::None));
        (e.value, e.gradient, e.hessian)
    }

    /// The Hessian made positive semi-definite as `projection` says.
    fn projected_hessian(
        &self,
        x: &[Vector3<f64>; N],
        projection: Projection,
    ) -> SMatrix<f64, K, K> {
        self.evaluate(x, Need::Hessian(projection)).hessian
    }

    /// Gradient and projected Hessian together (what Newton's method
    /// assembles).
    fn gradient_projected_hessian(
        &self,
        x: &[Vector3<f64>; N],
        projection: Projection,
    ) -> (SVector<f64, K>, SMatrix<f64, K, K>) {
        let e = self.evaluate(x, Need::Hessian(projection));
        (e.gradient, e.hessian)
    }
}

impl<S: Stencil<N, K>, const N: usize, const K: usize> StencilExt<N, K> for S {}

/// Flattens `N` points into a `K = 3N` coordinate vector (x0.x, x0.y, …).
pub fn flatten<T: Real, const N: usize, const K: usize>(x: &[Vector3<T>; N]) -> SVector<T, K> {
    let () = AssertCoords::<N, K>::OK;
    SVector::from_fn(|i, _| x[i / 3][i % 3])
}

/// Splits a `K = 3N` coordinate vector into `N` points.
pub fn unflatten<T: Real, const N: usize, const K: usize>(q: &SVector<T, K>) -> [Vector3<T>; N] {
    let () = AssertCoords::<N, K>::OK;
    std::array::from_fn(|a| Vector3::new(q[3 * a], q[3 * a + 1], q[3 * a + 2]))
}

/// Fails to compile unless `K == 3 * N`.
pub(crate) struct AssertCoords<const N: usize, const K: usize>;
impl<const N: usize, const K: usize> AssertCoords<N, K> {
    pub(crate) const OK: () = assert!(
        K == 3 * N,
        "a stencil over N vertices has K = 3 N coordinates"
    );
}
