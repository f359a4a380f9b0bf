//! Fiber-reinforced energies written in anisotropic invariants
//! ([`AnisotropicDensity`]): the invariant chain rule against AD over the
//! entries of F (a model using every invariant, in 2D and 3D), the built-in
//! Holzapfel–Gasser–Ogden model against its formula in F on both sides of
//! the fiber switch, the numeric projection, a Newton solve across the
//! switch, and a per-tet fiber field (a helix) through implicit Euler,
//! checked element by element against hand-built tets.

use ergon::System;
use ergon::ad;
use ergon::energies::HolzapfelGasserOgden;
use ergon::implicit_euler::ImplicitEuler;
use ergon::integrator::Integrator;
use ergon::mesh::tet_box;
use ergon::newton::NewtonSettings;
use ergon::prelude::*;
use ergon::quasi_static::QuasiStatic;
use proptest::prelude::*;

use crate::common::deformation::{deformation2, deformation3};

/// max |a − b| ≤ tol · max(max |b|, floor), no NaN anywhere.
fn close(a: &[f64], b: &[f64], tol: f64, floor: f64) -> Result<(), TestCaseError> {
    prop_assert!(a.iter().chain(b).all(|x| x.is_finite()), "{a:?} {b:?}");
    let scale = b.iter().fold(floor, |s, x| s.max(x.abs()));
    let err = a
        .iter()
        .zip(b)
        .fold(0.0f64, |s, (x, y)| s.max((x - y).abs()));
    prop_assert!(err <= tol * scale, "error {err:e} > {tol:e} · {scale:e}");
    Ok(())
}

/// ψ 1e-12, P 1e-10, tangent 1e-9 (relative to the largest entry, ≥ 1).
fn agree<M: EnergyDensity, const D: usize, const DD: usize>(
    m: &M,
    f: &SMatrix<f64, D, D>,
    reference: (f64, SMatrix<f64, D, D>, SMatrix<f64, DD, DD>),
) -> Result<(), TestCaseError> {
    let (psi, p, a) = m.psi_stress_tangent::<D, DD>(f);
    let (psi_r, p_r, a_r) = reference;
    close(&[psi], &[psi_r], 1e-12, 1.0)?;
    close(p.as_slice(), p_r.as_slice(), 1e-10, 1.0)?;
    close(a.as_slice(), a_r.as_slice(), 1e-9, 1.0)?;
    prop_assert_eq!(a, a.transpose());
    close(m.first_piola(f).as_slice(), p.as_slice(), 1e-14, 1.0)?;
    prop_assert_eq!(m.tangent::<D, DD>(f), a);
    close(&[m.psi(f)], &[psi], 1e-14, 1.0)?;
    Ok(())
}

/// Every invariant, coupled: a Neo-Hookean matrix, I₂, quadratic I₄ and
/// I₆ terms, I₅ and I₇ terms, and cross terms I₄ I₆, I₁ I₅, J I₄.
struct EveryInvariant {
    fibers: Fibers,
}

impl AnisotropicDensity for EveryInvariant {
    fn fibers(&self) -> Fibers {
        self.fibers
    }

    fn psi_fibers<T: Real>(&self, inv: &FiberInvariants<T>) -> T {
        if inv.j <= 0.0 {
            return T::from(f64::INFINITY);
        }
        let ln_j = inv.j.ln();
        let (e4, e6) = (inv.i4 - 1.0, inv.i6 - 1.0);
        (inv.i1 - inv.dim as f64) * 0.6 - ln_j * 1.2
            + ln_j * ln_j * 2.0
            + (inv.i2 - inv.dim as f64) * 0.1
            + e4 * e4 * 3.0
            + e6 * e6 * 1.5
            + (inv.i5 - 1.0) * (inv.i5 - 1.0) * 0.4
            + (inv.i7 - 1.0) * 0.3
            + e4 * e6 * 0.7
            + (inv.i1 - 3.0) * (inv.i5 - 1.0) * 0.2
            + (inv.j - 1.0) * e4 * 0.5
    }
}

impl EnergyDensity for EveryInvariant {
    fiber_kernels!();
}

