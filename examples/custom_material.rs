//! The framework's pitch in one file: a user-defined material, written
//! once, verified with `ergon::check`, then simulated.
//!
//! `cargo run --release --example custom_material` checks a compressible
//! Mooney–Rivlin ψ against AD, finite differences and Taylor tests, then
//! drops a block of it on the ground with implicit Euler (out/custom_material/).

mod common;

use common::{Args, TetFrames, progress};
use ergon::System;
use ergon::energies::HalfSpaceBarrier;
use ergon::implicit_euler::ImplicitEuler;
use ergon::integrator::Integrator;
use ergon::mesh::tet_box;
use ergon::prelude::*;
use std::path::Path;

/// Compressible Mooney–Rivlin, ψ = C₁₀(Ī₁ − D) + C₀₁(Ī₂ − D(D−1)/2) + κ/2 (J − 1)²
/// with Ī₁ = J^(−2/D) I₁ and Ī₂ = J^(−4/D) I₂, I₂ = ½(I₁² − tr C²) (ψ(I) = 0).
///
/// Isotropic, so it is written in the invariants (an [`IsotropicDensity`]):
/// AD then differentiates three numbers instead of the D² entries of F, and
/// the framework's closed-form chain rule does the rest. Any ψ(F) can be
/// written as an [`EnergyDensity`] instead, at the cost of AD over F.
#[derive(Clone, Copy)]
struct MooneyRivlin {
    c10: f64,
    c01: f64,
    kappa: f64,
}

impl IsotropicDensity for MooneyRivlin {
    fn psi_invariants<T: Real>(&self, inv: &Invariants<T>) -> T {
        let (j, d) = (inv.j, inv.dim as f64);
        if j <= 0.0 {
            return T::from(f64::INFINITY);
        }
        (inv.i1 * j.powf(-2.0 / d) - d) * self.c10
            + (inv.i2 * j.powf(-4.0 / d) - d * (d - 1.0) * 0.5) * self.c01
            + (j - 1.0) * (j - 1.0) * (0.5 * self.kappa)
    }
}

fn main() -> Result<()> {
    let (args, out) = Args::parse_for("custom_material");
    run(&args, &out)
}

/// The scene, with the command line's options, writing into `out`.
fn run(args: &Args, out: &Path) -> Result<()> {
    let material = MooneyRivlin {
        c10: 3e3,
        c01: 1e3,
        kappa: 5e4,
    };

    // 1. Check it: AD vs finite differences and Taylor orders, in 3D and 2D.
    let f3 = Matrix3::new(1.2, 0.1, 0.0, -0.05, 0.9, 0.1, 0.02, 0.0, 1.05);
    let f2 = Matrix2::new(1.1, 0.2, -0.1, 0.95);
    for report in [
        ergon::check::density(&material, &f3),
        ergon::check::density(&material, &f2),
    ] {
        print!("{report}");
        report.into_result()?;
    }

    // 2. Simulate it: a block dropped on the ground.
    let (frames, h) = (args.frames.unwrap_or(60), args.h.unwrap_or(1.0 / 60.0));
    let mut mesh = tet_box([6, 3, 3], Vector3::new(0.6, 0.3, 0.3));
    for p in &mut mesh.vertices {
        *p += Vector3::new(-0.3, -0.15, 0.25);
    }
    let mut sys = System::new();
    let body = sys.add_tet_mesh("block", &mesh, material, 1000.0)?;
    sys.set_gravity(Vector3::new(0.0, 0.0, -9.81))?;
    let ground = HalfSpaceBarrier::new(Vector3::z(), 0.0, 0.02)?.with_stiffness(1e4)?;
    let ids: Vec<[usize; 1]> = body.clone().map(|v| [v]).collect();
    sys.add_elements("ground", ids.clone(), vec![ground; ids.len()])?;
    let mut integrator = ImplicitEuler::default();
    let mut output = TetFrames::new(out, &mesh, material, body.start)?;
    output.write(&sys, 0, true)?;
    let bar = progress(frames, args.quiet);
    for k in 1..=frames {
        let report = integrator.step(&mut sys, h)?;
        log::debug!("{report}");
        output.write(&sys, k, k % 20 == 0 || k == frames)?;
        bar.inc(1);
    }
    bar.finish();
    println!(
        "simulated {frames} frames of the custom material into {}",
        out.display()
    );
    Ok(())
}

/// The short mode (2 frames, no progress bar, output in a temporary folder),
/// run by `cargo test --all-targets` (CI: the README's test command).
#[test]
fn short_mode() -> Result<()> {
    common::run_short("custom_material", run)
}
