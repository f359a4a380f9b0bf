//! Per-call cost of element evaluation, measured on the exact method the
//! assembly calls: `Stencil::evaluate` of a `Tet4` (one call to the
//! material's `EnergyDensity::evaluate`, mapped to the 12 coordinates).
//!
//! Run with `cargo bench --bench elements` (results: BENCHMARKS.md). Groups:
//! - `newton/<model>`: `Tet4::evaluate(x, Need::Hessian(p))` — value,
//!   gradient and the projected Hessian, what Newton assembles — for
//!   p = `None`, `Clamp(0)` and `Abs`, and `Need::Gradient` (what explicit
//!   integrators and line searches call), for every family of material:
//!   hand-coded (the built-ins), ψ(F) only (the AD default: one tape pass
//!   over the 9 entries of F, then the PSD test / numeric projection), and
//!   invariants (`IsotropicDensity`: AD over I₁, I₂, J, closed-form chain
//!   rule and analytic projection). Compare each with `hand-NeoHookean` in
//!   the same run.
//! - `materials/<model>`: ψ, ψ + P and ψ + P + ∂P/∂F at one fixed F,
//!   hand-coded against `ergon::ad` (the per-density figures of earlier
//!   sessions).
//! - `newton-path/<model>`: the principal-stretch and fiber families on
//!   the same call, with `Abs`.
//! - `svd3/chained-x64`: 64 dependent calls of the 3 × 3 SVD (its latency,
//!   which the stretch family's evaluation waits for).
//!
//! Adding a family (principal stretches, anisotropic invariants, …): append
//! `newton_family(c, "name", material)` to [`newton`] below (the HOOK
//! comment); nothing else is needed.

use criterion::measurement::WallTime;
use criterion::{BenchmarkGroup, Criterion, criterion_group, criterion_main};
use ergon::ad::{self, AdOnly};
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

/// The seed's Neo-Hookean written in invariants ([`IsotropicDensity`]): AD
/// over the 3 invariants and the framework's closed-form chain rule to F,
/// no hand-coded derivative anywhere.
#[path = "../tests/common/invariant_models.rs"]
mod invariant_models;
use invariant_models::NeoHookeanInv as NeoHookeanInvariants;
#[path = "../tests/common/fiber_psi.rs"]
mod fiber_psi;
use fiber_psi::{FiberPsi, FiberPsiI4};

fn lame() -> Lame {
    Lame::from_young_poisson(1e5, 0.4).expect("valid parameters")
}

/// Yeoh, ψ = Σₖ Cₖ (Ī₁ − 3)ᵏ (k = 1…3) + κ/2 (J − 1)², Ī₁ = J^(−2/3) I₁,
/// as a new user writes it in invariants.
struct Yeoh {
    c: [f64; 3],
    kappa: f64,
}

impl IsotropicDensity for Yeoh {
    fn psi_invariants<T: Real>(&self, inv: &Invariants<T>) -> T {
        if inv.j <= 0.0 {
            return T::from(f64::INFINITY);
        }
        let x = inv.i1 * inv.j.powf(-2.0 / 3.0) - 3.0;
        let dj = inv.j - 1.0;
        x * self.c[0] + x * x * self.c[1] + x * x * x * self.c[2] + dj * dj * (0.5 * self.kappa)
    }
}

/// Gent, ψ = −μ J_m/2 ln(1 − (Ī₁ − 3)/J_m) + κ/2 (J − 1)², in invariants.
struct Gent {
    mu: f64,
    jm: f64,
    kappa: f64,
}

impl IsotropicDensity for Gent {
    fn psi_invariants<T: Real>(&self, inv: &Invariants<T>) -> T {
        if inv.j <= 0.0 {
            return T::from(f64::INFINITY);
        }
        let x = (inv.i1 * inv.j.powf(-2.0 / 3.0) - 3.0) * (1.0 / self.jm);
        if x >= 1.0 {
            return T::from(f64::INFINITY);
        }
        let dj = inv.j - 1.0;
        -(-x).ln_1p() * (0.5 * self.mu * self.jm) + dj * dj * (0.5 * self.kappa)
    }
}

/// A generic, moderately large deformation (det F ≈ 1.1, no symmetry).
fn deformation() -> Matrix3<f64> {
    Matrix3::new(1.2, 0.1, -0.05, 0.02, 0.9, 0.1, 0.03, -0.1, 1.05)
}

fn tet_positions() -> ([Vector3<f64>; 4], [Vector3<f64>; 4]) {
    let rest = [
        Vector3::new(0.0, 0.0, 0.0),
        Vector3::new(1.0, 0.1, 0.0),
        Vector3::new(0.2, 0.9, 0.1),
        Vector3::new(0.1, 0.2, 1.1),
    ];
    let f = deformation();
    let x = rest.map(|p| f * p + Vector3::new(0.5, -0.2, 0.3));
    (rest, x)
}

