//! The classic mass–spring.

use crate::prelude::*;

/// Below this fraction of the rest length a spring counts as collapsed.
const COLLAPSED: f64 = 1e-12;

/// A linear spring between 2 vertices, the classic mass–spring:
///
/// E = k/2 (‖e‖ − L)²,  e = x₁ − x₀,
///
/// with stiffness k (default 1, in energy per length²) and rest length L,
/// taken from the rest positions or given with
/// [`with_rest_length`](Self::with_rest_length). Unlike [`super::Distance`]
/// it is not scaled by the rest length, and L = 0 is allowed (a zero-length
/// spring, E = k/2 ‖e‖², smooth everywhere).
///
/// # As a constraint (XPBD)
///
/// E = ½ k_C C² with C = ‖e‖ − L ([`constraint`](Self::constraint)) and
/// k_C = k ([`constraint_stiffness`](Self::constraint_stiffness) equals
/// [`stiffness`](Self::stiffness)).
///
/// # Derivatives (hand-coded)
///
/// With u = e/‖e‖: ∂E/∂x₁ = k (‖e‖ − L) u = −∂E/∂x₀, and the Hessian is
/// [[B, −B], [−B, B]] with B = k (uuᵀ + (1 − L/‖e‖)(I − uuᵀ)); for L = 0,
/// B = k I.
///
/// # Collapsed spring
///
/// For L > 0, E has a cusp (local maximum k L²/2) at ‖e‖ = 0. For
/// ‖e‖ ≤ 10⁻¹² L the energy keeps its value and the gradient and Hessian are
/// zero (`energy` drops its derivative parts there too, so AD agrees and no
/// NaN appears).
///
/// ```
/// use ergon::prelude::*;
/// use ergon::energies::Spring;
///
/// let rest = [Vector3::zeros(), Vector3::x()];
/// let s = Spring::new(&rest)?.with_stiffness(10.0)?;
/// let x: [Vector3<f64>; 2] = [Vector3::zeros(), Vector3::new(1.5, 0.0, 0.0)];
/// assert!((s.energy(&x) - 0.5 * 10.0 * 0.25).abs() < 1e-12);
/// assert!((s.gradient(&x)[3] - 5.0).abs() < 1e-12);  // k (‖e‖ − L)
/// # Ok::<(), ergon::Error>(())
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Spring {
    rest_length: f64,
    stiffness: f64,
}

impl Spring {
    /// A spring at rest in configuration `rest` (L = ‖x̄₁ − x̄₀‖, which may
    /// be 0), with stiffness 1.
    ///
    /// Errors: [`Error::NonFinite`] for NaN/∞ coordinates.
    pub fn new(rest: &[Vector3<f64>; 2]) -> Result<Self> {
        for (a, p) in rest.iter().enumerate() {
            if !p.iter().all(|v| v.is_finite()) {
                return Err(Error::NonFinite(format!(
                    "rest position of vertex {a}: {p:?}"
                )));
            }
        }
        Self::default().with_rest_length((rest[1] - rest[0]).norm())
    }

    /// The same spring with rest length `l` (replaces the current one).
    ///
    /// Errors: [`Error::InvalidParameter`] unless `l` is finite and ≥ 0.
    pub fn with_rest_length(mut self, l: f64) -> Result<Self> {
        if !(l.is_finite() && l >= 0.0) {
            return Err(Error::InvalidParameter {
                name: "rest_length",
                value: l,
                reason: "must be finite and >= 0",
            });
        }
        self.rest_length = l;
        Ok(self)
    }

    /// The same spring with stiffness `k` (replaces the current one).
    ///
    /// Errors: [`Error::InvalidParameter`] unless `k` is finite and > 0.
    pub fn with_stiffness(mut self, k: f64) -> Result<Self> {
        self.stiffness = positive_parameter("stiffness", k)?;
        Ok(self)
    }

    /// The stiffness k.
    pub fn stiffness(&self) -> f64 {
        self.stiffness
    }

    /// The rest length L ≥ 0.
    pub fn rest_length(&self) -> f64 {
        self.rest_length
    }

    /// k_C = k, so that E = ½ k_C C².
    pub fn constraint_stiffness(&self) -> f64 {
        self.stiffness
    }

    /// A collapsed spring with L > 0, where the derivatives are set to zero.
    fn collapsed(&self, l: f64) -> bool {
        self.rest_length > 0.0 && l <= COLLAPSED * self.rest_length
    }
}

impl Default for Spring {
    /// A zero-length spring of stiffness 1 (E = ½‖e‖²).
    fn default() -> Self {
        Self {
            rest_length: 0.0,
            stiffness: 1.0,
        }
    }
}

