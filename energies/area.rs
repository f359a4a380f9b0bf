//! Triangle-area energy in the lecture's form.

use crate::prelude::*;

/// Below this fraction of the rest area a triangle counts as collapsed;
/// rest triangles with 2Ā ≤ `DEGENERATE` · (longest edge)² are rejected.
const COLLAPSED: f64 = 1e-12;
const DEGENERATE: f64 = 1e-12;

/// Triangle-area energy over 3 vertices, in the lecture's form
///
/// E = k (1 − A/Ā)² Ā,  A = ‖n‖/2,  n = (x₁ − x₀) × (x₂ − x₀),
///
/// with Ā the rest area and k the stiffness (default 1). A is unsigned, so
/// a triangle flipped through itself is not penalized by this energy.
///
/// # As a constraint (XPBD)
///
/// k (1 − A/Ā)² Ā = k (A − Ā)²/Ā, so E = ½ k_C C² with
///
/// C = A − Ā ([`constraint`](Self::constraint), an area) and
/// k_C = 2k/Ā ([`constraint_stiffness`](Self::constraint_stiffness));
/// [`stiffness`](Self::stiffness) returns k itself.
///
/// # Derivatives (hand-coded)
///
/// Write n = Σᵢ xᵢ × xᵢ₊₁ (indices mod 3), m = n/‖n‖ and dᵢ = xᵢ₋₁ − xᵢ₊₁
/// (the edge opposite xᵢ). Then ∂n/∂xᵢ = \[dᵢ\]× and
///
/// ∂A/∂xᵢ = ½ m × dᵢ,
/// ∂²A/∂xᵢ∂xⱼ = ½ (\[dᵢ\]×ᵀ (I − mmᵀ) \[dⱼ\]× / ‖n‖ + Sᵢⱼ),
///
/// with Sᵢ,ᵢ₊₁ = −\[m\]×, Sᵢ,ᵢ₋₁ = \[m\]×, Sᵢᵢ = 0 (the constant second
/// derivative of the bilinear n, contracted with m). Then ∇E = k_C C ∇A and
/// ∇²E = k_C (∇A ∇Aᵀ + C ∇²A).
///
/// # Collapsed triangle
///
/// At A = 0 (collinear or coincident deformed vertices) the normal m is
/// undefined and E has a cusp (a local maximum, E = kĀ). For
/// 2A ≤ 10⁻¹² · 2Ā the energy keeps its value and the gradient and Hessian
/// are zero (`energy` drops its derivative parts there too, so AD agrees and
/// no NaN appears). Nearly collapsed triangles have large but finite
/// derivatives (∇²A grows like ‖d‖²/‖n‖).
///
/// ```
/// use ergon::prelude::*;
/// use ergon::energies::Area;
///
/// let rest = [Vector3::zeros(), Vector3::x(), Vector3::y()];   // Ā = 1/2
/// let a = Area::new(&rest)?;
/// let x: [Vector3<f64>; 3] = [Vector3::zeros(), Vector3::new(2.0, 0.0, 0.0), Vector3::y()];
/// assert!((a.energy(&x) - 0.5).abs() < 1e-12);                 // (1 − 2)² · ½
/// assert!(a.gradient(&x).iter().step_by(3).sum::<f64>().abs() < 1e-12);
/// # Ok::<(), ergon::Error>(())
/// ```
///
/// Reference: the lecture *Physics Based Animation* ("area constraint").
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Area {
    rest_area: f64,
    stiffness: f64,
}

