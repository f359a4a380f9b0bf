//! Positive semi-definite projection of element Hessians.
//!
//! Newton's method needs a descent direction, i.e. a positive definite
//! system matrix; the Hessian of a nonconvex energy (compressed elements,
//! bending, barriers far from contact) is indefinite. Projecting every
//! element block H = Q Λ Qᵀ onto Q f(Λ) Qᵀ with f ≥ 0 ([`Projection`])
//! makes the assembled matrix positive semi-definite.
//!
//! [`project_symmetric`] is the generic numeric projection of a K × K block
//! (what the AD defaults of [`crate::Stencil::evaluate`] and
//! [`crate::EnergyDensity::evaluate`] use). Blocks that are already above
//! the floor are returned bit-unchanged after two tests, the O(K²)
//! Gershgorin discs and an exact O(K³/6) LDLᵀ ([`psd_above`]); only
//! indefinite blocks pay for an eigen-decomposition.
//! [`project_isotropic_tangent`] is the analytic projection of the 9 × 9
//! tangent of an isotropic energy from its principal-stretch derivatives
//! (Smith, De Goes, Kim 2019), used by the built-in materials.

use crate::error::{Error, Result};
use nalgebra::{Matrix3, SMatrix, SVector, Vector3};

/// How element Hessians are made positive semi-definite before assembly.
///
/// With the eigen-decomposition H = Q Λ Qᵀ of a symmetric block, the
/// projected block is Q f(Λ) Qᵀ with
///
/// | variant | f(λ) |
/// |---|---|
/// | `None` | λ (no projection) |
/// | `Clamp(ε)` | max(λ, ε) |
/// | `Abs` | \|λ\| |
///
/// `Clamp(0.0)` is the nearest PSD matrix in the Frobenius norm; `Abs` keeps
/// the curvature magnitude of negative modes (Chen et al., "Stabler
/// Neo-Hookean Simulation: Absolute Eigenvalue Filtering", 2024).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum Projection {
    /// Use the exact Hessian.
    None,
    /// Clamp eigenvalues from below at ε ≥ 0.
    Clamp(f64),
    /// Replace eigenvalues by their absolute value.
    #[default]
    Abs,
}

impl Projection {
    /// Checks the parameter: `Clamp(ε)` needs a finite ε ≥ 0 (a NaN ε would
    /// clamp nothing, a negative one would let indefinite blocks through).
    /// Solvers call this where the projection enters (Newton's settings).
    ///
    /// Errors: [`Error::InvalidParameter`] (`"projection.clamp"`).
    pub fn validate(self) -> Result<Self> {
        match self {
            Projection::Clamp(eps) if !(eps.is_finite() && eps >= 0.0) => {
                Err(Error::InvalidParameter {
                    name: "projection.clamp",
                    value: eps,
                    reason: "the clamp floor must be finite and >= 0",
                })
            }
            _ => Ok(self),
        }
    }

    /// f(λ) of the table above.
    #[inline]
    pub fn apply(self, lambda: f64) -> f64 {
        match self {
            Projection::None => lambda,
            Projection::Clamp(eps) => lambda.max(eps),
            Projection::Abs => lambda.abs(),
        }
    }

    /// The smallest eigenvalue left unchanged: a block whose eigenvalues
    /// are all ≥ this value needs no projection (`-∞` for `None`).
    #[inline]
    pub fn floor(self) -> f64 {
        match self {
            Projection::None => f64::NEG_INFINITY,
            Projection::Clamp(eps) => eps,
            Projection::Abs => 0.0,
        }
    }
}

/// `true` when every Gershgorin disc of `h` lies in [floor, ∞), i.e.
/// h_ii − Σ_{j≠i} |h_ij| ≥ floor for every row: then every eigenvalue is
/// ≥ floor (a sufficient, cheap test, O(K²)).
pub fn gershgorin_above<const K: usize>(h: &SMatrix<f64, K, K>, floor: f64) -> bool {
    (0..K).all(|i| {
        let off: f64 = (0..K).filter(|&j| j != i).map(|j| h[(i, j)].abs()).sum();
        h[(i, i)] - off >= floor
    })
}

/// Relative tolerance of [`psd_above`]: pivots within this fraction of the
/// block's largest diagonal entry count as zero.
pub const PSD_TOLERANCE: f64 = 1e-11;

