//! TEMPLATE: copy this file to write a new hyperelastic material.
//!
//! 1. Copy it (to `energies/my_material.rs` inside ergon, or anywhere in your
//!    own crate) and rename `MyMaterial`.
//! 2. Write ψ(F) once in [`EnergyDensity::psi`], generic over the scalar
//!    `T: Real` and the dimension `D` (2 for plane-strain triangles, 3 for
//!    tetrahedra). That is all that is required: P = ∂ψ/∂F and the tangent
//!    ∂P/∂F then come from dual-number AD.
//!    An isotropic model can instead implement [`IsotropicDensity`] with
//!    ψ̂(I₁, I₂, J): AD then runs over three numbers and a closed-form chain
//!    rule gives P, the tangent and its analytic PSD projection — close to
//!    hand-coded speed with no hand-coded derivative.
//! 3. Optionally override the ONE fused method elements call,
//!    [`EnergyDensity::evaluate`], with closed forms for speed (ψ, and as
//!    the [`Need`] says P and the projected tangent; any part may still be
//!    delegated to `ad::evaluate`), and check it with `ergon::check::density`
//!    (see `tests/suite/materials.rs`). There is nothing else to override: the
//!    conveniences `first_piola`, `tangent`, … all call `evaluate`.
//! 4. Register it: inside ergon, add `mod my_material;` and
//!    `pub use my_material::MyMaterial;` to `energies/mod.rs`. In your own
//!    crate, declare `mod prelude { pub use ergon::prelude::*; }` at the crate
//!    root (or write `use ergon::prelude::*;` below): this file imports only
//!    the public prelude, exactly like the built-ins.
//!
//! Rules of thumb for `psi`:
//! - constants enter on the right of an operator (`x * 2.0`, `x - 1.0`) or
//!   as `T::from(2.0)`; `Matrix<T> * Matrix<f64>` does not compile, use
//!   [`mul_f64`];
//! - use the prelude's [`det`], [`cofactor`], [`inverse`],
//!   [`first_invariant`], [`green_strain`], [`polar`], … rather than
//!   nalgebra's `determinant()` or decompositions, which dual numbers lack
//!   (and [`det`], [`ln_det`], [`first_invariant`], [`norm_squared`],
//!   [`fourth_invariant`] are single operations with closed-form
//!   derivatives on the AD tape: faster than the same products written
//!   out);
//! - branching on the state is fine (`if j <= 0.0`): comparisons look at the
//!   real part only;
//! - where the model is undefined (e.g. J ≤ 0 with ln J), return
//!   `T::from(f64::INFINITY)`, never NaN, so a line search can reject the
//!   state; hand-coded derivatives return zeros there, as AD does.

use crate::prelude::*;

/// A compressible Neo-Hookean variant with a polynomial volume term.
///
/// # Formula
///
/// ψ = μ/2 (I₁ − D) − μ ln J + λ/2 (J − 1)²,  I₁ = tr(FᵀF), J = det F > 0,
/// and ψ = +∞ for J ≤ 0.
///
/// At F = I: ψ = 0, P = 0, and the tangent equals linear elasticity's,
/// λ δᵢⱼδₖₗ + μ(δᵢₖδⱼₗ + δᵢₗδⱼₖ), so (μ, λ) are the usual Lamé parameters.
///
/// # Derivatives
///
/// P = μ(F − F⁻ᵀ) + λ(J − 1) cof F (hand-coded below, with
/// F⁻ᵀ = cof F / J); the tangent is left to AD.
///
/// # Reference
///
/// One of the Neo-Hookean variants compared by Smith, de Goes, Kim,
/// "Stable Neo-Hookean Flesh Simulation" (TOG 37(2), 2018).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MyMaterial {
    lame: Lame,
}

impl MyMaterial {
    /// The model with Lamé parameters `lame` (e.g. from
    /// [`Lame::from_young_poisson`], which validates them).
    pub fn new(lame: Lame) -> Self {
        Self { lame }
    }
}

impl EnergyDensity for MyMaterial {
    fn psi<T: Real, const D: usize>(&self, f: &SMatrix<T, D, D>) -> T {
        let Lame { mu, lambda, .. } = self.lame;
        let j = det(f);
        if j <= 0.0 {
            return T::from(f64::INFINITY);
        }
        (first_invariant(f) - D as f64) * (0.5 * mu) - j.ln() * mu
            + (j - 1.0) * (j - 1.0) * (0.5 * lambda)
    }

    // Optional: the one fused kernel. Delete this method to use AD for
    // everything (one pass over F for ψ, P and the tangent together).
    // Here P is hand-coded and the tangent is left to AD; a closed-form
    // tangent is a D² × D² matrix in column-major `vec` order,
    // `a[(i + D * j, k + D * l)] = ∂P_ij/∂F_kl`, and the prelude has building
    // blocks: `vec_index`, `vec_outer` (vec A vec Bᵀ), `det_hessian`
    // (∂²J/∂F²), `tangent_from_directional` (assemble from δP(δF)),
    // `polar_rotation_derivative`, and `project_symmetric_in_place` /
    // `project_isotropic_in_place` for its projection. Keep this method a
    // short dispatch and mark it `#[inline(always)]`: a caller that asks
    // for P alone (MPM, the explicit integrators) then compiles only that
    // branch and never writes the D² × D² tangent.
    #[inline(always)]
    fn evaluate<const D: usize, const DD: usize>(
        &self,
        f: &SMatrix<f64, D, D>,
        need: Need,
    ) -> DensityEvaluation<D, DD> {
        let Lame { mu, lambda, .. } = self.lame;
        match need {
            Need::Energy => Evaluation::value_only(self.psi(f)),
            Need::Gradient => {
                let j = det(f);
                if j <= 0.0 {
                    return Evaluation::value_only(f64::INFINITY);
                }
                // μF + (λ(J − 1) − μ/J) cof F, since F⁻ᵀ = cof F / J.
                let p = f * mu + cofactor(f) * (lambda * (j - 1.0) - mu / j);
                Evaluation::with_gradient(self.psi(f), p)
            }
            Need::Hessian(_) => ad::evaluate(self, f, need),
        }
    }
}
