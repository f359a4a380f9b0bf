//! Compressible Neo-Hookean.

use crate::prelude::*;

/// Compressible Neo-Hookean, in the lecture's invariant form
///
/// ψ = μ/2 (I₁ − ln I₃ − D) + λ/8 ln²(I₃),  I₁ = tr(FᵀF), I₃ = det(FᵀF),
///
/// which for J = det F > 0 equals μ/2 (I₁ − D) − μ ln J + λ/2 ln² J. Then
/// P = μ(F − F⁻ᵀ) + λ ln J F⁻ᵀ and
/// ∂P_ij/∂F_kl = μ δᵢₖδⱼₗ + (μ − λ ln J) F⁻¹ₗᵢ F⁻¹ⱼₖ + λ F⁻¹ⱼᵢ F⁻¹ₗₖ.
///
/// One vertex's blocks (for VBD) have a closed form too: J is affine in
/// each single vertex, so with u = F⁻ᵀ g (g the vertex's shape gradient)
/// ∂ ln J = u and ∂² ln J = −u uᵀ, P g = μ F g + (λ ln J − μ) u and the
/// block is μ |g|² I + (μ + λ − λ ln J) u uᵀ (exact; a projected block is
/// the contraction of the projected tangent).
///
/// Inverted or flat states (J ≤ 0) are inadmissible: ψ = +∞ there, and the
/// closed-form P and tangent return zeros (as AD of the constant does).
/// Scale-safe: ln J is a log of products ([`ln_det`]), so F = 10¹⁵⁰ I or
/// 10⁻¹⁵⁰ I give finite ψ where the true value is finite; beyond f64 (I₁
/// overflowing, or a stress or tangent entry past 10³⁰⁸) ψ = +∞ with zero
/// derivatives, never NaN.
/// Reference: the lecture *Physics Based Animation*; Bonet & Wood, *Nonlinear Continuum Mechanics
/// for Finite Element Analysis* (2008), §6.4.3.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NeoHookean {
    lame: Lame,
}

impl NeoHookean {
    /// The model with Lamé parameters `lame`.
    pub fn new(lame: Lame) -> Self {
        Self { lame }
    }
}

impl EnergyDensity for NeoHookean {
    fn psi<T: Real, const D: usize>(&self, f: &SMatrix<T, D, D>) -> T {
        let Some(ln_j) = ln_det(f) else {
            return T::from(f64::INFINITY);
        };
        let psi = (first_invariant(f) - D as f64) * (0.5 * self.lame.mu) - ln_j * self.lame.mu
            + ln_j * ln_j * (0.5 * self.lame.lambda);
        overflow_to_infinity(psi, || finite_entries(f))
    }

    /// One call for what elements need, from the closed forms below
    /// (sharing their intermediate results). Inlined: it only dispatches,
    /// so a caller asking for P alone (MPM) never writes the tangent, and
    /// the Hessian is filled in the caller's evaluation, not copied there.
    #[inline(always)]
    fn evaluate<const D: usize, const DD: usize>(
        &self,
        f: &SMatrix<f64, D, D>,
        need: Need,
    ) -> DensityEvaluation<D, DD> {
        let mut e = Evaluation::value_only(f64::INFINITY);
        match need {
            Need::Energy => e.value = self.psi(f),
            Need::Gradient => (e.value, e.gradient) = self.closed_psi_stress(f),
            Need::Hessian(projection) => self.closed_hessian_into(f, projection, &mut e),
        }
        e
    }

    /// One vertex's blocks: the closed form in the type docs for the exact
    /// block, the default contraction of the projected tangent otherwise.
    fn evaluate_vertex<const D: usize, const DD: usize>(
        &self,
        f: &SMatrix<f64, D, D>,
        g: &SVector<f64, D>,
        projection: Projection,
    ) -> Evaluation<SVector<f64, D>, SMatrix<f64, D, D>> {
        if projection != Projection::None {
            return self.vertex_from_tangent::<D, DD>(f, g, projection);
        }
        // As `evaluate`: ln J as a log of products, +∞ beyond f64.
        let Some((ln_j, f_inv)) = ln_det(f).zip(inverse(f)) else {
            return Evaluation::value_only(f64::INFINITY);
        };
        let Lame { mu, lambda, .. } = self.lame;
        let u = f_inv.transpose() * g;
        let mut hessian = u * u.transpose() * (mu + lambda - lambda * ln_j);
        for i in 0..D {
            hessian[(i, i)] += mu * g.norm_squared();
        }
        let mut gradient = f * g * mu + u * (lambda * ln_j - mu);
        let value = overflow_to_inadmissible(
            self.psi_from(f, ln_j),
            &mut [gradient.as_mut_slice(), hessian.as_mut_slice()],
            || finite_entries(f),
        );
        Evaluation {
            value,
            gradient,
            hessian,
        }
    }
}

