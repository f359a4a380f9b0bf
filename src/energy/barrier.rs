//! The IPC log barrier on squared distances, its edge–edge mollifier, and a
//! PSD projection inside a low-dimensional subspace.

use crate::energy::closest_point::SubspaceKernel;
use crate::evaluation::{Evaluation, StencilEvaluation};
use crate::projection::{Projection, project_symmetric, psd_above};
use nalgebra::{SMatrix, SVector};

/// (b, b′, b″) of the IPC barrier on a squared distance s with squared
/// activation distance ŝ = d̂² and stiffness κ:
///
/// b(s) = −κ (s − ŝ)² ln(s/ŝ) for 0 < s < ŝ,  0 for s ≥ ŝ,
///
/// b′(s) = −κ [2(s − ŝ) ln(s/ŝ) + (s − ŝ)²/s],
/// b″(s) = −κ [2 ln(s/ŝ) + 4(s − ŝ)/s − (s − ŝ)²/s²].
///
/// b is C² at s = ŝ, b′ ≤ 0 and b″ ≥ 0 on (0, ŝ). Returns `None` where the
/// state is inadmissible: s ≤ 0 (contact or penetration), NaN, or s so small
/// that b″ overflows.
///
/// ```
/// use ergon::contact::barrier::ipc_barrier;
/// let (b, b1, b2) = ipc_barrier(0.25, 1.0, 2.0).unwrap();
/// assert!((b - -2.0 * 0.5625 * 0.25f64.ln()).abs() < 1e-14);
/// assert!(b1 < 0.0 && b2 > 0.0);
/// assert_eq!(ipc_barrier(1.5, 1.0, 2.0), Some((0.0, 0.0, 0.0)));
/// assert_eq!(ipc_barrier(0.0, 1.0, 2.0), None);
/// ```
///
/// Reference: Li et al., "Incremental Potential Contact" (TOG 39(4), 2020),
/// eq. (6), applied to squared distances as in their implementation.
pub fn ipc_barrier(s: f64, s_hat: f64, kappa: f64) -> Option<(f64, f64, f64)> {
    if s.is_nan() || s <= 0.0 {
        return None;
    }
    if s >= s_hat {
        return Some((0.0, 0.0, 0.0));
    }
    let (r, ln) = (s - s_hat, (s / s_hat).ln());
    let r_s = r / s;
    let b = -kappa * r * r * ln;
    let b1 = -kappa * (2.0 * r * ln + r * r_s);
    let b2 = -kappa * (2.0 * ln + 4.0 * r_s - r_s * r_s);
    (b1.is_finite() && b2.is_finite()).then_some((b, b1, b2))
}

/// (m, m′, m″) of the edge–edge mollifier of IPC at x = ‖a × b‖² with
/// threshold εₓ:
///
/// m(x) = (2 − x/εₓ) x/εₓ for x < εₓ, 1 otherwise,
///
/// C¹ at x = εₓ, m(0) = 0: the barrier of nearly parallel edges fades out
/// where their distance type switches (IPC supplementary, §"parallel
/// edge–edge").
///
/// ```
/// use ergon::contact::barrier::edge_edge_mollifier;
/// assert_eq!(edge_edge_mollifier(2.0, 1.0), (1.0, 0.0, 0.0));
/// assert_eq!(edge_edge_mollifier(0.0, 1.0).0, 0.0);
/// assert!((edge_edge_mollifier(0.5, 1.0).0 - 0.75).abs() < 1e-15);
/// ```
pub fn edge_edge_mollifier(x: f64, eps_x: f64) -> (f64, f64, f64) {
    if x >= eps_x {
        return (1.0, 0.0, 0.0);
    }
    let t = x / eps_x;
    (
        (2.0 - t) * t,
        (2.0 - 2.0 * t) / eps_x,
        -2.0 / (eps_x * eps_x),
    )
}

/// Projects a symmetric `h` whose range lies in the span of the orthonormal
/// columns of `basis` (zero columns, if any, last): Q f(QᵀHQ) Qᵀ with f from
/// `projection` ([`project_coords`]). Equal to [`project_symmetric`]`(h)`
/// when range(h) ⊆ range(Q), at the cost of an r × r eigenproblem instead of
/// K × K.
pub fn project_in_basis<const K: usize, const R: usize>(
    h: &SMatrix<f64, K, K>,
    basis: &SMatrix<f64, K, R>,
    projection: Projection,
) -> SMatrix<f64, K, K> {
    if projection == Projection::None {
        return *h;
    }
    let rank = (0..R)
        .take_while(|&j| basis.column(j).iter().any(|&v| v != 0.0))
        .count();
    let small: SMatrix<f64, R, R> = basis.transpose() * (h * basis);
    project_coords(
        &((small + small.transpose()) * 0.5),
        basis,
        rank,
        projection,
    )
}

