//! MLS-MPM substeps as particle-substeps per second, on the scenes of
//! Taichi 1.7.4's `mpm3d` example (issue 14 has Taichi's figures):
//!
//! - `fluid_8k`: 8,192 particles in [0.15, 0.55]³ on 32³ nodes, dt = 4·10⁻⁴,
//!   ρ = 1, gravity 9.8 along −y, separating walls 3 nodes deep, and the
//!   weakly compressible fluid as a user writes it: ψ = k/2 (J − 1)²,
//!   k = E = 400 (Taichi's pressure is E (J − 1), ours the ψ's
//!   τ = k (J − 1) J I: the same model to first order), with the
//!   [`Liquid`] plasticity (Fₑ = J^{1/3} I, what Taichi's J-only fluid
//!   does; without it F piles up shear and the scene blows up after
//!   ≈ 1,500 steps, see `tests/mpm.rs`);
//! - `fluid_64k`: its 64³ setting, 65,536 particles, dt = 2·10⁻⁴;
//! - `corotated_8k` / `neo_hookean_8k` / `psi_only_neo_hookean_8k`: the
//!   8k scene with E = 400, ν = 0.2 through the built-in Corotated (in
//!   unsigned principal stretches, P through an SVD; Taichi's variant is
//!   fixed-corotated through an SVD, the same ψ for uninverted F), the
//!   hand-coded Neo-Hookean, and a ψ-only
//!   Neo-Hookean through AD.
//!
//! Each at 1 and 2 threads. Particles start at the same pseudo-random
//! positions as a uniform draw (a fixed xorshift), at rest.
//!
//! `cargo bench --bench mpm -- --warm-up-time 1 --measurement-time 3`

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use ergon::energies::{Corotated, NeoHookean};
use ergon::mpm::{Liquid, Material, Mpm};
use ergon::prelude::*;

#[path = "../tests/common/mpm_scene.rs"]
mod mpm_scene;
use mpm_scene::{WeaklyCompressible, mpm3d};

/// ψ-only Neo-Hookean (AD gives P).
struct UserNeoHookean {
    mu: f64,
    lambda: f64,
}

impl EnergyDensity for UserNeoHookean {
    fn psi<T: Real, const D: usize>(&self, f: &SMatrix<T, D, D>) -> T {
        let j = det(f);
        if j <= 0.0 {
            return T::from(f64::INFINITY);
        }
        let ln_j = j.ln();
        (first_invariant(f) - D as f64) * (0.5 * self.mu) - ln_j * self.mu
            + ln_j * ln_j * (0.5 * self.lambda)
    }
}

fn lame() -> Lame {
    Lame::from_young_poisson(400.0, 0.2).expect("valid")
}

fn bench(c: &mut Criterion) {
    type Make = fn() -> Mpm;
    let scenes: [(&str, Make, f64); 5] = [
        (
            "fluid_8k",
            || {
                mpm3d(
                    Material::new(WeaklyCompressible { k: 400.0 }, Liquid).expect("m"),
                    32,
                )
            },
            4e-4,
        ),
        (
            "fluid_64k",
            || {
                mpm3d(
                    Material::new(WeaklyCompressible { k: 400.0 }, Liquid).expect("m"),
                    64,
                )
            },
            2e-4,
        ),
        (
            "corotated_8k",
            || mpm3d(Material::elastic(Corotated::new(lame())).expect("m"), 32),
            4e-4,
        ),
        (
            "neo_hookean_8k",
            || mpm3d(Material::elastic(NeoHookean::new(lame())).expect("m"), 32),
            4e-4,
        ),
        (
            "psi_only_neo_hookean_8k",
            || {
                let l = lame();
                mpm3d(
                    Material::elastic(UserNeoHookean {
                        mu: l.mu,
                        lambda: l.lambda,
                    })
                    .expect("m"),
                    32,
                )
            },
            4e-4,
        ),
    ];
    let filter_threads: Option<usize> = std::env::var("ERGON_BENCH_THREADS")
        .ok()
        .and_then(|s| s.parse().ok());
    let mut group = c.benchmark_group("mpm_substep");
    for (name, make, dt) in scenes {
        for threads in [1, 2] {
            if filter_threads.is_some_and(|t| t != threads) {
                continue;
            }
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .expect("pool");
            let mut mpm = make();
            group.throughput(Throughput::Elements(mpm.particles().len() as u64));
            group.bench_function(format!("{name}/{threads}_threads"), |b| {
                pool.install(|| {
                    b.iter(|| {
                        mpm.step(dt).expect("stable step");
                        // Rewind a scene that has run long (the fluid
                        // settles after ≈ 1 s); the rebuild is not timed
                        // on average: it happens once per 5 000 steps.
                        if mpm.time() > 2.0 {
                            mpm = make();
                        }
                    })
                })
            });
        }
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
