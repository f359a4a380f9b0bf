//! Small dense linear algebra that works for every [`Real`], in 2D and 3D.
//!
//! nalgebra's `determinant`, `try_inverse` and decompositions need
//! `ComplexField`, which nested dual numbers do not implement; these helpers
//! need only field operations, so AD flows through them.

use crate::ad::compound::{Kind, closed_form, on_tape};
use crate::scalar::Real;
use nalgebra::{Matrix3, SMatrix, SVector, Vector3};

/// Fails to compile unless `D` is 2 or 3.
pub(crate) struct AssertDim<const D: usize>;
impl<const D: usize> AssertDim<D> {
    pub(crate) const OK: () = assert!(D == 2 || D == 3, "ergon supports D = 2 or 3");
}

/// Fails to compile unless `DD == D * D`.
pub(crate) struct AssertSquare<const D: usize, const DD: usize>;
impl<const D: usize, const DD: usize> AssertSquare<D, DD> {
    pub(crate) const OK: () = assert!(DD == D * D, "DD must equal D * D");
}

/// The first-order chain rule of a function y(x) of the entries `x` whose
/// value `y` and gradient `g` are known in closed form: y + Σᵢ gᵢ (xᵢ − x̄ᵢ),
/// x̄ the real parts. For a first-order dual (`T::NDERIV == 1`: the forward
/// gradient dual of a `Need::Gradient` request, num-dual's `Dual64` /
/// `DualVec`) this is exact, and costs one scaling and one sum per entry
/// instead of the function's own dual products; second-order scalars must not
/// use it (it drops the curvature).
#[inline(always)]
fn first_order<'a, T: Real + 'a>(
    y: f64,
    x: impl Iterator<Item = &'a T>,
    g: impl Iterator<Item = f64>,
) -> T {
    x.zip(g)
        .fold(T::from(y), |s, (xi, gi)| s + (*xi - xi.re()) * gi)
}

/// Determinant of a 2×2 or 3×3 matrix, det F = J.
///
/// For a first-order dual scalar, the value and cof F from the real parts
/// and the chain rule ∂J = cof F : ∂F; on the second-order tape, one
/// operation with that gradient and its closed-form second derivatives
/// (∂²J/∂F_ia∂F_kb = ε_ikm ε_abc F_mc in 3D).
#[inline]
pub fn det<T: Real, const D: usize>(f: &SMatrix<T, D, D>) -> T {
    let () = AssertDim::<D>::OK;
    let tape = on_tape::<T>();
    if T::NDERIV == 1 || tape {
        let re = f.map(|v| v.re());
        let cof = cofactor(&re);
        // (Beyond f64, the plain products below give the usual ±∞ / NaN.)
        if all_finite(re.as_slice()) && all_finite(cof.as_slice()) {
            let j = det(&re);
            if !tape {
                return first_order(j, f.iter(), cof.iter().copied());
            }
            let kind = if D == 2 { Kind::Det2 } else { Kind::Det3 };
            if j.is_finite() {
                if let Some(j) = closed_form(kind, f, j, &cof) {
                    return j;
                }
            }
        }
    }
    if D == 2 {
        f[(0, 0)] * f[(1, 1)] - f[(0, 1)] * f[(1, 0)]
    } else {
        f[(0, 0)] * (f[(1, 1)] * f[(2, 2)] - f[(1, 2)] * f[(2, 1)])
            - f[(0, 1)] * (f[(1, 0)] * f[(2, 2)] - f[(1, 2)] * f[(2, 0)])
            + f[(0, 2)] * (f[(1, 0)] * f[(2, 1)] - f[(1, 1)] * f[(2, 0)])
    }
}

/// Cofactor matrix cof F = ∂(det F)/∂F = det(F) F⁻ᵀ (defined for singular F too).
#[inline]
pub fn cofactor<T: Real, const D: usize>(f: &SMatrix<T, D, D>) -> SMatrix<T, D, D> {
    let () = AssertDim::<D>::OK;
    if D == 2 {
        SMatrix::from_fn(|i, j| match (i, j) {
            (0, 0) => f[(1, 1)],
            (0, 1) => -f[(1, 0)],
            (1, 0) => -f[(0, 1)],
            _ => f[(0, 0)],
        })
    } else {
        SMatrix::from_fn(|i, j| {
            let (i1, i2) = ((i + 1) % 3, (i + 2) % 3);
            let (j1, j2) = ((j + 1) % 3, (j + 2) % 3);
            f[(i1, j1)] * f[(i2, j2)] - f[(i1, j2)] * f[(i2, j1)]
        })
    }
}

