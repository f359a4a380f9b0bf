//! Derivative verification, as an API: check any [`EnergyDensity`] or any
//! [`Stencil`] (and [`Tri3`]) at a point, and get a [`Report`].
//!
//! Write a new material, check it in 5 lines:
//!
//! ```
//! use ergon::{check, prelude::*};
//!
//! /// ψ = μ/2 (I₁ − D) + λ/2 (J − 1)², with a hand-coded P = μF + λ(J − 1) cof F.
//! struct MyMaterial { mu: f64, lambda: f64 }
//!
//! impl EnergyDensity for MyMaterial {
//!     fn psi<T: Real, const D: usize>(&self, f: &SMatrix<T, D, D>) -> T {
//!         let dj = det(f) - 1.0;
//!         (first_invariant(f) - D as f64) * (0.5 * self.mu) + dj * dj * (0.5 * self.lambda)
//!     }
//!     // A hand-coded P; the energy and the tangent are left to AD.
//!     fn evaluate<const D: usize, const DD: usize>(
//!         &self,
//!         f: &SMatrix<f64, D, D>,
//!         need: Need,
//!     ) -> DensityEvaluation<D, DD> {
//!         match need {
//!             Need::Gradient => Evaluation::with_gradient(
//!                 self.psi(f),
//!                 f * self.mu + cofactor(f) * (self.lambda * (det(f) - 1.0)),
//!             ),
//!             _ => ad::evaluate(self, f, need),
//!         }
//!     }
//! }
//!
//! let m = MyMaterial { mu: 1.0, lambda: 10.0 };
//! let f = Matrix3::new(1.1, 0.2, 0.0, -0.1, 0.9, 0.05, 0.0, 0.1, 1.2);
//! check::density(&m, &f).assert();                                 // 3D
//! check::density(&m, &Matrix2::new(1.1, 0.2, -0.1, 0.9)).assert(); // 2D
//! ```
//!
//! A wrong derivative fails, and the report says where. Here P drops the
//! factor J of ∂J/∂F = J F⁻ᵀ:
//!
//! ```
//! # use ergon::{check, prelude::*};
//! struct Buggy { mu: f64, lambda: f64 }
//!
//! impl EnergyDensity for Buggy {
//!     fn psi<T: Real, const D: usize>(&self, f: &SMatrix<T, D, D>) -> T {
//!         let dj = det(f) - 1.0;
//!         (first_invariant(f) - D as f64) * (0.5 * self.mu) + dj * dj * (0.5 * self.lambda)
//!     }
//!     fn evaluate<const D: usize, const DD: usize>(
//!         &self,
//!         f: &SMatrix<f64, D, D>,
//!         need: Need,
//!     ) -> DensityEvaluation<D, DD> {
//!         let f_inv_t = inverse(f).unwrap().transpose();
//!         match need {
//!             Need::Gradient => Evaluation::with_gradient(
//!                 self.psi(f),
//!                 f * self.mu + f_inv_t * (self.lambda * (det(f) - 1.0)), // should be cof F
//!             ),
//!             _ => ad::evaluate(self, f, need),
//!         }
//!     }
//! }
//!
//! let f = Matrix3::new(1.1, 0.2, 0.0, -0.1, 0.9, 0.05, 0.0, 0.1, 1.2);
//! let report = check::density(&Buggy { mu: 1.0, lambda: 10.0 }, &f);
//! assert!(!report.passed());
//! let worst = report.gradient.ad.worst.as_ref().unwrap();
//! assert!(worst.name.starts_with("P[("));              // which entry of P
//! assert!(report.to_string().contains("gradient vs AD"));
//! println!("{report}");                                // readable summary
//! ```
//!
//! # What is checked
//!
//! At the point x (vec F for a density, the `K` vertex coordinates for a
//! stencil) with the provided E, g (P) and H (∂P/∂F), i.e. whatever the
//! type's `evaluate` returns, hand-coded or the AD default:
//!
//! | check | measure | default tolerance |
//! |---|---|---|
//! | gradient vs AD | max ‖g − g_AD‖ / s_g | [`Options::ad_tolerance`] 10⁻⁸ |
//! | gradient vs FD | max ‖g − g_FD‖ / s_g, g_FD central differences of E | [`Options::fd_tolerance`] 10⁻⁶ |
//! | Hessian vs AD | max ‖H − H_AD‖ / s_H | 10⁻⁸ |
//! | Hessian vs FD | max ‖H − H_FD‖ / s_H, H_FD central differences of the provided g | 10⁻⁶ |
//! | Hessian asymmetry | max ‖H − Hᵀ‖ / s_H | 10⁻⁸ |
//! | full evaluation | `evaluate(Need::Hessian(None))` (what elements call) vs `evaluate(Need::Gradient)` and the Hessian above | 10⁻⁸ |
//! | Taylor, gradient | \|E(x + εd) − E(x) − ε g·d\| = O(ε²) | observed order ≥ 1.8 |
//! | Taylor, Hessian | ‖g(x + εd) − g(x) − ε H d‖₂ = O(ε²) | observed order ≥ 1.8 |
//!
//! Errors are max-norm errors relative to the natural scales
//! s_g = max(‖g_AD‖∞, ‖H_AD‖_max ℓ) and s_H = max(‖H_AD‖_max, ‖g_AD‖∞ / ℓ):
//! the size of the derivative, or the size it reaches over a deformation
//! of length ℓ, whichever is larger, so that a rest state (g = 0) is not
//! judged on round-off. The length scale ℓ of x is max |F_ij| for a
//! density and the largest extent of the vertices' bounding box for a
//! stencil. The FD step is h = [`Options::fd_step`] · ℓ. Finite
//! differences lose about log₁₀(‖x‖∞ / ℓ) digits for a stencil far from
//! the origin: check it near the origin when the energy allows.
//!
//! The Taylor tests use the steps [`Options::epsilons`] (default
//! 0.1 · 2⁻ᵏ, k = 0…12) along a direction d rescaled to ‖d‖∞ = ℓ: random
//! from [`Options::seed`] by default (reproducible), or
//! [`Options::direction`]. The order between two steps is
//! log(r₋/r)/log(ε₋/ε); the observed order is the median of the last three
//! (the asymptotic regime). A remainder within 10³ times the round-off of
//! the terms it is computed from (amplified by ‖x‖∞ / ℓ for a point far
//! from the origin) is *at round-off* and gives no order; a
//! test whose remainders are all at round-off (an energy exactly quadratic
//! along d, say) passes. Steps where E(x + εd) = +∞ are skipped.
//!
//! For a target whose derivatives are the AD default (a ψ-only material, an
//! E-only stencil: `evaluate` bit-identical to [`crate::ad::evaluate`]),
//! [`Report::ad_default`] is set and a note says plainly that the rows
//! against AD compare AD with itself and are not an independent check; the
//! finite-difference and Taylor rows still run and are.
//!
//! Nothing panics on a bad energy: a NaN anywhere (at x or at a step) is
//! [`Status::NaN`], E(x) = +∞ is [`Status::Inadmissible`], a panic inside
//! the energy is [`Status::Panicked`], and unusable input (non-finite x,
//! bad options) is [`Status::InvalidInput`]. The report's `Display` names
//! the worst entry of each failed comparison with its provided, AD and FD
//! values.

