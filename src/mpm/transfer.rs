//! Quadratic B-spline weights and the MLS-MPM / APIC transfer kernels of
//! one particle: its scatter into a block footprint (P2G) and its gather
//! from the grid (G2P).
//!
//! References: Hu, Fang, Ge, Qu, Zhu, Pradhana, Jiang, "A Moving Least
//! Squares Material Point Method with Displacement Discontinuity and
//! Two-Way Rigid Body Coupling" (SIGGRAPH 2018), for the fused force and
//! momentum scatter with C as the velocity gradient; Jiang, Schroeder,
//! Selle, Teran, Stomakhin, "The Affine Particle-In-Cell Method" (SIGGRAPH
//! 2015), for the affine transfers and D = Δx²/4 I.

use super::grid::{Node, BLOCK, HALO, HALO3};
use super::particles::Particle;
use nalgebra::{Matrix3, Vector3};

/// The quadratic B-spline weights of the three nodes of each axis for a
/// point at offset `fx` ∈ [0.5, 1.5) cells from the stencil's lowest node.
#[inline]
pub fn weights(fx: &Vector3<f64>) -> [[f64; 3]; 3] {
    // Plain loops, not `array::map`: in the transfer kernels the closures'
    // calls were not always inlined.
    let mut w = [[0.0; 3]; 3];
    for (wa, &f) in w.iter_mut().zip(fx.iter()) {
        *wa = [
            0.5 * (1.5 - f) * (1.5 - f),
            0.75 - (f - 1.0) * (f - 1.0),
            0.5 * (f - 0.5) * (f - 0.5),
        ];
    }
    w
}

/// `a + s b` on the four lanes of a node.
#[inline(always)]
fn axpy(a: &Node, s: f64, b: &Node) -> Node {
    [
        a[0] + s * b[0],
        a[1] + s * b[1],
        a[2] + s * b[2],
        a[3] + s * b[3],
    ]
}

/// Adds particle `p` (stencil base at `local` within the footprint buffer,
/// offset `fx` in cells) to `buf`: mass w m and momentum
/// w (m v + A (xᵢ − xₚ)), A = m C − Δt V (4/Δx²) τ, τ the Kirchhoff stress.
///
/// Mass and momentum travel together as the four lanes of a node: node
/// (i, j, k) receives w_ijk (t + i c₀ + j c₁ + k c₂), with t = (m, m v −
/// A fx Δx) and c_a = (0, Δx A[:, a]), built up one axis at a time.
// Not inlined: compiled alone, the kernel's 27 node updates unroll into
// straight-line vector code (inlined into the P2G loop they did not).
#[inline(never)]
pub(crate) fn scatter(
    buf: &mut [Node; HALO3],
    local: [usize; 3],
    fx: &Vector3<f64>,
    p: &Particle,
    tau: &Matrix3<f64>,
    dt: f64,
    dx: f64,
) {
    let w = weights(fx);
    let inv_dx = 1.0 / dx;
    let affine = p.c * p.mass - tau * (dt * p.volume * 4.0 * inv_dx * inv_dx);
    // A (xᵢ − xₚ) = A (i − fx) Δx, split by axis: q + Σₐ iₐ Δx A[:, a].
    let q = p.v * p.mass - affine * fx * dx;
    let t: Node = [p.mass, q[0], q[1], q[2]];
    let mut col = [[0.0; 4]; 3];
    for (a, ca) in col.iter_mut().enumerate() {
        *ca = [
            0.0,
            affine[(0, a)] * dx,
            affine[(1, a)] * dx,
            affine[(2, a)] * dx,
        ];
    }
    // A stencil base lies in its block: local < BLOCK (so every index below
    // is < HALO, and the compiler can drop the bounds checks).
    let mut l = [0; 3];
    for (la, &x) in l.iter_mut().zip(&local) {
        *la = x.min(BLOCK - 1);
    }
    let mut ti = t;
    for i in 0..3 {
        let mut tij = ti;
        for j in 0..3 {
            let wij = w[0][i] * w[1][j];
            let row = ((l[0] + i) * HALO + l[1] + j) * HALO + l[2];
            let cells = &mut buf[row..row + 3];
            let mut tijk = tij;
            for (k, n) in cells.iter_mut().enumerate() {
                *n = axpy(n, wij * w[2][k], &tijk);
                tijk = axpy(&tijk, 1.0, &col[2]);
            }
            tij = axpy(&tij, 1.0, &col[1]);
        }
        ti = axpy(&ti, 1.0, &col[0]);
    }
}

/// The APIC gather at a particle with stencil base `base` and offset `fx`:
/// v = Σ wᵢ vᵢ and C = (4/Δx²) Σ wᵢ vᵢ (xᵢ − xₚ)ᵀ, reading node `base +
/// (i, j, k)` of `nodes` at `index[0][i] + index[1][j] + index[2][k]`.
#[inline(never)]
pub(crate) fn gather(
    nodes: &[Node],
    index: [[usize; 3]; 3],
    fx: &Vector3<f64>,
    dx: f64,
) -> (Vector3<f64>, Matrix3<f64>) {
    let w = weights(fx);
    // Lanes 1..4 of a node are its velocity (lane 0, the mass, rides along
    // unused). v = Σ wᵢ vᵢ, and s[a] = Σ wᵢ vᵢ iₐ: then Σ wᵢ vᵢ (i − fx)ₐ =
    // s[a] − fxₐ v.
    let mut v = [0.0; 4];
    let mut s = [[0.0; 4]; 3];
    for i in 0..3 {
        let mut vi = [0.0; 4];
        let mut si = [[0.0; 4]; 2];
        for j in 0..3 {
            let row = index[0][i] + index[1][j];
            let (n0, n1, n2) = (
                &nodes[row + index[2][0]],
                &nodes[row + index[2][1]],
                &nodes[row + index[2][2]],
            );
            // Σ_k w_k v_k and Σ_k k w_k v_k over the row.
            let a1 = axpy(&[0.0; 4], w[2][1], n1);
            let a2 = axpy(&[0.0; 4], w[2][2], n2);
            let vj = axpy(&axpy(&a1, w[2][0], n0), 1.0, &a2);
            let sj = axpy(&a1, 2.0, &a2);
            vi = axpy(&vi, w[1][j], &vj);
            si[0] = axpy(&si[0], w[1][j] * j as f64, &vj);
            si[1] = axpy(&si[1], w[1][j], &sj);
        }
        v = axpy(&v, w[0][i], &vi);
        s[0] = axpy(&s[0], w[0][i] * i as f64, &vi);
        s[1] = axpy(&s[1], w[0][i], &si[0]);
        s[2] = axpy(&s[2], w[0][i], &si[1]);
    }
    let scale = 4.0 / dx;
    let c = Matrix3::from_fn(|r, a| (s[a][r + 1] - v[r + 1] * fx[a]) * scale);
    (Vector3::new(v[1], v[2], v[3]), c)
}