/// `true` when every eigenvalue of the symmetric `h` (its lower triangle is
/// read) is ≥ `floor`, up to round-off: an LDLᵀ factorization of
/// h − floor·I without pivoting, O(K³/6).
///
/// A positive pivot is eliminated (for a PSD block the Schur complements
/// stay bounded by the diagonal, so tiny pivots are harmless; an indefinite
/// block then shows a negative pivot later). A pivot within [−τ, 0],
/// τ = [`PSD_TOLERANCE`] · max(max |hᵢᵢ|, |floor|), must have a column
/// within τ of zero (a rounded zero pivot of a semi-definite block, e.g. the
/// translation and rotation null modes of a stencil's Hessian) and is
/// skipped; anything else (a pivot below −τ, a zero pivot with a nonzero
/// column, NaN) answers `false`. A block that passes is therefore within
/// round-off plus a few dozen τ (in norm) of one whose eigenvalues are all
/// ≥ `floor`: definite blocks pass, and no block whose smallest eigenvalue
/// is below the floor by more than ≈ 10⁻⁹ of its scale does.
///
/// Where the CPU has AVX2, the elimination runs in an AVX2 build of the same
/// operations (no fused multiply-add): the same answer, with wider vectors
/// for the column updates.
pub fn psd_above<const K: usize>(h: &SMatrix<f64, K, K>, floor: f64) -> bool {
    #[cfg(target_arch = "x86_64")]
    if crate::linalg::has_avx2() {
        // SAFETY: the CPU has AVX2 (checked just above).
        return unsafe { psd_above_avx2(h, floor) };
    }
    psd_above_kernel(h.data.0, floor)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn psd_above_avx2<const K: usize>(h: &SMatrix<f64, K, K>, floor: f64) -> bool {
    psd_above_kernel(h.data.0, floor)
}

/// The body of [`psd_above`] on the columns `a` (a working copy,
/// overwritten), compiled into each of its builds.
#[inline(always)]
fn psd_above_kernel<const K: usize>(mut a: [[f64; K]; K], floor: f64) -> bool {
    let scale = (0..K).fold(floor.abs(), |m, i| m.max(a[i][i].abs()));
    if !scale.is_finite() {
        return false;
    }
    let tol = PSD_TOLERANCE * scale;
    // Columns as fixed-size arrays, and every loop over the full 0..K with
    // the triangle as a condition: the bounds are constants, so the
    // compiler unrolls the whole elimination for the small K of elements
    // (9: ≈ 100 instead of ≈ 140 ns per 9 × 9 block) and checks no index.
    for (i, col) in a.iter_mut().enumerate() {
        col[i] -= floor;
    }
    for k in 0..K {
        let d = a[k][k];
        if d > 0.0 {
            let inv = d.recip();
            for j in 0..K {
                if j > k {
                    let ljk = a[k][j] * inv;
                    // Indexed, not iterated: this form unrolls (the
                    // iterator form over a copied column measured 170 ns).
                    #[allow(clippy::needless_range_loop)]
                    for i in 0..K {
                        if i >= j {
                            a[j][i] -= a[k][i] * ljk;
                        }
                    }
                }
            }
        } else if d >= -tol {
            if (0..K).any(|i| i > k && a[k][i].abs() > tol) {
                return false;
            }
        } else {
            return false;
        }
    }
    true
}

/// Q f(Λ) Qᵀ for a symmetric `h` (its lower triangle is used), with f from
/// `projection`.
///
/// Blocks that are already above the projection's floor are returned
/// unchanged, bit for bit: first the O(K²) Gershgorin test
/// ([`gershgorin_above`]), then the exact O(K³/6) LDLᵀ test
/// ([`psd_above`]). Only the others pay for an eigen-decomposition:
/// nalgebra's `symmetric_eigen` for K ∈ {2, 3, 4, 6, 9, 12}
/// (stack-allocated) and a cyclic Jacobi iteration for other sizes. No heap
/// allocation.
pub fn project_symmetric<const K: usize>(
    h: &SMatrix<f64, K, K>,
    projection: Projection,
) -> SMatrix<f64, K, K> {
    let mut p = *h;
    project_symmetric_in_place(&mut p, projection);
    p
}

/// [`project_symmetric`] in place: a block that passes the early-out tests
/// is not copied at all (what the AD defaults of the element calls use).
pub fn project_symmetric_in_place<const K: usize>(
    h: &mut SMatrix<f64, K, K>,
    projection: Projection,
) {
    if projection == Projection::None {
        return;
    }
    let floor = projection.floor();
    if !(gershgorin_above(h, floor) || psd_above(h, floor)) {
        *h = project_by_eigen(h, projection);
    }
}

/// Q f(Λ) Qᵀ by an eigen-decomposition, without the early-out tests of
/// [`project_symmetric`].
pub fn project_by_eigen<const K: usize>(
    h: &SMatrix<f64, K, K>,
    projection: Projection,
) -> SMatrix<f64, K, K> {
    // Far from unit scale (entries beyond 10^±60, whose squares inside the
    // eigensolver would overflow or underflow), project 2^k H with the floor
    // scaled alike and scale back: every projection commutes with c > 0.
    let k = crate::math::rescale_exponent(h.iter());
    if k != 0 {
        let scaled = match projection {
            Projection::Clamp(eps) => Projection::Clamp(crate::math::times_pow2(eps, k)),
            other => other,
        };
        let p = project_by_eigen(&h.map(|v| crate::math::times_pow2(v, k)), scaled);
        return p.map(|v| crate::math::times_pow2(v, -k));
    }
    macro_rules! dispatch {
        ($($n:literal),*) => {
            $(if K == $n {
                let m = SMatrix::<f64, $n, $n>::from_column_slice(h.as_slice());
                let e = m.symmetric_eigen();
                let p = rebuild(&e.eigenvectors, &e.eigenvalues, projection);
                let p = SMatrix::<f64, K, K>::from_column_slice(p.as_slice());
                if p.iter().all(|v| v.is_finite()) {
                    return p;
                }
                // A finite block with entries over hundreds of orders of
                // magnitude can make the QR eigensolver produce NaN
                // (underflowing rotations): entries below 2⁻¹²⁰ of the
                // largest are far below its rounding, so drop them and use
                // the Jacobi iteration instead.
                let cut = h.amax() * 2f64.powi(-120);
                let (q, lambda) = jacobi_eigen(&h.map(|v| if v.abs() < cut { 0.0 } else { v }));
                return rebuild(&q, &lambda, projection);
            })*
        };
    }
    dispatch!(2, 3, 4, 6, 9, 12);
    let (q, lambda) = jacobi_eigen(h);
    rebuild(&q, &lambda, projection)
}

/// Q f(Λ) Qᵀ.
fn rebuild<const K: usize>(
    q: &SMatrix<f64, K, K>,
    lambda: &SVector<f64, K>,
    projection: Projection,
) -> SMatrix<f64, K, K> {
    let mut out = SMatrix::<f64, K, K>::zeros();
    for k in 0..K {
        let f = projection.apply(lambda[k]);
        if f == 0.0 {
            continue;
        }
        let qk = q.column(k);
        for j in 0..K {
            let s = f * qk[j];
            for i in 0..K {
                out[(i, j)] += s * qk[i];
            }
        }
    }
    out
}

/// Eigen-decomposition of a symmetric matrix by cyclic Jacobi rotations:
/// returns (Q, λ) with h = Q diag(λ) Qᵀ. Converges quadratically; stops when
/// the off-diagonal mass is below 10⁻³⁰ of the total (or after 50 sweeps).
///
/// Each rotation updates the symmetric matrix in the stable form of
/// Rutishauser (1966) (Golub & Van Loan, §8.5.2; the `τ = s/(1 + c)` update
/// of Numerical Recipes' `jacobi`): the two pivots in closed form, the
/// pivot pair set to zero, and only the other entries of rows p and r
/// rotated (and mirrored): one pass over K entries per rotation instead of
/// the two passes of a two-sided product.
pub fn jacobi_eigen<const K: usize>(
    h: &SMatrix<f64, K, K>,
) -> (SMatrix<f64, K, K>, SVector<f64, K>) {
    jacobi_eigen_inlined(h)
}

/// |θ| from which a Jacobi rotation is computed as a small angle (2²⁷).
const SMALL_ANGLE: f64 = 134_217_728.0;

/// |θ| from which a Jacobi rotation is computed from a series (2¹⁰).
const MODERATE_ANGLE: f64 = 1024.0;

/// [`jacobi_eigen`], inlined into its caller: the stretch kernels call it
/// from code compiled for AVX2, which an outlined call would not be.
#[inline(always)]
pub(crate) fn jacobi_eigen_inlined<const K: usize>(
    h: &SMatrix<f64, K, K>,
) -> (SMatrix<f64, K, K>, SVector<f64, K>) {
    let mut a = (h + h.transpose()) * 0.5;
    let mut q = SMatrix::<f64, K, K>::identity();
    let total = a.norm_squared();
    for _ in 0..50 {
        let mut off = 0.0;
        for j in 1..K {
            for i in 0..j {
                off += a[(i, j)] * a[(i, j)];
            }
        }
        if off <= 1e-30 * total || off == 0.0 {
            break;
        }
        for p in 0..K {
            for r in p + 1..K {
                let apr = a[(p, r)];
                if apr == 0.0 {
                    continue;
                }
                // The rotation (c, s) that zeroes a[p, r]: t = s/c the
                // smaller root of t² + 2θt − 1 = 0, θ = d/(2 a[p, r]),
                // s = t/√(1 + t²), τ = s/(1 + c) = t/(1 + √(1 + t²)).
                let d = a[(r, r)] - a[(p, p)];
                let (t, s, tau) = if d.abs() >= 2.0 * SMALL_ANGLE * apr.abs() {
                    // |θ| ≥ 2²⁷: t = 1/(2θ) = a[p, r]/d, s = t and τ = t/2
                    // to rounding (1 + θ² rounds to θ², 1 + t² to 1): the
                    // last sweep's rotations, one division and no root.
                    let t = apr / d;
                    (t, t, 0.5 * t)
                } else if d.abs() >= 2.0 * MODERATE_ANGLE * apr.abs() {
                    // 2¹⁰ ≤ |θ| < 2²⁷: the series in x = (a[p, r]/d)² ≤ 2⁻²⁰,
                    // t = (a[p, r]/d)(1 − x + 2x²), s = t(1 − t²/2 + 3t⁴/8),
                    // τ = (t/2)(1 − t²/4 + t⁴/8), each to below an ulp
                    // (the next terms are under 10⁻¹⁹): no square root.
                    let t0 = apr / d;
                    let x = t0 * t0;
                    let t = t0 * (1.0 - x + 2.0 * x * x);
                    let tt = t * t;
                    let s = t * (1.0 - 0.5 * tt + 0.375 * tt * tt);
                    let tau = 0.5 * t * (1.0 - 0.25 * tt + 0.125 * tt * tt);
                    (t, s, tau)
                } else {
                    let theta = d / (2.0 * apr);
                    let t = 1.0 / (theta.abs() + (1.0 + theta * theta).sqrt());
                    let t = if theta < 0.0 { -t } else { t };
                    // Two independent divisions, not the chain c, s = t c, τ.
                    let root = (1.0 + t * t).sqrt();
                    (t, t / root, t / (1.0 + root))
                };
                a[(p, p)] -= t * apr;
                a[(r, r)] += t * apr;
                a[(p, r)] = 0.0;
                a[(r, p)] = 0.0;
                for k in 0..K {
                    if k == p || k == r {
                        continue;
                    }
                    let (g, h) = (a[(k, p)], a[(k, r)]);
                    let kp = g - s * (h + g * tau);
                    let kr = h + s * (g - h * tau);
                    a[(k, p)] = kp;
                    a[(p, k)] = kp;
                    a[(k, r)] = kr;
                    a[(r, k)] = kr;
                }
                for k in 0..K {
                    let (g, h) = (q[(k, p)], q[(k, r)]);
                    q[(k, p)] = g - s * (h + g * tau);
                    q[(k, r)] = h + s * (g - h * tau);
                }
            }
        }
    }
    (q, SVector::from_fn(|i, _| a[(i, i)]))
}

// ---------------------------------------------------------------------------
// Analytic projection for isotropic energies (Smith, De Goes, Kim 2019).
// ---------------------------------------------------------------------------

/// Second derivatives of an isotropic energy ψ(F) = ψ̂(σ₀, σ₁, σ₂) in terms
/// of the singular values σ of F, which determine the whole eigensystem of
/// the 9 × 9 tangent ∂²ψ/∂F² (Smith, De Goes, Kim, "Analytic Eigensystems
/// for Isotropic Distortion Energies", TOG 2019):
///
/// - 3 *scaling* modes vec(U diag(e) Vᵀ), e the eigenvectors of the 3 × 3
///   matrix [`scaling`](Self::scaling) = ∂²ψ̂/∂σᵢ∂σⱼ (eigenvalues likewise);
/// - per pair (i, j) ∈ {(0,1), (0,2), (1,2)}, a *symmetric* mode
///   vec(U (eᵢeⱼᵀ + eⱼeᵢᵀ) Vᵀ)/√2 with eigenvalue
///   [`shear`](Self::shear) = (ψᵢ − ψⱼ)/(σᵢ − σⱼ), and an *antisymmetric*
///   (twist) mode vec(U (eᵢeⱼᵀ − eⱼeᵢᵀ) Vᵀ)/√2 with eigenvalue
///   [`rotation`](Self::rotation) = (ψᵢ + ψⱼ)/(σᵢ + σⱼ), where ψᵢ = ∂ψ̂/∂σᵢ.
///
/// Materials give these quotients in closed form (no division by
/// σᵢ − σⱼ), e.g. for Neo-Hookean shear = μ + (μ − λ ln J)/(σᵢσⱼ).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StretchHessian {
    /// ∂²ψ̂/∂σᵢ∂σⱼ.
    pub scaling: Matrix3<f64>,
    /// (ψᵢ − ψⱼ)/(σᵢ − σⱼ) for the pairs (0,1), (0,2), (1,2).
    pub shear: [f64; 3],
    /// (ψᵢ + ψⱼ)/(σᵢ + σⱼ) for the pairs (0,1), (0,2), (1,2).
    pub rotation: [f64; 3],
}

