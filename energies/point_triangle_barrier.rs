//! IPC barrier between a point and a triangle.

use crate::prelude::*;

/// The IPC contact barrier of a point x₀ and a triangle (x₁, x₂, x₃):
///
/// E = b(s) = −κ (s − ŝ)² ln(s/ŝ) for s < ŝ, 0 otherwise,
///
/// on the squared distance s = d² of [`PointTriangleDistance`](crate::energies::PointTriangleDistance) (any
/// closest-feature type) with ŝ = d̂² and stiffness κ (default 1). E = +∞
/// for s ≤ 0 (touching or penetrating), with zero derivatives, so a line
/// search rejects such states and no NaN appears.
///
/// # Derivatives (hand-coded)
///
/// ∇E = b′(s) ∇s and ∇²E = b″(s) ∇s∇sᵀ + b′(s) ∇²s, with the squared
/// distance kernel for ∇s, ∇²s and [`ipc_barrier`] for b′, b″. Both live in
/// the ≤ 5-dimensional subspace of [`SquaredDistanceKernel::basis`], so the
/// PSD projection is a ≤ 5 × 5 eigenproblem ([`project_in_basis`]), equal to
/// the 12 × 12 one.
///
/// ```
/// use ergon::prelude::*;
/// use ergon::energies::PointTriangleBarrier;
///
/// let b = PointTriangleBarrier::new(0.1)?.with_stiffness(10.0)?;
/// let tri = [Vector3::zeros(), Vector3::x(), Vector3::y()];
/// let x: [Vector3<f64>; 4] = [Vector3::new(0.2, 0.2, 0.05), tri[0], tri[1], tri[2]];
/// let (s, s_hat) = (0.05f64.powi(2), 0.01);
/// assert!((b.energy(&x) - -10.0 * (s - s_hat).powi(2) * (s / s_hat).ln()).abs() < 1e-15);
/// assert!(b.gradient(&x)[2] < 0.0); // pushes the point up
/// # Ok::<(), ergon::Error>(())
/// ```
///
/// Reference: Li et al., "Incremental Potential Contact" (TOG 39(4), 2020),
/// eq. (6) and §4.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PointTriangleBarrier {
    s_hat: f64,
    stiffness: f64,
}

impl PointTriangleBarrier {
    /// The barrier with activation distance `d_hat`, stiffness 1.
    ///
    /// Errors: [`Error::InvalidParameter`] unless d̂ is finite and > 0.
    pub fn new(d_hat: f64) -> Result<Self> {
        Ok(Self {
            s_hat: squared_activation(d_hat)?,
            stiffness: 1.0,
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
}

impl Stencil<4, 12> for PointTriangleBarrier {
    fn energy<T: Real>(&self, x: &[Vector3<T>; 4]) -> T {
        let re = x.map(|v| v.map(|c| c.re()));
        let s = squared_distance(point_triangle_type(&re), x);
        ipc_barrier_value(s, self.s_hat, self.stiffness)
    }

    /// One call for what the assembly needs: b′, b″ from [`ipc_barrier`]
    /// on the hand-coded [`squared_distance_kernel`], the Hessian projected
    /// in the kernel's ≤ 5-dimensional subspace ([`project_in_basis`]).
    fn evaluate(&self, x: &[Vector3<f64>; 4], need: Need) -> StencilEvaluation<12> {
        if need == Need::Energy {
            return Evaluation::value_only(self.energy(x));
        }
        let ty = point_triangle_type(x);
        let Some(projection) = need.hessian() else {
            let (s, gs) = squared_distance_gradient(ty, x);
            return match ipc_barrier(s, self.s_hat, self.stiffness) {
                None => Evaluation::value_only(f64::INFINITY),
                Some((b, 0.0, _)) => Evaluation::value_only(b),
                Some((b, b1, _)) => Evaluation::with_gradient(b, gs * b1),
            };
        };
        if projection != Projection::None {
            return barrier_in_subspace(
                &squared_distance_subspace(ty, x),
                self.s_hat,
                self.stiffness,
                projection,
            );
        }
        let k = squared_distance_kernel(ty, x);
        let Some((b, b1, b2)) = ipc_barrier(k.value, self.s_hat, self.stiffness) else {
            return Evaluation::value_only(f64::INFINITY);
        };
        if b1 == 0.0 {
            return Evaluation::value_only(b);
        }
        let h = k.gradient * (k.gradient.transpose() * b2) + k.hessian * b1;
        Evaluation {
            value: b,
            gradient: k.gradient * b1,
            hessian: h,
        }
    }
}
