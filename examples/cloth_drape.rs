//! A square cloth (the seed's discrete shells: Distance on every edge, Area
//! on every triangle, DihedralBending on every interior edge) dropped onto a
//! fixed sphere: IPC contact between the cloth and the sphere's triangles
//! and of the cloth with itself as it folds, additive CCD in every line
//! search, implicit Euler at h = 1/100 s.
//!
//! `cargo run --release --example cloth_drape` writes out/cloth_drape/:
//! frame_*.vtu and frame.pvd (ParaView), snapshot_*.png and gap.png.

mod common;

use common::{Args, edges, hinges, plot::plot_series, points, progress, snapshot};
use ergon::System;
use ergon::contact::{ContactEuler, ContactSurface, IpcContact};
use ergon::energies::{Area, DihedralBending, Distance};
use ergon::integrator::Integrator;
use ergon::mesh::{VtuSeries, tri_grid};
use ergon::newton::NewtonSettings;
use ergon::prelude::*;
use ergon::render::Camera;
use std::path::Path;

/// Surface density [kg/m²].
const DENSITY: f64 = 0.2;

/// A UV sphere of radius `r` around `c`: vertices and triangles.
fn sphere(
    c: Vector3<f64>,
    r: f64,
    rings: usize,
    segments: usize,
) -> (Vec<Vector3<f64>>, Vec<[usize; 3]>) {
    let mut v = vec![c + Vector3::new(0.0, 0.0, r)];
    for i in 1..rings {
        let theta = std::f64::consts::PI * i as f64 / rings as f64;
        for j in 0..segments {
            let phi = 2.0 * std::f64::consts::PI * j as f64 / segments as f64;
            v.push(
                c + Vector3::new(
                    theta.sin() * phi.cos(),
                    theta.sin() * phi.sin(),
                    theta.cos(),
                ) * r,
            );
        }
    }
    v.push(c - Vector3::new(0.0, 0.0, r));
    let ring = |i: usize, j: usize| 1 + (i - 1) * segments + j % segments;
    let south = v.len() - 1;
    let mut t = Vec::new();
    for j in 0..segments {
        t.push([0, ring(1, j), ring(1, j + 1)]);
        t.push([south, ring(rings - 1, j + 1), ring(rings - 1, j)]);
        for i in 1..rings - 1 {
            t.push([ring(i, j), ring(i + 1, j), ring(i + 1, j + 1)]);
            t.push([ring(i, j), ring(i + 1, j + 1), ring(i, j + 1)]);
        }
    }
    (v, t)
}

fn main() -> Result<()> {
    let (args, out) = Args::parse_for("cloth_drape");
    run(&args, &out)
}

/// The scene, with the command line's options, writing into `out`.
fn run(args: &Args, out: &Path) -> Result<()> {
    let (frames, h) = (args.frames.unwrap_or(150), args.h.unwrap_or(0.01));
    std::fs::create_dir_all(out).map_err(|e| Error::io(out, &e))?;

    // Cloth: 16 × 16 squares over 0.8 m × 0.8 m, horizontal at z = 0.45,
    // centred over a sphere of radius 0.2 at z = 0.2.
    let n = 16;
    let mut mesh = tri_grid([n, n], Vector2::new(0.8, 0.8));
    for p in &mut mesh.vertices {
        *p += Vector3::new(-0.4, -0.37, 0.45);
    }
    let (x, tris) = (&mesh.vertices, &mesh.triangles);
    let mut sys = System::new();
    let cloth = sys.add_vertices(x)?;
    for t in tris {
        let area = 0.5 * (x[t[1]] - x[t[0]]).cross(&(x[t[2]] - x[t[0]])).norm();
        for &v in t {
            sys.add_mass(v, DENSITY * area / 3.0)?;
        }
    }
    let edges = edges(tris);
    let distance = edges
        .iter()
        .map(|e| Distance::new(&e.map(|v| x[v]))?.with_stiffness(100.0))
        .collect::<Result<Vec<_>>>()?;
    let area = tris
        .iter()
        .map(|t| Area::new(&t.map(|v| x[v]))?.with_stiffness(20.0))
        .collect::<Result<Vec<_>>>()?;
    let hinges = hinges(tris);
    let bending = hinges
        .iter()
        .map(|hg| DihedralBending::new(&hg.map(|v| x[v]))?.with_stiffness(1e-4))
        .collect::<Result<Vec<_>>>()?;
    sys.add_elements("stretch", edges.clone(), distance)?;
    sys.add_elements("area", tris.clone(), area)?;
    sys.add_elements("bending", hinges, bending)?;
    sys.set_gravity(Vector3::new(0.0, 0.0, -9.81))?;

    // The sphere: fixed vertices, part of the contact surface only.
    let (sv, st) = sphere(Vector3::new(0.0, 0.0, 0.2), 0.2, 10, 20);
    let ball = sys.add_vertices(&sv)?;
    for v in ball.clone() {
        sys.fix_vertex(v)?;
    }
    let ball_tris: Vec<[usize; 3]> = st.iter().map(|t| t.map(|v| v + ball.start)).collect();

    let d_hat = 4e-3;
    let mut surface = ContactSurface::from_triangles(tris)?;
    surface.add_triangles(&ball_tris)?;
    let contact = IpcContact::new(surface, sys.positions(), d_hat)?;
    let settings = NewtonSettings {
        tolerance: 1e-4,
        max_iterations: 100,
        ..NewtonSettings::default()
    };
    let mut integrator = ContactEuler::new(contact, settings);

    let mut series = VtuSeries::new(out, "frame")?;
    let mut camera: Option<Camera> = None;
    let mut gap = Vec::new();
    let bar = progress(frames, args.quiet);
    for k in 0..=frames {
        if k > 0 {
            let report = integrator.step(&mut sys, h)?;
            if !report.converged {
                log::warn!("frame {k}: Newton did not converge\n{report}");
            }
            if integrator.info.min_distance.is_finite() {
                gap.push((sys.time(), integrator.info.min_distance));
            }
            bar.set_message(format!(
                "{} active pairs, min gap {:.2e}",
                integrator.info.active_pairs, integrator.info.min_distance
            ));
            bar.inc(1);
        }
        let all = points(&sys);
        let cx: Vec<Vector3<f64>> = all[cloth.clone()].to_vec();
        series.write_frame(sys.time(), &cx, tris, &[], &[])?;
        if k % 25 == 0 || k == frames {
            let cam = *camera.get_or_insert_with(|| Camera::fit(&all, 0.6, 0.45));
            snapshot(
                &out.join(format!("snapshot_{k:06}.png")),
                &cam,
                &[
                    (&cx, tris, [0.25, 0.45, 0.85]),
                    (&all, &ball_tris, [0.85, 0.75, 0.4]),
                ],
                false,
            )?;
        }
    }
    bar.finish();
    if !gap.is_empty() {
        plot_series(
            &out.join("gap.png"),
            "cloth_drape: smallest surface distance [m]",
            "t [s]",
            &[("min distance", gap)],
        )
        .map_err(Error::InvalidInput)?;
    }
    println!("{frames} frames in {}", out.display());
    Ok(())
}

/// The short mode (2 frames, no progress bar, output in a temporary folder),
/// run by `cargo test --all-targets` (CI: the README's test command).
#[test]
fn short_mode() -> Result<()> {
    common::run_short("cloth_drape", run)
}
