//! Linear (small-strain) elasticity.

use crate::prelude::*;

/// Linear elasticity on the Cauchy strain ε = ½(F + Fᵀ) − I:
///
/// ψ(F) = μ ε:ε + λ/2 tr²(ε),  P = 2μ ε + λ tr(ε) I,
/// ∂P_ij/∂F_kl = μ(δᵢₖδⱼₗ + δᵢₗδⱼₖ) + λ δᵢⱼδₖₗ (constant).
///
/// Not rotation invariant: only valid for small displacements. Where ψ or
/// P overflows f64, ψ = +∞ and the derivatives are zero, as for every model.
/// Reference: the lecture *Physics Based Animation* ("Linear Cauchy" strain); any continuum
/// mechanics text, e.g. Sifakis & Barbič, *FEM Simulation of 3D Deformable
/// Solids* (SIGGRAPH course, 2012), §3.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LinearElastic {
    lame: Lame,
}

impl LinearElastic {
    /// The model with Lamé parameters `lame`.
    pub fn new(lame: Lame) -> Self {
        Self { lame }
    }
}

impl EnergyDensity for LinearElastic {
    fn psi<T: Real, const D: usize>(&self, f: &SMatrix<T, D, D>) -> T {
        let eps = cauchy_strain(f);
        let tr = eps.trace();
        let psi = norm_squared(&eps) * self.lame.mu + tr * tr * (0.5 * self.lame.lambda);
        overflow_to_infinity(psi, || finite_entries(f))
    }

    /// One call for what elements need, from the closed forms below
    /// (sharing their intermediate results).
    fn evaluate<const D: usize, const DD: usize>(
        &self,
        f: &SMatrix<f64, D, D>,
        need: Need,
    ) -> DensityEvaluation<D, DD> {
        match need {
            Need::Energy => Evaluation::value_only(self.psi(f)),
            Need::Gradient => {
                let (psi, p) = self.closed_psi_stress(f);
                Evaluation::with_gradient(psi, p)
            }
            Need::Hessian(projection) => {
                let (value, gradient, _) = self.closed_psi_stress_tangent::<D, DD>(f);
                // Only admissible states are projected (ψ = +∞ or NaN: zero).
                let hessian = if value.is_finite() {
                    self.closed_projection::<D, DD>(projection)
                } else {
                    SMatrix::zeros()
                };
                Evaluation {
                    value,
                    gradient,
                    hessian,
                }
            }
        }
    }
}

/// The closed forms behind `evaluate`.
impl LinearElastic {
    /// P without the overflow guard (the callers apply it with ψ).
    fn stress_unguarded<const D: usize>(&self, f: &SMatrix<f64, D, D>) -> SMatrix<f64, D, D> {
        let eps = cauchy_strain(f);
        eps * (2.0 * self.lame.mu) + SMatrix::identity() * (self.lame.lambda * eps.trace())
    }

    /// ψ and P (+∞ with P = 0 where either leaves f64).
    fn closed_psi_stress<const D: usize>(
        &self,
        f: &SMatrix<f64, D, D>,
    ) -> (f64, SMatrix<f64, D, D>) {
        let mut p = self.stress_unguarded(f);
        let psi =
            overflow_to_inadmissible(self.psi(f), &mut [p.as_mut_slice()], || finite_entries(f));
        (psi, p)
    }

    /// ψ and the closed-form P and tangent below, bundled; +∞ with zero
    /// derivatives where ψ or P leaves f64.
    fn closed_psi_stress_tangent<const D: usize, const DD: usize>(
        &self,
        f: &SMatrix<f64, D, D>,
    ) -> (f64, SMatrix<f64, D, D>, SMatrix<f64, DD, DD>) {
        let (mut p, mut a) = (self.stress_unguarded(f), self.constant_tangent::<D, DD>());
        let psi = overflow_to_inadmissible(
            self.psi(f),
            &mut [p.as_mut_slice(), a.as_mut_slice()],
            || finite_entries(f),
        );
        (psi, p, a)
    }

    /// The constant tangent's eigensystem in closed form: 2μ on symmetric
    /// deviatoric matrices (P_dev = (𝕀 + 𝕋)/2 − vec(I)vec(I)ᵀ/D), 0 on skew
    /// ones (P_skew = (𝕀 − 𝕋)/2), Dλ + 2μ on vec(I)/√D (P_vol), 𝕋 the
    /// transpose map: the projection is f(2μ) P_dev + f(0) P_skew + f(Dλ + 2μ) P_vol.
    /// The same at every F (the caller zeroes it where ψ is not finite).
    fn closed_projection<const D: usize, const DD: usize>(
        &self,
        projection: Projection,
    ) -> SMatrix<f64, DD, DD> {
        let Lame { mu, lambda, .. } = self.lame;
        let d = D as f64;
        let (dev, skew, vol) = (
            projection.apply(2.0 * mu),
            projection.apply(0.0),
            projection.apply(d * lambda + 2.0 * mu),
        );
        let id = SMatrix::<f64, D, D>::identity();
        let mut a = vec_outer::<D, DD>(&id, &id) * ((vol - dev) / d);
        for j in 0..D {
            for i in 0..D {
                let (ij, ji) = (vec_index::<D>(i, j), vec_index::<D>(j, i));
                a[(ij, ij)] += 0.5 * (dev + skew);
                a[(ij, ji)] += 0.5 * (dev - skew);
            }
        }
        a
    }
}

impl LinearElastic {
    /// μ(δᵢₖδⱼₗ + δᵢₗδⱼₖ) + λ δᵢⱼδₖₗ.
    fn constant_tangent<const D: usize, const DD: usize>(&self) -> SMatrix<f64, DD, DD> {
        let Lame { mu, lambda, .. } = self.lame;
        let id = SMatrix::<f64, D, D>::identity();
        let mut a = vec_outer::<D, DD>(&id, &id) * lambda;
        for j in 0..D {
            for i in 0..D {
                a[(vec_index::<D>(i, j), vec_index::<D>(i, j))] += mu;
                a[(vec_index::<D>(i, j), vec_index::<D>(j, i))] += mu;
            }
        }
        a
    }
}
