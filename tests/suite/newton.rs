//! Newton's method: quadratic convergence, the lecture's particle-on-line,
//! linear solvers and their fallbacks.

use crate::common::{LineSpring, deform};
use ergon::energies::NeoHookean;
use ergon::energies::Spring;
use ergon::implicit_euler::{Dynamics, ImplicitEuler};
use ergon::integrator::Integrator;
use ergon::linear_solver::{Cholesky, LinearSolver, Pcg, Preconditioner};
use ergon::mesh::tet_box;
use ergon::newton::{Convergence, Newton, NewtonSettings, ProjectionPolicy};
use ergon::prelude::*;
use ergon::report::Termination;
use ergon::{Projection, System};
use faer::sparse::{SparseColMat, Triplet};

fn block(young: f64) -> System {
    let mut sys = System::new();
    let mesh = tet_box([3, 2, 2], Vector3::new(1.5, 1.0, 1.0));
    let lame = Lame::from_young_poisson(young, 0.3).unwrap();
    sys.add_tet_mesh("tets", &mesh, NeoHookean::new(lame), 100.0)
        .unwrap();
    sys
}

#[test]
fn newton_converges_quadratically_near_the_solution() {
    // A deformed Neo-Hookean block released with a large step: the exact
    // Hessian (no projection), solved to round-off.
    let mut sys = block(1e5);
    for v in 0..sys.num_vertices() {
        let p = deform(&sys.position(v), 2.0);
        sys.positions_mut()[3 * v..3 * v + 3].copy_from_slice(p.as_slice());
    }
    sys.fix_vertex(0).unwrap();
    let mut euler = ImplicitEuler::with_settings(NewtonSettings {
        tolerance: 0.0,
        convergence: Convergence::Decrement,
        projection: Projection::None,
        max_iterations: 30,
        ..Default::default()
    });
    let report = euler.step(&mut sys, 0.1).unwrap();
    let newton = report.newton.unwrap();
    // Tolerance 0 is out of reach: the solve runs to round-off and says so.
    assert_eq!(newton.termination, Termination::RoundOff, "{newton}");
    // Asymptotic range: pairs (k, k+1) where a full Newton step was taken
    // from iterate k with λ_k² < 10 (λ is computed from g and d, accurate
    // far below the round-off of e).
    // The stalled tail is not part of it: the last iterate's gradient norm
    // is the round-off floor, and an iterate within 10× of it is noise
    // (how many such iterates there are, one or two, depends on the last
    // bits of the arithmetic).
    let it = &newton.iterations;
    let floor = it[it.len() - 1].gradient_norm;
    let pairs: Vec<usize> = (0..it.len() - 1)
        .filter(|&k| it[k].alpha == 1.0 && it[k].decrement < 10.0)
        .filter(|&k| it[k + 1].gradient_norm > 10.0 * floor)
        .collect();
    assert!(pairs.len() >= 3, "too few iterations in range: {newton}");
    // The Newton decrement λ = (gᵀH⁻¹g)^½ (the gradient norm in the
    // Hessian's metric, affine invariant): quadratic convergence means
    // λ_{k+1} ≤ C λ_k² with one constant C, whereas linear convergence
    // λ_{k+1} ≈ ρ λ_k would make λ_{k+1}/λ_k² grow like 1/λ_k.
    let lambda = |k: usize| it[k].decrement.sqrt();
    let c: Vec<f64> = pairs
        .iter()
        .map(|&k| lambda(k + 1) / (lambda(k) * lambda(k)))
        .collect();
    let (cmin, cmax) = c
        .iter()
        .fold((f64::MAX, 0.0f64), |(a, b), &x| (a.min(x), b.max(x)));
    let span = lambda(pairs[0]) / lambda(pairs[pairs.len() - 1] + 1);
    assert!(span > 1e4, "span {span}: {newton}");
    assert!(
        cmax / cmin < 0.01 * span,
        "C from {cmin} to {cmax} over span {span}: {newton}"
    );
    assert!(cmax < 1.0, "{newton}");
    // The Euclidean gradient norm drops superlinearly at the end.
    let k = pairs[pairs.len() - 1];
    assert!(
        it[k + 1].gradient_norm / it[k].gradient_norm < 1e-4,
        "{newton}"
    );
}

