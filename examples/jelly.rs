//! A Neo-Hookean jelly cube dropped onto the ground (an IPC-style log
//! barrier), variational implicit Euler at h = 1/60 s.
//!
//! `cargo run --release --example jelly` writes out/jelly/: frame_*.vtu and
//! frame.pvd (open in ParaView), surface_*.obj (Blender), snapshot_*.png and
//! energy.png.

mod common;

use common::{Args, TetFrames, plot::plot_series, progress};
use ergon::System;
use ergon::energies::{HalfSpaceBarrier, NeoHookean};
use ergon::implicit_euler::ImplicitEuler;
use ergon::integrator::Integrator;
use ergon::mesh::tet_box;
use ergon::prelude::*;
use std::path::Path;

fn main() -> Result<()> {
    let (args, out) = Args::parse_for("jelly");
    run(&args, &out)
}

/// The scene, with the command line's options, writing into `out`.
fn run(args: &Args, out: &Path) -> Result<()> {
    let (frames, h) = (args.frames.unwrap_or(90), args.h.unwrap_or(1.0 / 60.0));

    // Discretize: a 0.5 m cube of 6 × 6 × 6 × 6 tets, 0.4 m above the ground.
    let mut mesh = tet_box([6, 6, 6], Vector3::new(0.5, 0.5, 0.5));
    for p in &mut mesh.vertices {
        *p += Vector3::new(-0.25, -0.25, 0.4);
    }
    let material = NeoHookean::new(Lame::from_young_poisson(2e4, 0.4)?);
    let mut sys = System::new();
    let body = sys.add_tet_mesh("jelly", &mesh, material, 1000.0)?;
    sys.set_gravity(Vector3::new(0.0, 0.0, -9.81))?;
    for v in body.clone() {
        sys.set_velocity(v, Vector3::new(0.0, 0.0, -1.0))?;
    }
    // Contact: every vertex against the ground z ≥ 0.
    let ground = HalfSpaceBarrier::new(Vector3::z(), 0.0, 0.02)?.with_stiffness(1e4)?;
    let vertices: Vec<[usize; 1]> = body.clone().map(|v| [v]).collect();
    let barriers = vec![ground; vertices.len()];
    sys.add_elements("ground", vertices, barriers)?;

    let mut integrator = ImplicitEuler::default();
    let mut output = TetFrames::new(out, &mesh, material, body.start)?;
    output.write(&sys, 0, true)?;
    let (mut energy, mut newton) = (Vec::new(), Vec::new());
    let bar = progress(frames, args.quiet);
    for k in 1..=frames {
        let report = integrator.step(&mut sys, h)?;
        let iterations = report.newton.as_ref().map_or(0, |n| n.iterations.len());
        if !report.converged {
            log::warn!("frame {k}: Newton did not converge\n{report}");
        }
        let e = sys.kinetic_energy() + sys.potential_energy();
        energy.push((sys.time(), e));
        newton.push((sys.time(), iterations as f64));
        output.write(&sys, k, k % 15 == 0 || k == frames)?;
        bar.set_message(format!(
            "{iterations} Newton its, lowest z {:.4}",
            lowest(&sys)
        ));
        bar.inc(1);
    }
    bar.finish();
    plot_series(
        &out.join("energy.png"),
        "jelly: total energy [J]",
        "t [s]",
        &[("kinetic + potential", energy)],
    )
    .map_err(Error::InvalidInput)?;
    plot_series(
        &out.join("newton.png"),
        "jelly: Newton iterations per step",
        "t [s]",
        &[("iterations", newton)],
    )
    .map_err(Error::InvalidInput)?;
    println!(
        "{frames} frames in {} (lowest point z = {:.4} m, never below 0)",
        out.display(),
        lowest(&sys)
    );
    Ok(())
}

fn lowest(sys: &System) -> f64 {
    (0..sys.num_vertices())
        .map(|v| sys.position(v).z)
        .fold(f64::INFINITY, f64::min)
}

/// The short mode (2 frames, no progress bar, output in a temporary folder),
/// run by `cargo test --all-targets` (CI: the README's test command).
#[test]
fn short_mode() -> Result<()> {
    common::run_short("jelly", run)
}
