//! One Newton step of implicit Euler on a Neo-Hookean tet grid: assembly
//! (projected Hessian + mass diagonal) + sparse Cholesky factorization
//! (symbolic analysis reused) + solve; PCG for comparison, and the product
//! with A that each CG iteration makes (`pcg product`,
//! `BlockCsc3::mat_vec_dot`); 1 vs 2 threads.
//!
//! `cargo bench --bench newton` (`ERGON_BENCH_SIZES`, default 10,20; every
//! default size is 4 under `cargo test --benches`, which runs each bench once).
//! Same problem as `benches/assembly.rs`, h = 1/30 s, density 1000.
//!
//! Group `implicit_step`: whole implicit Euler steps of the issue-11 cube
//! (`tet_box([n; 3])`, Neo-Hookean E = 5·10⁵ Pa, ν = 0.4, ρ = 1000, clamped
//! at x = 0, gravity, h = 1/60 s, 2 steps from rest, default Newton
//! settings) per linear solver and thread count; the time is per step, and
//! the Newton and linear iterations of each step are printed.
//! `ERGON_STEP_SIZES` (default 20), `ERGON_STEP_SOLVERS` (default
//! `cholesky,pcg,auto`), `ERGON_STEP_THREADS` (default `1,2`),
//! `ERGON_STEP_PROJECTION` (`abs`, Newton's default; `none`; `clamp`),
//! `ERGON_STEP_POLICY` (`when_indefinite`, Newton's default; `always`),
//! `ERGON_STEP_MATERIALS` (default `neo_hookean`; `psi_fiber` is issue 10's
//! whole-step case: a fiber-reinforced Neo-Hookean written as ψ(F) only,
//! see [`cube_of`]); an empty
//! `ERGON_BENCH_SIZES=` skips the first group.
//!
//! Group `vbd`: one 1/60 s frame from rest of the same cube with Vertex
//! Block Descent ([`Vbd`]) per sweep count (`ERGON_VBD_SWEEPS`, default
//! `10,100`), Chebyshev ρ (`ERGON_VBD_RHO`, default `0,0.95`) and thread
//! count (`ERGON_VBD_THREADS`, default `1,2`; under `cargo test --benches`
//! a 4³ cube, 10 sweeps, ρ = 0.95, 1 thread); before timing, it prints the
//! displacement error ‖x_vbd − x_newton‖/‖x_newton − x₀‖ against the
//! converged Newton step (tolerance 10⁻⁹) and the final ‖∇e‖.
//! `ERGON_VBD_GUESS` picks the initial guess (default `adaptive`);
//! `ERGON_VBD_DUMP=path` writes the Newton reference positions for
//! `benches/peers/newton_vbd.py --reference path` (NVIDIA newton's
//! `SolverVBD` on the same mesh). `ERGON_VBD_SIZES=` (empty) skips the
//! group; `ERGON_STEP_SIZES=` skips `implicit_step`.

use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use ergon::System;
use ergon::assembly::Assembly;
use ergon::energies::NeoHookean;
use ergon::implicit_euler::ImplicitEuler;
use ergon::integrate::vbd::{InitialGuess, Vbd, VbdSettings};
use ergon::integrator::Integrator;
use ergon::linalg::block_csc::BlockCsc3;
use ergon::linear_solver::{Auto, Cholesky, LinearSolver, Pcg};
use ergon::mesh::tet_box;
use ergon::newton::{Newton, NewtonSettings, ProjectionPolicy};
use ergon::prelude::*;
use std::time::{Duration, Instant};

#[path = "../tests/common/fiber_psi.rs"]
mod fiber_psi;
use fiber_psi::{FiberPsi, FiberPsiI4, FiberPsiSmooth};