#[test]
fn particle_on_line_overdamped_matches_the_lecture_for_any_h() {
    // The lecture: y_{n+1} = y_n / (1 + h k / m) (first-order dynamics).
    for h in [1e-3, 0.1, 1.0, 30.0, 1e4] {
        let (m, k) = (2.0, 50.0);
        let mut sys = System::new();
        sys.add_particles(&[Vector3::new(0.3, 1.0, 0.0)], m)
            .unwrap();
        sys.add_elements("line", vec![[0]], vec![LineSpring { k }])
            .unwrap();
        let mut euler = ImplicitEuler::with_settings(NewtonSettings {
            tolerance: 1e-12,
            ..Default::default()
        })
        .with_dynamics(Dynamics::Overdamped);
        let mut y = 1.0;
        for _ in 0..5 {
            let report = euler.step(&mut sys, h).unwrap();
            assert!(report.converged, "{report}");
            y /= 1.0 + h * k / m;
            let got = sys.position(0).y;
            assert!(
                (got - y).abs() <= 1e-12 * y.abs().max(1e-300) + 1e-14,
                "h = {h}: {got} vs {y}"
            );
            assert_eq!(sys.position(0).x, 0.3);
        }
    }
}

#[test]
fn particle_on_line_newtonian_matches_backward_euler() {
    // Second order: y_{n+1} = (y_n + h v_n) / (1 + h² k / m),
    // v_{n+1} = (y_{n+1} − y_n) / h.
    for h in [1e-3, 0.1, 1.0, 30.0] {
        let (m, k) = (2.0, 50.0);
        let mut sys = System::new();
        sys.add_particles(&[Vector3::new(0.0, 1.0, 0.0)], m)
            .unwrap();
        sys.set_velocity(0, Vector3::new(0.0, 0.5, 0.0)).unwrap();
        sys.add_elements("line", vec![[0]], vec![LineSpring { k }])
            .unwrap();
        let mut euler = ImplicitEuler::with_settings(NewtonSettings {
            tolerance: 1e-12,
            ..Default::default()
        });
        let (mut y, mut v) = (1.0f64, 0.5f64);
        for _ in 0..5 {
            euler.step(&mut sys, h).unwrap();
            let y1 = (y + h * v) / (1.0 + h * h * k / m);
            v = (y1 - y) / h;
            y = y1;
            assert!((sys.position(0).y - y).abs() <= 1e-11 * (1.0 + y.abs()));
            assert!((sys.velocity(0).y - v).abs() <= 1e-9 * (1.0 + v.abs()));
        }
    }
}

fn spd_matrix(n: usize, shift: f64) -> SparseColMat<usize, f64> {
    // 1D Laplacian + shift, both triangles stored.
    let mut t = Vec::new();
    for i in 0..n {
        t.push(Triplet::new(i, i, 2.0 + shift));
        if i + 1 < n {
            t.push(Triplet::new(i, i + 1, -1.0));
            t.push(Triplet::new(i + 1, i, -1.0));
        }
    }
    SparseColMat::try_new_from_triplets(n, n, &t).unwrap()
}

fn residual(a: &SparseColMat<usize, f64>, x: &[f64], b: &[f64]) -> f64 {
    let mut y = vec![0.0; b.len()];
    ergon::linear_solver::symmetric_mat_vec(a.as_ref(), x, &mut y);
    y.iter()
        .zip(b)
        .map(|(y, b)| (y - b).powi(2))
        .sum::<f64>()
        .sqrt()
}

#[test]
fn cholesky_and_pcg_solve_spd_systems_and_reuse_analysis() {
    let n = 200;
    let a = spd_matrix(n, 0.01);
    let b: Vec<f64> = (0..n).map(|i| (i as f64 * 0.37).sin()).collect();
    let b_norm = b.iter().map(|v| v * v).sum::<f64>().sqrt();
    let mut chol = Cholesky::new();
    let mut x = vec![0.0; n];
    for _ in 0..2 {
        let info = chol.solve(a.as_ref(), &b, &mut x).unwrap();
        assert_eq!(info.shift, 0.0);
        assert!(residual(&a, &x, &b) <= 1e-12 * b_norm);
    }
    let mut pcg = Pcg::new(1e-10, 10_000);
    let mut y = vec![0.0; n];
    let info = pcg.solve(a.as_ref(), &b, &mut y).unwrap();
    assert!(info.converged && info.iterations > 0);
    assert!(residual(&a, &y, &b) <= 1e-9 * b_norm);
}

