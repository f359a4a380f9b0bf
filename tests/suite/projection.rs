//! PSD projection: analytic eigensystems of the built-in materials against
//! the numeric projection of their tangents; the numeric projection itself;
//! projected element Hessians.

use ergon::Tet4;
use ergon::energies::{Arap, Corotated, LinearElastic, NeoHookean, StVK, StableNeoHookean};
use ergon::math::eigenvalues_within3;
use ergon::prelude::*;
use ergon::projection::{jacobi_eigen, project_symmetric, svd3};

/// Deformation gradients: near rest, stretched, compressed, sheared,
/// rotated, strongly compressed along one axis (indefinite tangents).
fn samples() -> Vec<Matrix3<f64>> {
    let rot = |a: f64, axis: Vector3<f64>| {
        *nalgebra::Rotation3::from_axis_angle(&nalgebra::Unit::new_normalize(axis), a).matrix()
    };
    let mut out = vec![
        Matrix3::identity(),
        Matrix3::new(1.01, 0.002, 0.0, -0.001, 0.995, 0.003, 0.0, 0.001, 1.0),
        Matrix3::from_diagonal(&Vector3::new(1.5, 1.2, 0.9)),
        Matrix3::from_diagonal(&Vector3::new(0.5, 0.7, 0.6)),
        Matrix3::from_diagonal(&Vector3::new(0.3, 1.0, 1.0)),
        Matrix3::from_diagonal(&Vector3::new(0.8, 0.8, 0.8)),
        Matrix3::new(1.0, 0.6, 0.1, 0.0, 0.9, 0.3, 0.2, 0.0, 1.1),
    ];
    let base = out.clone();
    for f in base {
        out.push(
            rot(0.7, Vector3::new(1.0, 2.0, 3.0)) * f * rot(-1.1, Vector3::new(-1.0, 0.5, 0.2)),
        );
    }
    out
}

fn max_abs(a: &SMatrix<f64, 9, 9>) -> f64 {
    a.iter().fold(0.0f64, |m, v| m.max(v.abs()))
}

fn check<M: EnergyDensity>(name: &str, m: &M, fs: &[Matrix3<f64>]) {
    let mut rebuilt = 0;
    for f in fs {
        let a: SMatrix<f64, 9, 9> = m.tangent(f);
        let scale = max_abs(&a).max(1e-300);
        for p in [
            Projection::Clamp(0.0),
            Projection::Clamp(1e-3 * scale),
            Projection::Abs,
        ] {
            let analytic: SMatrix<f64, 9, 9> = m.projected_tangent(f, p);
            let numeric = project_symmetric(&a, p);
            let err = max_abs(&(analytic - numeric)) / scale;
            assert!(err < 1e-9, "{name} {p:?} at {f}: relative error {err}");
            if analytic != a {
                rebuilt += 1;
            }
            // PSD (to round-off).
            let (_, l) = jacobi_eigen(&analytic);
            assert!(
                l.min() >= p.floor() - 1e-10 * scale,
                "{name} {p:?}: {}",
                l.min()
            );
        }
        let none: SMatrix<f64, 9, 9> = m.projected_tangent(f, Projection::None);
        assert_eq!(none, a);
    }
    // The analytic rebuild path was exercised, not only the early-out.
    assert!(rebuilt > 0, "{name}: every sample was already PSD");
}

#[test]
fn analytic_projection_matches_numeric_projection() {
    let lame = Lame::from_young_poisson(1e5, 0.4).unwrap();
    let fs = samples();
    check("NeoHookean", &NeoHookean::new(lame), &fs);
    check(
        "StableNeoHookean",
        &StableNeoHookean::new(lame).unwrap(),
        &fs,
    );
    check("Corotated", &Corotated::new(lame), &fs);
    check("Arap", &Arap::new(lame), &fs);
    check("StVK", &StVK::new(lame), &fs);
    // Linear elasticity: constant tangent, PSD except the zero skew modes;
    // Clamp(ε) lifts them to ε.
    let le = LinearElastic::new(lame);
    for p in [
        Projection::Clamp(0.0),
        Projection::Clamp(10.0),
        Projection::Abs,
    ] {
        let f = Matrix3::identity();
        let a: SMatrix<f64, 9, 9> = le.tangent(&f);
        let analytic: SMatrix<f64, 9, 9> = le.projected_tangent(&f, p);
        let numeric = project_symmetric(&a, p);
        assert!(max_abs(&(analytic - numeric)) < 1e-9 * max_abs(&a), "{p:?}");
    }
}

