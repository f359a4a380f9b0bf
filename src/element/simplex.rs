//! Linear simplex elements (triangles in 2D, tetrahedra in 3D), shared by
//! [`crate::Tet4`] and [`crate::Tri3`].
//!
//! With rest positions X₀…X_D, the rest edge matrix Dm = [X₁ − X₀, …] and
//! its inverse, the deformation gradient is F = Ds Dm⁻¹ = Σₐ xₐ gₐᵀ, where
//! gₐ (a ≥ 1) are the rows of Dm⁻¹ and g₀ = −Σₐ gₐ. The map B = ∂vec(F)/∂x is
//! therefore constant, and
//!
//! ∂W/∂xₐ = V P gₐ,  ∂²W/∂xₐᵢ∂x_bk = V Σⱼₗ (∂Pᵢⱼ/∂F_kl) gₐⱼ g_bl.

use crate::density::EnergyDensity;
use crate::error::{Error, Result, ensure_finite};
use crate::evaluation::{Evaluation, Need};
use crate::math::{AssertDim, AssertSquare, det, inverse};
use crate::projection::Projection;
use crate::scalar::Real;
use nalgebra::{SMatrix, SVector};

/// Rest data of a linear simplex: shape-function gradients and rest measure.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Simplex<const D: usize, const N: usize> {
    /// Gradients gₐ of the linear shape functions (rows of Dm⁻¹; g₀ = −Σ).
    pub grads: [SVector<f64, D>; N],
    /// Rest measure (volume in 3D, area in 2D), always positive.
    pub measure: f64,
    /// Dm⁻¹.
    pub dm_inv: SMatrix<f64, D, D>,
}

impl<const D: usize, const N: usize> Simplex<D, N> {
    /// Rejects non-finite coordinates and (relatively) zero-measure simplices.
    /// A negatively oriented rest ordering is accepted as is: F = Ds Dm⁻¹ does
    /// not depend on the orientation, and the measure is |det Dm| / D!.
    pub fn new(rest: &[SVector<f64, D>; N]) -> Result<Self> {
        let () = AssertDim::<D>::OK;
        assert!(
            N == D + 1,
            "a linear simplex in D dimensions has D + 1 vertices"
        );
        for (a, x) in rest.iter().enumerate() {
            ensure_finite(x.iter(), || format!("rest position of vertex {a}: {x:?}"))?;
        }
        let dm = SMatrix::<f64, D, D>::from_fn(|i, j| rest[j + 1][i] - rest[0][i]);
        let j = det(&dm);
        let longest = (0..N)
            .flat_map(|a| (a + 1..N).map(move |b| (a, b)))
            .map(|(a, b)| (rest[a] - rest[b]).norm())
            .fold(0.0, f64::max);
        if j.abs() <= 1e-12 * longest.powi(D as i32) || longest == 0.0 {
            return Err(Error::Degenerate(format!(
                "simplex with rest measure {:.3e} relative to longest edge {longest:.3e}",
                j.abs()
            )));
        }
        let dm_inv = inverse(&dm).expect("det checked above");
        let mut grads = [SVector::<f64, D>::zeros(); N];
        for a in 1..N {
            grads[a] = dm_inv.row(a - 1).transpose();
            grads[0] -= grads[a];
        }
        let factorial = if D == 2 { 2.0 } else { 6.0 };
        Ok(Self {
            grads,
            measure: j.abs() / factorial,
            dm_inv,
        })
    }

    /// F = Σₐ xₐ gₐᵀ for positions of any scalar type.
    #[inline]
    pub fn deformation_gradient<T: Real>(&self, x: &[SVector<T, D>; N]) -> SMatrix<T, D, D> {
        SMatrix::from_fn(|i, j| (0..N).fold(T::zero(), |s, a| s + x[a][i] * self.grads[a][j]))
    }