/// A singular value decomposition F = U diag(σ) Vᵀ of a 3 × 3 matrix.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Svd3 {
    /// Left singular vectors (columns).
    pub u: Matrix3<f64>,
    /// Singular values, descending in magnitude.
    pub sigma: Vector3<f64>,
    /// Right singular vectors (columns).
    pub v: Matrix3<f64>,
}

/// SVD of a 3 × 3 matrix from the symmetric eigen-decomposition of FᵀF
/// (in closed form, see `symmetric_eigen3`; cyclic Jacobi where that
/// meets a triple eigenvalue) and a Gram–Schmidt completion of U.
///
/// `signed = false`: σ ≥ 0 (U, V orthogonal, possibly reflections).
/// `signed = true`: the rotation-variant SVD of Irving et al. (2004): U and V
/// are rotations and σ₂ carries the sign of det F (inversion-aware energies
/// such as Stable Neo-Hookean need it). Returns `None` for non-finite F or
/// F = 0. Scale-safe: an F far from unit size (‖F‖²_F outside
/// [2⁻⁵⁰⁰, 2⁵⁰⁰], where FᵀF would lose digits or leave f64) is decomposed
/// as the power-of-two multiple 2ᵏF of unit size, exactly, and σ scaled
/// back: the relative accuracy is the same from 10⁻³⁰⁰ to 10³⁰⁰.
pub fn svd3(f: &Matrix3<f64>, signed: bool) -> Option<Svd3> {
    svd3_inlined(f, signed)
}

