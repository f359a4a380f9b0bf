//! Linear elements: `Tet4<M>` (3D) and `Tri3<M>` (2D, plane strain) with
//! every built-in material.
//!
//! - the definitions: F = Ds Dm⁻¹, V = |det Dm|/6, W = V ψ(F);
//! - hand-coded gradient and Hessian (V Bᵀ vec P, V Bᵀ (∂P/∂F) B) checked
//!   by [`ergon::check`] (against AD over all element coordinates, central
//!   differences, Taylor orders), with this file's bounds on the gaps it
//!   reports, and Taylor remainders with observed second- and third-order
//!   convergence (a plateau at 2 and 3, stricter than `check`'s orders);
//! - invariances: Σ fₐ = 0, Σ xₐ × fₐ = 0, rigid null modes of the Hessian
//!   at rest (and its rank);
//! - a negatively oriented rest ordering gives the same element;
//! - an inverted deformed Neo-Hookean tet: W = +∞, finite (zero) derivatives;
//! - typed errors for degenerate or non-finite rest positions.

use crate::report_gaps::{length_scale, worst_gap};
use ergon::Tri3;
use ergon::ad;
use ergon::check::{self, Options, Report};
use ergon::energies::*;
use ergon::prelude::*;
use nalgebra::{DMatrix, Rotation3, Unit};

// ---------------------------------------------------------------------------
// Helpers
// ---------------------------------------------------------------------------

/// SplitMix64: a tiny deterministic generator, so every run tests the same
/// configurations.
struct Rng(u64);

impl Rng {
    fn next_f64(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
    }

    fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.next_f64()
    }

    fn vector3(&mut self, r: f64) -> Vector3<f64> {
        Vector3::new(self.range(-r, r), self.range(-r, r), self.range(-r, r))
    }

    fn rotation3(&mut self) -> Matrix3<f64> {
        let axis = Unit::new_normalize(self.vector3(1.0) + Vector3::new(1e-3, 0.0, 0.0));
        Rotation3::from_axis_angle(&axis, self.range(-3.1, 3.1)).into_inner()
    }

    fn rotation2(&mut self) -> Matrix2<f64> {
        nalgebra::Rotation2::new(self.range(-3.1, 3.1)).into_inner()
    }
}

const YOUNG: f64 = 2.5e3;

fn lame() -> Lame {
    Lame::from_young_poisson(YOUNG, 0.35).unwrap()
}

/// Runs `$body` once per built-in material, with `$name: &str` and the
/// material `$m` bound.
macro_rules! each_material {
    (|$name:ident, $m:ident| $body:block) => {{
        let l = lame();
        {
            let $name = "LinearElastic";
            let $m = LinearElastic::new(l);
            $body
        }
        {
            let $name = "StVK";
            let $m = StVK::new(l);
            $body
        }
        {
            let $name = "Corotated";
            let $m = Corotated::new(l);
            $body
        }
        {
            let $name = "NeoHookean";
            let $m = NeoHookean::new(l);
            $body
        }
        {
            let $name = "StableNeoHookean";
            let $m = StableNeoHookean::new(l).unwrap();
            $body
        }
        {
            let $name = "Arap";
            let $m = Arap::new(l);
            $body
        }
    }};
}

fn rel_err<const R: usize, const C: usize>(a: &SMatrix<f64, R, C>, b: &SMatrix<f64, R, C>) -> f64 {
    (a - b).norm() / b.norm()
}

/// A well-shaped, positively oriented tetrahedron of size ~`scale`.
fn random_tet(rng: &mut Rng, scale: f64) -> [Vector3<f64>; 4] {
    loop {
        let o = rng.vector3(5.0);
        let x = [
            o,
            o + (Vector3::x() + rng.vector3(0.25)) * scale,
            o + (Vector3::y() + rng.vector3(0.25)) * scale,
            o + (Vector3::z() + rng.vector3(0.25)) * scale,
        ];
        let v = (x[1] - x[0]).cross(&(x[2] - x[0])).dot(&(x[3] - x[0])) / 6.0;
        if v > 0.08 * scale.powi(3) {
            return x;
        }
    }
}

fn random_tri(rng: &mut Rng, scale: f64) -> [Vector2<f64>; 3] {
    loop {
        let o = Vector2::new(rng.range(-5.0, 5.0), rng.range(-5.0, 5.0));
        let jitter = |rng: &mut Rng| Vector2::new(rng.range(-0.25, 0.25), rng.range(-0.25, 0.25));
        let x = [
            o,
            o + (Vector2::x() + jitter(rng)) * scale,
            o + (Vector2::y() + jitter(rng)) * scale,
        ];
        let e1 = x[1] - x[0];
        let e2 = x[2] - x[0];
        if e1.x * e2.y - e1.y * e2.x > 0.3 * scale * scale {
            return x;
        }
    }
}