    /// W = V ψ, ∂W/∂x = V Bᵀ vec(P) and ∂²W/∂x² = V Bᵀ Ã B from ONE call
    /// to `material.evaluate(f, need)` (Ã its possibly projected tangent).
    #[inline]
    pub fn evaluate<M: EnergyDensity, const DD: usize, const K: usize>(
        &self,
        material: &M,
        f: &SMatrix<f64, D, D>,
        need: Need,
    ) -> Evaluation<SVector<f64, K>, SMatrix<f64, K, K>> {
        let e = material.evaluate::<D, DD>(f, need);
        // One evaluation, filled in place and returned: built per arm, the
        // K × K block was copied into the caller's on its way out.
        let mut out = Evaluation::value_only(e.value * self.measure);
        if need.gradient() {
            out.gradient = self.gradient(&e.gradient);
        }
        if need.hessian().is_some() {
            self.hessian_into(&e.hessian, &mut out.hessian);
        }
        out
    }

    /// W, ∂W/∂x_a = V P g_a and ∂²W/∂x_a² = V Σⱼₗ Ã[(·,j),(·,l)] g_aj g_al
    /// for ONE vertex `a`, from one
    /// [`material.evaluate_vertex`](EnergyDensity::evaluate_vertex) (the
    /// diagonal block of [`hessian_into`](Self::hessian_into) without forming the
    /// others).
    #[inline]
    pub fn evaluate_vertex<M: EnergyDensity, const DD: usize>(
        &self,
        material: &M,
        f: &SMatrix<f64, D, D>,
        a: usize,
        projection: Projection,
    ) -> Evaluation<SVector<f64, D>, SMatrix<f64, D, D>> {
        let e = material.evaluate_vertex::<D, DD>(f, &self.grads[a], projection);
        Evaluation {
            value: e.value * self.measure,
            gradient: e.gradient * self.measure,
            hessian: e.hessian * self.measure,
        }
    }

    /// ∂W/∂x = V Bᵀ vec(P), in vertex-major order.
    #[inline]
    pub fn gradient<const K: usize>(&self, p: &SMatrix<f64, D, D>) -> SVector<f64, K> {
        assert!(K == D * N);
        let mut g = SVector::<f64, K>::zeros();
        for a in 0..N {
            let pa = p * self.grads[a] * self.measure;
            for i in 0..D {
                g[D * a + i] = pa[i];
            }
        }
        g
    }

    /// ∂²W/∂x² = V Bᵀ A B for the tangent A = ∂P/∂F, exploiting the
    /// structure of B instead of forming it. Block (c, b) of H is
    /// H_cb[i, k] = V Σ_{j,l} g_c[j] A[i + D j, k + D l] g_b[l]. For b ≥ 1,
    /// the D columns w_k = V Σ_l g_b[l] A[:, k + D l] (combinations of
    /// contiguous columns of A) give H_cb[:, k] = W_k g_c, W_k the D × D
    /// reshape of w_k: computed for the lower blocks c ≥ b ≥ 1 only. Vertex
    /// 0's blocks follow from translation invariance (every block row and
    /// column sums to zero): H_b0 = −Σ_{c≥1} H_bc, then H_00 = −Σ_{b≥1}
    /// H_b0. The lower triangle is then mirrored, so the result is exactly
    /// symmetric.
    ///
    /// Runs an AVX2 build of the same code where the CPU has AVX2 (no FMA:
    /// the same operations in the same order, so the same bits).
    ///
    /// Written into `h`, every entry overwritten, so that
    /// [`Self::evaluate`]'s K × K block is not copied on its way out.
    #[inline]
    pub fn hessian_into<const DD: usize, const K: usize>(
        &self,
        a: &SMatrix<f64, DD, DD>,
        h: &mut SMatrix<f64, K, K>,
    ) {
        #[cfg(target_arch = "x86_64")]
        if crate::linalg::has_avx2() {
            // SAFETY: the CPU has AVX2 (checked just above).
            return unsafe { self.hessian_avx2(a, h) };
        }
        self.hessian_kernel(a, h)
    }

