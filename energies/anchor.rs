//! A zero-length spring to a fixed point: pins and mouse drags.

use crate::prelude::*;

/// Pulls one vertex towards a target point p with a zero-length spring:
///
/// E = k/2 ‖x − p‖²,  ∂E/∂x = k (x − p),  ∂²E/∂x² = k I,
///
/// with stiffness k (default 1). Use it for soft pins and for mouse drags
/// (move the target with [`set_target`](Self::set_target) every frame).
/// It is smooth everywhere; it is not translation or rotation invariant
/// (the target is fixed in space), so its forces have a net value.
///
/// An XPBD solver would use C = ‖x − p‖ (k_C = k), whose gradient is
/// undefined at x = p; no `constraint` method is provided for that reason
/// (pin by zero inverse mass, or project x towards p directly).
///
/// ```
/// use ergon::prelude::*;
/// use ergon::energies::Anchor;
///
/// let mut pin = Anchor::new(Vector3::zeros())?.with_stiffness(100.0)?;
/// pin.set_target(Vector3::new(0.0, 1.0, 0.0))?;           // drag upwards
/// let x = [Vector3::zeros()];
/// assert!((-pin.gradient(&x)[1] - 100.0).abs() < 1e-12);  // force k (p − x)
/// # Ok::<(), ergon::Error>(())
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Anchor {
    target: Vector3<f64>,
    stiffness: f64,
}

impl Anchor {
    /// An anchor to `target` with stiffness 1.
    ///
    /// Errors: [`Error::NonFinite`] for a NaN/∞ target.
    pub fn new(target: Vector3<f64>) -> Result<Self> {
        let mut a = Self {
            target: Vector3::zeros(),
            stiffness: 1.0,
        };
        a.set_target(target)?;
        Ok(a)
    }

    /// The same anchor with stiffness `k` (replaces the current one).
    ///
    /// Errors: [`Error::InvalidParameter`] unless `k` is finite and > 0.
    pub fn with_stiffness(mut self, k: f64) -> Result<Self> {
        self.stiffness = positive_parameter("stiffness", k)?;
        Ok(self)
    }

    /// Moves the target point p (a mouse drag).
    ///
    /// Errors: [`Error::NonFinite`] for a NaN/∞ target; the anchor is then
    /// left unchanged.
    pub fn set_target(&mut self, target: Vector3<f64>) -> Result<()> {
        if !target.iter().all(|v| v.is_finite()) {
            return Err(Error::NonFinite(format!("anchor target {target:?}")));
        }
        self.target = target;
        Ok(())
    }

    /// The target point p.
    pub fn target(&self) -> Vector3<f64> {
        self.target
    }

    /// The stiffness k.
    pub fn stiffness(&self) -> f64 {
        self.stiffness
    }
}

impl Stencil<1, 3> for Anchor {
    fn energy<T: Real>(&self, x: &[Vector3<T>; 1]) -> T {
        let d = Vector3::from_fn(|i, _| x[0][i] - self.target[i]);
        overflow_to_infinity(dot(&d, &d) * (0.5 * self.stiffness), || {
            x.iter().all(finite_entries)
        })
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
impl Anchor {
    fn closed_gradient(&self, x: &[Vector3<f64>; 1]) -> SVector<f64, 3> {
        let d = x[0] - self.target;
        let mut g = d * self.stiffness;
        overflow_to_inadmissible(
            0.5 * self.stiffness * d.norm_squared(),
            &mut [g.as_mut_slice()],
            || x.iter().all(finite_entries),
        );
        g
    }

    fn closed_energy_gradient_hessian(
        &self,
        x: &[Vector3<f64>; 1],
    ) -> (f64, SVector<f64, 3>, SMatrix<f64, 3, 3>) {
        let d = x[0] - self.target;
        let (mut g, mut h) = (d * self.stiffness, Matrix3::identity() * self.stiffness);
        let energy = overflow_to_inadmissible(
            0.5 * self.stiffness * d.norm_squared(),
            &mut [g.as_mut_slice(), h.as_mut_slice()],
            || x.iter().all(finite_entries),
        );
        (energy, g, h)
    }
}
