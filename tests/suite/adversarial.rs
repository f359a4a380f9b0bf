//! Adversarial inputs (issue 12): every bad input a clear typed error or a
//! documented outcome, never a panic, never a NaN.
//!
//! - Energies at extreme but finite inputs: a proptest over entries of
//!   magnitude 10⁻¹⁵⁰ … 10¹⁵⁰ for every built-in density and stencil (ψ/E
//!   finite or +∞, never NaN; derivatives finite, zero where ψ = +∞;
//!   `psi` and `psi_stress_tangent` agree), and a table of the issue's cases
//!   with their exact values.
//! - Parameters that overflow or underflow in `Lame::from_young_poisson`.

use ergon::energies::{
    Anchor, Arap, Area, Corotated, DihedralBending, Distance, HalfSpaceBarrier,
    HolzapfelGasserOgden, LinearElastic, MooneyRivlin, NeoHookean, Ogden, Spring, StVK,
    StableNeoHookean, SymmetricDirichlet, VolumePreservation,
};
use ergon::prelude::*;
use proptest::prelude::*;

// ---------------------------------------------------------------------------
// Energies: the rule for finite input
// ---------------------------------------------------------------------------

fn lame() -> Lame {
    Lame::from_young_poisson(1e5, 0.3).unwrap()
}

fn all_finite(v: &[f64]) -> bool {
    v.iter().all(|x| x.is_finite())
}

fn all_zero(v: &[f64]) -> bool {
    v.iter().all(|&x| x == 0.0)
}

/// Checks the NaN rule for one density at one F; returns a description of
/// the first violation.
fn density_rule<M: EnergyDensity, const D: usize, const DD: usize>(
    name: &str,
    m: &M,
    f: &SMatrix<f64, D, D>,
) -> Result<(), String> {
    let at = || format!("{name} at F = {f:?}");
    let psi = m.psi(f);
    if psi.is_nan() || psi == f64::NEG_INFINITY {
        return Err(format!("psi = {psi} {}", at()));
    }
    let (psi_c, p, a) = m.psi_stress_tangent::<D, DD>(f);
    if psi_c.is_nan() || psi_c == f64::NEG_INFINITY {
        return Err(format!("psi_stress_tangent psi = {psi_c} {}", at()));
    }
    if !all_finite(p.as_slice()) || !all_finite(a.as_slice()) {
        return Err(format!("non-finite P or tangent {}", at()));
    }
    if psi_c.is_finite() {
        // psi_stress_tangent is finite only where psi is, with the same value.
        let scale = psi.abs().max(1e-300);
        if (psi - psi_c).abs() > 1e-12 * scale {
            return Err(format!(
                "psi = {psi} but psi_stress_tangent = {psi_c} {}",
                at()
            ));
        }
    } else if !all_zero(p.as_slice()) || !all_zero(a.as_slice()) {
        return Err(format!("psi = +inf with nonzero derivatives {}", at()));
    }
    if psi == f64::INFINITY && psi_c.is_finite() {
        return Err(format!(
            "psi = +inf but psi_stress_tangent = {psi_c} {}",
            at()
        ));
    }
    let p1 = m.first_piola(f);
    let a1: SMatrix<f64, DD, DD> = m.tangent(f);
    if !all_finite(p1.as_slice()) || !all_finite(a1.as_slice()) {
        return Err(format!("non-finite first_piola or tangent {}", at()));
    }
    if psi == f64::INFINITY && (!all_zero(p1.as_slice()) || !all_zero(a1.as_slice())) {
        return Err(format!(
            "first_piola/tangent nonzero where psi = +inf {}",
            at()
        ));
    }
    for projection in [Projection::Abs, Projection::Clamp(0.0)] {
        let h: SMatrix<f64, DD, DD> = m.projected_tangent(f, projection);
        if !all_finite(h.as_slice()) {
            return Err(format!(
                "non-finite projected tangent ({projection:?}) {}",
                at()
            ));
        }
    }
    Ok(())
}

fn every_density<const D: usize, const DD: usize>(f: &SMatrix<f64, D, D>) -> Result<(), String> {
    let l = lame();
    density_rule::<_, D, DD>("NeoHookean", &NeoHookean::new(l), f)?;
    density_rule::<_, D, DD>("StableNeoHookean", &StableNeoHookean::new(l).unwrap(), f)?;
    density_rule::<_, D, DD>("StVK", &StVK::new(l), f)?;
    density_rule::<_, D, DD>("Corotated", &Corotated::new(l), f)?;
    density_rule::<_, D, DD>("Arap", &Arap::new(l), f)?;
    density_rule::<_, D, DD>("LinearElastic", &LinearElastic::new(l), f)?;
    density_rule::<_, D, DD>("MooneyRivlin", &MooneyRivlin::from_lame(l, 0.3).unwrap(), f)?;
    density_rule::<_, D, DD>("Ogden(α = 2.5)", &Ogden::from_lame(l, 2.5).unwrap(), f)?;
    density_rule::<_, D, DD>(
        "SymmetricDirichlet",
        &SymmetricDirichlet::new(l.mu).unwrap(),
        f,
    )?;
    let fiber = Vector3::new(0.6, 0.8, 0.0);
    let hgo = HolzapfelGasserOgden::new(l, l.mu, 5.0, 0.1, fiber).unwrap();
    density_rule::<_, D, DD>("HolzapfelGasserOgden", &hgo, f)?;
    Ok(())
}

