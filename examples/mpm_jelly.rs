//! The FEM jelly's Neo-Hookean cube (the same ψ, size, mesh and drop) as
//! material points: seeded from the same tet mesh, dropped at 1 m/s onto
//! the same ground, explicit MLS-MPM substeps at 0.9× the CFL bound.
//!
//! `cargo run --release --example mpm_jelly` writes out/mpm_jelly/:
//! particles_*.vtu and particles.pvd (point clouds with velocity, J and
//! von Mises; open in ParaView, "Point Gaussian" representation),
//! snapshot_*.png and energy.png. Compare with `--example jelly`.

mod common;

use common::{Args, plot::plot_series, progress};
use ergon::energies::{HalfSpaceBarrier, NeoHookean};
use ergon::mesh::{VtuSeries, tet_box};
use ergon::mpm::{Collider, Condition, Grid, Material, Mpm};
use ergon::prelude::*;
use ergon::render::{Camera, Canvas, ground_quad};
use std::path::Path;

fn main() -> Result<()> {
    let (args, out) = Args::parse_for("mpm_jelly");
    run(&args, &out)
}

/// The scene, with the command line's options, writing into `out`.
fn run(args: &Args, out: &Path) -> Result<()> {
    let (frames, h) = (args.frames.unwrap_or(90), args.h.unwrap_or(1.0 / 60.0));

    // The FEM jelly's scene: a 0.5 m cube of 6 × 6 × 6 × 6 tets, 0.4 m up.
    let mut mesh = tet_box([6, 6, 6], Vector3::new(0.5, 0.5, 0.5));
    for p in &mut mesh.vertices {
        *p += Vector3::new(-0.25, -0.25, 0.4);
    }
    let material = NeoHookean::new(Lame::from_young_poisson(2e4, 0.4)?);

    // A grid of 1/32 m around it, 8 particles per cell.
    let dx = 1.0 / 32.0;
    let mut mpm = Mpm::new(Grid::new(Vector3::new(-0.5, -0.5, -0.1), dx, [33, 33, 37])?);
    let jelly = mpm.add_material(Material::elastic(material)?);
    let body = mpm.seed_tet_mesh(jelly, &mesh, 2, 1000.0)?;
    mpm.set_velocities(body, |_| (Vector3::new(0.0, 0.0, -1.0), Matrix3::zeros()))?;
    mpm.set_gravity(Vector3::new(0.0, 0.0, -9.81))?;
    // The FEM jelly's ground z ≥ 0, as a collider.
    let ground = HalfSpaceBarrier::new(Vector3::z(), 0.0, 0.02)?;
    mpm.add_collider(Collider::half_space(&ground, Condition::Separating));

    let mut series = VtuSeries::new(out, "particles")?;
    mpm.write_frame(&mut series)?;
    let camera = Camera::fit(
        &[
            Vector3::new(-0.45, -0.45, 0.0),
            Vector3::new(0.45, 0.45, 0.95),
        ],
        0.7,
        0.35,
    );
    snapshot(&mpm, &camera, &out.join("snapshot_000000.png"))?;
    let mut energy = Vec::new();
    let mut substeps = 0;
    let bar = progress(frames, args.quiet);
    for k in 1..=frames {
        substeps += mpm.advance(h, 0.9)?;
        energy.push((mpm.time(), total_energy(&mpm)));
        if k % 10 == 0 || k == frames {
            mpm.write_frame(&mut series)?;
        }
        if k % 15 == 0 || k == frames {
            snapshot(&mpm, &camera, &out.join(format!("snapshot_{k:06}.png")))?;
        }
        bar.set_message(format!("{substeps} substeps, lowest z {:.4}", lowest(&mpm)));
        bar.inc(1);
    }
    bar.finish();
    plot_series(
        &out.join("energy.png"),
        "mpm_jelly: kinetic + gravitational energy [J]",
        "t [s]",
        &[("kinetic + potential", energy)],
    )
    .map_err(Error::InvalidInput)?;
    println!(
        "{frames} frames ({substeps} substeps, {} particles) in {} (lowest particle z = {:.4} m)",
        mpm.particles().len(),
        out.display(),
        lowest(&mpm)
    );
    Ok(())
}

/// Kinetic plus gravitational energy of the particles (the elastic part is
/// not tracked by MPM).
fn total_energy(mpm: &Mpm) -> f64 {
    mpm.particles()
        .iter()
        .map(|p| 0.5 * p.mass * p.v.norm_squared() + p.mass * 9.81 * p.x.z)
        .sum()
}

fn lowest(mpm: &Mpm) -> f64 {
    mpm.particles()
        .iter()
        .map(|p| p.x.z)
        .fold(f64::INFINITY, f64::min)
}

fn snapshot(mpm: &Mpm, camera: &Camera, path: &std::path::Path) -> Result<()> {
    let mut canvas = Canvas::new(480, 360);
    let (gv, gt) = ground_quad(Vector3::zeros(), 0.75);
    canvas.draw(camera, &gv, &gt, [0.62, 0.64, 0.6]);
    mpm.draw_particles(&mut canvas, camera, None, 0.006, [0.9, 0.35, 0.3]);
    canvas.save_png(path)
}

/// The short mode (2 frames, no progress bar, output in a temporary folder),
/// run by `cargo test --all-targets` (CI: the README's test command).
#[test]
fn short_mode() -> Result<()> {
    common::run_short("mpm_jelly", run)
}
