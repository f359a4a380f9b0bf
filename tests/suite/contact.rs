//! Contact (src/contact, energies/{point_triangle,edge_edge}_{distance,barrier}.rs):
//! distances against closed forms in every region and at degenerate states,
//! hand-coded derivatives against AD (round-off) and finite differences
//! (Taylor order 2), the barrier and its mollifier, the subspace projection.

use ergon::ad;
use ergon::check;
use ergon::contact::closest_point::{DistanceType, edge_edge_type, point_triangle_type};
use ergon::energies::{
    EdgeEdgeBarrier, EdgeEdgeDistance, PointTriangleBarrier, PointTriangleDistance,
};
use ergon::prelude::*;

/// Deterministic xorshift generator (no test depends on an external seed).
struct Rng(u64);
impl Rng {
    fn next(&mut self) -> f64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
    fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.next()
    }
    fn vec(&mut self, s: f64) -> Vector3<f64> {
        Vector3::new(self.range(-s, s), self.range(-s, s), self.range(-s, s))
    }
}

fn max_abs<'a>(v: impl IntoIterator<Item = &'a f64>) -> f64 {
    v.into_iter().fold(0.0, |m, x| m.max(x.abs()))
}

/// Hand-coded energy/gradient/Hessian against the AD of `energy`,
/// relative to the largest entry, 1e-9 (round-off of 12 × 12 sums of
/// products of O(1) terms; a wrong term shows at O(1)).
fn against_ad<S: Stencil<4, 12>>(s: &S, x: &[Vector3<f64>; 4], what: &str) {
    let (e_ad, g_ad, h_ad) = ad::stencil_energy_gradient_hessian(s, x);
    let (e, g, h) = s.energy_gradient_hessian(x);
    assert!(e.is_finite() && g.iter().all(|v| v.is_finite()) && h.iter().all(|v| v.is_finite()));
    let gs = max_abs(g_ad.iter()).max(1e-300);
    let hs = max_abs(h_ad.iter()).max(1e-300);
    assert!(
        (e - e_ad).abs() <= 1e-12 * e_ad.abs().max(1e-300),
        "{what}: E {e} vs {e_ad}"
    );
    let eg = max_abs((g - g_ad).iter()) / gs;
    let eh = max_abs((h - h_ad).iter()) / hs;
    assert!(eg < 1e-9, "{what}: gradient rel err {eg:e} at {x:?}");
    assert!(eh < 1e-9, "{what}: Hessian rel err {eh:e} at {x:?}");
    assert_eq!(s.gradient(x), g);
    assert_eq!(s.hessian(x), h);
}

fn pt(p: Vector3<f64>) -> [Vector3<f64>; 4] {
    [
        p,
        Vector3::zeros(),
        Vector3::new(2.0, 0.0, 0.0),
        Vector3::new(0.0, 2.0, 0.0),
    ]
}

#[test]
fn point_triangle_regions_against_closed_forms() {
    let cases = [
        // face: distance = height
        (
            Vector3::new(0.5, 0.5, 0.3),
            DistanceType::PointTriangle,
            0.09,
        ),
        (
            Vector3::new(0.5, 0.5, -0.7),
            DistanceType::PointTriangle,
            0.49,
        ),
        // above edge t0–t1 (y < 0, 0 < x < 2): distance² = y² + z²
        (
            Vector3::new(1.0, -0.5, 0.2),
            DistanceType::PointEdge([0, 1, 2]),
            0.29,
        ),
        // beyond the hypotenuse: (1.5, 1.5, 0) → closest (1, 1, 0)
        (
            Vector3::new(1.5, 1.5, 0.1),
            DistanceType::PointEdge([0, 2, 3]),
            0.51,
        ),
        // beyond vertex t0 = origin
        (
            Vector3::new(-0.3, -0.4, 0.0),
            DistanceType::PointPoint([0, 1]),
            0.25,
        ),
        // beyond vertex t1 = (2, 0, 0)
        (
            Vector3::new(3.0, -1.0, 1.0),
            DistanceType::PointPoint([0, 2]),
            3.0,
        ),
        // point in the triangle's plane, inside: distance 0
        (
            Vector3::new(0.5, 0.5, 0.0),
            DistanceType::PointTriangle,
            0.0,
        ),
    ];
    for (p, ty, s) in cases {
        let x = pt(p);
        assert_eq!(point_triangle_type(&x), ty, "type at {p:?}");
        let e = PointTriangleDistance.energy(&x);
        assert!((e - s).abs() < 1e-14, "s at {p:?}: {e} vs {s}");
    }
}