/// [`svd3`], inlined into its caller (as [`jacobi_eigen_inlined`]).
#[inline(always)]
pub(crate) fn svd3_inlined(f: &Matrix3<f64>, signed: bool) -> Option<Svd3> {
    if !f.iter().all(|v| v.is_finite()) {
        return None;
    }
    let c = f.tr_mul(f);
    // ‖F‖² within [2⁻⁵⁰⁰, 2⁵⁰⁰]: FᵀF and the products below stay far from
    // f64's limits. Outside (F = 10⁻²⁰⁰ I, where FᵀF underflows to 0, or
    // 10¹⁶⁰ I, where it overflows), the SVD of a power-of-two multiple.
    let size = c.trace();
    let (g, c, back) = if (SVD_SIZE_MIN..=SVD_SIZE_MAX).contains(&size) {
        (*f, c, None)
    } else {
        let (g, back) = rescaled(f);
        (g, g.tr_mul(&g), Some(back))
    };
    let mut svd = svd3_of_gram(&g, &c, signed)?;
    if let Some([b0, b1]) = back {
        svd.sigma = svd.sigma * b0 * b1;
    }
    Some(svd)
}

/// ‖F‖²_F below which [`svd3`] works on a rescaled F: 2⁻⁵⁰⁰.
const SVD_SIZE_MIN: f64 = 3.054936363499605e-151;
/// ‖F‖²_F above which [`svd3`] works on a rescaled F: 2⁵⁰⁰.
const SVD_SIZE_MAX: f64 = 3.273390607896142e150;

/// 2ᵏ for |k| ≤ 1022, exactly.
fn power_of_two(k: i32) -> f64 {
    debug_assert!(k.abs() <= 1022);
    f64::from_bits(((1023 + k) as u64) << 52)
}

/// G = 2ᵏ F with max |Gᵢⱼ| ∈ [1, 2) for a finite nonzero F (exact: a
/// power of two, applied in two factors so that each is a normal number),
/// and the two factors of 2⁻ᵏ that take G's singular values back to F's
/// (U and V are G's). F = 0 is returned as is.
#[cold]
#[inline(never)]
fn rescaled(f: &Matrix3<f64>) -> (Matrix3<f64>, [f64; 2]) {
    let largest = f.amax();
    if largest == 0.0 {
        return (*f, [1.0, 1.0]);
    }
    let e = largest.log2().floor() as i32;
    let (k1, k2) = (-e / 2, -e - (-e / 2));
    (
        f * power_of_two(k1) * power_of_two(k2),
        [power_of_two(-k1), power_of_two(-k2)],
    )
}

/// cos(arccos(s)/3) for s ∈ [0, 1]: the root of 4c³ − 3c = s in
/// [cos(π/6), 1]. A degree-5 fit (least squares on Chebyshev nodes, error
/// 5.8·10⁻⁷) and one Halley step (cubic convergence: 4c³ − 3c has slope
/// ≥ 6 there), within 2 units of 2⁻⁵³ (unit test).
#[inline(always)]
fn third_angle_cos(s: f64) -> f64 {
    let s2 = s * s;
    let c = (0.866_025_982_446_170_5 + 0.166_622_564_024_632_69 * s)
        + s2 * ((-0.047_553_626_468_289_94 + 0.021_977_787_122_309_002 * s)
            + s2 * (-0.009_054_173_664_948_02 + 0.001_981_907_265_849_747 * s));
    let c2 = c * c;
    let f = c * (4.0 * c2 - 3.0) - s;
    let d1 = 12.0 * c2 - 3.0;
    c - 2.0 * f * d1 / (2.0 * d1 * d1 - f * (24.0 * c))
}

