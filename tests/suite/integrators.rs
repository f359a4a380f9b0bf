//! Explicit integrators, linearized implicit Euler and XPBD against the
//! lecture's particle-on-line, exact amplification matrices of the harmonic
//! oscillator, an independent re-derivation of a nonlinear spring chain,
//! and conservation of momentum.

use ergon::System;
use ergon::energies::{Anchor, Distance, NeoHookean, Spring};
use ergon::explicit::{RungeKutta, SymplecticEuler};
use ergon::implicit_euler::{Dynamics, ImplicitEuler};
use ergon::integrator::Integrator;
use ergon::linearized_implicit_euler::LinearizedImplicitEuler;
use ergon::mesh::tet_box;
use ergon::newton::NewtonSettings;
use ergon::prelude::*;
use ergon::projection::Projection;
use ergon::xpbd::Xpbd;
use nalgebra::Matrix2;

/// E = k/2 y²: the lecture's penalty spring holding a particle on the x-axis.
struct LineSpring {
    k: f64,
}

impl Stencil<1, 3> for LineSpring {
    fn energy<T: Real>(&self, x: &[Vector3<T>; 1]) -> T {
        x[0].y * x[0].y * (0.5 * self.k)
    }
}

fn particle_on_line(m: f64, k: f64, y0: f64) -> System {
    let mut sys = System::new();
    sys.add_particles(&[Vector3::new(0.3, y0, 0.0)], m).unwrap();
    sys.add_elements("line", vec![[0]], vec![LineSpring { k }])
        .unwrap();
    sys
}

/// The lecture (Baraff & Witkin): explicit Euler on m ẏ = −ky gives
/// y⁺ = (1 − hk/m) y exactly and diverges iff h > 2m/k; implicit Euler gives
/// y⁺ = y / (1 + hk/m) and never diverges.
#[test]
fn particle_on_line_explicit_vs_implicit_on_both_sides_of_the_bound() {
    let (m, k, y0) = (2.0, 50.0, 0.7);
    let bound = 2.0 * m / k;
    for h in [0.3 * bound, 0.99 * bound, 1.01 * bound, 3.0 * bound] {
        let mut explicit = particle_on_line(m, k, y0);
        let mut implicit = particle_on_line(m, k, y0);
        let mut fe = RungeKutta::forward_euler().with_dynamics(Dynamics::Overdamped);
        let mut be = ImplicitEuler::with_settings(NewtonSettings {
            tolerance: 1e-13,
            ..Default::default()
        })
        .with_dynamics(Dynamics::Overdamped);
        let (mut ye, mut yi) = (y0, y0);
        for _ in 0..40 {
            fe.step(&mut explicit, h).unwrap();
            be.step(&mut implicit, h).unwrap();
            ye *= 1.0 - h * k / m;
            yi /= 1.0 + h * k / m;
            let pe = explicit.position(0);
            assert!(
                (pe.y - ye).abs() <= 1e-12 * ye.abs().max(1e-300),
                "h = {h}: {} vs {ye}",
                pe.y
            );
            assert!((implicit.position(0).y - yi).abs() <= 1e-10 * y0);
            assert_eq!(pe.x, 0.3, "no force along the line");
        }
        let grew = explicit.position(0).y.abs() > y0;
        assert_eq!(
            grew,
            h > bound,
            "explicit Euler diverges iff h > 2m/k (h = {h})"
        );
        assert!(
            implicit.position(0).y.abs() < y0,
            "implicit Euler never diverges"
        );
    }
}

/// One particle on an anchor spring k/2 ‖x‖², moving along x: ẍ = −ω² x.
fn oscillator(omega: f64) -> System {
    let m = 1.5;
    let mut sys = System::new();
    sys.add_particles(&[Vector3::new(1.0, 0.0, 0.0)], m)
        .unwrap();
    sys.set_velocity(0, Vector3::new(0.3, 0.0, 0.0)).unwrap();
    let anchor = Anchor::new(Vector3::zeros())
        .unwrap()
        .with_stiffness(m * omega * omega)
        .unwrap();
    sys.add_elements("anchor", vec![[0]], vec![anchor]).unwrap();
    sys
}