/// The HGO formula written directly in F (I₄ = ‖Fa‖²).
struct HgoInF {
    mu: f64,
    lambda: f64,
    k1: f64,
    k2: f64,
    kappa: f64,
    a: Vector3<f64>,
    b: Option<Vector3<f64>>,
}

impl EnergyDensity for HgoInF {
    fn psi<T: Real, const D: usize>(&self, f: &SMatrix<T, D, D>) -> T {
        let j = det(f);
        if j <= 0.0 {
            return T::from(f64::INFINITY);
        }
        let i1 = first_invariant(f) + (3 - D) as f64;
        let ln_j = j.ln();
        let mut psi =
            (i1 - 3.0) * (0.5 * self.mu) - ln_j * self.mu + ln_j * ln_j * (0.5 * self.lambda);
        for dir in std::iter::once(self.a).chain(self.b) {
            let fa = SVector::<T, D>::from_fn(|i, _| {
                (0..D).fold(T::zero(), |s, k| s + f[(i, k)] * dir[k])
            });
            let i4 = fa.iter().fold(T::zero(), |s, &x| s + x * x);
            let e = (i1 - 3.0) * self.kappa + (i4 - 1.0) * (1.0 - 3.0 * self.kappa);
            if e > 0.0 {
                psi += ((e * e * self.k2).exp() - 1.0) * (0.5 * self.k1 / self.k2);
            }
        }
        psi
    }
}

fn unit(v: [f64; 3]) -> Vector3<f64> {
    Vector3::from(v).normalize()
}

fn direction3() -> impl Strategy<Value = Vector3<f64>> {
    prop::array::uniform3(-1.0..1.0f64)
        .prop_filter("nonzero", |v| Vector3::from(*v).norm() > 0.1)
        .prop_map(unit)
}

fn hgo_pair(
    kappa: f64,
    a: Vector3<f64>,
    b: Option<Vector3<f64>>,
) -> (HolzapfelGasserOgden, HgoInF) {
    let lame = Lame::from_young_poisson(30.0, 0.3).unwrap();
    let mut m = HolzapfelGasserOgden::new(lame, 8.0, 1.5, kappa, a).unwrap();
    if let Some(b) = b {
        m = m.with_second_fiber(b).unwrap();
    }
    let r = HgoInF {
        mu: lame.mu,
        lambda: lame.lambda,
        k1: 8.0,
        k2: 1.5,
        kappa,
        a,
        b,
    };
    (m, r)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(128))]

    /// The invariant chain rule (every invariant and cross term) against AD
    /// over F, one and two fibers, 3D and 2D.
    #[test]
    fn fiber_kernels_match_ad_over_f(
        f in deformation3(), g in deformation2(), a in direction3(), b in direction3(),
        theta in 0.0..std::f64::consts::TAU,
    ) {
        for fibers in [Fibers::one(a), Fibers::two(a, b)] {
            let m = EveryInvariant { fibers };
            agree::<_, 3, 9>(&m, &f, ad::psi_stress_tangent(&m, &f))?;
        }
        let (a2, b2) = (
            Vector3::new(theta.cos(), theta.sin(), 0.0),
            Vector3::new((2.0 * theta).sin(), (2.0 * theta).cos(), 0.0),
        );
        for fibers in [Fibers::one(a2), Fibers::two(a2, b2)] {
            let m = EveryInvariant { fibers };
            agree::<_, 2, 4>(&m, &g, ad::psi_stress_tangent(&m, &g))?;
        }
    }

    /// The built-in HGO against AD over F of its formula in F, with and
    /// without dispersion and a second fiber; stretched or compressed along
    /// the fiber, so I₄ lies on both sides of 1.
    #[test]
    fn hgo_matches_its_formula_on_both_sides_of_the_switch(
        f in deformation3(), a in direction3(), b in direction3(),
        stretch in 0.7..1.4f64, kappa in prop::sample::select(vec![0.0, 0.1, 1.0 / 3.0]),
        two in any::<bool>(),
    ) {
        // Scale F along a by `stretch` (after a deformation that keeps
        // I₄ near stretch²).
        let f = f * (Matrix3::identity() + a * a.transpose() * (stretch - 1.0));
        let b = two.then_some(b);
        let (m, r) = hgo_pair(kappa, a, b);
        agree::<_, 3, 9>(&m, &f, ad::psi_stress_tangent(&r, &f))?;
        let lame = Lame::from_young_poisson(30.0, 0.3).unwrap();
        let a2 = Vector3::new(a.x, a.y, 0.0).normalize();
        let m2 = HolzapfelGasserOgden::new(lame, 8.0, 1.5, kappa, a2).unwrap();
        let r2 = HgoInF { a: a2, b: None, ..r };
        let g = Matrix2::new(f[(0, 0)], f[(0, 1)], f[(1, 0)], f[(1, 1)]);
        if g.determinant() > 0.1 {
            agree::<_, 2, 4>(&m2, &g, ad::psi_stress_tangent(&r2, &g))?;
        }
    }

    /// The numeric projection is PSD and leaves definite tangents alone.
    #[test]
    fn projected_tangent_is_psd(f in deformation3(), a in direction3(), squash in 0.3..1.0f64) {
        let f = f * Matrix3::from_diagonal(&Vector3::new(squash, 1.0, 1.0));
        let (m, _) = hgo_pair(0.0, a, None);
        let t = m.tangent::<3, 9>(&f);
        let p = m.projected_tangent::<3, 9>(&f, Projection::Abs);
        let scale = t.norm().max(1.0);
        prop_assert!(p.symmetric_eigenvalues().min() >= -1e-12 * scale);
        if t.symmetric_eigenvalues().min() > 1e-9 * scale {
            close(p.as_slice(), t.as_slice(), 1e-12, scale)?;
        }
        prop_assert_eq!(m.projected_tangent::<3, 9>(&f, Projection::None), t);
    }
}