impl Area {
    /// The energy at rest in configuration `rest`, with stiffness 1.
    ///
    /// Errors: [`Error::NonFinite`] for NaN/∞ coordinates,
    /// [`Error::Degenerate`] when 2Ā ≤ 10⁻¹² L² (L the longest rest edge):
    /// collinear or coincident rest vertices.
    pub fn new(rest: &[Vector3<f64>; 3]) -> Result<Self> {
        for (a, p) in rest.iter().enumerate() {
            if !p.iter().all(|v| v.is_finite()) {
                return Err(Error::NonFinite(format!(
                    "rest position of vertex {a}: {p:?}"
                )));
            }
        }
        let twice_area = (rest[1] - rest[0]).cross(&(rest[2] - rest[0])).norm();
        let longest = (0..3)
            .map(|i| (rest[(i + 1) % 3] - rest[i]).norm())
            .fold(0.0, f64::max);
        let regular = twice_area.is_finite() && twice_area > DEGENERATE * longest * longest;
        if !regular {
            return Err(Error::Degenerate(format!(
                "triangle with rest area {:.3e} relative to longest edge {longest:.3e}",
                0.5 * twice_area
            )));
        }
        Ok(Self {
            rest_area: 0.5 * twice_area,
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

    /// The rest area Ā > 0.
    pub fn rest_area(&self) -> f64 {
        self.rest_area
    }

    /// k_C = 2k/Ā, so that E = ½ k_C C².
    pub fn constraint_stiffness(&self) -> f64 {
        2.0 * self.stiffness / self.rest_area
    }

    fn collapsed(&self, twice_area: f64) -> bool {
        twice_area <= COLLAPSED * 2.0 * self.rest_area
    }
}

/// dᵢ = xᵢ₋₁ − xᵢ₊₁.
fn opposite_edge(x: &[Vector3<f64>; 3], i: usize) -> Vector3<f64> {
    x[(i + 2) % 3] - x[(i + 1) % 3]
}

/// \[v\]×, the matrix with \[v\]× w = v × w.
fn skew(v: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -v[2], v[1], v[2], 0.0, -v[0], -v[1], v[0], 0.0)
}

impl Stencil<3, 9> for Area {
    fn energy<T: Real>(&self, x: &[Vector3<T>; 3]) -> T {
        let twice_area = norm(&cross(&(x[1] - x[0]), &(x[2] - x[0])));
        let half_kc = 0.5 * self.constraint_stiffness();
        if self.collapsed(twice_area.re()) {
            let c = 0.5 * twice_area.re() - self.rest_area;
            return T::from(half_kc * c * c);
        }
        let c = twice_area * 0.5 - self.rest_area;
        overflow_to_infinity(c * c * half_kc, || x.iter().all(finite_entries))
    }

    /// One call for what the assembly needs, from the closed forms below
    /// (the Hessian then goes through the PSD test of
    /// [`project_symmetric`]).
    fn evaluate(&self, x: &[Vector3<f64>; 3], need: Need) -> StencilEvaluation<9> {
        Evaluation::from_exact_hessian(
            need,
            || self.energy(x),
            || self.closed_gradient(x),
            || self.closed_energy_gradient_hessian(x),
        )
    }
}

/// The closed forms behind `evaluate`.
impl Area {
    fn closed_gradient(&self, x: &[Vector3<f64>; 3]) -> SVector<f64, 9> {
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
        x: &[Vector3<f64>; 3],
    ) -> (f64, SVector<f64, 9>, SMatrix<f64, 9, 9>) {
        let kc = self.constraint_stiffness();
        let n = (x[1] - x[0]).cross(&(x[2] - x[0]));
        let twice_area = norm(&n);
        let c = 0.5 * twice_area - self.rest_area;
        let energy = 0.5 * kc * c * c;
        if self.collapsed(twice_area) {
            return (energy, SVector::zeros(), SMatrix::zeros());
        }
        let m = n / twice_area;
        let d = [0, 1, 2].map(|i| skew(&opposite_edge(x, i)));
        let mut ga = SVector::<f64, 9>::zeros();
        for (i, di) in d.iter().enumerate() {
            // ∂A/∂xᵢ = ½ [dᵢ]×ᵀ m = ½ m × dᵢ.
            ga.fixed_rows_mut::<3>(3 * i)
                .copy_from(&(di.transpose() * m * 0.5));
        }
        // G = (I − mmᵀ)/‖n‖, and [dᵢ]×ᵀ G once per i.
        let inv = 1.0 / twice_area;
        let g = Matrix3::from_fn(|i, j| (if i == j { inv } else { 0.0 }) - inv * m[i] * m[j]);
        let dg = [0, 1, 2].map(|i| d[i].transpose() * g);
        let sm = skew(&m);
        let mut h = ga * ga.transpose() * kc;
        let w = 0.5 * kc * c;
        for (j, dj) in d.iter().enumerate() {
            for (i, dgi) in dg.iter().enumerate() {
                let mut block = dgi * dj;
                if j == (i + 1) % 3 {
                    block -= sm;
                } else if i == (j + 1) % 3 {
                    block += sm;
                }
                let mut view = h.fixed_view_mut::<3, 3>(3 * i, 3 * j);
                view += block * w;
            }
        }
        let mut g = ga * (kc * c);
        let energy =
            overflow_to_inadmissible(energy, &mut [g.as_mut_slice(), h.as_mut_slice()], || {
                x.iter().all(finite_entries)
            });
        (energy, g, h)
    }
}

impl Constraint<3, 9> for Area {
    /// The constraint C = A − Ā (any scalar type).
    fn constraint<T: Real>(&self, x: &[Vector3<T>; 3]) -> T {
        norm(&cross(&(x[1] - x[0]), &(x[2] - x[0]))) * 0.5 - self.rest_area
    }

    /// α = 1/k_C (see [`constraint_stiffness`](Self::constraint_stiffness)).
    fn compliance(&self) -> f64 {
        1.0 / self.constraint_stiffness()
    }

    /// C and ∇C = ∇A (zero for a collapsed triangle, see the type's doc).
    fn constraint_gradient(&self, x: &[Vector3<f64>; 3]) -> (f64, SVector<f64, 9>) {
        let n = (x[1] - x[0]).cross(&(x[2] - x[0]));
        let twice_area = norm(&n);
        let mut g = SVector::<f64, 9>::zeros();
        if !self.collapsed(twice_area) {
            let m = n / twice_area;
            for i in 0..3 {
                let gi = m.cross(&opposite_edge(x, i)) * 0.5;
                g.fixed_rows_mut::<3>(3 * i).copy_from(&gi);
            }
        }
        (0.5 * twice_area - self.rest_area, g)
    }
}