fn state(sys: &System) -> nalgebra::Vector2<f64> {
    nalgebra::Vector2::new(sys.position(0).x, sys.velocity(0).x)
}

fn energy(sys: &System, omega: f64) -> f64 {
    let s = state(sys);
    0.5 * (omega * omega * s[0] * s[0] + s[1] * s[1])
}

/// Amplification matrices of (x, v) on ẍ = −ω²x.
fn amplification(method: &str, h: f64, omega: f64) -> Matrix2<f64> {
    let l = Matrix2::new(0.0, 1.0, -omega * omega, 0.0) * h;
    let i = Matrix2::identity();
    match method {
        "forward Euler" => i + l,
        "symplectic Euler" => Matrix2::new(1.0 - (h * omega).powi(2), h, -h * omega * omega, 1.0),
        "explicit midpoint" | "Heun (RK2)" => i + l + l * l / 2.0,
        "RK4" => i + l + l * l / 2.0 + l * l * l / 6.0 + l * l * l * l / 24.0,
        other => panic!("no amplification matrix for {other}"),
    }
}

fn integrators() -> Vec<Box<dyn Integrator>> {
    vec![
        Box::new(RungeKutta::forward_euler()),
        Box::new(SymplecticEuler::new()),
        Box::new(RungeKutta::midpoint()),
        Box::new(RungeKutta::heun()),
        Box::new(RungeKutta::rk4()),
    ]
}

#[test]
fn harmonic_oscillator_trajectories_match_exact_amplification_matrices() {
    let omega = 3.0;
    for h_omega in [0.1, 0.7, 1.9] {
        let h = h_omega / omega;
        for mut integrator in integrators() {
            let mut sys = oscillator(omega);
            let a = amplification(integrator.name(), h, omega);
            let mut expected = state(&sys);
            for n in 0..100 {
                integrator.step(&mut sys, h).unwrap();
                expected = a * expected;
                let err = (state(&sys) - expected).norm() / expected.norm().max(1.0);
                assert!(
                    err < 1e-12,
                    "{} hω = {h_omega}, step {n}: error {err:e}",
                    integrator.name()
                );
            }
        }
    }
}

#[test]
fn explicit_euler_energy_grows_for_every_step_size() {
    let omega = 2.0;
    for h_omega in [1e-3, 0.1, 1.0] {
        let mut sys = oscillator(omega);
        let mut fe = RungeKutta::forward_euler();
        for _ in 0..50 {
            let e0 = energy(&sys, omega);
            fe.step(&mut sys, h_omega / omega).unwrap();
            let ratio = energy(&sys, omega) / e0;
            // Exactly: E⁺ = (1 + h²ω²) E.
            assert!(
                (ratio - (1.0 + h_omega * h_omega)).abs() < 1e-12,
                "ratio {ratio}"
            );
        }
    }
}

/// Max E/E₀ over `steps` steps; +∞ once the run overflows (a typed error).
fn max_amplitude_after(
    integrator: &mut dyn Integrator,
    omega: f64,
    h_omega: f64,
    steps: usize,
) -> f64 {
    let mut sys = oscillator(omega);
    let e0 = energy(&sys, omega);
    let mut worst = 0.0f64;
    for _ in 0..steps {
        match integrator.step(&mut sys, h_omega / omega) {
            Ok(_) => worst = worst.max(energy(&sys, omega) / e0),
            Err(Error::NonFinite(_) | Error::Inadmissible(_)) => return f64::INFINITY,
            Err(e) => panic!("{e}"),
        }
    }
    worst
}

#[test]
fn symplectic_euler_is_stable_iff_h_omega_below_two() {
    let omega = 5.0;
    assert!(max_amplitude_after(&mut SymplecticEuler::new(), omega, 1.95, 2000) < 100.0);
    assert!(max_amplitude_after(&mut SymplecticEuler::new(), omega, 2.05, 2000) > 1e10);
}

