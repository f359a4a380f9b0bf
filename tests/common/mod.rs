//! Helpers shared by the test suite (`crate::common`): stencils that
//! implement only `energy`, so that the tests using them run the `Stencil`
//! AD defaults (the built-ins in `energies/` are hand-coded), and a smooth
//! test deformation. The submodules hold the proptest strategies for F and
//! the invariant-space models (the latter also mounted by the benches).
#![allow(dead_code)]

pub mod deformation;
pub mod invariant_models;

use ergon::prelude::*;

/// E = k/2 (‖x1 − x0‖ − L)².
#[derive(Debug, Clone, Copy)]
pub struct Spring {
    pub k: f64,
    pub rest: f64,
}

impl Stencil<2, 6> for Spring {
    fn energy<T: Real>(&self, x: &[Vector3<T>; 2]) -> T {
        let s = norm(&(x[1] - x[0])) - self.rest;
        s * s * (0.5 * self.k)
    }
}

/// E = k/2 ‖x − p‖², a zero-length spring to a fixed point.
#[derive(Debug, Clone, Copy)]
pub struct Anchor {
    pub k: f64,
    pub p: Vector3<f64>,
}

impl Stencil<1, 3> for Anchor {
    fn energy<T: Real>(&self, x: &[Vector3<T>; 1]) -> T {
        let d = Vector3::new(x[0].x - self.p.x, x[0].y - self.p.y, x[0].z - self.p.z);
        dot(&d, &d) * (0.5 * self.k)
    }
}

/// E = k/2 y², holding a particle to the x axis in y (the lecture's
/// particle-on-line).
#[derive(Debug, Clone, Copy)]
pub struct LineSpring {
    pub k: f64,
}

impl Stencil<1, 3> for LineSpring {
    fn energy<T: Real>(&self, x: &[Vector3<T>; 1]) -> T {
        x[0].y * x[0].y * (0.5 * self.k)
    }
}

/// IPC-style log barrier against the ground z = 0, active below `dhat`:
/// E = −κ (z − d̂)² ln(z / d̂) for 0 < z < d̂, 0 above, +∞ at z ≤ 0.
#[derive(Debug, Clone, Copy)]
pub struct GroundBarrier {
    pub kappa: f64,
    pub dhat: f64,
}

impl Stencil<1, 3> for GroundBarrier {
    fn energy<T: Real>(&self, x: &[Vector3<T>; 1]) -> T {
        let z = x[0].z;
        if z <= 0.0 {
            return T::from(f64::INFINITY);
        }
        if z >= self.dhat {
            return T::zero();
        }
        let d = z - self.dhat;
        -(d * d) * (z * (1.0 / self.dhat)).ln() * self.kappa
    }
}

/// A smooth deformation of the unit-scale box (bending + twist + stretch),
/// small enough to keep every tet positively oriented.
pub fn deform(p: &Vector3<f64>, amp: f64) -> Vector3<f64> {
    Vector3::new(
        p.x * (1.0 + 0.1 * amp) + amp * 0.05 * (3.0 * p.y).sin(),
        p.y + amp * 0.08 * (2.0 * p.x).sin() * p.z,
        p.z * (1.0 - 0.05 * amp) + amp * 0.06 * (2.5 * p.x + p.y).cos(),
    )
}
