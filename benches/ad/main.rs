//! AD strategies for ψ, P = ∂ψ/∂F and ∂P/∂F, and for stencil Hessians,
//! against hand-coded kernels, all in one run so that ratios are meaningful.
//!
//! `cargo bench --bench ad` (criterion, 2 s per
//! benchmark; medians in `target/criterion/*/new/estimates.json`). Every
//! strategy is checked against `num_dual::hessian` (≤ 1e-12 relative) before
//! it is timed. The measured numbers are in BENCHMARKS.md ("AD strategies").
//!
//! Strategies for (ψ, P, ∂P/∂F) of a material that only implements ψ:
//! - `num_dual_hessian`: `num_dual::hessian` with `Dual2SVec64<D²>` over vec(F)
//!   (the previous implementation of `ergon::ad::psi_stress_tangent`);
//! - `hyperdual_blocks`: D(D+1)/2 passes of `HyperDualSVec64<D, D>`, one per
//!   pair of columns (a ≤ b) of F, mirrored by symmetry;
//! - `hyperdual_pairs`: D²(D²+1)/2 scalar `HyperDual64` passes, one per
//!   unique Hessian entry;
//! - `dual_of_dualvec`: D passes of `DualVec<DualSVec64<D²>, D>`, i.e.
//!   forward-over-forward per column of F;
//! - `dense_sym_dual`: one pass of a dense second-order dual carrying the
//!   gradient and the packed upper-triangular Hessian (`src/ad/sym_dual2.rs`,
//!   here, built from the library's own scalar macros, which this bench
//!   mounts; it is not part of the library);
//! - `ergon_ad`: `ergon::ad::psi_stress_tangent`, the tape
//!   (`src/ad/tape.rs`);
//! - `invariant_space` (Neo-Hookean, StVK): the same ψ written as an
//!   `IsotropicDensity`, AD over (I₁, I₂, J) and the closed-form chain rule;
//! - `hand_coded`: the material's closed forms (ψ, `first_piola`, `tangent`).
//!
//! `Tet4` energy + gradient + Hessian: `hand_coded` (`Tet4<M>`),
//! `ad_trait_defaults` (a material that implements only ψ: one tape pass),
//! `ad_invariants` (Neo-Hookean, StVK in invariants),
//! `ad_over_12_coordinates` (AD of the stencil energy). Stencils: a spring
//! (N = 2) and a dihedral hinge (N = 4).

/// ergon's second-order scalar plumbing, mounted from the library's sources
/// (their macros name `$crate::ad::…`), and the dense dual built on it.
#[path = "."]
mod ad {
    #[path = "../../src/ad/elementary.rs"]
    mod elementary;
    #[path = "../../src/ad/scalar_traits.rs"]
    mod scalar_traits;
    pub mod sym_dual2;
}

use criterion::{Criterion, black_box, criterion_group, criterion_main};
use ergon::energies::{Corotated, NeoHookean, StVK};
use ergon::prelude::*;
use nalgebra::Const;
use num_dual::{Derivative, DualVec, HyperDual64, HyperDualVec};
use std::time::Duration;

/// A material that forwards only ψ: every derivative comes from the
/// `EnergyDensity` defaults, exactly as for a user material.
struct PsiOnly<M>(M);

impl<M: EnergyDensity> EnergyDensity for PsiOnly<M> {
    fn psi<T: Real, const D: usize>(&self, f: &SMatrix<T, D, D>) -> T {
        self.0.psi(f)
    }
}

type Pst = (f64, Matrix3<f64>, SMatrix<f64, 9, 9>);

/// (a) num-dual's generic Hessian over the 9 entries of F.
fn num_dual_hessian<M: EnergyDensity>(m: &M, f: &Matrix3<f64>) -> Pst {
    let v = SVector::<f64, 9>::from_column_slice(f.as_slice());
    let (psi, g, h) = num_dual::hessian(|v| m.psi(&Matrix3::from_column_slice(v.as_slice())), &v);
    (psi, Matrix3::from_column_slice(g.as_slice()), h)
}

