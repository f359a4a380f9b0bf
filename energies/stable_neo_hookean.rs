//! Stable Neo-Hookean (Smith, de Goes, Kim 2018).

use crate::prelude::*;

/// Stable Neo-Hookean, smooth and finite under inversion:
///
/// ψ = μ'/2 (I₁ − D) + λ'/2 (J − α)² − μ'/2 ln(I₁ + 1) − ψ₀,  α = 1 + D μ' / ((D + 1) λ'),
///
/// so that P(I) = 0; the constant ψ₀ = λ'/2 (1 − α)² − μ'/2 ln(D + 1) makes
/// ψ(I) = 0 (it changes no derivative). The parameters (μ', λ') are mapped from the Lamé
/// parameters of the linear model so that the tangent at F = I equals linear
/// elasticity's: μ' = (D+1)/D μ and λ' = λ + μ'(D+2)(D−1)/(D+1)² (in 3D,
/// μ' = 4μ/3, λ' = λ + 5μ/6, as in the paper). Then
/// P = μ'(1 − 1/(I₁+1)) F + λ'(J − α) cof F and
/// ∂P/∂F = μ'(1 − 1/(I₁+1)) 𝕀 + 2μ'/(I₁+1)² F⊗F + λ' cof F ⊗ cof F + λ'(J − α) ∂²J/∂F².
///
/// Beyond f64 (I₁ or (J − α)² overflowing, or a stress or tangent entry
/// past 10³⁰⁸) ψ = +∞ with zero derivatives, never NaN.
///
/// Reference: Smith, de Goes, Kim, "Stable Neo-Hookean Flesh Simulation"
/// (TOG 37(2), 2018), eq. (14) and §3.4.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StableNeoHookean {
    lame: Lame,
}

impl StableNeoHookean {
    /// The model matching the linear Lamé parameters `lame` at rest.
    ///
    /// Errors with [`Error::InvalidParameter`] when μ is not finite and
    /// positive, or when the mapped λ' is not positive in 2D or 3D. In 2D,
    /// λ' = λ + 2μ/3 (the stricter; 3D: λ' = λ + 5μ/6), so this rejects
    /// exactly λ + 2μ/3 ≤ 0, a non-positive bulk modulus. Parameters from
    /// [`Lame::from_young_poisson`] always pass: there
    /// λ + 2μ/3 = 2μ(1 + ν) / (3(1 − 2ν)) > 0 for every ν ∈ (−1, ½).
    pub fn new(lame: Lame) -> Result<Self> {
        if !(lame.mu.is_finite() && lame.mu > 0.0) {
            return Err(Error::InvalidParameter {
                name: "mu",
                value: lame.mu,
                reason: "shear modulus must be finite and > 0",
            });
        }
        let m = Self { lame };
        for d in [2usize, 3] {
            let (_, lambda) = m.parameters(d);
            // Written as a negated `>` so that NaN is rejected too.
            if !(lambda.is_finite() && lambda > 0.0) {
                return Err(Error::InvalidParameter {
                    name: "lambda",
                    value: lame.lambda,
                    reason: "Stable Neo-Hookean needs lambda + mu (D+2)(D-1)/(D(D+1)) > 0",
                });
            }
        }
        Ok(m)
    }

    /// (μ', λ') in dimension `d`.
    fn parameters(&self, d: usize) -> (f64, f64) {
        let d = d as f64;
        let mu = (d + 1.0) / d * self.lame.mu;
        (
            mu,
            self.lame.lambda + mu * (d + 2.0) * (d - 1.0) / ((d + 1.0) * (d + 1.0)),
        )
    }

    fn alpha(d: usize, mu: f64, lambda: f64) -> f64 {
        1.0 + d as f64 * mu / ((d as f64 + 1.0) * lambda)
    }
}

impl EnergyDensity for StableNeoHookean {
    fn psi<T: Real, const D: usize>(&self, f: &SMatrix<T, D, D>) -> T {
        let (mu, lambda) = self.parameters(D);
        let i1 = first_invariant(f);
        let alpha = Self::alpha(D, mu, lambda);
        let dj = det(f) - alpha;
        let psi0 = 0.5 * lambda * (1.0 - alpha) * (1.0 - alpha) - 0.5 * mu * (D as f64 + 1.0).ln();
        let psi = (i1 - D as f64) * (0.5 * mu) + dj * dj * (0.5 * lambda)
            - (i1 + 1.0).ln() * (0.5 * mu)
            - psi0;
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
                // Only admissible states are projected (ψ = +∞ or NaN: zero).
                if e.value.is_finite() {
                    if !self.clears_floor(f, projection) {
                        self.closed_projection_in_place(f, &mut e.hessian, projection);
                    }
                } else {
                    e.hessian.fill(0.0);
                }
            }
        }
        e
    }
}

