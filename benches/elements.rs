//! Per-call cost of the built-in materials and of a linear tetrahedron,
//! hand-coded kernels against dual-number AD.
//!
//! Run with `cargo bench --bench elements` (results: BENCHMARKS.md). Groups:
//! - `materials`: per model, ψ, ψ + P and ψ + P + ∂P/∂F at one fixed F,
//!   hand-coded (the model's overrides) and by AD (`ergon::ad`);
//!   For Neo-Hookean also `ad-invariants`: the same ψ written as an
//!   [`IsotropicDensity`] (AD over I₁, I₂, J and the closed-form chain rule);
//! - `tet4`: `Tet4<NeoHookean>` energy + gradient (+ Hessian) with the
//!   hand-coded material, with [`AdOnly`], which forwards only ψ so that
//!   every derivative comes from AD (one tape pass over the 9 entries of F),
//!   and with the invariant-space Neo-Hookean.
//!
//! To add a group, write `fn my_group(c: &mut Criterion)` using
//! [`modest_group`] and append it to `criterion_group!` at the bottom.

use criterion::measurement::WallTime;
use criterion::{criterion_group, criterion_main, BenchmarkGroup, Criterion};
use ergon::ad;
use ergon::energies::*;
use ergon::prelude::*;
use std::hint::black_box;
use std::time::Duration;

/// A benchmark group with short warm-up and measurement times, so the whole
/// bench runs in a few minutes.
fn modest_group<'a>(c: &'a mut Criterion, name: &str) -> BenchmarkGroup<'a, WallTime> {
    let mut g = c.benchmark_group(name);
    g.warm_up_time(Duration::from_millis(500));
    g.measurement_time(Duration::from_secs(2));
    g
}

/// Forwards only ψ: P, the tangent and the bundled `psi_stress_tangent` take
/// the trait's AD defaults, exactly what a user material without overrides
/// gets.
struct AdOnly<M>(M);

impl<M: EnergyDensity> EnergyDensity for AdOnly<M> {
    fn psi<T: Real, const D: usize>(&self, f: &SMatrix<T, D, D>) -> T {
        self.0.psi(f)
    }
}

/// The seed's Neo-Hookean written in invariants ([`IsotropicDensity`]): AD
/// over the 3 invariants and the framework's closed-form chain rule to F,
/// no hand-coded derivative anywhere.
#[path = "../tests/common/invariant_models.rs"]
mod invariant_models;
use invariant_models::NeoHookeanInv as NeoHookeanInvariants;

fn lame() -> Lame {
    Lame::from_young_poisson(1e5, 0.4).expect("valid parameters")
}

/// A generic, moderately large deformation (det F ≈ 1.1, no symmetry).
fn deformation() -> Matrix3<f64> {
    Matrix3::new(1.2, 0.1, -0.05, 0.02, 0.9, 0.1, 0.03, -0.1, 1.05)
}

fn bench_material<M: EnergyDensity>(c: &mut Criterion, name: &str, m: &M) {
    let f = deformation();
    let mut g = modest_group(c, name);
    g.bench_function("psi", |b| b.iter(|| m.psi(black_box(&f))));
    g.bench_function("psi+P/hand", |b| {
        b.iter(|| {
            let f = black_box(&f);
            (m.psi(f), m.first_piola(f))
        })
    });
    g.bench_function("psi+P/ad", |b| {
        b.iter(|| {
            let f = black_box(&f);
            (m.psi(f), ad::first_piola(m, f))
        })
    });
    g.bench_function("psi+P+tangent/hand", |b| {
        b.iter(|| m.psi_stress_tangent::<3, 9>(black_box(&f)))
    });
    g.bench_function("psi+P+tangent/ad", |b| {
        b.iter(|| ad::psi_stress_tangent::<_, 3, 9>(m, black_box(&f)))
    });
    g.finish();
}

fn materials(c: &mut Criterion) {
    let l = lame();
    bench_material(c, "NeoHookean", &NeoHookean::new(l));
    let inv = NeoHookeanInvariants(l);
    let f = deformation();
    let mut g = modest_group(c, "NeoHookean");
    g.bench_function("psi+P+tangent/ad-invariants", |b| {
        b.iter(|| inv.psi_stress_tangent::<3, 9>(black_box(&f)))
    });
    g.finish();
    bench_material(c, "StVK", &StVK::new(l));
    bench_material(c, "Corotated", &Corotated::new(l));
    bench_material(
        c,
        "StableNeoHookean",
        &StableNeoHookean::new(l).expect("valid"),
    );
    bench_material(c, "LinearElastic", &LinearElastic::new(l));
    bench_material(c, "Arap", &Arap::new(l));
    bench_material(
        c,
        "MooneyRivlin",
        &MooneyRivlin::from_lame(l, 0.3).expect("valid"),
    );
}

fn tet4(c: &mut Criterion) {
    let rest = [
        Vector3::new(0.0, 0.0, 0.0),
        Vector3::new(1.0, 0.1, 0.0),
        Vector3::new(0.2, 0.9, 0.1),
        Vector3::new(0.1, 0.2, 1.1),
    ];
    let f = deformation();
    let x = rest.map(|p| f * p + Vector3::new(0.5, -0.2, 0.3));
    let nh = NeoHookean::new(lame());
    let hand = Tet4::new(&rest, nh).expect("non-degenerate");
    let by_ad = Tet4::new(&rest, AdOnly(nh)).expect("non-degenerate");
    let by_invariants = Tet4::new(&rest, NeoHookeanInvariants(lame())).expect("non-degenerate");
    let mut g = modest_group(c, "Tet4<NeoHookean>");
    g.bench_function("energy+gradient/hand", |b| {
        b.iter(|| {
            let x = black_box(&x);
            (hand.energy(x), hand.gradient(x))
        })
    });
    g.bench_function("energy+gradient/ad", |b| {
        b.iter(|| {
            let x = black_box(&x);
            (by_ad.energy(x), by_ad.gradient(x))
        })
    });
    g.bench_function("hessian/hand", |b| b.iter(|| hand.hessian(black_box(&x))));
    g.bench_function("energy+gradient+hessian/hand", |b| {
        b.iter(|| hand.energy_gradient_hessian(black_box(&x)))
    });
    g.bench_function("energy+gradient+hessian/ad", |b| {
        b.iter(|| by_ad.energy_gradient_hessian(black_box(&x)))
    });
    g.bench_function("energy+gradient+hessian/ad-invariants", |b| {
        b.iter(|| by_invariants.energy_gradient_hessian(black_box(&x)))
    });
    g.finish();
}

criterion_group!(benches, materials, tet4);
criterion_main!(benches);
