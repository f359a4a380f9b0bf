//! Holzapfel–Gasser–Ogden-type fiber-reinforced material, written in
//! anisotropic invariants.

use crate::prelude::*;

/// A compressible Neo-Hookean matrix reinforced by one or two families of
/// exponentially stiffening fibers (Holzapfel–Gasser–Ogden type):
///
/// ψ = μ/2 (I₁ − 3) − μ ln J + λ/2 ln² J + Σ_f k₁/(2k₂) (exp(k₂ ⟨E_f⟩²) − 1),
/// E_f = κ (I₁ − 3) + (1 − 3κ)(I_f − 1),
///
/// with I_f = I₄ = a·Ca for the first fiber a and I₆ = b·Cb for the
/// optional second fiber b, κ ∈ [0, ⅓] the fiber dispersion (0: perfectly
/// aligned, ⅓: isotropic), and ⟨E⟩ = max(E, 0): fibers carry load only when
/// stretched. The invariants are the full (not the isochoric) ones, as in
/// the "unconstrained" HGO variants used with compressible solids. J ≤ 0 is
/// inadmissible (ψ = +∞). In 2D it is the plane-strain restriction
/// (I₁ − 3 → I₁ + 1 − 3) with in-plane fibers.
///
/// **The switch at E = 0.** ψ and P are continuous across E_f = 0 (the fiber
/// term and its first derivative vanish there from both sides), but the
/// tangent jumps by k₁ (1 − 3κ)² vec(∂I_f/∂F) vec(∂I_f/∂F)ᵀ (for κ = 0): ψ
/// is C¹ with a Lipschitz gradient, not C². At an iterate with E_f > 0 the
/// tangent is the tension side's, at E_f ≤ 0 the matrix's; both sides are
/// valid curvatures (the jump is PSD), so Newton with a line search still
/// descends and converges. Its local rate degrades when the solution itself
/// lies on or near E_f = 0, where iterates may alternate between the two
/// one-sided tangents (`tests/suite/anisotropic.rs` solves a case that crosses
/// the switch). A bent body has such elements around its neutral axis: on
/// the 48k-tet benchmark cantilever a ψ(F) fiber model with this switch
/// takes 5 + 4 Newton iterations for two steps where the same ψ without it
/// takes 3 + 3 (exact solves; BENCHMARKS.md, session 15).
///
/// Written as an [`AnisotropicDensity`]: P and the tangent come from AD over
/// (I₁, I₂, J, I₄, I₅ [, I₆, I₇]) and the closed-form chain rule.
///
/// Reference: Holzapfel, Gasser, Ogden, "A new constitutive framework for
/// arterial wall mechanics and a comparative study of material models",
/// J. Elasticity 61 (2000); Gasser, Ogden, Holzapfel, "Hyperelastic
/// modelling of arterial layers with distributed collagen fibre
/// orientations", J. R. Soc. Interface 3 (2006) (dispersion κ).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HolzapfelGasserOgden {
    lame: Lame,
    k1: f64,
    k2: f64,
    kappa: f64,
    fibers: Fibers,
}

/// The unit vector along `a`, or an error naming `name`.
fn unit_direction(name: &'static str, a: Vector3<f64>) -> Result<Vector3<f64>> {
    let n = a.norm();
    if !(n.is_finite() && n > 0.0) {
        return Err(Error::InvalidParameter {
            name,
            value: n,
            reason: "a fiber direction must be finite and nonzero",
        });
    }
    Ok(a / n)
}

impl HolzapfelGasserOgden {
    /// The model with matrix Lamé parameters `lame`, fiber stiffness
    /// `k1` (stress units, > 0), exponent `k2` (dimensionless, > 0),
    /// dispersion `kappa` ∈ [0, ⅓] and one fiber family along `fiber`
    /// (normalized here).
    ///
    /// Errors: [`Error::InvalidParameter`] for a non-finite or non-positive
    /// k₁ or k₂, κ outside [0, ⅓], or a zero or non-finite fiber.
    pub fn new(lame: Lame, k1: f64, k2: f64, kappa: f64, fiber: Vector3<f64>) -> Result<Self> {
        positive_parameter("k1", k1)?;
        positive_parameter("k2", k2)?;
        if !(0.0..=1.0 / 3.0).contains(&kappa) {
            return Err(Error::InvalidParameter {
                name: "kappa",
                value: kappa,
                reason: "fiber dispersion must lie in [0, 1/3]",
            });
        }
        Ok(Self {
            lame,
            k1,
            k2,
            kappa,
            fibers: Fibers::one(unit_direction("fiber", fiber)?),
        })
    }

    /// The same model with its first fiber along `fiber` (normalized): what
    /// a per-element fiber field builds for each element.
    pub fn with_fiber(mut self, fiber: Vector3<f64>) -> Result<Self> {
        self.fibers.a = unit_direction("fiber", fiber)?;
        Ok(self)
    }

    /// The same model with a second fiber family along `fiber`
    /// (normalized), with the same k₁, k₂ and κ.
    pub fn with_second_fiber(mut self, fiber: Vector3<f64>) -> Result<Self> {
        self.fibers.b = Some(unit_direction("second_fiber", fiber)?);
        Ok(self)
    }

    /// k₁/(2k₂) (exp(k₂ ⟨E⟩²) − 1) for E = κ (I₁ − 3) + (1 − 3κ)(I_f − 1).
    #[inline]
    fn fiber<T: Real>(&self, i1: T, i_f: T) -> T {
        let e = (i1 - 3.0) * self.kappa + (i_f - 1.0) * (1.0 - 3.0 * self.kappa);
        if e <= 0.0 {
            return T::zero();
        }
        ((e * e * self.k2).exp() - 1.0) * (0.5 * self.k1 / self.k2)
    }
}

impl AnisotropicDensity for HolzapfelGasserOgden {
    fn fibers(&self) -> Fibers {
        self.fibers
    }

    #[inline]
    fn psi_fibers<T: Real>(&self, inv: &FiberInvariants<T>) -> T {
        if inv.j <= 0.0 {
            return T::from(f64::INFINITY);
        }
        let Lame { mu, lambda, .. } = self.lame;
        // The 3D first invariant (plane strain in 2D).
        let i1 = inv.i1 + (3 - inv.dim) as f64;
        let ln_j = inv.j.ln();
        let mut psi = (i1 - 3.0) * (0.5 * mu) - ln_j * mu + ln_j * ln_j * (0.5 * lambda);
        psi += self.fiber(i1, inv.i4);
        if self.fibers.b.is_some() {
            psi += self.fiber(i1, inv.i6);
        }
        psi
    }
}

impl EnergyDensity for HolzapfelGasserOgden {
    fiber_kernels!();
}