#[test]
fn edge_edge_regions_against_closed_forms() {
    let a = [Vector3::new(-1.0, 0.0, 0.0), Vector3::new(1.0, 0.0, 0.0)];
    let cases: [([Vector3<f64>; 2], DistanceType, f64); 5] = [
        // crossing at height 0.3
        (
            [Vector3::new(0.2, -1.0, 0.3), Vector3::new(0.2, 1.0, 0.3)],
            DistanceType::EdgeEdge,
            0.09,
        ),
        // b's closest point is its endpoint b0 = (0.5, 0.2, 0.4) over a's interior
        (
            [Vector3::new(0.5, 0.2, 0.4), Vector3::new(0.5, 2.0, 0.4)],
            DistanceType::PointEdge([2, 0, 1]),
            0.2,
        ),
        // a's endpoint a1 = (1, 0, 0) closest to b's interior (x = 2 line)
        (
            [Vector3::new(2.0, -1.0, 0.0), Vector3::new(2.0, 1.0, 0.0)],
            DistanceType::PointEdge([1, 2, 3]),
            1.0,
        ),
        // endpoint to endpoint: a1 = (1,0,0), b0 = (2, 1, 0)
        (
            [Vector3::new(2.0, 1.0, 0.0), Vector3::new(3.0, 3.0, 0.0)],
            DistanceType::PointPoint([1, 2]),
            2.0,
        ),
        // parallel edges, overlapping in x, 0.5 apart: a point–edge distance
        (
            [Vector3::new(-0.5, 0.5, 0.0), Vector3::new(2.0, 0.5, 0.0)],
            DistanceType::PointEdge([1, 2, 3]),
            0.25,
        ),
    ];
    for (b, ty, s) in cases {
        let x = [a[0], a[1], b[0], b[1]];
        assert_eq!(edge_edge_type(&x), ty, "type for b = {b:?}");
        let e = EdgeEdgeDistance.energy(&x);
        assert!((e - s).abs() < 1e-14, "s for b = {b:?}: {e} vs {s}");
    }
}

#[test]
fn degenerate_cases_are_defined_never_nan() {
    // Nearly parallel edges (angle 1e-7): the point–edge fallback is exact:
    // the lines are 0.5 apart, the rotated edge moves its end by 1e-7.
    let x = [
        Vector3::new(-1.0, 0.0, 0.0),
        Vector3::new(1.0, 0.0, 0.0),
        Vector3::new(-1.0, 0.5, 0.0),
        Vector3::new(1.0, 0.5 + 2e-7, 0.0),
    ];
    assert!(!matches!(edge_edge_type(&x), DistanceType::EdgeEdge));
    let s = EdgeEdgeDistance.energy(&x);
    assert!((s - 0.25).abs() < 1e-12, "{s}");
    against_ad(&EdgeEdgeDistance, &x, "nearly parallel");
    // Exactly parallel, collinear and overlapping: distance 0, defined.
    let x = [
        Vector3::new(0.0, 0.0, 0.0),
        Vector3::new(1.0, 0.0, 0.0),
        Vector3::new(0.5, 0.0, 0.0),
        Vector3::new(2.0, 0.0, 0.0),
    ];
    let (e, g, h) = EdgeEdgeDistance.energy_gradient_hessian(&x);
    assert_eq!(e, 0.0);
    assert!(g.iter().chain(h.iter()).all(|v| v.is_finite()));
    // Coincident points: s = 0, zero gradient.
    let x = pt(Vector3::zeros());
    let (e, g, h) = PointTriangleDistance.energy_gradient_hessian(&x);
    assert_eq!(e, 0.0);
    assert!(g.iter().all(|&v| v == 0.0) && h.iter().all(|v| v.is_finite()));
    // Zero-area triangle (collinear vertices): measured through its edges.
    let x: [Vector3<f64>; 4] = [
        Vector3::new(1.0, 1.0, 0.0),
        Vector3::zeros(),
        Vector3::new(1.0, 0.0, 0.0),
        Vector3::new(2.0, 0.0, 0.0),
    ];
    assert!((PointTriangleDistance.energy(&x) - 1.0).abs() < 1e-15);
    against_ad(&PointTriangleDistance, &x, "zero-area triangle");
    // Zero-length edge: point–point.
    let x: [Vector3<f64>; 4] = [
        Vector3::zeros(),
        Vector3::zeros(),
        Vector3::new(0.0, 1.0, 1.0),
        Vector3::new(0.0, -1.0, 1.0),
    ];
    assert!((EdgeEdgeDistance.energy(&x) - 1.0).abs() < 1e-15);
    // Barriers at contact and through it: +∞ with zero derivatives.
    let b = PointTriangleBarrier::new(0.1).unwrap();
    let x = pt(Vector3::new(0.5, 0.5, 0.0));
    assert!(b.energy(&x).is_infinite());
    let (g, h) = b.gradient_projected_hessian(&x, Projection::Abs);
    assert!(g.iter().chain(h.iter()).all(|&v| v == 0.0));
    // Rejected parameters.
    assert!(PointTriangleBarrier::new(0.0).is_err());
    assert!(PointTriangleBarrier::new(f64::NAN).is_err());
    assert!(b.with_stiffness(-1.0).is_err());
    let rest = [
        Vector3::zeros(),
        Vector3::zeros(),
        Vector3::x(),
        Vector3::y(),
    ];
    assert!(matches!(
        EdgeEdgeBarrier::new(&rest, 0.1),
        Err(Error::Degenerate(_))
    ));
}

