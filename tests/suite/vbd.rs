//! Vertex Block Descent: it minimizes the same incremental potential as
//! Newton's implicit Euler (same end state when converged), its plain sweeps
//! decrease that potential, fixed DOFs stay at their targets, and bad
//! settings are typed errors.

use ergon::energies::NeoHookean;
use ergon::implicit_euler::ImplicitEuler;
use ergon::integrate::vbd::{InitialGuess, Vbd, VbdSettings};
use ergon::integrator::Integrator;
use ergon::mesh::tet_box;
use ergon::newton::NewtonSettings;
use ergon::prelude::*;
use ergon::{Error, System};

/// A 0.6 × 0.2 × 0.2 m Neo-Hookean beam (6 × 2 × 2 cubes, 144 tets),
/// clamped at x = 0, under gravity.
fn beam(young: f64) -> System {
    let mut sys = System::new();
    let mesh = tet_box([6, 2, 2], Vector3::new(0.6, 0.2, 0.2));
    let lame = Lame::from_young_poisson(young, 0.4).unwrap();
    let body = sys
        .add_tet_mesh("beam", &mesh, NeoHookean::new(lame), 1000.0)
        .unwrap();
    for v in body {
        if sys.position(v).x == 0.0 {
            sys.fix_vertex(v).unwrap();
        }
    }
    sys.set_gravity(Vector3::new(0.0, 0.0, -9.81)).unwrap();
    sys
}

fn distance(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y) * (x - y))
        .sum::<f64>()
        .sqrt()
}

#[test]
fn converged_vbd_matches_newtons_implicit_euler_step() {
    let h = 1.0 / 60.0;
    let mut newton_sys = beam(1e5);
    let mut vbd_sys = beam(1e5);
    let x0 = newton_sys.positions().to_vec();
    let mut euler = ImplicitEuler::with_settings(NewtonSettings {
        tolerance: 1e-12,
        ..NewtonSettings::default()
    });
    let mut vbd = Vbd::new(VbdSettings {
        sweeps: 20_000,
        tolerance: Some(1e-11),
        rho: 0.9,
        ..VbdSettings::default()
    });
    // Two steps each: from rest, then from a moving state (x̂ ≠ x_n and the
    // adaptive guess sees an acceleration).
    for step in 0..2 {
        let r = euler.step(&mut newton_sys, h).unwrap();
        assert!(r.converged, "{r}");
        let v = vbd.advance(&mut vbd_sys, h).unwrap();
        assert!(v.converged, "step {step}: {v}");
        let rel = distance(vbd_sys.positions(), newton_sys.positions())
            / distance(newton_sys.positions(), &x0);
        let rel_v = distance(vbd_sys.velocities(), newton_sys.velocities())
            / distance(newton_sys.velocities(), &vec![0.0; x0.len()]);
        assert!(
            rel < 1e-8 && rel_v < 1e-6,
            "step {step}: ‖x_vbd − x_newton‖/‖x_newton − x₀‖ = {rel:.3e}, velocities {rel_v:.3e} ({v})"
        );
    }
}

#[test]
fn plain_sweeps_decrease_the_incremental_potential() {
    let mut sys = beam(1e5);
    let mut vbd = Vbd::new(VbdSettings {
        sweeps: 40,
        rho: 0.0,
        record_energy: true,
        ..VbdSettings::default()
    });
    let r = vbd.advance(&mut sys, 1.0 / 60.0).unwrap();
    assert_eq!(r.energies.len(), 41);
    for (k, e) in r.energies.windows(2).enumerate() {
        assert!(
            e[1] < e[0],
            "sweep {}: e went from {} to {}",
            k + 1,
            e[0],
            e[1]
        );
    }
    assert_eq!(r.final_energy, *r.energies.last().unwrap());
    assert_eq!(r.skipped, 0);
}