#[test]
fn symplectic_euler_energy_error_stays_bounded_over_ten_thousand_steps() {
    let omega = 4.0;
    let mut sys = oscillator(omega);
    let mut se = SymplecticEuler::new();
    let e0 = energy(&sys, omega);
    let (mut first, mut last) = (0.0f64, 0.0f64);
    for n in 0..10_000 {
        se.step(&mut sys, 0.1 / omega).unwrap();
        let err = (energy(&sys, omega) - e0).abs() / e0;
        if n < 1000 {
            first = first.max(err);
        }
        if n >= 9000 {
            last = last.max(err);
        }
    }
    // The modified energy ω²x² + v² − hω²xv is conserved exactly, so the
    // error is O(hω) and does not drift.
    assert!(first < 0.06 && last < 0.06, "first {first}, last {last}");
    assert!(
        (last - first).abs() < 0.1 * first,
        "no drift: {first} vs {last}"
    );
}

#[test]
fn rk4_is_stable_up_to_two_sqrt_two() {
    let omega = 1.0;
    let limit = 2.0 * 2f64.sqrt();
    assert!(max_amplitude_after(&mut RungeKutta::rk4(), omega, limit - 0.02, 3000) <= 1.0 + 1e-9);
    assert!(max_amplitude_after(&mut RungeKutta::rk4(), omega, limit + 0.05, 3000) > 1e3);
}

/// Vertex 0 pinned at the origin, 1 and 2 hanging on two springs.
fn chain() -> (System, f64, f64, [f64; 3]) {
    let (k, l) = (40.0, 1.0);
    let masses = [1.0, 0.7, 1.3];
    let mut sys = System::new();
    sys.add_vertices(&[
        Vector3::zeros(),
        Vector3::new(1.1, 0.2, 0.0),
        Vector3::new(1.6, 1.1, 0.3),
    ])
    .unwrap();
    for (v, &m) in masses.iter().enumerate() {
        sys.set_mass(v, m).unwrap();
    }
    sys.fix_vertex(0).unwrap();
    sys.set_gravity(Vector3::new(0.0, 0.0, -9.81)).unwrap();
    let spring = |a: usize, b: usize| {
        Spring::new(&[sys.position(a), sys.position(b)])
            .unwrap()
            .with_rest_length(l)
            .unwrap()
            .with_stiffness(k)
            .unwrap()
    };
    let springs = vec![spring(0, 1), spring(1, 2)];
    sys.add_elements("springs", vec![[0, 1], [1, 2]], springs)
        .unwrap();
    (sys, k, l, masses)
}

/// Independent reference: forces of the chain, f = −∇W, written out.
fn chain_forces(x: &[Vector3<f64>; 3], k: f64, l: f64, m: &[f64; 3]) -> [Vector3<f64>; 3] {
    let g = Vector3::new(0.0, 0.0, -9.81);
    let mut f = [g * m[0], g * m[1], g * m[2]];
    for (a, b) in [(0, 1), (1, 2)] {
        let e = x[b] - x[a];
        let len = e.norm();
        let t = e * (k * (len - l) / len);
        f[a] += t;
        f[b] -= t;
    }
    f
}

/// ∂f/∂x of one spring on its end b (3×3): −k[(1 − l/‖e‖) I + (l/‖e‖) ûûᵀ].
fn spring_stiffness(e: &Vector3<f64>, k: f64, l: f64) -> Matrix3<f64> {
    let len = e.norm();
    let u = e / len;
    (Matrix3::identity() * (1.0 - l / len) + u * u.transpose() * (l / len)) * k
}