#[test]
fn the_fiber_switch_is_c1_with_a_tangent_jump() {
    let (m, _) = hgo_pair(0.0, Vector3::x(), None);
    let f = |t: f64| Matrix3::from_diagonal(&Vector3::new(1.0 + t, 1.0, 1.0));
    let (h, k1) = (1e-7, 8.0);
    // P continuous across I₄ = 1 …
    let (p_minus, p_plus) = (m.first_piola(&f(-h)), m.first_piola(&f(h)));
    assert!((p_plus - p_minus).norm() < 1e-4);
    // … the tangent jumps by k₁ vec(2Fa aᵀ) vec(2Fa aᵀ)ᵀ: 4 k₁ at (0, 0).
    let (a_minus, a_plus) = (m.tangent::<3, 9>(&f(-h)), m.tangent::<3, 9>(&f(h)));
    assert!((a_plus[(0, 0)] - a_minus[(0, 0)] - 4.0 * k1).abs() < 1e-4);
    // Compressed fibers carry nothing: the model is the matrix alone.
    let matrix_only = HgoInF {
        k1: 1e-300,
        ..hgo_pair(0.0, Vector3::x(), None).1
    };
    let (_, p_m, _) = ad::psi_stress_tangent::<_, 3, 9>(&matrix_only, &f(-0.2));
    assert!((m.first_piola(&f(-0.2)) - p_m).norm() < 1e-12);
}

#[test]
fn bad_parameters_are_rejected() {
    let lame = Lame::from_young_poisson(30.0, 0.3).unwrap();
    let a = Vector3::x();
    assert!(HolzapfelGasserOgden::new(lame, 0.0, 1.0, 0.0, a).is_err());
    assert!(HolzapfelGasserOgden::new(lame, 1.0, f64::NAN, 0.0, a).is_err());
    assert!(HolzapfelGasserOgden::new(lame, 1.0, 1.0, 0.5, a).is_err());
    assert!(HolzapfelGasserOgden::new(lame, 1.0, 1.0, 0.0, Vector3::zeros()).is_err());
    let m = HolzapfelGasserOgden::new(lame, 1.0, 1.0, 0.0, Vector3::new(2.0, 0.0, 0.0)).unwrap();
    assert_eq!(m.fibers().a, Vector3::x()); // normalized
    assert!(m.with_fiber(Vector3::new(f64::INFINITY, 0.0, 0.0)).is_err());
    assert!(m.with_second_fiber(Vector3::zeros()).is_err());
    assert_eq!(
        m.psi(&Matrix3::from_diagonal(&Vector3::new(1.0, 1.0, -1.0))),
        f64::INFINITY
    );
}