#[test]
fn chebyshev_acceleration_reduces_the_gradient_at_equal_sweeps() {
    let run = |rho: f64| {
        let mut sys = beam(1e5);
        let mut vbd = Vbd::new(VbdSettings::new(60, rho));
        vbd.advance(&mut sys, 1.0 / 60.0).unwrap().gradient_norm
    };
    let (plain, accelerated) = (run(0.0), run(0.9));
    assert!(
        accelerated < 0.5 * plain,
        "‖∇e‖ after 60 sweeps: ρ = 0.9 {accelerated:.3e}, plain {plain:.3e}"
    );
}

#[test]
fn a_free_particle_is_solved_exactly_in_one_sweep() {
    // e is quadratic (inertia and gravity only): one 3 × 3 Newton step is
    // backward Euler, x₁ = x₀ + h v₀ + h² g.
    let mut sys = System::new();
    sys.add_particles(&[Vector3::new(0.0, 0.0, 1.0)], 2.0)
        .unwrap();
    sys.set_velocity(0, Vector3::new(1.0, 0.0, 0.0)).unwrap();
    sys.set_gravity(Vector3::new(0.0, 0.0, -10.0)).unwrap();
    let mut vbd = Vbd::new(VbdSettings {
        sweeps: 1,
        initial_guess: InitialGuess::Current,
        ..VbdSettings::default()
    });
    let r = vbd.advance(&mut sys, 0.1).unwrap();
    let p = sys.position(0);
    assert!((p - Vector3::new(0.1, 0.0, 0.9)).norm() < 1e-14, "{p}");
    assert!(r.gradient_norm < 1e-12, "{r}");
}

#[test]
fn fixed_vertices_and_dofs_stay_at_their_targets() {
    let mut sys = beam(1e5);
    // Move one clamped vertex's target, and fix only the z of a free one.
    let clamped = (0..sys.num_vertices())
        .find(|&v| sys.position(v).x == 0.0)
        .unwrap();
    let target = sys.position(clamped) + Vector3::new(0.0, 0.01, 0.0);
    sys.set_target(clamped, target).unwrap();
    let tip = sys.num_vertices() - 1;
    let tip_start = sys.position(tip);
    let tip_z = tip_start.z;
    sys.fix_dof(tip, 2).unwrap();
    let fixed: Vec<(usize, f64)> = (0..sys.num_dofs())
        .filter(|&d| sys.fixed()[d])
        .map(|d| (d, sys.targets()[d]))
        .collect();
    let mut vbd = Vbd::new(VbdSettings::new(15, 0.8));
    for _ in 0..3 {
        vbd.step(&mut sys, 1.0 / 60.0).unwrap();
    }
    for (d, t) in fixed {
        assert_eq!(sys.positions()[d].to_bits(), t.to_bits(), "DOF {d}");
    }
    assert_eq!(sys.position(tip).z, tip_z);
    let moved = (sys.position(tip) - tip_start).norm();
    assert!(moved > 1e-6, "the tip's free DOFs moved by {moved:.3e}");
}

#[test]
fn bad_settings_are_typed_errors_and_leave_the_system_unchanged() {
    let cases = [
        ("sweeps", VbdSettings::new(0, 0.5)),
        ("rho", VbdSettings::new(10, 1.0)),
        ("rho", VbdSettings::new(10, -0.1)),
        ("rho", VbdSettings::new(10, f64::NAN)),
        (
            "tolerance",
            VbdSettings {
                tolerance: Some(0.0),
                ..VbdSettings::default()
            },
        ),
    ];
    for (name, settings) in cases {
        let mut sys = beam(1e5);
        let before = sys.positions().to_vec();
        let err = Vbd::new(settings).step(&mut sys, 1.0 / 60.0).unwrap_err();
        assert!(
            matches!(err, Error::InvalidParameter { name: n, .. } if n == name),
            "{settings:?}: {err}"
        );
        assert_eq!(sys.positions(), &before[..]);
        assert_eq!(sys.time(), 0.0);
    }
    let err = Vbd::default().step(&mut beam(1e5), f64::NAN).unwrap_err();
    assert!(
        matches!(err, Error::InvalidParameter { name: "h", .. }),
        "{err}"
    );
}

