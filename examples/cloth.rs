//! A 1 m × 1 m cloth (the lecture's discrete shells: Distance on every edge,
//! Area on every triangle, DihedralBending on every interior edge) pinned
//! at two corners (the pins slide 0.2 m towards each other), falling from the horizontal and draping under gravity;
//! variational implicit Euler at h = 1/60 s.
//!
//! `cargo run --release --example cloth` writes out/cloth/: cloth_*.obj
//! (every frame), snapshot_*.png (every 10th) and energy.png.

mod common;

use common::{Args, edges, hinges, plot::plot_series, points, progress, snapshot};
use ergon::System;
use ergon::energies::{Area, DihedralBending, Distance};
use ergon::implicit_euler::ImplicitEuler;
use ergon::integrator::Integrator;
use ergon::mesh::{save_obj, tri_grid};
use ergon::newton::NewtonSettings;
use ergon::prelude::*;
use ergon::render::Camera;
use std::path::Path;

/// Surface density [kg/m²].
const DENSITY: f64 = 0.2;

fn main() -> Result<()> {
    let (args, out) = Args::parse_for("cloth");
    run(&args, &out)
}

/// The scene, with the command line's options, writing into `out`.
fn run(args: &Args, out: &Path) -> Result<()> {
    let (frames, h) = (args.frames.unwrap_or(180), args.h.unwrap_or(1.0 / 60.0));
    std::fs::create_dir_all(out).map_err(|e| Error::io(out, &e))?;

    // Discretize: 20 × 20 squares over 1 m × 1 m, horizontal at z = 1.
    let n = 20;
    let mut mesh = tri_grid([n, n], Vector2::new(1.0, 1.0));
    for p in &mut mesh.vertices {
        p.z = 1.0;
    }
    let (x, tris) = (&mesh.vertices, &mesh.triangles);
    let mut sys = System::new();
    sys.add_vertices(x)?;
    // Lumped masses: ρ A/3 per triangle corner.
    for t in tris {
        let area = 0.5 * (x[t[1]] - x[t[0]]).cross(&(x[t[2]] - x[t[0]])).norm();
        for &v in t {
            sys.add_mass(v, DENSITY * area / 3.0)?;
        }
    }
    // Stiff stretching, soft bending (flat rest angle).
    let edges = edges(tris);
    let distance = edges
        .iter()
        .map(|e| Distance::new(&e.map(|v| x[v]))?.with_stiffness(200.0))
        .collect::<Result<Vec<_>>>()?;
    let area = tris
        .iter()
        .map(|t| Area::new(&t.map(|v| x[v]))?.with_stiffness(50.0))
        .collect::<Result<Vec<_>>>()?;
    let hinges = hinges(tris);
    let bending = hinges
        .iter()
        .map(|hg| DihedralBending::new(&hg.map(|v| x[v]))?.with_stiffness(1e-3))
        .collect::<Result<Vec<_>>>()?;
    println!(
        "{} vertices, {} edges, {} triangles, {} hinges, mass {:.3} kg",
        x.len(),
        edges.len(),
        tris.len(),
        hinges.len(),
        sys.total_mass()
    );
    sys.add_elements("stretch", edges, distance)?;
    sys.add_elements("area", tris.clone(), area)?;
    sys.add_elements("bending", hinges, bending)?;
    // Pinned at the corners (0, 0) and (1, 0).
    sys.fix_vertex(0)?;
    sys.fix_vertex(n)?;
    sys.set_gravity(Vector3::new(0.0, 0.0, -9.81))?;

    // The camera frames the flat start and the swinging cloth.
    let mut frame_pts = x.clone();
    frame_pts.extend(x.iter().map(|p| Vector3::new(p.x, -p.y, 1.0)));
    frame_pts.extend(x.iter().map(|p| Vector3::new(p.x, 0.0, 1.0 - p.y)));
    let camera = Camera::fit(&frame_pts, 0.9, 0.3);
    // Newton stops at a step of 10 µm (the cloth is 1 m wide).
    let mut integrator = ImplicitEuler::with_settings(NewtonSettings {
        tolerance: 1e-5,
        max_iterations: 30,
        // Clamp(0) rather than the default Abs: the compressed flat sheet is a
        // saddle, and mirrored negative modes made Newton converge linearly
        // (7 of 180 steps hit the limit with Abs, 0 with Clamp(0); measured
        // with `cargo run --release --example cloth`).
        projection: ergon::projection::Projection::Clamp(0.0),
        ..Default::default()
    });
    let mut unconverged = 0;
    let mut energy = Vec::new();
    let bar = progress(frames, args.quiet);
    for k in 0..=frames {
        if k > 0 {
            // The pins slide 0.2 m towards each other during the first second.
            let s = 0.2 * (k as f64 * h).min(1.0);
            sys.set_target(0, Vector3::new(s, 0.0, 1.0))?;
            sys.set_target(n, Vector3::new(1.0 - s, 0.0, 1.0))?;
            let report = integrator.step(&mut sys, h)?;
            if !report.converged {
                unconverged += 1;
                log::debug!("frame {k}: Newton did not converge\n{report}");
            }
            bar.inc(1);
        }
        let x = points(&sys);
        energy.push((sys.time(), sys.kinetic_energy() + sys.potential_energy()));
        save_obj(out.join(format!("cloth_{k:06}.obj")), &x, tris)?;
        if k % 10 == 0 || k == frames {
            let png = out.join(format!("snapshot_{k:06}.png"));
            snapshot(&png, &camera, &[(&x, tris, [0.25, 0.45, 0.85])], false)?;
        }
    }
    bar.finish();
    let lowest = (0..sys.num_vertices())
        .map(|v| sys.position(v).z)
        .fold(f64::INFINITY, f64::min);
    let (e0, e1) = (energy[0].1, energy[energy.len() - 1].1);
    println!(
        "{frames} frames in {}: lowest point z = {lowest:.4} m; \
         energy {e0:.4} J -> {e1:.4} J (implicit Euler dissipates); \
         Newton unconverged on {unconverged} steps",
        out.display()
    );
    plot_series(
        &out.join("energy.png"),
        "cloth: total energy [J]",
        "t [s]",
        &[("kinetic + potential", energy)],
    )
    .map_err(Error::InvalidInput)?;
    Ok(())
}

/// The short mode (2 frames, no progress bar, output in a temporary folder),
/// run by `cargo test --all-targets` (CI: the README's test command).
#[test]
fn short_mode() -> Result<()> {
    common::run_short("cloth", run)
}