#[test]
fn stable_neo_hookean_projection_handles_inversion() {
    let snh = StableNeoHookean::new(Lame::from_young_poisson(1e5, 0.3).unwrap()).unwrap();
    let fs = [
        Matrix3::from_diagonal(&Vector3::new(1.0, 1.0, -0.5)),
        Matrix3::from_diagonal(&Vector3::new(-0.8, 0.9, 1.1)),
        Matrix3::new(0.2, 0.9, 0.0, 1.0, 0.1, 0.3, 0.0, 0.2, 0.7), // det < 0
    ];
    assert!(fs.iter().all(|f| f.determinant() < 0.0));
    check("StableNeoHookean (inverted)", &snh, &fs);
}

#[test]
fn svd3_reconstructs_with_rotations_when_signed() {
    for f in samples().iter().chain(&[
        Matrix3::from_diagonal(&Vector3::new(1.0, 1.0, -0.5)),
        Matrix3::new(1.0, 2.0, 3.0, 2.0, 4.0, 6.0, 1.0, 0.0, 1.0), // rank 2
    ]) {
        for signed in [false, true] {
            let s = svd3(f, signed).unwrap();
            let back = s.u * Matrix3::from_diagonal(&s.sigma) * s.v.transpose();
            assert!((back - f).norm() < 1e-12 * f.norm(), "{f} signed={signed}");
            assert!((s.u.transpose() * s.u - Matrix3::identity()).norm() < 1e-12);
            assert!((s.v.transpose() * s.v - Matrix3::identity()).norm() < 1e-12);
            if signed {
                assert!(s.u.determinant() > 0.0 && s.v.determinant() > 0.0);
                assert_eq!(s.sigma[2] < 0.0, f.determinant() < -1e-12);
            } else {
                assert!(s.sigma.iter().all(|&x| x >= 0.0));
            }
        }
    }
}

/// Nearly diagonal blocks take every branch of the Jacobi rotation (the
/// closed form, the series for 2¹⁰ ≤ |θ| < 2²⁷, the small angle beyond):
/// Q is orthogonal and Q Λ Qᵀ rebuilds the block to round-off, and the
/// eigenvalues match nalgebra's to round-off, for off-diagonal entries from
/// 10⁻¹ to 10⁻¹² of the diagonal's spread.
#[test]
fn jacobi_rotations_stay_orthogonal_and_exact_at_every_angle() {
    let base = Matrix3::from_diagonal(&Vector3::new(3.0, 1.7, 0.4));
    let pattern = Matrix3::new(0.0, 1.0, -0.7, 1.0, 0.0, 0.4, -0.7, 0.4, 0.0);
    for eps in [1e-1, 1e-3, 1e-5, 1e-7, 1e-9, 1e-12] {
        let h = base + pattern * eps;
        let (q, l) = jacobi_eigen(&h);
        let rebuilt = q * Matrix3::from_diagonal(&l) * q.transpose();
        assert!((rebuilt - h).norm() < 4e-15 * h.norm(), "eps {eps}");
        assert!(
            (q.transpose() * q - Matrix3::identity()).norm() < 4e-15,
            "eps {eps}"
        );
        let mut ours: Vec<f64> = l.iter().copied().collect();
        let mut reference: Vec<f64> = h.symmetric_eigen().eigenvalues.iter().copied().collect();
        ours.sort_by(f64::total_cmp);
        reference.sort_by(f64::total_cmp);
        for (a, b) in ours.iter().zip(&reference) {
            assert!(
                (a - b).abs() < 1e-14,
                "eps {eps}: {ours:?} vs {reference:?}"
            );
        }
    }
}

#[test]
fn numeric_projection_of_odd_sizes_uses_jacobi_and_is_exact() {
    // K = 5: the Jacobi fallback.
    let h = SMatrix::<f64, 5, 5>::from_fn(|i, j| ((i * 7 + j * 3) % 5) as f64 - 2.0);
    let h = h + h.transpose();
    let p = project_symmetric(&h, Projection::Abs);
    let (q, l) = jacobi_eigen(&h);
    let rebuilt = q * SMatrix::<f64, 5, 5>::from_diagonal(&l) * q.transpose();
    assert!((rebuilt - h).norm() < 1e-12 * h.norm());
    let abs = q * SMatrix::<f64, 5, 5>::from_diagonal(&l.map(f64::abs)) * q.transpose();
    assert!((p - abs).norm() < 1e-12 * h.norm());
    assert!(l.min() < 0.0, "test matrix should be indefinite");
    // A diagonally dominant block is returned unchanged (early-out).
    let dd = SMatrix::<f64, 5, 5>::identity() * 10.0 + SMatrix::from_element(0.5);
    assert_eq!(project_symmetric(&dd, Projection::Abs), dd);
}