/// Eigen-decomposition (Q, λ) of the symmetric positive semi-definite 3 × 3
/// `c` (C = FᵀF in [`svd3`], trace a normal number) without iteration:
///
/// 1. the eigenvalue farthest from the other two, λ = q ± 2p cos(arccos|r|/3)
///    (the trigonometric solution of the characteristic cubic, Smith 1961,
///    with q = tr C/3, p² = ‖C − qI‖²/6, r = det((C − qI)/p)/2: r ≥ 0
///    selects the largest eigenvalue, r < 0 the smallest), its gap to the
///    others at least √3 p;
/// 2. its eigenvector from the largest cross product of two rows of C − λI
///    (a matrix of rank 2);
/// 3. the other two in the orthogonal complement, from the closed-form
///    eigenvectors of the 2 × 2 restriction, so that a (nearly) repeated
///    pair costs nothing special and Q is orthogonal to rounding.
///
/// C is scaled by a power of two near 1/tr C first (exact), so no product
/// leaves f64. The residual ‖CQ − QΛ‖ is O(ε‖C‖), as for Jacobi; `None`
/// where the rows' cross products all vanish (a triple eigenvalue to
/// rounding, or C within ≈ 10⁻⁷⁷ of a multiple of I, where their squared
/// norms underflow): the caller falls back to Jacobi. A diagonal C is returned as
/// is (exactly). Cf. Eberly, "A Robust Eigensolver for 3 × 3 Symmetric
/// Matrices" (2014), the same three steps with a different first one.
#[inline(always)]
fn symmetric_eigen3(c_in: &Matrix3<f64>) -> Option<(Matrix3<f64>, Vector3<f64>)> {
    let (c01, c02, c12) = (c_in[(0, 1)], c_in[(0, 2)], c_in[(1, 2)]);
    if c01 == 0.0 && c02 == 0.0 && c12 == 0.0 {
        return Some((Matrix3::identity(), c_in.diagonal()));
    }
    let trace = c_in.trace();
    debug_assert!(trace.is_normal() && trace > 0.0);
    let exponent = ((trace.to_bits() >> 52) & 0x7ff) as i32 - 1023;
    let c = c_in * power_of_two(-exponent);
    let (c00, c11, c22) = (c[(0, 0)], c[(1, 1)], c[(2, 2)]);
    let (c01, c02, c12) = (c[(0, 1)], c[(0, 2)], c[(1, 2)]);
    let q = (c00 + c11 + c22) * (1.0 / 3.0);
    let (d0, d1, d2) = (c00 - q, c11 - q, c22 - q);
    let p2 = d0 * d0 + d1 * d1 + d2 * d2 + 2.0 * (c01 * c01 + c02 * c02 + c12 * c12);
    // det(C − qI) alongside the root (entries ≤ 1 after the scaling, so no
    // overflow); r = det((C − qI)/p)/2 = det(C − qI)/(2p³). Long before p³
    // underflows, the squared norms of the cross products below (∝ p⁴) do,
    // and Jacobi takes over.
    let det =
        d0 * (d1 * d2 - c12 * c12) - c01 * (c01 * d2 - c12 * c02) + c02 * (c01 * c12 - d1 * c02);
    let p6 = p2 * (1.0 / 6.0);
    let p = p6.sqrt();
    let r = (det / (2.0 * p * p6)).clamp(-1.0, 1.0);
    let l0 = q + 2.0 * p * third_angle_cos(r.abs()).copysign(r);
    let rows = [
        Vector3::new(c00 - l0, c01, c02),
        Vector3::new(c01, c11 - l0, c12),
        Vector3::new(c02, c12, c22 - l0),
    ];
    let crosses = [
        rows[0].cross(&rows[1]),
        rows[0].cross(&rows[2]),
        rows[1].cross(&rows[2]),
    ];
    let norms = crosses.map(|x| x.norm_squared());
    let best = if norms[0] >= norms[1] && norms[0] >= norms[2] {
        0
    } else if norms[1] >= norms[2] {
        1
    } else {
        2
    };
    let (v, n) = (crosses[best], norms[best]);
    if n.is_nan() || n <= 0.0 {
        return None;
    }
    let v0 = v * (1.0 / n.sqrt());
    // e₁ = v × e_k/|v × e_k| for the smallest |v_k| (|v × e_k|² ≥ ⅔|v|²),
    // from v itself, in parallel with v's normalization; e₂ = v₀ × e₁.
    let (ax, ay, az) = (v.x.abs(), v.y.abs(), v.z.abs());
    let e1 = if ax <= ay && ax <= az {
        Vector3::new(0.0, v.z, -v.y) * (1.0 / (v.y * v.y + v.z * v.z).sqrt())
    } else if ay <= az {
        Vector3::new(-v.z, 0.0, v.x) * (1.0 / (v.x * v.x + v.z * v.z).sqrt())
    } else {
        Vector3::new(v.y, -v.x, 0.0) * (1.0 / (v.x * v.x + v.y * v.y).sqrt())
    };
    let e2 = v0.cross(&e1);
    let (ce1, ce2) = (c * e1, c * e2);
    let (a11, a12, a22) = (e1.dot(&ce1), e1.dot(&ce2), e2.dot(&ce2));
    // The 2 × 2 restriction: with h = (a₂₂ − a₁₁)/2 and r = √(h² + a₁₂²), the
    // eigenvector of mean + r is (a₁₂, h + r) for h ≥ 0 and (r − h, a₁₂)
    // for h < 0 (no cancellation), of squared norm 2r(r + |h|); that of
    // mean − r is its rotation by 90°.
    let h = 0.5 * (a22 - a11);
    let root = (h * h + a12 * a12).sqrt();
    let mean = 0.5 * (a11 + a22);
    let (w1, w2, l1, l2) = if root == 0.0 {
        (e1, e2, mean, mean)
    } else {
        let k = 1.0 / (2.0 * root * (root + h.abs())).sqrt();
        let (x, y) = if h >= 0.0 {
            (a12 * k, (h + root) * k)
        } else {
            ((root - h) * k, a12 * k)
        };
        (e1 * x + e2 * y, e2 * x - e1 * y, mean + root, mean - root)
    };
    let back = power_of_two(exponent);
    Some((
        Matrix3::from_columns(&[v0, w1, w2]),
        Vector3::new(l0, l1, l2) * back,
    ))
}

