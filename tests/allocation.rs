//! No heap allocation per Newton iteration after the first: a counting
//! global allocator around repeated assemblies, linear solves and whole
//! implicit Euler steps. (One test per binary, so no other test allocates
//! concurrently.)

use ergon::assembly::Assembly;
use ergon::energies::NeoHookean;
use ergon::implicit_euler::ImplicitEuler;
use ergon::integrator::Integrator;
use ergon::linear_solver::{Cholesky, LinearSolver, Pcg};
use ergon::mesh::tet_box;
use ergon::newton::NewtonSettings;
use ergon::prelude::*;
use ergon::{Projection, System};
#[path = "common/counting_alloc.rs"]
mod counting_alloc;
use counting_alloc::{ALLOCATIONS, COUNTED};
use std::sync::atomic::Ordering;

fn count<R>(f: impl FnOnce() -> R) -> (usize, R) {
    let before = ALLOCATIONS.load(Ordering::SeqCst);
    let r = f();
    (ALLOCATIONS.load(Ordering::SeqCst) - before, r)
}

#[test]
fn no_allocation_per_newton_iteration_after_the_first() {
    // Everything runs inside a 2-thread rayon pool whose threads are the only
    // ones counted: parallel calls made from outside a pool are injected
    // through rayon's queue, which allocates a block every 63 injections
    // (rayon's bookkeeping, not ergon's), and the test harness allocates on
    // its own thread.
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(2)
        .start_handler(|_| COUNTED.with(|c| c.set(true)))
        .build()
        .unwrap();
    // Each rayon thread registers once with crossbeam's epoch GC on its
    // first steal (one allocation per thread, ever): warm the pool up.
    for _ in 0..20 {
        pool.broadcast(|_| {
            use rayon::prelude::*;
            (0..10_000).into_par_iter().for_each(|i| {
                std::hint::black_box(i);
            });
        });
    }
    pool.install(body);
}

fn body() {
    let mut sys = System::new();
    let mesh = tet_box([4, 3, 3], Vector3::new(1.0, 0.8, 0.8));
    let lame = Lame::from_young_poisson(1e5, 0.4).unwrap();
    sys.add_tet_mesh("tets", &mesh, NeoHookean::new(lame), 1000.0)
        .unwrap();
    sys.fix_vertex(0).unwrap();
    sys.set_gravity(Vector3::new(0.0, 0.0, -9.81)).unwrap();
    for v in 0..sys.num_vertices() {
        let p = sys.position(v);
        let q = Vector3::new(p.x * 1.1, p.y + 0.05 * (2.0 * p.x).sin(), p.z * 0.9);
        sys.positions_mut()[3 * v..3 * v + 3].copy_from_slice(q.as_slice());
    }
    let x = sys.positions().to_vec();
    let mut g = vec![0.0; sys.num_dofs()];

    // Assembly: the first Hessian request builds the pattern; later ones
    // only refill values.
    let mut asm = Assembly::new(&sys).unwrap();
    asm.gradient_hessian(&sys, &x, &mut g, Projection::Abs)
        .unwrap();
    for p in [Projection::Abs, Projection::Clamp(0.0), Projection::None] {
        for _ in 0..3 {
            let (n, r) = count(|| asm.gradient_hessian(&sys, &x, &mut g, p));
            r.unwrap();
            assert_eq!(n, 0, "gradient_hessian({p:?}) allocated {n} times");
        }
    }
    let (n, _) = count(|| asm.gradient(&sys, &x, &mut g));
    assert_eq!(n, 0, "gradient allocated {n} times");
    let (n, _) = count(|| sys.energy(&x));
    assert_eq!(n, 0, "energy allocated {n} times");

    // Linear solvers: symbolic analysis and workspaces on the first solve.
    let m = asm.free_dofs().len();
    asm.add_diagonal(|_| 1e3);
    let rhs: Vec<f64> = (0..m).map(|i| (i as f64).sin()).collect();
    let mut d = vec![0.0; m];
    let mut chol = Cholesky::new();
    chol.solve(asm.hessian(), &rhs, &mut d).unwrap();
    let (n, r) = count(|| chol.solve(asm.hessian(), &rhs, &mut d));
    r.unwrap();
    assert_eq!(n, 0, "Cholesky refactor + solve allocated {n} times");
    let mut pcg = Pcg::default();
    pcg.solve(asm.hessian(), &rhs, &mut d).unwrap();
    let (n, r) = count(|| pcg.solve(asm.hessian(), &rhs, &mut d));
    r.unwrap();
    assert_eq!(n, 0, "PCG allocated {n} times");

    // Whole implicit Euler steps: after the first, the only allocation is
    // the report's iteration list (one Vec per step, whatever the number of
    // Newton iterations).
    let mut euler = ImplicitEuler::with_settings(NewtonSettings {
        tolerance: 1e-9,
        ..Default::default()
    });
    euler.step(&mut sys, 0.01).unwrap();
    for _ in 0..3 {
        let (n, r) = count(|| euler.step(&mut sys, 0.01));
        let r = r.unwrap();
        let iterations = r.newton.as_ref().unwrap().num_iterations();
        assert!(iterations >= 2, "{r}");
        assert!(
            n <= 1,
            "a step with {iterations} Newton iterations allocated {n} times"
        );
    }
}