/// Random pairs in every region: the hand-coded kernels against AD, and
/// every type seen.
#[test]
fn distance_kernels_match_ad_in_every_region() {
    let mut rng = Rng(0x1234_5678);
    let mut seen_pt = std::collections::HashSet::new();
    let mut seen_ee = std::collections::HashSet::new();
    for _ in 0..2000 {
        let x: [Vector3<f64>; 4] = std::array::from_fn(|_| rng.vec(1.0));
        let ty = point_triangle_type(&x);
        seen_pt.insert(std::mem::discriminant(&ty));
        against_ad(&PointTriangleDistance, &x, "point–triangle");
        let ty = edge_edge_type(&x);
        seen_ee.insert(std::mem::discriminant(&ty));
        against_ad(&EdgeEdgeDistance, &x, "edge–edge");
    }
    assert_eq!(seen_pt.len(), 3, "PP, PE, PT all sampled");
    assert_eq!(seen_ee.len(), 3, "PP, PE, EE all sampled");
}

/// Barriers near contact (s < ŝ), in every region, against AD; the EE
/// barrier both mollified and not.
#[test]
fn barrier_kernels_match_ad() {
    let mut rng = Rng(0xbadc0ffe);
    let d_hat = 0.2;
    let pt_barrier = PointTriangleBarrier::new(d_hat)
        .unwrap()
        .with_stiffness(3.0)
        .unwrap();
    let (mut active_pt, mut active_ee, mut mollified) = (0, 0, 0);
    for _ in 0..4000 {
        let mut x: [Vector3<f64>; 4] = std::array::from_fn(|_| rng.vec(1.0));
        // Pull vertex 0 (resp. edge b) close to the others.
        x[0] = (x[1] + x[2] + x[3]) / 3.0 + rng.vec(0.6);
        if pt_barrier.energy(&x) > 0.0 {
            active_pt += 1;
            against_ad(&pt_barrier, &x, "PT barrier");
        }
        let mut y: [Vector3<f64>; 4] = std::array::from_fn(|_| rng.vec(1.0));
        if rng.next() < 0.3 {
            // nearly parallel b, to exercise the mollifier
            let shift = rng.vec(0.15);
            y[2] = y[0] + shift;
            y[3] = y[1] + shift + rng.vec(0.02);
        } else {
            let mid = (y[0] + y[1]) * 0.5 + rng.vec(0.15);
            let dir = rng.vec(1.0);
            y[2] = mid - dir;
            y[3] = mid + dir;
        }
        let rest: [Vector3<f64>; 4] = std::array::from_fn(|_| rng.vec(1.0));
        let ee = EdgeEdgeBarrier::new(&rest, d_hat)
            .unwrap()
            .with_stiffness(2.0)
            .unwrap();
        let e = ee.energy(&y);
        if e > 0.0 && e.is_finite() {
            active_ee += 1;
            let c = (y[1] - y[0]).cross(&(y[3] - y[2])).norm_squared();
            if c < ee.mollifier_threshold() {
                mollified += 1;
            }
            against_ad(&ee, &y, "EE barrier");
        }
    }
    assert!(
        active_pt > 300 && active_ee > 300 && mollified > 30,
        "{active_pt} {active_ee} {mollified}"
    );
}

/// Finite differences and Taylor order 2 (ergon::check) inside regions.
#[test]
fn derivatives_pass_the_checker() {
    let opts = check::Options {
        epsilons: (0..=10).map(|k| 1e-3 * 0.5f64.powi(k)).collect(),
        ..Default::default()
    };
    let b = PointTriangleBarrier::new(0.5).unwrap();
    for p in [
        Vector3::new(0.5, 0.5, 0.2),
        Vector3::new(1.0, -0.2, 0.1),
        Vector3::new(-0.2, -0.1, 0.15),
    ] {
        let x = pt(p);
        check::stencil_with(&PointTriangleDistance, &x, &opts).assert();
        check::stencil_with(&b, &x, &opts).assert();
    }
    let x = [
        Vector3::new(-1.0, 0.0, 0.0),
        Vector3::new(1.0, 0.1, 0.0),
        Vector3::new(0.2, -1.0, 0.2),
        Vector3::new(0.1, 1.0, 0.25),
    ];
    check::stencil_with(&EdgeEdgeDistance, &x, &opts).assert();
    check::stencil_with(&EdgeEdgeBarrier::new(&x, 0.5).unwrap(), &x, &opts).assert();
}

/// The subspace projection equals the full 12 × 12 projection, and is PSD.
/// The projected Hessian of `b` at `x` against the 12 × 12 projection of
/// its exact Hessian (Abs and Clamp); `false` where the barrier is inactive.
fn projection_matches<S: Stencil<4, 12>>(b: &S, x: &[Vector3<f64>; 4]) -> bool {
    if b.energy(x) <= 0.0 {
        return false;
    }
    let h = b.hessian(x);
    for proj in [Projection::Abs, Projection::Clamp(0.0)] {
        let full = project_symmetric(&h, proj);
        let (_, fast) = b.gradient_projected_hessian(x, proj);
        let err = max_abs((full - fast).iter()) / max_abs(h.iter());
        assert!(err < 1e-9, "{proj:?}: {err:e} at {x:?}");
        let min = fast.symmetric_eigen().eigenvalues.min();
        assert!(min > -1e-9 * max_abs(h.iter()), "{min}");
    }
    true
}