/// The body of [`svd3`] for a finite F and its C = FᵀF.
#[inline(always)]
fn svd3_of_gram(f: &Matrix3<f64>, c: &Matrix3<f64>, signed: bool) -> Option<Svd3> {
    let (q, lambda) = symmetric_eigen3(c).unwrap_or_else(|| jacobi_eigen_inlined(c));
    // Descending, ties in index order: a three-element bubble sort (what a
    // stable sort does, without its general machinery).
    let mut order = [0usize, 1, 2];
    for (i, j) in [(0, 1), (1, 2), (0, 1)] {
        if lambda[order[j]].total_cmp(&lambda[order[i]]).is_gt() {
            order.swap(i, j);
        }
    }
    let mut v = Matrix3::from_columns(&[
        q.column(order[0]).into_owned(),
        q.column(order[1]).into_owned(),
        q.column(order[2]).into_owned(),
    ]);
    let b = f * v;
    let (b0, raw) = (b.column(0).into_owned(), b.column(1).into_owned());
    let n0 = b0.norm_squared();
    if n0.is_nan() || n0 <= 0.0 {
        return None;
    }
    let s0 = n0.sqrt();
    let u0 = b0 / s0;
    // σ₁ is what is left of F v₁ after removing its F v₀ part (projected
    // with F v₀ itself, in parallel with its normalization). It is rank
    // deficiency only when that removal cancelled F v₁ to its rounding: a
    // graded F (diag(10¹⁵, 1, 10⁻¹⁵)) has σ₁ ≤ 10⁻¹⁵ σ₀ and loses nothing.
    // Where the removal cancelled more than half of F v₁, a second
    // projection makes u₁ orthogonal to u₀ to rounding (elsewhere one
    // projection leaves them orthogonal within a few units of rounding).
    let b1 = raw - b0 * (b0.dot(&raw) / n0);
    let (n1, n_raw) = (b1.norm_squared(), raw.norm_squared());
    let mut s1 = n1.sqrt();
    let u1 = if s1 > 1e-300 && n1 > 1e-30 * n_raw {
        let w = b1 / s1;
        if n1 >= 0.25 * n_raw {
            w
        } else {
            let w = w - u0 * u0.dot(&w);
            w / w.norm()
        }
    } else {
        // Rank ≤ 1: any unit vector orthogonal to u₀.
        s1 = 0.0;
        let a = if u0.x.abs() < 0.9 {
            Vector3::x()
        } else {
            Vector3::y()
        };
        let w = a - u0 * u0.dot(&a);
        w / w.norm()
    };
    let mut u2 = u0.cross(&u1);
    let mut s2 = u2.dot(&b.column(2));
    if signed {
        if v.determinant() < 0.0 {
            v.column_mut(2).neg_mut();
            s2 = -s2;
        }
    } else if s2 < 0.0 {
        u2 = -u2;
        s2 = -s2;
    }
    Some(Svd3 {
        u: Matrix3::from_columns(&[u0, u1, u2]),
        sigma: Vector3::new(s0, s1, s2),
        v,
    })
}

/// The index pairs of [`StretchHessian::shear`] and
/// [`StretchHessian::rotation`].
pub const PAIRS: [(usize, usize); 3] = [(0, 1), (0, 2), (1, 2)];

/// Eigenvalues of a symmetric 3 × 3 matrix in closed form (trigonometric
/// solution of the characteristic cubic; Smith, CACM 1961), descending.
/// Absolute accuracy O(ε‖A‖); used for cheap tests, not for eigenvectors.
pub fn symmetric_eigenvalues3(a: &Matrix3<f64>) -> [f64; 3] {
    let p1 = a[(0, 1)] * a[(0, 1)] + a[(0, 2)] * a[(0, 2)] + a[(1, 2)] * a[(1, 2)];
    let q = a.trace() / 3.0;
    let (d0, d1, d2) = (a[(0, 0)] - q, a[(1, 1)] - q, a[(2, 2)] - q);
    let p2 = d0 * d0 + d1 * d1 + d2 * d2 + 2.0 * p1;
    if p2 == 0.0 {
        return [q; 3];
    }
    let p = (p2 / 6.0).sqrt();
    let b = (a - Matrix3::identity() * q) / p;
    let r = (0.5 * b.determinant()).clamp(-1.0, 1.0);
    let phi = r.acos() / 3.0;
    let e0 = q + 2.0 * p * phi.cos();
    let e2 = q + 2.0 * p * (phi + 2.0 * std::f64::consts::FRAC_PI_3).cos();
    [e0, 3.0 * q - e0 - e2, e2]
}

/// `true` when every eigenvalue of the symmetric 3 × 3 `a` is ≥ `floor`:
/// the Cholesky factorization of a − floor·I succeeds with positive pivots
/// (a sufficient test that fails only at the boundary).
fn all_eigenvalues_above3(a: &Matrix3<f64>, floor: f64) -> bool {
    let d0 = a[(0, 0)] - floor;
    if d0.is_nan() || d0 <= 0.0 {
        return false;
    }
    let l10 = a[(1, 0)] / d0;
    let l20 = a[(2, 0)] / d0;
    let d1 = a[(1, 1)] - floor - l10 * a[(1, 0)];
    if d1.is_nan() || d1 <= 0.0 {
        return false;
    }
    let l21 = (a[(2, 1)] - l20 * a[(1, 0)]) / d1;
    let d2 = a[(2, 2)] - floor - l20 * a[(2, 0)] - l21 * l21 * d1;
    d2 > 0.0
}

/// Relative margin of the scaling block's test in step 2 of
/// [`project_isotropic_tangent`].
const EARLY_OUT_MARGIN: f64 = 1e-9;

/// The 9 × 9 tangent of an isotropic energy projected analytically from its
/// singular-value derivatives (see [`StretchHessian`]).
///
/// 1. Exact test: the LDLᵀ factorization of A − floor·I ([`psd_above`]).
///    If it shows every eigenvalue ≥ the projection's floor, the tangent is
///    returned as is: no singular values at all. (The test used to compute
///    the singular values in closed form, an `acos` and two `cos` of FᵀF's
///    characteristic cubic, and the six pair eigenvalues from them; the
///    9 × 9 elimination has no long-latency chain of that kind and took
///    7–13 % off the invariant family's Newton-path call, BENCHMARKS.md,
///    session 13.)
/// 2. Otherwise: F = U Σ Vᵀ ([`svd3`]), and only the modes below the floor
///    are corrected, A + Σₖ (f(λₖ) − λₖ) vec(Qₖ) vec(Qₖ)ᵀ, Qₖ = U qₖ Vᵀ —
///    no 9 × 9 eigen-solve and no full rebuild.
///
/// `tangent` computes the unprojected tangent (which must be the matrix
/// with this eigensystem); when the SVD fails (F = 0 or non-finite) it is
/// projected numerically.
pub fn project_isotropic_tangent(
    f: &Matrix3<f64>,
    projection: Projection,
    signed: bool,
    stretch: impl Fn(&Vector3<f64>) -> StretchHessian,
    tangent: impl FnOnce() -> SMatrix<f64, 9, 9>,
) -> SMatrix<f64, 9, 9> {
    let mut a = tangent();
    project_isotropic_in_place(f, &mut a, projection, signed, stretch);
    a
}

