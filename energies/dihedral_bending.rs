//! Discrete-shells bending of a hinge (two triangles sharing an edge).

use crate::prelude::*;

/// Below this fraction of its rest value a wing's doubled area ‖nᵢ‖ counts
/// as collapsed; rest wings with ‖n̄ᵢ‖ ≤ `DEGENERATE` · (longest edge)² are
/// rejected.
const COLLAPSED: f64 = 1e-12;
const DEGENERATE: f64 = 1e-12;

/// Bending energy of a hinge, the lecture's form from Discrete Shells:
///
/// E = k (θ − θ̄)² ‖ē‖/h̄ₑ = k (θ − θ̄)² · 3‖ē‖²/(Ā₀ + Ā₁),
///
/// over 4 vertices: x₀, x₁ the shared edge e = x₁ − x₀, x₂ and x₃ the wing
/// vertices of the triangles (x₀, x₁, x₂) and (x₀, x₃, x₁). h̄ₑ is a third
/// of the average rest height of the two triangles over the edge,
/// h̄ₑ = (Ā₀ + Ā₁)/(3‖ē‖), and k the stiffness (default 1).
///
/// # The signed angle
///
/// With the (unnormalized) normals n₀ = e × (x₂ − x₀), n₁ = (x₃ − x₀) × e
/// and ê = e/‖e‖,
///
/// θ = atan2((n₀ × n₁)·ê, n₀·n₁) ∈ (−π, π],
///
/// the SIGNED angle between the normals: 0 for a flat hinge, θ > 0 when the
/// wings fold away from the side the normals point to (a ridge seen from
/// that side), θ < 0 when they fold towards it. The lecture's unsigned
/// θ = atan2(‖n₀ × n₁‖, n₀·n₁) = |θ| has a derivative that is singular at an
/// exactly flat hinge (|·| has a kink at 0) and cannot tell a hinge folded up
/// from one folded down; the signed angle is smooth through flat, and the
/// rest angle θ̄ (signed too) remembers the direction of the rest fold. For a
/// flat rest (θ̄ = 0) both forms give the same energy.
///
/// θ − θ̄ is wrapped into (−π, π], so for non-degenerate wings the energy is
/// continuous and smooth except at the opposite fold θ = θ̄ ± π (its
/// maximum, a kink; either one-sided derivative is returned there).
///
/// # As a constraint (XPBD)
///
/// E = ½ k_C C² with C = θ − θ̄ (wrapped; [`constraint`](Self::constraint),
/// an angle) and k_C = 6k‖ē‖²/(Ā₀ + Ā₁) = 2k‖ē‖/h̄ₑ
/// ([`constraint_stiffness`](Self::constraint_stiffness));
/// [`stiffness`](Self::stiffness) returns k itself.
///
/// # Derivatives (hand-coded)
///
/// In the edge vectors e, a = x₂ − x₀, b = x₃ − x₀ (then pulled back to x,
/// x₀ ↦ −Σ): n₀ × n₁ = −D e with D = det[e, a, b], so
///
/// θ = atan2(s, c),  s = −‖e‖ D,  c = (e·a)(e·b) − (e·e)(a·b),
///
/// and with r² = s² + c² = ‖n₀‖²‖n₁‖²: ∇θ = (c ∇s − s ∇c)/r²,
/// ∇²θ = (c ∇²s − s ∇²c)/r² + (2sc (∇c∇cᵀ − ∇s∇sᵀ) +
/// (s² − c²)(∇s∇cᵀ + ∇c∇sᵀ))/r⁴; ∇D = (a × b, b × e, e × a),
/// ∇²D = −εᵢⱼₗ\[yₗ\]× on the blocks of y = (e, a, b), and ∇c, ∇²c follow from
/// the products of dot products. Then ∇E = k_C C ∇θ and
/// ∇²E = k_C (∇θ∇θᵀ + C ∇²θ).
///
/// # Degenerate wings
///
/// θ is undefined when a deformed wing triangle has zero area (r² = 0), and
/// near it ∇θ grows like 1/(wing height). When ‖nᵢ‖ ≤ 10⁻¹² ‖n̄ᵢ‖ for either
/// wing (this includes a collapsed shared edge), the hinge carries no bending:
/// E = 0, C = 0 and zero gradient and Hessian (`energy` returns the constant
/// 0 there, so AD agrees). A finite value is what a solver needs (the set
/// has measure zero, so +∞ would not act as a barrier and would only make a
/// line search fail on a state the membrane energies can still resolve), and
/// zero derivatives are the only direction-free choice.
///
/// ```
/// use ergon::prelude::*;
/// use ergon::energies::DihedralBending;
///
/// // A flat unit hinge (Ā₀ = Ā₁ = 1/2, ‖ē‖ = 1) ...
/// let rest = [
///     Vector3::zeros(),
///     Vector3::x(),
///     Vector3::new(0.5, 1.0, 0.0),
///     Vector3::new(0.5, -1.0, 0.0),
/// ];
/// let hinge = DihedralBending::new(&rest)?;
/// // ... folded by φ: wing x₃ rotated about the edge, down (away from n).
/// let phi = 0.3f64;
/// let mut x = rest;
/// x[3] = Vector3::new(0.5, -phi.cos(), -phi.sin());
/// assert!((hinge.angle(&x) - phi).abs() < 1e-12);
/// assert!((hinge.energy(&x) - phi * phi * 3.0).abs() < 1e-12);
/// # Ok::<(), ergon::Error>(())
/// ```
///
/// Reference: the lecture *Physics Based Animation*; Grinspun, Hirani, Desbrun, Schröder,
/// "Discrete Shells" (SCA 2003); Tamstorf & Grinspun, "Discrete bending
/// forces and their Jacobians" (Graphical Models 75(6), 2013).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DihedralBending {
    rest_angle: f64,
    /// 3‖ē‖²/(Ā₀ + Ā₁) = ‖ē‖/h̄ₑ.
    weight: f64,
    stiffness: f64,
    /// (10⁻¹² ‖n̄ᵢ‖)², compared with ‖nᵢ‖².
    collapsed_sq: [f64; 2],
}

