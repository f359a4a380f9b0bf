//! Tetrahedron volume preservation.

use crate::prelude::*;

/// Rest tetrahedra with |6V̄| ≤ `DEGENERATE` · (longest edge)³ are rejected.
const DEGENERATE: f64 = 1e-12;

/// Volume preservation of a tetrahedron (4 vertices):
///
/// E = k (V − V̄)² / |V̄|,  V = det[x₁ − x₀, x₂ − x₀, x₃ − x₀] / 6,
///
/// with the SIGNED volume V, its rest value V̄ and the stiffness k
/// (default 1). Because V is signed, an inverted tetrahedron (V = −V̄) costs
/// 4k|V̄|: orientation is preserved, not only the magnitude of the volume.
/// E is a polynomial in x, so it is smooth everywhere and never NaN for
/// finite input; a negatively oriented rest tet is fine (V̄ < 0).
///
/// # As a constraint (XPBD)
///
/// E = ½ k_C C² with C = V − V̄ ([`constraint`](Self::constraint), a volume)
/// and k_C = 2k/|V̄| ([`constraint_stiffness`](Self::constraint_stiffness));
/// [`stiffness`](Self::stiffness) returns k itself.
///
/// # Derivatives (hand-coded)
///
/// With eᵢ = xᵢ − x₀: ∂V/∂e₁ = e₂ × e₃/6, ∂V/∂e₂ = e₃ × e₁/6,
/// ∂V/∂e₃ = e₁ × e₂/6 (and ∂V/∂x₀ = −Σ); the second derivative blocks are
/// ∂²V/∂eᵢ∂eⱼ = −εᵢⱼₗ \[eₗ\]×/6 (zero for i = j). Then ∇E = k_C C ∇V and
/// ∇²E = k_C (∇V ∇Vᵀ + C ∇²V), pulled back from (e₁, e₂, e₃) to x.
///
/// ```
/// use ergon::prelude::*;
/// use ergon::energies::VolumePreservation;
///
/// let rest = [Vector3::zeros(), Vector3::x(), Vector3::y(), Vector3::z()]; // V̄ = 1/6
/// let v = VolumePreservation::new(&rest)?.with_stiffness(6.0)?;
/// let mut x = rest;
/// x[3].z = 2.0;                                           // V = 2/6
/// assert!((v.energy(&x) - 6.0 * (1.0 / 36.0) * 6.0).abs() < 1e-12);
/// # Ok::<(), ergon::Error>(())
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VolumePreservation {
    rest_volume: f64,
    stiffness: f64,
}