/// The closed forms behind `evaluate`.
impl NeoHookean {
    /// ψ and P sharing one determinant, inverse and logarithm (+∞ with
    /// P = 0 where inadmissible or beyond f64).
    fn closed_psi_stress<const D: usize>(
        &self,
        f: &SMatrix<f64, D, D>,
    ) -> (f64, SMatrix<f64, D, D>) {
        let Some((ln_j, g)) = ln_det(f).zip(inverse(f)) else {
            return (f64::INFINITY, SMatrix::zeros());
        };
        let Lame { mu, lambda, .. } = self.lame;
        let mut p = f * mu + g.transpose() * (lambda * ln_j - mu);
        let psi = overflow_to_inadmissible(self.psi_from(f, ln_j), &mut [p.as_mut_slice()], || {
            finite_entries(f)
        });
        (psi, p)
    }

    /// ψ, P and the tangent projected as `projection` says, written into
    /// `e` (+∞ and zeros): the analytic projection only where
    /// [`Self::clears_floor`] cannot show the tangent is above the floor.
    fn closed_hessian_into<const D: usize, const DD: usize>(
        &self,
        f: &SMatrix<f64, D, D>,
        projection: Projection,
        e: &mut DensityEvaluation<D, DD>,
    ) {
        if let Some(ln_j) = self.closed_psi_stress_tangent_into::<D, DD>(f, e)
            && projection != Projection::None
            && e.value.is_finite()
            && !self.clears_floor(f, ln_j, projection.floor())
        {
            self.closed_projection_in_place(f, &mut e.hessian, projection);
        }
    }

    /// ψ, P and ∂P/∂F sharing one determinant, inverse and logarithm,
    /// written into `e` (a zero evaluation): +∞ with zero derivatives where
    /// beyond f64, and `None` with `e` untouched where inadmissible.
    /// Returns that ln J.
    #[inline]
    fn closed_psi_stress_tangent_into<const D: usize, const DD: usize>(
        &self,
        f: &SMatrix<f64, D, D>,
        e: &mut DensityEvaluation<D, DD>,
    ) -> Option<f64> {
        let (ln_j, g) = ln_det(f).zip(inverse(f))?;
        let Lame { mu, lambda, .. } = self.lame;
        e.value = self.psi_from(f, ln_j);
        e.gradient = f * mu + g.transpose() * (lambda * ln_j - mu);
        self.tangent_from_inverse_into(&g, ln_j, &mut e.hessian);
        e.value = overflow_to_inadmissible(
            e.value,
            &mut [e.gradient.as_mut_slice(), e.hessian.as_mut_slice()],
            || finite_entries(f),
        );
        Some(ln_j)
    }

    /// `true` when every eigenvalue of the tangent at `f` (3D, admissible)
    /// is shown above `floor` without singular values: ψ is a ψ̂(I₁, J) with
    /// ψ̂₁ = μ/2, ψ̂_J = (λ ln J − μ)/J, ψ̂_JJ = (μ + λ − λ ln J)/J² and
    /// ψ̂₁₁ = ψ̂₁_J = 0 ([`I1JDerivatives::tangent_above`]; for λ ≥ 0 its
    /// conditions are σ_max ≤ μ′J/|c| and, for c = μ − λ ln J < 0,
    /// σ_min² ≥ |c|/μ′, μ′ = μ − floor − margin). `true` implies the LDLᵀ
    /// test of [`project_isotropic_in_place`] passes, so the tangent
    /// returned unchanged is the one the analytic projection returns.
    /// `ln_j` is ln J from the tangent's own evaluation (not recomputed).
    fn clears_floor<const D: usize>(&self, f: &SMatrix<f64, D, D>, ln_j: f64, floor: f64) -> bool {
        if D != 3 {
            return false;
        }
        let Lame { mu, lambda, .. } = self.lame;
        let f = Matrix3::from_column_slice(f.as_slice());
        let invariants = Invariants::of(&f);
        let j = invariants.j;
        I1JDerivatives {
            invariants,
            d1: 0.5 * mu,
            dj: (lambda * ln_j - mu) / j,
            d11: 0.0,
            d1j: 0.0,
            djj: (mu + lambda - lambda * ln_j) / (j * j),
        }
        .tangent_above(&f, floor)
    }

