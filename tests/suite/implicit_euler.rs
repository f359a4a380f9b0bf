//! Implicit Euler: conservation in free flight, the discrete parabola under
//! gravity, robustness at large steps, Dirichlet and barrier terms.

use crate::common::{GroundBarrier, deform};
use ergon::energies::NeoHookean;
use ergon::implicit_euler::ImplicitEuler;
use ergon::integrator::Integrator;
use ergon::mesh::tet_box;
use ergon::newton::NewtonSettings;
use ergon::prelude::*;
use ergon::{Projection, System};

fn block(n: [usize; 3], young: f64, poisson: f64) -> System {
    let mut sys = System::new();
    let mesh = tet_box(n, Vector3::new(1.0, 0.6, 0.4));
    let lame = Lame::from_young_poisson(young, poisson).unwrap();
    sys.add_tet_mesh("tets", &mesh, NeoHookean::new(lame), 1000.0)
        .unwrap();
    sys
}

/// Sets v = v0 + ω × (x − c) on every vertex.
fn spin(sys: &mut System, v0: Vector3<f64>, omega: Vector3<f64>) {
    let c = sys.center_of_mass();
    for v in 0..sys.num_vertices() {
        let vel = v0 + omega.cross(&(sys.position(v) - c));
        sys.set_velocity(v, vel).unwrap();
    }
}

fn min_jacobian(sys: &System) -> f64 {
    let term = &sys.terms()[0];
    let mut dofs = vec![0; term.len() * 12];
    term.dofs(&mut dofs);
    let x = sys.positions();
    let mut min = f64::INFINITY;
    for e in 0..term.len() {
        let p = |a: usize| {
            Vector3::new(
                x[dofs[12 * e + 3 * a]],
                x[dofs[12 * e + 3 * a + 1]],
                x[dofs[12 * e + 3 * a + 2]],
            )
        };
        let m = Matrix3::from_columns(&[p(1) - p(0), p(2) - p(0), p(3) - p(0)]);
        min = min.min(m.determinant());
    }
    min
}

#[test]
fn free_flight_conserves_linear_momentum_and_balances_angular_momentum() {
    let mut sys = block([3, 2, 2], 1e5, 0.3);
    // Deformed, translating and tumbling: the elastic forces act too.
    for v in 0..sys.num_vertices() {
        let p = deform(&sys.position(v), 0.5);
        sys.positions_mut()[3 * v..3 * v + 3].copy_from_slice(p.as_slice());
    }
    spin(
        &mut sys,
        Vector3::new(0.3, -0.2, 0.5),
        Vector3::new(1.0, 2.0, -0.5),
    );
    let (p0, l0) = (sys.momentum(), sys.angular_momentum());
    assert!(l0.norm() > 10.0);
    let mut euler = ImplicitEuler::with_settings(NewtonSettings {
        tolerance: 1e-10,
        ..Default::default()
    });
    let h = 0.02;
    let n = sys.num_dofs();
    let mut grad = vec![0.0; n];
    // Momentum scale: M (|v̄| + |ω| R) ≈ 240 kg × 1.5 m/s.
    let scale = sys.total_mass() * 1.5;
    for _ in 0..10 {
        let (x_prev, l_prev) = (sys.positions().to_vec(), sys.angular_momentum());
        let r = euler.step(&mut sys, h).unwrap();
        assert!(r.converged, "{r}");
        // Linear momentum: conserved to solver tolerance (Σ f = 0).
        assert!((sys.momentum() - p0).norm() <= 1e-9 * scale);
        // Angular momentum: backward Euler gives exactly
        // L_{n+1} − L_n = h Σ x_n × f(x_{n+1}) (with Σ x_{n+1} × f(x_{n+1}) = 0
        // this is −h² Σ v_{n+1} × f(x_{n+1}), an O(h²) drift per step).
        sys.gradient(sys.positions(), &mut grad).unwrap();
        let torque = (0..sys.num_vertices()).fold(Vector3::zeros(), |t, v| {
            let x = Vector3::from_column_slice(&x_prev[3 * v..3 * v + 3]);
            let f = -Vector3::from_column_slice(&grad[3 * v..3 * v + 3]);
            t + x.cross(&f)
        });
        let dl = sys.angular_momentum() - l_prev;
        assert!(
            (dl - torque * h).norm() <= 1e-9 * scale,
            "{dl} vs {}",
            torque * h
        );
        // The internal forces are torque-free at the new state.
        let torque_new = (0..sys.num_vertices()).fold(Vector3::zeros(), |t, v| {
            let f = -Vector3::from_column_slice(&grad[3 * v..3 * v + 3]);
            t + sys.position(v).cross(&f)
        });
        let f_scale: f64 = grad.iter().map(|g| g.abs()).sum();
        assert!(torque_new.norm() <= 1e-10 * f_scale.max(1.0));
    }
}

