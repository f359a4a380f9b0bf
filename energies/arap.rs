//! As-rigid-as-possible.

use crate::prelude::*;

/// As-rigid-as-possible energy, with the polar decomposition F = R S:
///
/// ψ = μ‖F − R‖²_F,  P = 2μ(F − R),  δP = 2μ(δF − δR).
///
/// Penalizes only the distance to the nearest rotation (no volume term:
/// λ plays no role). The polar factor needs det F ≠ 0: at an exactly singular
/// F, ψ = +∞ (zero derivatives). The polar factor is scale-safe, so
/// F = 10¹⁰⁰ I gives its finite ψ; beyond f64, ψ = +∞ with zero derivatives.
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

impl EnergyDensity for Arap {
    fn psi<T: Real, const D: usize>(&self, f: &SMatrix<T, D, D>) -> T {
        match polar_rotation(f) {
            Some(r) => overflow_to_infinity(norm_squared(&(f - r)) * self.mu, || finite_entries(f)),
            None => T::from(f64::INFINITY),
        }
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
impl Arap {
    /// ψ and P sharing one polar decomposition (+∞ with P = 0 where
    /// either leaves f64).
    fn closed_psi_stress<const D: usize>(
        &self,
        f: &SMatrix<f64, D, D>,
    ) -> (f64, SMatrix<f64, D, D>) {
        let Some(r) = polar_rotation(f) else {
            return (f64::INFINITY, SMatrix::zeros());
        };
        let d = f - r;
        let mut p = d * (2.0 * self.mu);
        let psi =
            overflow_to_inadmissible(norm_squared(&d) * self.mu, &mut [p.as_mut_slice()], || {
                finite_entries(f)
            });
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
        let d = f - r;
        *p = d * (2.0 * self.mu);
        *a = self.tangent_from_polar(&r, &s);
        overflow_to_inadmissible(
            norm_squared(&d) * self.mu,
            &mut [p.as_mut_slice(), a.as_mut_slice()],
            || finite_entries(f),
        )
    }

    /// Analytic eigensystem on σ ≥ 0, with ψᵢ = 2μ(σᵢ − 1): shear 2μ,
    /// rotation 2μ(1 − 2/(σᵢ + σⱼ)), scaling 2μ I (Smith et al. 2019, §5).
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
        let two_mu = 2.0 * self.mu;
        project_isotropic_in_place(f, hessian, projection, false, |s| StretchHessian {
            scaling: Matrix3::identity() * two_mu,
            shear: [two_mu; 3],
            rotation: [(0, 1), (0, 2), (1, 2)].map(|(a, b)| two_mu * (1.0 - 2.0 / (s[a] + s[b]))),
        });
        overflow_to_inadmissible(0.0, &mut [hessian.as_mut_slice()], || finite_entries(f));
    }
}

impl Arap {
    /// δP = 2μ(δF − δR), column by column.
    fn tangent_from_polar<const D: usize, const DD: usize>(
        &self,
        r: &SMatrix<f64, D, D>,
        s: &SMatrix<f64, D, D>,
    ) -> SMatrix<f64, DD, DD> {
        let two_mu = 2.0 * self.mu;
        tangent_from_directional(|df| (df - polar_rotation_derivative(r, s, df)) * two_mu)
    }
}
