//! Closest features of point–triangle and edge–edge pairs, and a hand-coded
//! kernel for the derivatives of their squared distance.
//!
//! # Classification
//!
//! The squared distance between a point p and a triangle (t₀, t₁, t₂), or
//! between two segments (a₀, a₁), (b₀, b₁), is the minimum of a convex
//! quadratic over barycentric parameters β. Where that minimum lies decides
//! the formula ([`DistanceType`]):
//!
//! | type | parameters | s = d² |
//! |---|---|---|
//! | point–point | none | ‖xᵢ − xⱼ‖² |
//! | point–edge | 1 | ‖(p − e₀) × (e₁ − e₀)‖² / ‖e₁ − e₀‖² |
//! | point–triangle | 2 | ((p − t₀)·n)² / ‖n‖², n = (t₁ − t₀) × (t₂ − t₀) |
//! | edge–edge | 2 | ((a₀ − b₀)·n)² / ‖n‖², n = (a₁ − a₀) × (b₁ − b₀) |
//!
//! [`point_triangle_type`] projects p onto the triangle's plane; if the
//! barycentric coordinates are inside, the type is point–triangle, else the
//! closest point is on the boundary: the nearest of the three point–segment
//! distances (each point–edge or point–point). [`edge_edge_type`] solves
//! for the closest parameters of the two lines; if both lie in [0, 1] and
//! the edges are not (nearly) parallel, ‖a × b‖² > 10⁻¹⁰ ‖a‖²‖b‖², the type
//! is edge–edge, else the nearest of the four point–segment distances.
//!
//! Degenerate input gives a defined value, never NaN: a zero-area triangle
//! or parallel edges fall back to point–segment distances, a zero-length
//! segment to a point–point distance, and coincident points give s = 0
//! (with zero gradient).
//!
//! # The derivative kernel ([`SquaredDistanceKernel`])
//!
//! In every region s(x) = min_β f(x, β) with f = ‖r‖², r = Σₐ cₐ(β) xₐ and
//! coefficients affine in β, c = c⁰ + Σₖ βₖ sᵏ. At the minimizer β*
//! (f_β = 0) the envelope theorem and the implicit function theorem give,
//! with uₖ = Σₐ sᵏₐ xₐ,
//!
//! - ∂s/∂xₐ = 2 cₐ r,
//! - ∂²s/∂x² = f_xx − f_xβ f_ββ⁻¹ f_βx, with f_xx = 2 ccᵀ ⊗ I₃,
//!   (f_xβ)ₐₖ = 2 (sᵏₐ r + cₐ uₖ) and (f_ββ)ₖₗ = 2 uₖ·uₗ.
//!
//! One short function thus serves all four types; it is checked against AD
//! of the closed forms above (tests/contact.rs). The gradient and Hessian
//! lie in the span of c ⊗ ℝ³ and the columns of f_xβ (at most 5
//! dimensions); [`SquaredDistanceKernel::basis`] returns an orthonormal basis
//! of it, so barrier Hessians can be projected to PSD in ≤ 5 dimensions
//! instead of 12.
//!
//! Reference: Li et al., "Incremental Potential Contact" (TOG 39(4), 2020),
//! §4 and supplementary (distance types).

use crate::math::{cross, dot};
use crate::scalar::Real;
use nalgebra::{SMatrix, SVector, Vector3};

/// Relative threshold below which two edges count as parallel:
/// ‖a × b‖² ≤ 10⁻¹⁰ ‖a‖²‖b‖² (sin θ ≤ 10⁻⁵).
pub const PARALLEL_THRESHOLD: f64 = 1e-10;

/// Relative threshold below which a triangle counts as degenerate (zero
/// area): ‖n‖² ≤ 10⁻²⁰ ‖t₁ − t₀‖²‖t₂ − t₀‖².
pub const DEGENERATE_TRIANGLE: f64 = 1e-20;

