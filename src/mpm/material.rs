//! Particle materials: an [`EnergyDensity`] (any: built-in, hand-coded or
//! ψ-only through AD) with an optional [`Plasticity`], behind one
//! object-safe trait so that several materials share one grid.
//!
//! # Why boxed trait objects and not an enum
//!
//! [`EnergyDensity`] is generic over the scalar type, so it is not object
//! safe and an enum could only list built-ins. MPM needs P(F) alone, so
//! [`Material`] wraps any ψ and exposes the few `f64` methods the step
//! calls through [`ParticleMaterial`]. The stepper keeps a list of boxed
//! materials and a `u32` index per particle. The cost is one indirect call
//! per particle per substep in the P2G (the stress) and one in the G2P (the
//! plastic projection). Those are a few nanoseconds each, while the stress
//! itself (an inverse and a logarithm for Neo-Hookean) and the 27-node
//! scatter take a few hundred. The benches measure the whole step.

use super::plasticity::{Elastic, Plasticity};
use crate::density::{EnergyDensity, EnergyDensityExt};
use crate::error::{Error, Result};
use nalgebra::{Matrix3, SMatrix, Vector3};

/// What the MPM step needs from a particle's material, in `f64`.
pub trait ParticleMaterial: Send + Sync {
    /// The Kirchhoff stress τ = h P(F) Fᵀ for elastic gradient `f` and
    /// plastic state `state` (h the plastic hardening).
    fn kirchhoff(&self, f: &Matrix3<f64>, state: f64) -> Matrix3<f64>;

    /// Replaces the trial gradient `f` by its elastic part and updates the
    /// plastic state.
    fn project(&self, f: &mut Matrix3<f64>, state: &mut f64);

    /// The longitudinal (P-wave) modulus at rest, hardened by the plastic
    /// state: c² = modulus / ρ for the CFL bound.
    fn wave_modulus(&self, state: f64) -> f64;

    /// The plastic state of a freshly seeded particle.
    fn initial_state(&self) -> f64;
}

/// A material point's material: a ψ and its plasticity.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Material<M, P = Elastic> {
    density: M,
    plasticity: P,
    modulus: f64,
}

impl<M: EnergyDensity> Material<M, Elastic> {
    /// An elastic material with energy density `density`.
    ///
    /// # Errors
    /// As [`Material::new`].
    pub fn elastic(density: M) -> Result<Self> {
        Self::new(density, Elastic)
    }
}

impl<M: EnergyDensity, P: Plasticity> Material<M, P> {
    /// `density` with `plasticity`. The wave modulus for the CFL bound is the
    /// largest eigenvalue of the rest acoustic tensor Qᵢₖ(n) = Aᵢⱼₖₗ nⱼ nₗ
    /// (A = ∂P/∂F at F = I, from the material's own tangent) over the 13
    /// lattice directions n (axes, face and body diagonals): λ + 2μ for an
    /// isotropic ψ.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] (`"wave modulus"`) when that modulus is
    /// not finite and > 0 (a ψ with no stiffness at rest: set one with
    /// [`with_wave_modulus`](Self::with_wave_modulus)).
    pub fn new(density: M, plasticity: P) -> Result<Self> {
        let a: SMatrix<f64, 9, 9> = density.tangent::<3, 9>(&Matrix3::identity());
        let mut modulus: f64 = 0.0;
        for d in lattice_directions() {
            let n = d.normalize();
            let q = Matrix3::from_fn(|i, k| {
                let mut s = 0.0;
                for j in 0..3 {
                    for l in 0..3 {
                        s += a[(i + 3 * j, k + 3 * l)] * n[j] * n[l];
                    }
                }
                s
            });
            let q = (q + q.transpose()) * 0.5;
            let top = q.symmetric_eigenvalues().max();
            modulus = if top.is_nan() {
                f64::NAN
            } else {
                modulus.max(top)
            };
        }
        Self {
            density,
            plasticity,
            modulus: 0.0,
        }
        .with_wave_modulus(modulus)
    }

    /// The same material with the CFL wave modulus set to `modulus` (for a
    /// ψ whose rest stiffness underestimates its wave speed).
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] unless `modulus` is finite and > 0.
    pub fn with_wave_modulus(mut self, modulus: f64) -> Result<Self> {
        if !(modulus.is_finite() && modulus > 0.0) {
            return Err(Error::InvalidParameter {
                name: "wave modulus",
                value: modulus,
                reason: "the material's rest P-wave modulus must be finite and > 0",
            });
        }
        self.modulus = modulus;
        Ok(self)
    }

    /// The energy density.
    pub fn density(&self) -> &M {
        &self.density
    }

    /// The plasticity model.
    pub fn plasticity(&self) -> &P {
        &self.plasticity
    }
}

fn lattice_directions() -> impl Iterator<Item = Vector3<f64>> {
    let mut dirs = Vec::with_capacity(13);
    for i in -1i32..=1 {
        for j in -1i32..=1 {
            for k in -1i32..=1 {
                // One of each ± pair: the first nonzero coordinate positive.
                let first = [i, j, k].into_iter().find(|&c| c != 0);
                if first == Some(1) {
                    dirs.push(Vector3::new(i as f64, j as f64, k as f64));
                }
            }
        }
    }
    dirs.into_iter()
}

impl<M: EnergyDensity, P: Plasticity> ParticleMaterial for Material<M, P> {
    #[inline]
    fn kirchhoff(&self, f: &Matrix3<f64>, state: f64) -> Matrix3<f64> {
        let p = self.density.first_piola::<3>(f);
        p * f.transpose() * self.plasticity.hardening(state)
    }

    #[inline]
    fn project(&self, f: &mut Matrix3<f64>, state: &mut f64) {
        *f = self.plasticity.project(f, state);
    }

    fn wave_modulus(&self, state: f64) -> f64 {
        self.modulus * self.plasticity.hardening(state)
    }

    fn initial_state(&self) -> f64 {
        self.plasticity.initial_state()
    }
}