/// Checks the NaN rule for one stencil at one configuration.
fn stencil_rule<S: Stencil<N, K>, const N: usize, const K: usize>(
    name: &str,
    s: &S,
    x: &[Vector3<f64>; N],
) -> Result<(), String> {
    let at = || format!("{name} at x = {x:?}");
    let e = s.energy(x);
    if e.is_nan() || e == f64::NEG_INFINITY {
        return Err(format!("E = {e} {}", at()));
    }
    let (e_c, g, h) = s.energy_gradient_hessian(x);
    if e_c.is_nan() || !all_finite(g.as_slice()) || !all_finite(h.as_slice()) {
        return Err(format!(
            "energy_gradient_hessian: E = {e_c}, non-finite derivatives {}",
            at()
        ));
    }
    if e_c.is_finite() {
        if (e - e_c).abs() > 1e-12 * e.abs().max(1e-300) {
            return Err(format!(
                "E = {e} but energy_gradient_hessian = {e_c} {}",
                at()
            ));
        }
    } else if !all_zero(g.as_slice()) || !all_zero(h.as_slice()) {
        return Err(format!("E = +inf with nonzero derivatives {}", at()));
    }
    if e == f64::INFINITY && e_c.is_finite() {
        return Err(format!(
            "E = +inf but energy_gradient_hessian = {e_c} {}",
            at()
        ));
    }
    let g1 = s.gradient(x);
    if !all_finite(g1.as_slice()) || (e == f64::INFINITY && !all_zero(g1.as_slice())) {
        return Err(format!("gradient {g1:?} {}", at()));
    }
    let hp = s.projected_hessian(x, Projection::Abs);
    if !all_finite(hp.as_slice()) {
        return Err(format!("non-finite projected Hessian {}", at()));
    }
    Ok(())
}

fn every_stencil(x: &[Vector3<f64>; 4]) -> Result<(), String> {
    let rest = [
        Vector3::new(0.0, 0.0, 0.0),
        Vector3::new(1.0, 0.0, 0.0),
        Vector3::new(0.0, 1.0, 0.0),
        Vector3::new(0.2, -0.8, 0.3),
    ];
    let two = [x[0], x[1]];
    let three = [x[0], x[1], x[2]];
    stencil_rule(
        "Distance",
        &Distance::new(&[rest[0], rest[1]]).unwrap(),
        &two,
    )?;
    stencil_rule("Spring", &Spring::new(&[rest[0], rest[1]]).unwrap(), &two)?;
    stencil_rule("Spring(L = 0)", &Spring::default(), &two)?;
    stencil_rule(
        "Area",
        &Area::new(&[rest[0], rest[1], rest[2]]).unwrap(),
        &three,
    )?;
    stencil_rule("DihedralBending", &DihedralBending::new(&rest).unwrap(), x)?;
    stencil_rule(
        "VolumePreservation",
        &VolumePreservation::new(&rest).unwrap(),
        x,
    )?;
    stencil_rule(
        "Anchor",
        &Anchor::new(Vector3::new(0.5, 0.5, 0.5)).unwrap(),
        &[x[0]],
    )?;
    stencil_rule(
        "HalfSpaceBarrier",
        &HalfSpaceBarrier::new(Vector3::z(), -1.0, 0.5).unwrap(),
        &[x[0]],
    )?;
    Ok(())
}

/// ±10^e with e uniform in [−150, 150] (and some exact zeros and ones).
fn extreme() -> impl Strategy<Value = f64> {
    prop_oneof![
        8 => (-150.0..150.0f64, any::<bool>()).prop_map(|(e, neg)| {
            let v = 10f64.powf(e);
            if neg { -v } else { v }
        }),
        1 => Just(0.0),
        1 => Just(1.0),
    ]
}