/// `Tet4<M>::evaluate` for every request the assembly makes.
fn newton_family<M: EnergyDensity>(c: &mut Criterion, name: &str, material: M) {
    let (rest, x) = tet_positions();
    let tet = Tet4::new(&rest, material).expect("non-degenerate");
    let mut g = modest_group(c, &format!("newton/{name}"));
    for (label, projection) in [
        ("none", Projection::None),
        ("clamp0", Projection::Clamp(0.0)),
        ("abs", Projection::Abs),
    ] {
        g.bench_function(format!("hessian-{label}"), |b| {
            b.iter(|| black_box(&tet).evaluate(black_box(&x), Need::Hessian(projection)))
        });
    }
    g.bench_function("gradient", |b| {
        b.iter(|| black_box(&tet).evaluate(black_box(&x), Need::Gradient))
    });
    g.finish();
}

fn newton(c: &mut Criterion) {
    let l = lame();
    let nh = NeoHookean::new(l);
    // Hand-coded (the reference of every ratio).
    newton_family(c, "hand-NeoHookean", nh);
    newton_family(c, "hand-StVK", StVK::new(l));
    newton_family(
        c,
        "hand-StableNeoHookean",
        StableNeoHookean::new(l).expect("valid"),
    );
    newton_family(c, "hand-Corotated", Corotated::new(l));
    // ψ(F) only: the AD default.
    newton_family(c, "psi-NeoHookean", AdOnly(nh));
    newton_family(c, "psi-StVK", AdOnly(StVK::new(l)));
    let fiber = FiberPsi {
        lame: l,
        a: Vector3::new(1.0, 0.3, 0.1).normalize(),
        k1: 2e4,
        k2: 5.0,
    };
    newton_family(c, "psi-Fiber", fiber);
    newton_family(c, "psi-FiberI4", FiberPsiI4(fiber));
    // Invariants (IsotropicDensity).
    newton_family(c, "inv-NeoHookean", NeoHookeanInvariants(l));
    newton_family(
        c,
        "inv-MooneyRivlin",
        MooneyRivlin::from_lame(l, 0.3).expect("valid"),
    );
    let kappa = l.lambda + 2.0 / 3.0 * l.mu;
    newton_family(
        c,
        "inv-Yeoh",
        Yeoh {
            c: [0.5 * l.mu, 0.1 * l.mu, 0.01 * l.mu],
            kappa,
        },
    );
    newton_family(
        c,
        "inv-Gent",
        Gent {
            mu: l.mu,
            jm: 10.0,
            kappa,
        },
    );
    // HOOK: principal-stretch and anisotropic families go here, e.g.
    // newton_family(c, "stretch-Ogden", Ogden::new(..));
    // newton_family(c, "aniso-HGO", Hgo::new(..));
}

fn bench_material<M: EnergyDensity>(c: &mut Criterion, name: &str, m: &M) {
    let f = deformation();
    let mut g = modest_group(c, &format!("materials/{name}"));
    g.bench_function("psi", |b| b.iter(|| m.psi(black_box(&f))));
    g.bench_function("psi+P/hand", |b| {
        b.iter(|| m.evaluate::<3, 9>(black_box(&f), Need::Gradient))
    });
    g.bench_function("psi+P/ad", |b| {
        b.iter(|| ad::evaluate::<_, 3, 9>(m, black_box(&f), Need::Gradient))
    });
    g.bench_function("psi+P+tangent/hand", |b| {
        b.iter(|| m.evaluate::<3, 9>(black_box(&f), Need::Hessian(Projection::None)))
    });
    g.bench_function("psi+P+tangent/ad", |b| {
        b.iter(|| ad::psi_stress_tangent::<_, 3, 9>(m, black_box(&f)))
    });
    g.finish();
}

fn materials(c: &mut Criterion) {
    let l = lame();
    bench_material(c, "NeoHookean", &NeoHookean::new(l));
    bench_material(c, "StVK", &StVK::new(l));
    bench_material(c, "Corotated", &Corotated::new(l));
    bench_material(
        c,
        "StableNeoHookean",
        &StableNeoHookean::new(l).expect("valid"),
    );
    bench_material(c, "LinearElastic", &LinearElastic::new(l));
    bench_material(c, "Arap", &Arap::new(l));
}

// ---------------------------------------------------------------------------
// Principal-stretch and anisotropic materials on the Newton path (issue 10,
// items 3–4): `Tet4::evaluate(x, Need::Hessian(Projection::Abs))`, the
// call the assembly makes, against the hand-coded Neo-Hookean in the same
// run. Run: `cargo bench --bench elements -- newton-path/`.
// ---------------------------------------------------------------------------

