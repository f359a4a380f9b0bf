//! Edge-length energy in the lecture's form.

use crate::prelude::*;

/// Below this fraction of the rest length an edge counts as collapsed.
const COLLAPSED: f64 = 1e-12;

/// Edge-length energy over 2 vertices, in the lecture's form
///
/// E = k (1 − ‖e‖/‖ē‖)² ‖ē‖,  e = x₁ − x₀,
///
/// with ē the rest edge and k the stiffness (default 1). Scaling by ‖ē‖
/// makes a mesh's total energy converge under refinement.
///
/// # As a constraint (XPBD)
///
/// k (1 − ‖e‖/‖ē‖)² ‖ē‖ = k (‖e‖ − ‖ē‖)²/‖ē‖, so E = ½ k_C C² with
///
/// C = ‖e‖ − ‖ē‖ ([`constraint`](Self::constraint), a length) and
/// k_C = 2k/‖ē‖ ([`constraint_stiffness`](Self::constraint_stiffness));
/// [`stiffness`](Self::stiffness) returns k itself.
///
/// # Derivatives (hand-coded)
///
/// With u = e/‖e‖ and P = (I − uuᵀ)/‖e‖: ∂C/∂x₁ = u = −∂C/∂x₀ and
/// ∂²C/∂x² = [[P, −P], [−P, P]]; then ∇E = k_C C ∇C and
/// ∇²E = k_C (∇C ∇Cᵀ + C ∇²C). The Hessian is indefinite when compressed
/// (C < 0 makes the transverse term negative).
///
/// # Collapsed edge
///
/// At ‖e‖ = 0 the direction u is undefined and E has a cusp (a local maximum,
/// E ≈ k‖ē‖). For ‖e‖ ≤ 10⁻¹² ‖ē‖ the energy keeps its value but the gradient
/// and Hessian are zero (0 is in the generalized gradient there); `energy`
/// drops its derivative parts in that ball too, so AD agrees and no NaN
/// appears.
///
/// ```
/// use ergon::prelude::*;
/// use ergon::energies::Distance;
///
/// let rest = [Vector3::zeros(), Vector3::new(2.0, 0.0, 0.0)];
/// let d = Distance::new(&rest)?.with_stiffness(3.0)?;
/// let x: [Vector3<f64>; 2] = [Vector3::zeros(), Vector3::new(3.0, 0.0, 0.0)]; // stretched by half
/// assert!((d.energy(&x) - 3.0 * 0.25 * 2.0).abs() < 1e-12);
/// assert!((d.gradient(&x)[3] - 3.0).abs() < 1e-12);         // k_C C = (2k/2)·1
/// # Ok::<(), ergon::Error>(())
/// ```
///
/// Reference: the lecture *Physics Based Animation* ("distance constraint").
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Distance {
    rest_length: f64,
    stiffness: f64,
}

impl Distance {
    /// The energy at rest in configuration `rest`, with stiffness 1.
    ///
    /// Errors: [`Error::NonFinite`] for NaN/∞ coordinates,
    /// [`Error::Degenerate`] for coincident rest vertices (‖ē‖ = 0).
    pub fn new(rest: &[Vector3<f64>; 2]) -> Result<Self> {
        for (a, p) in rest.iter().enumerate() {
            if !p.iter().all(|v| v.is_finite()) {
                return Err(Error::NonFinite(format!(
                    "rest position of vertex {a}: {p:?}"
                )));
            }
        }
        let rest_length = (rest[1] - rest[0]).norm();
        if rest_length == 0.0 || !rest_length.is_finite() {
            return Err(Error::Degenerate(format!(
                "distance stencil with rest length {rest_length:e}"
            )));
        }
        Ok(Self {
            rest_length,
            stiffness: 1.0,
        })
    }

    /// The same energy scaled by the stiffness `k` (replaces the current one).
    ///
    /// Errors: [`Error::InvalidParameter`] unless `k` is finite and > 0.
    pub fn with_stiffness(mut self, k: f64) -> Result<Self> {
        self.stiffness = positive_parameter("stiffness", k)?;
        Ok(self)
    }

    /// The same energy with rest length `length` (replaces ‖ē‖ from the
    /// rest configuration): pre-stretched or slack edges.
    ///
    /// Errors: [`Error::InvalidParameter`] unless `length` is finite and > 0.
    ///
    /// ```
    /// use ergon::prelude::*;
    /// use ergon::energies::Distance;
    ///
    /// let rest = [Vector3::zeros(), Vector3::new(2.0, 0.0, 0.0)];
    /// let d = Distance::new(&rest)?.with_rest_length(1.0)?;
    /// // Pulled to twice its rest length: E = k (1 − 2)² · 1 = 1.
    /// assert!((d.energy(&rest) - 1.0).abs() < 1e-12);
    /// assert!(Distance::new(&rest)?.with_rest_length(0.0).is_err());
    /// # Ok::<(), ergon::Error>(())
    /// ```
    pub fn with_rest_length(mut self, length: f64) -> Result<Self> {
        self.rest_length = positive_parameter("rest_length", length)?;
        Ok(self)
    }