/// e = x₁ − x₀, a = x₂ − x₀, b = x₃ − x₀ and the normals n₀ = e × a,
/// n₁ = b × e, for any scalar, all times 2^k: θ is scale invariant, and far
/// from unit scale (coordinates beyond 10^±60, where the normals' products
/// would overflow) the edges are rescaled by a power of two first
/// ([`rescale_exponent`]); k = 0 otherwise.
struct Hinge<T: Real> {
    e: Vector3<T>,
    a: Vector3<T>,
    b: Vector3<T>,
    n0: Vector3<T>,
    n1: Vector3<T>,
    k: i32,
}

impl<T: Real> Hinge<T> {
    fn new(x: &[Vector3<T>; 4]) -> Self {
        let (mut e, mut a, mut b) = (x[1] - x[0], x[2] - x[0], x[3] - x[0]);
        let k = rescale_exponent(e.iter().chain(a.iter()).chain(b.iter()));
        if k != 0 {
            for v in [&mut e, &mut a, &mut b] {
                *v = v.map(|c| times_pow2(c, k));
            }
        }
        Self {
            n0: cross(&e, &a),
            n1: cross(&b, &e),
            e,
            a,
            b,
            k,
        }
    }

    /// ‖nᵢ‖² of the unscaled hinge (real parts).
    fn normal_sq(&self, i: usize) -> f64 {
        let n = if i == 0 { &self.n0 } else { &self.n1 };
        times_pow2(dot(n, n).re(), -4 * self.k)
    }

    /// θ = atan2(−‖e‖ (n₀·b), n₀·n₁).
    fn angle(&self) -> T {
        let s = -(dot(&self.n0, &self.b) * norm(&self.e));
        s.atan2(dot(&self.n0, &self.n1))
    }
}