#[test]
fn cholesky_shifts_indefinite_matrices_and_reports_it() {
    let n = 50;
    // Eigenvalues of the 1D Laplacian lie in (0, 4): a shift of −1 makes
    // the matrix indefinite.
    let a = spd_matrix(n, -1.0);
    let b = vec![1.0; n];
    let mut x = vec![0.0; n];
    let info = Cholesky::new().solve(a.as_ref(), &b, &mut x).unwrap();
    assert!(info.shift > 0.99, "shift {}", info.shift);
    assert!(info.iterations > 1);
    // The shifted solve gives a descent direction for the quadratic with
    // gradient −b: bᵀx > 0.
    assert!(b.iter().zip(&x).map(|(b, x)| b * x).sum::<f64>() > 0.0);
}

#[test]
fn cholesky_without_regularization_fails_at_once_on_indefinite_matrices() {
    // What Newton's probe of the exact Hessian asks for: no shifted
    // retries, the failure is the answer; regularization back on, the
    // same solver shifts as before.
    let a = spd_matrix(50, -1.0);
    let b = vec![1.0; 50];
    let mut x = vec![0.0; 50];
    let mut cholesky = Cholesky::new();
    cholesky.set_regularization(false);
    let err = cholesky.solve(a.as_ref(), &b, &mut x).unwrap_err();
    assert!(err.to_string().contains("positive definite"), "{err}");
    let definite = spd_matrix(50, 0.5);
    assert_eq!(
        cholesky.solve(definite.as_ref(), &b, &mut x).unwrap().shift,
        0.0
    );
    cholesky.set_regularization(true);
    assert!(cholesky.solve(a.as_ref(), &b, &mut x).unwrap().shift > 0.99);
}

#[test]
fn newton_with_pcg_matches_cholesky() {
    let run = |newton: Newton| {
        let mut sys = block(1e5);
        for v in 0..sys.num_vertices() {
            let p = deform(&sys.position(v), 1.0);
            sys.positions_mut()[3 * v..3 * v + 3].copy_from_slice(p.as_slice());
        }
        sys.fix_vertex(0).unwrap();
        let mut euler = ImplicitEuler::new(newton);
        let r = euler.step(&mut sys, 0.05).unwrap();
        assert!(r.converged, "{r}");
        sys.positions().to_vec()
    };
    let settings = NewtonSettings {
        tolerance: 1e-9,
        ..Default::default()
    };
    let a = run(Newton::new(settings));
    let b = run(Newton::with_solver(
        settings,
        Box::new(Pcg::new(1e-12, 10_000)),
    ));
    let diff = a
        .iter()
        .zip(&b)
        .fold(0.0f64, |m, (x, y)| m.max((x - y).abs()));
    assert!(diff < 1e-8, "{diff}");
}

#[test]
fn non_convergence_is_a_report_and_keeps_the_last_iterate() {
    let mut sys = block(1e6);
    for v in 0..sys.num_vertices() {
        let p = deform(&sys.position(v), 3.0);
        sys.positions_mut()[3 * v..3 * v + 3].copy_from_slice(p.as_slice());
    }
    let mut euler = ImplicitEuler::with_settings(NewtonSettings {
        max_iterations: 1,
        tolerance: 1e-14,
        convergence: Convergence::Decrement,
        ..Default::default()
    });
    let e0 = sys.potential_energy();
    let report = euler.step(&mut sys, 1.0).unwrap();
    let newton = report.newton.as_ref().unwrap();
    assert!(!report.converged);
    assert_eq!(newton.termination, Termination::MaxIterations);
    assert!(newton.final_energy < newton.initial_energy);
    // The state moved to the accepted iterate and is admissible.
    assert!(sys.potential_energy().is_finite());
    assert!(sys.potential_energy() != e0);
    assert!(sys.positions().iter().all(|v| v.is_finite()));
}

