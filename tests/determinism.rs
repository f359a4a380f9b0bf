//! Bit-identical results for 1, 2 and 3 threads at a size where every
//! parallel code path splits (≥ 20k tets): implicit Euler with each linear
//! solver, the quasi-static solve, and Vertex Block Descent.
//!
//! Ignored by default (minutes): `.ci/run` runs it in the test profile with
//! `cargo test --test determinism -- --ignored` (`--release` is faster locally).

use ergon::System;
use ergon::energies::NeoHookean;
use ergon::implicit_euler::ImplicitEuler;
use ergon::integrate::vbd::{Vbd, VbdSettings};
use ergon::integrator::Integrator;
use ergon::linear_solver::{Auto, Cholesky, LinearSolver, Pcg};
use ergon::mesh::tet_box;
use ergon::newton::{Newton, NewtonSettings};
use ergon::prelude::*;
use ergon::quasi_static::QuasiStatic;

/// A named constructor of a boxed linear solver.
type MakeSolver = fn() -> Box<dyn LinearSolver>;

/// 15³ cubes × 6 = 20 250 Neo-Hookean tets, clamped at x = 0, under gravity.
fn cube() -> System {
    let mesh = tet_box([15; 3], Vector3::new(1.0, 1.0, 1.0));
    assert!(mesh.tets.len() >= 20_000);
    let mut sys = System::new();
    let lame = Lame::from_young_poisson(5e5, 0.4).unwrap();
    let body = sys
        .add_tet_mesh("cube", &mesh, NeoHookean::new(lame), 1000.0)
        .unwrap();
    for v in body {
        if sys.position(v).x == 0.0 {
            sys.fix_vertex(v).unwrap();
        }
    }
    sys.set_gravity(Vector3::new(0.0, 0.0, -9.81)).unwrap();
    sys
}

fn in_pool<T: Send>(threads: usize, f: impl FnOnce() -> T + Send) -> T {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap()
        .install(f)
}

/// Final positions and velocities after 3 implicit Euler steps, as bits.
fn dynamic_run(threads: usize, solver: fn() -> Box<dyn LinearSolver>) -> Vec<u64> {
    in_pool(threads, || {
        let mut sys = cube();
        let mut euler =
            ImplicitEuler::new(Newton::with_solver(NewtonSettings::default(), solver()));
        for _ in 0..3 {
            let r = euler.step(&mut sys, 1.0 / 60.0).unwrap();
            assert!(r.converged, "{r}");
        }
        sys.positions()
            .iter()
            .chain(sys.velocities())
            .map(|v| v.to_bits())
            .collect()
    })
}

fn assert_identical(name: &str, run: impl Fn(usize) -> Vec<u64>) {
    let one = run(1);
    for threads in [2, 3] {
        let other = run(threads);
        let differ = one.iter().zip(&other).filter(|(a, b)| a != b).count();
        assert_eq!(
            differ,
            0,
            "{name}: {differ} of {} values differ between 1 and {threads} threads",
            one.len()
        );
    }
}

#[test]
#[ignore = "release test (20k tets): cargo test --release --test determinism -- --ignored"]
fn implicit_euler_is_bit_identical_for_1_2_3_threads_with_every_solver() {
    let solvers: [(&str, MakeSolver); 5] = [
        ("cholesky", || Box::new(Cholesky::new())),
        ("cholesky split for 2 threads", || {
            let mut c = Cholesky::new();
            c.factor_threads = 2;
            Box::new(c)
        }),
        ("pcg (fixed tolerance)", || Box::new(Pcg::new(1e-8, 10_000))),
        ("pcg (inexact Newton)", || Box::new(Pcg::inexact_newton())),
        ("auto", || Box::new(Auto::new())),
    ];
    for (name, solver) in solvers {
        assert_identical(name, |threads| dynamic_run(threads, solver));
    }
}

#[test]
#[ignore = "release test (20k tets): cargo test --release --test determinism -- --ignored"]
fn quasi_static_is_bit_identical_for_1_2_3_threads() {
    let solvers: [(&str, MakeSolver); 2] = [
        ("cholesky", || Box::new(Cholesky::new())),
        ("pcg", || Box::new(Pcg::inexact_newton())),
    ];
    for (name, solver) in solvers {
        assert_identical(name, |threads| {
            in_pool(threads, || {
                let mut sys = cube();
                let mut qs =
                    QuasiStatic::new(Newton::with_solver(NewtonSettings::default(), solver()));
                qs.load_steps = 2;
                let r = qs.solve(&mut sys).unwrap();
                assert!(r.converged, "{r}");
                sys.positions().iter().map(|v| v.to_bits()).collect()
            })
        });
    }
}

#[test]
#[ignore = "release test (20k tets): cargo test --release --test determinism -- --ignored"]
fn vbd_is_bit_identical_for_1_2_3_threads() {
    assert_identical("vbd", |threads| {
        in_pool(threads, || {
            let mut sys = cube();
            // Chebyshev on, and the adaptive guess with history on step 2.
            let mut vbd = Vbd::new(VbdSettings::new(4, 0.9));
            for _ in 0..2 {
                vbd.step(&mut sys, 1.0 / 60.0).unwrap();
            }
            sys.positions()
                .iter()
                .chain(sys.velocities())
                .map(|v| v.to_bits())
                .collect()
        })
    });
}
