//! Corotated elasticity.

use crate::prelude::*;

/// Corotated elasticity (the lecture's form), with the polar decomposition
/// F = R S:
///
/// ψ = μ‖S − I‖²_F + λ/2 tr²(S − I) = μ Σᵢ (σᵢ − 1)² + λ/2 (Σᵢ σᵢ − D)²,
/// P = 2μ(F − R) + λ tr(S − I) R,
///
/// with σᵢ ≥ 0 the singular values of F, the eigenvalues of S. Written as a
/// [`StretchDensity`] in those unsigned stretches ([`Stretches::Unsigned`]):
/// P = U diag(ψ̂ᵢ) Vᵀ, and the tangent and its projection come from the
/// analytic eigensystem (shear 2μ, rotation
/// 2μ + (2λ(Σσ − D) − 4μ)/(σᵢ + σⱼ), scaling 2μ δᵢⱼ + λ; Smith, De Goes,
/// Kim 2019) around one SVD, with no polar iteration and no 9 × 9
/// eigen-solve. AD over F ([`crate::ad`], [`crate::check`]) differentiates
/// ψ through the Newton polar iteration ([`polar`]) instead: an independent
/// path, exact at repeated singular values too.
///
/// The polar factor needs det F ≠ 0, and P jumps across det F = 0 (R flips
/// from a rotation to a reflection): at an exactly singular F, ψ = +∞ (zero
/// derivatives). The SVD is scale-safe, so F = 10¹⁰⁰ I or 10⁻²⁰⁰ I give
/// their finite ψ; beyond f64, ψ = +∞ with zero derivatives.
///
/// Inversion: for det F < 0, R is the orthogonal polar factor (det R = −1, a
/// reflection) and S stays positive definite. ψ is then smooth on all of
/// det F ≠ 0, but a mirrored element costs what the unmirrored one does (ψ
/// of F = diag(−1, 1, 1) is 0): this model does not push inverted elements
/// back. The "fixed" variant of Stomakhin et al. (rotation R = UVᵀ with
/// det R = +1 and signed singular values) does resist inversion, at the price
/// of a tangent that is singular where two signed singular values sum to 0;
/// ergon does not ship it. For simulations that invert, use
/// [`StableNeoHookean`](super::StableNeoHookean).
///
/// Reference: the lecture *Physics Based Animation*; McAdams et al., "Efficient elasticity for
/// character skinning with contact and collisions" (SIGGRAPH 2011); Smith,
/// De Goes, Kim, "Analytic Eigensystems for Isotropic Distortion Energies"
/// (TOG 2019); for the inversion-resisting variant, Stomakhin et al.,
/// "Energetically consistent invertible elasticity" (SCA 2012).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Corotated {
    lame: Lame,
}

impl Corotated {
    /// The model with Lamé parameters `lame`.
    pub fn new(lame: Lame) -> Self {
        Self { lame }
    }
}

impl StretchDensity for Corotated {
    const STRETCHES: Stretches = Stretches::Unsigned;

    #[inline]
    fn psi_stretches<T: Real, const D: usize>(&self, s: &SVector<T, D>) -> T {
        // Sorted by magnitude: the last stretch is 0 exactly at singular F.
        if s[D - 1].re() == 0.0 {
            return T::from(f64::INFINITY);
        }
        let tr = s.iter().fold(T::from(-(D as f64)), |acc, &x| acc + x);
        let shear = s
            .iter()
            .fold(T::zero(), |acc, &x| acc + (x - 1.0) * (x - 1.0));
        shear * self.lame.mu + tr * tr * (0.5 * self.lame.lambda)
    }
}

impl EnergyDensity for Corotated {
    /// ψ from the stretches for plain numbers, through the polar
    /// decomposition for AD (the type's documentation).
    fn psi<T: Real, const D: usize>(&self, f: &SMatrix<T, D, D>) -> T {
        if T::NDERIV == 0 {
            return stretch::psi(self, f);
        }
        let Some((r, s)) = polar(f) else {
            return T::from(f64::INFINITY);
        };
        let tr = s.trace() - D as f64;
        let psi = norm_squared(&(f - r)) * self.lame.mu + tr * tr * (0.5 * self.lame.lambda);
        overflow_to_infinity(psi, || finite_entries(f))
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