/// Beyond `extreme()`'s 10^±150: a generic, a graded and an inverted F
/// times 10⁻³⁰⁰ … 10³⁰⁰, where FᵀF under- or overflows (the stretch
/// family's SVD gave ψ = NaN at 10⁻²⁰⁰ and 10¹⁶⁰ before it rescaled).
#[test]
fn densities_never_nan_far_from_unit_size() {
    let generic = Matrix3::new(1.2, 0.1, -0.05, 0.02, 0.9, 0.1, 0.03, -0.1, 1.05);
    let graded = Matrix3::new(1e-3, 0.2, 0.0, 0.0, 1.0, 0.0, 0.0, 0.1, 3e2);
    for base in [generic, graded, -generic] {
        for k in (-300..=300).step_by(20) {
            let f = base * 10f64.powi(k);
            if let Err(e) = every_density::<3, 9>(&f) {
                panic!("{e}");
            }
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(400))]

    #[test]
    fn densities_never_nan_3d(v in proptest::collection::vec(extreme(), 9)) {
        let f = Matrix3::from_column_slice(&v);
        prop_assert!(every_density::<3, 9>(&f).is_ok(), "{}", every_density::<3, 9>(&f).unwrap_err());
    }

    #[test]
    fn densities_never_nan_2d(v in proptest::collection::vec(extreme(), 4)) {
        let f = Matrix2::from_column_slice(&v);
        prop_assert!(every_density::<2, 4>(&f).is_ok(), "{}", every_density::<2, 4>(&f).unwrap_err());
    }

    /// A scaled, rotated identity plus noise: F near c·Q for c over the
    /// whole range, where the true ψ is finite far more often.
    #[test]
    fn densities_never_nan_scaled_rotations(
        scale in extreme(),
        angle in -3.0..3.0f64,
        noise in proptest::collection::vec(-0.3..0.3f64, 9),
    ) {
        let q = *nalgebra::Rotation3::from_euler_angles(angle, 0.5 * angle, -angle).matrix();
        let f = (q + Matrix3::from_column_slice(&noise)) * scale.abs();
        prop_assert!(every_density::<3, 9>(&f).is_ok(), "{}", every_density::<3, 9>(&f).unwrap_err());
    }

    #[test]
    fn stencils_never_nan(v in proptest::collection::vec(extreme(), 12)) {
        let x: [Vector3<f64>; 4] = std::array::from_fn(|a| Vector3::new(v[3 * a], v[3 * a + 1], v[3 * a + 2]));
        prop_assert!(every_stencil(&x).is_ok(), "{}", every_stencil(&x).unwrap_err());
    }

    /// A unit-scale configuration scaled by 10^e: scale-invariant parts
    /// (the hinge angle) stay exact.
    #[test]
    fn stencils_never_nan_scaled(
        scale in extreme(),
        v in proptest::collection::vec(-1.0..1.0f64, 12),
    ) {
        let x: [Vector3<f64>; 4] = std::array::from_fn(|a| Vector3::new(v[3 * a], v[3 * a + 1], v[3 * a + 2]) * scale);
        prop_assert!(every_stencil(&x).is_ok(), "{}", every_stencil(&x).unwrap_err());
    }
}

// ---------------------------------------------------------------------------
// Energies: the issue's cases, with their values
// ---------------------------------------------------------------------------

fn diag(a: f64, b: f64, c: f64) -> Matrix3<f64> {
    Matrix3::from_diagonal(&Vector3::new(a, b, c))
}

/// ψ, P and the tangent of psi_stress_tangent are (+∞, 0, 0) and psi agrees.
fn assert_inadmissible<M: EnergyDensity>(name: &str, m: &M, f: &Matrix3<f64>) {
    assert_eq!(m.psi(f), f64::INFINITY, "{name}: psi at {f:?}");
    let (psi, p, a) = m.psi_stress_tangent::<3, 9>(f);
    assert_eq!(psi, f64::INFINITY, "{name}: psi_stress_tangent at {f:?}");
    assert!(
        all_zero(p.as_slice()) && all_zero(a.as_slice()),
        "{name}: derivatives at {f:?}"
    );
    assert!(
        all_zero(m.first_piola(f).as_slice()),
        "{name}: first_piola at {f:?}"
    );
}

/// ψ is finite and equals `expected` to 1e-12 (relative), in both paths.
fn assert_value<M: EnergyDensity>(name: &str, m: &M, f: &Matrix3<f64>, expected: f64) {
    let psi = m.psi(f);
    let (psi_c, p, a) = m.psi_stress_tangent::<3, 9>(f);
    for (what, v) in [("psi", psi), ("psi_stress_tangent", psi_c)] {
        assert!(
            (v - expected).abs() <= 1e-12 * expected.abs(),
            "{name}: {what} = {v}, expected {expected} at {f:?}"
        );
    }
    assert!(
        all_finite(p.as_slice()) && all_finite(a.as_slice()),
        "{name}: derivatives"
    );
}

#[test]
fn issue_cases_for_densities() {
    let l = lame();
    let (mu, lambda) = (l.mu, l.lambda);
    // Beyond f64: +∞ with zero derivatives in both paths (was NaN, or NaN vs ∞).
    assert_inadmissible(
        "NeoHookean",
        &NeoHookean::new(l),
        &(Matrix3::identity() * 1e200),
    );
    assert_inadmissible(
        "MooneyRivlin",
        &MooneyRivlin::from_lame(l, 0.3).unwrap(),
        &(Matrix3::identity() * 1e100),
    );
    assert_inadmissible(
        "StableNeoHookean",
        &StableNeoHookean::new(l).unwrap(),
        &diag(1e200, 1e-200, 1.0),
    );
    assert_inadmissible("StVK", &StVK::new(l), &(Matrix3::identity() * 1e200));
    // Finite true values, now computed (were +∞).
    let s = 1e100;
    assert_value(
        "Corotated",
        &Corotated::new(l),
        &(Matrix3::identity() * s),
        3.0 * mu * (s - 1.0) * (s - 1.0) + 0.5 * lambda * 9.0 * (s - 1.0) * (s - 1.0),
    );
    assert_value(
        "Arap",
        &Arap::new(l),
        &(Matrix3::identity() * s),
        3.0 * mu * (s - 1.0) * (s - 1.0),
    );
    assert_value(
        "Corotated",
        &Corotated::new(l),
        &(Matrix3::identity() * 1e-200),
        3.0 * mu + 4.5 * lambda,
    );
    // ln J as a log of products: J = 10⁻⁴⁵⁰ underflows, yet ψ is finite.
    let ln_j = 3.0 * 1e-150f64.ln();
    assert_value(
        "NeoHookean",
        &NeoHookean::new(l),
        &(Matrix3::identity() * 1e-150),
        0.5 * mu * (3e-300 - 3.0) - mu * ln_j + 0.5 * lambda * ln_j * ln_j,
    );
}