/// The HGO fiber model written as ψ(F) only, as a new user would: every
/// derivative from the trait's AD defaults.
struct HgoPsiOnly {
    lame: Lame,
    k1: f64,
    k2: f64,
    a: Vector3<f64>,
}

impl EnergyDensity for HgoPsiOnly {
    fn psi<T: Real, const D: usize>(&self, f: &SMatrix<T, D, D>) -> T {
        let j = det(f);
        if j <= 0.0 {
            return T::from(f64::INFINITY);
        }
        let ln_j = j.ln();
        let (mu, lambda) = (self.lame.mu, self.lame.lambda);
        let mut psi =
            (first_invariant(f) - D as f64) * (0.5 * mu) - ln_j * mu + ln_j * ln_j * (0.5 * lambda);
        let fa = SVector::<T, D>::from_fn(|i, _| {
            (0..D).fold(T::zero(), |s, k| s + f[(i, k)] * self.a[k])
        });
        let e = fa.iter().fold(T::zero(), |s, &x| s + x * x) - 1.0;
        if e > 0.0 {
            psi += ((e * e * self.k2).exp() - 1.0) * (0.5 * self.k1 / self.k2);
        }
        psi
    }
}

fn newton_path(c: &mut Criterion) {
    let rest = [
        Vector3::new(0.0, 0.0, 0.0),
        Vector3::new(1.0, 0.1, 0.0),
        Vector3::new(0.2, 0.9, 0.1),
        Vector3::new(0.1, 0.2, 1.1),
    ];
    let f = deformation();
    let x = rest.map(|p| f * p + Vector3::new(0.5, -0.2, 0.3));
    let l = lame();
    let mut g = modest_group(c, "newton-path");
    fn case<M: EnergyDensity>(
        g: &mut BenchmarkGroup<'_, WallTime>,
        name: &str,
        rest: &[Vector3<f64>; 4],
        x: &[Vector3<f64>; 4],
        m: M,
    ) {
        let tet = Tet4::new(rest, m).expect("non-degenerate");
        g.bench_function(name, |b| {
            b.iter(|| black_box(&tet).evaluate(black_box(x), Need::Hessian(Projection::Abs)))
        });
    }
    case(&mut g, "NeoHookean/hand", &rest, &x, NeoHookean::new(l));
    let mu1 = 2.0 * l.mu / 1.7 * 0.9;
    let ogden = Ogden::new(
        &[(mu1, 1.7), (-0.1 * l.mu, -2.0)],
        l.lambda + mu1 - 0.1 * l.mu,
    )
    .expect("valid");
    case(&mut g, "Ogden-2-terms/stretches", &rest, &x, ogden);
    case(
        &mut g,
        "Ogden-1-term/stretches",
        &rest,
        &x,
        Ogden::from_lame(l, 1.7).expect("valid"),
    );
    case(
        &mut g,
        "SymmetricDirichlet/stretches",
        &rest,
        &x,
        SymmetricDirichlet::new(l.mu).expect("valid"),
    );
    case(&mut g, "Corotated/stretches", &rest, &x, Corotated::new(l));
    case(&mut g, "Arap/stretches", &rest, &x, Arap::new(l));
    let (k1, k2) = (2.0 * l.mu, 1.5);
    let hgo = HolzapfelGasserOgden::new(l, k1, k2, 0.0, Vector3::x()).expect("valid");
    case(&mut g, "HGO/anisotropic-invariants", &rest, &x, hgo);
    case(
        &mut g,
        "HGO/psi-only",
        &rest,
        &x,
        HgoPsiOnly {
            lame: l,
            k1,
            k2,
            a: Vector3::x(),
        },
    );
    g.finish();
}

/// The latency of the 3 × 3 SVD every stretch-family evaluation starts
/// with: 64 calls per iteration, each one's input depending on the last
/// one's output (an addition of σ₃ · 10⁻³⁰⁰, which leaves F's bits as
/// they are), so that calls cannot overlap; time per iteration / 64 is
/// one call's latency. Run: `cargo bench --bench elements -- svd3/`.
fn svd3_latency(c: &mut Criterion) {
    let f0 = deformation();
    let mut g = modest_group(c, "svd3");
    g.bench_function("chained-x64", |b| {
        b.iter(|| {
            let mut f = f0;
            for _ in 0..64 {
                let s = ergon::projection::svd3(black_box(&f), true).expect("finite");
                f[(0, 0)] = f0[(0, 0)] + s.sigma[2] * 1e-300;
            }
            f
        })
    });
    g.finish();
}

criterion_group!(benches, newton, materials, newton_path, svd3_latency);
criterion_main!(benches);