    /// Analytic eigensystem (Smith, De Goes, Kim 2019) with
    /// ψᵢ = μσᵢ + (λ ln J − μ)/σᵢ: shear μ + (μ − λ ln J)/(σᵢσⱼ), rotation
    /// μ + (λ ln J − μ)/(σᵢσⱼ), scaling ∂²ψ̂/∂σᵢ² = μ + (μ + λ − λ ln J)/σᵢ²,
    /// ∂²ψ̂/∂σᵢ∂σⱼ = λ/(σᵢσⱼ). For admissible F (finite ψ, J > 0) only.
    fn closed_projection_in_place<const D: usize, const DD: usize>(
        &self,
        f: &SMatrix<f64, D, D>,
        hessian: &mut SMatrix<f64, DD, DD>,
        projection: Projection,
    ) {
        let Lame { mu, lambda, .. } = self.lame;
        project_isotropic_in_place(f, hessian, projection, true, |s| {
            // A log of products, summed where the product leaves f64.
            let j = s[0] * s[1] * s[2];
            let ln_j = if j.is_normal() {
                j.ln()
            } else {
                s.iter().map(|v| v.ln()).sum()
            };
            let c = mu - lambda * ln_j;
            let pairs = [s[0] * s[1], s[0] * s[2], s[1] * s[2]];
            let square = |i: usize| s[i] * s[i];
            StretchHessian {
                scaling: Matrix3::new(
                    mu + (c + lambda) / square(0),
                    lambda / pairs[0],
                    lambda / pairs[1],
                    lambda / pairs[0],
                    mu + (c + lambda) / square(1),
                    lambda / pairs[2],
                    lambda / pairs[1],
                    lambda / pairs[2],
                    mu + (c + lambda) / square(2),
                ),
                shear: [mu + c / pairs[0], mu + c / pairs[1], mu + c / pairs[2]],
                rotation: [mu - c / pairs[0], mu - c / pairs[1], mu - c / pairs[2]],
            }
        });
        overflow_to_inadmissible(0.0, &mut [hessian.as_mut_slice()], || finite_entries(f));
    }
}

impl NeoHookean {
    /// ψ from F and ln J (J > 0), exactly as [`EnergyDensity::psi`] for f64.
    fn psi_from<const D: usize>(&self, f: &SMatrix<f64, D, D>, ln_j: f64) -> f64 {
        let Lame { mu, lambda, .. } = self.lame;
        let psi =
            (first_invariant(f) - D as f64) * (0.5 * mu) - ln_j * mu + ln_j * ln_j * (0.5 * lambda);
        overflow_to_infinity(psi, || finite_entries(f))
    }

    /// ∂P/∂F from g = F⁻¹ and ln J (J > 0), written over `a`.
    fn tangent_from_inverse_into<const D: usize, const DD: usize>(
        &self,
        g: &SMatrix<f64, D, D>,
        ln_j: f64,
        a: &mut SMatrix<f64, DD, DD>,
    ) {
        let Lame { mu, lambda, .. } = self.lame;
        let c = mu - lambda * ln_j;
        let g_t = g.transpose();
        for l in 0..D {
            for k in 0..D {
                let col = vec_index::<D>(k, l);
                for j in 0..D {
                    for i in 0..D {
                        a[(vec_index::<D>(i, j), col)] =
                            g_t[(i, j)] * g_t[(k, l)] * lambda + c * g[(l, i)] * g[(j, k)];
                    }
                }
                a[(col, col)] += mu;
            }
        }
    }
}