/// Cases the random searches above have found, kept so that they run on
/// every build. First, F with entries near 10⁷³ (J ≈ 10⁸⁸), where a power
/// built as J^{n−3}·J³ (num-dual's `powf`) underflowed and MooneyRivlin's ψ
/// and the ψ of its Hessian request disagreed by 1.6·10⁻¹⁰.
#[test]
fn found_cases_for_densities() {
    let f = Matrix3::from_column_slice(&[
        1.0,
        -1.0258252895926893e73,
        1.0,
        0.0,
        1.0,
        -0.0027833960161795755,
        1.5501371523436782e16,
        1.0,
        8.263189255317463e69,
    ]);
    every_density::<3, 9>(&f).unwrap();
    // Found once the stretch and fiber built-ins joined the search:
    // - a graded F, J = 1: the SVD called σ₂ = 1 rank deficiency
    //   (σ₂ ≤ 10⁻¹⁵ σ₁) and Ogden's ψ̂ went through 0^(n−3) to NaN;
    // - F of all ones (rank 1): Ogden's (σ²)^(α/2) at σ = 0, ∞ · 0 again;
    // - 10⁻¹⁰² I: symmetric Dirichlet's σ⁻⁴ overflowed with ψ finite;
    // - 10¹⁰⁴ I: −μ ln J + λ/2 ln² J at J = ∞ (HGO, Ogden's polynomial in J).
    let graded = Matrix3::from_diagonal(&Vector3::new(1e15, 1.0, 1e-15));
    let svd = ergon::stretch::signed_svd(&graded).unwrap();
    assert_eq!(svd.sigma, Vector3::new(1e15, 1.0, 1e-15));
    for f in [
        graded,
        Matrix3::repeat(1.0),
        Matrix3::identity() * 1.8680333209426525e-102,
        Matrix3::identity() * 1.0160353941568772e104,
    ] {
        every_density::<3, 9>(&f).unwrap();
    }
    let ogden = Ogden::from_lame(lame(), 2.5).unwrap();
    let ones = Matrix3::<f64>::repeat(1.0);
    assert!(ogden.psi(&graded).is_finite() && ogden.psi(&ones).is_finite());
}

/// ψ(F)-only materials differentiate `powf` and `powi` through ergon's own
/// AD: value, P and tangent stay accurate where x^{n−3} leaves f64's range.
#[test]
fn powers_keep_their_digits_at_the_ends_of_the_range() {
    struct Power(f64);
    impl EnergyDensity for Power {
        fn psi<T: Real, const D: usize>(&self, f: &SMatrix<T, D, D>) -> T {
            f[(0, 0)].powf(self.0) + f[(1, 1)].powi(-2)
        }
    }
    for (x, n) in [
        (1e100, -2.0 / 3.0),
        (1e-100, 2.5),
        (1e150, 1.5),
        (3.0, -0.5),
    ] {
        // y⁻² at y = 10⁷⁰: y⁻⁵ (the textbook form's) underflows to 0.
        let y = 1e70;
        let f = Matrix3::from_diagonal(&Vector3::new(x, y, 1.0));
        let m = Power(n);
        let (psi, p, a) = m.psi_stress_tangent::<3, 9>(&f);
        // The references' exponents n − 1 and n − 2 are rounded themselves,
        // which moves x^(n−1) by up to |ln x| ε ≈ 4·10⁻¹⁴ relative at 10¹⁵⁰:
        // 10⁻¹² still tells a kept digit from the lost ones (an error of 1).
        let close = |got: f64, want: f64| (got - want).abs() <= 1e-12 * want.abs();
        let (want, dp, ddp) = (
            x.powf(n),
            n * x.powf(n - 1.0),
            n * (n - 1.0) * x.powf(n - 2.0),
        );
        let (want2, dq, ddq) = (y.powi(-2), -2.0 * y.powi(-3), 6.0 * y.powi(-4));
        assert!(close(psi, want + want2), "psi {psi} at x = {x}, n = {n}");
        assert!(
            close(p[(0, 0)], dp) && close(p[(1, 1)], dq),
            "P {p} at x = {x}"
        );
        assert!(
            close(a[(0, 0)], ddp) && close(a[(4, 4)], ddq),
            "A {a} at x = {x}"
        );
        let g = m.first_piola::<3>(&f);
        assert!(
            close(g[(0, 0)], dp) && close(g[(1, 1)], dq),
            "forward P {g} at x = {x}"
        );
    }
}

