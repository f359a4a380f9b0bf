//! Every integrator on one scene: a chain of 10 links (Distance energies,
//! which are also XPBD constraints, so XPBD makes sense here) pinned at one
//! end, released horizontally at z = 1 m and swinging under gravity.
//!
//! Prints integrator, h, steps, wall time per step, the energy drift
//! |E_end − E_0|/|E_0| with E = kinetic + potential (gravity datum z = 0,
//! so E_0 = Σ m g z) and whether the run stayed finite; plots E(t) of all
//! into out/integrators/energy.png.

mod common;

use common::{Args, plot::plot_series};
use ergon::System;
use ergon::energies::Distance;
use ergon::explicit::{RungeKutta, SymplecticEuler};
use ergon::implicit_euler::ImplicitEuler;
use ergon::integrator::Integrator;
use ergon::linearized_implicit_euler::LinearizedImplicitEuler;
use ergon::prelude::*;
use ergon::xpbd::Xpbd;
use std::path::Path;
use std::time::Instant;

/// Links, link length [m], particle mass [kg], Distance stiffness k [N]
/// (E = k (‖e‖ − ‖ē‖)²/‖ē‖: axial spring 2k/‖ē‖ = 1000 N/m).
const LINKS: usize = 10;
const LINK: f64 = 0.1;
const MASS: f64 = 0.1;
const STIFFNESS: f64 = 50.0;

fn chain() -> Result<(System, Vec<[usize; 2]>, Vec<Distance>)> {
    let x: Vec<_> = (0..=LINKS)
        .map(|i| Vector3::new(i as f64 * LINK, 0.0, 1.0))
        .collect();
    let mut sys = System::new();
    sys.add_particles(&x, MASS)?;
    sys.fix_vertex(0)?;
    sys.set_gravity(Vector3::new(0.0, 0.0, -9.81))?;
    let links: Vec<[usize; 2]> = (0..LINKS).map(|i| [i, i + 1]).collect();
    let distance = links
        .iter()
        .map(|l| Distance::new(&l.map(|v| x[v]))?.with_stiffness(STIFFNESS))
        .collect::<Result<Vec<_>>>()?;
    sys.add_elements("links", links.clone(), distance.clone())?;
    Ok((sys, links, distance))
}

fn main() -> Result<()> {
    let (args, out) = Args::parse_for("integrators");
    run(&args, &out)
}

/// The scene, with the command line's options, writing into `out`.
fn run(args: &Args, out: &Path) -> Result<()> {
    std::fs::create_dir_all(out).map_err(|e| Error::io(out, &e))?;
    // Simulated time: `frames` frames of 1/60 s (default 2 s).
    let duration = args.frames.unwrap_or(120) as f64 / 60.0;
    let (_, links, distance) = chain()?;
    let mut xpbd = Xpbd::new(10, 1);
    xpbd.add_constraints("links", links, distance)?;
    let (fine, coarse) = (1.0 / 600.0, 1.0 / 60.0);
    let runs: Vec<(Box<dyn Integrator>, f64)> = vec![
        (Box::new(ImplicitEuler::default()), coarse),
        (Box::new(LinearizedImplicitEuler::default()), coarse),
        (Box::new(xpbd), coarse),
        (Box::new(SymplecticEuler::new()), fine),
        (Box::new(RungeKutta::forward_euler()), fine),
        (Box::new(RungeKutta::midpoint()), fine),
        (Box::new(RungeKutta::heun()), fine),
        (Box::new(RungeKutta::rk4()), fine),
    ];
    println!(
        "{:<28} {:>8} {:>6} {:>12} {:>10}  status",
        "integrator", "h [s]", "steps", "time/step", "drift"
    );
    let mut series = Vec::new();
    for (mut integrator, h) in runs {
        let (mut sys, _, _) = chain()?;
        let energy = |s: &System| s.kinetic_energy() + s.potential_energy();
        let e0 = energy(&sys);
        let steps = (duration / h).round() as usize;
        let mut curve = vec![(0.0, e0)];
        let mut status = "finite".to_string();
        let mut taken = 0;
        let start = Instant::now();
        for _ in 0..steps {
            match integrator.step(&mut sys, h) {
                Ok(report) if !report.converged => status = "finite, Newton unconverged".into(),
                Ok(_) => {}
                Err(e) => {
                    status = format!("diverged at t = {:.3} s ({e})", sys.time());
                    break;
                }
            }
            taken += 1;
            let e = energy(&sys);
            if !e.is_finite() {
                status = format!("diverged at t = {:.3} s (E not finite)", sys.time());
                break;
            }
            // Plotted while within ±|E_0| of E_0 (beyond that is off-scale).
            if (e - e0).abs() <= e0.abs() && curve.len() == taken {
                curve.push((sys.time(), e));
            }
        }
        let per_step = start.elapsed().as_secs_f64() / taken.max(1) as f64;
        let drift = (energy(&sys) - e0).abs() / e0.abs();
        if drift > 1.0 && status.starts_with("finite") {
            status = "unstable: finite, but E grew without bound".into();
        }
        let name = integrator.name().to_string();
        println!(
            "{name:<28} {h:>8.5} {taken:>6} {:>9.1} µs {drift:>10.3e}  {status}",
            per_step * 1e6
        );
        series.push((name, curve));
    }
    let named: Vec<(&str, Vec<(f64, f64)>)> = series
        .iter()
        .map(|(n, c)| (n.as_str(), c.clone()))
        .collect();
    plot_series(
        &out.join("energy.png"),
        "chain of 10 links: kinetic + potential [J]",
        "t [s]",
        &named,
    )
    .map_err(Error::InvalidInput)?;
    println!("energy plot: {}", out.join("energy.png").display());
    Ok(())
}

/// The short mode (2 frames, no progress bar, output in a temporary folder),
/// run by `cargo test --all-targets` (CI: the README's test command).
#[test]
fn short_mode() -> Result<()> {
    common::run_short("integrators", run)
}