/// Inverse F⁻¹ = cof(F)ᵀ / det F, or `None` when F is singular (or not
/// finite).
///
/// Scale-safe: when det F overflows or underflows (entries near 10^±100 and
/// beyond), F⁻¹ = (R F)⁻¹ R is computed from the row-equilibrated R F
/// (R = diag of powers of two), so that F = 10⁻¹⁵⁰ I has the inverse
/// 10¹⁵⁰ I instead of `None`. `None` when even that overflows.
#[inline]
pub fn inverse<T: Real, const D: usize>(f: &SMatrix<T, D, D>) -> Option<SMatrix<T, D, D>> {
    let j = det(f);
    if normal_value(j.re()) {
        return Some(cofactor(f).transpose() * j.recip());
    }
    if j.re() == 0.0 && f.iter().all(|v| v.re() == 0.0) || !finite_entries(f) {
        return None;
    }
    let (g, k) = row_equilibrated(f);
    let jg = det(&g);
    if jg.re() == 0.0 || !jg.re().is_finite() {
        return None;
    }
    // F⁻¹ = G⁻¹ R: column c of G⁻¹ times 2^k_c.
    let mut inv = cofactor(&g).transpose() * jg.recip();
    for (c, &kc) in k.iter().enumerate() {
        for r in 0..D {
            inv[(r, c)] = times_pow2(inv[(r, c)], kc);
        }
    }
    finite_entries(&inv).then_some(inv)
}

/// ln det F for det F > 0, `None` for det F ≤ 0 (inverted or flat).
///
/// Scale-safe, as a log of products: where det F itself overflows or
/// underflows, ln det F = ln det(R F) − Σ kᵢ ln 2 with the row-equilibrated
/// R F (R = diag(2^kᵢ)), so that F = 10¹⁵⁰ I gives 3 ln 10¹⁵⁰ rather than
/// ln ∞, and F = 10⁻¹⁵⁰ I is not mistaken for a flat state. Where det F
/// is an ordinary number the result is exactly `det(f).ln()`. NaN entries
/// give `Some(NaN)` (NaN in, NaN out).
#[inline]
pub fn ln_det<T: Real, const D: usize>(f: &SMatrix<T, D, D>) -> Option<T> {
    let j = det(f);
    let r = j.re();
    if normal_value(r) {
        return (r > 0.0).then(|| j.ln());
    }
    if r.is_nan() && !finite_entries(f) {
        return Some(j);
    }
    if !finite_entries(f) || f.iter().all(|v| v.re() == 0.0) {
        return None;
    }
    let (g, k) = row_equilibrated(f);
    let jg = det(&g);
    (jg.re() > 0.0)
        .then(|| jg.ln() - k.iter().map(|&ki| ki as f64).sum::<f64>() * std::f64::consts::LN_2)
}

/// A finite, nonzero, non-subnormal number: where det and squared norms
/// keep full precision and the plain formulas are used.
#[inline]
fn normal_value(x: f64) -> bool {
    x.is_finite() && x.abs() >= f64::MIN_POSITIVE
}

/// `true` when every value is finite. Branch-free over the slice (an OR of
/// exponent tests), so that checking a 9 × 9 tangent costs a few vector
/// instructions instead of 81 compare-and-branch steps.
#[inline]
pub fn all_finite(values: &[f64]) -> bool {
    const EXPONENT: u64 = 0x7ff0_0000_0000_0000;
    values.iter().fold(0u64, |any, v| {
        any | u64::from(v.to_bits() & EXPONENT == EXPONENT)
    }) == 0
}

/// `true` when every entry's real part is finite.
#[inline]
pub fn finite_entries<T: Real, const R: usize, const C: usize>(a: &SMatrix<T, R, C>) -> bool {
    a.iter().all(|v| v.re().is_finite())
}

/// x · 2^k, exact (barring over- or underflow of the result; two factors,
/// so that |k| up to 2046 stays in range).
#[inline]
pub fn times_pow2<T: Real>(x: T, k: i32) -> T {
    x * 2f64.powi(k / 2) * 2f64.powi(k - k / 2)
}

