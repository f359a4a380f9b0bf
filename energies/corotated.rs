//! Corotated elasticity.

use crate::prelude::*;

/// Corotated elasticity (the lecture's form), with the polar decomposition
/// F = R S:
///
/// ψ = μ‖S − I‖²_F + λ/2 tr²(S − I),  P = 2μ(F − R) + λ tr(S − I) R,
/// δP = 2μ(δF − δR) + λ tr(RᵀδF) R + λ tr(S − I) δR,
///
/// with δR from [`polar_rotation_derivative`]. The AD path differentiates
/// through the Newton polar iteration ([`polar_rotation`]). The polar factor
/// needs det F ≠ 0: at an exactly singular F, ψ = +∞ (zero derivatives).
/// The polar factor is scale-safe (R(cF) = R(F)), so F = 10¹⁰⁰ I or
/// 10⁻²⁰⁰ I give their finite ψ; beyond f64, ψ = +∞ with zero derivatives.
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
/// character skinning with contact and collisions" (SIGGRAPH 2011); for the
/// inversion-resisting variant, Stomakhin et al., "Energetically consistent
/// invertible elasticity" (SCA 2012).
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

impl EnergyDensity for Corotated {
    fn psi<T: Real, const D: usize>(&self, f: &SMatrix<T, D, D>) -> T {
        let Some((r, s)) = polar(f) else {
            return T::from(f64::INFINITY);
        };
        let tr = s.trace() - D as f64;
        let psi = norm_squared(&(f - r)) * self.lame.mu + tr * tr * (0.5 * self.lame.lambda);
        overflow_to_infinity(psi, || finite_entries(f))
    }

    /// One call for what elements need, from the closed forms below
    /// (sharing their intermediate results). Inlined: it only dispatches,
    /// so a caller asking for P alone (MPM) never writes the tangent.
    #[inline(always)]
    fn evaluate<const D: usize, const DD: usize>(
        &self,
        f: &SMatrix<f64, D, D>,
        need: Need,
    ) -> DensityEvaluation<D, DD> {
        let mut e: DensityEvaluation<D, DD> = Evaluation::value_only(f64::INFINITY);
        match need {
            Need::Energy => e.value = self.psi(f),
            Need::Gradient => (e.value, e.gradient) = self.closed_psi_stress(f),
            Need::Hessian(projection) => {
                e.value = self.closed_psi_stress_tangent_into(f, &mut e.gradient, &mut e.hessian);
                self.closed_projection_in_place(f, &mut e.hessian, projection);
            }
        }
        e
    }
}

/// The closed forms behind `evaluate`.
impl Corotated {
    /// ψ and P sharing one polar decomposition; +∞ with P = 0 where either
    /// leaves f64.
    fn closed_psi_stress<const D: usize>(
        &self,
        f: &SMatrix<f64, D, D>,
    ) -> (f64, SMatrix<f64, D, D>) {
        let Some((r, s)) = polar(f) else {
            return (f64::INFINITY, SMatrix::zeros());
        };
        let mut p = self.stress_from_polar(f, &r, &s);
        let psi = overflow_to_inadmissible(
            self.psi_from_polar(f, &r, &s),
            &mut [p.as_mut_slice()],
            || finite_entries(f),
        );
        (psi, p)
    }

    /// ψ, P and ∂P/∂F sharing one polar decomposition; +∞ with zero
    /// derivatives where any of them leaves f64.
    fn closed_psi_stress_tangent_into<const D: usize, const DD: usize>(
        &self,
        f: &SMatrix<f64, D, D>,
        p: &mut SMatrix<f64, D, D>,
        a: &mut SMatrix<f64, DD, DD>,
    ) -> f64 {
        let Some((r, s)) = polar(f) else {
            return f64::INFINITY;
        };
        *p = self.stress_from_polar(f, &r, &s);
        *a = self.tangent_from_polar(&r, &s);
        overflow_to_inadmissible(
            self.psi_from_polar(f, &r, &s),
            &mut [p.as_mut_slice(), a.as_mut_slice()],
            || finite_entries(f),
        )
    }

    /// Analytic eigensystem on σ ≥ 0 (the orthogonal polar factor), with
    /// ψᵢ = 2μ(σᵢ − 1) + λ(Σσ − 3): shear 2μ, rotation
    /// 2μ + (2λ(Σσ − 3) − 4μ)/(σᵢ + σⱼ), scaling 2μ δᵢⱼ + λ.
    fn closed_projection_in_place<const D: usize, const DD: usize>(
        &self,
        f: &SMatrix<f64, D, D>,
        hessian: &mut SMatrix<f64, DD, DD>,
        projection: Projection,
    ) {
        if inverse(f).is_none() {
            hessian.fill(0.0);
            return;
        }
        let Lame { mu, lambda, .. } = self.lame;
        project_isotropic_in_place(f, hessian, projection, false, |s| {
            let tr = s.sum() - 3.0;
            StretchHessian {
                scaling: Matrix3::from_fn(|a, b| if a == b { 2.0 * mu + lambda } else { lambda }),
                shear: [2.0 * mu; 3],
                rotation: [(0, 1), (0, 2), (1, 2)]
                    .map(|(a, b)| 2.0 * mu + (2.0 * lambda * tr - 4.0 * mu) / (s[a] + s[b])),
            }
        });
        overflow_to_inadmissible(0.0, &mut [hessian.as_mut_slice()], || finite_entries(f));
    }
}

impl Corotated {
    /// ψ from the polar factors, exactly as [`EnergyDensity::psi`] for f64.
    fn psi_from_polar<const D: usize>(
        &self,
        f: &SMatrix<f64, D, D>,
        r: &SMatrix<f64, D, D>,
        s: &SMatrix<f64, D, D>,
    ) -> f64 {
        let tr = s.trace() - D as f64;
        let psi = norm_squared(&(f - r)) * self.lame.mu + tr * tr * (0.5 * self.lame.lambda);
        overflow_to_infinity(psi, || finite_entries(f))
    }

    /// P = 2μ(F − R) + λ tr(S − I) R.
    fn stress_from_polar<const D: usize>(
        &self,
        f: &SMatrix<f64, D, D>,
        r: &SMatrix<f64, D, D>,
        s: &SMatrix<f64, D, D>,
    ) -> SMatrix<f64, D, D> {
        (f - r) * (2.0 * self.lame.mu) + r * (self.lame.lambda * (s.trace() - D as f64))
    }

    /// δP = 2μ(δF − δR) + λ tr(RᵀδF) R + λ tr(S − I) δR, column by column.
    fn tangent_from_polar<const D: usize, const DD: usize>(
        &self,
        r: &SMatrix<f64, D, D>,
        s: &SMatrix<f64, D, D>,
    ) -> SMatrix<f64, DD, DD> {
        let Lame { mu, lambda, .. } = self.lame;
        let tr = s.trace() - D as f64;
        tangent_from_directional(|df| {
            let dr = polar_rotation_derivative(r, s, df);
            (df - dr) * (2.0 * mu) + r * (lambda * ddot(r, df)) + dr * (lambda * tr)
        })
    }
}
