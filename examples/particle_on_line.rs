//! The lecture's particle-on-line (Baraff & Witkin, "Implicit methods: how to
//! not blow up"): a penalty spring −ky holds a particle on the x-axis,
//! m ẏ = −ky. Explicit Euler gives y⁺ = (1 − hk/m) y and blows up for
//! h > 2m/k; implicit Euler gives y⁺ = y / (1 + hk/m) for every h.
//!
//! `cargo run --example particle_on_line` prints both trajectories for a
//! stable and an unstable h and writes out/particle_on_line/trajectories.png.

mod common;

use common::{Args, plot::plot_series};
use ergon::System;
use ergon::explicit::RungeKutta;
use ergon::implicit_euler::{Dynamics, ImplicitEuler};
use ergon::integrator::Integrator;
use ergon::prelude::*;
use std::path::Path;

/// E = k/2 y², the penalty that keeps the particle on the line.
struct LinePenalty {
    k: f64,
}

impl Stencil<1, 3> for LinePenalty {
    fn energy<T: Real>(&self, x: &[Vector3<T>; 1]) -> T {
        x[0].y * x[0].y * (0.5 * self.k)
    }
}

fn particle(m: f64, k: f64) -> Result<System> {
    let mut sys = System::new();
    sys.add_particles(&[Vector3::new(0.0, 1.0, 0.0)], m)?;
    sys.add_elements("line", vec![[0]], vec![LinePenalty { k }])?;
    Ok(sys)
}

fn main() -> Result<()> {
    let (args, out) = Args::parse_for("particle_on_line");
    run(&args, &out)
}

/// The scene, with the command line's options, writing into `out`.
fn run(args: &Args, out: &Path) -> Result<()> {
    let steps = args.frames.unwrap_or(12);
    let (m, k) = (1.0, 10.0);
    let bound = 2.0 * m / k;
    println!("m = {m}, k = {k}: explicit Euler is stable iff h < 2m/k = {bound}");
    let mut series = Vec::new();
    for h in [0.25 * bound, 1.5 * bound] {
        let (mut explicit, mut implicit) = (particle(m, k)?, particle(m, k)?);
        let mut fe = RungeKutta::forward_euler().with_dynamics(Dynamics::Overdamped);
        let mut be = ImplicitEuler::default().with_dynamics(Dynamics::Overdamped);
        println!("\nh = {h:.3} (h k/m = {:.2})", h * k / m);
        println!(
            "{:>4} {:>14} {:>14} {:>14} {:>14}",
            "n", "explicit y", "(1-hk/m)^n", "implicit y", "(1+hk/m)^-n"
        );
        let (mut ye, mut yi) = (Vec::new(), Vec::new());
        for n in 0..=steps {
            if n > 0 {
                fe.step(&mut explicit, h)?;
                be.step(&mut implicit, h)?;
            }
            let (e, i) = (explicit.position(0).y, implicit.position(0).y);
            let exact_e = (1.0 - h * k / m).powi(n as i32);
            let exact_i = (1.0 + h * k / m).powi(-(n as i32));
            println!("{n:>4} {e:>14.6e} {exact_e:>14.6e} {i:>14.6e} {exact_i:>14.6e}");
            ye.push((n as f64 * h, e));
            yi.push((n as f64 * h, i));
        }
        series.push((format!("explicit, h = {h:.2}"), ye));
        series.push((format!("implicit, h = {h:.2}"), yi));
    }
    std::fs::create_dir_all(out).map_err(|e| Error::io(out, &e))?;
    let named: Vec<(&str, Vec<(f64, f64)>)> = series
        .iter()
        .map(|(n, s)| {
            (
                n.as_str(),
                s.iter().map(|&(t, y)| (t, y.clamp(-5.0, 5.0))).collect(),
            )
        })
        .collect();
    plot_series(
        &out.join("trajectories.png"),
        "particle on line: y(t) (clamped to ±5)",
        "t [s]",
        &named,
    )
    .map_err(Error::InvalidInput)?;
    println!("\nplot: {}", out.join("trajectories.png").display());
    Ok(())
}

/// The short mode (2 frames, no progress bar, output in a temporary folder),
/// run by `cargo test --all-targets` (CI: the README's test command).
#[test]
fn short_mode() -> Result<()> {
    common::run_short("particle_on_line", run)
}