/// The barriers' projection in their ≤ 5-dimensional subspace (coordinates
/// from the envelope formula, no 12 × 12 Hessian) equals the full 12 × 12
/// projection: point–triangle in every region, edge–edge unmollified and
/// mollified (nearly parallel).
#[test]
fn subspace_projection_equals_full_projection() {
    let mut rng = Rng(42);
    let b = PointTriangleBarrier::new(0.3).unwrap();
    let mut projected = 0;
    for _ in 0..500 {
        let mut x: [Vector3<f64>; 4] = std::array::from_fn(|_| rng.vec(1.0));
        x[0] = (x[1] + x[2] + x[3]) / 3.0 + rng.vec(0.3);
        projected += projection_matches(&b, &x) as usize;
    }
    assert!(projected > 50, "{projected} point–triangle states");
    let (mut unmollified, mut mollified) = (0, 0);
    for k in 0..1000 {
        let (p, e) = (rng.vec(1.0), rng.vec(1.0));
        // Every other case nearly parallel (inside the mollifier).
        let f = if k % 2 == 0 {
            rng.vec(1.0)
        } else {
            e + rng.vec(0.02)
        };
        let q = p + rng.vec(0.2);
        let x: [Vector3<f64>; 4] = [p - e * 0.5, p + e * 0.5, q - f * 0.5, q + f * 0.5];
        let b = EdgeEdgeBarrier::new(&x.map(|v| v * 1.0), 0.3).unwrap();
        let cx = (x[1] - x[0]).cross(&(x[3] - x[2])).norm_squared();
        if projection_matches(&b, &x) {
            if cx < b.mollifier_threshold() {
                mollified += 1;
            } else {
                unmollified += 1;
            }
        }
    }
    assert!(
        unmollified > 50 && mollified > 20,
        "{unmollified} unmollified, {mollified} mollified edge–edge states"
    );
}

// ---------------------------------------------------------------------------
// CCD
// ---------------------------------------------------------------------------

/// Coefficients of the cubic f(t) = A(t)·(B(t) × C(t)) for linear A, B, C
/// (Aᵢ = value, derivative).
fn coplanarity_cubic(a: [Vector3<f64>; 2], b: [Vector3<f64>; 2], c: [Vector3<f64>; 2]) -> [f64; 4] {
    let t = |i: usize, j: usize, k: usize| a[i].dot(&b[j].cross(&c[k]));
    [
        t(0, 0, 0),
        t(1, 0, 0) + t(0, 1, 0) + t(0, 0, 1),
        t(0, 1, 1) + t(1, 1, 0) + t(1, 0, 1),
        t(1, 1, 1),
    ]
}

/// `true` when the cubic has no root in [0, t1] (checked on the intervals
/// between its critical points, where it is monotone).
fn no_root_before(c: [f64; 4], t1: f64) -> bool {
    let f = |t: f64| c[0] + t * (c[1] + t * (c[2] + t * c[3]));
    let mut cuts = vec![0.0, t1];
    // f' = c1 + 2 c2 t + 3 c3 t²
    let (qa, qb, qc) = (3.0 * c[3], 2.0 * c[2], c[1]);
    if qa.abs() > 1e-300 {
        let disc = qb * qb - 4.0 * qa * qc;
        if disc >= 0.0 {
            for r in [
                (-qb - disc.sqrt()) / (2.0 * qa),
                (-qb + disc.sqrt()) / (2.0 * qa),
            ] {
                if r > 0.0 && r < t1 {
                    cuts.push(r);
                }
            }
        }
    } else if qb.abs() > 1e-300 {
        let r = -qc / qb;
        if r > 0.0 && r < t1 {
            cuts.push(r);
        }
    }
    cuts.sort_by(f64::total_cmp);
    cuts.windows(2).all(|w| f(w[0]) * f(w[1]) > 0.0)
}