mod engine;
mod report;
mod targets;

pub use report::{Comparison, Discrepancy, Entry, Report, Status, Taylor, TaylorStep};

use crate::density::EnergyDensity;
use crate::stencil::{Stencil, flatten};
use crate::tri3::Tri3;
use nalgebra::{Matrix2, Matrix3, SVector, Vector2, Vector3};
use targets::{DensityTarget, StencilTarget, Tri3Target};

/// Tolerances, steps and direction of a check. `Options::default()` holds
/// the documented defaults; set a tolerance to `f64::INFINITY` (or
/// `min_order` to `f64::NEG_INFINITY`) to disable that check.
#[derive(Debug, Clone, PartialEq)]
pub struct Options {
    /// Largest relative error against AD (also used for the Hessian's
    /// asymmetry and the combined method). Default 10⁻⁸.
    pub ad_tolerance: f64,
    /// Largest relative error against central finite differences.
    /// Default 10⁻⁶.
    pub fd_tolerance: f64,
    /// Smallest acceptable observed Taylor order. Default 1.8.
    pub min_order: f64,
    /// Finite-difference step relative to ℓ: h = `fd_step` · ℓ. Default 10⁻⁵.
    pub fd_step: f64,
    /// Taylor steps ε, strictly decreasing. Default 0.1 · 2⁻ᵏ, k = 0…12.
    pub epsilons: Vec<f64>,
    /// Taylor direction d (rescaled to ‖d‖∞ = ℓ), in the flat coordinate
    /// order of the target; `None` draws it from `seed`.
    pub direction: Option<Vec<f64>>,
    /// Seed of the random direction. Default 0x5eed.
    pub seed: u64,
}

