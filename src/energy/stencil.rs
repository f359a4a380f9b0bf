//! Discrete energies over a few vertices.

use crate::ad;
use crate::projection::{project_symmetric, Projection};
use crate::scalar::Real;
use nalgebra::{SMatrix, SVector, Vector3};

/// A discrete energy over `N` vertices in 3D, with `K = 3N` coordinates
/// (stable Rust cannot write `3 * N` in a type, hence two parameters).
///
/// Implement [`energy`](Self::energy) once, generic over the scalar `T`; the
/// gradient and Hessian come from dual-number AD unless overridden with a
/// hand-coded kernel. Coordinates are ordered x0.x, x0.y, x0.z, x1.x, …; the
/// forces on the vertices are the negative gradient.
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
/// ```
pub trait Stencil<const N: usize, const K: usize>: Send + Sync {
    /// The energy of the stencil at vertex positions `x`.
    fn energy<T: Real>(&self, x: &[Vector3<T>; N]) -> T;

    /// ∂E/∂x as a `K`-vector. AD unless overridden.
    fn gradient(&self, x: &[Vector3<f64>; N]) -> SVector<f64, K>
    where
        Self: Sized,
    {
        ad::stencil_gradient(self, x)
    }

    /// ∂²E/∂x² as a `K × K` matrix. AD unless overridden.
    fn hessian(&self, x: &[Vector3<f64>; N]) -> SMatrix<f64, K, K>
    where
        Self: Sized,
    {
        ad::stencil_hessian(self, x)
    }

    /// Energy, gradient and Hessian together. The default calls the three
    /// methods above; override it when a kernel shares work between them.
    fn energy_gradient_hessian(
        &self,
        x: &[Vector3<f64>; N],
    ) -> (f64, SVector<f64, K>, SMatrix<f64, K, K>)
    where
        Self: Sized,
    {
        (self.energy(x), self.gradient(x), self.hessian(x))
    }

    /// The Hessian made positive semi-definite as `projection` says. The
    /// default projects the `K × K` [`hessian`](Self::hessian) numerically
    /// ([`project_symmetric`], with a cheap early-out for blocks that are
    /// already PSD); override it when the eigensystem is known in closed
    /// form (e.g. [`crate::Tet4`] projects the 9 × 9 material tangent).
    fn projected_hessian(&self, x: &[Vector3<f64>; N], projection: Projection) -> SMatrix<f64, K, K>
    where
        Self: Sized,
    {
        project_symmetric(&self.hessian(x), projection)
    }

    /// Gradient and projected Hessian together (what Newton's method
    /// assembles). The default calls [`gradient`](Self::gradient) and
    /// [`projected_hessian`](Self::projected_hessian).
    fn gradient_projected_hessian(
        &self,
        x: &[Vector3<f64>; N],
        projection: Projection,
    ) -> (SVector<f64, K>, SMatrix<f64, K, K>)
    where
        Self: Sized,
    {
        (self.gradient(x), self.projected_hessian(x, projection))
    }
}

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
