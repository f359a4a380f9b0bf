//! IPC contact stages on issue 15's anchor scene, against IPC Toolkit 1.6.1
//! (the issue has ipctk's figures, 1 thread):
//!
//! a 4,800-triangle box surface (`tet_box([20; 3])` of a unit cube, its
//! boundary: 6 × 20² × 2 triangles) 10⁻³ above a 5,000-triangle plane
//! (`tri_grid([50, 50])`, 2 × 2, centred under the box), d̂ = 10⁻², every
//! DOF free. Timed, each as the solver calls it, on 1 thread (as the
//! anchors):
//!
//! - `broad_narrow`: [`IpcContact::active`] (spatial-hash broad phase over
//!   boxes grown by d̂/2, then exact distances, pairs closer than d̂);
//! - `barrier_value` / `barrier_gradient`: [`IpcContact::energy_over`] and
//!   [`IpcContact::gradients`] over the active pairs;
//! - `hessian_psd_assembled`: what `ContactPotential::gradient_hessian`
//!   does per Newton iteration: every active pair's gradient and
//!   PSD-projected (`Abs`) Hessian ([`IpcContact::blocks`]) merged into the
//!   global sparse Hessian ([`ContactHessian::assemble`], value refill, base
//!   = the diagonal mass matrix over all 3n DOFs);
//!   `hessian_psd_new_pattern`: the same with the merged pattern and slot
//!   map rebuilt (the cost when the coupled vertex pairs change);
//! - `ccd_candidates`: additive CCD (the contact's settings) over the
//!   precomputed swept candidates of the box moving down by 2·10⁻³ (it would
//!   hit the plane at t = 1/2); `ccd_full_step`: the whole collision-free
//!   step bound [`IpcContact::max_step`] (swept broad phase + CCD), what
//!   Newton's line search calls;
//! - `stack_step_contact` / `stack_step_no_contact`: one implicit Euler step
//!   (h = 10⁻²) of the `contact_stack` example's three blocks, placed at
//!   rest in contact (gaps d̂/2, ground barrier active), with
//!   [`ContactEuler`] and with plain [`ImplicitEuler`] (no IPC, same Newton
//!   settings) from the same state.
//!
//! `cargo bench --bench contact -- --warm-up-time 1 --measurement-time 3`
//! (the stage counts are printed first; divide the times by them for
//! per-collision and per-candidate figures, as BENCHMARKS.md does).

use criterion::{Criterion, black_box, criterion_group, criterion_main};
use ergon::System;
use ergon::contact::collisions::{max_step_over, swept_candidates};
use ergon::contact::hessian::ContactHessian;
use ergon::contact::{ContactEuler, ContactSurface, IpcContact};
use ergon::energies::{HalfSpaceBarrier, NeoHookean};
use ergon::implicit_euler::ImplicitEuler;
use ergon::integrator::Integrator;
use ergon::mesh::{TetMesh, tet_box, tri_grid};
use ergon::newton::{Newton, NewtonSettings};
use ergon::prelude::*;
use faer::sparse::{SparseColMat, SymbolicSparseColMat};

const D_HAT: f64 = 1e-2;

/// The anchor scene: flat positions and the contact surface (box then
/// plane; the box's interior vertices are in `x` but not on the surface).
fn anchor_scene() -> (Vec<f64>, ContactSurface, usize) {
    let cube = tet_box([20, 20, 20], Vector3::repeat(1.0));
    let plane = tri_grid([50, 50], Vector2::new(2.0, 2.0));
    let mut x = Vec::new();
    for p in &cube.vertices {
        let q = p + Vector3::new(0.5, 0.5, 1e-3);
        x.extend_from_slice(q.as_slice());
    }
    let offset = cube.vertices.len();
    for p in &plane.vertices {
        x.extend_from_slice(p.as_slice());
    }
    let mut surface = ContactSurface::from_tet_mesh(&cube, 0);
    let plane_tris: Vec<[usize; 3]> = plane
        .triangles
        .iter()
        .map(|t| t.map(|v| v + offset))
        .collect();
    surface.add_triangles(&plane_tris).expect("plane triangles");
    (x, surface, offset)
}

/// The diagonal matrix over `n` DOFs (a stand-in for the mass matrix the
/// incremental potential contributes).
fn diagonal(n: usize) -> SparseColMat<usize, f64> {
    let symbolic =
        SymbolicSparseColMat::new_checked(n, n, (0..=n).collect(), None, (0..n).collect());
    SparseColMat::new(symbolic, vec![1.0; n])
}

