//! Three Neo-Hookean blocks dropped on each other and on the ground: IPC
//! contact between the bodies (barriers on point–triangle and edge–edge
//! distances, additive CCD in every line search) and the ground barrier,
//! implicit Euler at h = 1/100 s.
//!
//! `cargo run --release --example contact_stack` writes out/contact_stack/:
//! frame_*.vtu and frame.pvd (ParaView), surface_*.obj, snapshot_*.png and
//! gap.png (the smallest distance between surfaces over time, always > 0).

mod common;

use common::{Args, TetFrames, plot::plot_series, progress};
use ergon::System;
use ergon::contact::{ContactEuler, ContactSurface, IpcContact};
use ergon::energies::{HalfSpaceBarrier, NeoHookean};
use ergon::integrator::Integrator;
use ergon::mesh::{TetMesh, tet_box};
use ergon::newton::NewtonSettings;
use ergon::prelude::*;
use std::path::Path;

fn main() -> Result<()> {
    let (args, out) = Args::parse_for("contact_stack");
    run(&args, &out)
}

/// The scene, with the command line's options, writing into `out`.
fn run(args: &Args, out: &Path) -> Result<()> {
    let (frames, h) = (args.frames.unwrap_or(120), args.h.unwrap_or(0.01));

    // Three 0.2 m cubes (3 × 3 × 3 × 6 tets each), stacked with 5 cm gaps
    // and shifted sideways, so the upper ones land off-centre.
    let mut mesh = TetMesh::default();
    for (k, shift) in [0.0, 0.05, -0.04].iter().enumerate() {
        let mut block = tet_box([3, 3, 3], Vector3::new(0.2, 0.2, 0.2));
        let offset = mesh.vertices.len();
        for p in &mut block.vertices {
            *p += Vector3::new(shift - 0.1, -0.1 + 0.3 * shift, 0.02 + 0.25 * k as f64);
        }
        mesh.vertices.extend(block.vertices);
        mesh.tets
            .extend(block.tets.iter().map(|t| t.map(|v| v + offset)));
    }
    let material = NeoHookean::new(Lame::from_young_poisson(1e5, 0.4)?);
    let mut sys = System::new();
    let body = sys.add_tet_mesh("blocks", &mesh, material, 500.0)?;
    sys.set_gravity(Vector3::new(0.0, 0.0, -9.81))?;

    let d_hat = 2e-3;
    let ground = HalfSpaceBarrier::new(Vector3::z(), 0.0, d_hat)?.with_stiffness(1e3)?;
    let vertices: Vec<[usize; 1]> = body.clone().map(|v| [v]).collect();
    sys.add_elements("ground", vertices.clone(), vec![ground; vertices.len()])?;

    let surface = ContactSurface::from_tet_mesh(&mesh, body.start);
    let contact = IpcContact::new(surface, sys.positions(), d_hat)?;
    let settings = NewtonSettings {
        tolerance: 1e-4,
        max_iterations: 100,
        ..NewtonSettings::default()
    };
    let mut integrator = ContactEuler::new(contact, settings);

    let mut output = TetFrames::new(out, &mesh, material, body.start)?;
    output.write(&sys, 0, true)?;
    let mut gap = Vec::new();
    let bar = progress(frames, args.quiet);
    for k in 1..=frames {
        let report = integrator.step(&mut sys, h)?;
        if !report.converged {
            log::warn!("frame {k}: Newton did not converge\n{report}");
        }
        let info = &integrator.info;
        if info.min_distance.is_finite() {
            gap.push((sys.time(), info.min_distance));
        }
        output.write(&sys, k, k % 20 == 0 || k == frames)?;
        bar.set_message(format!(
            "{} active pairs, min gap {:.2e}",
            info.active_pairs, info.min_distance
        ));
        bar.inc(1);
    }
    bar.finish();
    if !gap.is_empty() {
        plot_series(
            &out.join("gap.png"),
            "contact_stack: smallest surface distance [m]",
            "t [s]",
            &[("min distance", gap)],
        )
        .map_err(Error::InvalidInput)?;
    }
    println!(
        "{frames} frames in {} (κ = {:.3e}, {} active pairs at the end)",
        out.display(),
        integrator.info.stiffness,
        integrator.info.active_pairs
    );
    Ok(())
}

/// The short mode (2 frames, no progress bar, output in a temporary folder),
/// run by `cargo test --all-targets` (CI: the README's test command).
#[test]
fn short_mode() -> Result<()> {
    common::run_short("contact_stack", run)
}