/// The exponent k that brings the largest |real part| m of `values` into
/// [1, 2) (2^k m ∈ [1, 2)) when m lies outside [10⁻⁶⁰, 10⁶⁰], and 0
/// otherwise (also for m = 0 or non-finite m). Scale-invariant quantities
/// (angles, polar rotations) computed from the values times 2^k then stay
/// clear of over- and underflow, and ordinary inputs are left untouched.
#[inline]
pub fn rescale_exponent<'a, T: Real + 'a>(values: impl IntoIterator<Item = &'a T>) -> i32 {
    let m = values.into_iter().fold(0.0f64, |m, v| m.max(v.re().abs()));
    if m.is_finite() && m > 0.0 && !(1e-60..=1e60).contains(&m) {
        unit_exponent(m)
    } else {
        0
    }
}

/// The exponent k with 2^k m ∈ [1, 2), for finite m > 0.
#[inline]
fn unit_exponent(m: f64) -> i32 {
    -(m.log2().floor() as i32)
}

/// G = R F with R = diag(2^kᵢ) scaling each row's largest entry into
/// [1, 2) (zero rows are left alone), and the kᵢ.
fn row_equilibrated<T: Real, const D: usize>(f: &SMatrix<T, D, D>) -> (SMatrix<T, D, D>, [i32; D]) {
    let mut g = *f;
    let mut k = [0; D];
    for (i, ki) in k.iter_mut().enumerate() {
        let m = (0..D).fold(0.0f64, |m, j| m.max(f[(i, j)].re().abs()));
        if m > 0.0 {
            *ki = unit_exponent(m);
            for j in 0..D {
                g[(i, j)] = times_pow2(f[(i, j)], *ki);
            }
        }
    }
    (g, k)
}

/// Frobenius inner product A : B = Σᵢⱼ AᵢⱼBᵢⱼ.
#[inline]
pub fn ddot<T: Real, const D: usize>(a: &SMatrix<T, D, D>, b: &SMatrix<T, D, D>) -> T {
    a.iter()
        .zip(b.iter())
        .fold(T::zero(), |s, (x, y)| s + *x * *y)
}

/// Squared Frobenius norm ‖A‖²_F = A : A (for a first-order dual scalar:
/// the chain rule ∂‖A‖² = 2A : ∂A; on the second-order tape, one operation
/// with that gradient and the Hessian 2I).
#[inline]
pub fn norm_squared<T: Real, const D: usize>(a: &SMatrix<T, D, D>) -> T {
    let tape = on_tape::<T>();
    if T::NDERIV == 1 || tape {
        let re = a.map(|v| v.re());
        let y = ddot(&re, &re);
        // A finite ‖A‖² has finite entries and a finite gradient 2A.
        if y.is_finite() {
            let g = re * 2.0;
            if !tape {
                return first_order(y, a.iter(), g.iter().copied());
            }
            if let Some(y) = closed_form(Kind::SumOfSquares((D * D) as u8), a, y, &g) {
                return y;
            }
        }
    }
    ddot(a, a)
}

/// First invariant of the right Cauchy–Green tensor, I₁ = tr(FᵀF) = ‖F‖²_F.
#[inline]
pub fn first_invariant<T: Real, const D: usize>(f: &SMatrix<T, D, D>) -> T {
    norm_squared(f)
}

/// The fiber invariant I₄ = a·Ca = ‖F a‖² (C = FᵀF) of the unit fiber
/// direction `a` in the rest configuration (in 2D, its (x, y) part): the
/// squared stretch of the fibers. For a first-order dual scalar, the chain
/// rule ∂I₄ = 2 (F a) aᵀ : ∂F; on the second-order tape, one operation with
/// its closed-form derivatives (∂²I₄/∂F_ij∂F_kl = 2 δ_ik a_j a_l).
#[inline]
pub fn fourth_invariant<T: Real, const D: usize>(f: &SMatrix<T, D, D>, a: &Vector3<f64>) -> T {
    let () = AssertDim::<D>::OK;
    let tape = on_tape::<T>();
    if T::NDERIV == 1 || tape {
        let re = f.map(|v| v.re());
        let fa: [f64; D] = std::array::from_fn(|i| (0..D).fold(0.0, |s, k| s + re[(i, k)] * a[k]));
        let y = fa.iter().fold(0.0, |s, x| s + x * x);
        if y.is_finite() {
            let g = SMatrix::<f64, D, D>::from_fn(|i, j| 2.0 * fa[i] * a[j]);
            if !tape {
                return first_order(y, f.iter(), g.iter().copied());
            }
            let kind = Kind::FiberStretch {
                dim: D as u8,
                a: [a.x, a.y, a.z],
            };
            if let Some(y) = closed_form(kind, f, y, &g) {
                return y;
            }
        }
    }
    let fa: [T; D] = std::array::from_fn(|i| (0..D).fold(T::zero(), |s, k| s + f[(i, k)] * a[k]));
    fa.iter().fold(T::zero(), |s, &x| s + x * x)
}