#[test]
fn issue_cases_for_stencils() {
    let rest = [Vector3::zeros(), Vector3::x()];
    let far = [Vector3::zeros(), Vector3::new(1e200, 0.0, 0.0)];
    for (name, e, g) in [
        (
            "Spring",
            Spring::new(&rest).unwrap().energy(&far),
            Spring::new(&rest).unwrap().gradient(&far),
        ),
        (
            "Distance",
            Distance::new(&rest).unwrap().energy(&far),
            Distance::new(&rest).unwrap().gradient(&far),
        ),
    ] {
        assert_eq!(e, f64::INFINITY, "{name}");
        assert!(all_zero(g.as_slice()), "{name}: gradient {g:?}");
    }
    // The hinge angle is scale invariant: at 10²⁰⁰ E equals E at unit scale.
    let hinge = [
        Vector3::new(0.0, 0.0, 0.0),
        Vector3::new(1.0, 0.0, 0.0),
        Vector3::new(0.3, 1.0, 0.0),
        Vector3::new(0.6, -0.9, 0.4),
    ];
    let rest = [hinge[0], hinge[1], hinge[2], Vector3::new(0.6, -1.0, 0.0)];
    let bending = DihedralBending::new(&rest).unwrap();
    let e1 = bending.energy(&hinge);
    let e_big = bending.energy(&hinge.map(|p| p * 1e200));
    assert!(
        e1 > 0.0 && (e_big - e1).abs() <= 1e-12 * e1,
        "{e_big} vs {e1}"
    );
    let (e_c, g, h) = bending.energy_gradient_hessian(&hinge.map(|p| p * 1e200));
    assert!((e_c - e1).abs() <= 1e-12 * e1);
    assert!(all_finite(g.as_slice()) && all_finite(h.as_slice()));
}

// ---------------------------------------------------------------------------
// Parameters
// ---------------------------------------------------------------------------

#[test]
fn lame_rejects_overflow_and_underflow() {
    for (young, poisson) in [(1e308, 0.49), (5e-324, 0.3)] {
        match Lame::from_young_poisson(young, poisson) {
            Err(Error::InvalidParameter {
                name: "young",
                value,
                ..
            }) => assert_eq!(value, young),
            other => panic!("({young}, {poisson}): {other:?}"),
        }
    }
    // Valid extremes still pass.
    assert!(Lame::from_young_poisson(1e300, 0.3).is_ok());
    assert!(Lame::from_young_poisson(1e-300, 0.3).is_ok());
}

#[test]
fn solver_settings_are_validated_where_they_enter() {
    use ergon::line_search::LineSearch;
    use ergon::linear_solver::Pcg;
    let bad_line_searches: [(&str, LineSearch); 7] = [
        (
            "line_search.shrink",
            LineSearch {
                shrink: 1.5,
                ..Default::default()
            },
        ),
        (
            "line_search.shrink",
            LineSearch {
                shrink: 0.0,
                ..Default::default()
            },
        ),
        (
            "line_search.shrink",
            LineSearch {
                shrink: f64::NAN,
                ..Default::default()
            },
        ),
        (
            "line_search.armijo",
            LineSearch {
                armijo: 1.0,
                ..Default::default()
            },
        ),
        (
            "line_search.max_step",
            LineSearch {
                max_step: 0.0,
                ..Default::default()
            },
        ),
        (
            "line_search.max_step",
            LineSearch {
                max_step: -1.0,
                ..Default::default()
            },
        ),
        (
            "line_search.max_step",
            LineSearch {
                max_step: f64::NAN,
                ..Default::default()
            },
        ),
    ];
    for (field, ls) in bad_line_searches {
        match ls.validate() {
            Err(Error::InvalidParameter { name, .. }) => assert_eq!(name, field, "{ls:?}"),
            other => panic!("{ls:?}: {other:?}"),
        }
    }
    assert!(LineSearch::default().validate().is_ok());
    assert!(
        LineSearch {
            max_step: 0.1,
            ..Default::default()
        }
        .validate()
        .is_ok()
    );

    for eps in [f64::NAN, -1.0, f64::INFINITY] {
        match Projection::Clamp(eps).validate() {
            Err(Error::InvalidParameter {
                name: "projection.clamp",
                ..
            }) => {}
            other => panic!("Clamp({eps}): {other:?}"),
        }
    }
    for ok in [
        Projection::Clamp(0.0),
        Projection::Clamp(1e-8),
        Projection::Abs,
        Projection::None,
    ] {
        assert_eq!(ok.validate(), Ok(ok));
    }

    for (tol, iters, field) in [
        (f64::NAN, 0, "tolerance"),
        (f64::NAN, 10, "tolerance"),
        (-1.0, 10, "tolerance"),
        (1e-8, 0, "max_iterations"),
    ] {
        match Pcg::try_new(tol, iters) {
            Err(Error::InvalidParameter { name, .. }) => assert_eq!(name, field),
            other => panic!("Pcg({tol}, {iters}): {other:?}"),
        }
    }
    assert!(Pcg::try_new(1e-8, 100).is_ok());
}