/// [`project_isotropic_tangent`] on the column-major 9 × 9 tangent `a`,
/// in place (no copy of the 648-byte block on the path that returns it
/// unchanged). `false` (and `a` untouched) when the SVD fails.
#[inline]
fn project_isotropic_slice(
    f: &Matrix3<f64>,
    a: &mut [f64],
    projection: Projection,
    signed: bool,
    stretch: impl Fn(&Vector3<f64>) -> StretchHessian,
) -> bool {
    debug_assert_eq!(a.len(), 81);
    if projection == Projection::None {
        return true;
    }
    let floor = projection.floor();
    if psd_above(&SMatrix::<f64, 9, 9>::from_column_slice(a), floor) {
        return true;
    }
    let Some(svd) = svd3(f, signed) else {
        return false;
    };
    let h = stretch(&svd.sigma);
    let (u, v) = (&svd.u, &svd.v);
    let mut correct = |lambda: f64, q: &Matrix3<f64>| {
        if lambda >= floor {
            return;
        }
        let w = projection.apply(lambda) - lambda;
        let q = u * q * v.transpose();
        let qs = q.as_slice();
        for c in 0..9 {
            let s = w * qs[c];
            for r in 0..9 {
                a[9 * c + r] += s * qs[r];
            }
        }
    };
    if !all_eigenvalues_above3(&h.scaling, floor + EARLY_OUT_MARGIN * h.scaling.abs().max()) {
        let (q, l) = jacobi_eigen(&h.scaling);
        for k in 0..3 {
            if l[k] < floor {
                correct(l[k], &Matrix3::from_diagonal(&q.column(k).into_owned()));
            }
        }
    }
    let r = std::f64::consts::FRAC_1_SQRT_2;
    for (p, &(i, j)) in PAIRS.iter().enumerate() {
        if h.shear[p] < floor {
            let mut sym = Matrix3::zeros();
            sym[(i, j)] = r;
            sym[(j, i)] = r;
            correct(h.shear[p], &sym);
        }
        if h.rotation[p] < floor {
            let mut anti = Matrix3::zeros();
            anti[(i, j)] = r;
            anti[(j, i)] = -r;
            correct(h.rotation[p], &anti);
        }
    }
    true
}

/// The tangent `tangent` = ∂P/∂F of an isotropic material in dimension
/// `D`, projected: the analytic eigensystem ([`project_isotropic_tangent`])
/// in 3D, the numeric projection ([`project_symmetric`]) in 2D. What the
/// built-in materials call from [`crate::EnergyDensity::evaluate`] with the
/// tangent they have just computed.
pub fn project_isotropic<const D: usize, const DD: usize>(
    f: &SMatrix<f64, D, D>,
    tangent: &SMatrix<f64, DD, DD>,
    projection: Projection,
    signed: bool,
    stretch: impl Fn(&Vector3<f64>) -> StretchHessian,
) -> SMatrix<f64, DD, DD> {
    let mut a = *tangent;
    project_isotropic_in_place(f, &mut a, projection, signed, stretch);
    a
}

/// [`project_isotropic`] in place: a tangent that clears the floor is not
/// copied at all.
pub fn project_isotropic_in_place<const D: usize, const DD: usize>(
    f: &SMatrix<f64, D, D>,
    tangent: &mut SMatrix<f64, DD, DD>,
    projection: Projection,
    signed: bool,
    stretch: impl Fn(&Vector3<f64>) -> StretchHessian,
) {
    if projection == Projection::None {
        return;
    }
    if D == 3 {
        let f3 = Matrix3::from_column_slice(f.as_slice());
        if project_isotropic_slice(&f3, tangent.as_mut_slice(), projection, signed, stretch) {
            return;
        }
    }
    project_symmetric_in_place(tangent, projection);
}

#[cfg(all(test, target_arch = "x86_64"))]
mod tests {
    use super::*;

    /// Q diag(λ) Qᵀ with Q orthogonal from a QR of pseudo-random entries and
    /// λ spread over [1, 10³], its smallest entry replaced by `lowest`.
    fn block<const K: usize>(seed: u64, lowest: f64) -> SMatrix<f64, K, K> {
        let mut r = crate::linalg::Lcg(seed);
        let mut next = || r.unit() - 0.5;
        let q = nalgebra::DMatrix::<f64>::from_fn(K, K, |_, _| next())
            .qr()
            .q();
        let q = SMatrix::<f64, K, K>::from_fn(|r, c| q[(r, c)]);
        let mut lambda = SVector::<f64, K>::from_fn(|i, _| 10f64.powf(3.0 * i as f64 / K as f64));
        lambda[0] = lowest;
        q * SMatrix::from_diagonal(&lambda) * q.transpose()
    }

    /// The AVX2 build of the LDLᵀ test gives the baseline's answer, on
    /// blocks whose smallest eigenvalue is ±10⁻⁸ (relative to the largest,
    /// 10³) around the floor, and on clearly definite and indefinite ones.
    #[test]
    fn the_avx2_psd_test_answers_as_the_baseline() {
        if !crate::linalg::has_avx2() {
            return;
        }
        fn check<const K: usize>() {
            for seed in 0..200 {
                for (lowest, floor) in [
                    (1e-5, 0.0),
                    (-1e-5, 0.0),
                    (0.5, 0.0),
                    (-0.5, 0.0),
                    (2.0, 1.0),
                ] {
                    let h = block::<K>(seed, lowest);
                    // SAFETY: the CPU has AVX2 (checked above).
                    let avx2 = unsafe { psd_above_avx2(&h, floor) };
                    assert_eq!(
                        avx2,
                        psd_above_kernel(h.data.0, floor),
                        "K = {K}, seed {seed}"
                    );
                    if (lowest - floor).abs() >= 1e-5 {
                        assert_eq!(avx2, lowest >= floor, "K = {K}, seed {seed}, λ = {lowest}");
                    }
                }
            }
        }
        check::<9>();
        check::<12>();
    }

    /// `third_angle_cos` solves 4c³ − 3c = s to rounding on [0, 1] and
    /// matches cos(arccos(s)/3).
    #[test]
    fn the_third_angle_cosine_is_accurate() {
        for i in 0..=100_000 {
            let s = i as f64 / 100_000.0;
            let c = third_angle_cos(s);
            let exact = (s.acos() / 3.0).cos();
            assert!((c - exact).abs() <= 3e-16, "s = {s}: {c} vs {exact}");
            assert!(
                (c * (4.0 * c * c - 3.0) - s).abs() <= 8.0 * f64::EPSILON,
                "s = {s}"
            );
        }
    }

