//! The scene of Taichi 1.7.4's `mpm3d` example (issue 14) and its fluid,
//! ψ = k/2 (J − 1)² written as a user writes it. Shared by the `mpm` bench
//! (8k and 64k particles) and `tests/mpm.rs` (a 16³ dam break), mounted with
//! `#[path]`.
#![allow(dead_code)]

use ergon::mpm::{Condition, Grid, Mpm, ParticleMaterial, Walls};
use ergon::prelude::*;

/// ψ = k/2 (J − 1)²: a weakly compressible fluid (no shear stiffness).
pub struct WeaklyCompressible {
    /// Bulk modulus k.
    pub k: f64,
}

impl EnergyDensity for WeaklyCompressible {
    fn psi<T: Real, const D: usize>(&self, f: &SMatrix<T, D, D>) -> T {
        let j = det(f) - 1.0;
        j * j * (0.5 * self.k)
    }
}

/// `n_grid³` nodes on the unit cube, separating walls, gravity 9.8 along
/// −y, and `n_grid³ / 4` particles of `material` at rest, uniform in
/// [0.15, 0.55]³ (a fixed xorshift), ρ = 1.
pub fn mpm3d(material: impl ParticleMaterial + 'static, n_grid: usize) -> Mpm {
    let dx = 1.0 / n_grid as f64;
    let mut mpm = Mpm::new(Grid::new(Vector3::zeros(), dx, [n_grid; 3]).expect("grid"));
    mpm.set_walls(Walls::all(Condition::Separating))
        .expect("walls");
    mpm.set_gravity(Vector3::new(0.0, -9.8, 0.0))
        .expect("gravity");
    let m = mpm.add_material(material);
    let n = n_grid.pow(3) / 4;
    let mut state = 0x9e37_79b9_7f4a_7c15u64;
    let mut uniform = || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        (state >> 11) as f64 / (1u64 << 53) as f64
    };
    let points: Vec<_> = (0..n)
        .map(|_| Vector3::new(uniform(), uniform(), uniform()) * 0.4 + Vector3::repeat(0.15))
        .collect();
    // Volume of one particle: the box over the particle count.
    mpm.seed_points(m, &points, 0.4f64.powi(3) / n as f64, 1.0)
        .expect("seed");
    mpm
}