#[test]
fn xpbd_reports_its_residual_honestly() {
    use ergon::System;
    use ergon::integrator::Integrator;
    use ergon::xpbd::Xpbd;
    match Xpbd::new(1, 1).with_tolerance(f64::NAN) {
        Err(Error::InvalidParameter {
            name: "tolerance", ..
        }) => {}
        other => panic!("{other:?}"),
    }
    // A hanging chain of 20 stiff links, one substep and one sweep per
    // step of 0.1 s: Gauss–Seidel cannot converge.
    let chain = |sys: &mut System| -> Vec<Distance> {
        let p: Vec<Vector3<f64>> = (0..21)
            .map(|i| Vector3::new(0.1 * i as f64, 0.0, 0.0))
            .collect();
        sys.add_particles(&p, 0.01).unwrap();
        sys.fix_vertex(0).unwrap();
        sys.set_gravity(Vector3::new(0.0, 0.0, -9.81)).unwrap();
        (0..20)
            .map(|i| {
                Distance::new(&[p[i], p[i + 1]])
                    .unwrap()
                    .with_stiffness(1e9)
                    .unwrap()
            })
            .collect()
    };
    let mut sys = System::new();
    let links = chain(&mut sys);
    let mut xpbd = Xpbd::new(1, 1);
    xpbd.add_constraints(
        "links",
        (0..20).map(|i| [i, i + 1]).collect(),
        links.clone(),
    )
    .unwrap();
    let report = xpbd.step(&mut sys, 0.1).unwrap();
    let residual = xpbd.last_residual();
    assert!(!report.converged && residual > 1e-3, "residual {residual}");
    // The residual is the constraint violation at the returned state (the
    // compliance term is ~1e-9 of it here).
    let worst = links
        .iter()
        .enumerate()
        .map(|(i, l)| l.constraint(&[sys.position(i), sys.position(i + 1)]).abs())
        .fold(0.0, f64::max);
    assert!(
        (worst - residual).abs() <= 1e-6 * worst,
        "{worst} vs {residual}"
    );

    // The same chain, substepped finely with a loose tolerance: converged.
    let mut sys = System::new();
    let links = chain(&mut sys);
    let mut xpbd = Xpbd::new(50, 20).with_tolerance(1e-4).unwrap();
    xpbd.add_constraints("links", (0..20).map(|i| [i, i + 1]).collect(), links)
        .unwrap();
    let report = xpbd.step(&mut sys, 0.01).unwrap();
    assert!(report.converged, "residual {}", xpbd.last_residual());
    assert!(xpbd.last_residual() <= 1e-4);
}

#[cfg(feature = "render")]
#[test]
fn canvas_pixel_is_bounds_checked() {
    use ergon::render::Canvas;
    let c = Canvas::new(10, 10);
    assert!(c.get_pixel(9, 9).is_some());
    assert_eq!(c.get_pixel(0, 10), None);
    assert_eq!(c.get_pixel(10, 0), None, "no silent wrap to pixel (0, 1)");
    for (x, y) in [(0, 10), (10, 0)] {
        let r = std::panic::catch_unwind(|| c.pixel(x, y));
        assert!(r.is_err(), "pixel({x}, {y}) must panic as documented");
    }
}

#[test]
fn generators_check_sizes_before_allocating() {
    use ergon::mesh::{try_tet_box, try_tri_grid, try_tri_rectangle};
    use nalgebra::Vector2;
    let unit = Vector3::new(1.0, 1.0, 1.0);
    let cases: [(&str, Result<usize>); 8] = [
        ("n[0]", try_tet_box([0, 1, 1], unit).map(|m| m.tets.len())),
        ("n[2]", try_tet_box([1, 1, 0], unit).map(|m| m.tets.len())),
        (
            "n",
            try_tet_box([usize::MAX, 1, 1], unit).map(|m| m.tets.len()),
        ),
        (
            "n",
            try_tet_box([1 << 40, 1, 1], unit).map(|m| m.tets.len()),
        ),
        (
            "size.y",
            try_tet_box([1, 1, 1], Vector3::new(1.0, f64::NAN, 1.0)).map(|m| m.tets.len()),
        ),
        (
            "n[0]",
            try_tri_grid([0, 1], Vector2::new(1.0, 1.0)).map(|m| m.triangles.len()),
        ),
        (
            "n",
            try_tri_rectangle([usize::MAX / 2, 3], Vector2::new(1.0, 1.0))
                .map(|m| m.triangles.len()),
        ),
        (
            "size.x",
            try_tri_grid([1, 1], Vector2::new(0.0, 1.0)).map(|m| m.triangles.len()),
        ),
    ];
    for (field, result) in cases {
        match result {
            Err(Error::InvalidParameter { name, .. }) => assert_eq!(name, field),
            other => panic!("{field}: {other:?}"),
        }
    }
    assert_eq!(try_tet_box([2, 1, 1], unit).unwrap().tets.len(), 12);
    assert_eq!(
        try_tri_grid([2, 3], Vector2::new(1.0, 1.0))
            .unwrap()
            .triangles
            .len(),
        12
    );
}