#[test]
fn projected_tet_hessian_is_psd_and_equals_projected_tangent_chain() {
    let lame = Lame::from_young_poisson(1e5, 0.45).unwrap();
    let rest = [Vector3::zeros(), Vector3::x(), Vector3::y(), Vector3::z()];
    let tet = Tet4::new(&rest, NeoHookean::new(lame)).unwrap();
    // Compressed and sheared.
    let x = [
        Vector3::zeros(),
        Vector3::new(0.6, 0.1, 0.0),
        Vector3::new(0.2, 0.5, 0.1),
        Vector3::new(0.0, 0.1, 0.7),
    ];
    let h = tet.hessian(&x);
    let hp = tet.projected_hessian(&x, Projection::Clamp(0.0));
    let (_, l) = jacobi_eigen(&h);
    assert!(
        l.min() < -1e-6 * h.norm(),
        "raw Hessian should be indefinite"
    );
    let (_, lp) = jacobi_eigen(&hp);
    assert!(lp.min() > -1e-10 * h.norm());
    let (g, hp2) = tet.gradient_projected_hessian(&x, Projection::Clamp(0.0));
    assert_eq!(hp, hp2);
    assert!((g - tet.gradient(&x)).norm() <= 1e-12 * g.norm());
}

#[test]
fn closed_form_eigenvalues_match_jacobi() {
    for f in samples() {
        let c = f.transpose() * f + Matrix3::new(0.0, 0.3, -0.1, 0.3, 0.0, 0.2, -0.1, 0.2, -1.0);
        let ev = ergon::projection::symmetric_eigenvalues3(&c);
        let (_, l) = jacobi_eigen(&c);
        let mut l: Vec<f64> = l.iter().copied().collect();
        l.sort_by(|a, b| b.total_cmp(a));
        for k in 0..3 {
            assert!((ev[k] - l[k]).abs() < 1e-12 * c.norm(), "{ev:?} vs {l:?}");
        }
    }
    // Repeated eigenvalues.
    assert_eq!(
        ergon::projection::symmetric_eigenvalues3(&(Matrix3::identity() * 2.0)),
        [2.0; 3]
    );
}