impl DihedralBending {
    /// The hinge at rest in configuration `rest` (θ̄ its signed rest
    /// angle), with stiffness 1.
    ///
    /// Errors: [`Error::NonFinite`] for NaN/∞ coordinates,
    /// [`Error::Degenerate`] when a wing triangle has 2Ā ≤ 10⁻¹² L² (L its
    /// longest rest edge): collinear wing or coincident edge vertices.
    pub fn new(rest: &[Vector3<f64>; 4]) -> Result<Self> {
        for (a, p) in rest.iter().enumerate() {
            if !p.iter().all(|v| v.is_finite()) {
                return Err(Error::NonFinite(format!(
                    "rest position of vertex {a}: {p:?}"
                )));
            }
        }
        let h = Hinge::new(rest);
        let twice_area = [h.n0.norm(), h.n1.norm()];
        for (w, (&ta, wing)) in twice_area.iter().zip([2, 3]).enumerate() {
            let tri = [rest[0], rest[1], rest[wing]];
            let longest = (0..3)
                .map(|i| (tri[(i + 1) % 3] - tri[i]).norm())
                .fold(0.0, f64::max);
            let regular = ta.is_finite() && ta > DEGENERATE * longest * longest;
            if !regular {
                return Err(Error::Degenerate(format!(
                    "hinge wing {w} (vertices 0, 1, {wing}) with rest area {:.3e} \
                     relative to longest edge {longest:.3e}",
                    0.5 * ta
                )));
            }
        }
        let l2 = h.e.norm_squared();
        Ok(Self {
            rest_angle: h.angle(),
            weight: 6.0 * l2 / (twice_area[0] + twice_area[1]),
            stiffness: 1.0,
            collapsed_sq: twice_area.map(|ta| (COLLAPSED * ta) * (COLLAPSED * ta)),
        })
    }

    /// The same energy scaled by the stiffness `k` (replaces the current one).
    ///
    /// Errors: [`Error::InvalidParameter`] unless `k` is finite and > 0.
    pub fn with_stiffness(mut self, k: f64) -> Result<Self> {
        self.stiffness = positive_parameter("stiffness", k)?;
        Ok(self)
    }

    /// The same hinge with rest angle θ̄ = `theta` instead of the one of the
    /// rest positions (e.g. 0 for cloth that should lie flat); the weight
    /// ‖ē‖/h̄ₑ still comes from the rest positions.
    ///
    /// Errors: [`Error::InvalidParameter`] unless `theta` ∈ [−π, π].
    pub fn with_rest_angle(mut self, theta: f64) -> Result<Self> {
        if theta.is_nan() || theta.abs() > std::f64::consts::PI {
            return Err(Error::InvalidParameter {
                name: "rest_angle",
                value: theta,
                reason: "the signed rest angle must lie in [-pi, pi]",
            });
        }
        self.rest_angle = theta;
        Ok(self)
    }

    /// The stiffness k.
    pub fn stiffness(&self) -> f64 {
        self.stiffness
    }

    /// The signed rest angle θ̄.
    pub fn rest_angle(&self) -> f64 {
        self.rest_angle
    }

    /// ‖ē‖/h̄ₑ = 3‖ē‖²/(Ā₀ + Ā₁).
    pub fn weight(&self) -> f64 {
        self.weight
    }

    /// k_C = 2k‖ē‖/h̄ₑ, so that E = ½ k_C C².
    pub fn constraint_stiffness(&self) -> f64 {
        2.0 * self.stiffness * self.weight
    }

    /// The signed dihedral angle θ at `x` (any scalar type); 0 (with zero
    /// derivative parts) when a wing is degenerate.
    pub fn angle<T: Real>(&self, x: &[Vector3<T>; 4]) -> T {
        let h = Hinge::new(x);
        if self.degenerate(&h) {
            return T::zero();
        }
        h.angle()
    }

    fn degenerate<T: Real>(&self, h: &Hinge<T>) -> bool {
        h.normal_sq(0) <= self.collapsed_sq[0] || h.normal_sq(1) <= self.collapsed_sq[1]
    }

