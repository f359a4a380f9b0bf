//! IPC-style log barrier against a ground plane.

use crate::prelude::*;

/// Contact of one vertex with the half-space n·x ≥ o (a ground plane), by
/// the IPC log barrier of the distance d = n·x − o:
///
/// b(d) = −κ (d − d̂)² ln(d/d̂) for 0 < d < d̂,  0 for d ≥ d̂,  +∞ for d ≤ 0,
///
/// with κ the stiffness (default 1) and d̂ the activation distance. b is C²
/// at d = d̂ (b = b′ = b″ = 0 there), convex on (0, d̂), and
///
/// b′(d) = −κ [2(d − d̂) ln(d/d̂) + (d − d̂)²/d],
/// b″(d) = −κ [2 ln(d/d̂) + 4(d − d̂)/d − (d − d̂)²/d²],
///
/// so ∂E/∂x = b′(d) n and ∂²E/∂x² = b″(d) nnᵀ (positive semi-definite).
/// It is not translation or rotation invariant (the plane is fixed in
/// space).
///
/// # Penetration
///
/// For d ≤ 0 the state is inadmissible: E = +∞ and the gradient and Hessian
/// are zero (as AD of the constant +∞), so a line search rejects the step and
/// no NaN appears. The same holds for 0 < d so small that b′ or b″
/// overflows f64 (about d < 10⁻¹⁵⁴ d̂ max(1, √κ)).
///
/// ```
/// use ergon::prelude::*;
/// use ergon::energies::HalfSpaceBarrier;
///
/// let ground = HalfSpaceBarrier::new(Vector3::y(), 0.0, 0.1)?.with_stiffness(1e3)?;
/// let x: [Vector3<f64>; 1] = [Vector3::new(0.0, 0.05, 0.0)]; // d = d̂/2
/// let b = -1e3 * 0.05f64.powi(2) * 0.5f64.ln();
/// assert!((ground.energy(&x) - b).abs() < 1e-12);
/// assert!(ground.gradient(&x)[1] < 0.0);                     // pushes up
/// assert!(ground.energy(&[Vector3::new(0.0, -0.01f64, 0.0)]).is_infinite());
/// # Ok::<(), ergon::Error>(())
/// ```
///
/// Reference: Li et al., "Incremental Potential Contact" (TOG 39(4), 2020),
/// eq. (6).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HalfSpaceBarrier {
    normal: Vector3<f64>,
    offset: f64,
    d_hat: f64,
    stiffness: f64,
}

impl HalfSpaceBarrier {
    /// The barrier for the half-space `normal`·x ≥ `offset` with activation
    /// distance `d_hat`, stiffness 1. A non-unit normal is normalized and the
    /// offset divided by its length (the same half-space).
    ///
    /// Errors: [`Error::NonFinite`] for a NaN/∞ normal or offset,
    /// [`Error::InvalidParameter`] for a zero normal (`"normal"`, its
    /// length) or d̂ not finite and > 0 (`"d_hat"`).
    pub fn new(normal: Vector3<f64>, offset: f64, d_hat: f64) -> Result<Self> {
        if !normal.iter().all(|v| v.is_finite()) || !offset.is_finite() {
            return Err(Error::NonFinite(format!(
                "half-space normal {normal:?}, offset {offset}"
            )));
        }
        let len = normal.norm();
        if !(len > 0.0 && len.is_finite()) {
            return Err(Error::InvalidParameter {
                name: "normal",
                value: len,
                reason: "the half-space normal must be nonzero",
            });
        }
        if !(d_hat.is_finite() && d_hat > 0.0) {
            return Err(Error::InvalidParameter {
                name: "d_hat",
                value: d_hat,
                reason: "the barrier activation distance must be finite and > 0",
            });
        }
        Ok(Self {
            normal: normal / len,
            offset: offset / len,
            d_hat,
            stiffness: 1.0,
        })
    }

    /// The same barrier with stiffness κ = `k` (replaces the current one).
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