/// Random linear trajectories whose exact time of impact T is known by
/// construction: at T the point lies inside the triangle (resp. the edges
/// cross), and the coplanarity cubic, necessary for any contact, has no
/// root before T (cases with an earlier root are redrawn). The reported
/// collision-free step must be ≤ T and ≥ 0.8 T.
fn ccd_trials(edge_edge: bool) -> (usize, f64) {
    let ccd = ergon::contact::ccd::AdditiveCcd::default();
    let mut rng = Rng(if edge_edge { 77 } else { 99 });
    let (mut n, mut worst) = (0, f64::INFINITY);
    while n < 10_000 {
        let toi = rng.range(0.05, 1.0);
        let q = rng.vec(1.0);
        let at_toi: [Vector3<f64>; 4] = if edge_edge {
            let (da, db) = (rng.vec(1.0), rng.vec(1.0));
            let (a, b) = (rng.range(0.05, 0.95), rng.range(0.05, 0.95));
            [
                q - da * a,
                q + da * (1.0 - a),
                q - db * b,
                q + db * (1.0 - b),
            ]
        } else {
            let (t0, t1, t2) = (q + rng.vec(1.0), q + rng.vec(1.0), q + rng.vec(1.0));
            let (b1, b2) = (rng.range(0.02, 0.96), rng.range(0.02, 0.96));
            if b1 + b2 > 0.98 {
                continue;
            }
            [t0 + (t1 - t0) * b1 + (t2 - t0) * b2, t0, t1, t2]
        };
        // Common motion plus per-vertex motion of varying relative size.
        // First primitive's common motion, second's, and per-vertex motion of
        // varying relative size (rotating, shearing primitives).
        let (va, vb) = (rng.vec(2.0), rng.vec(2.0));
        let spread = rng.range(0.0, 1.5);
        let w: [Vector3<f64>; 4] = std::array::from_fn(|_| rng.vec(spread));
        let v = if edge_edge {
            [va + w[0], va + w[1], vb + w[2], vb + w[3]]
        } else {
            [va + w[0], vb + w[1], vb + w[2], vb + w[3]]
        };
        let x0: [Vector3<f64>; 4] = std::array::from_fn(|a| at_toi[a] - v[a] * toi);
        let cubic = if edge_edge {
            coplanarity_cubic(
                [x0[0] - x0[2], v[0] - v[2]],
                [x0[1] - x0[0], v[1] - v[0]],
                [x0[3] - x0[2], v[3] - v[2]],
            )
        } else {
            coplanarity_cubic(
                [x0[0] - x0[1], v[0] - v[1]],
                [x0[2] - x0[1], v[2] - v[1]],
                [x0[3] - x0[1], v[3] - v[1]],
            )
        };
        if !no_root_before(cubic, toi * (1.0 - 1e-9)) {
            continue;
        }
        let t = if edge_edge {
            ccd.edge_edge(&x0, &v, 1.0)
        } else {
            ccd.point_triangle(&x0, &v, 1.0)
        };
        assert!(
            t <= toi,
            "overshoot: step {t} > TOI {toi} (case {n}, {x0:?}, {v:?})"
        );
        if t / toi < 0.8 && std::env::var("CCD_DEBUG").is_ok() {
            let d = |s: f64| {
                let y: [Vector3<f64>; 4] = std::array::from_fn(|a| x0[a] + v[a] * s);
                if edge_edge {
                    EdgeEdgeDistance.energy(&y).sqrt()
                } else {
                    PointTriangleDistance.energy(&y).sqrt()
                }
            };
            let prof: Vec<String> = (0..=20)
                .map(|k| format!("{:.3e}", d(toi * k as f64 / 20.0)))
                .collect();
            println!("ratio {:.3}: d(k TOI/20) = {}", t / toi, prof.join(" "));
        }
        worst = worst.min(t / toi);
        n += 1;
    }
    (n, worst)
}

#[test]
fn additive_ccd_never_overshoots_and_is_tight() {
    for ee in [false, true] {
        let (n, worst) = ccd_trials(ee);
        println!(
            "{}: {n} cases, min step / TOI = {worst:.4}",
            if ee { "EE" } else { "PT" }
        );
        assert!(worst >= 0.8, "step / TOI = {worst} < 0.8");
    }
}

#[test]
fn additive_ccd_separating_and_static_pairs() {
    let ccd = ergon::contact::ccd::AdditiveCcd::default();
    let x = pt(Vector3::new(0.5, 0.5, 1.0));
    // moving away, or not at all: the full step
    let up = [
        Vector3::new(0.0, 0.0, 1.0),
        Vector3::zeros(),
        Vector3::zeros(),
        Vector3::zeros(),
    ];
    assert_eq!(ccd.point_triangle(&x, &up, 1.0), 1.0);
    assert_eq!(ccd.point_triangle(&x, &[Vector3::zeros(); 4], 1.0), 1.0);
    // head-on: TOI 0.5
    let down = up.map(|v| v * -2.0);
    let t = ccd.point_triangle(&x, &down, 1.0);
    assert!((0.45..=0.5).contains(&t), "{t}");
}

// ---------------------------------------------------------------------------
// Simulations
// ---------------------------------------------------------------------------

use ergon::System;
use ergon::contact::intersection::first_intersection;
use ergon::contact::{ContactEuler, ContactSurface, IpcContact};
use ergon::energies::{Area, DihedralBending, Distance, HalfSpaceBarrier, NeoHookean};
use ergon::integrator::Integrator;
use ergon::mesh::{TetMesh, tet_box, tri_grid};
use ergon::newton::NewtonSettings;
use std::sync::{Arc, Mutex};

/// Blocks of `n`³ × 6 tets, edge `size`, lower corners at `corners`, as one
/// mesh.
fn blocks(n: usize, size: f64, corners: &[Vector3<f64>]) -> TetMesh {
    let mut mesh = TetMesh::default();
    for c in corners {
        let mut b = tet_box([n, n, n], Vector3::repeat(size));
        let offset = mesh.vertices.len();
        mesh.vertices.extend(b.vertices.drain(..).map(|p| p + c));
        mesh.tets
            .extend(b.tets.iter().map(|t| t.map(|v| v + offset)));
    }
    mesh
}

fn settings(tolerance: f64) -> NewtonSettings {
    NewtonSettings {
        tolerance,
        max_iterations: 200,
        ..NewtonSettings::default()
    }
}

