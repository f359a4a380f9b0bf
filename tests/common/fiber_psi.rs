//! A fiber-reinforced Neo-Hookean written as a new user writes it: ψ(F)
//! only, every derivative from AD. Shared by the `elements` bench (per
//! Tet4) and the `newton` bench (the whole implicit step, issue 10's
//! whole-step target), mounted with `#[path]`.
#![allow(dead_code)]

use ergon::prelude::*;

/// The lecture's Neo-Hookean plus a Holzapfel-type fiber term
/// k₁/(2k₂)(exp(k₂(I₄ − 1)²) − 1) in I₄ = a·Ca for I₄ > 1 (fibers carry no
/// compression), written as ψ(F) only.
#[derive(Debug, Clone, Copy)]
pub struct FiberPsi {
    /// Lamé parameters of the Neo-Hookean matrix.
    pub lame: Lame,
    /// Unit fiber direction in the rest configuration.
    pub a: Vector3<f64>,
    /// Fiber stiffness k₁ (Pa).
    pub k1: f64,
    /// Fiber exponent k₂ (dimensionless).
    pub k2: f64,
}

impl FiberPsi {
    /// ψ with I₄ from `i4` (called only where J > 0); the fiber term for
    /// I₄ > 1 only (`tension_only`) or for every I₄.
    fn psi_with<T: Real, const D: usize>(
        &self,
        f: &SMatrix<T, D, D>,
        tension_only: bool,
        i4: impl FnOnce() -> T,
    ) -> T {
        let j = det(f);
        if j <= 0.0 {
            return T::from(f64::INFINITY);
        }
        let Lame { mu, lambda, .. } = self.lame;
        let ln_j = j.ln();
        let nh =
            (first_invariant(f) - D as f64) * (0.5 * mu) - ln_j * mu + ln_j * ln_j * (0.5 * lambda);
        let i4 = i4();
        if tension_only && i4 <= 1.0 {
            return nh;
        }
        let e = i4 - 1.0;
        nh + ((e * e * self.k2).exp() - 1.0) * (0.5 * self.k1 / self.k2)
    }
}

impl FiberPsi {
    /// F a, then I₄ = |F a|², written out.
    fn i4_written_out<T: Real, const D: usize>(&self, f: &SMatrix<T, D, D>) -> T {
        let fa: [T; D] =
            std::array::from_fn(|i| (0..D).fold(T::zero(), |s, k| s + f[(i, k)] * self.a[k]));
        fa.iter().fold(T::zero(), |s, v| s + *v * *v)
    }
}

impl EnergyDensity for FiberPsi {
    fn psi<T: Real, const D: usize>(&self, f: &SMatrix<T, D, D>) -> T {
        self.psi_with(f, true, || self.i4_written_out(f))
    }
}

/// The same material with I₄ from the prelude's `fourth_invariant` (one
/// operation with closed-form derivatives on the AD tape) instead of
/// written out.
#[derive(Debug, Clone, Copy)]
pub struct FiberPsiI4(pub FiberPsi);

impl EnergyDensity for FiberPsiI4 {
    fn psi<T: Real, const D: usize>(&self, f: &SMatrix<T, D, D>) -> T {
        self.0.psi_with(f, true, || fourth_invariant(f, &self.0.a))
    }
}

/// The same material without the switch: the fiber term for every I₄, so
/// that fibers resist compression too and ψ is smooth (C∞) across I₄ = 1.
/// Not a model anyone should use for tissue; it isolates what the switch
/// costs Newton (`benches/newton.rs`, `psi_fiber_smooth`).
#[derive(Debug, Clone, Copy)]
pub struct FiberPsiSmooth(pub FiberPsi);

impl EnergyDensity for FiberPsiSmooth {
    fn psi<T: Real, const D: usize>(&self, f: &SMatrix<T, D, D>) -> T {
        self.0.psi_with(f, false, || self.0.i4_written_out(f))
    }
}