    /// Hard cases for the SVD and the eigen-solver of FᵀF: F = U diag(σ) Vᵀ
    /// with random rotations and (nearly) repeated pairs and triples, rank 1
    /// and 2, graded spectra, at unit size and 2^±240 (in turns).
    fn hard_deformations() -> Vec<Matrix3<f64>> {
        let mut r = crate::linalg::Lcg(7);
        let mut rotation = || {
            let q = nalgebra::DMatrix::<f64>::from_fn(3, 3, |_, _| r.unit() - 0.5)
                .qr()
                .q();
            Matrix3::from_fn(|i, j| q[(i, j)])
        };
        let mut cases: Vec<Matrix3<f64>> = Vec::new();
        for k in 0..2000 {
            let (u, v) = (rotation(), rotation());
            let sigma = match k % 10 {
                0 => Vector3::new(1.3, 0.8, 0.5),
                1 => Vector3::new(1.2, 1.2 * (1.0 + 1e-9), 0.7),
                2 => Vector3::new(1.2, 0.7, 0.7 * (1.0 + 1e-13)),
                3 => Vector3::new(1.1, 1.1 * (1.0 + 1e-7), 1.1 * (1.0 - 1e-8)),
                4 => Vector3::new(1.0, 1.0, 1.0 + 1e-15),
                5 => Vector3::new(2.0, 2.0, 0.5),
                6 => Vector3::new(1.5, 0.0, 0.0),
                7 => Vector3::new(1.5, 0.3, 0.0),
                8 => Vector3::new(1.0, 1e-4, 1e-8),
                _ => Vector3::new(3.0, 1.0, 1e-3),
            };
            let f = u * Matrix3::from_diagonal(&sigma) * v.transpose();
            let scale = [1.0, 2f64.powi(240), 2f64.powi(-240)][k % 3];
            cases.push(f * scale);
        }
        cases
    }

    /// The closed-form eigen-decomposition of C = FᵀF: residual
    /// ‖CQ − QΛ‖ and ‖QᵀQ − I‖ at rounding level, eigenvalues equal to
    /// Jacobi's within O(ε‖C‖), on [`hard_deformations`] and two more; a
    /// diagonal C exactly.
    #[test]
    fn the_closed_form_eigen_decomposition_is_backward_stable() {
        let mut cases = hard_deformations();
        cases.push(Matrix3::from_diagonal(&Vector3::new(1e15, 1.0, 1e-15)));
        cases.push(Matrix3::new(1.0, 1e-170, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0));
        // Where p³ nears and leaves f64's range.
        let spread = Matrix3::new(0.0, 1.0, -0.7, 1.0, 0.0, 0.4, -0.7, 0.4, 0.0);
        for tiny in [1e-52, 1e-101, 1e-105] {
            cases.push(Matrix3::identity() + spread * tiny);
        }
        let mut fallbacks = 0;
        for f in &cases {
            let c = f.tr_mul(f);
            let Some((q, l)) = symmetric_eigen3(&c) else {
                fallbacks += 1;
                continue;
            };
            let norm = c.norm();
            let residual = (c * q - q * Matrix3::from_diagonal(&l)).norm();
            assert!(
                residual <= 4e-15 * norm,
                "residual {residual:e} of {norm:e}, F = {f}"
            );
            let orthogonality = (q.transpose() * q - Matrix3::identity()).norm();
            assert!(
                orthogonality <= 4e-15,
                "QᵀQ − I: {orthogonality:e}, F = {f}"
            );
            let sorted = |v: Vector3<f64>| {
                let mut v: Vec<f64> = v.iter().copied().collect();
                v.sort_by(f64::total_cmp);
                v
            };
            let (ours, jacobi) = (sorted(l), sorted(jacobi_eigen(&c).1));
            for (a, b) in ours.iter().zip(&jacobi) {
                assert!(
                    (a - b).abs() <= 4e-15 * norm,
                    "{ours:?} vs {jacobi:?}, F = {f}"
                );
            }
        }
        // Only three cases fall back to Jacobi: C = I + 10⁻¹⁷⁰(e₀e₁ᵀ + e₁e₀ᵀ),
        // where p² underflows to 0, and C within 10⁻¹⁰⁰ of I, where the
        // cross products' squared norms (∝ p⁴) underflow.
        assert!(fallbacks <= 3, "{fallbacks} fallbacks");
        let diagonal = Matrix3::from_diagonal(&Vector3::new(1e30, 1.0, 1e-30));
        assert_eq!(
            symmetric_eigen3(&diagonal),
            Some((Matrix3::identity(), diagonal.diagonal()))
        );
    }

    /// svd3, signed and unsigned, on [`hard_deformations`]: F rebuilt and U,
    /// V orthogonal to rounding, σ equal to nalgebra's SVD within O(ε σ₀),
    /// rotations and the sign of det F on σ₂ when signed, σ ≥ 0 otherwise.
    ///
    /// The graded σ = (1, 10⁻⁴, 10⁻⁸) rebuilds to 10⁻¹² only: through FᵀF,
    /// v₁ and v₂ mix by ε‖C‖/(σ₁² − σ₂²) ≈ 10⁻⁸, which costs σ₁ · 10⁻⁸ (the
    /// Jacobi solver this replaced lost 1.2 · 10⁻¹² there, the closed form
    /// 0.7 · 10⁻¹²).
    #[test]
    fn svd3_is_accurate_on_hard_spectra() {
        for (k, f) in hard_deformations().into_iter().enumerate() {
            let reference = {
                let mut s: Vec<f64> = f.singular_values().iter().copied().collect();
                s.sort_by(|a, b| b.total_cmp(a));
                s
            };
            let rebuild = if k % 10 == 8 { 2e-12 } else { 4e-15 };
            for signed in [false, true] {
                let s = svd3(&f, signed).unwrap();
                let back = s.u * Matrix3::from_diagonal(&s.sigma) * s.v.transpose();
                let error = (back - f).norm() / f.norm();
                assert!(error <= rebuild, "{error:e}, F = {f}, signed {signed}");
                for q in [s.u, s.v] {
                    let orthogonality = (q.transpose() * q - Matrix3::identity()).norm();
                    assert!(orthogonality <= 2.5e-15, "{orthogonality:e}, F = {f}");
                }
                for (a, b) in s.sigma.iter().zip(&reference) {
                    let error = (a.abs() - b).abs() / reference[0];
                    assert!(error <= 2e-15, "{} vs {reference:?}", s.sigma);
                }
                if signed {
                    assert!(s.u.determinant() > 0.0 && s.v.determinant() > 0.0);
                } else {
                    assert!(s.sigma.iter().all(|&x| x >= 0.0));
                }
            }
        }
    }
}