/// Q f(H_Q) Qᵀ: the symmetric `small` = H_Q given in the coordinates of the
/// first `rank` orthonormal columns of `basis`, made positive semi-definite
/// as `projection` says (nalgebra's `symmetric_eigen` on the rank × rank
/// block; a block that passes the PSD test of [`psd_above`] is kept as it
/// is) and expanded to K coordinates.
pub fn project_coords<const K: usize, const R: usize>(
    small: &SMatrix<f64, R, R>,
    basis: &SMatrix<f64, K, R>,
    rank: usize,
    projection: Projection,
) -> SMatrix<f64, K, K> {
    macro_rules! in_rank {
        ($($r:literal),*) => {
            match rank {
                0 => return SMatrix::zeros(),
                $($r if $r <= R => {
                    let m = small.fixed_view::<$r, $r>(0, 0).into_owned();
                    let q = basis.fixed_view::<K, $r>(0, 0);
                    if projection == Projection::None || psd_above(&m, projection.floor()) {
                        return q * m * q.transpose();
                    }
                    let e = m.symmetric_eigen();
                    // W = Q_r V: the eigenvectors in the K coordinates.
                    let w: SMatrix<f64, K, $r> = q * e.eigenvectors;
                    let mut out = SMatrix::<f64, K, K>::zeros();
                    for k in 0..$r {
                        let f = projection.apply(e.eigenvalues[k]);
                        if f != 0.0 {
                            let wk = w.column(k);
                            out += (wk * f) * wk.transpose();
                        }
                    }
                    return out;
                })*
                _ => {}
            }
        };
    }
    in_rank!(1, 2, 3, 4, 5, 6);
    basis * project_symmetric(small, projection) * basis.transpose()
}

/// Gradient and Hessian of x = ‖(x₁ − x₀) × (x₃ − x₂)‖² over the 12
/// coordinates of an edge–edge pair (for the mollifier).
pub fn cross_norm_squared_derivatives(
    x: &[nalgebra::Vector3<f64>; 4],
) -> (f64, SVector<f64, 12>, SMatrix<f64, 12, 12>) {
    let (ea, eb) = (x[1] - x[0], x[3] - x[2]);
    let (aa, ab, bb) = (ea.dot(&ea), ea.dot(&eb), eb.dot(&eb));
    // Value and gradient from w = a × b itself (‖a‖²‖b‖² − (a·b)² cancels
    // catastrophically for the nearly parallel edges the mollifier is for).
    let w = ea.cross(&eb);
    let value = w.norm_squared();
    let pa = eb.cross(&w) * 2.0;
    let pb = w.cross(&ea) * 2.0;
    let id = nalgebra::Matrix3::<f64>::identity();
    let haa = id * (2.0 * bb) - eb * eb.transpose() * 2.0;
    let hbb = id * (2.0 * aa) - ea * ea.transpose() * 2.0;
    let hab = ea * eb.transpose() * 4.0 - eb * ea.transpose() * 2.0 - id * (2.0 * ab);
    let mut g = SVector::<f64, 12>::zeros();
    let sign = [-1.0, 1.0, -1.0, 1.0];
    for i in 0..3 {
        g[i] = -pa[i];
        g[3 + i] = pa[i];
        g[6 + i] = -pb[i];
        g[9 + i] = pb[i];
    }
    let mut h = SMatrix::<f64, 12, 12>::zeros();
    for v in 0..4 {
        for w in 0..4 {
            let s = sign[v] * sign[w];
            let block = match (v < 2, w < 2) {
                (true, true) => haa,
                (false, false) => hbb,
                (true, false) => hab,
                (false, true) => hab.transpose(),
            };
            for j in 0..3 {
                for i in 0..3 {
                    h[(3 * v + i, 3 * w + j)] = s * block[(i, j)];
                }
            }
        }
    }
    (value, g, h)
}

/// b(s) of [`ipc_barrier`], generic over the scalar (for AD): +∞ where
/// inadmissible, 0 for s ≥ ŝ.
pub fn ipc_barrier_value<T: crate::scalar::Real>(s: T, s_hat: f64, kappa: f64) -> T {
    match ipc_barrier(s.re(), s_hat, kappa) {
        None => T::from(f64::INFINITY),
        Some(_) if s.re() >= s_hat => T::zero(),
        Some(_) => {
            let r = s - s_hat;
            -(r * r * (s * (1.0 / s_hat)).ln() * kappa)
        }
    }
}

/// Checks a barrier's activation distance d̂ (finite, > 0) and returns d̂².
pub fn squared_activation(d_hat: f64) -> crate::error::Result<f64> {
    if !(d_hat.is_finite() && d_hat > 0.0) {
        return Err(crate::error::Error::InvalidParameter {
            name: "d_hat",
            value: d_hat,
            reason: "the barrier activation distance must be finite and > 0",
        });
    }
    Ok(d_hat * d_hat)
}

/// E = b(s), ∇E = b′∇s and the projected ∇²E = Q f(b″ g_Q g_Qᵀ + b′ H_Q) Qᵀ
/// of the barrier [`ipc_barrier`] on a squared distance given by its
/// [`SubspaceKernel`]: the PSD projection of a point–triangle or unmollified
/// edge–edge barrier in ≤ 5 dimensions, without a 12 × 12 Hessian. +∞ with
/// zero derivatives where inadmissible.
pub fn barrier_in_subspace(
    k: &SubspaceKernel,
    s_hat: f64,
    kappa: f64,
    projection: Projection,
) -> StencilEvaluation<12> {
    let Some((b, b1, b2)) = ipc_barrier(k.value, s_hat, kappa) else {
        return Evaluation::value_only(f64::INFINITY);
    };
    if b1 == 0.0 {
        return Evaluation::value_only(b);
    }
    let g = k.gradient_coords;
    let small = g * (g.transpose() * b2) + k.hessian_coords * b1;
    Evaluation {
        value: b,
        gradient: k.gradient * b1,
        hessian: project_coords(&small, &k.basis, k.rank, projection),
    }
}