/// Which features of a 4-vertex pair are closest. Indices are local (0..4)
/// to the stencil: for a point–triangle pair 0 is the point and 1, 2, 3 the
/// triangle; for an edge–edge pair 0, 1 is edge a and 2, 3 edge b.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum DistanceType {
    /// Vertices `[i, j]` are closest.
    PointPoint([usize; 2]),
    /// Point `[0]` is closest to the interior of the segment `[1]`–`[2]`.
    PointEdge([usize; 3]),
    /// The point is closest to the interior of the triangle (point–triangle
    /// pairs only).
    PointTriangle,
    /// The interiors of both segments are closest (edge–edge pairs only).
    EdgeEdge,
}

/// Squared distance from `p` to the segment `a`–`b` and its type (local
/// indices `ip`, `ia`, `ib`).
fn point_segment(x: &[Vector3<f64>; 4], ip: usize, ia: usize, ib: usize) -> (f64, DistanceType) {
    let (p, a, b) = (x[ip], x[ia], x[ib]);
    let e = b - a;
    let ee = e.norm_squared();
    let t = if ee > 0.0 { (p - a).dot(&e) / ee } else { 0.0 };
    if t.is_nan() || t <= 0.0 {
        ((p - a).norm_squared(), DistanceType::PointPoint([ip, ia]))
    } else if t >= 1.0 {
        ((p - b).norm_squared(), DistanceType::PointPoint([ip, ib]))
    } else {
        let s = (p - a).cross(&e).norm_squared() / ee;
        (s, DistanceType::PointEdge([ip, ia, ib]))
    }
}

/// The nearest of several point–segment distances (first one on ties).
fn nearest(x: &[Vector3<f64>; 4], segments: &[[usize; 3]]) -> DistanceType {
    let mut best = (f64::INFINITY, DistanceType::PointPoint([0, 1]));
    for s in segments {
        let c = point_segment(x, s[0], s[1], s[2]);
        if c.0 < best.0 {
            best = c;
        }
    }
    best.1
}

/// The closest features of point `x[0]` and triangle `x[1..4]` (see the
/// [module docs](self)).
pub fn point_triangle_type(x: &[Vector3<f64>; 4]) -> DistanceType {
    let (e1, e2, w) = (x[2] - x[1], x[3] - x[1], x[0] - x[1]);
    let (a, b, c) = (e1.dot(&e1), e1.dot(&e2), e2.dot(&e2));
    let det = a * c - b * b;
    if det > DEGENERATE_TRIANGLE * a * c && det.is_finite() {
        let (r1, r2) = (e1.dot(&w), e2.dot(&w));
        let beta1 = (c * r1 - b * r2) / det;
        let beta2 = (a * r2 - b * r1) / det;
        if beta1 >= 0.0 && beta2 >= 0.0 && beta1 + beta2 <= 1.0 {
            return DistanceType::PointTriangle;
        }
    }
    nearest(x, &[[0, 1, 2], [0, 2, 3], [0, 3, 1]])
}

/// The closest features of edges `x[0]`–`x[1]` and `x[2]`–`x[3]` (see the
/// [module docs](self)).
pub fn edge_edge_type(x: &[Vector3<f64>; 4]) -> DistanceType {
    let (ea, eb, w) = (x[1] - x[0], x[3] - x[2], x[0] - x[2]);
    let (a, b, c) = (ea.dot(&ea), ea.dot(&eb), eb.dot(&eb));
    let (d, e) = (ea.dot(&w), eb.dot(&w));
    let cross2 = ea.cross(&eb).norm_squared();
    if cross2 > PARALLEL_THRESHOLD * a * c && cross2.is_finite() {
        let det = a * c - b * b;
        let alpha = (b * e - c * d) / det;
        let beta = (a * e - b * d) / det;
        if (0.0..=1.0).contains(&alpha) && (0.0..=1.0).contains(&beta) {
            return DistanceType::EdgeEdge;
        }
    }
    nearest(x, &[[0, 2, 3], [1, 2, 3], [2, 0, 1], [3, 0, 1]])
}