/// A large deformation: xₐ = A Xₐ + t + noise, A = U diag(σ) Vᵀ, σ ∈ [0.6, 1.6],
/// keeping det F > 0.
fn deform_tet(rng: &mut Rng, rest: &[Vector3<f64>; 4]) -> [Vector3<f64>; 4] {
    loop {
        let s = Vector3::new(
            rng.range(0.6, 1.6),
            rng.range(0.6, 1.6),
            rng.range(0.6, 1.6),
        );
        let a = rng.rotation3() * Matrix3::from_diagonal(&s) * rng.rotation3().transpose();
        let t = rng.vector3(2.0);
        let x = rest.map(|p| a * p + t + rng.vector3(0.05));
        let ds = Matrix3::from_columns(&[x[1] - x[0], x[2] - x[0], x[3] - x[0]]);
        let dm = Matrix3::from_columns(&[rest[1] - rest[0], rest[2] - rest[0], rest[3] - rest[0]]);
        if ds.determinant() / dm.determinant() > 0.2 {
            return x;
        }
    }
}

fn deform_tri(rng: &mut Rng, rest: &[Vector2<f64>; 3]) -> [Vector2<f64>; 3] {
    loop {
        let s = Matrix2::new(rng.range(0.6, 1.6), 0.0, 0.0, rng.range(0.6, 1.6));
        let a = rng.rotation2() * s * rng.rotation2().transpose();
        let t = Vector2::new(rng.range(-2.0, 2.0), rng.range(-2.0, 2.0));
        let x =
            rest.map(|p| a * p + t + Vector2::new(rng.range(-0.05, 0.05), rng.range(-0.05, 0.05)));
        let ds = Matrix2::from_columns(&[x[1] - x[0], x[2] - x[0]]);
        let dm = Matrix2::from_columns(&[rest[1] - rest[0], rest[2] - rest[0]]);
        if ds.determinant() / dm.determinant() > 0.2 {
            return x;
        }
    }
}

fn flat3(x: &[Vector3<f64>; 4]) -> SVector<f64, 12> {
    SVector::from_fn(|i, _| x[i / 3][i % 3])
}

fn unflat3(q: &SVector<f64, 12>) -> [Vector3<f64>; 4] {
    std::array::from_fn(|a| Vector3::new(q[3 * a], q[3 * a + 1], q[3 * a + 2]))
}

fn flat2(x: &[Vector2<f64>; 3]) -> SVector<f64, 6> {
    SVector::from_fn(|i, _| x[i / 2][i % 2])
}

fn unflat2<T: Copy + nalgebra::Scalar>(q: &SVector<T, 6>) -> [Vector2<T>; 3] {
    std::array::from_fn(|a| Vector2::new(q[2 * a], q[2 * a + 1]))
}

/// Sorted absolute eigenvalues of a symmetric matrix.
fn abs_eigenvalues<const K: usize>(h: &SMatrix<f64, K, K>) -> Vec<f64> {
    let sym = (h + h.transpose()) * 0.5;
    let mut e: Vec<f64> = DMatrix::from_column_slice(K, K, sym.as_slice())
        .symmetric_eigen()
        .eigenvalues
        .iter()
        .map(|v| v.abs())
        .collect();
    e.sort_by(f64::total_cmp);
    e
}

// ---------------------------------------------------------------------------
// Derivative checks shared by both elements (`ergon::check` and the Taylor
// remainders of second and third order)
// ---------------------------------------------------------------------------

/// `ergon::check` options for the central-difference checks: this file's
/// step 10⁻⁶ (absolute), AD tolerance 10⁻¹⁰, FD tolerance 10⁻⁶ (relative to
/// `check`'s scales; the bound that binds is [`assert_fd_gaps`]).
fn fd_options<const R: usize>(x: &[SVector<f64, R>]) -> Options {
    Options {
        fd_step: 1e-6 / length_scale(x),
        ..Options::default().with_tolerances(1e-10, 1e-6)
    }
}

/// This file's central-difference bounds, ‖g_FD − g‖₂ ≤ 10⁻⁶ ‖g‖₂ and
/// ‖H_FD − H‖_F ≤ 10⁻⁶ ‖H‖_F, on the max-norm gaps `check` reports: a gap
/// ≤ bound / √n over n entries implies the 2-norm (Frobenius) bound.
fn assert_fd_gaps<const K: usize>(
    what: &str,
    r: &Report,
    g: &SVector<f64, K>,
    hess: &SMatrix<f64, K, K>,
) {
    let n = K as f64;
    let (gap_g, bound_g) = (worst_gap(&r.gradient.fd, true), 1e-6 * g.norm() / n.sqrt());
    let (gap_h, bound_h) = (worst_gap(&r.hessian.fd, true), 1e-6 * hess.norm() / n);
    assert!(
        gap_g <= bound_g,
        "{what}: central-difference gradient gap {gap_g:.2e} > {bound_g:.2e}\n{r}"
    );
    assert!(
        gap_h <= bound_h,
        "{what}: central-difference Hessian gap {gap_h:.2e} > {bound_h:.2e}\n{r}"
    );
}