#[test]
fn angular_momentum_drift_of_backward_euler_is_first_order_in_h() {
    // Backward Euler is not angular-momentum conserving: over a fixed time
    // the drift of L is O(h). Halving h must roughly halve it.
    let drift = |h: f64| {
        let mut sys = block([3, 2, 2], 1e5, 0.3);
        spin(&mut sys, Vector3::zeros(), Vector3::new(0.0, 0.0, 3.0));
        let l0 = sys.angular_momentum();
        let mut euler = ImplicitEuler::with_settings(NewtonSettings {
            tolerance: 1e-10,
            ..Default::default()
        });
        for _ in 0..(0.2 / h).round() as usize {
            assert!(euler.step(&mut sys, h).unwrap().converged);
        }
        (sys.angular_momentum() - l0).norm() / l0.norm()
    };
    let (d1, d2) = (drift(0.02), drift(0.01));
    assert!(d1 > 1e-4, "{d1}");
    let ratio = d1 / d2;
    assert!((1.6..2.4).contains(&ratio), "{d1} / {d2} = {ratio}");
}

#[test]
fn center_of_mass_follows_the_discrete_parabola() {
    let mut sys = block([3, 2, 2], 1e5, 0.3);
    let g = Vector3::new(0.0, 0.0, -9.81);
    sys.set_gravity(g).unwrap();
    spin(
        &mut sys,
        Vector3::new(1.0, 0.0, 2.0),
        Vector3::new(0.0, 1.5, 0.0),
    );
    let (c0, v0) = (sys.center_of_mass(), sys.momentum() / sys.total_mass());
    let h = 0.05;
    let mut euler = ImplicitEuler::with_settings(NewtonSettings {
        tolerance: 1e-10,
        ..Default::default()
    });
    for n in 1..=10 {
        let r = euler.step(&mut sys, h).unwrap();
        assert!(r.converged, "{r}");
        // Backward Euler on the center of mass (internal forces cancel):
        // v_n = v_0 + n h g, c_n = c_0 + n h v_0 + h² g n(n+1)/2.
        let nf = n as f64;
        let c = c0 + v0 * (nf * h) + g * (h * h * nf * (nf + 1.0) / 2.0);
        let v = v0 + g * (nf * h);
        assert!((sys.center_of_mass() - c).norm() < 1e-9, "step {n}");
        assert!(
            (sys.momentum() / sys.total_mass() - v).norm() < 1e-8,
            "step {n}"
        );
    }
    // And it differs from the exact parabola by O(h): c0 + v0 t + g t²/2.
    let t = 10.0 * h;
    let exact = c0 + v0 * t + g * (t * t / 2.0);
    assert!((sys.center_of_mass() - exact).norm() > 1e-3);
}

#[test]
fn large_steps_on_a_stiff_block_stay_valid_and_decrease_the_energy() {
    for h in [1.0 / 30.0, 1.0] {
        let mut sys = block([4, 2, 2], 1e7, 0.45);
        sys.set_gravity(Vector3::new(0.0, 0.0, -9.81)).unwrap();
        // Clamp the x = 0 face; throw the free end violently downward
        // and twist it.
        for v in 0..sys.num_vertices() {
            let p = sys.position(v);
            if p.x == 0.0 {
                sys.fix_vertex(v).unwrap();
            } else {
                let vel = Vector3::new(0.0, -20.0 * p.z, -50.0 * p.x + 20.0 * p.y);
                sys.set_velocity(v, vel).unwrap();
            }
        }
        let mut euler = ImplicitEuler::with_settings(NewtonSettings {
            tolerance: 1e-7,
            max_iterations: 100,
            projection: Projection::Abs,
            ..Default::default()
        });
        for step in 0..8 {
            let r = euler.step(&mut sys, h).unwrap();
            let newton = r.newton.as_ref().unwrap();
            assert!(r.converged, "h = {h}, step {step}: {r}");
            assert!(sys.positions().iter().all(|v| v.is_finite()));
            assert!(sys.velocities().iter().all(|v| v.is_finite()));
            assert!(min_jacobian(&sys) > 0.0, "h = {h}, step {step}: inverted");
            // The incremental potential decreases in every line-search
            // step (Armijo); a residual step, taken only where ½λ² ≤ √ε|e|
            // drowns in the rounding of e, moves e by no more than that.
            let mut after = newton.iterations.iter().skip(1).map(|i| i.energy);
            for it in &newton.iterations {
                let next = after.next().unwrap_or(newton.final_energy);
                if it.alpha == 0.0 {
                    continue;
                }
                if it.residual_step {
                    let bound = f64::EPSILON.sqrt() * it.energy.abs();
                    assert!(
                        (next - it.energy).abs() <= bound,
                        "h = {h}, step {step}: {newton}"
                    );
                } else {
                    assert!(next < it.energy, "h = {h}, step {step}: {newton}");
                }
            }
            assert!(newton.iterations.iter().all(|i| i.energy.is_finite()));
        }
    }
}