/// (b) One `HyperDualSVec64<3, 3>` pass per pair of columns a ≤ b of F.
fn hyperdual_blocks<M: EnergyDensity>(m: &M, f: &Matrix3<f64>) -> Pst {
    type Hd = HyperDualVec<f64, Const<3>, Const<3>>;
    let mut psi = 0.0;
    let mut p = Matrix3::zeros();
    let mut h = SMatrix::<f64, 9, 9>::zeros();
    for a in 0..3 {
        for b in a..3 {
            let fd = Matrix3::<Hd>::from_fn(|i, j| {
                let mut v = Hd::from_re(f[(i, j)]);
                if j == a {
                    v.eps1 = Derivative::derivative_generic(Const::<3>, Const::<1>, i);
                }
                if j == b {
                    v.eps2 = Derivative::derivative_generic(Const::<1>, Const::<3>, i);
                }
                v
            });
            let r = m.psi(&fd);
            psi = r.re;
            if b == a {
                let g = r.eps1.unwrap_generic(Const::<3>, Const::<1>);
                p.set_column(a, &g);
            }
            let blk = r.eps1eps2.unwrap_generic(Const::<3>, Const::<3>);
            for i in 0..3 {
                for k in 0..3 {
                    h[(i + 3 * a, k + 3 * b)] = blk[(i, k)];
                    h[(k + 3 * b, i + 3 * a)] = blk[(i, k)];
                }
            }
        }
    }
    (psi, p, h)
}

/// (c) One scalar `HyperDual64` pass per unique Hessian entry (45 passes).
fn hyperdual_pairs<M: EnergyDensity>(m: &M, f: &Matrix3<f64>) -> Pst {
    let mut psi = 0.0;
    let mut p = Matrix3::zeros();
    let mut h = SMatrix::<f64, 9, 9>::zeros();
    for r in 0..9 {
        for c in r..9 {
            let fd = Matrix3::<HyperDual64>::from_fn(|i, j| {
                let k = i + 3 * j;
                let mut v = HyperDual64::from_re(f[(i, j)]);
                if k == r {
                    v.eps1 = 1.0;
                }
                if k == c {
                    v.eps2 = 1.0;
                }
                v
            });
            let e = m.psi(&fd);
            psi = e.re;
            if c == r {
                p.as_mut_slice()[r] = e.eps1;
            }
            h[(r, c)] = e.eps1eps2;
            h[(c, r)] = e.eps1eps2;
        }
    }
    (psi, p, h)
}

/// (d) Forward over forward: D passes of `DualVec<DualSVec64<9>, 3>`, the
/// outer dual seeding column c of F, the inner one all 9 entries.
fn dual_of_dualvec<M: EnergyDensity>(m: &M, f: &Matrix3<f64>) -> Pst {
    type Inner = DualVec<f64, Const<9>>;
    type Outer = DualVec<Inner, Const<3>>;
    let mut psi = 0.0;
    let mut p = Matrix3::zeros();
    let mut h = SMatrix::<f64, 9, 9>::zeros();
    for c in 0..3 {
        let fd = Matrix3::<Outer>::from_fn(|i, j| {
            let k = i + 3 * j;
            let inner = Inner::new(
                f[(i, j)],
                Derivative::derivative_generic(Const::<9>, Const::<1>, k),
            );
            let mut v = Outer::from_re(inner);
            if j == c {
                v.eps = Derivative::derivative_generic(Const::<3>, Const::<1>, i);
            }
            v
        });
        let e = m.psi(&fd);
        psi = e.re.re;
        let eps = e.eps.unwrap_generic(Const::<3>, Const::<1>);
        for i in 0..3 {
            p[(i, c)] = eps[i].re;
            let row = eps[i].eps.unwrap_generic(Const::<9>, Const::<1>);
            for k in 0..9 {
                h[(i + 3 * c, k)] = row[k];
            }
        }
    }
    (psi, p, h)
}