fn problem(n: usize) -> System {
    let mut sys = System::new();
    let mesh = tet_box([n; 3], Vector3::new(1.0, 1.0, 1.0));
    let lame = Lame::from_young_poisson(1e5, 0.4).unwrap();
    sys.add_tet_mesh("tets", &mesh, NeoHookean::new(lame), 1000.0)
        .unwrap();
    for v in 0..sys.num_vertices() {
        let p = sys.position(v);
        let q = Vector3::new(
            p.x * 1.1 + 0.05 * (3.0 * p.y).sin(),
            p.y + 0.08 * (2.0 * p.x).sin() * p.z,
            p.z * 0.95 + 0.06 * (2.5 * p.x + p.y).cos(),
        );
        sys.positions_mut()[3 * v..3 * v + 3].copy_from_slice(q.as_slice());
    }
    sys.fix_vertex(0).unwrap();
    sys
}

/// `true` under `cargo bench`; `cargo test --benches` runs every bench
/// once, without `--bench`, and the defaults below then pick a 4³ cube so
/// that the test run stays short.
fn full_run() -> bool {
    std::env::args().any(|a| a == "--bench")
}

fn sizes() -> Vec<usize> {
    std::env::var("ERGON_BENCH_SIZES")
        .ok()
        .map(|s| s.split(',').filter_map(|t| t.trim().parse().ok()).collect())
        .unwrap_or_else(|| if full_run() { vec![10, 20] } else { vec![4] })
}

/// Assembles the incremental-potential Hessian (M/h² + projected ∇²W) and
/// the right-hand side −∇e at x̂ = x (v = 0).
fn assemble(sys: &System, asm: &mut Assembly, x: &[f64], g: &mut [f64], rhs: &mut [f64], h: f64) {
    asm.gradient_hessian(sys, x, g, Projection::Abs).unwrap();
    for (i, &d) in asm.free_dofs().iter().enumerate() {
        rhs[i] = -g[d];
    }
    asm.add_diagonal(|d| sys.masses()[d / 3] / (h * h));
}

fn bench(c: &mut Criterion) {
    let mut group = c.benchmark_group("newton_step");
    group
        .sample_size(10)
        .warm_up_time(Duration::from_millis(500))
        .measurement_time(Duration::from_secs(5));
    let h = 1.0 / 30.0;
    for n in sizes() {
        let sys = problem(n);
        let x = sys.positions().to_vec();
        let tets = 6 * n * n * n;
        for threads in [1, 2] {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap();
            let mut asm = Assembly::new(&sys).unwrap();
            let mut g = vec![0.0; sys.num_dofs()];
            let m = sys.num_dofs() - 3;
            let mut rhs = vec![0.0; m];
            let mut d = vec![0.0; m];
            let mut chol = Cholesky::new();
            pool.install(|| {
                assemble(&sys, &mut asm, &x, &mut g, &mut rhs, h);
                let t = Instant::now();
                chol.solve(asm.hessian(), &rhs, &mut d).unwrap();
                eprintln!(
                    "{tets} tets, {threads} thr: first Cholesky solve (ordering + symbolic + numeric) {:.3?}, nnz(H) = {}, factor values {}",
                    t.elapsed(),
                    asm.hessian().val().len(),
                    chol.factor_len()
                );
                let mut amd = Cholesky::new();
                amd.ordering = ergon::linear_solver::FillOrdering::Amd;
                let t = Instant::now();
                amd.solve(asm.hessian(), &rhs, &mut d).unwrap();
                let first = t.elapsed();
                let t = Instant::now();
                amd.solve(asm.hessian(), &rhs, &mut d).unwrap();
                eprintln!(
                    "  AMD for comparison: first solve {first:.3?}, refactor+solve {:.3?}, factor values {}",
                    t.elapsed(),
                    amd.factor_len()
                );
            });
            let id = |what: &str| BenchmarkId::new(what, format!("{tets}tets/{threads}thr"));
            group.bench_function(id("assemble+cholesky+solve"), |b| {
                b.iter(|| {
                    pool.install(|| {
                        assemble(&sys, &mut asm, &x, &mut g, &mut rhs, h);
                        chol.solve(asm.hessian(), &rhs, &mut d).unwrap()
                    })
                })
            });
            group.bench_function(id("cholesky numeric+solve only"), |b| {
                b.iter(|| pool.install(|| chol.solve(asm.hessian(), &rhs, &mut d).unwrap()))
            });
            let mut pcg = Pcg::new(1e-6, 10_000);
            let info = pool.install(|| pcg.solve(asm.hessian(), &rhs, &mut d).unwrap());
            eprintln!("{tets} tets: PCG(1e-6) iterations {}", info.iterations);
            group.bench_function(id("assemble+pcg(1e-6)"), |b| {
                b.iter(|| {
                    pool.install(|| {
                        assemble(&sys, &mut asm, &x, &mut g, &mut rhs, h);
                        pcg.solve(asm.hessian(), &rhs, &mut d).unwrap()
                    })
                })
            });
            // The product CG makes once per iteration, on PCG's 3×3-block
            // copy of this Hessian.
            let mut blocks = BlockCsc3::new();
            blocks.update(asm.hessian()).unwrap();
            let mut q = vec![0.0; m];
            let mut partial = vec![[0.0; 2]; m.div_ceil(3 * 1024)];
            group.bench_function(id("pcg product"), |b| {
                b.iter(|| pool.install(|| blocks.mat_vec_dot(&rhs, &mut q, &mut partial)))
            });
        }
    }
    group.finish();
}