/// g = (−v, v).
fn set_pair(g: &mut SVector<f64, 6>, v: &Vector3<f64>) {
    for i in 0..3 {
        g[i] = -v[i];
        g[3 + i] = v[i];
    }
}

impl Stencil<2, 6> for Spring {
    fn energy<T: Real>(&self, x: &[Vector3<T>; 2]) -> T {
        let e = x[1] - x[0];
        let half_k = 0.5 * self.stiffness;
        let energy = if self.rest_length == 0.0 {
            dot(&e, &e) * half_k
        } else {
            let l = norm(&e);
            if self.collapsed(l.re()) {
                let c = l.re() - self.rest_length;
                return T::from(half_k * c * c);
            }
            let c = l - self.rest_length;
            c * c * half_k
        };
        overflow_to_infinity(energy, || x.iter().all(finite_entries))
    }

    /// One call for what the assembly needs, from the closed forms below
    /// (the Hessian then goes through the PSD test of
    /// [`project_symmetric`]).
    fn evaluate(&self, x: &[Vector3<f64>; 2], need: Need) -> StencilEvaluation<6> {
        Evaluation::from_exact_hessian(
            need,
            || self.energy(x),
            || self.closed_gradient(x),
            || self.closed_energy_gradient_hessian(x),
        )
    }
}

/// The closed forms behind `evaluate`.
impl Spring {
    fn closed_gradient(&self, x: &[Vector3<f64>; 2]) -> SVector<f64, 6> {
        let e = x[1] - x[0];
        let l = norm(&e);
        let mut g = SVector::zeros();
        if self.rest_length == 0.0 {
            set_pair(&mut g, &(e * self.stiffness));
        } else if !self.collapsed(l) {
            set_pair(&mut g, &(e * (self.stiffness * (l - self.rest_length) / l)));
        }
        overflow_to_inadmissible(self.energy(x), &mut [g.as_mut_slice()], || {
            x.iter().all(finite_entries)
        });
        g
    }

    fn closed_energy_gradient_hessian(
        &self,
        x: &[Vector3<f64>; 2],
    ) -> (f64, SVector<f64, 6>, SMatrix<f64, 6, 6>) {
        let k = self.stiffness;
        let e = x[1] - x[0];
        let l = norm(&e);
        let c = l - self.rest_length;
        let energy = 0.5 * k * c * c;
        if self.collapsed(l) {
            return (energy, SVector::zeros(), SMatrix::zeros());
        }
        let mut g = SVector::zeros();
        // B = k (uuᵀ + t (I − uuᵀ)) = k (L/‖e‖ uuᵀ + t I), t = C/‖e‖ = 1 − L/‖e‖;
        // written with e instead of u so that L = 0 (t = 1) needs no ‖e‖ > 0.
        let (t, w) = if self.rest_length == 0.0 {
            (1.0, 0.0)
        } else {
            (c / l, k * self.rest_length / (l * l * l))
        };
        set_pair(&mut g, &(e * (k * t)));
        let b = Matrix3::from_fn(|i, j| w * e[i] * e[j] + if i == j { k * t } else { 0.0 });
        let mut h = SMatrix::<f64, 6, 6>::zeros();
        for j in 0..3 {
            for i in 0..3 {
                h[(i, j)] = b[(i, j)];
                h[(i + 3, j + 3)] = b[(i, j)];
                h[(i + 3, j)] = -b[(i, j)];
                h[(i, j + 3)] = -b[(i, j)];
            }
        }
        let energy =
            overflow_to_inadmissible(energy, &mut [g.as_mut_slice(), h.as_mut_slice()], || {
                x.iter().all(finite_entries)
            });
        (energy, g, h)
    }
}

impl Constraint<2, 6> for Spring {
    /// The constraint C = ‖x₁ − x₀‖ − L (any scalar type).
    fn constraint<T: Real>(&self, x: &[Vector3<T>; 2]) -> T {
        norm(&(x[1] - x[0])) - self.rest_length
    }

    /// α = 1/k_C (see [`constraint_stiffness`](Self::constraint_stiffness)).
    fn compliance(&self) -> f64 {
        1.0 / self.constraint_stiffness()
    }

    /// C and ∇C (zero when the direction is undefined: ‖e‖ = 0, or a
    /// collapsed spring with L > 0).
    fn constraint_gradient(&self, x: &[Vector3<f64>; 2]) -> (f64, SVector<f64, 6>) {
        let e = x[1] - x[0];
        let l = norm(&e);
        let mut g = SVector::zeros();
        if l > COLLAPSED * self.rest_length && l > 0.0 {
            set_pair(&mut g, &(e / l));
        }
        (l - self.rest_length, g)
    }
}