/// Taylor remainders along `d`: r₁(h) = |W(x + hd) − W(x) − h gᵀd| = O(h²)
/// and r₂(h) = |r₁ − ½h² dᵀHd| = O(h³), for h = h₀ 2⁻ᵏ. Returns the observed
/// orders log₂(r(h)/r(h/2)) of r₁ and r₂ over the pairs where both values are
/// well above the rounding floor of W (200 ε |W|), and all r₂ values.
fn taylor_orders<const K: usize>(
    w: impl Fn(&SVector<f64, K>) -> f64,
    x: &SVector<f64, K>,
    g: &SVector<f64, K>,
    hess: &SMatrix<f64, K, K>,
    d: &SVector<f64, K>,
) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
    let w0 = w(x);
    let floor = 200.0 * f64::EPSILON * w0.abs();
    let (gd, dhd) = (g.dot(d), d.dot(&(hess * d)));
    let mut r1 = Vec::new();
    let mut r2 = Vec::new();
    for k in 0..12 {
        let h = 1e-2 / f64::powi(2.0, k);
        let first = w(&(x + d * h)) - w0 - h * gd;
        r1.push(first.abs());
        r2.push((first - 0.5 * h * h * dhd).abs());
    }
    let order = |r: &Vec<f64>| {
        r.windows(2)
            .filter(|p| p[1] > floor)
            .map(|p| (p[0] / p[1]).log2())
            .collect::<Vec<_>>()
    };
    (order(&r1), order(&r2), r2)
}

/// The observed orders show a plateau at `expected`: at least three
/// consecutive step-size pairs within 0.1 of it (larger h are not yet
/// asymptotic, the smallest ones approach the rounding floor). A wrong
/// gradient or Hessian would plateau one order lower.
fn assert_orders(what: &str, orders: &[f64], expected: f64) {
    let mut run = 0;
    let mut best = 0;
    for o in orders {
        run = if (o - expected).abs() <= 0.1 {
            run + 1
        } else {
            0
        };
        best = best.max(run);
    }
    assert!(
        best >= 3,
        "{what}: observed orders {orders:?}, expected a plateau at {expected}"
    );
}

// ---------------------------------------------------------------------------
// Tet4
// ---------------------------------------------------------------------------

#[test]
fn tet4_implements_its_definitions() {
    let mut rng = Rng(1);
    let m = NeoHookean::new(lame());
    for _ in 0..10 {
        let size = rng.range(0.1, 3.0);
        let rest = random_tet(&mut rng, size);
        let tet = Tet4::new(&rest, m).unwrap();
        let dm = Matrix3::from_columns(&[rest[1] - rest[0], rest[2] - rest[0], rest[3] - rest[0]]);
        let dm_inv = dm.try_inverse().unwrap();
        assert!((tet.rest_edges_inverse() - dm_inv).norm() <= 1e-12 * dm_inv.norm());
        let v = dm.determinant().abs() / 6.0;
        assert!((tet.rest_volume() - v).abs() <= 1e-13 * v);
        let x = deform_tet(&mut rng, &rest);
        let ds = Matrix3::from_columns(&[x[1] - x[0], x[2] - x[0], x[3] - x[0]]);
        let f = ds * dm_inv;
        assert!((tet.deformation_gradient(&x) - f).norm() <= 1e-12 * f.norm());
        let w = tet.energy(&x);
        assert!((w - v * m.psi(&f)).abs() <= 1e-12 * w.abs());
        // An affine map x = A X + t reproduces F = A exactly (up to rounding).
        let a = Matrix3::new(1.2, 0.1, -0.3, 0.05, 0.8, 0.2, 0.0, -0.1, 1.1);
        let xa = rest.map(|p| a * p + Vector3::new(0.3, -2.0, 1.0));
        assert!((tet.deformation_gradient(&xa) - a).norm() <= 1e-10);
        assert_eq!(tet.material(), &m);
    }
}