/// The closed forms behind `evaluate`.
impl StableNeoHookean {
    /// P without the overflow guard (the callers apply it with ψ).
    fn stress_unguarded<const D: usize>(&self, f: &SMatrix<f64, D, D>) -> SMatrix<f64, D, D> {
        let (mu, lambda) = self.parameters(D);
        let i1 = first_invariant(f);
        let dj = det(f) - Self::alpha(D, mu, lambda);
        f * (mu * (1.0 - 1.0 / (i1 + 1.0))) + cofactor(f) * (lambda * dj)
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
    /// derivatives where any of them leaves f64.
    fn closed_psi_stress_tangent_into<const D: usize, const DD: usize>(
        &self,
        f: &SMatrix<f64, D, D>,
        p: &mut SMatrix<f64, D, D>,
        a: &mut SMatrix<f64, DD, DD>,
    ) -> f64 {
        *p = self.stress_unguarded(f);
        *a = self.tangent_unguarded(f);
        overflow_to_inadmissible(
            self.psi(f),
            &mut [p.as_mut_slice(), a.as_mut_slice()],
            || finite_entries(f),
        )
    }

    /// `true` when the tangent at `f` (3D, admissible) is shown above the
    /// projection's floor without singular values or a 9 × 9 elimination:
    /// ψ is a ψ̂(I₁, J) with ψ̂₁ = μ'/2 (1 − 1/(I₁+1)), ψ̂₁₁ = μ'/(2(I₁+1)²),
    /// ψ̂_J = λ'(J − α), ψ̂_JJ = λ', ψ̂₁_J = 0, so the invariant family's
    /// test applies ([`I1JDerivatives::tangent_above`]). `true` implies the
    /// LDLᵀ test of [`project_isotropic_in_place`] passes, so the tangent
    /// returned unchanged is the one it returns; `false` leaves the
    /// decision to it.
    fn clears_floor<const D: usize>(&self, f: &SMatrix<f64, D, D>, projection: Projection) -> bool {
        if D != 3 || projection == Projection::None {
            return false;
        }
        let f = Matrix3::from_column_slice(f.as_slice());
        let (mu, lambda) = self.parameters(3);
        let inv = Invariants::of(&f);
        let q = 1.0 / (inv.i1 + 1.0);
        I1JDerivatives {
            invariants: inv,
            d1: 0.5 * mu * (1.0 - q),
            dj: lambda * (inv.j - Self::alpha(3, mu, lambda)),
            d11: 0.5 * mu * q * q,
            d1j: 0.0,
            djj: lambda,
        }
        .tangent_above(&f, projection.floor())
    }

    /// Analytic eigensystem on the rotation-variant SVD (σ₂ < 0 when
    /// inverted), with c = μ'(1 − 1/(I₁ + 1)), Jᵢ = ∂J/∂σᵢ: shear
    /// c − λ'(J − α)σₖ, rotation c + λ'(J − α)σₖ (k the third index),
    /// scaling c δᵢⱼ + 2μ'σᵢσⱼ/(I₁+1)² + λ'JᵢJⱼ + (1 − δᵢⱼ) λ'(J − α)σₖ.
    /// For admissible F (finite ψ) only.
    fn closed_projection_in_place<const D: usize, const DD: usize>(
        &self,
        f: &SMatrix<f64, D, D>,
        hessian: &mut SMatrix<f64, DD, DD>,
        projection: Projection,
    ) {
        let (mu, lambda) = self.parameters(D);
        let alpha = Self::alpha(D, mu, lambda);
        project_isotropic_in_place(f, hessian, projection, true, |s| {
            let i1 = s.norm_squared();
            let j = s[0] * s[1] * s[2];
            let c = mu * (1.0 - 1.0 / (i1 + 1.0));
            let dj = lambda * (j - alpha);
            let ji = [s[1] * s[2], s[0] * s[2], s[0] * s[1]];
            let third = |i: usize, j: usize| 3 - i - j;
            StretchHessian {
                scaling: Matrix3::from_fn(|a, b| {
                    let mut v =
                        2.0 * mu * s[a] * s[b] / ((i1 + 1.0) * (i1 + 1.0)) + lambda * ji[a] * ji[b];
                    if a == b {
                        v += c;
                    } else {
                        v += dj * s[third(a, b)];
                    }
                    v
                }),
                shear: [(0, 1), (0, 2), (1, 2)].map(|(a, b)| c - dj * s[third(a, b)]),
                rotation: [(0, 1), (0, 2), (1, 2)].map(|(a, b)| c + dj * s[third(a, b)]),
            }
        });
        overflow_to_inadmissible(0.0, &mut [hessian.as_mut_slice()], || finite_entries(f));
    }
}

impl StableNeoHookean {
    /// The closed-form ∂P/∂F (finite input gives finite or overflowed entries).
    fn tangent_unguarded<const D: usize, const DD: usize>(
        &self,
        f: &SMatrix<f64, D, D>,
    ) -> SMatrix<f64, DD, DD> {
        let (mu, lambda) = self.parameters(D);
        let i1 = first_invariant(f);
        let dj = det(f) - Self::alpha(D, mu, lambda);
        let cof = cofactor(f);
        let mut a = vec_outer::<D, DD>(f, f) * (2.0 * mu / ((i1 + 1.0) * (i1 + 1.0)))
            + vec_outer::<D, DD>(&cof, &cof) * lambda
            + det_hessian::<D, DD>(f) * (lambda * dj);
        let diag = mu * (1.0 - 1.0 / (i1 + 1.0));
        for c in 0..DD {
            a[(c, c)] += diag;
        }
        a
    }
}