/// Third invariant of the right Cauchy–Green tensor, I₃ = det(FᵀF) = J².
#[inline]
pub fn third_invariant<T: Real, const D: usize>(f: &SMatrix<T, D, D>) -> T {
    let j = det(f);
    j * j
}

/// Green–Lagrange strain E = ½(FᵀF − I).
#[inline]
pub fn green_strain<T: Real, const D: usize>(f: &SMatrix<T, D, D>) -> SMatrix<T, D, D> {
    // C = FᵀF entry by entry: nalgebra's generic matrix product is not
    // inlined for dual scalars and dominated the AD cost of StVK (see
    // BENCHMARKS.md).
    SMatrix::from_fn(|i, j| {
        let cij = f[(0, i)] * f[(0, j)] + (1..D).fold(T::zero(), |s, k| s + f[(k, i)] * f[(k, j)]);
        if i == j { (cij - 1.0) * 0.5 } else { cij * 0.5 }
    })
}

/// Small (Cauchy) strain ε = ½(F + Fᵀ) − I.
#[inline]
pub fn cauchy_strain<T: Real, const D: usize>(f: &SMatrix<T, D, D>) -> SMatrix<T, D, D> {
    SMatrix::from_fn(|i, j| {
        let s = (f[(i, j)] + f[(j, i)]) * 0.5;
        if i == j { s - 1.0 } else { s }
    })
}

/// Product `A B` of a matrix of any [`Real`] with a matrix of `f64`
/// (nalgebra cannot multiply `Matrix<Dual>` by `Matrix<f64>` directly).
#[inline]
pub fn mul_f64<T: Real, const R: usize, const C: usize, const K: usize>(
    a: &SMatrix<T, R, K>,
    b: &SMatrix<f64, K, C>,
) -> SMatrix<T, R, C> {
    SMatrix::from_fn(|i, j| (0..K).fold(T::zero(), |s, k| s + a[(i, k)] * b[(k, j)]))
}

/// Cross product u × v.
#[inline]
pub fn cross<T: Real>(u: &Vector3<T>, v: &Vector3<T>) -> Vector3<T> {
    Vector3::new(
        u[1] * v[2] - u[2] * v[1],
        u[2] * v[0] - u[0] * v[2],
        u[0] * v[1] - u[1] * v[0],
    )
}

/// Dot product u · v.
#[inline]
pub fn dot<T: Real, const D: usize>(u: &SVector<T, D>, v: &SVector<T, D>) -> T {
    u.iter()
        .zip(v.iter())
        .fold(T::zero(), |s, (x, y)| s + *x * *y)
}

/// Euclidean norm ‖u‖, hypot-style: where ‖u‖² would overflow or
/// underflow (entries beyond about 10^±154), u is scaled by a power of two
/// first, so ‖(10²⁰⁰, 0, 0)‖ = 10²⁰⁰, not ∞. Elsewhere it is exactly
/// `dot(u, u).sqrt()`.
#[inline]
pub fn norm<T: Real, const D: usize>(u: &SVector<T, D>) -> T {
    let s = dot(u, u);
    if normal_value(s.re()) || u.iter().all(|v| v.re() == 0.0) {
        return s.sqrt();
    }
    let m = u.iter().fold(0.0f64, |m, v| m.max(v.re().abs()));
    if !m.is_finite() {
        return s.sqrt();
    }
    let k = unit_exponent(m);
    let v = u.map(|x| times_pow2(x, k));
    times_pow2(dot(&v, &v).sqrt(), -k)
}