/// (e) The packed symmetric dense second-order dual (`SymDual2`): one pass
/// over the 9 entries of F (column-major), gradient and packed Hessian in
/// every intermediate value.
fn dense_sym_dual<M: EnergyDensity>(m: &M, f: &Matrix3<f64>) -> Pst {
    type D2 = ad::sym_dual2::SymDual2<9, 45>;
    let fd = Matrix3::<D2>::from_fn(|i, j| D2::variable(f[(i, j)], i + 3 * j));
    let psi = m.psi(&fd);
    let (mut p, mut a) = (Matrix3::zeros(), SMatrix::<f64, 9, 9>::zeros());
    psi.write_gradient(p.as_mut_slice());
    psi.write_hessian(a.as_mut_slice());
    (psi.value(), p, a)
}

/// (f) The tape: `ergon::ad::psi_stress_tangent`.
fn ergon_ad<M: EnergyDensity>(m: &M, f: &Matrix3<f64>) -> Pst {
    ergon::ad::psi_stress_tangent::<M, 3, 9>(m, f)
}

fn hand_coded<M: EnergyDensity>(m: &M, f: &Matrix3<f64>) -> Pst {
    m.psi_stress_tangent::<3, 9>(f)
}

/// A deformation gradient with stretch, shear and a rotation (det F > 0).
fn sample_f() -> Matrix3<f64> {
    Matrix3::new(1.12, 0.08, -0.05, -0.11, 0.93, 0.07, 0.04, -0.09, 1.05)
}

fn rel_err<const R: usize, const C: usize>(a: &SMatrix<f64, R, C>, b: &SMatrix<f64, R, C>) -> f64 {
    (a - b).amax() / b.amax().max(1e-300)
}

/// Every strategy must agree with num-dual's Hessian before it is timed.
fn check(name: &str, got: &Pst, reference: &Pst) {
    let e = rel_err(&got.1, &reference.1).max(rel_err(&got.2, &reference.2));
    assert!(
        e <= 1e-12 && (got.0 - reference.0).abs() <= 1e-12 * reference.0.abs().max(1.0),
        "{name}: relative error {e:e}"
    );
}