#[test]
fn invalid_time_step_and_state_are_typed_errors() {
    let mut sys = block(1e5);
    let mut euler = ImplicitEuler::default();
    assert!(matches!(
        euler.step(&mut sys, 0.0),
        Err(ergon::Error::InvalidParameter { name: "h", .. })
    ));
    assert!(euler.step(&mut sys, f64::NAN).is_err());
    // An inverted starting state (mirrored: every tet has J < 0) with zero
    // velocity, so x̂ = x_n is inadmissible too.
    for x in sys.positions_mut().iter_mut().step_by(3) {
        *x = -*x;
    }
    let before = sys.positions().to_vec();
    assert!(matches!(
        euler.step(&mut sys, 0.01),
        Err(ergon::Error::Inadmissible(_))
    ));
    assert_eq!(sys.positions(), &before[..]);
    sys.positions_mut()[0] = f64::NAN;
    assert!(matches!(
        euler.step(&mut sys, 0.01),
        Err(ergon::Error::NonFinite(_))
    ));
}

#[test]
fn nested_dissection_is_a_permutation_and_cholesky_orderings_agree() {
    use ergon::linear_solver::{FillOrdering, nested_dissection};
    // Two disconnected 1D chains of 300 nodes plus an isolated node.
    let n = 601;
    let mut t = Vec::new();
    for i in 0..n {
        t.push(Triplet::new(i, i, 3.0));
        if i + 1 < n && i != 299 && i + 1 != 600 {
            t.push(Triplet::new(i, i + 1, -1.0));
            t.push(Triplet::new(i + 1, i, -1.0));
        }
    }
    let a = SparseColMat::<usize, f64>::try_new_from_triplets(n, n, &t).unwrap();
    let s = a.symbolic();
    let order = nested_dissection(n, s.col_ptr(), s.row_idx());
    let mut seen = vec![false; n];
    for &v in &order {
        assert!(!seen[v]);
        seen[v] = true;
    }
    assert!(seen.iter().all(|&b| b));
    // Both orderings solve the same system.
    let b: Vec<f64> = (0..n).map(|i| (i as f64).cos()).collect();
    let (mut x1, mut x2) = (vec![0.0; n], vec![0.0; n]);
    let mut nd = Cholesky::new();
    nd.ordering = FillOrdering::NestedDissection;
    nd.solve(a.as_ref(), &b, &mut x1).unwrap();
    let mut amd = Cholesky::new();
    amd.ordering = FillOrdering::Amd;
    amd.solve(a.as_ref(), &b, &mut x2).unwrap();
    let diff = x1
        .iter()
        .zip(&x2)
        .fold(0.0f64, |m, (p, q)| m.max((p - q).abs()));
    assert!(diff < 1e-12, "{diff}");
    assert!(residual(&a, &x1, &b) < 1e-12);
}

/// The chain of tests/data/spring_chain_reference.py: 5 vertices, vertex 0
/// pinned 30 m up (a large gravitational energy: the last Newton steps'
/// energy changes fall below its rounding error), springs k = 40, l = 1.
fn reference_chain() -> System {
    let masses = [1.0, 0.7, 1.3, 0.9, 1.1];
    let start = [
        Vector3::new(0.0, 0.0, 30.0),
        Vector3::new(1.1, 0.2, 30.0),
        Vector3::new(1.6, 1.1, 30.3),
        Vector3::new(2.5, 1.4, 29.8),
        Vector3::new(3.2, 2.3, 30.1),
    ];
    let mut sys = System::new();
    sys.add_vertices(&start).unwrap();
    for (v, &m) in masses.iter().enumerate() {
        sys.set_mass(v, m).unwrap();
    }
    sys.fix_vertex(0).unwrap();
    sys.set_gravity(Vector3::new(0.0, 0.0, -9.81)).unwrap();
    let pairs: Vec<[usize; 2]> = (0..4).map(|a| [a, a + 1]).collect();
    let springs = pairs
        .iter()
        .map(|&[a, b]| {
            Spring::new(&[start[a], start[b]])
                .unwrap()
                .with_rest_length(1.0)
                .unwrap()
                .with_stiffness(40.0)
                .unwrap()
        })
        .collect();
    sys.add_elements("springs", pairs, springs).unwrap();
    sys
}