/// The issue-11 benchmark cube (see the module docs), at rest.
fn cube(n: usize) -> System {
    cube_of(n, "neo_hookean")
}

/// The cube with the material `material`: `neo_hookean` (the built-in,
/// hand-coded), `psi_fiber` (the same Neo-Hookean plus a fiber term along
/// the cantilever's axis x, k₁ = μ, k₂ = 5, written as ψ(F) only: every
/// derivative from AD; `tests/common/fiber_psi.rs`), `psi_fiber_i4` (the
/// same with I₄ from the prelude's `fourth_invariant`) or `psi_fiber_smooth`
/// (the fiber term for every I₄, not only in tension: no switch at I₄ = 1,
/// which isolates what the switch costs Newton).
fn cube_of(n: usize, material: &str) -> System {
    let mesh = tet_box([n; 3], Vector3::new(1.0, 1.0, 1.0));
    let mut sys = System::new();
    let lame = Lame::from_young_poisson(5e5, 0.4).unwrap();
    let fiber = FiberPsi {
        lame,
        a: Vector3::x(),
        k1: lame.mu,
        k2: 5.0,
    };
    let body = match material {
        "neo_hookean" => sys.add_tet_mesh("cube", &mesh, NeoHookean::new(lame), 1000.0),
        "psi_fiber" => sys.add_tet_mesh("cube", &mesh, fiber, 1000.0),
        "psi_fiber_smooth" => sys.add_tet_mesh("cube", &mesh, FiberPsiSmooth(fiber), 1000.0),
        "psi_fiber_i4" => sys.add_tet_mesh("cube", &mesh, FiberPsiI4(fiber), 1000.0),
        other => panic!("unknown material {other}"),
    }
    .unwrap();
    for v in body {
        if sys.position(v).x == 0.0 {
            sys.fix_vertex(v).unwrap();
        }
    }
    sys.set_gravity(Vector3::new(0.0, 0.0, -9.81)).unwrap();
    sys
}

fn list(var: &str, default: &str) -> Vec<String> {
    std::env::var(var)
        .unwrap_or_else(|_| default.into())
        .split(',')
        .map(|t| t.trim().to_string())
        .filter(|t| !t.is_empty())
        .collect()
}

fn solver(name: &str) -> Box<dyn LinearSolver> {
    match name {
        "cholesky" => Box::new(Cholesky::new()),
        "pcg" => Box::new(Pcg::inexact_newton()),
        "pcg-fixed" => Box::new(Pcg::new(1e-8, 10_000)),
        "auto" => Box::new(Auto::new()),
        other => panic!("unknown solver {other}"),
    }
}