    /// The unit normal n.
    pub fn normal(&self) -> Vector3<f64> {
        self.normal
    }

    /// The offset o (for the unit normal).
    pub fn offset(&self) -> f64 {
        self.offset
    }

    /// The activation distance d̂ > 0.
    pub fn d_hat(&self) -> f64 {
        self.d_hat
    }

    /// The signed distance d = n·x − o to the plane (any scalar type).
    pub fn distance<T: Real>(&self, x: &Vector3<T>) -> T {
        x[0] * self.normal[0] + x[1] * self.normal[1] + x[2] * self.normal[2] - self.offset
    }

    /// (b, b′, b″) at distance `d`: `None` where the state is inadmissible
    /// (d ≤ 0, or b″ overflows).
    pub fn barrier(&self, d: f64) -> Option<(f64, f64, f64)> {
        if d.is_nan() || d <= 0.0 {
            return None;
        }
        if d >= self.d_hat {
            return Some((0.0, 0.0, 0.0));
        }
        let k = self.stiffness;
        let (r, ln) = (d - self.d_hat, (d / self.d_hat).ln());
        let (r_d, r2_d2) = (r / d, (r / d) * (r / d));
        let b = -k * r * r * ln;
        let b1 = -k * (2.0 * r * ln + r * r_d);
        let b2 = -k * (2.0 * ln + 4.0 * r_d - r2_d2);
        (b1.is_finite() && b2.is_finite()).then_some((b, b1, b2))
    }
}

impl Stencil<1, 3> for HalfSpaceBarrier {
    fn energy<T: Real>(&self, x: &[Vector3<T>; 1]) -> T {
        let d = self.distance(&x[0]);
        match self.barrier(d.re()) {
            None => T::from(f64::INFINITY),
            Some(_) if d >= self.d_hat => T::zero(),
            Some(_) => {
                let r = d - self.d_hat;
                -(r * r * (d * (1.0 / self.d_hat)).ln() * self.stiffness)
            }
        }
    }

    /// One call for what the assembly needs, from the closed forms below
    /// (the Hessian then goes through the PSD test of
    /// [`project_symmetric`]).
    fn evaluate(&self, x: &[Vector3<f64>; 1], need: Need) -> StencilEvaluation<3> {
        Evaluation::from_exact_hessian(
            need,
            || self.energy(x),
            || self.closed_gradient(x),
            || self.closed_energy_gradient_hessian(x),
        )
    }
}

/// The closed forms behind `evaluate`.
impl HalfSpaceBarrier {
    fn closed_gradient(&self, x: &[Vector3<f64>; 1]) -> SVector<f64, 3> {
        match self.barrier(self.distance(&x[0])) {
            Some((_, b1, _)) => self.normal * b1,
            None => SVector::zeros(),
        }
    }

    fn closed_energy_gradient_hessian(
        &self,
        x: &[Vector3<f64>; 1],
    ) -> (f64, SVector<f64, 3>, SMatrix<f64, 3, 3>) {
        match self.barrier(self.distance(&x[0])) {
            Some((b, b1, b2)) => (
                b,
                self.normal * b1,
                self.normal * self.normal.transpose() * b2,
            ),
            None => (f64::INFINITY, SVector::zeros(), SMatrix::zeros()),
        }
    }
}

/// For XPBD the barrier's half-space is a hard contact: the one-sided
/// constraint C = n·x − o ≥ 0 with compliance 0 (projected only while
/// violated). The barrier width d̂ and stiffness play no role there.
impl Constraint<1, 3> for HalfSpaceBarrier {
    fn constraint<T: Real>(&self, x: &[Vector3<T>; 1]) -> T {
        self.distance(&x[0])
    }

    fn compliance(&self) -> f64 {
        0.0
    }

    fn kind(&self) -> ConstraintKind {
        ConstraintKind::Inequality
    }

    fn constraint_gradient(&self, x: &[Vector3<f64>; 1]) -> (f64, SVector<f64, 3>) {
        (self.distance(&x[0]), self.normal)
    }
}