/// The squared distance of type `ty` by its closed form (table in the
/// [module docs](self)), generic over the scalar so AD can differentiate
/// it. `pair` says whether `x` is a point–triangle or an edge–edge pair
/// (the meaning of [`DistanceType::PointTriangle`] /
/// [`DistanceType::EdgeEdge`]).
pub fn squared_distance<T: Real>(ty: DistanceType, x: &[Vector3<T>; 4]) -> T {
    match ty {
        DistanceType::PointPoint([i, j]) => {
            let r = x[i] - x[j];
            dot(&r, &r)
        }
        DistanceType::PointEdge([p, a, b]) => {
            let e = x[b] - x[a];
            let c = cross(&(x[p] - x[a]), &e);
            dot(&c, &c) / dot(&e, &e)
        }
        DistanceType::PointTriangle => {
            let n = cross(&(x[2] - x[1]), &(x[3] - x[1]));
            let h = dot(&(x[0] - x[1]), &n);
            h * h / dot(&n, &n)
        }
        DistanceType::EdgeEdge => {
            let n = cross(&(x[1] - x[0]), &(x[3] - x[2]));
            let h = dot(&(x[0] - x[2]), &n);
            h * h / dot(&n, &n)
        }
    }
}

/// Squared distance s, its gradient and Hessian over the 12 coordinates of
/// a pair, and an orthonormal basis of the subspace they live in (see the
/// [module docs](self)).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SquaredDistanceKernel {
    /// s = d².
    pub value: f64,
    /// ∂s/∂x (x₀.x, x₀.y, …, x₃.z).
    pub gradient: SVector<f64, 12>,
    /// ∂²s/∂x².
    pub hessian: SMatrix<f64, 12, 12>,
    /// Orthonormal columns spanning the range of the gradient and Hessian
    /// (unused columns are zero).
    pub basis: SMatrix<f64, 12, 5>,
}

/// Coefficients c⁰ and sᵏ (k < m) of the residual r = Σₐ cₐ(β) xₐ of each
/// distance type.
fn coefficients(ty: DistanceType) -> ([f64; 4], [[f64; 4]; 2], usize) {
    let mut c0 = [0.0; 4];
    let mut s = [[0.0; 4]; 2];
    let m = match ty {
        DistanceType::PointPoint([i, j]) => {
            c0[i] = 1.0;
            c0[j] = -1.0;
            0
        }
        DistanceType::PointEdge([p, a, b]) => {
            // r = p − a − t (b − a)
            c0[p] = 1.0;
            c0[a] = -1.0;
            s[0][a] = 1.0;
            s[0][b] = -1.0;
            1
        }
        DistanceType::PointTriangle => {
            // r = p − t₀ − β₁ (t₁ − t₀) − β₂ (t₂ − t₀)
            c0 = [1.0, -1.0, 0.0, 0.0];
            s = [[0.0, 1.0, -1.0, 0.0], [0.0, 1.0, 0.0, -1.0]];
            2
        }
        DistanceType::EdgeEdge => {
            // r = a₀ + α (a₁ − a₀) − b₀ − β (b₁ − b₀)
            c0 = [1.0, 0.0, -1.0, 0.0];
            s = [[-1.0, 1.0, 0.0, 0.0], [0.0, 0.0, 1.0, -1.0]];
            2
        }
    };
    (c0, s, m)
}

/// The minimizer of the envelope formula (see the [module docs](self)): the
/// coefficients c = c⁰ + Σₖ βₖ sᵏ, the residual r, the directions uₖ, the
/// number m of parameters, sᵏ and G⁻¹ (G = f_ββ / 2).
struct Envelope {
    c: [f64; 4],
    r: Vector3<f64>,
    u: [Vector3<f64>; 2],
    m: usize,
    s: [[f64; 4]; 2],
    ginv: [[f64; 2]; 2],
}