/// Newton's default settings, with the element projection from
/// `ERGON_STEP_PROJECTION` (`abs`, the default; `none`; `clamp`) and the
/// policy from `ERGON_STEP_POLICY` (`when_indefinite`, the default;
/// `always`: projected Newton).
fn step_settings() -> NewtonSettings {
    let projection = match std::env::var("ERGON_STEP_PROJECTION").as_deref() {
        Err(_) | Ok("abs") => Projection::Abs,
        Ok("none") => Projection::None,
        Ok("clamp") => Projection::Clamp(0.0),
        Ok(other) => panic!("unknown projection {other}"),
    };
    let projection_policy = match std::env::var("ERGON_STEP_POLICY").as_deref() {
        Err(_) | Ok("when_indefinite") => ProjectionPolicy::WhenIndefinite,
        Ok("always") => ProjectionPolicy::Always,
        Ok(other) => panic!("unknown projection policy {other}"),
    };
    NewtonSettings {
        projection,
        projection_policy,
        ..NewtonSettings::default()
    }
}

fn bench_step(c: &mut Criterion) {
    let mut group = c.benchmark_group("implicit_step");
    group
        .sample_size(10)
        .sampling_mode(criterion::SamplingMode::Flat)
        .warm_up_time(Duration::from_millis(100))
        .measurement_time(Duration::from_secs(5));
    let h = 1.0 / 60.0;
    let materials = list("ERGON_STEP_MATERIALS", "neo_hookean");
    let size = if full_run() { "20" } else { "4" };
    for (n, material) in list("ERGON_STEP_SIZES", size).iter().flat_map(|n| {
        materials
            .iter()
            .map(move |m| (n.parse::<usize>().unwrap(), m))
    }) {
        let rest = cube_of(n, material);
        for name in list("ERGON_STEP_SOLVERS", "cholesky,pcg,auto") {
            for threads in list("ERGON_STEP_THREADS", "1,2") {
                let threads: usize = threads.parse().unwrap();
                let pool = rayon::ThreadPoolBuilder::new()
                    .num_threads(threads)
                    .build()
                    .unwrap();
                let mut euler =
                    ImplicitEuler::new(Newton::with_solver(step_settings(), solver(&name)));
                let mut sys = cube_of(n, material);
                // One untimed pair of steps: analysis, workspaces, and the
                // iteration counts of the timed steps (deterministic).
                pool.install(|| {
                    for k in 0..2 {
                        let t = Instant::now();
                        let r = euler.step(&mut sys, h).unwrap();
                        let newton = r.newton.as_ref().unwrap();
                        eprintln!(
                            "{} tets, {material}, {name}, {threads} thr, step {}: {:.3?}, {} Newton its, {} linear its, converged {}",
                            6 * n * n * n,
                            k + 1,
                            t.elapsed(),
                            newton.num_iterations(),
                            newton.linear_iterations(),
                            r.converged
                        );
                    }
                });
                let id = BenchmarkId::new(
                    format!("{material}/{name}"),
                    format!("{}tets/{threads}thr", 6 * n * n * n),
                );
                group.bench_function(id, |b| {
                    b.iter_custom(|iters| {
                        let mut total = Duration::ZERO;
                        for _ in 0..iters {
                            sys.positions_mut().copy_from_slice(rest.positions());
                            sys.velocities_mut().fill(0.0);
                            let t = Instant::now();
                            pool.install(|| {
                                for _ in 0..2 {
                                    euler.step(&mut sys, h).unwrap();
                                }
                            });
                            total += t.elapsed();
                        }
                        total / 2
                    })
                });
            }
        }
    }
    group.finish();
}

fn distance(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y) * (x - y))
        .sum::<f64>()
        .sqrt()
}

/// `ERGON_VBD_GUESS`: `adaptive` (default), `inertia`, `prediction` or `current`.
fn guess() -> InitialGuess {
    match std::env::var("ERGON_VBD_GUESS").as_deref() {
        Ok("inertia") => InitialGuess::Inertia,
        Ok("prediction") => InitialGuess::Prediction,
        Ok("current") => InitialGuess::Current,
        _ => InitialGuess::Adaptive,
    }
}