/// A falling stack: `mesh` under gravity, a ground barrier, IPC between the
/// blocks.
fn stack_scene(mesh: &TetMesh, d_hat: f64, ground: bool) -> (System, ContactEuler) {
    let mut sys = System::new();
    let material = NeoHookean::new(Lame::from_young_poisson(1e5, 0.4).unwrap());
    let body = sys.add_tet_mesh("blocks", mesh, material, 500.0).unwrap();
    if ground {
        sys.set_gravity(Vector3::new(0.0, 0.0, -9.81)).unwrap();
        let g = HalfSpaceBarrier::new(Vector3::z(), 0.0, d_hat)
            .unwrap()
            .with_stiffness(1e3)
            .unwrap();
        let v: Vec<[usize; 1]> = body.clone().map(|v| [v]).collect();
        sys.add_elements("ground", v.clone(), vec![g; v.len()])
            .unwrap();
    }
    let surface = ContactSurface::from_tet_mesh(mesh, body.start);
    let contact = IpcContact::new(surface, sys.positions(), d_hat).unwrap();
    (sys, ContactEuler::new(contact, settings(1e-6)))
}

/// Signed volumes of all tets (> 0 when not inverted).
fn min_tet_volume(mesh: &TetMesh, x: &[f64]) -> f64 {
    let p = |v: usize| Vector3::new(x[3 * v], x[3 * v + 1], x[3 * v + 2]);
    mesh.tets
        .iter()
        .map(|t| {
            (p(t[1]) - p(t[0]))
                .cross(&(p(t[2]) - p(t[0])))
                .dot(&(p(t[3]) - p(t[0])))
        })
        .fold(f64::INFINITY, f64::min)
}

/// Checks every accepted Newton iterate: no intersecting surface triangle
/// pair (exact orientation tests, brute force) and no inverted tet.
fn install_checker(
    integrator: &mut ContactEuler,
    triangles: Vec<[usize; 3]>,
    mesh: Option<TetMesh>,
) -> Arc<Mutex<(usize, Vec<String>)>> {
    let log = Arc::new(Mutex::new((0usize, Vec::new())));
    let sink = log.clone();
    integrator.observer = Some(Box::new(move |x: &[f64]| {
        let mut l = sink.lock().unwrap();
        l.0 += 1;
        let k = l.0;
        if let Some((i, j)) = first_intersection(&triangles, x) {
            l.1.push(format!("iterate {k}: triangles {i} and {j} intersect"));
        }
        if let Some(m) = &mesh {
            let v = min_tet_volume(m, x);
            if v.is_nan() || v <= 0.0 {
                l.1.push(format!("iterate {k}: inverted tet (6V = {v:e})"));
            }
        }
    }));
    log
}

#[test]
fn contact_stack_never_intersects() {
    let mesh = blocks(
        2,
        0.2,
        &[
            Vector3::new(-0.1, -0.1, 0.01),
            Vector3::new(-0.05, -0.08, 0.24),
            Vector3::new(-0.12, -0.1, 0.47),
        ],
    );
    let (mut sys, mut integrator) = stack_scene(&mesh, 2e-3, true);
    let tris = ContactSurface::from_tet_mesh(&mesh, 0).triangles().to_vec();
    let log = install_checker(&mut integrator, tris, Some(mesh.clone()));
    let mut max_pairs = 0;
    for _ in 0..40 {
        let r = integrator.step(&mut sys, 0.01).unwrap();
        assert!(r.converged, "{r}");
        max_pairs = max_pairs.max(integrator.info.active_pairs);
    }
    let l = log.lock().unwrap();
    assert!(l.1.is_empty(), "{:?}", &l.1[..l.1.len().min(5)]);
    assert!(l.0 > 80, "{} iterates checked", l.0);
    assert!(max_pairs > 0, "the blocks came into contact");
    println!("{} iterates checked, up to {max_pairs} active pairs", l.0);
}

