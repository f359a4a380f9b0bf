//! Automatic barrier stiffness κ, modelled on IPC §4.3 (initialise by
//! balancing gradients, clamp to [κ_min, 100 κ_min], double when the gap
//! keeps shrinking), with a simpler, documented κ_min.
//!
//! - Lower bound (our rule): the barrier must hold a mean surface vertex
//!   (mass m̄) under the acceleration a = ‖g‖ + d̂/h² (gravity plus closing
//!   d̂ within one step) at a gap of d̂/2. At s = ŝ/4 the force of
//!   b(s) = −κ (s − ŝ)² ln(s/ŝ) is |b′(s)| · 2d = (2 ln 4 + 9/4) κ d̂³
//!   ≈ 4.33 κ d̂³, so κ_min = m̄ a / (4.33 d̂³). (IPC's κ_min, 10¹¹ m̄ /
//!   (4 s₀ b″(s₀)) with s₀ = (10⁻⁸ ℓ)², is unit-inconsistent and left equilibrium
//!   gaps of ~10⁻⁴ d̂ on our scenes, where Newton crawls against the CCD bound.)
//!   κ_max = 100 κ_min.
//! - Initial κ (as IPC): the value that best balances the other forces at
//!   the start, κ = −(∇E · ∇B₁) / ‖∇B₁‖² (∇B₁ the barrier gradient at
//!   κ = 1), clamped to [κ_min, κ_max]; κ_min when no pair is active.
//! - Update (as IPC, after each step here instead of each Newton
//!   iteration): when the smallest squared distance stays below
//!   (10⁻⁹ ℓ)² (ℓ the bounding-box diagonal) and shrinks, κ doubles, up to
//!   κ_max.

use crate::energy::barrier::ipc_barrier;

/// κ_min and κ_max of the [module docs](self), for mean vertex mass
/// `mean_mass`, acceleration scale `acceleration` (‖g‖ + d̂/h²) and
/// activation distance `d_hat`.
pub fn stiffness_bounds(mean_mass: f64, acceleration: f64, d_hat: f64) -> (f64, f64) {
    let force_at_half =
        -ipc_barrier(0.25 * d_hat * d_hat, d_hat * d_hat, 1.0).map_or(f64::NAN, |b| b.1) * d_hat;
    let k_min = mean_mass * acceleration / force_at_half;
    (k_min, 100.0 * k_min)
}

/// The initial κ: −(g_E · g_B)/‖g_B‖² clamped to `[k_min, k_max]`, with
/// `g_e` the gradient of the rest of the objective and `g_b` the barrier's
/// at κ = 1 (same DOFs).
pub fn initial_stiffness(g_e: &[f64], g_b: &[f64], k_min: f64, k_max: f64) -> f64 {
    let bb: f64 = g_b.iter().map(|v| v * v).sum();
    if bb.is_nan() || bb <= 0.0 {
        return k_min;
    }
    let eb: f64 = g_e.iter().zip(g_b).map(|(a, b)| a * b).sum();
    let k = -eb / bb;
    if k.is_nan() {
        k_min
    } else {
        k.clamp(k_min, k_max)
    }
}

/// The updated κ: doubled (up to `k_max`) when both the previous and the
/// current smallest squared distance are below (10⁻⁹ ℓ)² and it shrank.
pub fn update_stiffness(kappa: f64, k_max: f64, prev_min_s: f64, min_s: f64, diagonal: f64) -> f64 {
    let eps = (1e-9 * diagonal).powi(2);
    if prev_min_s < eps && min_s < eps && min_s < prev_min_s {
        (2.0 * kappa).min(k_max)
    } else {
        kappa
    }
}
