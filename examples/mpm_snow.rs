//! Two materials on one grid: a snowball (corotated elasticity with the
//! snow plasticity of Stomakhin et al. 2013) thrown at 4 m/s into a soft
//! Neo-Hookean block on the ground, while a kinematic sphere sweeps past.
//!
//! `cargo run --release --example mpm_snow` writes out/mpm_snow/:
//! particles_*.vtu and particles.pvd (velocity, J, von Mises, material,
//! plastic Jₚ) and snapshot_*.png.

mod common;

use common::{Args, progress};
use ergon::energies::{Corotated, NeoHookean};
use ergon::mesh::VtuSeries;
use ergon::mpm::{Collider, Condition, Grid, Material, Mpm, Path, Snow, Walls};
use ergon::prelude::*;
use ergon::render::{Camera, Canvas, ground_quad};

fn main() -> Result<()> {
    let (args, out) = Args::parse_for("mpm_snow");
    run(&args, &out)
}

/// The scene, with the command line's options, writing into `out`.
fn run(args: &Args, out: &std::path::Path) -> Result<()> {
    let (frames, h) = (args.frames.unwrap_or(60), args.h.unwrap_or(1.0 / 60.0));

    let dx = 1.0 / 48.0;
    let mut mpm = Mpm::new(Grid::new(Vector3::zeros(), dx, [49, 33, 33])?);
    mpm.set_walls(Walls::all(Condition::Slip))?;
    mpm.set_gravity(Vector3::new(0.0, 0.0, -9.81))?;
    let snow = mpm.add_material(Material::new(
        Corotated::new(Lame::from_young_poisson(1.4e5, 0.2)?),
        Snow::default(),
    )?);
    let jelly = mpm.add_material(Material::elastic(NeoHookean::new(
        Lame::from_young_poisson(3e4, 0.3)?,
    ))?);

    // The block: 0.3 × 0.3 × 0.25 m on the floor at the far end.
    let floor = 3.0 * dx;
    mpm.seed_box(
        jelly,
        Vector3::new(0.55, 0.18, floor),
        Vector3::new(0.85, 0.48, floor + 0.25),
        2,
        1000.0,
    )?;
    // The snowball: lattice points inside a 0.1 m ball, flying at +x.
    let (center, radius, h_p) = (Vector3::new(0.2, 0.33, 0.3), 0.1, dx / 2.0);
    let n = (2.0 * radius / h_p) as i32;
    let points: Vec<Vector3<f64>> = (0..n)
        .flat_map(|i| (0..n).flat_map(move |j| (0..n).map(move |k| (i, j, k))))
        .map(|(i, j, k)| {
            center
                + (Vector3::new(i as f64, j as f64, k as f64)
                    + Vector3::repeat(0.5 - n as f64 / 2.0))
                    * h_p
        })
        .filter(|x| (x - center).norm() < radius)
        .collect();
    let ball = mpm.seed_points(snow, &points, h_p.powi(3), 400.0)?;
    mpm.set_velocities(ball, |_| (Vector3::new(4.0, 0.0, 0.5), Matrix3::zeros()))?;
    // A kinematic sphere sweeping through the air above the block along −y.
    mpm.add_collider(Collider::sphere(
        0.06,
        Path::Linear {
            start: Vector3::new(0.7, 0.65, 0.45),
            velocity: Vector3::new(0.0, -0.6, 0.0),
        },
        Condition::Slip,
    )?);

    let mut series = VtuSeries::new(out, "particles")?;
    mpm.write_frame(&mut series)?;
    let camera = Camera::fit(
        &[Vector3::zeros(), Vector3::new(1.0, 0.67, 0.6)],
        -1.2,
        0.35,
    );
    snapshot(&mpm, &camera, snow, &out.join("snapshot_000000.png"))?;
    let mut substeps = 0;
    let bar = progress(frames, args.quiet);
    for k in 1..=frames {
        substeps += mpm.advance(h, 0.9)?;
        if k % 5 == 0 || k == frames {
            mpm.write_frame(&mut series)?;
        }
        if k % 15 == 0 || k == frames {
            snapshot(
                &mpm,
                &camera,
                snow,
                &out.join(format!("snapshot_{k:06}.png")),
            )?;
        }
        let yielded = mpm.particles().iter().filter(|p| p.plastic != 1.0).count();
        bar.set_message(format!(
            "{substeps} substeps, {yielded} snow particles yielded"
        ));
        bar.inc(1);
    }
    bar.finish();
    let compacted = mpm
        .particles()
        .iter()
        .filter(|p| p.material == snow)
        .map(|p| p.plastic)
        .fold(f64::INFINITY, f64::min);
    println!(
        "{frames} frames ({substeps} substeps, {} particles) in {} (most compacted snow Jp = {compacted:.3})",
        mpm.particles().len(),
        out.display()
    );
    Ok(())
}

fn snapshot(mpm: &Mpm, camera: &Camera, snow: u32, path: &std::path::Path) -> Result<()> {
    let mut canvas = Canvas::new(480, 360);
    let (gv, gt) = ground_quad(Vector3::new(0.5, 0.33, 0.0), 0.6);
    canvas.draw(camera, &gv, &gt, [0.62, 0.64, 0.6]);
    for m in 0..mpm.num_materials() as u32 {
        let color = if m == snow {
            [0.92, 0.94, 1.0]
        } else {
            [0.9, 0.35, 0.3]
        };
        mpm.draw_particles(&mut canvas, camera, Some(m), 0.005, color);
    }
    canvas.save_png(path)
}

/// The short mode (2 frames, no progress bar, output in a temporary folder),
/// run by `cargo test --all-targets` (CI: the README's test command).
#[test]
fn short_mode() -> Result<()> {
    common::run_short("mpm_snow", run)
}