fn check_tet4_against_ad<M: EnergyDensity>(name: &str, m: M, rng: &mut Rng) {
    let size = rng.range(0.5, 2.0);
    let rest = random_tet(rng, size);
    let tet = Tet4::new(&rest, m).unwrap();
    for x in [deform_tet(rng, &rest), rest] {
        let r = check::stencil_with(&tet, &x, &Options::default().with_tolerances(1e-10, 1e-6));
        assert!(r.passed(), "{name}: {r}");
        let (w, g, h) = tet.energy_gradient_hessian(&x);
        let (w_ad, g_ad, h_ad) = ad::stencil_energy_gradient_hessian(&tet, &x);
        // At rest w is a square of rounding errors (½ δxᵀHδx, δx ~ ε size),
        // and the kernel and AD may reach it by different paths (corotated:
        // the SVD's stretches against the polar iteration): compare there
        // on that scale.
        let w_floor = 1e2 * (f64::EPSILON * size).powi(2) * h_ad.norm();
        assert!(
            (w - w_ad).abs() <= (1e-12 * w_ad.abs()).max(w_floor),
            "{name}: {w} vs {w_ad}"
        );
        // The bounds kept from before, on the full evaluation g, h:
        // ‖g − g_AD‖₂ ≤ 1e-10 g_scale and ‖h − h_AD‖_F ≤ 1e-10 ‖h_AD‖_F. `check`
        // reports max-norm gaps of `gradient()`, `hessian()` (within 1e-14 of
        // g, h, asserted below), so a gap ≤ (1e-10 − 2e-14) scale / √n implies
        // them. At rest, g vanishes: compare against the Hessian's scale there.
        let g_scale = g_ad.norm().max(1e-3 * h_ad.norm());
        let gap_g = worst_gap(&r.gradient.ad, false);
        let gap_h = worst_gap(&r.hessian.ad, false);
        assert!(
            gap_g <= (1e-10 - 2e-14) * g_scale / 12f64.sqrt(),
            "{name}: gradient vs AD {gap_g:.2e}"
        );
        assert!(
            gap_h <= (1e-10 - 2e-14) * h_ad.norm() / 12.0,
            "{name}: Hessian vs AD {gap_h:.2e}"
        );
        assert_eq!(tet.energy(&x), w, "{name}: bundled energy");
        assert!(
            (tet.gradient(&x) - g).norm() <= 1e-14 * g_scale,
            "{name}: bundled gradient"
        );
        assert!(
            rel_err(&tet.hessian(&x), &h) <= 1e-14,
            "{name}: bundled Hessian"
        );
        assert!(
            (h - h.transpose()).norm() <= 1e-12 * h.norm(),
            "{name}: Hessian symmetric"
        );
    }
}

#[test]
fn tet4_derivatives_match_ad_over_all_coordinates() {
    let mut rng = Rng(2);
    for _ in 0..4 {
        each_material!(|name, m| {
            check_tet4_against_ad(name, m, &mut rng);
        });
    }
}

fn check_tet4_finite_differences<M: EnergyDensity>(name: &str, m: M, rng: &mut Rng) {
    let rest = random_tet(rng, 1.0);
    let tet = Tet4::new(&rest, m).unwrap();
    let x = flat3(&deform_tet(rng, &rest));
    let w = |q: &SVector<f64, 12>| tet.energy(&unflat3(q));
    let g = |q: &SVector<f64, 12>| tet.gradient(&unflat3(q));
    let hess = tet.hessian(&unflat3(&x));
    let r = check::stencil_with(&tet, &unflat3(&x), &fd_options(&unflat3(&x)));
    assert!(r.passed(), "{name}: {r}");
    assert_fd_gaps(name, &r, &g(&x), &hess);
    // Taylor remainders along a random direction.
    let d = SVector::<f64, 12>::from_fn(|_, _| rng.range(-1.0, 1.0)).normalize();
    let (o1, o2, r2) = taylor_orders(w, &x, &g(&x), &hess, &d);
    assert_orders(&format!("{name} Tet4 first-order remainder"), &o1, 2.0);
    if name == "LinearElastic" {
        // W is quadratic in x: the second-order remainder is rounding only.
        let scale = tet.energy(&unflat3(&x)).abs() + (g(&x).norm() + hess.norm()) * 2e-2;
        assert!(
            r2.iter().all(|r| *r <= 1e-12 * scale),
            "{name}: r2 = {r2:?}"
        );
    } else {
        assert_orders(&format!("{name} Tet4 second-order remainder"), &o2, 3.0);
    }
}

#[test]
fn tet4_gradient_and_hessian_pass_finite_difference_and_taylor_checks() {
    let mut rng = Rng(3);
    for _ in 0..3 {
        each_material!(|name, m| {
            check_tet4_finite_differences(name, m, &mut rng);
        });
    }
}

/// (Σ fₐ, Σ xₐ × fₐ, scale) with f = −∇W.
fn net_force_and_torque(
    x: &[Vector3<f64>; 4],
    g: &SVector<f64, 12>,
) -> (Vector3<f64>, Vector3<f64>, f64) {
    let f = |a: usize| -Vector3::new(g[3 * a], g[3 * a + 1], g[3 * a + 2]);
    let net = (0..4).map(f).sum::<Vector3<f64>>();
    let torque = (0..4).map(|a| x[a].cross(&f(a))).sum::<Vector3<f64>>();
    let scale = (0..4).map(|a| x[a].norm() * f(a).norm()).sum::<f64>();
    (net, torque, scale)
}