impl Default for Options {
    fn default() -> Self {
        Self {
            ad_tolerance: 1e-8,
            fd_tolerance: 1e-6,
            min_order: 1.8,
            fd_step: 1e-5,
            epsilons: (0..=12).map(|k| 0.1 * 0.5f64.powi(k)).collect(),
            direction: None,
            seed: 0x5eed,
        }
    }
}

impl Options {
    /// The same options with Taylor direction `d` (flat coordinates: vec F
    /// column-major for a density, x0.x, x0.y, … for a stencil).
    pub fn with_direction(mut self, d: impl Into<Vec<f64>>) -> Self {
        self.direction = Some(d.into());
        self
    }

    /// The same options with the random direction drawn from `seed`.
    pub fn with_seed(mut self, seed: u64) -> Self {
        self.seed = seed;
        self
    }

    /// The same options with the tolerances against AD and FD.
    pub fn with_tolerances(mut self, ad: f64, fd: f64) -> Self {
        self.ad_tolerance = ad;
        self.fd_tolerance = fd;
        self
    }
}

/// A deformation gradient a density can be checked at: `Matrix2<f64>` (2D)
/// or `Matrix3<f64>` (3D). Sealed.
pub trait DeformationGradient: sealed::Sealed {}

mod sealed {
    use super::{Options, Report};
    use crate::density::EnergyDensity;

    pub trait Sealed {
        fn check_density<M: EnergyDensity>(&self, material: &M, options: &Options) -> Report;
    }
}

impl DeformationGradient for Matrix2<f64> {}
impl DeformationGradient for Matrix3<f64> {}

impl sealed::Sealed for Matrix2<f64> {
    fn check_density<M: EnergyDensity>(&self, material: &M, options: &Options) -> Report {
        engine::run(
            &DensityTarget::<M, 2, 4>(material),
            self.as_slice(),
            options,
        )
    }
}

impl sealed::Sealed for Matrix3<f64> {
    fn check_density<M: EnergyDensity>(&self, material: &M, options: &Options) -> Report {
        engine::run(
            &DensityTarget::<M, 3, 9>(material),
            self.as_slice(),
            options,
        )
    }
}

/// Checks `evaluate` of `material` (P from `Need::Gradient`, ∂P/∂F and the
/// full evaluation from `Need::Hessian(Projection::None)`) at `f` (2×2 or 3×3) with default [`Options`].
pub fn density<M: EnergyDensity, F: DeformationGradient>(material: &M, f: &F) -> Report {
    density_with(material, f, &Options::default())
}

/// [`density`] with the given options; coordinates are vec F (column-major).
pub fn density_with<M: EnergyDensity, F: DeformationGradient>(
    material: &M,
    f: &F,
    options: &Options,
) -> Report {
    f.check_density(material, options)
}

/// Checks `evaluate` of a stencil (gradient, Hessian, full evaluation) at vertex positions `x` with default [`Options`].
pub fn stencil<S: Stencil<N, K>, const N: usize, const K: usize>(
    stencil: &S,
    x: &[Vector3<f64>; N],
) -> Report {
    stencil_with(stencil, x, &Options::default())
}

/// [`stencil`] with the given options; coordinates are x0.x, x0.y, x0.z, x1.x, …
pub fn stencil_with<S: Stencil<N, K>, const N: usize, const K: usize>(
    stencil: &S,
    x: &[Vector3<f64>; N],
    options: &Options,
) -> Report {
    let q: SVector<f64, K> = flatten(x);
    engine::run(&StencilTarget(stencil), q.as_slice(), options)
}

/// Checks `gradient` and `hessian` of a plane-strain triangle at `x` with
/// default [`Options`].
pub fn tri3<M: EnergyDensity>(element: &Tri3<M>, x: &[Vector2<f64>; 3]) -> Report {
    tri3_with(element, x, &Options::default())
}

/// [`tri3`] with the given options; coordinates are x0.x, x0.y, x1.x, …
pub fn tri3_with<M: EnergyDensity>(
    element: &Tri3<M>,
    x: &[Vector2<f64>; 3],
    options: &Options,
) -> Report {
    let q: [f64; 6] = std::array::from_fn(|i| x[i / 2][i % 2]);
    engine::run(&Tri3Target(element), &q, options)
}