    /// The stiffness k.
    pub fn stiffness(&self) -> f64 {
        self.stiffness
    }

    /// The rest length ‖ē‖ > 0.
    pub fn rest_length(&self) -> f64 {
        self.rest_length
    }

    /// k_C = 2k/‖ē‖, so that E = ½ k_C C².
    pub fn constraint_stiffness(&self) -> f64 {
        2.0 * self.stiffness / self.rest_length
    }

    fn collapsed(&self, l: f64) -> bool {
        l <= COLLAPSED * self.rest_length
    }
}

/// g = (−u, u).
fn set_pair(g: &mut SVector<f64, 6>, u: &Vector3<f64>) {
    for i in 0..3 {
        g[i] = -u[i];
        g[3 + i] = u[i];
    }
}

impl Stencil<2, 6> for Distance {
    fn energy<T: Real>(&self, x: &[Vector3<T>; 2]) -> T {
        let l = norm(&(x[1] - x[0]));
        let kc = 0.5 * self.constraint_stiffness();
        if self.collapsed(l.re()) {
            let c = l.re() - self.rest_length;
            return T::from(kc * c * c);
        }
        let c = l - self.rest_length;
        overflow_to_infinity(c * c * kc, || x.iter().all(finite_entries))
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
impl Distance {
    fn closed_gradient(&self, x: &[Vector3<f64>; 2]) -> SVector<f64, 6> {
        let (c, g) = self.constraint_gradient(x);
        let kc = self.constraint_stiffness();
        let mut g = g * (kc * c);
        overflow_to_inadmissible(0.5 * kc * c * c, &mut [g.as_mut_slice()], || {
            x.iter().all(finite_entries)
        });
        g
    }

    fn closed_energy_gradient_hessian(
        &self,
        x: &[Vector3<f64>; 2],
    ) -> (f64, SVector<f64, 6>, SMatrix<f64, 6, 6>) {
        let kc = self.constraint_stiffness();
        let e = x[1] - x[0];
        let l = norm(&e);
        let c = l - self.rest_length;
        let energy = 0.5 * kc * c * c;
        if self.collapsed(l) {
            return (energy, SVector::zeros(), SMatrix::zeros());
        }
        let u = e / l;
        let mut g = SVector::zeros();
        set_pair(&mut g, &u);
        // Block B = k_C (uuᵀ + C (I − uuᵀ)/‖e‖) = k_C ((1 − C/‖e‖) uuᵀ + C/‖e‖ I).
        let t = c / l;
        let b =
            Matrix3::from_fn(|i, j| kc * ((1.0 - t) * u[i] * u[j] + if i == j { t } else { 0.0 }));
        let mut h = SMatrix::<f64, 6, 6>::zeros();
        for j in 0..3 {
            for i in 0..3 {
                h[(i, j)] = b[(i, j)];
                h[(i + 3, j + 3)] = b[(i, j)];
                h[(i + 3, j)] = -b[(i, j)];
                h[(i, j + 3)] = -b[(i, j)];
            }
        }
        let mut g = g * (kc * c);
        let energy =
            overflow_to_inadmissible(energy, &mut [g.as_mut_slice(), h.as_mut_slice()], || {
                x.iter().all(finite_entries)
            });
        (energy, g, h)
    }
}

impl Constraint<2, 6> for Distance {
    /// The constraint C = ‖x₁ − x₀‖ − ‖ē‖ (any scalar type).
    fn constraint<T: Real>(&self, x: &[Vector3<T>; 2]) -> T {
        norm(&(x[1] - x[0])) - self.rest_length
    }

    /// α = 1/k_C (see [`constraint_stiffness`](Self::constraint_stiffness)).
    fn compliance(&self) -> f64 {
        1.0 / self.constraint_stiffness()
    }

    /// C and ∇C (zero for a collapsed edge, see the type's doc).
    fn constraint_gradient(&self, x: &[Vector3<f64>; 2]) -> (f64, SVector<f64, 6>) {
        let e = x[1] - x[0];
        let l = norm(&e);
        let mut g = SVector::zeros();
        if l > COLLAPSED * self.rest_length {
            let u = e / l;
            set_pair(&mut g, &u);
        }
        (l - self.rest_length, g)
    }
}