impl VolumePreservation {
    /// The energy at rest in configuration `rest`, with stiffness 1.
    ///
    /// Errors: [`Error::NonFinite`] for NaN/∞ coordinates,
    /// [`Error::Degenerate`] when |6V̄| ≤ 10⁻¹² L³ (L the longest rest edge):
    /// a flat or collapsed rest tetrahedron.
    pub fn new(rest: &[Vector3<f64>; 4]) -> Result<Self> {
        for (a, p) in rest.iter().enumerate() {
            if !p.iter().all(|v| v.is_finite()) {
                return Err(Error::NonFinite(format!(
                    "rest position of vertex {a}: {p:?}"
                )));
            }
        }
        let v6 = signed_volume6(rest);
        let longest = (0..4)
            .flat_map(|a| (a + 1..4).map(move |b| (rest[b] - rest[a]).norm()))
            .fold(0.0, f64::max);
        let regular = v6.is_finite() && v6.abs() > DEGENERATE * longest.powi(3);
        if !regular {
            return Err(Error::Degenerate(format!(
                "tetrahedron with rest volume {:.3e} relative to longest edge {longest:.3e}",
                v6 / 6.0
            )));
        }
        Ok(Self {
            rest_volume: v6 / 6.0,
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

    /// The stiffness k.
    pub fn stiffness(&self) -> f64 {
        self.stiffness
    }

    /// The signed rest volume V̄ (nonzero).
    pub fn rest_volume(&self) -> f64 {
        self.rest_volume
    }

    /// k_C = 2k/|V̄|, so that E = ½ k_C C².
    pub fn constraint_stiffness(&self) -> f64 {
        2.0 * self.stiffness / self.rest_volume.abs()
    }
}

/// 6V = (x₁ − x₀) · ((x₂ − x₀) × (x₃ − x₀)).
fn signed_volume6(x: &[Vector3<f64>; 4]) -> f64 {
    (x[1] - x[0]).dot(&(x[2] - x[0]).cross(&(x[3] - x[0])))
}

/// V and ∇V in vertex-major order.
fn volume_gradient(x: &[Vector3<f64>; 4]) -> (f64, SVector<f64, 12>) {
    let e = [x[1] - x[0], x[2] - x[0], x[3] - x[0]];
    // V exactly as `constraint` rounds it.
    let n = cross(&e[0], &e[1]);
    let v = dot(&n, &e[2]) * (1.0 / 6.0);
    let c = [e[1].cross(&e[2]) / 6.0, e[2].cross(&e[0]) / 6.0, n / 6.0];
    let mut g = SVector::<f64, 12>::zeros();
    for (i, ci) in c.iter().enumerate() {
        g.fixed_rows_mut::<3>(3 + 3 * i).copy_from(ci);
    }
    g.fixed_rows_mut::<3>(0).copy_from(&-(c[0] + c[1] + c[2]));
    (v, g)
}

/// \[v\]×, the matrix with \[v\]× w = v × w.
fn skew(v: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -v[2], v[1], v[2], 0.0, -v[0], -v[1], v[0], 0.0)
}

impl Stencil<4, 12> for VolumePreservation {
    fn energy<T: Real>(&self, x: &[Vector3<T>; 4]) -> T {
        let c = self.constraint(x);
        overflow_to_infinity(c * c * (0.5 * self.constraint_stiffness()), || {
            x.iter().all(finite_entries)
        })
    }

    /// One call for what the assembly needs, from the closed forms below
    /// (the Hessian then goes through the PSD test of
    /// [`project_symmetric`]).
    fn evaluate(&self, x: &[Vector3<f64>; 4], need: Need) -> StencilEvaluation<12> {
        Evaluation::from_exact_hessian(
            need,
            || self.energy(x),
            || self.closed_gradient(x),
            || self.closed_energy_gradient_hessian(x),
        )
    }
}

/// The closed forms behind `evaluate`.
impl VolumePreservation {
    fn closed_gradient(&self, x: &[Vector3<f64>; 4]) -> SVector<f64, 12> {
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
        x: &[Vector3<f64>; 4],
    ) -> (f64, SVector<f64, 12>, SMatrix<f64, 12, 12>) {
        let kc = self.constraint_stiffness();
        let (v, gv) = volume_gradient(x);
        let c = v - self.rest_volume;
        let mut h = gv * gv.transpose() * kc;
        // k_C C ∇²V over e = (e₁, e₂, e₃): He(i, j) = −k_C C εᵢⱼₗ [eₗ]×/6, then
        // pulled back to x with eᵢ = xᵢ − x₀: H(a, b) = He(a−1, b−1) for
        // a, b ≥ 1, H(0, b) = −Σᵢ He(i, b−1), H(0, 0) = Σᵢⱼ He(i, j).
        let w = kc * c / 6.0;
        let e = [x[1] - x[0], x[2] - x[0], x[3] - x[0]];
        let s = e.map(|el| skew(&el) * w);
        let he = |i: usize, j: usize| -> Matrix3<f64> {
            match (i, j) {
                (0, 1) => -s[2],
                (1, 0) => s[2],
                (0, 2) => s[1],
                (2, 0) => -s[1],
                (1, 2) => -s[0],
                (2, 1) => s[0],
                _ => Matrix3::zeros(),
            }
        };
        let mut col_sum = [Matrix3::zeros(); 3];
        for (j, col) in col_sum.iter_mut().enumerate() {
            for i in 0..3 {
                let b = he(i, j);
                *col += b;
                let mut view = h.fixed_view_mut::<3, 3>(3 + 3 * i, 3 + 3 * j);
                view += b;
            }
        }
        let mut total = Matrix3::zeros();
        for (j, col) in col_sum.iter().enumerate() {
            total += col;
            // H(0, j) = −Σᵢ He(i, j); H(j, 0) is its transpose.
            let mut top = h.fixed_view_mut::<3, 3>(0, 3 + 3 * j);
            top -= col;
            let mut left = h.fixed_view_mut::<3, 3>(3 + 3 * j, 0);
            left -= col.transpose();
        }
        let mut corner = h.fixed_view_mut::<3, 3>(0, 0);
        corner += total;
        let mut g = gv * (kc * c);
        let energy = overflow_to_inadmissible(
            0.5 * kc * c * c,
            &mut [g.as_mut_slice(), h.as_mut_slice()],
            || x.iter().all(finite_entries),
        );
        (energy, g, h)
    }
}

impl Constraint<4, 12> for VolumePreservation {
    /// The constraint C = V − V̄ (any scalar type).
    fn constraint<T: Real>(&self, x: &[Vector3<T>; 4]) -> T {
        let e = [x[1] - x[0], x[2] - x[0], x[3] - x[0]];
        dot(&cross(&e[0], &e[1]), &e[2]) * (1.0 / 6.0) - self.rest_volume
    }

    /// α = 1/k_C (see [`constraint_stiffness`](Self::constraint_stiffness)).
    fn compliance(&self) -> f64 {
        1.0 / self.constraint_stiffness()
    }

    /// C and ∇C = ∇V.
    fn constraint_gradient(&self, x: &[Vector3<f64>; 4]) -> (f64, SVector<f64, 12>) {
        let (v, gv) = volume_gradient(x);
        (v - self.rest_volume, gv)
    }
}