#[test]
fn tight_tolerance_matches_a_60_digit_reference_trajectory() {
    // Reference: tests/data/spring_chain_reference.py (mpmath, 60 digits,
    // its own hand-derived forces and Jacobian), 25 steps of h = 1/50.
    let reference: Vec<Vec<f64>> = include_str!("../data/spring_chain_reference.txt")
        .lines()
        .map(|l| {
            l.split_whitespace()
                .skip(1)
                .map(|t| t.parse().unwrap())
                .collect()
        })
        .collect();
    assert_eq!(reference.len(), 25);
    let mut sys = reference_chain();
    let mut euler = ImplicitEuler::with_settings(NewtonSettings {
        tolerance: 1e-12,
        projection: Projection::None,
        ..Default::default()
    });
    let rel = |a: &[f64], b: &[f64]| {
        let d: f64 = a.iter().zip(b).map(|(x, y)| (x - y) * (x - y)).sum();
        let n: f64 = b.iter().map(|y| y * y).sum();
        (d / n).sqrt()
    };
    let (mut worst_x, mut worst_v) = (0.0f64, 0.0f64);
    for (n, row) in reference.iter().enumerate() {
        let report = euler.step(&mut sys, 1.0 / 50.0).unwrap();
        let newton = report.newton.as_ref().unwrap();
        assert_eq!(
            newton.termination,
            Termination::Converged,
            "step {n}: {newton}"
        );
        let x = &sys.positions()[3..];
        let v = &sys.velocities()[3..];
        let (ex, ev) = (rel(x, &row[..12]), rel(v, &row[12..]));
        worst_x = worst_x.max(ex);
        worst_v = worst_v.max(ev);
        assert!(
            ex <= 1e-10 && ev <= 1e-10,
            "step {n}: x {ex:.2e}, v {ev:.2e}\n{newton}"
        );
    }
    eprintln!("worst relative error over 25 steps: x {worst_x:.2e}, v {worst_v:.2e}");
}

#[test]
fn an_unreachable_tolerance_reports_a_stall_with_its_residual() {
    // ‖d‖∞/h ≤ 1e-30 is below what f64 can resolve at |x| ≈ 1: the solve
    // must say that it stalled at round-off, with the residual it reached.
    let mut sys = reference_chain();
    let mut euler = ImplicitEuler::with_settings(NewtonSettings {
        tolerance: 1e-30,
        projection: Projection::None,
        ..Default::default()
    });
    let report = euler.step(&mut sys, 1.0 / 50.0).unwrap();
    let newton = report.newton.as_ref().unwrap();
    assert_eq!(newton.termination, Termination::RoundOff, "{newton}");
    assert!(!newton.converged && !report.converged);
    // The achieved residual: finite, above the tolerance asked, and at
    // round-off level (‖d‖∞/h of a few ulps of x over h).
    let r = newton.residual;
    assert!(
        r.is_finite() && r > 1e-30 && r < 1e-10,
        "residual {r}: {newton}"
    );
    assert!(newton.iterations.len() < 50, "{newton}");
}

