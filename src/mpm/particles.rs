//! Material points: the state MLS-MPM carries from step to step.

use nalgebra::{Matrix3, Vector3};

/// One material point.
///
/// Read through [`Mpm::particles`](super::Mpm::particles); written by
/// seeding, by the validated setters of [`Mpm`](super::Mpm) and by the step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Particle {
    /// Position x.
    pub x: Vector3<f64>,
    /// Velocity v.
    pub v: Vector3<f64>,
    /// The APIC affine velocity matrix C (≈ ∇v), so that the particle's
    /// velocity field is v + C (y − x).
    pub c: Matrix3<f64>,
    /// The (elastic) deformation gradient F.
    pub f: Matrix3<f64>,
    /// Mass m = ρ V.
    pub mass: f64,
    /// Rest volume V.
    pub volume: f64,
    /// The plastic state of the material's [`Plasticity`](super::Plasticity)
    /// (the plastic volume ratio Jₚ for snow; unused by elastic materials).
    pub plastic: f64,
    /// Index of the particle's material in [`Mpm::materials`](super::Mpm).
    pub material: u32,
}

impl Particle {
    /// A particle at rest (F = I, C = 0) at `x`.
    pub fn at_rest(x: Vector3<f64>, mass: f64, volume: f64, material: u32, plastic: f64) -> Self {
        Self {
            x,
            v: Vector3::zeros(),
            c: Matrix3::zeros(),
            f: Matrix3::identity(),
            mass,
            volume,
            plastic,
            material,
        }
    }

    /// The particle's momentum m v.
    pub fn momentum(&self) -> Vector3<f64> {
        self.v * self.mass
    }

    /// The particle's angular momentum about the origin, with the APIC
    /// affine part for quadratic B-splines on spacing `dx`:
    /// m (x × v) + m ε : (C D)ᵀ, D = dx²/4 I (Jiang et al. 2015, eq. 17).
    pub fn angular_momentum(&self, dx: f64) -> Vector3<f64> {
        let d = 0.25 * dx * dx;
        let c = &self.c;
        let spin = Vector3::new(
            c[(2, 1)] - c[(1, 2)],
            c[(0, 2)] - c[(2, 0)],
            c[(1, 0)] - c[(0, 1)],
        );
        (self.x.cross(&self.v) + spin * d) * self.mass
    }
}
