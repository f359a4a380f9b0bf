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

use super::grid::{Node, HALO};
use super::particles::Particle;
use nalgebra::{Matrix3, Vector3};

/// The quadratic B-spline weights of the three nodes of each axis for a
/// point at offset `fx` ∈ [0.5, 1.5) cells from the stencil's lowest node.
#[inline]
pub fn weights(fx: &Vector3<f64>) -> [[f64; 3]; 3] {
    [0, 1, 2].map(|a| {
        let f = fx[a];
        [
            0.5 * (1.5 - f) * (1.5 - f),
            0.75 - (f - 1.0) * (f - 1.0),
            0.5 * (f - 0.5) * (f - 0.5),
        ]
    })
}

/// Adds particle `p` (stencil base at `local` within the footprint buffer,
/// offset `fx` in cells) to `buf`: mass w m and momentum
/// w (m v + A (xᵢ − xₚ)), A = m C − Δt V (4/Δx²) τ, τ the Kirchhoff stress.
#[inline]
pub(crate) fn scatter(
    buf: &mut [Node],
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
    let col = [0, 1, 2].map(|a| affine.column(a) * dx);
    for i in 0..3 {
        let qi = q + col[0] * i as f64;
        for j in 0..3 {
            let qij = qi + col[1] * j as f64;
            let wij = w[0][i] * w[1][j];
            let row = ((local[0] + i) * HALO + local[1] + j) * HALO + local[2];
            for k in 0..3 {
                let m = qij + col[2] * k as f64;
                let wk = wij * w[2][k];
                let n = &mut buf[row + k];
                n[0] += wk * p.mass;
                n[1] += wk * m[0];
                n[2] += wk * m[1];
                n[3] += wk * m[2];
            }
        }
    }
}

/// The APIC gather at a particle with stencil base `base` and offset `fx`:
/// v = Σ wᵢ vᵢ and C = (4/Δx²) Σ wᵢ vᵢ (xᵢ − xₚ)ᵀ, reading node `base +
/// (i, j, k)` of `nodes` at `offset(base, (i, j, k))`.
#[inline]
pub(crate) fn gather(
    nodes: &[Node],
    index: [[usize; 3]; 3],
    fx: &Vector3<f64>,
    dx: f64,
) -> (Vector3<f64>, Matrix3<f64>) {
    let w = weights(fx);
    let mut v = Vector3::zeros();
    // s[a] = Σ wᵢ vᵢ iₐ: then Σ wᵢ vᵢ (i − fx)ₐ = s[a] − fxₐ v.
    let mut s = [Vector3::zeros(); 3];
    for i in 0..3 {
        for j in 0..3 {
            let wij = w[0][i] * w[1][j];
            let row = index[0][i] + index[1][j];
            let mut vij = Vector3::zeros();
            let mut sk = Vector3::zeros();
            for k in 0..3 {
                let n = &nodes[row + index[2][k]];
                let wv = Vector3::new(n[1], n[2], n[3]) * (wij * w[2][k]);
                vij += wv;
                sk += wv * k as f64;
            }
            v += vij;
            s[0] += vij * i as f64;
            s[1] += vij * j as f64;
            s[2] += sk;
        }
    }
    let scale = 4.0 / dx;
    let c = Matrix3::from_columns(&[
        (s[0] - v * fx[0]) * scale,
        (s[1] - v * fx[1]) * scale,
        (s[2] - v * fx[2]) * scale,
    ]);
    (v, c)
}
