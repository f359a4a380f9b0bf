//! Built-in energies rewritten as `IsotropicDensity`s (the same ψ as
//! `energies::NeoHookean` and `energies::StVK`), and the linear-elastic
//! tangent they must reduce to at rest; shared by tests/suite/isotropic.rs,
//! tests/suite/materials.rs and the `ad` and `elements` benches (mounted with
//! `#[path]`).
#![allow(dead_code)]

use ergon::prelude::*;

/// The lecture's Neo-Hookean, μ/2 (I₁ − D) − μ ln J + λ/2 ln² J, +∞ for J ≤ 0.
#[derive(Clone, Copy)]
pub struct NeoHookeanInv(pub Lame);

impl IsotropicDensity for NeoHookeanInv {
    fn psi_invariants<T: Real>(&self, inv: &Invariants<T>) -> T {
        let Lame { mu, lambda, .. } = self.0;
        if inv.j <= 0.0 {
            return T::from(f64::INFINITY);
        }
        let ln_j = inv.j.ln();
        (inv.i1 - inv.dim as f64) * (0.5 * mu) - ln_j * mu + ln_j * ln_j * (0.5 * lambda)
    }
}

/// StVK in invariants: tr E = (I₁ − D)/2, E:E = ¼(I₁² − 2I₂ − 2I₁ + D).
/// Exercises ∂I₂/∂F and ∂²I₂/∂F².
#[derive(Clone, Copy)]
pub struct StVKInv(pub Lame);

impl IsotropicDensity for StVKInv {
    fn psi_invariants<T: Real>(&self, inv: &Invariants<T>) -> T {
        let Lame { mu, lambda, .. } = self.0;
        let d = inv.dim as f64;
        let tr_e = (inv.i1 - d) * 0.5;
        let e_e = (inv.i1 * inv.i1 - inv.i2 * 2.0 - inv.i1 * 2.0 + d) * 0.25;
        e_e * mu + tr_e * tr_e * (0.5 * lambda)
    }
}

/// λ δᵢⱼδₖₗ + μ(δᵢₖδⱼₗ + δᵢₗδⱼₖ) in column-major `vec` order.
pub fn linear_tangent<const D: usize, const DD: usize>(
    mu: f64,
    lambda: f64,
) -> SMatrix<f64, DD, DD> {
    let delta = |a: usize, b: usize| if a == b { 1.0 } else { 0.0 };
    SMatrix::from_fn(|r, c| {
        let (i, j, k, l) = (r % D, r / D, c % D, c / D);
        lambda * delta(i, j) * delta(k, l)
            + mu * (delta(i, k) * delta(j, l) + delta(i, l) * delta(j, k))
    })
}