type Strategy<M> = (&'static str, fn(&M, &Matrix3<f64>) -> Pst);

fn bench_material<M: EnergyDensity>(c: &mut Criterion, label: &str, m: M) {
    let f = sample_f();
    let reference = num_dual_hessian(&m, &f);
    let strategies: [Strategy<M>; 7] = [
        ("num_dual_hessian", num_dual_hessian),
        ("hyperdual_blocks", hyperdual_blocks),
        ("hyperdual_pairs", hyperdual_pairs),
        ("dual_of_dualvec", dual_of_dualvec),
        ("dense_sym_dual", dense_sym_dual),
        ("ergon_ad", ergon_ad),
        ("hand_coded", hand_coded),
    ];
    let mut g = c.benchmark_group(format!("psi_stress_tangent/{label}"));
    for (name, s) in strategies {
        check(name, &s(&m, &f), &reference);
        g.bench_function(name, |b| b.iter(|| s(black_box(&m), black_box(&f))));
    }
    g.finish();
}

fn lame() -> Lame {
    Lame::from_young_poisson(1e5, 0.35).unwrap()
}

/// Neo-Hookean and StVK (as `NeoHookean`, `StVK`) written in invariants.
#[path = "../../tests/common/invariant_models.rs"]
mod invariant_models;
use invariant_models::{NeoHookeanInv, StVKInv};

/// (g) The same ψ in invariant space, next to the strategies of `label`.
fn bench_invariants<M: EnergyDensity, I: EnergyDensity>(
    c: &mut Criterion,
    label: &str,
    m: M,
    inv: I,
) {
    let f = sample_f();
    check(
        "invariant_space",
        &inv.psi_stress_tangent::<3, 9>(&f),
        &num_dual_hessian(&m, &f),
    );
    let mut g = c.benchmark_group(format!("psi_stress_tangent/{label}"));
    g.bench_function("invariant_space", |b| {
        b.iter(|| black_box(&inv).psi_stress_tangent::<3, 9>(black_box(&f)))
    });
    g.finish();
}

fn materials(c: &mut Criterion) {
    bench_material(c, "NeoHookean", NeoHookean::new(lame()));
    bench_invariants(
        c,
        "NeoHookean",
        NeoHookean::new(lame()),
        NeoHookeanInv(lame()),
    );
    bench_material(c, "StVK", StVK::new(lame()));
    bench_invariants(c, "StVK", StVK::new(lame()), StVKInv(lame()));
    bench_material(c, "Corotated", Corotated::new(lame()));
}

fn first_order(c: &mut Criterion) {
    let f = sample_f();
    let m = NeoHookean::new(lame());
    let mut g = c.benchmark_group("first_piola/NeoHookean");
    g.bench_function("ergon_ad", |b| {
        b.iter(|| ergon::ad::first_piola(black_box(&m), black_box(&f)))
    });
    g.bench_function("num_dual_gradient", |b| {
        b.iter(|| {
            let v = SVector::<f64, 9>::from_column_slice(black_box(&f).as_slice());
            num_dual::gradient(
                |v| black_box(&m).psi(&Matrix3::from_column_slice(v.as_slice())),
                &v,
            )
        })
    });
    g.bench_function("hand_coded", |b| {
        b.iter(|| black_box(&m).first_piola(black_box(&f)))
    });
    g.finish();
}

fn rest_tet() -> [Vector3<f64>; 4] {
    [
        Vector3::new(0.0, 0.0, 0.0),
        Vector3::new(1.0, 0.1, 0.0),
        Vector3::new(0.2, 0.9, 0.1),
        Vector3::new(0.1, 0.2, 1.1),
    ]
}

fn deformed(rest: &[Vector3<f64>; 4]) -> [Vector3<f64>; 4] {
    let f = sample_f();
    std::array::from_fn(|a| f * rest[a] + Vector3::new(0.3, -0.2, 0.1))
}

fn tet_material<M: EnergyDensity + Clone>(c: &mut Criterion, label: &str, m: M) {
    let rest = rest_tet();
    let x = deformed(&rest);
    let hand = Tet4::new(&rest, m.clone()).unwrap();
    let psi_only = Tet4::new(&rest, PsiOnly(m)).unwrap();
    let r = hand.energy_gradient_hessian(&x);
    for got in [
        psi_only.energy_gradient_hessian(&x),
        ergon::ad::stencil_energy_gradient_hessian(&hand, &x),
    ] {
        assert!(rel_err(&got.2, &r.2) < 1e-8 && rel_err(&got.1, &r.1) < 1e-8);
    }
    let mut g = c.benchmark_group(format!("tet4_energy_gradient_hessian/{label}"));
    g.bench_function("hand_coded", |b| {
        b.iter(|| black_box(&hand).energy_gradient_hessian(black_box(&x)))
    });
    g.bench_function("ad_trait_defaults", |b| {
        b.iter(|| black_box(&psi_only).energy_gradient_hessian(black_box(&x)))
    });
    g.bench_function("ad_over_12_coordinates", |b| {
        b.iter(|| ergon::ad::stencil_energy_gradient_hessian(black_box(&hand), black_box(&x)))
    });
    g.finish();
}

/// The same ψ written in invariants ([`IsotropicDensity`]) against the
/// hand-coded kernel `hand`.
fn tet_invariants<M: EnergyDensity, I: EnergyDensity>(
    c: &mut Criterion,
    label: &str,
    hand: M,
    invariants: I,
) {
    let rest = rest_tet();
    let x = deformed(&rest);
    let hand = Tet4::new(&rest, hand).unwrap();
    let inv = Tet4::new(&rest, invariants).unwrap();
    let (r, got) = (
        hand.energy_gradient_hessian(&x),
        inv.energy_gradient_hessian(&x),
    );
    assert!(rel_err(&got.2, &r.2) < 1e-12 && rel_err(&got.1, &r.1) < 1e-12);
    let mut g = c.benchmark_group(format!("tet4_energy_gradient_hessian/{label}"));
    g.bench_function("ad_invariants", |b| {
        b.iter(|| black_box(&inv).energy_gradient_hessian(black_box(&x)))
    });
    g.finish();
}

fn tets(c: &mut Criterion) {
    tet_material(c, "NeoHookean", NeoHookean::new(lame()));
    tet_invariants(
        c,
        "NeoHookean",
        NeoHookean::new(lame()),
        NeoHookeanInv(lame()),
    );
    tet_material(c, "StVK", StVK::new(lame()));
    tet_invariants(c, "StVK", StVK::new(lame()), StVKInv(lame()));
    tet_material(c, "Corotated", Corotated::new(lame()));
}

/// E = k/2 (‖x₁ − x₀‖ − L)².
struct Spring {
    k: f64,
    rest: f64,
}

impl Stencil<2, 6> for Spring {
    fn energy<T: Real>(&self, x: &[Vector3<T>; 2]) -> T {
        let s = norm(&(x[1] - x[0])) - self.rest;
        s * s * (0.5 * self.k)
    }
}

/// Discrete shell bending on the hinge (x₀, x₁) shared by triangles
/// (x₀, x₁, x₂) and (x₁, x₀, x₃): E = k (θ − θ̄)², θ the dihedral angle
/// from atan2(‖n₁ × n₂‖·sign, n₁ · n₂).
struct Hinge {
    k: f64,
    rest_angle: f64,
}

impl Stencil<4, 12> for Hinge {
    fn energy<T: Real>(&self, x: &[Vector3<T>; 4]) -> T {
        let e = x[1] - x[0];
        let n1 = cross(&e, &(x[2] - x[0]));
        let n2 = cross(&(x[3] - x[0]), &e);
        let c = cross(&n1, &n2);
        let sin = dot(&c, &e) / norm(&e);
        let theta = sin.atan2(dot(&n1, &n2));
        let d = theta - self.rest_angle;
        d * d * self.k
    }
}

fn num_dual_stencil<S: Stencil<N, K>, const N: usize, const K: usize>(
    s: &S,
    x: &[Vector3<f64>; N],
) -> (f64, SVector<f64, K>, SMatrix<f64, K, K>) {
    let q = SVector::<f64, K>::from_fn(|i, _| x[i / 3][i % 3]);
    num_dual::hessian(
        |q| {
            let y: [Vector3<_>; N] =
                std::array::from_fn(|a| Vector3::new(q[3 * a], q[3 * a + 1], q[3 * a + 2]));
            s.energy(&y)
        },
        &q,
    )
}

fn bench_stencil<S: Stencil<N, K>, const N: usize, const K: usize>(
    c: &mut Criterion,
    label: &str,
    s: &S,
    x: &[Vector3<f64>; N],
) {
    let r = num_dual_stencil(s, x);
    let got = ergon::ad::stencil_energy_gradient_hessian(s, x);
    assert!(rel_err(&got.2, &r.2) <= 1e-12 && rel_err(&got.1, &r.1) <= 1e-12);
    let mut g = c.benchmark_group(format!("stencil_energy_gradient_hessian/{label}"));
    g.bench_function("num_dual_hessian", |b| {
        b.iter(|| num_dual_stencil(black_box(s), black_box(x)))
    });
    g.bench_function("ergon_ad", |b| {
        b.iter(|| ergon::ad::stencil_energy_gradient_hessian(black_box(s), black_box(x)))
    });
    g.finish();
}

fn stencils(c: &mut Criterion) {
    let spring = Spring { k: 10.0, rest: 1.0 };
    let xs = [Vector3::new(0.1, -0.2, 0.3), Vector3::new(1.2, 0.4, -0.1)];
    bench_stencil(c, "spring", &spring, &xs);
    let hinge = Hinge {
        k: 2.0,
        rest_angle: 0.3,
    };
    let xh = [
        Vector3::new(0.0, 0.0, 0.0),
        Vector3::new(1.0, 0.1, 0.0),
        Vector3::new(0.4, 0.9, 0.2),
        Vector3::new(0.5, -0.8, 0.3),
    ];
    bench_stencil(c, "hinge", &hinge, &xh);
}

criterion_group! {
    name = benches;
    config = Criterion::default()
        .measurement_time(Duration::from_secs(2))
        .warm_up_time(Duration::from_millis(500));
    targets = materials, first_order, tets, stencils
}
criterion_main!(benches);
