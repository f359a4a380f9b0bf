//! Assembly of a Neo-Hookean tet grid: energy + gradient, + Hessian,
//! + projected Hessian; 1 vs 2 threads.
//!
//! `cargo bench --bench assembly` (set `ERGON_BENCH_SIZES=10,20,30` to
//! choose grids; default 10,20). Grid: n³ cubes × 6 tets of the unit cube,
//! Y = 1e5, ν = 0.4, smoothly deformed, vertex 0 fixed.

use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use ergon::System;
use ergon::assembly::Assembly;
use ergon::energies::NeoHookean;
use ergon::mesh::tet_box;
use ergon::prelude::*;
use std::time::Duration;

/// The benchmark problem: n³ cubes × 6 tets, deformed.
pub fn problem(n: usize) -> System {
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

fn sizes() -> Vec<usize> {
    std::env::var("ERGON_BENCH_SIZES")
        .ok()
        .map(|s| s.split(',').filter_map(|t| t.trim().parse().ok()).collect())
        .unwrap_or_else(|| vec![10, 20])
}

fn bench(c: &mut Criterion) {
    let mut group = c.benchmark_group("assembly");
    group
        .sample_size(10)
        .warm_up_time(Duration::from_millis(500))
        .measurement_time(Duration::from_secs(3));
    for n in sizes() {
        let sys = problem(n);
        let x = sys.positions().to_vec();
        let tets = 6 * n * n * n;
        for threads in [1, 2] {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap();
            let mut asm = pool.install(|| Assembly::new(&sys).unwrap());
            let mut g = vec![0.0; sys.num_dofs()];
            // Build the Hessian pattern once, outside the timings.
            pool.install(|| {
                asm.gradient_hessian(&sys, &x, &mut g, Projection::None)
                    .unwrap()
            });
            let id = |what: &str| BenchmarkId::new(what, format!("{tets}tets/{threads}thr"));
            group.bench_function(id("energy+gradient"), |b| {
                b.iter(|| {
                    pool.install(|| {
                        let e = sys.energy(&x);
                        asm.gradient(&sys, &x, &mut g);
                        e
                    })
                })
            });
            {
                // Element kernels alone (no gather), for the breakdown.
                let term = &sys.terms()[0];
                let mut gb = vec![0.0; term.len() * 12];
                let mut hb = vec![0.0; term.len() * ergon::term::packed_len(12)];
                for (name, p) in [
                    ("element blocks only", Projection::None),
                    ("element blocks only projected(abs)", Projection::Abs),
                ] {
                    group.bench_function(id(name), |b| {
                        b.iter(|| pool.install(|| term.hessians(&x, &mut gb, &mut hb, p)))
                    });
                }
            }
            for (name, p) in [
                ("gradient+hessian", Projection::None),
                ("gradient+hessian projected(abs)", Projection::Abs),
                ("gradient+hessian projected(clamp0)", Projection::Clamp(0.0)),
            ] {
                if n >= 30 && p != Projection::Abs {
                    continue;
                }
                group.bench_function(id(name), |b| {
                    b.iter(|| {
                        pool.install(|| {
                            asm.gradient_hessian(&sys, &x, &mut g, p).unwrap();
                        })
                    })
                });
            }
        }
    }
    group.finish();
}

/// Per-element kernels of the projection, on one deformation gradient.
fn kernels(c: &mut Criterion) {
    let mut group = c.benchmark_group("kernels");
    group
        .sample_size(20)
        .warm_up_time(Duration::from_millis(300))
        .measurement_time(Duration::from_secs(1));
    let m = NeoHookean::new(Lame::from_young_poisson(1e5, 0.4).unwrap());
    // Compressed + sheared (indefinite tangent) and stretched (PSD).
    let compressed = Matrix3::new(0.8, 0.1, 0.0, 0.05, 0.9, 0.1, 0.0, 0.02, 0.85);
    let stretched = Matrix3::new(1.2, 0.05, 0.0, 0.0, 1.1, 0.02, 0.01, 0.0, 1.15);
    for (name, f) in [("compressed", compressed), ("stretched", stretched)] {
        group.bench_function(format!("NH tangent 9x9/{name}"), |b| {
            b.iter(|| m.tangent::<3, 9>(std::hint::black_box(&f)))
        });
        group.bench_function(format!("NH analytic projected tangent (abs)/{name}"), |b| {
            b.iter(|| m.projected_tangent::<3, 9>(std::hint::black_box(&f), Projection::Abs))
        });
        group.bench_function(format!("numeric projection 9x9 (abs)/{name}"), |b| {
            let a = m.tangent::<3, 9>(&f);
            b.iter(|| {
                ergon::projection::project_symmetric(std::hint::black_box(&a), Projection::Abs)
            })
        });
    }
    let tet = ergon::Tet4::new(
        &[Vector3::zeros(), Vector3::x(), Vector3::y(), Vector3::z()],
        m,
    )
    .unwrap();
    let xs = [
        Vector3::zeros(),
        Vector3::new(0.8, 0.05, 0.0),
        Vector3::new(0.1, 0.9, 0.02),
        Vector3::new(0.0, 0.1, 0.85),
    ];
    for (name, p) in [("none", Projection::None), ("abs", Projection::Abs)] {
        group.bench_function(format!("Tet4 NH gradient + hessian 12x12 ({name})"), |b| {
            b.iter(|| tet.gradient_projected_hessian(std::hint::black_box(&xs), p))
        });
    }
    group.bench_function("svd3", |b| {
        b.iter(|| ergon::projection::svd3(std::hint::black_box(&compressed), true))
    });
    group.finish();
}

criterion_group!(benches, bench, kernels);
criterion_main!(benches);