    /// θ and its gradient (and Hessian if `HESSIAN`) in y = (e, a, b);
    /// `None` for a degenerate wing.
    #[allow(clippy::type_complexity)]
    fn angle_derivatives<const HESSIAN: bool>(
        &self,
        x: &[Vector3<f64>; 4],
    ) -> Option<(f64, SVector<f64, 9>, SMatrix<f64, 9, 9>)> {
        let hinge = Hinge::new(x);
        if self.degenerate(&hinge) {
            return None;
        }
        let Hinge { e, a, b, n0, n1, k } = hinge;
        let (ee, ea, eb, ab) = (e.norm_squared(), e.dot(&a), e.dot(&b), a.dot(&b));
        let l = ee.sqrt();
        let eh = e / l;
        let det = n0.dot(&b);
        let (s, c) = (-l * det, n0.dot(&n1));
        let r2 = s * s + c * c;
        let theta = s.atan2(c);
        // ∇D = (a × b, b × e, e × a), ∇l = (ê, 0, 0).
        let grad_d = stack(&a.cross(&b), &b.cross(&e), &n0);
        let grad_l = stack(&eh, &Vector3::zeros(), &Vector3::zeros());
        let grad_s = -(grad_d * l + grad_l * det);
        let grad_c = stack(
            &(a * eb + b * ea - e * (2.0 * ab)),
            &(e * eb - b * ee),
            &(e * ea - a * ee),
        );
        let (ts, tc) = (c / r2, -s / r2);
        // Derivatives in the (possibly rescaled) edges; each derivative
        // order picks up a factor 2^k for the unscaled ones.
        let grad = grad_s * ts + grad_c * tc;
        let unscaled = |v: f64, order: i32| times_pow2(v, order * k);
        if !HESSIAN {
            return Some((theta, grad.map(|v| unscaled(v, 1)), SMatrix::zeros()));
        }
        // Second derivatives of atan2: θ_ss = −2sc/r⁴, θ_cc = 2sc/r⁴,
        // θ_sc = (s² − c²)/r⁴; the quadratic form is p ∇sᵀ + q ∇cᵀ.
        let r4 = r2 * r2;
        let (tss, tcc, tsc) = (-2.0 * s * c / r4, 2.0 * s * c / r4, (s * s - c * c) / r4);
        let p = grad_s * tss + grad_c * tsc;
        let q = grad_s * tsc + grad_c * tcc;
        // θ_s ∇²s = −θ_s (∇l∇Dᵀ + ∇D∇lᵀ + D ∇²l + l ∇²D).
        let u = grad_l * (-ts);
        let mut h = p * grad_s.transpose()
            + q * grad_c.transpose()
            + u * grad_d.transpose()
            + grad_d * u.transpose();
        let id = Matrix3::identity();
        let inv_l = 1.0 / l;
        // Blocks of θ_s(−D ∇²l − l ∇²D) + θ_c ∇²c over y = (e, a, b).
        let h_ee = (id - eh * eh.transpose()) * (-ts * det * inv_l)
            + (a * b.transpose() + b * a.transpose() - id * (2.0 * ab)) * tc;
        let h_ea =
            skew(&b) * (ts * l) + (id * eb + b * e.transpose() - e * b.transpose() * 2.0) * tc;
        let h_eb =
            skew(&a) * (-ts * l) + (id * ea + a * e.transpose() - e * a.transpose() * 2.0) * tc;
        let h_ab = skew(&e) * (ts * l) + (e * e.transpose() - id * ee) * tc;
        add_block(&mut h, 0, 0, &h_ee);
        add_block(&mut h, 0, 1, &h_ea);
        add_block(&mut h, 1, 0, &h_ea.transpose());
        add_block(&mut h, 0, 2, &h_eb);
        add_block(&mut h, 2, 0, &h_eb.transpose());
        add_block(&mut h, 1, 2, &h_ab);
        add_block(&mut h, 2, 1, &h_ab.transpose());
        Some((
            theta,
            grad.map(|v| unscaled(v, 1)),
            h.map(|v| unscaled(v, 2)),
        ))
    }
}

/// Wraps an angle difference in (−2π, 2π] into (−π, π].
fn wrap<T: Real>(d: T) -> T {
    use std::f64::consts::PI;
    if d > PI {
        d - 2.0 * PI
    } else if d <= -PI {
        d + 2.0 * PI
    } else {
        d
    }
}

