//! The one fused element call (`EnergyDensity::evaluate` /
//! `Stencil::evaluate`): whichever route computes it — a hand-coded kernel,
//! the AD default of a ψ-only material or E-only stencil, or the
//! invariant-space chain rule — Newton takes the same iterates, to
//! round-off.

use ergon::System;
use ergon::ad::AdOnly;
use ergon::energies::{NeoHookean, Spring};
use ergon::implicit_euler::ImplicitEuler;
use ergon::integrator::Integrator;
use ergon::mesh::tet_box;
use ergon::newton::NewtonSettings;
use ergon::prelude::*;
use ergon::report::NewtonReport;

use crate::common::invariant_models::NeoHookeanInv;

/// A soft jelly bar clamped at x = 0, sagging under gravity: large
/// rotations and strains, so projected (Abs) tangents matter.
fn jelly<M: EnergyDensity + Clone + 'static>(material: M) -> System {
    let mesh = tet_box([4, 2, 2], Vector3::new(0.4, 0.1, 0.1));
    let mut sys = System::new();
    sys.add_tet_mesh("jelly", &mesh, material, 1000.0).unwrap();
    for (v, p) in mesh.vertices.iter().enumerate() {
        if p.x == 0.0 {
            sys.fix_vertex(v).unwrap();
        }
    }
    sys.set_gravity(Vector3::new(0.0, 0.0, -9.81)).unwrap();
    sys
}

fn euler() -> ImplicitEuler {
    ImplicitEuler::with_settings(NewtonSettings {
        tolerance: 1e-9,
        projection: Projection::Abs,
        ..Default::default()
    })
}

/// Above round-off, Newton takes the same iterates: implicit Euler steps of
/// `reference` and `other` in lockstep, each step from the same state (the
/// reference's, copied over, so that the tails of earlier solves do not
/// accumulate). Per step: the same number of iterations whose predicted
/// decrease exceeds 10⁻¹² |E| (below that the line search decides on the
/// last bits of E), the same line-search decisions, energies equal to
/// `tol` |E₀| and step norms to `tol` times the first step's.
fn assert_same_iterates(
    what: &str,
    mut reference: System,
    mut other: System,
    steps: usize,
    tol: f64,
) {
    let (mut ea, mut eb) = (euler(), euler());
    let above = |r: &NewtonReport| {
        r.iterations
            .iter()
            .take_while(|i| i.decrement > 1e-12 * i.energy.abs())
            .cloned()
            .collect::<Vec<_>>()
    };
    let mut compared = 0;
    for s in 0..steps {
        let ra = ea.step(&mut reference, 1.0 / 30.0).unwrap();
        let rb = eb.step(&mut other, 1.0 / 30.0).unwrap();
        assert!(ra.converged && rb.converged, "{what}: step {s}");
        let (ra, rb) = (ra.newton.unwrap(), rb.newton.unwrap());
        let (ia, ib) = (above(&ra), above(&rb));
        assert_eq!(ia.len(), ib.len(), "{what}: step {s} iteration count");
        let e0 = ra
            .iterations
            .iter()
            .fold(ra.final_energy.abs(), |m, i| m.max(i.energy.abs()));
        let d0 = ia.first().map_or(0.0, |i| i.step_norm);
        for (k, (ia, ib)) in ia.iter().zip(&ib).enumerate() {
            assert_eq!(
                ia.backtracks, ib.backtracks,
                "{what}: step {s} iteration {k}"
            );
            let de = (ia.energy - ib.energy).abs() / e0;
            let ds = (ia.step_norm - ib.step_norm).abs() / d0;
            assert!(
                de <= tol && ds <= tol,
                "{what}: step {s} iteration {k}: energy differs by {de:e}, step by {ds:e}"
            );
            compared += 1;
        }
        let err = reference
            .positions()
            .iter()
            .zip(other.positions())
            .fold(0.0f64, |m, (x, y)| m.max((x - y).abs()));
        // Where each solve stops depends on the round-off tail: the final
        // positions agree to a few times Newton's step tolerance (10⁻⁹).
        assert!(err <= 1e-8, "{what}: step {s}: positions differ by {err:e}");
        other.positions_mut().copy_from_slice(reference.positions());
        other
            .velocities_mut()
            .copy_from_slice(reference.velocities());
    }
    // The motion is not trivial: the comparison means something.
    assert!(
        compared >= 3 * steps,
        "{what}: {compared} iterations compared"
    );
}

#[test]
fn hand_coded_psi_only_and_invariant_kernels_take_the_same_newton_iterates() {
    let lame = Lame::from_young_poisson(2e4, 0.35).unwrap();
    let hand = || jelly(NeoHookean::new(lame));
    let psi_only = jelly(AdOnly(NeoHookean::new(lame)));
    assert_same_iterates("ψ-only vs hand-coded", hand(), psi_only, 4, 1e-9);
    let invariants = jelly(NeoHookeanInv(lame));
    assert_same_iterates("invariants vs hand-coded", hand(), invariants, 4, 1e-9);
}
/// Forwards only `energy`: every derivative is the AD default.
#[derive(Clone)]
struct EnergyOnly(Spring);

impl Stencil<2, 6> for EnergyOnly {
    fn energy<T: Real>(&self, x: &[Vector3<T>; 2]) -> T {
        self.0.energy(x)
    }
}

/// A hanging net of springs (a 4 × 4 grid, one edge clamped).
fn net<S: Stencil<2, 6> + 'static>(make: impl Fn(&[Vector3<f64>; 2]) -> S) -> System {
    let n = 4;
    let p = |i: usize, j: usize| Vector3::new(0.1 * i as f64, 0.1 * j as f64, 0.0);
    let positions: Vec<_> = (0..n * n).map(|k| p(k % n, k / n)).collect();
    let mut sys = System::new();
    sys.add_particles(&positions, 0.01).unwrap();
    let mut edges = Vec::new();
    for j in 0..n {
        for i in 0..n {
            let k = i + n * j;
            if i + 1 < n {
                edges.push([k, k + 1]);
            }
            if j + 1 < n {
                edges.push([k, k + n]);
            }
            if i + 1 < n && j + 1 < n {
                edges.push([k, k + n + 1]);
            }
        }
    }
    let stencils = edges
        .iter()
        .map(|e| make(&[positions[e[0]], positions[e[1]]]))
        .collect();
    sys.add_elements("springs", edges, stencils).unwrap();
    for i in 0..n {
        sys.fix_vertex(i + n * (n - 1)).unwrap();
    }
    sys.set_gravity(Vector3::new(0.0, 0.0, -9.81)).unwrap();
    sys
}

#[test]
fn hand_coded_and_energy_only_stencils_take_the_same_newton_iterates() {
    let spring = |x: &[Vector3<f64>; 2]| Spring::new(x).unwrap().with_stiffness(50.0).unwrap();
    let energy_only = net(|x| EnergyOnly(spring(x)));
    assert_same_iterates(
        "E-only vs hand-coded springs",
        net(spring),
        energy_only,
        4,
        1e-9,
    );
}