fn stages(c: &mut Criterion) {
    // 1 thread, as the anchors (the global pool: criterion's state cannot
    // move into a scoped one).
    rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build_global()
        .expect("the bench sets the global pool first");
    let (x, surface, box_vertices) = anchor_scene();
    let contact = IpcContact::new(surface.clone(), &x, D_HAT).expect("contact");
    let active = contact.active(&x);
    let candidates = ergon::contact::collisions::proximity_candidates(contact.surface(), &x, D_HAT);
    let mut dx = vec![0.0; x.len()];
    for v in 0..box_vertices {
        dx[3 * v + 2] = -2e-3;
    }
    let swept = swept_candidates(contact.surface(), &x, &dx);
    let step = contact.max_step(&x, &dx);
    println!(
        "anchor scene: {} triangles ({} box + {} plane), {} edges, {} vertices; \
         proximity candidates {} (PT {}, EE {}); active pairs {} (PT {}, EE {}); \
         swept candidates {}; collision-free step {step:.4} (exact TOI 0.5)",
        surface.triangles().len(),
        ContactSurface::from_tet_mesh(&tet_box([20, 20, 20], Vector3::repeat(1.0)), 0)
            .triangles()
            .len(),
        5000,
        surface.edges().len(),
        surface.vertices().len(),
        candidates.len(),
        candidates.point_triangle.len(),
        candidates.edge_edge.len(),
        active.len(),
        active.point_triangle.len(),
        active.edge_edge.len(),
        swept.len(),
    );
    let mut contact = contact;
    contact.set_stiffness(1e4).expect("κ");

    let n = x.len();
    let base = diagonal(n);
    let free: Vec<usize> = (0..n).collect();
    let reduced = free.clone();
    let (mut grads, mut hess) = (Vec::new(), Vec::new());
    let mut merged = ContactHessian::new();

    let mut g = c.benchmark_group("contact");
    g.bench_function("broad_narrow", |b| b.iter(|| contact.active(black_box(&x))));
    g.bench_function("barrier_value", |b| {
        b.iter(|| contact.energy_over(black_box(&active), &x))
    });
    g.bench_function("barrier_gradient", |b| {
        b.iter(|| contact.gradients(black_box(&active), &x, &mut grads))
    });
    g.bench_function("hessian_psd_assembled", |b| {
        b.iter(|| {
            contact.blocks(&active, &x, Projection::Abs, &mut grads, &mut hess);
            let h = merged.assemble(base.as_ref(), &free, &reduced, &active, &hess);
            black_box(h.val()[0])
        })
    });
    g.bench_function("hessian_psd_new_pattern", |b| {
        b.iter(|| {
            let mut fresh = ContactHessian::new();
            contact.blocks(&active, &x, Projection::Abs, &mut grads, &mut hess);
            let h = fresh.assemble(base.as_ref(), &free, &reduced, &active, &hess);
            black_box(h.val()[0])
        })
    });
    g.bench_function("ccd_candidates", |b| {
        b.iter(|| max_step_over(black_box(&swept), &x, &dx, &contact.ccd))
    });
    g.bench_function("ccd_full_step", |b| {
        b.iter(|| contact.max_step(black_box(&x), &dx))
    });
    g.finish();
    stack_steps(c);
}

/// The `contact_stack` example's blocks, at rest in contact.
fn stack_scene() -> (System, IpcContact, NewtonSettings) {
    let d_hat = 2e-3;
    let mut mesh = TetMesh::default();
    for (k, shift) in [0.0, 0.05, -0.04].iter().enumerate() {
        let mut block = tet_box([3, 3, 3], Vector3::new(0.2, 0.2, 0.2));
        let offset = mesh.vertices.len();
        let z = 0.5 * d_hat + k as f64 * (0.2 + 0.5 * d_hat);
        for p in &mut block.vertices {
            *p += Vector3::new(shift - 0.1, -0.1 + 0.3 * shift, z);
        }
        mesh.vertices.extend(block.vertices);
        mesh.tets
            .extend(block.tets.iter().map(|t| t.map(|v| v + offset)));
    }
    let material = NeoHookean::new(Lame::from_young_poisson(1e5, 0.4).expect("lamé"));
    let mut sys = System::new();
    let body = sys
        .add_tet_mesh("blocks", &mesh, material, 500.0)
        .expect("mesh");
    sys.set_gravity(Vector3::new(0.0, 0.0, -9.81))
        .expect("gravity");
    let ground = HalfSpaceBarrier::new(Vector3::z(), 0.0, d_hat)
        .and_then(|g| g.with_stiffness(1e3))
        .expect("ground");
    let vertices: Vec<[usize; 1]> = body.clone().map(|v| [v]).collect();
    sys.add_elements("ground", vertices.clone(), vec![ground; vertices.len()])
        .expect("ground");
    let surface = ContactSurface::from_tet_mesh(&mesh, body.start);
    let contact = IpcContact::new(surface, sys.positions(), d_hat).expect("contact");
    let settings = NewtonSettings {
        tolerance: 1e-4,
        max_iterations: 100,
        ..NewtonSettings::default()
    };
    (sys, contact, settings)
}

fn stack_steps(c: &mut Criterion) {
    let h = 0.01;
    let (mut sys, contact, settings) = stack_scene();
    let (x0, v0) = (sys.positions().to_vec(), sys.velocities().to_vec());
    let restore = |sys: &mut System| {
        let (x, v) = sys.state_mut();
        x.copy_from_slice(&x0);
        v.copy_from_slice(&v0);
        sys.set_time(0.0);
    };
    let mut with = ContactEuler::new(contact, settings);
    let mut without = ImplicitEuler::new(Newton::new(settings));
    let rc = with.step(&mut sys, h).expect("contact step");
    restore(&mut sys);
    let rn = without.step(&mut sys, h).expect("plain step");
    restore(&mut sys);
    let iterations =
        |r: &ergon::report::StepReport| r.newton.as_ref().map_or(0, |n| n.iterations.len());
    println!(
        "contact_stack step: with contact {} Newton iterations ({} active pairs, κ = {:.3e}), \
         without {} iterations",
        iterations(&rc),
        with.info.active_pairs,
        with.info.stiffness,
        iterations(&rn)
    );
    let mut g = c.benchmark_group("contact");
    g.bench_function("stack_step_contact", |b| {
        b.iter(|| {
            restore(&mut sys);
            with.step(&mut sys, h).expect("step")
        })
    });
    g.bench_function("stack_step_no_contact", |b| {
        b.iter(|| {
            restore(&mut sys);
            without.step(&mut sys, h).expect("step")
        })
    });
    g.finish();
}

criterion_group!(benches, stages);
criterion_main!(benches);