fn envelope(ty: DistanceType, x: &[Vector3<f64>; 4]) -> Envelope {
    let (c0, s, m) = coefficients(ty);
    let combine =
        |w: &[f64; 4]| -> Vector3<f64> { x[0] * w[0] + x[1] * w[1] + x[2] * w[2] + x[3] * w[3] };
    let r0 = combine(&c0);
    let u = [combine(&s[0]), combine(&s[1])];
    // f_ββ / 2 = G, β* = −G⁻¹ Uᵀ r₀.
    let mut beta = [0.0; 2];
    let mut ginv = [[0.0; 2]; 2];
    match m {
        1 => {
            let g = u[0].norm_squared();
            ginv[0][0] = 1.0 / g;
            beta[0] = -u[0].dot(&r0) / g;
        }
        2 => {
            let (a, b, c) = (u[0].dot(&u[0]), u[0].dot(&u[1]), u[1].dot(&u[1]));
            let det = a * c - b * b;
            ginv = [[c / det, -b / det], [-b / det, a / det]];
            let (q0, q1) = (u[0].dot(&r0), u[1].dot(&r0));
            beta = [
                -(ginv[0][0] * q0 + ginv[0][1] * q1),
                -(ginv[1][0] * q0 + ginv[1][1] * q1),
            ];
        }
        _ => {}
    }
    let mut c = c0;
    for k in 0..m {
        for a in 0..4 {
            c[a] += beta[k] * s[k][a];
        }
    }
    let r = r0 + u[0] * beta[0] + u[1] * beta[1];
    Envelope {
        c,
        r,
        u,
        m,
        s,
        ginv,
    }
}

/// ∂s/∂xₐ = 2 cₐ r.
fn envelope_gradient(e: &Envelope) -> SVector<f64, 12> {
    let mut gradient = SVector::<f64, 12>::zeros();
    for a in 0..4 {
        for i in 0..3 {
            gradient[3 * a + i] = 2.0 * e.c[a] * e.r[i];
        }
    }
    gradient
}

/// The squared distance of type `ty` (closed form) and its hand-coded
/// gradient, without the Hessian (what a gradient-only request needs).
pub fn squared_distance_gradient(
    ty: DistanceType,
    x: &[Vector3<f64>; 4],
) -> (f64, SVector<f64, 12>) {
    (squared_distance(ty, x), envelope_gradient(&envelope(ty, x)))
}

/// The hand-coded derivatives of the squared distance of type `ty` (the
/// envelope formula of the [module docs](self)).
pub fn squared_distance_kernel(ty: DistanceType, x: &[Vector3<f64>; 4]) -> SquaredDistanceKernel {
    let e = envelope(ty, x);
    let (c, m, ginv) = (e.c, e.m, e.ginv);
    // The value by the closed form (what `energy` and AD see; ‖r‖² agrees
    // to round-off).
    let value = squared_distance(ty, x);
    let gradient = envelope_gradient(&e);
    let mut hessian = SMatrix::<f64, 12, 12>::zeros();
    for a in 0..4 {
        for b in 0..4 {
            let v = 2.0 * c[a] * c[b];
            for i in 0..3 {
                hessian[(3 * a + i, 3 * b + i)] = v;
            }
        }
    }
    // H −= B (2G)⁻¹ Bᵀ.
    let bmat = envelope_b(&e);
    if m > 0 {
        let mut w = SMatrix::<f64, 12, 2>::zeros();
        for k in 0..m {
            for l in 0..m {
                let f = 0.5 * ginv[k][l];
                for row in 0..12 {
                    w[(row, k)] += bmat[(row, l)] * f;
                }
            }
        }
        for col in 0..12 {
            for row in 0..12 {
                let mut v = 0.0;
                for k in 0..m {
                    v += w[(row, k)] * bmat[(col, k)];
                }
                hessian[(row, col)] -= v;
            }
        }
    }
    let (basis, _) = envelope_basis(&e, &bmat);
    SquaredDistanceKernel {
        value,
        gradient,
        hessian,
        basis,
    }
}

/// B: 12 × m, B[(3a+i), k] = 2 (sᵏₐ rᵢ + cₐ uₖᵢ) (= f_xβ).
fn envelope_b(e: &Envelope) -> SMatrix<f64, 12, 2> {
    let mut bmat = SMatrix::<f64, 12, 2>::zeros();
    for k in 0..e.m {
        for a in 0..4 {
            for i in 0..3 {
                bmat[(3 * a + i, k)] = 2.0 * (e.s[k][a] * e.r[i] + e.c[a] * e.u[k][i]);
            }
        }
    }
    bmat
}