/// ψ itself when its value is finite. Otherwise, when every input is finite
/// (`inputs_finite`), the state lies beyond f64 (an overflow, or ∞ − ∞ made
/// NaN) and the result is the constant +∞ (zero derivative parts), the
/// inadmissible value a line search rejects; with a non-finite input ψ is
/// returned unchanged (NaN in, NaN out).
///
/// Every built-in energy passes its value through this (or its closed-form
/// twin [`overflow_to_inadmissible`]): for finite input, ψ is finite or +∞,
/// never NaN.
#[inline]
pub fn overflow_to_infinity<T: Real>(psi: T, inputs_finite: impl FnOnce() -> bool) -> T {
    if psi.re().is_finite() || !inputs_finite() {
        psi
    } else {
        T::from(f64::INFINITY)
    }
}

/// The closed-form twin of [`overflow_to_infinity`]: returns `psi` and
/// leaves `derivatives` alone when ψ and every derivative entry are finite;
/// otherwise, for finite inputs, returns +∞ and zeroes the derivatives (the
/// documented convention where ψ = +∞; a stress or tangent beyond f64 makes
/// the state inadmissible too). With a non-finite input nothing is changed.
#[inline]
pub fn overflow_to_inadmissible(
    psi: f64,
    derivatives: &mut [&mut [f64]],
    inputs_finite: impl FnOnce() -> bool,
) -> f64 {
    let finite = psi.is_finite() && derivatives.iter().all(|d| all_finite(d));
    if finite || !inputs_finite() {
        return psi;
    }
    for d in derivatives.iter_mut() {
        d.fill(0.0);
    }
    f64::INFINITY
}

/// Rotation factor of the polar decomposition F = R S (R orthogonal, S
/// symmetric positive definite), by the scaled Newton iteration
/// Xₖ₊₁ = ½(γXₖ + γ⁻¹X⁻ᵀₖ), γ = (‖X⁻¹‖_F/‖X‖_F)^½ (Higham 1986).
///
/// Every operation is a field operation, so the iteration differentiates
/// correctly with dual numbers: the scaling γ is computed from the real part
/// and switched off for the final iterations, so the derivative parts
/// converge to the derivative of the exact R. For det F < 0, R is the
/// orthogonal polar factor (det R = −1). Returns `None` for singular or
/// non-finite F.
pub fn polar_rotation<T: Real, const D: usize>(f: &SMatrix<T, D, D>) -> Option<SMatrix<T, D, D>> {
    // R(cF) = R(F) for c > 0: far from 1 in scale (where ‖X⁻¹‖²/‖X‖² would
    // under- or overflow), start from F scaled by a power of two.
    let k = rescale_exponent(f.iter());
    let mut x = if k != 0 {
        f.map(|v| times_pow2(v, k))
    } else {
        *f
    };
    let mut scaling = true;
    let mut settled = 0;
    for _ in 0..60 {
        let inv_t = inverse(&x)?.transpose();
        let gamma = if scaling {
            let num = inv_t.iter().fold(0.0, |s, v| s + v.re() * v.re());
            let den = x.iter().fold(0.0, |s, v| s + v.re() * v.re());
            (num / den).sqrt().sqrt()
        } else {
            1.0
        };
        let (a, b) = (0.5 * gamma, 0.5 / gamma);
        let next = x.zip_map(&inv_t, |xi, yi| xi * a + yi * b);
        let change = next
            .iter()
            .zip(x.iter())
            .fold(0.0f64, |m, (a, b)| m.max((a.re() - b.re()).abs()));
        x = next;
        if change < 1e-2 {
            scaling = false;
        }
        // Once the real part has settled (a step below 1e-13: the iterate
        // is then exact to rounding, the convergence being quadratic), plain
        // f64 is done; dual numbers take two more steps so that their
        // derivative parts (converging at the same rate) settle too.
        if change < 1e-13 {
            settled += 1;
            if settled >= if T::NDERIV == 0 { 1 } else { 2 } {
                return Some(x);
            }
        }
    }
    x.iter().all(|v| v.re().is_finite()).then_some(x)
}

/// Polar decomposition F = R S: returns (R, S) with S = RᵀF symmetric
/// (see [`polar_rotation`]).
pub fn polar<T: Real, const D: usize>(
    f: &SMatrix<T, D, D>,
) -> Option<(SMatrix<T, D, D>, SMatrix<T, D, D>)> {
    let r = polar_rotation(f)?;
    let s = r.transpose() * f;
    Some((r, s))
}