#[test]
fn tet4_forces_have_zero_net_force_and_torque() {
    let mut rng = Rng(4);
    for _ in 0..10 {
        each_material!(|name, m| {
            let rest = random_tet(&mut rng, 1.0);
            let tet = Tet4::new(&rest, m).unwrap();
            let x = deform_tet(&mut rng, &rest);
            let g = tet.gradient(&x);
            let (net, torque, scale) = net_force_and_torque(&x, &g);
            assert!(scale > 0.0);
            assert!(net.norm() <= 1e-12 * scale, "{name}: net force {net}");
            if name == "LinearElastic" {
                // Not rotation invariant: its forces exert a net torque (P Fᵀ
                // is not symmetric), the sanity check that this test can fail.
                assert!(torque.norm() > 1e-4 * scale, "{name}: torque {torque}");
            } else {
                assert!(torque.norm() <= 1e-12 * scale, "{name}: torque {torque}");
            }
        });
    }
}

#[test]
fn tet4_hessian_has_exactly_the_six_rigid_null_modes_at_rest() {
    let mut rng = Rng(5);
    for _ in 0..5 {
        each_material!(|name, m| {
            let size = rng.range(0.3, 3.0);
            let rest = random_tet(&mut rng, size);
            let tet = Tet4::new(&rest, m).unwrap();
            let h = tet.hessian(&rest);
            // 3 translations and 3 infinitesimal rotations uₐ = ω × Xₐ.
            let mut modes = Vec::new();
            for k in 0..3 {
                let e = Vector3::ith(k, 1.0);
                modes.push(flat3(&[e; 4]));
                modes.push(flat3(&rest.map(|p| e.cross(&p))));
            }
            for u in &modes {
                let hu = h * u;
                assert!(
                    hu.norm() <= 1e-10 * h.norm() * u.norm(),
                    "{name}: H u = {}",
                    hu.norm()
                );
            }
            // A stretch along x is not a null mode: the check above can fail.
            let stretch = flat3(&rest.map(|p| Vector3::new(p.x, 0.0, 0.0)));
            assert!(
                (h * stretch).norm() > 1e-3 * h.norm() * stretch.norm(),
                "{name}"
            );
            // Rank 12 − 6 = 6, positive semidefinite.
            let eig = abs_eigenvalues(&h);
            let max = eig[11];
            assert!(
                eig[..6].iter().all(|e| *e <= 1e-10 * max),
                "{name}: {eig:?}"
            );
            assert!(eig[6..].iter().all(|e| *e >= 1e-3 * max), "{name}: {eig:?}");
            let sym = DMatrix::from_column_slice(12, 12, h.as_slice()).symmetric_eigen();
            assert!(
                sym.eigenvalues.iter().all(|e| *e >= -1e-10 * max),
                "{name}: not PSD at rest"
            );
        });
    }
}

#[test]
fn tet4_translations_stay_null_modes_when_deformed() {
    let mut rng = Rng(6);
    each_material!(|name, m| {
        let rest = random_tet(&mut rng, 1.0);
        let tet = Tet4::new(&rest, m).unwrap();
        let h = tet.hessian(&deform_tet(&mut rng, &rest));
        for k in 0..3 {
            let u = flat3(&[Vector3::ith(k, 1.0); 4]);
            assert!((h * u).norm() <= 1e-10 * h.norm() * u.norm(), "{name}");
        }
    });
}

fn check_tet4_orientation<M: EnergyDensity + Copy>(name: &str, m: M, rng: &mut Rng) {
    // Swapping vertices 1 and 2 flips the sign of det Dm; for the same
    // physical deformation F = Ds Dm⁻¹ is unchanged (both matrices swap the
    // same columns), V = |det Dm|/6 is unchanged, and g, H are the permuted
    // ones.
    let rest = random_tet(rng, 1.0);
    let swapped = [rest[0], rest[2], rest[1], rest[3]];
    let dm = Matrix3::from_columns(&[
        swapped[1] - swapped[0],
        swapped[2] - swapped[0],
        swapped[3] - swapped[0],
    ]);
    assert!(dm.determinant() < 0.0);
    let a = Tet4::new(&rest, m).unwrap();
    let b = Tet4::new(&swapped, m).expect("a negatively oriented rest ordering is accepted");
    assert!((a.rest_volume() - b.rest_volume()).abs() <= 1e-14 * a.rest_volume());
    assert!((a.rest_volume() - dm.determinant().abs() / 6.0).abs() <= 1e-13 * a.rest_volume());
    let x = deform_tet(rng, &rest);
    let xs = [x[0], x[2], x[1], x[3]];
    let f = a.deformation_gradient(&x);
    assert!(
        (b.deformation_gradient(&xs) - f).norm() <= 1e-12 * f.norm(),
        "{name}: F"
    );
    let (wa, ga, ha) = a.energy_gradient_hessian(&x);
    let (wb, gb, hb) = b.energy_gradient_hessian(&xs);
    assert!((wa - wb).abs() <= 1e-12 * wa.abs(), "{name}: W");
    let perm = |i: usize| match i / 3 {
        1 => 6 + i % 3,
        2 => 3 + i % 3,
        _ => i,
    };
    let gb_back = SVector::<f64, 12>::from_fn(|i, _| gb[perm(i)]);
    let hb_back = SMatrix::<f64, 12, 12>::from_fn(|i, j| hb[(perm(i), perm(j))]);
    assert!(rel_err(&gb_back, &ga) <= 1e-11, "{name}: gradient");
    assert!(rel_err(&hb_back, &ha) <= 1e-11, "{name}: Hessian");
}