/// A clamped beam with fibers along its axis sags under gravity: the top
/// stretches the fibers (I₄ > 1), the bottom compresses them (fibers off),
/// and Newton converges across the switch.
#[test]
fn newton_converges_across_the_fiber_switch() {
    let mesh = tet_box([6, 2, 2], Vector3::new(3.0, 1.0, 1.0));
    let lame = Lame::from_young_poisson(2e5, 0.3).unwrap();
    let m = HolzapfelGasserOgden::new(lame, 5e4, 2.0, 0.05, Vector3::x()).unwrap();
    let mut sys = System::new();
    sys.add_tet_mesh("beam", &mesh, m, 1000.0).unwrap();
    sys.set_gravity(Vector3::new(0.0, 0.0, -20.0)).unwrap();
    for (v, p) in mesh.vertices.iter().enumerate() {
        if p.x == 0.0 {
            sys.fix_vertex(v).unwrap();
        }
    }
    let mut solver = QuasiStatic::with_settings(NewtonSettings {
        tolerance: 1e-9,
        ..Default::default()
    });
    solver.load_steps = 2;
    let report = solver.solve(&mut sys).unwrap();
    assert!(report.converged, "{report}");
    // Both sides of the switch are present at the solution.
    let (mut stretched, mut compressed) = (0, 0);
    for t in &mesh.tets {
        let rest = t.map(|v| mesh.vertices[v]);
        let x = t.map(|v| sys.position(v));
        let tet = Tet4::new(&rest, m).unwrap();
        let fa = tet.deformation_gradient(&x) * Vector3::x();
        let e = 0.05 * (tet.deformation_gradient(&x).norm_squared() - 3.0)
            + 0.85 * (fa.norm_squared() - 1.0);
        if e > 0.0 {
            stretched += 1;
        } else {
            compressed += 1;
        }
    }
    assert!(stretched > 0 && compressed > 0, "{stretched} {compressed}");
}

/// The helix field: fibers wound around the x axis at 45°, turning with the
/// angle around the axis.
fn helix(c: Vector3<f64>) -> Vector3<f64> {
    let (y, z) = (c.y - 0.5, c.z - 0.5);
    let r = (y * y + z * z).sqrt().max(1e-9);
    Vector3::new(1.0, -z / r, y / r)
}