#[test]
fn write_errors_name_the_path() {
    use ergon::mesh::{MshVersion, save_msh, save_obj, save_vtu};
    use std::path::Path;
    if !Path::new("/dev/full").exists() {
        return;
    }
    let full = Path::new("/dev/full");
    let v: Vec<Vector3<f64>> = (0..2000)
        .map(|i| Vector3::new(i as f64, 0.5, 0.25))
        .collect();
    let tris: Vec<[usize; 3]> = (0..1998).map(|i| [i, i + 1, i + 2]).collect();
    #[allow(unused_mut)] // without the render feature
    let mut results: Vec<(&str, Result<()>)> = vec![
        ("save_obj", save_obj(full, &v, &tris)),
        ("save_msh", save_msh(full, &v, &[], &tris, MshVersion::V4)),
        ("save_vtu", save_vtu(full, &v, &tris, &[], &[])),
    ];
    #[cfg(feature = "render")]
    results.push((
        "save_png",
        ergon::render::Canvas::new(64, 64).save_png(full),
    ));
    for (what, r) in results {
        match r {
            Err(Error::Io {
                path: Some(p),
                kind,
                ..
            }) => {
                assert_eq!(p, full, "{what}");
                assert_eq!(kind, std::io::ErrorKind::StorageFull, "{what}");
            }
            other => panic!("{what}: {other:?}"),
        }
    }
}

// ---------------------------------------------------------------------------
// System, integrators, Newton
// ---------------------------------------------------------------------------

#[test]
fn system_inputs_are_checked() {
    use ergon::System;
    use ergon::integrator::{Integrator, check_time_step};
    use ergon::linearized_implicit_euler::LinearizedImplicitEuler;
    let mut sys = System::new();
    sys.add_particles(&[Vector3::zeros(), Vector3::x()], 1.0)
        .unwrap();
    // 1/h² overflows: rejected up front (was "gradient at x_n is not finite").
    for h in [1e-160, 0.0, -1.0, f64::NAN] {
        match check_time_step(h) {
            Err(Error::InvalidParameter { name: "h", .. }) => {}
            other => panic!("h = {h}: {other:?}"),
        }
    }
    match LinearizedImplicitEuler::default().step(&mut sys, 1e-160) {
        Err(Error::InvalidParameter { name: "h", .. }) => {}
        other => panic!("{other:?}"),
    }
    assert!(check_time_step(1e-150).is_ok());
    // A mass that overflows to +∞ is rejected and the mass kept.
    sys.add_mass(1, 1e308).unwrap();
    match sys.add_mass(1, 1e308) {
        Err(Error::InvalidMass { vertex: 1, mass }) => assert_eq!(mass, f64::INFINITY),
        other => panic!("{other:?}"),
    }
    assert_eq!(sys.masses()[1], 1.0 + 1e308);
    // NaN gravity is refused where it enters, named, and the old g kept (was
    // accepted, then "objective = NaN ... time step above the stability
    // limit?" at the next step).
    let mut sys = System::new();
    sys.add_particles(&[Vector3::zeros()], 1.0).unwrap();
    match sys.set_gravity(Vector3::new(0.0, 0.0, f64::NAN)) {
        Err(Error::NonFinite(m)) => assert!(m.contains("gravity"), "{m}"),
        other => panic!("{other:?}"),
    }
    assert_eq!(sys.gravity(), Vector3::zeros());
    LinearizedImplicitEuler::default()
        .step(&mut sys, 0.01)
        .unwrap();
    assert_eq!(sys.position(0), Vector3::zeros());
    // Accessors: a checked twin, and a documented panic.
    assert_eq!(sys.get_position(0), Some(Vector3::zeros()));
    assert_eq!(sys.get_position(1), None);
    let sys = std::panic::AssertUnwindSafe(&sys);
    assert!(std::panic::catch_unwind(|| sys.position(1)).is_err());
}

fn compressed_bar(load_steps: usize) -> (ergon::System, ergon::quasi_static::QuasiStatic) {
    use ergon::mesh::tet_box;
    use ergon::quasi_static::QuasiStatic;
    let mut sys = ergon::System::new();
    let mesh = tet_box([2, 1, 1], Vector3::new(1.0, 0.2, 0.2));
    let vs = sys
        .add_tet_mesh("bar", &mesh, NeoHookean::new(lame()), 1000.0)
        .unwrap();
    for v in vs {
        let p = sys.position(v);
        if p.x == 0.0 {
            sys.fix_vertex(v).unwrap();
        } else if p.x == 1.0 {
            // Pushed through the fixed end: the free middle plane is passed at
            // load factor 3/8 (load steps 1 and 2 converge and move the state).
            sys.set_target(v, Vector3::new(-1.0, p.y, p.z)).unwrap();
        }
    }
    let mut qs = QuasiStatic::default();
    qs.load_steps = load_steps;
    (sys, qs)
}

#[test]
fn a_failed_load_step_restores_the_state_and_names_the_step() {
    let (mut sys, mut qs) = compressed_bar(8);
    let before = sys.positions().to_vec();
    match qs.solve(&mut sys) {
        Err(Error::Inadmissible(m)) => {
            assert!(
                m.contains("load step 3/8") && m.contains("load factor 0.375"),
                "{m}"
            )
        }
        other => panic!("{other:?}"),
    }
    assert_eq!(sys.positions(), &before[..], "positions restored");
}