// ---------------------------------------------------------------------------
// f64 helpers for hand-coded tangents (column-major vec: index i + D j).
// ---------------------------------------------------------------------------

/// Index of entry (i, j) of a D×D matrix in its column-major `vec`: i + D j.
#[inline]
pub const fn vec_index<const D: usize>(i: usize, j: usize) -> usize {
    i + D * j
}

/// vec(A) vec(B)ᵀ, the `DD × DD` outer product of two D×D matrices.
#[inline]
pub fn vec_outer<const D: usize, const DD: usize>(
    a: &SMatrix<f64, D, D>,
    b: &SMatrix<f64, D, D>,
) -> SMatrix<f64, DD, DD> {
    let () = AssertSquare::<D, DD>::OK;
    SMatrix::from_fn(|r, c| a.as_slice()[r] * b.as_slice()[c])
}

/// The Hessian of the determinant, ∂²(det F)/∂F_ij∂F_kl, as `DD × DD`.
/// In 2D it is the constant εᵢₖεⱼₗ; in 3D it is Σ εᵢₖₘ εⱼₗₙ F_mn.
pub fn det_hessian<const D: usize, const DD: usize>(
    f: &SMatrix<f64, D, D>,
) -> SMatrix<f64, DD, DD> {
    let () = AssertDim::<D>::OK;
    let () = AssertSquare::<D, DD>::OK;
    let mut h = SMatrix::<f64, DD, DD>::zeros();
    for j in 0..D {
        for i in 0..D {
            for l in 0..D {
                for k in 0..D {
                    if i == k || j == l {
                        continue;
                    }
                    let v = if D == 2 {
                        levi_civita2(i, k) * levi_civita2(j, l)
                    } else {
                        let (m, n) = (3 - i - k, 3 - j - l);
                        levi_civita3(i, k, m) * levi_civita3(j, l, n) * f[(m, n)]
                    };
                    h[(i + D * j, k + D * l)] = v;
                }
            }
        }
    }
    h
}

fn levi_civita2(i: usize, j: usize) -> f64 {
    match (i, j) {
        (0, 1) => 1.0,
        (1, 0) => -1.0,
        _ => 0.0,
    }
}

fn levi_civita3(i: usize, j: usize, k: usize) -> f64 {
    match (i, j, k) {
        (0, 1, 2) | (1, 2, 0) | (2, 0, 1) => 1.0,
        (0, 2, 1) | (2, 1, 0) | (1, 0, 2) => -1.0,
        _ => 0.0,
    }
}

/// Directional derivative δR of the polar rotation R of F = RS along δF.
///
/// With A = RᵀδF and δR = RΩ (Ω skew): ΩS + SΩ = A − Aᵀ. In 3D, Ω = `[ω]×`
/// with (tr(S) I − S) ω = vee(A − Aᵀ); in 2D, Ω = θ `[[0, −1], [1, 0]]` with
/// θ = (A₁₀ − A₀₁)/tr S. Requires σᵢ + σⱼ ≠ 0, true for det F ≠ 0 with the
/// polar S (positive definite).
pub fn polar_rotation_derivative<const D: usize>(
    r: &SMatrix<f64, D, D>,
    s: &SMatrix<f64, D, D>,
    df: &SMatrix<f64, D, D>,
) -> SMatrix<f64, D, D> {
    let () = AssertDim::<D>::OK;
    let a = r.transpose() * df;
    let m = a - a.transpose();
    let omega = if D == 2 {
        let theta = m[(1, 0)] / s.trace();
        SMatrix::<f64, D, D>::from_fn(|i, j| match (i, j) {
            (1, 0) => theta,
            (0, 1) => -theta,
            _ => 0.0,
        })
    } else {
        let vee = Vector3::new(m[(2, 1)], m[(0, 2)], m[(1, 0)]);
        let tr = s.trace();
        let g = nalgebra::Matrix3::from_fn(|i, j| if i == j { tr } else { 0.0 } - s[(i, j)]);
        let w = inverse(&g)
            .map(|gi| gi * vee)
            .unwrap_or_else(Vector3::zeros);
        SMatrix::<f64, D, D>::from_fn(|i, j| match (i, j) {
            (0, 1) => -w[2],
            (0, 2) => w[1],
            (1, 0) => w[2],
            (1, 2) => -w[0],
            (2, 0) => -w[1],
            (2, 1) => w[0],
            _ => 0.0,
        })
    };
    r * omega
}

