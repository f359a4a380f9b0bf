//! Continuous collision detection: additive CCD, a conservative
//! time-of-impact lower bound for point–triangle and edge–edge pairs.
//!
//! # Algorithm (Li, Kaufman, Jiang 2021, supplementary, "ACCD")
//!
//! Along linear trajectories x(t) = x + t Δx, t ∈ [0, t_max], let
//! l_p ≥ |d′(t)| be a bound on the rate at which the distance can shrink:
//! after removing the mean displacement, l_p = ‖Δp‖ + maxᵢ ‖Δtᵢ‖ for a
//! point and a triangle, maxᵢ ‖Δaᵢ‖ + maxⱼ ‖Δbⱼ‖ for two edges. From a
//! distance d the pair cannot touch before t + d/l_p, so one run advances by
//! t_l = η d/l_p (η = 1 − s for the first step, 0.9 after) and stops as soon
//! as the distance would drop below the gap g = s d₀ (s = [`AdditiveCcd::gap`],
//! 0.1): the reported t keeps d(t) ≥ s d₀ > 0, a guaranteed lower bound of
//! the time of impact, computed only from distance evaluations.
//!
//! A single run stops early when the distance first shrinks fast and then
//! slowly (a grazing approach: the point first closes in on an edge, then
//! creeps over the face). The run is therefore *restarted* from the reached
//! point until the distance is below [`AdditiveCcd::tolerance`] × the
//! initial one (each run shrinks it at least 10×, so at most 6 restarts for
//! 10⁻⁶) or [`AdditiveCcd::max_restarts`] is reached: each restart keeps the
//! bound conservative and recovers ≥ 90% of the remaining time of a linear
//! approach. Every run is bounded by [`AdditiveCcd::max_iterations`] steps
//! (then the current, still conservative, t is returned), so the cost is
//! bounded whatever the input — the reason to prefer it over exact CCD here.

use crate::energy::closest_point::{edge_edge_squared_distance, point_triangle_squared_distance};
use nalgebra::Vector3;

/// Additive CCD settings (see the [module docs](self)).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AdditiveCcd {
    /// Gap fraction s ∈ (0, 1): a run stops before the distance drops below
    /// s d₀ (default 0.1).
    pub gap: f64,
    /// Step limit of one run (default 10⁴).
    pub max_iterations: usize,
    /// Restarts after the first run (default 8).
    pub max_restarts: usize,
    /// Restart until the distance is below this fraction of the initial one
    /// (default 10⁻⁶).
    pub tolerance: f64,
}

impl Default for AdditiveCcd {
    fn default() -> Self {
        Self {
            gap: 0.1,
            max_iterations: 10_000,
            max_restarts: 8,
            tolerance: 1e-6,
        }
    }
}

fn relative(dx: &[Vector3<f64>; 4]) -> [Vector3<f64>; 4] {
    let mean = (dx[0] + dx[1] + dx[2] + dx[3]) * 0.25;
    dx.map(|v| v - mean)
}

impl AdditiveCcd {
    /// A collision-free step t ∈ [0, t_max] for point `x[0]` and triangle
    /// `x[1..4]` moving by t Δx (`dx`): no contact happens in [0, t]; t_max
    /// when none is found before it. 0 when they already touch.
    pub fn point_triangle(&self, x: &[Vector3<f64>; 4], dx: &[Vector3<f64>; 4], t_max: f64) -> f64 {
        let dx = relative(dx);
        let lp = dx[0].norm() + dx[1].norm().max(dx[2].norm()).max(dx[3].norm());
        self.run(x, &dx, lp, t_max, point_triangle_squared_distance)
    }

    /// A collision-free step t ∈ [0, t_max] for edges `x[0]`–`x[1]` and
    /// `x[2]`–`x[3]` moving by t Δx (see [`point_triangle`](Self::point_triangle)).
    pub fn edge_edge(&self, x: &[Vector3<f64>; 4], dx: &[Vector3<f64>; 4], t_max: f64) -> f64 {
        let dx = relative(dx);
        let lp = dx[0].norm().max(dx[1].norm()) + dx[2].norm().max(dx[3].norm());
        self.run(x, &dx, lp, t_max, edge_edge_squared_distance)
    }

    fn run(
        &self,
        x: &[Vector3<f64>; 4],
        dx: &[Vector3<f64>; 4],
        lp: f64,
        t_max: f64,
        dist2: fn(&[Vector3<f64>; 4]) -> f64,
    ) -> f64 {
        if lp.is_nan() || lp <= 0.0 || lp.is_infinite() {
            return t_max;
        }
        let at = |t: f64| -> [Vector3<f64>; 4] { std::array::from_fn(|a| x[a] + dx[a] * t) };
        let mut total = 0.0;
        let d_initial = dist2(x).sqrt();
        for _ in 0..=self.max_restarts {
            let d0 = dist2(&at(total)).sqrt();
            if d0.is_nan() || d0 <= self.tolerance * d_initial {
                break;
            }
            let g = self.gap * d0;
            let mut t = 0.0;
            let mut tl = (1.0 - self.gap) * d0 / lp;
            for _ in 0..self.max_iterations {
                let d = dist2(&at(total + t + tl)).sqrt();
                if t > 0.0 && (d.is_nan() || d < g) {
                    break;
                }
                t += tl;
                if total + t >= t_max {
                    return t_max;
                }
                tl = 0.9 * d / lp;
            }
            total += t;
        }
        total
    }
}