#[test]
fn moving_targets_are_reached_and_eliminated() {
    let mut sys = block([2, 1, 1], 1e5, 0.3);
    let fixed: Vec<usize> = (0..sys.num_vertices())
        .filter(|&v| sys.position(v).x == 0.0)
        .collect();
    let tip: Vec<usize> = (0..sys.num_vertices())
        .filter(|&v| sys.position(v).x == 1.0)
        .collect();
    let mut euler = ImplicitEuler::default();
    let h = 0.01;
    for n in 1..=30 {
        let t = n as f64 * h;
        for &v in &fixed {
            let p0 = sys.position(v);
            // Slide the clamped face along +y at 1 m/s.
            sys.set_target(v, Vector3::new(0.0, p0.y + h, p0.z))
                .unwrap();
        }
        let r = euler.step(&mut sys, h).unwrap();
        assert!(r.converged, "{r}");
        assert!((sys.time() - t).abs() < 1e-15);
        for &v in &fixed {
            assert_eq!(
                sys.position(v),
                Vector3::from_column_slice(&sys.targets()[3 * v..3 * v + 3])
            );
            assert!((sys.velocity(v).y - 1.0).abs() < 1e-12);
        }
    }
    // The free end was dragged along (the base moved 0.3 m).
    assert!(!tip.is_empty());
    for v in tip {
        let y0 = tet_box([2, 1, 1], Vector3::new(1.0, 0.6, 0.4)).vertices[v].y;
        assert!(sys.position(v).y - y0 > 0.1, "{}", sys.position(v));
    }
}

#[test]
fn heterogeneous_terms_block_falls_onto_a_barrier_ground() {
    let mut sys = block([2, 1, 1], 1e5, 0.3);
    sys.set_gravity(Vector3::new(0.0, 0.0, -9.81)).unwrap();
    // Lift the block 5 cm above the ground.
    for z in sys.positions_mut().iter_mut().skip(2).step_by(3) {
        *z += 0.05;
    }
    let n = sys.num_vertices();
    let indices: Vec<[usize; 1]> = (0..n).map(|v| [v]).collect();
    let barrier = GroundBarrier {
        kappa: 1e4,
        dhat: 0.01,
    };
    sys.add_elements("ground", indices, vec![barrier; n])
        .unwrap();
    let mut euler = ImplicitEuler::with_settings(NewtonSettings {
        tolerance: 1e-8,
        line_search: ergon::line_search::LineSearch {
            max_step: 0.01,
            ..Default::default()
        },
        ..Default::default()
    });
    for step in 0..60 {
        let r = euler.step(&mut sys, 0.01).unwrap();
        assert!(r.converged, "step {step}: {r}");
        let zmin = sys
            .positions()
            .iter()
            .skip(2)
            .step_by(3)
            .fold(f64::INFINITY, |m, &z| m.min(z));
        assert!(zmin > 0.0, "step {step}: penetrated ({zmin})");
    }
    // It came to rest on the ground (within the barrier's reach).
    let c = sys.center_of_mass();
    assert!(c.z < 0.2 + 0.01 + 1e-3, "{c}");
}

#[test]
fn steps_are_bit_identical_for_one_and_two_threads() {
    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| {
            let mut sys = block([4, 3, 3], 1e5, 0.4);
            sys.set_gravity(Vector3::new(0.0, 0.0, -9.81)).unwrap();
            for v in 0..sys.num_vertices() {
                if sys.position(v).x == 0.0 {
                    sys.fix_vertex(v).unwrap();
                }
            }
            let mut euler = ImplicitEuler::default();
            for _ in 0..3 {
                euler.step(&mut sys, 0.02).unwrap();
            }
            sys.positions().to_vec()
        })
    };
    let (a, b) = (run(1), run(2));
    assert!(a.iter().zip(&b).all(|(p, q)| p.to_bits() == q.to_bits()));
}

#[test]
fn fully_prescribed_system_follows_its_targets() {
    let mut sys = block([1, 1, 1], 1e5, 0.3);
    for v in 0..sys.num_vertices() {
        let p = sys.position(v);
        sys.set_target(v, p + Vector3::new(0.0, 0.0, 0.01)).unwrap();
    }
    let mut euler = ImplicitEuler::default();
    let r = euler.step(&mut sys, 0.01).unwrap();
    assert!(r.converged, "{r}");
    for v in 0..sys.num_vertices() {
        assert!((sys.velocity(v).z - 1.0).abs() < 1e-12);
    }
}