#[test]
fn nonlinear_chain_matches_an_independent_reference_over_25_steps() {
    let h = 0.02;
    let (mut se_sys, k, l, m) = chain();
    let (mut ie_sys, ..) = chain();
    let mut se = SymplecticEuler::new();
    let mut ie = ImplicitEuler::with_settings(NewtonSettings {
        tolerance: 1e-13,
        projection: Projection::None,
        ..Default::default()
    });
    let start = [se_sys.position(0), se_sys.position(1), se_sys.position(2)];
    let (mut xs, mut vs) = (start, [Vector3::zeros(); 3]);
    let (mut xi, mut vi) = (start, [Vector3::zeros(); 3]);
    for n in 0..25 {
        // Symplectic Euler by hand.
        let f = chain_forces(&xs, k, l, &m);
        for a in 1..3 {
            vs[a] += f[a] * (h / m[a]);
            xs[a] += vs[a] * h;
        }
        // Backward Euler by hand: solve M(x − x̂)/h² = f(x) for x1, x2 with a
        // dense Newton iteration on the 6 free coordinates.
        let x_hat = [xi[0], xi[1] + vi[1] * h, xi[2] + vi[2] * h];
        let mut x = x_hat;
        for _ in 0..50 {
            let f = chain_forces(&x, k, l, &m);
            let mut r = nalgebra::SVector::<f64, 6>::zeros();
            let mut jac = nalgebra::SMatrix::<f64, 6, 6>::zeros();
            for a in 1..3 {
                let ra = (x[a] - x_hat[a]) * (m[a] / (h * h)) - f[a];
                r.fixed_rows_mut::<3>(3 * (a - 1)).copy_from(&ra);
                let mut block = Matrix3::identity() * (m[a] / (h * h));
                block += spring_stiffness(&(x[a] - x[a - 1]), k, l);
                if a == 1 {
                    block += spring_stiffness(&(x[2] - x[1]), k, l);
                }
                jac.fixed_view_mut::<3, 3>(3 * (a - 1), 3 * (a - 1))
                    .copy_from(&block);
            }
            let coupling = -spring_stiffness(&(x[2] - x[1]), k, l);
            jac.fixed_view_mut::<3, 3>(0, 3).copy_from(&coupling);
            jac.fixed_view_mut::<3, 3>(3, 0).copy_from(&coupling);
            let d = jac.lu().solve(&(-r)).expect("regular Jacobian");
            for (a, xa) in x.iter_mut().enumerate().skip(1) {
                *xa += d.fixed_rows::<3>(3 * (a - 1)).into_owned();
            }
            if d.amax() < 1e-15 {
                break;
            }
        }
        for a in 1..3 {
            vi[a] = (x[a] - xi[a]) / h;
        }
        xi = x;

        se.step(&mut se_sys, h).unwrap();
        let report = ie.step(&mut ie_sys, h).unwrap();
        assert!(report.converged);
        for a in 0..3 {
            assert!(
                (se_sys.position(a) - xs[a]).amax() < 1e-10,
                "symplectic, step {n}, vertex {a}"
            );
            assert!((se_sys.velocity(a) - vs[a]).amax() < 1e-10);
            assert!(
                (ie_sys.position(a) - xi[a]).amax() < 1e-10,
                "implicit, step {n}, vertex {a}"
            );
            assert!((ie_sys.velocity(a) - vi[a]).amax() < 1e-9);
        }
    }
}

/// Baraff–Witkin's linearized step equals one Newton step: on a linear
/// problem (the anchor oscillator) it coincides with backward Euler,
/// (x, v)⁺ = [[1, h], [−hω², 1]]⁻¹ (x, v)... solved exactly.
#[test]
fn linearized_implicit_euler_is_exact_backward_euler_on_a_linear_problem() {
    let omega = 7.0;
    let h = 0.5; // hω = 3.5: far beyond every explicit bound
    let mut sys = oscillator(omega);
    let mut li = LinearizedImplicitEuler::default();
    let a = Matrix2::new(1.0, -h, h * omega * omega, 1.0)
        .try_inverse()
        .unwrap();
    let mut expected = state(&sys);
    for _ in 0..30 {
        li.step(&mut sys, h).unwrap();
        expected = a * expected;
        assert!((state(&sys) - expected).norm() < 1e-12 * expected.norm().max(1e-3));
    }
    assert!(
        energy(&sys, omega) < 1e-3 * 0.5 * (omega * omega + 0.09),
        "dissipates, never diverges"
    );
}

