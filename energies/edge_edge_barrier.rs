//! IPC barrier between two edges, with the parallel-edge mollifier.

use crate::prelude::*;

/// Fraction of ‖ā‖²‖b̄‖² (rest edges) below which the mollifier acts.
const MOLLIFIER_FRACTION: f64 = 1e-3;

/// The IPC contact barrier of the edges x₀–x₁ and x₂–x₃, mollified:
///
/// E = m(x) b(s),  b(s) = −κ (s − ŝ)² ln(s/ŝ) for s < ŝ,
///
/// on the squared distance s of [`EdgeEdgeDistance`](crate::energies::EdgeEdgeDistance), ŝ = d̂², and the
/// mollifier m of [`edge_edge_mollifier`] at x = ‖(x₁ − x₀) × (x₃ − x₂)‖²
/// with εₓ = 10⁻³ ‖ā‖²‖b̄‖² from the rest edges ā, b̄. Where the edges are
/// nearly parallel the distance type switches and s is only C⁰; m(x) → 0
/// there makes E C¹ (IPC supplementary). E = +∞ for s ≤ 0 unless the edges
/// are exactly parallel (m = 0); touching parallel edges are caught by the
/// point–triangle pairs of their endpoints.
///
/// # Derivatives (hand-coded)
///
/// Without mollification (x ≥ εₓ): ∇E = b′∇s, ∇²E = b″∇s∇sᵀ + b′∇²s,
/// projected in the kernel's ≤ 5-dimensional subspace. With it:
/// ∇E = m∇b + b∇m and ∇²E = m∇²b + b∇²m + ∇m∇bᵀ + ∇b∇mᵀ, with ∇m = m′∇x,
/// ∇²m = m″∇x∇xᵀ + m′∇²x, projected as a 12 × 12 block.
///
/// ```
/// use ergon::prelude::*;
/// use ergon::energies::EdgeEdgeBarrier;
///
/// let rest: [Vector3<f64>; 4] = [
///     Vector3::new(-1.0, 0.0, 0.0), Vector3::new(1.0, 0.0, 0.0),
///     Vector3::new(0.0, -1.0, 0.05), Vector3::new(0.0, 1.0, 0.05),
/// ];
/// let b = EdgeEdgeBarrier::new(&rest, 0.1)?;
/// let (s, s_hat) = (0.05f64.powi(2), 0.01);
/// assert!((b.energy(&rest) - -(s - s_hat).powi(2) * (s / s_hat).ln()).abs() < 1e-15);
/// # Ok::<(), ergon::Error>(())
/// ```
///
/// Reference: Li et al., "Incremental Potential Contact" (TOG 39(4), 2020),
/// eq. (6), §4 and supplementary (mollifier).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EdgeEdgeBarrier {
    s_hat: f64,
    stiffness: f64,
    eps_x: f64,
}

impl EdgeEdgeBarrier {
    /// The barrier for edges with rest positions `rest` and activation
    /// distance `d_hat`, stiffness 1.
    ///
    /// Errors: [`Error::InvalidParameter`] unless d̂ is finite and > 0,
    /// [`Error::NonFinite`] for NaN/∞ rest positions, [`Error::Degenerate`]
    /// for a zero-length rest edge.
    pub fn new(rest: &[Vector3<f64>; 4], d_hat: f64) -> Result<Self> {
        let s_hat = squared_activation(d_hat)?;
        if !rest.iter().all(|p| p.iter().all(|v| v.is_finite())) {
            return Err(Error::NonFinite(format!(
                "edge–edge rest positions {rest:?}"
            )));
        }
        let eps_x = MOLLIFIER_FRACTION
            * (rest[1] - rest[0]).norm_squared()
            * (rest[3] - rest[2]).norm_squared();
        if eps_x.is_nan() || eps_x <= 0.0 {
            return Err(Error::Degenerate(
                "edge–edge barrier with a zero-length rest edge".into(),
            ));
        }
        Ok(Self {
            s_hat,
            stiffness: 1.0,
            eps_x,
        })
    }

    /// The same barrier with stiffness κ = `k`.
    ///
    /// Errors: [`Error::InvalidParameter`] unless `k` is finite and > 0.
    pub fn with_stiffness(mut self, k: f64) -> Result<Self> {
        self.stiffness = positive_parameter("stiffness", k)?;
        Ok(self)
    }

    /// The stiffness κ.
    pub fn stiffness(&self) -> f64 {
        self.stiffness
    }