#[test]
fn newton_settings_are_validated_and_the_linear_solver_error_kept() {
    use ergon::linear_solver::Pcg;
    use ergon::newton::{Newton, NewtonSettings};
    use ergon::quasi_static::QuasiStatic;
    use ergon::report::Termination;
    let cases: [(&str, NewtonSettings); 4] = [
        (
            "tolerance",
            NewtonSettings {
                tolerance: f64::NAN,
                ..Default::default()
            },
        ),
        (
            "max_iterations",
            NewtonSettings {
                max_iterations: 0,
                ..Default::default()
            },
        ),
        (
            "projection.clamp",
            NewtonSettings {
                projection: Projection::Clamp(-1.0),
                ..Default::default()
            },
        ),
        (
            "line_search.shrink",
            NewtonSettings {
                line_search: ergon::line_search::LineSearch {
                    shrink: 2.0,
                    ..Default::default()
                },
                ..Default::default()
            },
        ),
    ];
    for (field, settings) in cases {
        let (mut sys, _) = compressed_bar(1);
        let mut qs = QuasiStatic::with_settings(settings);
        match qs.solve(&mut sys) {
            Err(Error::InvalidParameter { name, .. }) => assert_eq!(name, field),
            other => panic!("{field}: {other:?}"),
        }
    }
    // A linear solver error is kept in the report (was dropped).
    let (mut sys, _) = compressed_bar(1);
    for v in 0..sys.num_vertices() {
        if sys.position(v).x == 1.0 {
            sys.fix_vertex(v).unwrap(); // no inversion: a plain solve
        }
    }
    sys.set_gravity(Vector3::new(0.0, 0.0, -9.81)).unwrap();
    let newton = Newton::with_solver(NewtonSettings::default(), Box::new(Pcg::new(f64::NAN, 10)));
    let report = QuasiStatic::new(newton).solve(&mut sys).unwrap();
    let (_, r) = &report.load_steps[0];
    assert_eq!(r.termination, Termination::LinearSolverFailed);
    match &r.linear_solver_error {
        Some(Error::InvalidParameter {
            name: "tolerance", ..
        }) => {}
        other => panic!("{other:?}"),
    }
}

// ---------------------------------------------------------------------------
// Non-finite state surfaces as an error that names its source (defects 6–8)
// ---------------------------------------------------------------------------

/// E = √z of one vertex: NaN below the plane z = 0 (a user energy with a
/// domain, as a careless custom potential might have).
struct SqrtHeight;

impl Stencil<1, 3> for SqrtHeight {
    fn energy<T: Real>(&self, x: &[Vector3<T>; 1]) -> T {
        x[0].z.sqrt()
    }
}

/// Five particles under a `sqrt height` term; vertex 3 at z = `z3`.
fn sqrt_height_system(z3: f64) -> ergon::System {
    let x: Vec<_> = (0..5)
        .map(|i| Vector3::new(i as f64, 0.0, if i == 3 { z3 } else { 1.0 }))
        .collect();
    let mut sys = ergon::System::new();
    sys.add_particles(&x, 1.0).unwrap();
    sys.add_elements(
        "sqrt height",
        (0..5).map(|v| [v]).collect(),
        vec![SqrtHeight; 5],
    )
    .unwrap();
    sys
}

impl Clone for SqrtHeight {
    fn clone(&self) -> Self {
        SqrtHeight
    }
}

#[test]
fn a_nan_objective_names_its_term_and_element() {
    use ergon::integrator::Integrator;
    let mut sys = sqrt_height_system(-1.0);
    let before = sys.positions().to_vec();
    match ergon::implicit_euler::ImplicitEuler::default().step(&mut sys, 0.01) {
        Err(Error::Inadmissible(m)) => {
            assert!(m.contains("term `sqrt height`, element 3"), "{m}");
            assert!(m.contains("NaN"), "{m}");
        }
        other => panic!("{other:?}"),
    }
    assert_eq!(
        sys.positions(),
        &before[..],
        "a failed step leaves x as it was"
    );
    match ergon::quasi_static::QuasiStatic::default().solve(&mut sys) {
        Err(Error::Inadmissible(m)) => assert!(m.contains("element 3"), "{m}"),
        other => panic!("{other:?}"),
    }
    assert_eq!(
        sys.locate_non_finite(sys.positions()).as_deref(),
        Some("term `sqrt height`, element 3: energy NaN")
    );
    let healthy = sqrt_height_system(1.0);
    assert_eq!(healthy.locate_non_finite(healthy.positions()), None);
}

#[test]
fn nan_positions_never_become_a_zero_force() {
    let sys = sqrt_height_system(1.0);
    let mut x = sys.positions().to_vec();
    let mut g = vec![0.0; x.len()];
    sys.gradient(&x, &mut g).unwrap();
    assert!(all_finite(&g));
    x[7] = f64::NAN;
    match sys.gradient(&x, &mut g) {
        Err(Error::NonFinite(m)) => assert!(m.contains("x[7]") && m.contains("vertex 2"), "{m}"),
        other => panic!("{other:?}"),
    }
    // Finite x where an element's gradient is not finite: named.
    let x = sqrt_height_system(-1.0).positions().to_vec();
    match sys.gradient(&x, &mut g) {
        Err(Error::NonFinite(m)) => assert!(m.contains("element 3"), "{m}"),
        other => panic!("{other:?}"),
    }
    // The energy's checked twin.
    match sys.checked_energy(&x[1..]) {
        Err(Error::SizeMismatch {
            expected: 15,
            got: 14,
            ..
        }) => {}
        other => panic!("{other:?}"),
    }
    let x = sys.positions().to_vec();
    assert_eq!(sys.checked_energy(&x).unwrap(), sys.energy(&x));
}