/// Two cloth sheets dropped onto a fixed block: cloth–cloth and cloth–solid
/// contact in one surface; every accepted iterate is intersection-free.
#[test]
fn cloth_layers_never_intersect() {
    let mut sys = System::new();
    let n = 6;
    let mut tris_all = Vec::new();
    for (k, z) in [0.12, 0.15].iter().enumerate() {
        let mut m = tri_grid([n, n], Vector2::new(0.3, 0.3));
        for p in &mut m.vertices {
            *p += Vector3::new(-0.15 + 0.02 * k as f64, -0.15, *z);
        }
        let r = sys.add_vertices(&m.vertices).unwrap();
        let tris: Vec<[usize; 3]> = m.triangles.iter().map(|t| t.map(|v| v + r.start)).collect();
        let x = &m.vertices;
        for t in &m.triangles {
            let a = 0.5 * (x[t[1]] - x[t[0]]).cross(&(x[t[2]] - x[t[0]])).norm();
            for &v in t {
                sys.add_mass(v + r.start, 0.2 * a / 3.0).unwrap();
            }
        }
        let mut edges: Vec<[usize; 2]> = m
            .triangles
            .iter()
            .flat_map(|t| [[t[0], t[1]], [t[1], t[2]], [t[2], t[0]]])
            .map(|[a, b]| [a.min(b), a.max(b)])
            .collect();
        edges.sort_unstable();
        edges.dedup();
        let dist: Vec<Distance> = edges
            .iter()
            .map(|e| {
                Distance::new(&e.map(|v| x[v]))
                    .unwrap()
                    .with_stiffness(50.0)
                    .unwrap()
            })
            .collect();
        let area: Vec<Area> = m
            .triangles
            .iter()
            .map(|t| {
                Area::new(&t.map(|v| x[v]))
                    .unwrap()
                    .with_stiffness(10.0)
                    .unwrap()
            })
            .collect();
        let g = |e: &[usize; 2]| e.map(|v| v + r.start);
        sys.add_elements(format!("stretch{k}"), edges.iter().map(g).collect(), dist)
            .unwrap();
        sys.add_elements(format!("area{k}"), tris.clone(), area)
            .unwrap();
        let _ = DihedralBending::new; // bending is irrelevant to contact here
        tris_all.extend(tris);
    }
    // A fixed block 0.1 m wide under the cloth's centre.
    let block = tet_box([1, 1, 1], Vector3::new(0.1, 0.1, 0.1));
    let r = sys
        .add_vertices(
            &block
                .vertices
                .iter()
                .map(|p| p + Vector3::new(-0.05, -0.05, 0.0))
                .collect::<Vec<_>>(),
        )
        .unwrap();
    for v in r.clone() {
        sys.fix_vertex(v).unwrap();
    }
    let mut surface = ContactSurface::from_triangles(&tris_all).unwrap();
    surface.extend(&ContactSurface::from_tet_mesh(&block, r.start));
    let all_tris = surface.triangles().to_vec();
    sys.set_gravity(Vector3::new(0.0, 0.0, -9.81)).unwrap();
    let contact = IpcContact::new(surface, sys.positions(), 2e-3).unwrap();
    let mut integrator = ContactEuler::new(contact, settings(1e-5));
    let log = install_checker(&mut integrator, all_tris, None);
    let mut max_pairs = 0;
    for _ in 0..30 {
        let r = integrator.step(&mut sys, 0.01).unwrap();
        assert!(r.converged, "{r}");
        max_pairs = max_pairs.max(integrator.info.active_pairs);
    }
    let l = log.lock().unwrap();
    assert!(l.1.is_empty(), "{:?}", &l.1[..l.1.len().min(5)]);
    assert!(
        max_pairs > 20,
        "cloth–cloth and cloth–block contact happened ({max_pairs})"
    );
    println!("{} iterates checked, up to {max_pairs} active pairs", l.0);
}

/// Two equal blocks meeting head-on without gravity or friction keep their
/// total momentum (zero) to the Newton tolerance, and bounce apart.
#[test]
fn head_on_blocks_conserve_momentum() {
    let mesh = blocks(
        2,
        0.2,
        &[
            Vector3::new(-0.205, -0.1, 0.0),
            Vector3::new(0.005, -0.1, 0.0),
        ],
    );
    let (mut sys, mut integrator) = stack_scene(&mesh, 2e-3, false);
    let nv = sys.num_vertices();
    for v in 0..nv {
        let s = if v < nv / 2 { 1.0 } else { -1.0 };
        sys.set_velocity(v, Vector3::new(s * 0.5, 0.0, 0.0))
            .unwrap();
    }
    let scale = sys.total_mass() * 0.5;
    let mut contact = false;
    for _ in 0..15 {
        let r = integrator.step(&mut sys, 0.005).unwrap();
        assert!(r.converged, "{r}");
        contact |= integrator.info.active_pairs > 0;
        let p = sys.momentum();
        assert!(
            p.norm() <= 1e-6 * scale,
            "momentum drift {p:?} (scale {scale})"
        );
    }
    assert!(contact);
    let left: f64 = (0..nv / 2).map(|v| sys.velocity(v).x).sum::<f64>() / (nv / 2) as f64;
    assert!(left < 0.0, "the left block bounced back (mean vx = {left})");
}