/// A small deterministic generator for the constructed blocks.
struct Lcg(u64);
impl Lcg {
    fn next(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (self.0 >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
    }
}

/// Q diag(λ) Qᵀ with a random orthogonal Q (the eigenvectors of a random
/// symmetric matrix), symmetric to the last bit.
fn constructed<const K: usize>(r: &mut Lcg, lambda: &[f64; K]) -> SMatrix<f64, K, K> {
    let m = SMatrix::<f64, K, K>::from_fn(|_, _| r.next());
    let (q, _) = jacobi_eigen(&(m + m.transpose()));
    let h = q
        * SMatrix::<f64, K, K>::from_diagonal(&SVector::from_column_slice(lambda))
        * q.transpose();
    (h + h.transpose()) * 0.5
}

/// Eigenvalues in [floor + δ s, floor + s] (log-uniform), `zeros` of them
/// set to the floor (null modes, as in a stencil's Hessian), and the
/// smallest to floor + δ s.
fn spectrum<const K: usize>(r: &mut Lcg, floor: f64, s: f64, delta: f64, zeros: usize) -> [f64; K] {
    let mut l = [0.0; K];
    for (i, li) in l.iter_mut().enumerate() {
        *li = if i < zeros {
            floor
        } else {
            floor + s * 10f64.powf(-6.0 * (0.5 + 0.5 * r.next()))
        };
    }
    l[K - 1] = floor + s;
    l[zeros] = floor + delta * s;
    l
}

fn psd_test_case<const K: usize>(seed: u64) {
    use ergon::projection::psd_above;
    let mut r = Lcg(seed);
    for trial in 0..200 {
        let zeros = [0, 0, 3, 6][trial % 4].min(K - 2);
        let (floor, projection) = match trial % 3 {
            0 => (0.0, Projection::Abs),
            1 => (0.0, Projection::Clamp(0.0)),
            _ => (1e-3, Projection::Clamp(1e-3)),
        };
        // Null modes sit exactly at the floor: only with floor 0 (Abs,
        // Clamp(0)) is that PSD and left alone.
        let zeros = if floor == 0.0 { zeros } else { 0 };
        let s = 10f64.powf(3.0 * r.next());
        let floor = floor * s;
        let projection = match projection {
            Projection::Clamp(e) => Projection::Clamp(e * s),
            p => p,
        };
        // Definite (above the floor by 1e-8 relative): returned bit-unchanged.
        let l = spectrum(&mut r, floor, s, 1e-8, zeros);
        let h = constructed::<K>(&mut r, &l);
        assert!(
            psd_above(&h, floor),
            "K={K} trial {trial}: definite block rejected"
        );
        assert_eq!(project_symmetric(&h, projection), h, "K={K} trial {trial}");
        // Indefinite (below the floor by 1e-8 relative): never passed.
        let l = spectrum(&mut r, floor, s, -1e-8, zeros);
        let h = constructed::<K>(&mut r, &l);
        assert!(
            !psd_above(&h, floor),
            "K={K} trial {trial}: indefinite block passed"
        );
        let p = project_symmetric(&h, projection);
        assert_ne!(p, h);
        let (_, l) = jacobi_eigen(&p);
        assert!(
            l.min() >= floor - 1e-12 * s,
            "K={K} trial {trial}: {}",
            l.min()
        );
    }
    // NaN and ∞ never pass.
    let mut h = SMatrix::<f64, K, K>::identity();
    h[(K - 1, 0)] = f64::NAN;
    h[(0, K - 1)] = f64::NAN;
    assert!(!psd_above(&h, 0.0));
    h[(K - 1, 0)] = f64::INFINITY;
    assert!(!psd_above(&h, 0.0));
}

#[test]
fn psd_test_returns_definite_blocks_bit_unchanged_and_never_passes_indefinite_ones() {
    psd_test_case::<9>(1);
    psd_test_case::<12>(2);
    psd_test_case::<6>(3);
}

#[test]
fn eigenvalues_within3_agrees_with_the_eigenvalues() {
    let mut r = Lcg(41);
    let mut seen = [0usize; 2];
    for case in 0..2000 {
        let l: [f64; 3] = std::array::from_fn(|_| 3.0 * r.next());
        let m = constructed(&mut r, &l);
        let (min, max) = (
            l.iter().copied().fold(f64::INFINITY, f64::min),
            l.iter().copied().fold(f64::NEG_INFINITY, f64::max),
        );
        // Bounds 10⁻⁶ or more away from the spectrum's ends (rounding of
        // the constructed matrix is ~10⁻¹⁵), on either side.
        let gap = |k: usize| 1e-6 + 0.5 * (k % 7) as f64 / 7.0;
        let lo = if case % 3 == 0 {
            f64::NEG_INFINITY
        } else if case % 2 == 0 {
            min - gap(case)
        } else {
            min + gap(case)
        };
        let hi = if case % 5 == 0 {
            f64::INFINITY
        } else if case % 4 < 2 {
            max + gap(case + 1)
        } else {
            max - gap(case + 1)
        };
        let expected = lo < min && max < hi;
        assert_eq!(
            eigenvalues_within3(&m, lo, hi),
            expected,
            "case {case}: λ = {l:?}, ({lo}, {hi})"
        );
        seen[expected as usize] += 1;
    }
    assert!(
        seen[0] > 100 && seen[1] > 100,
        "both outcomes occur: {seen:?}"
    );
    assert!(!eigenvalues_within3(
        &(Matrix3::identity() * f64::NAN),
        -1.0,
        1.0
    ));
}

/// Neo-Hookean's `Abs` and `Clamp` tangents: returned bit-unchanged when
/// the tangent clears the floor by a margin, projected (as the numeric
/// projection does) when it does not, around rest (where the rotation
/// modes μ − (μ − λ ln J)/(σᵢσⱼ) cross zero), in tension, compression and
/// shear, and with λ = 0.
#[test]
fn neo_hookean_definite_tangents_are_returned_unchanged_and_the_rest_projected() {
    let mut r = Lcg(7);
    let mut counts = [0usize; 2];
    for case in 0..600 {
        let nu = [0.0, 0.3, 0.45][case % 3];
        let m = NeoHookean::new(Lame::from_young_poisson(1e5, nu).unwrap());
        let size = [0.02, 0.2, 0.6][(case / 3) % 3];
        let f = Matrix3::identity() + Matrix3::from_fn(|_, _| size * r.next());
        if f.determinant() < 0.2 {
            continue;
        }
        let tangent = m
            .evaluate::<3, 9>(&f, Need::Hessian(Projection::None))
            .hessian;
        let eig = tangent.symmetric_eigen().eigenvalues;
        let (lowest, radius) = (eig.min(), eig.amax());
        for projection in [
            Projection::Abs,
            Projection::Clamp(0.0),
            Projection::Clamp(1e-3 * radius),
        ] {
            let floor = projection.floor();
            let projected = m.evaluate::<3, 9>(&f, Need::Hessian(projection)).hessian;
            let reference = project_symmetric(&tangent, projection);
            let err = max_abs(&(projected - reference)) / max_abs(&reference);
            if lowest >= floor + 1e-6 * radius {
                assert_eq!(
                    projected, tangent,
                    "case {case}: definite, returned unchanged"
                );
                counts[0] += 1;
            } else if lowest < floor - 1e-6 * radius {
                assert_ne!(
                    projected, tangent,
                    "case {case}: below the floor, projected"
                );
                counts[1] += 1;
            }
            assert!(
                err <= 1e-9,
                "case {case}, {projection:?}: {err:e} from the numeric projection"
            );
        }
    }
    assert!(
        counts[0] > 300 && counts[1] > 300,
        "both branches exercised: {counts:?}"
    );
}