#[test]
fn tet4_negatively_oriented_rest_ordering_is_consistent() {
    let mut rng = Rng(7);
    each_material!(|name, m| {
        check_tet4_orientation(name, m, &mut rng);
    });
}

/// Forwards only ψ, so every derivative of an element carrying it is AD.
struct AdOnly<M>(M);

impl<M: EnergyDensity> EnergyDensity for AdOnly<M> {
    fn psi<T: Real, const D: usize>(&self, f: &SMatrix<T, D, D>) -> T {
        self.0.psi(f)
    }
}

fn check_inverted_tet<M: EnergyDensity>(what: &str, tet: &Tet4<M>, x: &[Vector3<f64>; 4]) {
    let (w, g, h) = tet.energy_gradient_hessian(x);
    let (w_ad, g_ad, h_ad) = ad::stencil_energy_gradient_hessian(tet, x);
    assert!(
        tet.energy(x) == f64::INFINITY && w == f64::INFINITY && w_ad == f64::INFINITY,
        "{what}: {w}"
    );
    for v in [tet.gradient(x), g, g_ad] {
        assert!(v.iter().all(|c| *c == 0.0), "{what}: gradient {v}");
    }
    for m in [tet.hessian(x), h, h_ad] {
        assert!(m.iter().all(|c| *c == 0.0), "{what}: Hessian not zero");
    }
}

#[test]
fn inverted_neo_hookean_tet4_has_infinite_energy_and_finite_derivatives() {
    let rest = [Vector3::zeros(), Vector3::x(), Vector3::y(), Vector3::z()];
    let hand = Tet4::new(&rest, NeoHookean::new(lame())).unwrap();
    let by_ad = Tet4::new(&rest, AdOnly(NeoHookean::new(lame()))).unwrap();
    let mut inverted = rest;
    inverted[3] = Vector3::new(0.2, 0.3, -0.5); // pushed through the base
    let mut flat = rest;
    flat[3] = Vector3::new(0.2, 0.3, 0.0); // det F = 0
    for x in [inverted, flat] {
        assert!(det(&hand.deformation_gradient(&x)) <= 0.0);
        check_inverted_tet("hand-coded", &hand, &x);
        check_inverted_tet("AD", &by_ad, &x);
    }
    // The same tet, just not inverted, is finite.
    let mut ok = rest;
    ok[3] = Vector3::new(0.2, 0.3, 0.01);
    assert!(hand.energy(&ok).is_finite() && hand.gradient(&ok).iter().all(|v| v.is_finite()));
}

#[test]
fn tet4_rejects_degenerate_and_non_finite_rest_positions() {
    let m = NeoHookean::new(lame());
    let o = Vector3::zeros();
    let (ex, ey, ez) = (Vector3::x(), Vector3::y(), Vector3::z());
    let degenerate = |rest: [Vector3<f64>; 4]| match Tet4::new(&rest, m) {
        Err(Error::Degenerate(_)) => {}
        other => panic!("expected Error::Degenerate for {rest:?}, got {other:?}"),
    };
    degenerate([o, ex, ex * 2.0, ex * 3.0]); // collinear
    degenerate([o, ex, ey, ex + ey]); // coplanar
    degenerate([o, ex, ey, (ex + ey) * 0.3 + ez * 1e-13]); // flat to 1e-13
    degenerate([o, o, ey, ez]); // coincident points
    degenerate([ez; 4]); // all points coincide
    let non_finite = |rest: [Vector3<f64>; 4]| match Tet4::new(&rest, m) {
        Err(Error::NonFinite(_)) => {}
        other => panic!("expected Error::NonFinite for {rest:?}, got {other:?}"),
    };
    non_finite([o, ex, ey, Vector3::new(0.0, f64::NAN, 1.0)]);
    non_finite([Vector3::new(f64::INFINITY, 0.0, 0.0), ex, ey, ez]);
    non_finite([o, ex, Vector3::new(0.0, f64::NEG_INFINITY, 0.0), ez]);
    // The criterion is relative: a tiny but well-shaped tet is fine.
    let tiny = Tet4::new(&[o, ex * 1e-6, ey * 1e-6, ez * 1e-6], m).unwrap();
    assert!((tiny.rest_volume() - 1e-18 / 6.0).abs() <= 1e-30);
}

// ---------------------------------------------------------------------------
// Tri3
// ---------------------------------------------------------------------------