/// A block resting on a fixed block under gravity: every active gap in
/// (0, d̂), and the contact forces on the upper block sum to its weight.
#[test]
fn resting_block_is_held_by_its_weight() {
    let d_hat = 2e-3;
    // A 6 cm block over the middle of a fixed 12 cm one (inside its top
    // face: frictionless contact then pushes only vertically).
    let mut mesh = blocks(2, 0.12, &[Vector3::new(-0.06, -0.06, 0.0)]);
    let upper = blocks(2, 0.06, &[Vector3::new(-0.027, -0.023, 0.12 + 0.5 * d_hat)]);
    let offset = mesh.vertices.len();
    mesh.vertices.extend(upper.vertices);
    mesh.tets
        .extend(upper.tets.iter().map(|t| t.map(|v| v + offset)));
    let (mut sys, mut integrator) = stack_scene(&mesh, d_hat, false);
    sys.set_gravity(Vector3::new(0.0, 0.0, -9.81)).unwrap();
    let nv = sys.num_vertices();
    for v in 0..nv / 2 {
        sys.fix_vertex(v).unwrap();
    }
    for _ in 0..150 {
        let r = integrator.step(&mut sys, 0.02).unwrap();
        assert!(r.converged, "{r}");
    }
    let x = sys.positions().to_vec();
    let pairs = integrator.contact.active(&x);
    let c: Vector3<f64> =
        (nv / 2..nv).map(|v| sys.position(v)).sum::<Vector3<f64>>() / (nv / 2) as f64;
    println!("upper centre {c:?}, κ {}", integrator.contact.stiffness());
    assert!(!pairs.is_empty());
    for p in &pairs.point_triangle {
        let d = PointTriangleDistance
            .energy(&ergon::contact::collisions::gather(&x, p))
            .sqrt();
        assert!(d > 0.0 && d < d_hat, "gap {d}");
    }
    let mut g = vec![0.0; x.len()];
    integrator.contact.add_gradient(&x, &mut g);
    let upper_mass: f64 = sys.masses()[nv / 2..].iter().sum();
    let fz: f64 = (nv / 2..nv).map(|v| -g[3 * v + 2]).sum();
    // Vertical settling (frictionless: the block may still drift sideways).
    let vmax = (nv / 2..nv)
        .map(|v| sys.velocity(v).z.abs())
        .fold(0.0, f64::max);
    let weight = upper_mass * 9.81;
    println!("contact force {fz}, weight {weight}, max |v| {vmax:e}");
    assert!(vmax < 1e-4, "settled: max |v_z| = {vmax}");
    assert!(
        (fz - weight).abs() <= 1e-4 * weight,
        "Σ f_z = {fz} vs m g = {weight}"
    );
}

/// Bit-identical results with 1 and 2 threads on the stack scene.
#[test]
fn stack_is_deterministic_across_thread_counts() {
    let run = |threads: usize| -> Vec<f64> {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| {
            let mesh = blocks(
                2,
                0.2,
                &[
                    Vector3::new(-0.1, -0.1, 0.01),
                    Vector3::new(-0.05, -0.08, 0.22),
                ],
            );
            let (mut sys, mut integrator) = stack_scene(&mesh, 2e-3, true);
            for _ in 0..25 {
                integrator.step(&mut sys, 0.01).unwrap();
            }
            sys.positions().to_vec()
        })
    };
    let (a, b) = (run(1), run(2));
    assert!(a.iter().zip(&b).all(|(x, y)| x.to_bits() == y.to_bits()));
}

/// The intersection checker itself can fail: crossing triangles are found,
/// separated and coplanar-adjacent ones are not.
#[test]
fn intersection_checker_detects_crossings() {
    use ergon::contact::intersection::triangles_intersect;
    let t = [Vector3::zeros(), Vector3::x(), Vector3::y()];
    let crossing = [
        Vector3::new(0.2, 0.2, -0.5),
        Vector3::new(0.2, 0.2, 0.5),
        Vector3::new(0.3, 0.9, 0.5),
    ];
    let above = crossing.map(|p| p + Vector3::new(0.0, 0.0, 0.6));
    let beside = [
        Vector3::new(1.0, 1.0, 0.0),
        Vector3::new(2.0, 1.0, 0.0),
        Vector3::new(1.0, 2.0, 0.0),
    ];
    assert!(triangles_intersect(&t, &crossing));
    assert!(!triangles_intersect(&t, &above));
    assert!(!triangles_intersect(&t, &beside));
    let x: Vec<f64> = t
        .iter()
        .chain(&crossing)
        .flat_map(|p| [p.x, p.y, p.z])
        .collect();
    assert_eq!(
        first_intersection(&[[0, 1, 2], [3, 4, 5]], &x),
        Some((0, 1))
    );
}

/// The line search's shortcut: the narrow phase over the swept candidates
/// of a segment (boxes grown by d̂/2) finds exactly the pairs of the full
/// broad + narrow phase at every point of the segment.
#[test]
fn segment_candidates_find_every_active_pair() {
    use ergon::contact::collisions::{active_pairs, swept_candidates_within};
    let d_hat = 0.02;
    let mesh = blocks(2, 0.2, &[Vector3::zeros(), Vector3::new(0.05, -0.03, 0.25)]);
    let surface = ContactSurface::from_tet_mesh(&mesh, 0);
    let x: Vec<f64> = mesh.vertices.iter().flat_map(|p| [p.x, p.y, p.z]).collect();
    let contact = IpcContact::new(surface.clone(), &x, d_hat).unwrap();
    // The upper block falls by 6 cm and tilts: it passes within d̂.
    let nv = mesh.vertices.len();
    let mut dx = vec![0.0; x.len()];
    for v in nv / 2..nv {
        dx[3 * v + 2] = -0.06 + 0.02 * mesh.vertices[v].x;
        dx[3 * v] = 0.01;
    }
    let candidates = swept_candidates_within(&surface, &x, &dx, 0.5 * d_hat);
    let mut seen = 0;
    for k in 0..=40 {
        let t = k as f64 / 40.0 * 0.8;
        let xt: Vec<f64> = x.iter().zip(&dx).map(|(a, d)| a + t * d).collect();
        let full = contact.active(&xt);
        assert_eq!(active_pairs(&candidates, &xt, d_hat), full, "t = {t}");
        seen += full.len();
    }
    assert!(seen > 0, "the blocks come within d̂");
}