/// \[v\]×, the matrix with \[v\]× w = v × w.
fn skew(v: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -v[2], v[1], v[2], 0.0, -v[0], -v[1], v[0], 0.0)
}

fn stack(u: &Vector3<f64>, v: &Vector3<f64>, w: &Vector3<f64>) -> SVector<f64, 9> {
    SVector::from_fn(|i, _| [u, v, w][i / 3][i % 3])
}

fn add_block(h: &mut SMatrix<f64, 9, 9>, i: usize, j: usize, b: &Matrix3<f64>) {
    let mut view = h.fixed_view_mut::<3, 3>(3 * i, 3 * j);
    view += b;
}

/// ∂/∂x from ∂/∂y with y = (x₁ − x₀, x₂ − x₀, x₃ − x₀).
fn pull_back_gradient(gy: &SVector<f64, 9>) -> SVector<f64, 12> {
    SVector::from_fn(|i, _| {
        if i < 3 {
            -(gy[i] + gy[i + 3] + gy[i + 6])
        } else {
            gy[i - 3]
        }
    })
}

/// ∂²/∂x² from ∂²/∂y²: H(a, b) = Hy(a−1, b−1) for a, b ≥ 1,
/// H(0, b) = −Σᵢ Hy(i, b−1), H(0, 0) = Σᵢⱼ Hy(i, j).
fn pull_back_hessian(hy: &SMatrix<f64, 9, 9>) -> SMatrix<f64, 12, 12> {
    let mut h = SMatrix::<f64, 12, 12>::zeros();
    h.fixed_view_mut::<9, 9>(3, 3).copy_from(hy);
    let mut total = Matrix3::zeros();
    for j in 0..3 {
        let mut col = Matrix3::zeros();
        for i in 0..3 {
            col += hy.fixed_view::<3, 3>(3 * i, 3 * j);
        }
        total += col;
        h.fixed_view_mut::<3, 3>(0, 3 + 3 * j).copy_from(&-col);
        h.fixed_view_mut::<3, 3>(3 + 3 * j, 0)
            .copy_from(&-col.transpose());
    }
    h.fixed_view_mut::<3, 3>(0, 0).copy_from(&total);
    h
}

impl Stencil<4, 12> for DihedralBending {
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
impl DihedralBending {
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
        let Some((theta, g, h)) = self.angle_derivatives::<true>(x) else {
            return (0.0, SVector::zeros(), SMatrix::zeros());
        };
        let kc = self.constraint_stiffness();
        let c = wrap(theta - self.rest_angle);
        let hy = (g * g.transpose() + h * c) * kc;
        let (mut g, mut h) = (pull_back_gradient(&(g * (kc * c))), pull_back_hessian(&hy));
        let energy = overflow_to_inadmissible(
            0.5 * kc * c * c,
            &mut [g.as_mut_slice(), h.as_mut_slice()],
            || x.iter().all(finite_entries),
        );
        (energy, g, h)
    }
}

impl Constraint<4, 12> for DihedralBending {
    /// The constraint C = θ − θ̄, wrapped into (−π, π] (any scalar type);
    /// 0 (with zero derivative parts) when a wing is degenerate.
    fn constraint<T: Real>(&self, x: &[Vector3<T>; 4]) -> T {
        let h = Hinge::new(x);
        if self.degenerate(&h) {
            return T::zero();
        }
        wrap(h.angle() - self.rest_angle)
    }

    /// α = 1/k_C (see [`constraint_stiffness`](Self::constraint_stiffness)).
    fn compliance(&self) -> f64 {
        1.0 / self.constraint_stiffness()
    }

    /// C and ∇C = ∇θ (both zero when a wing is degenerate).
    fn constraint_gradient(&self, x: &[Vector3<f64>; 4]) -> (f64, SVector<f64, 12>) {
        match self.angle_derivatives::<false>(x) {
            Some((theta, g, _)) => (wrap(theta - self.rest_angle), pull_back_gradient(&g)),
            None => (0.0, SVector::zeros()),
        }
    }
}