#[test]
fn fixed_and_moving_vertices_are_respected_by_every_integrator() {
    let mut all = integrators();
    all.push(Box::new(LinearizedImplicitEuler::default()));
    all.push(Box::new(ImplicitEuler::default()));
    all.push(Box::new(Xpbd::new(4, 1)));
    for mut integrator in all {
        let (mut sys, ..) = chain();
        sys.fix_dof(2, 2).unwrap(); // vertex 2's z is kinematic
        for n in 1..=5 {
            let target = Vector3::new(0.1 * n as f64, 0.0, 0.0);
            sys.set_target(0, target).unwrap();
            sys.set_dof_target(2, 2, 0.3 - 0.05 * n as f64).unwrap();
            integrator.step(&mut sys, 0.01).unwrap();
            assert_eq!(sys.position(0), target, "{}", integrator.name());
            assert_eq!(
                sys.position(2).z,
                0.3 - 0.05 * n as f64,
                "{}",
                integrator.name()
            );
        }
    }
}

#[test]
fn explicit_integrators_conserve_linear_momentum_of_a_free_mesh() {
    let mesh = tet_box([2, 2, 2], Vector3::new(1.0, 1.0, 1.0));
    for mut integrator in integrators() {
        let mut sys = System::new();
        let lame = Lame::from_young_poisson(1e4, 0.3).unwrap();
        sys.add_tet_mesh("jelly", &mesh, NeoHookean::new(lame), 1000.0)
            .unwrap();
        for v in 0..sys.num_vertices() {
            let s = v as f64;
            let vel = Vector3::new((1.3 * s).sin(), (0.7 * s).cos(), (2.1 * s).sin()) * 0.5;
            sys.set_velocity(v, vel).unwrap();
        }
        let p0 = sys.momentum();
        for _ in 0..20 {
            integrator.step(&mut sys, 1e-4).unwrap();
        }
        let scale = sys.total_mass() * 0.5;
        assert!(
            (sys.momentum() - p0).norm() < 1e-12 * scale,
            "{}: drift {:e}",
            integrator.name(),
            (sys.momentum() - p0).norm()
        );
    }
}

#[test]
fn a_diverging_explicit_run_ends_in_a_typed_error_not_nan() {
    let mut sys = oscillator(1e3);
    let mut fe = RungeKutta::forward_euler();
    let mut result = Ok(());
    for _ in 0..10_000 {
        if let Err(e) = fe.step(&mut sys, 0.1) {
            result = Err(e);
            break;
        }
    }
    // Either x overflows, or first the energy ½ k x² does.
    assert!(
        matches!(result, Err(Error::NonFinite(_) | Error::Inadmissible(_))),
        "{result:?}"
    );
    assert!(
        sys.position(0).iter().all(|v| v.is_finite()),
        "state left at the last finite step"
    );
    assert!(matches!(
        fe.step(&mut sys, -1.0),
        Err(Error::InvalidParameter { .. })
    ));
}

/// XPBD: a hanging chain of hard Distance constraints approaches its rest
/// lengths as the number of substeps grows.
#[test]
fn xpbd_chain_converges_to_rest_lengths_with_substeps() {
    let n = 10;
    let mut errors = Vec::new();
    for substeps in [1, 4, 16, 64] {
        let mut sys = System::new();
        let pts: Vec<_> = (0..n)
            .map(|i| Vector3::new(0.1 * i as f64, 0.0, 0.0))
            .collect();
        sys.add_particles(&pts, 0.1).unwrap();
        sys.fix_vertex(0).unwrap();
        sys.set_gravity(Vector3::new(0.0, 0.0, -9.81)).unwrap();
        let indices: Vec<[usize; 2]> = (0..n - 1).map(|i| [i, i + 1]).collect();
        let rods: Vec<Distance> = indices
            .iter()
            .map(|&[a, b]| {
                Distance::new(&[pts[a], pts[b]])
                    .unwrap()
                    .with_stiffness(1e12)
                    .unwrap()
            })
            .collect();
        let mut xpbd = Xpbd::new(substeps, 1);
        xpbd.add_constraints("rods", indices.clone(), rods).unwrap();
        let mut worst = 0.0f64;
        for _ in 0..60 {
            xpbd.step(&mut sys, 1.0 / 60.0).unwrap();
            for &[a, b] in &indices {
                let len = (sys.position(b) - sys.position(a)).norm();
                worst = worst.max((len - 0.1).abs() / 0.1);
            }
        }
        errors.push(worst);
    }
    for w in errors.windows(2) {
        assert!(
            w[1] < 0.5 * w[0],
            "error decreases with substeps: {errors:?}"
        );
    }
    assert!(errors[3] < 1e-3, "{errors:?}");
}

