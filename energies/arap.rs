//! As-rigid-as-possible.

use crate::prelude::*;

/// As-rigid-as-possible energy, with the polar decomposition F = R S:
///
/// ψ = μ‖F − R‖²_F = μ Σᵢ (σᵢ − 1)²,  P = 2μ(F − R),
///
/// with σᵢ ≥ 0 the singular values of F. Penalizes only the distance to
/// the nearest rotation (no volume term: λ plays no role). Written as a
/// [`StretchDensity`] in the unsigned stretches ([`Stretches::Unsigned`]):
/// P = U diag(ψ̂ᵢ) Vᵀ, and the tangent and its projection come from the
/// analytic eigensystem (shear 2μ, rotation 2μ(1 − 2/(σᵢ + σⱼ)), scaling
/// 2μ I; Smith, De Goes, Kim 2019, §5) around one SVD. AD over F
/// ([`crate::ad`], [`crate::check`]) differentiates ψ through the Newton
/// polar iteration ([`polar_rotation`]) instead: an independent path, exact
/// at repeated singular values too.
///
/// The polar factor needs det F ≠ 0, and P jumps across det F = 0: at an
/// exactly singular F, ψ = +∞ (zero derivatives). The SVD is scale-safe, so
/// F = 10¹⁰⁰ I gives its finite ψ; beyond f64, ψ = +∞ with zero
/// derivatives.
///
/// Reference: Sorkine & Alexa, "As-rigid-as-possible surface modeling"
/// (SGP 2007); Smith, de Goes, Kim, "Analytic eigensystems for isotropic
/// distortion energies" (TOG 2019), §5.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Arap {
    mu: f64,
}

impl Arap {
    /// The model with shear modulus `lame.mu` (λ is ignored).
    pub fn new(lame: Lame) -> Self {
        Self { mu: lame.mu }
    }
}

impl StretchDensity for Arap {
    const STRETCHES: Stretches = Stretches::Unsigned;

    #[inline]
    fn psi_stretches<T: Real, const D: usize>(&self, s: &SVector<T, D>) -> T {
        // Sorted by magnitude: the last stretch is 0 exactly at singular F.
        if s[D - 1].re() == 0.0 {
            return T::from(f64::INFINITY);
        }
        s.iter()
            .fold(T::zero(), |acc, &x| acc + (x - 1.0) * (x - 1.0))
            * self.mu
    }
}

impl EnergyDensity for Arap {
    /// ψ from the stretches for plain numbers, through the polar
    /// decomposition for AD (the type's documentation).
    fn psi<T: Real, const D: usize>(&self, f: &SMatrix<T, D, D>) -> T {
        if T::NDERIV == 0 {
            return stretch::psi(self, f);
        }
        match polar_rotation(f) {
            Some(r) => overflow_to_infinity(norm_squared(&(f - r)) * self.mu, || finite_entries(f)),
            None => T::from(f64::INFINITY),
        }
    }

    /// The stretch kernels ([`crate::stretch`]). Inlined: it only
    /// dispatches, so a caller asking for P alone (MPM) never writes the
    /// tangent.
    #[inline(always)]
    fn evaluate<const D: usize, const DD: usize>(
        &self,
        f: &SMatrix<f64, D, D>,
        need: Need,
    ) -> DensityEvaluation<D, DD> {
        stretch::evaluate(self, f, need)
    }
}