/// W, g, H of a triangle by AD over its 6 coordinates (through the generic
/// `Tri3::energy`), independent of the B-map kernel.
fn tri3_by_ad<M: EnergyDensity>(
    tri: &Tri3<M>,
    x: &[Vector2<f64>; 3],
) -> (f64, SVector<f64, 6>, SMatrix<f64, 6, 6>) {
    num_dual::hessian(|q| tri.energy(&unflat2(&q)), &flat2(x))
}

#[test]
fn tri3_implements_its_definitions() {
    let mut rng = Rng(11);
    let m = NeoHookean::new(lame());
    for _ in 0..10 {
        let size = rng.range(0.1, 3.0);
        let rest = random_tri(&mut rng, size);
        let tri = Tri3::new(&rest, m).unwrap();
        let dm = Matrix2::from_columns(&[rest[1] - rest[0], rest[2] - rest[0]]);
        let a = dm.determinant().abs() / 2.0;
        assert!((tri.rest_area() - a).abs() <= 1e-13 * a);
        let x = deform_tri(&mut rng, &rest);
        let f = Matrix2::from_columns(&[x[1] - x[0], x[2] - x[0]]) * dm.try_inverse().unwrap();
        assert!((tri.deformation_gradient(&x) - f).norm() <= 1e-12 * f.norm());
        assert!((tri.energy(&x) - a * m.psi(&f)).abs() <= 1e-12 * tri.energy(&x).abs());
        assert_eq!(tri.material(), &m);
    }
}

fn check_tri3<M: EnergyDensity + Copy>(name: &str, m: M, rng: &mut Rng) {
    let size = rng.range(0.5, 2.0);
    let rest = random_tri(rng, size);
    let tri = Tri3::new(&rest, m).unwrap();
    // Against AD over the 6 coordinates (`check`'s AD is the same as
    // `tri3_by_ad`), deformed and at rest.
    for x in [deform_tri(rng, &rest), rest] {
        let r = check::tri3_with(&tri, &x, &Options::default().with_tolerances(1e-10, 1e-6));
        assert!(r.passed(), "{name}: {r}");
        let (w_ad, g_ad, h_ad) = tri3_by_ad(&tri, &x);
        // At rest: a square of rounding errors, as for `Tet4` above.
        let w_floor = 1e2 * (f64::EPSILON * size).powi(2) * h_ad.norm();
        assert!(
            (tri.energy(&x) - w_ad).abs() <= (1e-12 * w_ad.abs()).max(w_floor),
            "{name}: {} vs {w_ad}",
            tri.energy(&x)
        );
        // The bounds kept from before, ‖g − g_AD‖₂ ≤ 1e-10 max(‖g_AD‖, 1e-3
        // ‖H_AD‖) and ‖H − H_AD‖_F ≤ 1e-10 ‖H_AD‖_F, on `check`'s max-norm
        // gaps (≤ bound / √n implies them).
        let gap_g = worst_gap(&r.gradient.ad, false);
        let gap_h = worst_gap(&r.hessian.ad, false);
        assert!(
            gap_g <= 1e-10 * g_ad.norm().max(1e-3 * h_ad.norm()) / 6f64.sqrt(),
            "{name}: gradient {gap_g:.2e}"
        );
        assert!(
            gap_h <= 1e-10 * h_ad.norm() / 6.0,
            "{name}: Hessian {gap_h:.2e}"
        );
    }
    // Central differences and Taylor remainders.
    let x = flat2(&deform_tri(rng, &rest));
    let w = |q: &SVector<f64, 6>| tri.energy(&unflat2(q));
    let g = |q: &SVector<f64, 6>| tri.gradient(&unflat2(q));
    let hess = tri.hessian(&unflat2(&x));
    let r = check::tri3_with(&tri, &unflat2(&x), &fd_options(&unflat2(&x)));
    assert!(r.passed(), "{name}: {r}");
    assert_fd_gaps(name, &r, &g(&x), &hess);
    let d = SVector::<f64, 6>::from_fn(|_, _| rng.range(-1.0, 1.0)).normalize();
    let (o1, o2, r2) = taylor_orders(w, &x, &g(&x), &hess, &d);
    assert_orders(&format!("{name} Tri3 first-order remainder"), &o1, 2.0);
    if name == "LinearElastic" {
        let scale = w(&x).abs() + (g(&x).norm() + hess.norm()) * 2e-2;
        assert!(
            r2.iter().all(|r| *r <= 1e-12 * scale),
            "{name}: r2 = {r2:?}"
        );
    } else {
        assert_orders(&format!("{name} Tri3 second-order remainder"), &o2, 3.0);
    }
    // Net force and (scalar) torque.
    let xs = unflat2(&x);
    let gx = g(&x);
    let f = |a: usize| -Vector2::new(gx[2 * a], gx[2 * a + 1]);
    let net: Vector2<f64> = (0..3).map(f).sum();
    let torque: f64 = (0..3).map(|a| xs[a].x * f(a).y - xs[a].y * f(a).x).sum();
    let scale: f64 = (0..3).map(|a| xs[a].norm() * f(a).norm()).sum();
    assert!(net.norm() <= 1e-12 * scale, "{name}: net force");
    if name == "LinearElastic" {
        assert!(torque.abs() > 1e-4 * scale, "{name}: torque {torque}");
    } else {
        assert!(torque.abs() <= 1e-12 * scale, "{name}: torque {torque}");
    }
    // Rigid null modes at rest: 2 translations and 1 rotation; rank 6 − 3 = 3.
    let h = tri.hessian(&rest);
    let modes = [
        flat2(&[Vector2::x(); 3]),
        flat2(&[Vector2::y(); 3]),
        flat2(&rest.map(|p| Vector2::new(-p.y, p.x))),
    ];
    for u in &modes {
        assert!(
            (h * u).norm() <= 1e-10 * h.norm() * u.norm(),
            "{name}: null mode"
        );
    }
    let eig = abs_eigenvalues(&h);
    assert!(
        eig[..3].iter().all(|e| *e <= 1e-10 * eig[5]),
        "{name}: {eig:?}"
    );
    assert!(
        eig[3..].iter().all(|e| *e >= 1e-3 * eig[5]),
        "{name}: {eig:?}"
    );
    // Negatively oriented rest ordering: same element.
    let swapped = [rest[0], rest[2], rest[1]];
    let tri_s = Tri3::new(&swapped, m).expect("negative orientation is accepted");
    assert!((tri_s.rest_area() - tri.rest_area()).abs() <= 1e-14 * tri.rest_area());
    let xs_s = [xs[0], xs[2], xs[1]];
    assert!((tri_s.energy(&xs_s) - tri.energy(&xs)).abs() <= 1e-12 * tri.energy(&xs).abs());
    let perm = |i: usize| match i / 2 {
        1 => 4 + i % 2,
        2 => 2 + i % 2,
        _ => i,
    };
    let g_s = tri_s.gradient(&xs_s);
    let h_s = tri_s.hessian(&xs_s);
    assert!(
        rel_err(&SVector::<f64, 6>::from_fn(|i, _| g_s[perm(i)]), &gx) <= 1e-11,
        "{name}"
    );
    let h_back = SMatrix::<f64, 6, 6>::from_fn(|i, j| h_s[(perm(i), perm(j))]);
    assert!(rel_err(&h_back, &tri.hessian(&xs)) <= 1e-11, "{name}");
}