#[test]
fn block_jacobi_pcg_reaches_its_tolerance_on_a_stiff_soft_mesh() {
    // Half the tets 10⁴ times stiffer than the others, quasi-static-like
    // (a tiny mass term): the Hessian's condition number is far beyond a
    // homogeneous mesh's. The TRUE residual ‖b − Ax‖/‖b‖ is checked, not
    // CG's recurrence.
    let mesh = tet_box([8, 3, 3], Vector3::new(2.0, 0.75, 0.75));
    let mut sys = System::new();
    sys.add_vertices(&mesh.vertices).unwrap();
    let (stiff, soft): (Vec<[usize; 4]>, Vec<[usize; 4]>) = mesh
        .tets
        .iter()
        .partition(|t| t.iter().map(|&v| mesh.vertices[v].x).sum::<f64>() / 4.0 < 1.0);
    let material = |e: f64| NeoHookean::new(Lame::from_young_poisson(e, 0.4).unwrap());
    sys.add_tets("stiff", &stiff, material(1e8), 1000.0)
        .unwrap();
    sys.add_tets("soft", &soft, material(1e4), 1000.0).unwrap();
    for v in 0..sys.num_vertices() {
        if sys.position(v).x == 0.0 {
            sys.fix_vertex(v).unwrap();
        }
        let p = deform(&sys.position(v), 0.3);
        sys.positions_mut()[3 * v..3 * v + 3].copy_from_slice(p.as_slice());
    }
    let mut asm = ergon::assembly::Assembly::new(&sys).unwrap();
    let x = sys.positions().to_vec();
    let mut g = vec![0.0; sys.num_dofs()];
    asm.gradient_hessian(&sys, &x, &mut g, Projection::Abs)
        .unwrap();
    asm.add_diagonal(|d| sys.masses()[d / 3]);
    let a = asm.hessian();
    let b: Vec<f64> = asm.free_dofs().iter().map(|&d| -g[d]).collect();
    let b_norm = b.iter().map(|v| v * v).sum::<f64>().sqrt();
    let true_residual = |x: &[f64]| {
        let mut ax = vec![0.0; x.len()];
        ergon::linear_solver::symmetric_mat_vec(a, x, &mut ax);
        ax.iter()
            .zip(&b)
            .map(|(p, q)| (q - p) * (q - p))
            .sum::<f64>()
            .sqrt()
            / b_norm
    };
    let mut iterations = Vec::new();
    for preconditioner in [Preconditioner::BlockJacobi, Preconditioner::Jacobi] {
        let mut pcg = Pcg::new(1e-8, 20_000);
        pcg.preconditioner = preconditioner;
        let mut x = vec![0.0; b.len()];
        let info = pcg.solve(a, &b, &mut x).unwrap();
        assert!(info.converged, "{preconditioner:?}: {info:?}");
        let r = true_residual(&x);
        assert!(
            r <= 1e-8,
            "{preconditioner:?}: true residual {r:.3e}, {info:?}"
        );
        iterations.push(info.iterations);
    }
    // The 3×3 blocks pay: fewer iterations than point Jacobi.
    assert!(iterations[0] < iterations[1], "{iterations:?}");
}

#[test]
fn projection_on_demand_reaches_the_projected_newton_solution() {
    // One implicit step of a deformed Neo-Hookean block, released: the
    // default policy (exact Hessian while positive definite) and projected
    // Newton minimize the same incremental potential, so they end at the
    // same positions (to the tolerance), with either linear solver; the
    // default takes no more iterations here.
    let solvers = || {
        [
            Box::new(Cholesky::new()) as Box<dyn LinearSolver>,
            Box::new(Pcg::new(1e-12, 10_000)),
        ]
    };
    for (a, b) in solvers().into_iter().zip(solvers()) {
        let mut end = Vec::new();
        let mut counts = Vec::new();
        for (policy, solver) in [
            (ProjectionPolicy::WhenIndefinite, a),
            (ProjectionPolicy::Always, b),
        ] {
            let mut sys = block(1e5);
            for v in 0..sys.num_vertices() {
                let p = deform(&sys.position(v), 1.3);
                sys.positions_mut()[3 * v..3 * v + 3].copy_from_slice(p.as_slice());
            }
            sys.fix_vertex(0).unwrap();
            let settings = NewtonSettings {
                tolerance: 1e-10,
                projection_policy: policy,
                max_iterations: 100,
                ..Default::default()
            };
            let mut euler = ImplicitEuler::new(Newton::with_solver(settings, solver));
            let report = euler.step(&mut sys, 1.0 / 60.0).unwrap();
            let newton = report.newton.unwrap();
            assert!(newton.converged, "{policy:?}: {newton}");
            if policy == ProjectionPolicy::Always {
                assert!(newton.iterations.iter().all(|it| it.projected));
            }
            counts.push(newton.num_iterations());
            end.push(sys.positions().to_vec());
        }
        let diff = end[0]
            .iter()
            .zip(&end[1])
            .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
        // StepNorm 1e-10 on velocities: positions agree to ~h · 1e-10.
        assert!(diff < 1e-9, "positions differ by {diff:e}");
        assert!(counts[0] <= counts[1], "iterations {counts:?}");
    }
}
