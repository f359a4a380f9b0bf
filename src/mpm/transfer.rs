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

use super::grid::{BLOCK, HALO, HALO3, Node};
use super::particles::Particle;
#[cfg(target_arch = "x86_64")]
use crate::linalg::has_avx2;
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
///
/// Runs the AVX2 build of the same code where the CPU has AVX2 (see
/// [`avx2`]): the same operations in the same order, so the same bits.
#[inline]
pub(crate) fn scatter(
    buf: &mut [Node; HALO3],
    local: [usize; 3],
    fx: &Vector3<f64>,
    p: &Particle,
    tau: &Matrix3<f64>,
    dt: f64,
    dx: f64,
) {
    #[cfg(target_arch = "x86_64")]
    if has_avx2() {
        // SAFETY: `has_avx2()` checked at run time that this CPU has AVX2.
        return unsafe { avx2_kernels::scatter(buf, local, fx, p, tau, dt, dx) };
    }
    scatter_kernel(buf, local, fx, p, tau, dt, dx);
}

/// The body of [`scatter`], compiled into each of its builds.
#[inline(always)]
fn scatter_kernel(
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
///
/// Runs the AVX2 build where the CPU has AVX2, as [`scatter`] does.
#[inline]
pub(crate) fn gather(
    nodes: &[Node],
    index: [[usize; 3]; 3],
    fx: &Vector3<f64>,
    dx: f64,
) -> (Vector3<f64>, Matrix3<f64>) {
    let w = weights(fx);
    #[cfg(target_arch = "x86_64")]
    let [v, s0, s1, s2] = if has_avx2() {
        // SAFETY: `has_avx2()` checked at run time that this CPU has AVX2.
        unsafe { avx2_kernels::gather(nodes, index, &w) }
    } else {
        gather_kernel(nodes, index, &w)
    };
    #[cfg(not(target_arch = "x86_64"))]
    let [v, s0, s1, s2] = gather_kernel(nodes, index, &w);
    let s = [s0, s1, s2];
    let scale = 4.0 / dx;
    let c = Matrix3::from_fn(|r, a| (s[a][r + 1] - v[r + 1] * fx[a]) * scale);
    (Vector3::new(v[1], v[2], v[3]), c)
}

/// The body of [`gather`], compiled into each of its builds: the weighted
/// sums v = Σ wᵢ nᵢ and s[a] = Σ wᵢ nᵢ iₐ over the 27 nodes, on all four
/// lanes (the mass lane too: returned whole, the four lanes stay one
/// vector in the AVX2 build).
#[inline(always)]
fn gather_kernel(nodes: &[Node], index: [[usize; 3]; 3], w: &[[f64; 3]; 3]) -> [Node; 4] {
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
    [v, s[0], s[1], s[2]]
}

// The kernels run their AVX2 build where the CPU has it
// (`crate::linalg::has_avx2`): a node's four lanes are one 256-bit register
// there, against two on the x86-64 baseline (SSE2) that a default build
// targets.

/// The kernels compiled with AVX2 enabled.
#[cfg(target_arch = "x86_64")]
mod avx2_kernels {
    use super::*;

    #[target_feature(enable = "avx2")]
    pub(super) fn scatter(
        buf: &mut [Node; HALO3],
        local: [usize; 3],
        fx: &Vector3<f64>,
        p: &Particle,
        tau: &Matrix3<f64>,
        dt: f64,
        dx: f64,
    ) {
        scatter_kernel(buf, local, fx, p, tau, dt, dx);
    }

    #[target_feature(enable = "avx2")]
    pub(super) fn gather(nodes: &[Node], index: [[usize; 3]; 3], w: &[[f64; 3]; 3]) -> [Node; 4] {
        gather_kernel(nodes, index, w)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A particle and a footprint filled with varied values.
    fn sample(seed: u64) -> (Particle, Matrix3<f64>, Vector3<f64>, Vec<Node>) {
        let mut state = seed | 1;
        let mut next = || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            (state >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        };
        let mut p = Particle::at_rest(Vector3::zeros(), 1.0 + next(), 0.3 + next().abs(), 0, 1.0);
        p.v = Vector3::new(next(), next(), next());
        p.c = Matrix3::from_fn(|_, _| next());
        let tau = Matrix3::from_fn(|_, _| 100.0 * next());
        let fx = Vector3::new(1.0 + next(), 1.0 + next(), 1.0 + next());
        let nodes = (0..HALO3)
            .map(|_| [next(), next(), next(), next()])
            .collect();
        (p, tau, fx, nodes)
    }

    #[test]
    fn every_build_of_the_kernels_gives_the_same_bits() {
        #[cfg(target_arch = "x86_64")]
        if has_avx2() {
            for seed in 1..50u64 {
                let (p, tau, fx, nodes) = sample(seed);
                let local = [
                    (seed % 4) as usize,
                    (seed / 4 % 4) as usize,
                    (seed / 16 % 4) as usize,
                ];
                let mut a: [Node; HALO3] = nodes.clone().try_into().unwrap();
                let mut b = a;
                scatter_kernel(&mut a, local, &fx, &p, &tau, 1e-3, 0.05);
                // SAFETY: AVX2 checked above.
                unsafe { avx2_kernels::scatter(&mut b, local, &fx, &p, &tau, 1e-3, 0.05) };
                assert!(
                    a.iter()
                        .flatten()
                        .zip(b.iter().flatten())
                        .all(|(x, y)| x.to_bits() == y.to_bits())
                );
                assert_ne!(a, <[Node; HALO3]>::try_from(nodes.clone()).unwrap());
                // A gather over the footprint as a 6³ grid.
                let index = [0, 1, 2]
                    .map(|ax| [0, 1, 2].map(|t| (local[ax] + t) * [HALO * HALO, HALO, 1][ax]));
                let w = weights(&fx);
                let g = gather_kernel(&nodes, index, &w);
                // SAFETY: AVX2 checked above.
                let h = unsafe { avx2_kernels::gather(&nodes, index, &w) };
                assert!(
                    g.iter()
                        .flatten()
                        .zip(h.iter().flatten())
                        .all(|(x, y)| x.to_bits() == y.to_bits())
                );
            }
        }
    }

    #[test]
    fn the_gather_reproduces_an_affine_velocity_field() {
        // Nodes carrying v(y) = v₀ + G y: APIC recovers v(xₚ) and C = G
        // exactly (quadratic B-splines reproduce affine fields).
        let dx = 0.1;
        let v0 = Vector3::new(0.3, -0.2, 0.1);
        let g = Matrix3::new(0.5, -1.0, 0.2, 0.3, 0.1, -0.4, 0.0, 0.7, -0.2);
        let mut nodes = vec![[0.0; 4]; HALO3];
        for i in 0..HALO {
            for j in 0..HALO {
                for k in 0..HALO {
                    let y = Vector3::new(i as f64, j as f64, k as f64) * dx;
                    let v = v0 + g * y;
                    nodes[(i * HALO + j) * HALO + k] = [1.0, v[0], v[1], v[2]];
                }
            }
        }
        let base = [1usize, 2, 0];
        let fx = Vector3::new(0.7, 1.2, 1.45);
        let index =
            [0, 1, 2].map(|ax| [0, 1, 2].map(|t| (base[ax] + t) * [HALO * HALO, HALO, 1][ax]));
        let (v, c) = gather(&nodes, index, &fx, dx);
        let xp = (Vector3::new(base[0] as f64, base[1] as f64, base[2] as f64) + fx) * dx;
        assert!((v - (v0 + g * xp)).norm() < 1e-14, "{v}");
        assert!((c - g).norm() < 1e-12, "{c}");
    }
}