#[test]
fn vertex_blocks_are_the_diagonal_blocks_of_the_fused_element_hessian() {
    use ergon::energies::StVK;
    use ergon::term::{Elements, Term, packed_index, packed_len};
    // A spring (default: blocks of `evaluate`) and tets with the
    // hand-coded per-vertex path, at a state where StVK is indefinite
    // (compressed), with and without projection.
    struct Spring;
    impl Stencil<2, 6> for Spring {
        fn energy<T: Real>(&self, x: &[Vector3<T>; 2]) -> T {
            let s = norm(&(x[1] - x[0])) - 1.0;
            s * s * s * s + s * s
        }
    }
    let rest = [
        Vector3::zeros(),
        Vector3::x(),
        Vector3::y(),
        Vector3::z(),
        Vector3::new(1.0, 1.0, 1.0),
    ];
    let lame = Lame::from_young_poisson(1e4, 0.3).unwrap();
    let tets = [[0, 1, 2, 3], [1, 2, 3, 4]];
    let stvk: Vec<_> = tets
        .iter()
        .map(|t| Tet4::new(&t.map(|v| rest[v]), StVK::new(lame)).unwrap())
        .collect();
    let nh: Vec<_> = tets
        .iter()
        .map(|t| Tet4::new(&t.map(|v| rest[v]), NeoHookean::new(lame)).unwrap())
        .collect();
    let terms: Vec<Box<dyn Term>> = vec![
        Box::new(Elements::new("stvk", tets.to_vec(), stvk).unwrap()),
        Box::new(Elements::new("nh", tets.to_vec(), nh).unwrap()),
        Box::new(Elements::new("spring", vec![[0, 4], [1, 3]], vec![Spring, Spring]).unwrap()),
    ];
    let x: Vec<f64> = rest
        .iter()
        .enumerate()
        .flat_map(|(v, p)| {
            let q = p * 0.55 + Vector3::new(0.03 * v as f64, -0.02 * (v * v) as f64, 0.01);
            [q.x, q.y, q.z]
        })
        .collect();
    for term in &terms {
        let k = term.block_size();
        let mut g = vec![0.0; term.len() * k];
        let mut h = vec![0.0; term.len() * packed_len(k)];
        // Round-off is relative to the element's largest exact entry.
        term.hessians(&x, &mut g, &mut h, Projection::None);
        let exact = h.clone();
        for projection in [Projection::None, Projection::Abs, Projection::Clamp(0.0)] {
            term.hessians(&x, &mut g, &mut h, projection);
            for e in 0..term.len() {
                for a in 0..k / 3 {
                    let b = term.vertex_block(&x, e, a, projection).unwrap();
                    let full = |i: usize, j: usize| {
                        let (r, c) = (3 * a + i.max(j), 3 * a + i.min(j));
                        h[packed_len(k) * e + packed_index(k, r, c)]
                    };
                    let scale = exact[packed_len(k) * e..packed_len(k) * (e + 1)]
                        .iter()
                        .fold(1e-30f64, |m, v| m.max(v.abs()));
                    for i in 0..3 {
                        let gi = g[k * e + 3 * a + i];
                        assert!(
                            (b.gradient[i] - gi).abs() <= 1e-12 * gi.abs().max(scale),
                            "{} e{e} v{a} {projection:?}: gradient {} vs {gi}",
                            term.name(),
                            b.gradient[i]
                        );
                        for j in 0..3 {
                            assert!(
                                (b.hessian[(i, j)] - full(i, j)).abs() <= 1e-12 * scale,
                                "{} e{e} v{a} {projection:?}: H[{i},{j}] {} vs {}",
                                term.name(),
                                b.hessian[(i, j)],
                                full(i, j)
                            );
                        }
                    }
                }
            }
        }
    }
}