    /// [`Self::hessian_into`] compiled with AVX2 enabled.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    fn hessian_avx2<const DD: usize, const K: usize>(
        &self,
        a: &SMatrix<f64, DD, DD>,
        h: &mut SMatrix<f64, K, K>,
    ) {
        self.hessian_kernel(a, h)
    }

    /// The body of [`Self::hessian_into`], compiled into each of its builds.
    #[inline(always)]
    fn hessian_kernel<const DD: usize, const K: usize>(
        &self,
        a: &SMatrix<f64, DD, DD>,
        h: &mut SMatrix<f64, K, K>,
    ) {
        let () = AssertSquare::<D, DD>::OK;
        assert!(K == D * N);
        for b in 1..N {
            let gb = self.grads[b] * self.measure;
            for k in 0..D {
                let mut w = a.column(k) * gb[0];
                for l in 1..D {
                    w.axpy(gb[l], &a.column(k + D * l), 1.0);
                }
                let mut column = h.column_mut(D * b + k);
                for c in b..N {
                    let gc = &self.grads[c];
                    for i in 0..D {
                        column[D * c + i] =
                            (1..D).fold(w[i] * gc[0], |s, j| s + w[i + D * j] * gc[j]);
                    }
                }
            }
        }
        // H_bc for b, c ≥ 1 from the lower blocks.
        let block = |h: &SMatrix<f64, K, K>, b: usize, c: usize, i: usize, k: usize| {
            if c <= b {
                h[(D * b + i, D * c + k)]
            } else {
                h[(D * c + k, D * b + i)]
            }
        };
        for b in 1..N {
            for k in 0..D {
                for i in 0..D {
                    h[(D * b + i, k)] = -(1..N).fold(0.0, |s, c| s + block(h, b, c, i, k));
                }
            }
        }
        for k in 0..D {
            for i in k..D {
                h[(i, k)] = -(1..N).fold(0.0, |s, b| s + h[(D * b + i, k)]);
            }
        }
        for c in 0..K {
            for r in c + 1..K {
                h[(c, r)] = h[(r, c)];
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Vector2, Vector3};

    /// Values in [−0.5, 0.5) from a xorshift generator.
    fn sampler(seed: u64) -> impl FnMut() -> f64 {
        let mut state = seed | 1;
        move || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            (state >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        }
    }

    /// The AVX2 build against the baseline bit for bit, and both against
    /// V Bᵀ A B with B = ∂vec(F)/∂x formed explicitly, for a random symmetric A.
    fn check_builds<const D: usize, const N: usize, const DD: usize, const K: usize>(
        simplex: &Simplex<D, N>,
        next: &mut impl FnMut() -> f64,
    ) {
        let a = SMatrix::<f64, DD, DD>::from_fn(|_, _| next());
        let a = a + a.transpose();
        // NaN to start with: every entry must be overwritten.
        let mut base = SMatrix::<f64, K, K>::from_element(f64::NAN);
        simplex.hessian_kernel(&a, &mut base);
        let mut avx2 = SMatrix::<f64, K, K>::from_element(f64::NAN);
        // SAFETY: the callers check that the CPU has AVX2.
        unsafe { simplex.hessian_avx2(&a, &mut avx2) };
        assert!(
            base.iter()
                .zip(avx2.iter())
                .all(|(x, y)| x.to_bits() == y.to_bits())
        );
        let b = SMatrix::<f64, DD, K>::from_fn(|r, c| {
            let (i, j) = (r % D, r / D);
            let (vertex, k) = (c / D, c % D);
            if i == k {
                simplex.grads[vertex][j]
            } else {
                0.0
            }
        });
        let explicit = b.transpose() * a * b * simplex.measure;
        assert!((base - explicit).norm() <= 1e-12 * explicit.norm());
        assert_eq!(base, base.transpose());
    }

    #[test]
    fn every_build_of_the_hessian_gives_the_same_bits() {
        #[cfg(target_arch = "x86_64")]
        if crate::linalg::has_avx2() {
            for seed in 1..40u64 {
                let mut next = sampler(seed);
                let tet = Simplex::<3, 4>::new(&[
                    Vector3::zeros(),
                    Vector3::new(1.0 + next(), next(), next()),
                    Vector3::new(next(), 1.0 + next(), next()),
                    Vector3::new(next(), next(), 1.0 + next()),
                ])
                .unwrap();
                check_builds::<3, 4, 9, 12>(&tet, &mut next);
                let tri = Simplex::<2, 3>::new(&[
                    Vector2::zeros(),
                    Vector2::new(1.0 + next(), next()),
                    Vector2::new(next(), 1.0 + next()),
                ])
                .unwrap();
                check_builds::<2, 3, 4, 6>(&tri, &mut next);
            }
        }
    }
}