/// A per-tet fiber field through implicit Euler, built with
/// `add_tet_mesh_per_element` and by hand (Tet4s, `add_elements`,
/// `add_mass`): identical masses, per-element gradients equal to
/// independently built tets (so each element carries its own fiber), and
/// identical trajectories; a uniform fiber gives a different one.
#[test]
fn a_helical_fiber_field_runs_through_implicit_euler() {
    let mesh = tet_box([6, 2, 2], Vector3::new(3.0, 1.0, 1.0));
    let lame = Lame::from_young_poisson(1e5, 0.35).unwrap();
    let base = HolzapfelGasserOgden::new(lame, 2e5, 3.0, 0.0, Vector3::x()).unwrap();
    let rho = 1100.0;
    let centroid = |t: &[usize; 4]| t.iter().map(|&v| mesh.vertices[v]).sum::<Vector3<f64>>() / 4.0;

    let mut built = System::new();
    built
        .add_tet_mesh_per_element("muscle", &mesh, rho, |tet| {
            base.with_fiber(helix(tet.centroid()))
        })
        .unwrap();

    let mut by_hand = System::new();
    by_hand.add_vertices(&mesh.vertices).unwrap();
    let tets: Vec<Tet4<HolzapfelGasserOgden>> = mesh
        .tets
        .iter()
        .map(|t| {
            let rest = t.map(|v| mesh.vertices[v]);
            Tet4::new(&rest, base.with_fiber(helix(centroid(t))).unwrap()).unwrap()
        })
        .collect();
    let volumes: Vec<f64> = tets.iter().map(|t| t.rest_volume()).collect();
    by_hand
        .add_elements("muscle", mesh.tets.clone(), tets.clone())
        .unwrap();
    for (t, v) in mesh.tets.iter().zip(&volumes) {
        for &i in t {
            by_hand.add_mass(i, rho * v / 4.0).unwrap();
        }
    }
    assert_eq!(built.masses(), by_hand.masses());

    let mut uniform = System::new();
    uniform.add_tet_mesh("muscle", &mesh, base, rho).unwrap();

    for sys in [&mut built, &mut by_hand, &mut uniform] {
        sys.set_gravity(Vector3::new(0.0, 0.0, -9.81)).unwrap();
        for (v, p) in mesh.vertices.iter().enumerate() {
            if p.x == 0.0 {
                sys.fix_vertex(v).unwrap();
            }
        }
        // Twist the free end: the helix fibers resist twist one way.
        for (v, p) in mesh.vertices.iter().enumerate() {
            if p.x == 3.0 {
                sys.set_velocity(v, Vector3::new(0.0, -(p.z - 0.5), p.y - 0.5) * 2.0)
                    .unwrap();
            }
        }
    }
    for sys in [&mut built, &mut by_hand, &mut uniform] {
        let mut euler = ImplicitEuler::with_settings(NewtonSettings {
            tolerance: 1e-9,
            ..Default::default()
        });
        for _ in 0..4 {
            let r = euler.step(sys, 0.01).unwrap();
            assert!(r.converged, "{r}");
        }
    }
    assert_eq!(built.positions(), by_hand.positions());

    // Per element: the built term's gradients equal independently built
    // tets with the expected fiber, at the current (twisted) state.
    let x = built.positions().to_vec();
    let term = &built.terms()[0];
    let mut g = vec![0.0; term.len() * 12];
    term.gradients(&x, &mut g);
    for (e, t) in mesh.tets.iter().enumerate() {
        let xe = t.map(|v| built.position(v));
        let expected = tets[e].gradient(&xe);
        assert_eq!(&g[12 * e..12 * e + 12], expected.as_slice(), "tet {e}");
        assert!((tets[e].material().fibers().a - helix(centroid(t)).normalize()).norm() < 1e-15);
    }
    let gap: f64 = built
        .positions()
        .iter()
        .zip(uniform.positions())
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    assert!(gap > 1e-6, "the fiber field changes the motion ({gap:e})");
}

#[test]
fn per_element_builders_report_errors_and_add_nothing() {
    let mesh = tet_box([2, 1, 1], Vector3::new(2.0, 1.0, 1.0));
    let lame = Lame::from_young_poisson(1e5, 0.35).unwrap();
    let base = HolzapfelGasserOgden::new(lame, 2e5, 3.0, 0.0, Vector3::x()).unwrap();
    let mut sys = System::new();
    let err = sys.add_tet_mesh_per_element("m", &mesh, 1000.0, |t| {
        if t.index == 3 {
            base.with_fiber(Vector3::zeros())
        } else {
            Ok(base)
        }
    });
    assert!(matches!(
        err,
        Err(Error::InvalidParameter { name: "fiber", .. })
    ));
    assert_eq!(sys.num_vertices(), 0);
    assert!(sys.terms().is_empty());
    assert!(
        sys.add_tet_mesh_per_element("m", &mesh, -1.0, |_| Ok(base))
            .is_err()
    );
    let range = sys.add_vertices(&mesh.vertices).unwrap();
    let few = vec![base; 2];
    assert!(
        sys.add_tets_with_materials("m", &mesh.tets, 1000.0, &few)
            .is_err()
    );
    let bad = vec![[0, 1, 2, 999]];
    assert!(matches!(
        sys.add_tets_with_materials("m", &bad, 1000.0, &[base]),
        Err(Error::IndexOutOfRange { index: 999, .. })
    ));
    let all = vec![base; mesh.tets.len()];
    let tets: Vec<[usize; 4]> = mesh
        .tets
        .iter()
        .map(|t| t.map(|v| v + range.start))
        .collect();
    sys.add_tets_with_materials("m", &tets, 1000.0, &all)
        .unwrap();
    let total: f64 = sys.masses().iter().sum();
    assert!((total - 2000.0).abs() < 1e-9);
}
