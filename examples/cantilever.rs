//! A corotated cantilever clamped at x = 0 sagging under gravity: the
//! quasi-static tip deflection against Euler–Bernoulli δ = qL⁴/(8EI)
//! (q = ρgA, I = bh³/12), then implicit Euler from rest (the sag
//! oscillates about the static shape, damped by the scheme).
//!
//! `cargo run --release --example cantilever` writes out/cantilever/:
//! frame_*.vtu, frame.pvd, surface_*.obj, snapshot_*.png and tip.png.

mod common;

use common::{Args, TetFrames, plot::plot_series, progress};
use ergon::energies::Corotated;
use ergon::implicit_euler::ImplicitEuler;
use ergon::integrator::Integrator;
use ergon::linear_solver::Cholesky;
use ergon::mesh::{TetMesh, tet_box};
use ergon::newton::{Newton, NewtonSettings};
use ergon::prelude::*;
use ergon::quasi_static::QuasiStatic;
use ergon::{Projection, System};
use std::path::Path;

// Beam L × b × h = 10 × 1 × 1 m, E = 5·10⁸ Pa, ν = 0 (so the solid bends
// like the beam), ρ = 1000 kg/m³: δ = 1.5 ρ g L⁴/(E h²) ≈ 0.29 m = 2.9 % L.
const L: f64 = 10.0;
const B: f64 = 1.0;
const H: f64 = 1.0;
const YOUNG: f64 = 5e8;
const RHO: f64 = 1000.0;
const G: f64 = 9.81;
/// Cubes through the thickness (linear tets lock in bending: the measured
/// ratio is ≈ 0.83 at 4, see tests/suite/quasi_static.rs).
const K: usize = 4;

/// The clamped beam (lifted to z = 1 for the pictures) and its tip vertices.
fn beam(material: Corotated) -> Result<(System, TetMesh, Vec<usize>)> {
    let mut mesh = tet_box([10 * K, K, K], Vector3::new(L, B, H));
    for p in &mut mesh.vertices {
        p.z += 1.0;
    }
    let mut sys = System::new();
    sys.add_tet_mesh("beam", &mesh, material, RHO)?;
    sys.set_gravity(Vector3::new(0.0, 0.0, -G))?;
    let mut tip = Vec::new();
    for (v, p) in mesh.vertices.iter().enumerate() {
        if p.x == 0.0 {
            sys.fix_vertex(v)?;
        }
        if p.x == L {
            tip.push(v);
        }
    }
    Ok((sys, mesh, tip))
}

/// Mean downward displacement of the x = L face.
fn tip_deflection(sys: &System, mesh: &TetMesh, tip: &[usize]) -> f64 {
    tip.iter()
        .map(|&v| mesh.vertices[v].z - sys.position(v).z)
        .sum::<f64>()
        / tip.len() as f64
}

fn main() -> Result<()> {
    let (args, out) = Args::parse_for("cantilever");
    run(&args, &out)
}

/// The scene, with the command line's options, writing into `out`.
fn run(args: &Args, out: &Path) -> Result<()> {
    let (frames, h) = (args.frames.unwrap_or(120), args.h.unwrap_or(1.0 / 60.0));
    let material = Corotated::new(Lame::from_young_poisson(YOUNG, 0.0)?);
    let exact = RHO * G * B * H * L.powi(4) / (8.0 * YOUNG * B * H.powi(3) / 12.0);

    // Static equilibrium. The linear solver is picked explicitly here:
    // without inertia a slender beam's stiffness matrix is ill-conditioned
    // (bending), which a direct solve ignores and CG pays for in iterations,
    // so Cholesky at any size (the default, `Auto`, would switch to PCG for
    // large meshes; `Pcg::inexact_newton()` is the iterative choice).
    let (mut sys, mesh, tip) = beam(material)?;
    let settings = NewtonSettings {
        tolerance: 1e-10,
        projection: Projection::None,
        ..Default::default()
    };
    let mut solver = QuasiStatic::new(Newton::with_solver(settings, Box::new(Cholesky::new())));
    let report = solver.solve(&mut sys)?;
    let static_tip = tip_deflection(&sys, &mesh, &tip);
    println!(
        "{} tets, quasi-static ({}converged): tip deflection {static_tip:.5} m, \
         Euler–Bernoulli {exact:.5} m, ratio {:.3}",
        mesh.tets.len(),
        if report.converged { "" } else { "NOT " },
        static_tip / exact
    );

    // Dynamics from rest.
    let (mut sys, _, _) = beam(material)?;
    let mut integrator = ImplicitEuler::default();
    let mut output = TetFrames::new(out, &mesh, material, 0)?;
    output.write(&sys, 0, true)?;
    let (mut deflection, mut reference) = (vec![(0.0, 0.0)], vec![(0.0, static_tip)]);
    let bar = progress(frames, args.quiet);
    for k in 1..=frames {
        let report = integrator.step(&mut sys, h)?;
        if !report.converged {
            log::warn!("frame {k}: Newton did not converge\n{report}");
        }
        let d = tip_deflection(&sys, &mesh, &tip);
        deflection.push((sys.time(), d));
        reference.push((sys.time(), static_tip));
        output.write(&sys, k, k % 10 == 0 || k == frames)?;
        bar.set_message(format!("tip {d:.4} m"));
        bar.inc(1);
    }
    bar.finish();
    let (lo, hi) = deflection
        .iter()
        .skip(1)
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| {
            (a.min(p.1), b.max(p.1))
        });
    println!(
        "implicit Euler h = {h:.4}, {frames} steps: tip deflection in [{lo:.5}, {hi:.5}] m, \
         final {:.5} m (static {static_tip:.5} m); frames in {}",
        deflection.last().map_or(0.0, |p| p.1),
        out.display()
    );
    plot_series(
        &out.join("tip.png"),
        "cantilever: tip deflection [m]",
        "t [s]",
        &[
            ("implicit Euler from rest", deflection),
            ("quasi-static", reference),
        ],
    )
    .map_err(Error::InvalidInput)?;
    Ok(())
}

/// The short mode (2 frames, no progress bar, output in a temporary folder),
/// run by `cargo test --all-targets` (CI: the README's test command).
#[test]
fn short_mode() -> Result<()> {
    common::run_short("cantilever", run)
}