    /// The activation distance d̂.
    pub fn d_hat(&self) -> f64 {
        self.s_hat.sqrt()
    }

    /// The mollifier threshold εₓ.
    pub fn mollifier_threshold(&self) -> f64 {
        self.eps_x
    }

    /// E, ∇E, ∇²E (zero unless `hessian`), and the subspace basis when
    /// unmollified; `None` where E = +∞.
    #[allow(clippy::type_complexity)]
    fn kernel(
        &self,
        x: &[Vector3<f64>; 4],
        hessian: bool,
    ) -> Option<(
        f64,
        SVector<f64, 12>,
        SMatrix<f64, 12, 12>,
        Option<SMatrix<f64, 12, 5>>,
    )> {
        let zero = Some((0.0, SVector::zeros(), SMatrix::zeros(), None));
        let cx = (x[1] - x[0]).cross(&(x[3] - x[2])).norm_squared();
        let (m, m1, m2) = edge_edge_mollifier(cx, self.eps_x);
        if m == 0.0 {
            return zero;
        }
        let ty = edge_edge_type(x);
        let (b, gb, hb, basis) = if hessian {
            let k = squared_distance_kernel(ty, x);
            let (b, b1, b2) = ipc_barrier(k.value, self.s_hat, self.stiffness)?;
            if b1 == 0.0 {
                return zero;
            }
            let hb = k.gradient * (k.gradient.transpose() * b2) + k.hessian * b1;
            (b, k.gradient * b1, hb, k.basis)
        } else {
            let (s, gs) = squared_distance_gradient(ty, x);
            let (b, b1, _) = ipc_barrier(s, self.s_hat, self.stiffness)?;
            if b1 == 0.0 {
                return zero;
            }
            (b, gs * b1, SMatrix::zeros(), SMatrix::zeros())
        };
        if m == 1.0 {
            return Some((b, gb, hb, Some(basis)));
        }
        // Mollified (nearly parallel edges, rare): the product rule.
        let (_, gx, hx) = cross_norm_squared_derivatives(x);
        let gm = gx * m1;
        let h = if hessian {
            let hm = gx * (gx.transpose() * m2) + hx * m1;
            let cross_terms = gm * gb.transpose();
            hb * m + hm * b + cross_terms + cross_terms.transpose()
        } else {
            SMatrix::zeros()
        };
        Some((m * b, gb * m + gm * b, h, None))
    }
}

impl Stencil<4, 12> for EdgeEdgeBarrier {
    fn energy<T: Real>(&self, x: &[Vector3<T>; 4]) -> T {
        let re = x.map(|v| v.map(|c| c.re()));
        let n = cross(&(x[1] - x[0]), &(x[3] - x[2]));
        let cx = dot(&n, &n);
        if cx.re() <= 0.0 {
            return T::zero();
        }
        let s = squared_distance(edge_edge_type(&re), x);
        let b = ipc_barrier_value(s, self.s_hat, self.stiffness);
        if cx.re() >= self.eps_x || b.re() == 0.0 {
            return b;
        }
        let t = cx * (1.0 / self.eps_x);
        b * (-t + 2.0) * t
    }

    /// One call for what the assembly needs, from the hand-coded kernels
    /// (see "Derivatives" above).
    fn evaluate(&self, x: &[Vector3<f64>; 4], need: Need) -> StencilEvaluation<12> {
        if need == Need::Energy {
            return Evaluation::value_only(self.energy(x));
        }
        if let Need::Hessian(projection) = need {
            let cx = (x[1] - x[0]).cross(&(x[3] - x[2])).norm_squared();
            if projection != Projection::None && cx >= self.eps_x {
                // Unmollified (m = 1): the point–triangle path.
                return barrier_in_subspace(
                    &squared_distance_subspace(edge_edge_type(x), x),
                    self.s_hat,
                    self.stiffness,
                    projection,
                );
            }
        }
        let Some((e, g, h, basis)) = self.kernel(x, need.hessian().is_some()) else {
            return Evaluation::value_only(f64::INFINITY);
        };
        match need.hessian() {
            None => Evaluation::with_gradient(e, g),
            Some(_) if e == 0.0 => Evaluation::with_gradient(e, g),
            Some(projection) => Evaluation {
                value: e,
                gradient: g,
                hessian: match basis {
                    Some(q) => project_in_basis(&h, &q, projection),
                    None => project_symmetric(&h, projection),
                },
            },
        }
    }
}