/// Tangent ∂P/∂F assembled column by column from a directional derivative
/// `dp(δF)` of P: column k + D l is vec(dp(e_k e_lᵀ)).
pub fn tangent_from_directional<const D: usize, const DD: usize>(
    mut dp: impl FnMut(&SMatrix<f64, D, D>) -> SMatrix<f64, D, D>,
) -> SMatrix<f64, DD, DD> {
    let () = AssertSquare::<D, DD>::OK;
    let mut t = SMatrix::<f64, DD, DD>::zeros();
    for l in 0..D {
        for k in 0..D {
            let mut e = SMatrix::<f64, D, D>::zeros();
            e[(k, l)] = 1.0;
            let col = dp(&e);
            t.column_mut(k + D * l).copy_from_slice(col.as_slice());
        }
    }
    t
}

/// `true` when every eigenvalue of the symmetric 3 × 3 matrix `m` lies
/// strictly between `lo` and `hi` (either may be infinite), by Sylvester's
/// criterion on hi I − m and m − lo I (three leading minors each, all
/// positive): no eigen-decomposition. `false` for NaN input. Inlined, so
/// that it is compiled for the caller's target features.
#[inline(always)]
pub fn eigenvalues_within3(m: &Matrix3<f64>, lo: f64, hi: f64) -> bool {
    let definite = |s: Matrix3<f64>| {
        let minor2 = s[(0, 0)] * s[(1, 1)] - s[(0, 1)] * s[(1, 0)];
        s[(0, 0)] > 0.0 && minor2 > 0.0 && s.determinant() > 0.0
    };
    let below = hi == f64::INFINITY || definite(Matrix3::from_diagonal_element(hi) - m);
    let above = lo == f64::NEG_INFINITY || definite(m - Matrix3::from_diagonal_element(lo));
    below && above
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Matrix3;
    use num_dual::{Dual2_64, Dual64};

    /// F + ε E as a first-order (`Dual64`) and a second-order (`Dual2_64`)
    /// matrix.
    fn directional(f: &Matrix3<f64>, e: &Matrix3<f64>) -> (Matrix3<Dual64>, Matrix3<Dual2_64>) {
        (
            Matrix3::from_fn(|i, j| Dual64::new(f[(i, j)], e[(i, j)])),
            Matrix3::from_fn(|i, j| Dual2_64::new(f[(i, j)], e[(i, j)], 0.0)),
        )
    }

    #[test]
    fn first_order_chain_rules_match_the_plain_formulas() {
        let f = Matrix3::new(1.2, 0.3, -0.1, 0.05, 0.9, 0.2, -0.3, 0.1, 1.1);
        let e = Matrix3::new(0.4, -1.0, 0.3, 0.2, 0.7, -0.5, 0.1, 0.6, -0.2);
        let (d1, d2) = directional(&f, &e);
        // det: the chain rule (Dual64) against the plain products (Dual2:
        // second order, so it takes the generic path), and cof F : E.
        let (a, b) = (det(&d1), det(&d2));
        assert!((a.re - det(&f)).abs() < 1e-15 && (a.re - b.re).abs() < 1e-15);
        assert!((a.eps - b.v1).abs() < 1e-14);
        assert!((a.eps - ddot(&cofactor(&f), &e)).abs() < 1e-14);
        let (a, b) = (norm_squared(&d1), norm_squared(&d2));
        assert!((a.re - b.re).abs() < 1e-15 && (a.eps - b.v1).abs() < 1e-14);
        assert!((a.eps - 2.0 * ddot(&f, &e)).abs() < 1e-14);
        // Beyond f64 the plain formulas answer: ±∞ / NaN as usual, never a
        // NaN made up by the chain rule (0 · ∞).
        let huge = f * 1e160;
        let (d1, _) = directional(&huge, &e);
        assert_eq!(norm_squared(&d1).re, f64::INFINITY);
        let (x, y) = (det(&d1).re, det(&huge));
        assert!(
            x.to_bits() == y.to_bits() || (x.is_nan() && y.is_nan()),
            "{x} vs {y}"
        );
    }
}
