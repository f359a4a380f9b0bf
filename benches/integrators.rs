//! Time per step of every integrator on the same Neo-Hookean block, the
//! largest stable explicit step, and simulated seconds per wall second.
//!
//! `cargo bench --bench integrators` (block of n³ cubes × 6 tets, n from
//! `ERGON_BENCH_N`, default 20 = 48 000 tets, 4 under `cargo test
//! --benches`; Y = 10⁵ Pa, ν = 0.4, ρ = 1000 kg/m³, clamped at x = 0,
//! gravity).

use criterion::{Criterion, criterion_group, criterion_main};
use ergon::System;
use ergon::constraint::EnergyConstraint;
use ergon::energies::NeoHookean;
use ergon::explicit::{RungeKutta, SymplecticEuler};
use ergon::implicit_euler::ImplicitEuler;
use ergon::integrator::Integrator;
use ergon::linearized_implicit_euler::LinearizedImplicitEuler;
use ergon::mesh::tet_box;
use ergon::prelude::*;
use ergon::xpbd::Xpbd;
use std::time::{Duration, Instant};

/// `ERGON_BENCH_N`, by default 20 under `cargo bench` and 4 under `cargo
/// test --benches` (which runs every bench once, without `--bench`, and
/// should stay short).
fn n() -> usize {
    let full_run = std::env::args().any(|a| a == "--bench");
    std::env::var("ERGON_BENCH_N")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(if full_run { 20 } else { 4 })
}

fn material() -> NeoHookean {
    NeoHookean::new(Lame::from_young_poisson(1e5, 0.4).expect("valid"))
}

fn block() -> System {
    let n = n();
    let mesh = tet_box([n, n, n], Vector3::new(1.0, 1.0, 1.0));
    let mut sys = System::new();
    let body = sys
        .add_tet_mesh("block", &mesh, material(), 1000.0)
        .expect("valid mesh");
    for v in body {
        if sys.position(v).x == 0.0 {
            sys.fix_vertex(v).expect("in range");
        }
    }
    sys.set_gravity(Vector3::new(0.0, 0.0, -9.81)).unwrap();
    sys
}

fn xpbd_for(sys: &System) -> Xpbd {
    let mesh = tet_box([n(); 3], Vector3::new(1.0, 1.0, 1.0));
    let tets = mesh
        .tets
        .iter()
        .map(|t| {
            EnergyConstraint(Tet4::new(&t.map(|v| mesh.vertices[v]), material()).expect("valid"))
        })
        .collect();
    let mut xpbd = Xpbd::new(10, 1);
    xpbd.add_constraints("tets", mesh.tets.clone(), tets)
        .expect("valid");
    assert_eq!(sys.num_vertices(), mesh.vertices.len());
    xpbd
}

/// Stable: 100 steps from rest without a typed error and with the kinetic
/// energy below 100 × the gravitational scale m g L.
fn stable(make: &dyn Fn() -> Box<dyn Integrator>, h: f64) -> bool {
    let mut sys = block();
    let scale = 100.0 * sys.total_mass() * 9.81;
    let mut integrator = make();
    (0..100).all(|_| integrator.step(&mut sys, h).is_ok() && sys.kinetic_energy() < scale)
}

/// Largest stable h by bisection in [1e-6, 1e-1] (6 halvings of the bracket
/// on a log scale).
fn largest_stable_step(make: &dyn Fn() -> Box<dyn Integrator>) -> f64 {
    let (mut lo, mut hi) = (1e-6f64, 1e-1f64);
    if !stable(make, lo) {
        return 0.0;
    }
    for _ in 0..6 {
        let mid = (lo * hi).sqrt();
        if stable(make, mid) {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    lo
}

fn bench(c: &mut Criterion) {
    let symplectic = || Box::new(SymplecticEuler::new()) as Box<dyn Integrator>;
    let rk4 = || Box::new(RungeKutta::rk4()) as Box<dyn Integrator>;
    let h_se = largest_stable_step(&symplectic);
    let h_rk4 = largest_stable_step(&rk4);
    println!(
        "largest stable step (100 steps from rest): symplectic Euler {h_se:.3e} s, RK4 {h_rk4:.3e} s"
    );
    let cases: Vec<(&str, f64, Box<dyn Integrator>)> = vec![
        (
            "implicit Euler",
            1.0 / 60.0,
            Box::new(ImplicitEuler::default()),
        ),
        (
            "linearized implicit Euler",
            1.0 / 60.0,
            Box::new(LinearizedImplicitEuler::default()),
        ),
        (
            "symplectic Euler",
            0.9 * h_se,
            Box::new(SymplecticEuler::new()),
        ),
        (
            "forward Euler",
            0.9 * h_se,
            Box::new(RungeKutta::forward_euler()),
        ),
        ("RK4", 0.9 * h_rk4, Box::new(RungeKutta::rk4())),
        (
            "XPBD (10 substeps)",
            1.0 / 60.0,
            Box::new(xpbd_for(&block())),
        ),
    ];
    let mut group = c.benchmark_group(format!("integrators/{}k tets", 6 * n().pow(3) / 1000));
    group
        .sample_size(10)
        .measurement_time(Duration::from_secs(5));
    let mut rows = Vec::new();
    for (name, h, mut integrator) in cases {
        let mut sys = block();
        let mut per_step = Duration::ZERO;
        group.bench_function(name, |b| {
            b.iter_custom(|iters| {
                let start = Instant::now();
                for _ in 0..iters {
                    // A diverging explicit run is reset to rest: cost per step is what counts.
                    if integrator.step(&mut sys, h).is_err() {
                        sys = block();
                    }
                }
                let t = start.elapsed();
                per_step = t / iters as u32;
                t
            })
        });
        rows.push((name, h, per_step));
    }
    group.finish();
    println!(
        "\n| integrator | h [s] | wall time per step | simulated s per wall s |\n|---|---:|---:|---:|"
    );
    for (name, h, t) in rows {
        println!(
            "| {name} | {h:.3e} | {:.3} ms | {:.3} |",
            t.as_secs_f64() * 1e3,
            h / t.as_secs_f64()
        );
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);