#[test]
fn tri3_passes_derivative_invariance_and_orientation_checks() {
    let mut rng = Rng(12);
    for _ in 0..3 {
        each_material!(|name, m| {
            check_tri3(name, m, &mut rng);
        });
    }
}

#[test]
fn inverted_neo_hookean_tri3_has_infinite_energy_and_finite_derivatives() {
    let rest = [Vector2::zeros(), Vector2::x(), Vector2::y()];
    let tri = Tri3::new(&rest, NeoHookean::new(lame())).unwrap();
    let x = [Vector2::zeros(), Vector2::x(), Vector2::new(0.3, -0.4)];
    assert!(tri.energy(&x) == f64::INFINITY);
    assert!(tri.gradient(&x).iter().all(|v| *v == 0.0));
    assert!(tri.hessian(&x).iter().all(|v| *v == 0.0));
    let (w_ad, g_ad, h_ad) = tri3_by_ad(&tri, &x);
    assert!(
        w_ad == f64::INFINITY && g_ad.iter().all(|v| *v == 0.0) && h_ad.iter().all(|v| *v == 0.0)
    );
}

#[test]
fn tri3_rejects_degenerate_and_non_finite_rest_positions() {
    let m = NeoHookean::new(lame());
    let (o, ex, ey) = (Vector2::zeros(), Vector2::x(), Vector2::y());
    let degenerate = |rest: [Vector2<f64>; 3]| match Tri3::new(&rest, m) {
        Err(Error::Degenerate(_)) => {}
        other => panic!("expected Error::Degenerate for {rest:?}, got {other:?}"),
    };
    degenerate([o, ex, ex * 2.0]); // collinear
    degenerate([o, ex, ex * 0.5 + ey * 1e-13]); // flat to 1e-13
    degenerate([o, o, ey]); // coincident points
    degenerate([ey; 3]);
    let non_finite = |rest: [Vector2<f64>; 3]| match Tri3::new(&rest, m) {
        Err(Error::NonFinite(_)) => {}
        other => panic!("expected Error::NonFinite for {rest:?}, got {other:?}"),
    };
    non_finite([o, ex, Vector2::new(f64::NAN, 1.0)]);
    non_finite([Vector2::new(0.0, f64::INFINITY), ex, ey]);
    assert!(Tri3::new(&[o, ex * 1e-6, ey * 1e-6], m).is_ok());
}