/// Orthonormal basis of span{ĉ ⊗ eᵢ} ⊕ span{B columns} (nonzero columns
/// first) and its rank.
fn envelope_basis(e: &Envelope, bmat: &SMatrix<f64, 12, 2>) -> (SMatrix<f64, 12, 5>, usize) {
    let c = e.c;
    let mut basis = SMatrix::<f64, 12, 5>::zeros();
    let cn = (c[0] * c[0] + c[1] * c[1] + c[2] * c[2] + c[3] * c[3]).sqrt();
    for i in 0..3 {
        for a in 0..4 {
            basis[(3 * a + i, i)] = c[a] / cn;
        }
    }
    let mut next = 3;
    for k in 0..e.m {
        let mut v = bmat.column(k).into_owned();
        let scale = v.norm();
        for _ in 0..2 {
            for j in 0..next {
                let q = basis.column(j);
                let p = q.dot(&v);
                v -= q * p;
            }
        }
        let len = v.norm();
        if len > 1e-10 * scale && len > 0.0 {
            basis.set_column(next, &(v / len));
            next += 1;
        }
    }
    (basis, next)
}

/// The squared distance with its gradient and Hessian expressed in the
/// orthonormal subspace basis Q of [`SquaredDistanceKernel::basis`]:
/// ∇s = Q g_Q and ∇²s = Q H_Q Qᵀ, without forming the 12 × 12 Hessian.
/// In these coordinates H_Q = 2‖c‖² diag(1, 1, 1, 0, 0) − ½ Y G⁻¹ Yᵀ with
/// Y = QᵀB (the envelope formula of the [module docs](self)), so a barrier
/// b(s) has the Hessian Q (b″ g_Q g_Qᵀ + b′ H_Q) Qᵀ and is projected in
/// ≤ 5 dimensions at the cost of a few 12-vector dot products.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SubspaceKernel {
    /// s = d².
    pub value: f64,
    /// ∂s/∂x (x₀.x, x₀.y, …, x₃.z).
    pub gradient: SVector<f64, 12>,
    /// Orthonormal columns Q (the first [`rank`](Self::rank) ones; the
    /// others are zero).
    pub basis: SMatrix<f64, 12, 5>,
    /// The number of nonzero columns of Q (3 + the number of closest-point
    /// parameters, fewer only for degenerate input).
    pub rank: usize,
    /// g_Q = Qᵀ∇s.
    pub gradient_coords: SVector<f64, 5>,
    /// H_Q = Qᵀ∇²s Q.
    pub hessian_coords: SMatrix<f64, 5, 5>,
}

/// The [`SubspaceKernel`] of the squared distance of type `ty`.
pub fn squared_distance_subspace(ty: DistanceType, x: &[Vector3<f64>; 4]) -> SubspaceKernel {
    let e = envelope(ty, x);
    let value = squared_distance(ty, x);
    let gradient = envelope_gradient(&e);
    let bmat = envelope_b(&e);
    let (basis, rank) = envelope_basis(&e, &bmat);
    let cc: f64 = e.c.iter().map(|v| v * v).sum();
    let mut hq = SMatrix::<f64, 5, 5>::zeros();
    for i in 0..3 {
        hq[(i, i)] = 2.0 * cc;
    }
    if e.m > 0 {
        let y: SMatrix<f64, 5, 2> = basis.transpose() * bmat;
        for j in 0..5 {
            for i in 0..5 {
                let mut v = 0.0;
                for k in 0..e.m {
                    for l in 0..e.m {
                        v += y[(i, k)] * e.ginv[k][l] * y[(j, l)];
                    }
                }
                hq[(i, j)] -= 0.5 * v;
            }
        }
    }
    SubspaceKernel {
        value,
        gradient,
        basis,
        rank,
        gradient_coords: basis.transpose() * gradient,
        hessian_coords: hq,
    }
}

/// Squared point–triangle distance (classified), in f64.
pub fn point_triangle_squared_distance(x: &[Vector3<f64>; 4]) -> f64 {
    squared_distance(point_triangle_type(x), x)
}

/// Squared edge–edge distance (classified), in f64.
pub fn edge_edge_squared_distance(x: &[Vector3<f64>; 4]) -> f64 {
    squared_distance(edge_edge_type(x), x)
}
