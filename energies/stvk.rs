//! Saint-Venant–Kirchhoff.

use crate::prelude::*;

/// Saint-Venant–Kirchhoff on the Green strain E = ½(FᵀF − I):
///
/// ψ(F) = μ E:E + λ/2 tr²(E),  P = F S with S = 2μE + λ tr(E) I,
/// ∂P_ij/∂F_kl = δᵢₖ S_lj + μ(F_il F_kj + (FFᵀ)ᵢₖ δⱼₗ) + λ F_ij F_kl.
///
/// Rotation invariant but softens and collapses under strong compression.
/// Beyond f64 (E:E overflowing, or a stress or tangent entry past 10³⁰⁸)
/// ψ = +∞ with zero derivatives, never NaN.
/// Reference: the lecture *Physics Based Animation*; Sifakis & Barbič (2012), §3.3.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StVK {
    lame: Lame,
}

impl StVK {
    /// The model with Lamé parameters `lame`.
    pub fn new(lame: Lame) -> Self {
        Self { lame }
    }

    fn second_piola<const D: usize>(&self, f: &SMatrix<f64, D, D>) -> SMatrix<f64, D, D> {
        let e = green_strain(f);
        e * (2.0 * self.lame.mu) + SMatrix::identity() * (self.lame.lambda * e.trace())
    }

    /// The closed-form ∂P/∂F given S (unguarded).
    fn tangent_from_stress<const D: usize, const DD: usize>(
        &self,
        f: &SMatrix<f64, D, D>,
        s: &SMatrix<f64, D, D>,
    ) -> SMatrix<f64, DD, DD> {
        let Lame { mu, lambda, .. } = self.lame;
        let b = f * f.transpose();
        let mut a = vec_outer::<D, DD>(f, f) * lambda;
        for l in 0..D {
            for k in 0..D {
                let col = vec_index::<D>(k, l);
                for j in 0..D {
                    for i in 0..D {
                        let mut v = mu * f[(i, l)] * f[(k, j)];
                        if i == k {
                            v += s[(l, j)];
                        }
                        if j == l {
                            v += mu * b[(i, k)];
                        }
                        a[(vec_index::<D>(i, j), col)] += v;
                    }
                }
            }
        }
        a
    }
}

impl EnergyDensity for StVK {
    fn psi<T: Real, const D: usize>(&self, f: &SMatrix<T, D, D>) -> T {
        let e = green_strain(f);
        let tr = e.trace();
        let psi = norm_squared(&e) * self.lame.mu + tr * tr * (0.5 * self.lame.lambda);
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
            Need::Gradient => (e.value, e.gradient) = (self.psi(f), self.closed_stress(f)),
            Need::Hessian(projection) => {
                e.value = self.closed_psi_stress_tangent_into(f, &mut e.gradient, &mut e.hessian);
                // Only admissible states are projected (ψ = +∞ or NaN: zero).
                if e.value.is_finite() {
                    self.closed_projection_in_place(f, &mut e.hessian, projection);
                } else {
                    e.hessian.fill(0.0);
                }
            }
        }
        e
    }
}

/// The closed forms behind `evaluate`.
impl StVK {
    fn closed_stress<const D: usize>(&self, f: &SMatrix<f64, D, D>) -> SMatrix<f64, D, D> {
        let mut p = f * self.second_piola(f);
        overflow_to_inadmissible(self.psi(f), &mut [p.as_mut_slice()], || finite_entries(f));
        p
    }

    /// ψ and the closed-form P and tangent below, bundled; +∞ with zero
    /// derivatives where any of them leaves f64.
    fn closed_psi_stress_tangent_into<const D: usize, const DD: usize>(
        &self,
        f: &SMatrix<f64, D, D>,
        p: &mut SMatrix<f64, D, D>,
        a: &mut SMatrix<f64, DD, DD>,
    ) -> f64 {
        let s = self.second_piola(f);
        *p = f * s;
        *a = self.tangent_from_stress(f, &s);
        overflow_to_inadmissible(
            self.psi(f),
            &mut [p.as_mut_slice(), a.as_mut_slice()],
            || finite_entries(f),
        )
    }

    /// Analytic eigensystem with ψ̂ = μ/4 Σ(σᵢ² − 1)² + λ/8 (Σσ² − 3)²:
    /// shear μ(σᵢ² + σᵢσⱼ + σⱼ² − 1) + λ/2 (I₁ − 3), rotation
    /// μ(σᵢ² − σᵢσⱼ + σⱼ² − 1) + λ/2 (I₁ − 3), scaling
    /// δᵢⱼ(μ(3σᵢ² − 1) + λ/2 (I₁ − 3)) + λσᵢσⱼ.
    /// For admissible F (finite ψ) only.
    fn closed_projection_in_place<const D: usize, const DD: usize>(
        &self,
        f: &SMatrix<f64, D, D>,
        hessian: &mut SMatrix<f64, DD, DD>,
        projection: Projection,
    ) {
        let Lame { mu, lambda, .. } = self.lame;
        project_isotropic_in_place(f, hessian, projection, false, |s| {
            let t = 0.5 * lambda * (s.norm_squared() - 3.0);
            StretchHessian {
                scaling: Matrix3::from_fn(|a, b| {
                    let v = lambda * s[a] * s[b];
                    if a == b {
                        v + mu * (3.0 * s[a] * s[a] - 1.0) + t
                    } else {
                        v
                    }
                }),
                shear: [(0, 1), (0, 2), (1, 2)]
                    .map(|(a, b)| mu * (s[a] * s[a] + s[a] * s[b] + s[b] * s[b] - 1.0) + t),
                rotation: [(0, 1), (0, 2), (1, 2)]
                    .map(|(a, b)| mu * (s[a] * s[a] - s[a] * s[b] + s[b] * s[b] - 1.0) + t),
            }
        });
        overflow_to_inadmissible(0.0, &mut [hessian.as_mut_slice()], || finite_entries(f));
    }
}