/// XPBD with compliance α: a particle hanging from one spring constraint
/// (C = ‖e‖ − L, α = 1/k) has its static stretch m g α as an exact fixed
/// point for every substep count, and settles there from rest length.
#[test]
fn xpbd_compliant_constraint_settles_at_the_spring_stretch() {
    let (m, k, g, l) = (0.5, 450.0, 9.81, 1.0);
    let stretch = m * g / k;
    for substeps in [1, 4, 16] {
        for start in [stretch, 0.0] {
            let mut sys = System::new();
            sys.add_vertices(&[Vector3::zeros(), Vector3::new(0.0, 0.0, -(l + start))])
                .unwrap();
            sys.set_mass(1, m).unwrap();
            sys.fix_vertex(0).unwrap();
            sys.set_gravity(Vector3::new(0.0, 0.0, -g)).unwrap();
            let spring = Spring::new(&[Vector3::zeros(), Vector3::new(0.0, 0.0, -l)])
                .unwrap()
                .with_stiffness(k)
                .unwrap();
            let mut xpbd = Xpbd::new(substeps, 1);
            xpbd.add_constraints("spring", vec![[0, 1]], vec![spring])
                .unwrap();
            let steps = if start == 0.0 { 3000 } else { 100 };
            for _ in 0..steps {
                xpbd.step(&mut sys, 1.0 / 60.0).unwrap();
            }
            let measured = -sys.position(1).z - l;
            let tol = if start == 0.0 { 2e-3 } else { 1e-9 };
            assert!(
                (measured - stretch).abs() <= tol * stretch,
                "substeps {substeps}, start {start}: stretch {measured} vs m g α = {stretch}"
            );
        }
    }
}

/// XPBD: the ground barrier acts as a hard one-sided contact constraint
/// (C = n·x − o ≥ 0, λ ≥ 0): falling particles stop on the plane and are
/// never pulled down by it.
#[test]
fn xpbd_ground_contact_stops_falling_particles_without_sticking() {
    use ergon::energies::HalfSpaceBarrier;
    let mut sys = System::new();
    sys.add_particles(
        &[Vector3::new(0.0, 0.0, 0.5), Vector3::new(1.0, 0.0, 2.0)],
        1.0,
    )
    .unwrap();
    sys.set_gravity(Vector3::new(0.0, 0.0, -9.81)).unwrap();
    let ground = HalfSpaceBarrier::new(Vector3::z(), 0.0, 0.01).unwrap();
    let mut xpbd = Xpbd::new(4, 1);
    xpbd.add_constraints("ground", vec![[0], [1]], vec![ground; 2])
        .unwrap();
    for _ in 0..120 {
        xpbd.step(&mut sys, 1.0 / 60.0).unwrap();
        for v in 0..2 {
            assert!(
                sys.position(v).z >= -1e-12,
                "penetration {}",
                sys.position(v).z
            );
        }
    }
    // Both at rest on the ground after 2 s.
    for v in 0..2 {
        assert!(sys.position(v).z.abs() < 1e-9 && sys.velocity(v).norm() < 1e-6);
    }
    // An upward velocity is not resisted by the contact (no sticking).
    sys.set_velocity(0, Vector3::new(0.0, 0.0, 3.0)).unwrap();
    xpbd.step(&mut sys, 1.0 / 60.0).unwrap();
    let expected = 3.0 / 60.0 - 9.81 * (1.0 / 60.0f64).powi(2) * (1.0 + 1.0 / 4.0) / 2.0;
    assert!(
        (sys.position(0).z - expected).abs() < 1e-9,
        "{} vs {expected}",
        sys.position(0).z
    );
}