fn bench_vbd(c: &mut Criterion) {
    let mut group = c.benchmark_group("vbd");
    group
        .sample_size(10)
        .sampling_mode(criterion::SamplingMode::Flat)
        .warm_up_time(Duration::from_millis(100))
        .measurement_time(Duration::from_secs(3));
    let h = 1.0 / 60.0;
    // Under `cargo test --benches`, a small cube and one setting.
    let pick = |full: &'static str, test: &'static str| if full_run() { full } else { test };
    for n in list("ERGON_VBD_SIZES", pick("20", "4")) {
        let n: usize = n.parse().unwrap();
        let tets = 6 * n * n * n;
        let rest = cube(n);
        let x0 = rest.positions().to_vec();
        // The converged Newton step from rest (the reference).
        let mut newton_sys = cube(n);
        let mut euler = ImplicitEuler::with_settings(NewtonSettings {
            tolerance: 1e-9,
            ..NewtonSettings::default()
        });
        let t = Instant::now();
        let r = euler.step(&mut newton_sys, h).unwrap();
        let newton = r.newton.as_ref().unwrap();
        eprintln!(
            "{tets} tets: converged Newton step (tolerance 1e-9) {:.3?}, {} Newton its, converged {}, ‖x_newton − x₀‖ = {:.4e}",
            t.elapsed(),
            newton.num_iterations(),
            r.converged,
            distance(newton_sys.positions(), &x0)
        );
        let reference = newton_sys.positions().to_vec();
        if let Ok(path) = std::env::var("ERGON_VBD_DUMP") {
            // For benches/peers/newton_vbd.py --reference: one vertex per line.
            let text: String = reference
                .chunks(3)
                .map(|p| format!("{:.17e} {:.17e} {:.17e}\n", p[0], p[1], p[2]))
                .collect();
            std::fs::write(&path, text).unwrap();
        }
        let scale = distance(&reference, &x0);
        for sweeps in list("ERGON_VBD_SWEEPS", pick("10,100", "10")) {
            let sweeps: usize = sweeps.parse().unwrap();
            for rho in list("ERGON_VBD_RHO", pick("0,0.95", "0.95")) {
                let rho: f64 = rho.parse().unwrap();
                for threads in list("ERGON_VBD_THREADS", pick("1,2", "1")) {
                    let threads: usize = threads.parse().unwrap();
                    let pool = rayon::ThreadPoolBuilder::new()
                        .num_threads(threads)
                        .build()
                        .unwrap();
                    let mut vbd = Vbd::new(VbdSettings {
                        initial_guess: guess(),
                        ..VbdSettings::new(sweeps, rho)
                    });
                    let mut sys = cube(n);
                    let t = Instant::now();
                    let r = pool.install(|| vbd.advance(&mut sys, h).unwrap());
                    eprintln!(
                        "{tets} tets, VBD {sweeps} sweeps, rho {rho}, {threads} thr: first frame {:.3?}, error vs Newton {:.2}%, {r}",
                        t.elapsed(),
                        100.0 * distance(sys.positions(), &reference) / scale
                    );
                    let id = BenchmarkId::new(
                        format!("{sweeps}sweeps/rho{rho}"),
                        format!("{tets}tets/{threads}thr"),
                    );
                    group.bench_function(id, |b| {
                        b.iter_custom(|iters| {
                            let mut total = Duration::ZERO;
                            for _ in 0..iters {
                                sys.positions_mut().copy_from_slice(rest.positions());
                                sys.velocities_mut().fill(0.0);
                                sys.set_time(0.0);
                                let t = Instant::now();
                                pool.install(|| vbd.advance(&mut sys, h).unwrap());
                                total += t.elapsed();
                            }
                            total
                        })
                    });
                }
            }
        }
    }
    group.finish();
}

criterion_group!(benches, bench, bench_step, bench_vbd);
criterion_main!(benches);
