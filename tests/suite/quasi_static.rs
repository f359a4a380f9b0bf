//! Quasi-static equilibrium: a clamped Neo-Hookean cantilever under
//! gravity against Euler–Bernoulli beam theory.
//!
//! Beam L × t × t = 10 × 1 × 1 (L/t = 10: shear adds ≈ (E/κG)(t/L)²/3 ≈
//! 0.8 % for ν = 0), Y = 10¹⁰ Pa, ν = 0 (no Poisson coupling, so the 3D
//! solid bends like the beam), ρ = 1000 kg/m³, g = 9.81 m/s². Uniform load
//! q = ρ g t², I = t⁴/12, tip deflection δ = qL⁴/(8YI) = 1.5 ρ g L⁴ / (Y t²)
//! = 0.0147 m, δ/L = 1.5·10⁻³ (small-deflection regime). Linear tets are
//! too stiff in bending and converge to δ from below.

use ergon::energies::NeoHookean;
use ergon::mesh::tet_box;
use ergon::newton::NewtonSettings;
use ergon::prelude::*;
use ergon::quasi_static::QuasiStatic;
use ergon::{Projection, System};

const L: f64 = 10.0;
const T: f64 = 1.0;
const YOUNG: f64 = 1e10;
const RHO: f64 = 1000.0;
const G: f64 = 9.81;

fn euler_bernoulli() -> f64 {
    let q = RHO * G * T * T;
    let i = T.powi(4) / 12.0;
    q * L.powi(4) / (8.0 * YOUNG * i)
}

/// Tip deflection (mean downward displacement of the x = L face) with `k`
/// cubes through the thickness (10 k along the length).
fn tip_deflection(k: usize, load_steps: usize) -> f64 {
    let mesh = tet_box([10 * k, k, k], Vector3::new(L, T, T));
    let mut sys = System::new();
    let lame = Lame::from_young_poisson(YOUNG, 0.0).unwrap();
    sys.add_tet_mesh("beam", &mesh, NeoHookean::new(lame), RHO)
        .unwrap();
    sys.set_gravity(Vector3::new(0.0, 0.0, -G)).unwrap();
    let mut tip = Vec::new();
    for (v, p) in mesh.vertices.iter().enumerate() {
        if p.x == 0.0 {
            sys.fix_vertex(v).unwrap();
        }
        if p.x == L {
            tip.push(v);
        }
    }
    let mut solver = QuasiStatic::with_settings(NewtonSettings {
        tolerance: 1e-12,
        projection: Projection::None,
        ..Default::default()
    });
    solver.load_steps = load_steps;
    let report = solver.solve(&mut sys).unwrap();
    assert!(report.converged, "{report}");
    // Equilibrium: the residual force is tiny compared with the load.
    let mut g = vec![0.0; sys.num_dofs()];
    sys.gradient(sys.positions(), &mut g).unwrap();
    let weight = RHO * G * L * T * T;
    let free_residual = sys
        .free_dofs()
        .iter()
        .map(|&d| g[d].abs())
        .fold(0.0, f64::max);
    assert!(free_residual < 1e-8 * weight, "{free_residual}");
    tip.iter()
        .map(|&v| mesh.vertices[v].z - sys.position(v).z)
        .sum::<f64>()
        / tip.len() as f64
}

#[test]
fn cantilever_deflection_converges_from_below_with_refinement() {
    let exact = euler_bernoulli();
    let d: Vec<f64> = [1, 2, 4].iter().map(|&k| tip_deflection(k, 1)).collect();
    let ratios: Vec<f64> = d.iter().map(|x| x / exact).collect();
    // Monotone increase with refinement, always below the beam value.
    assert!(d[0] < d[1] && d[1] < d[2], "{ratios:?}");
    assert!(ratios[2] < 1.0, "{ratios:?}");
    // Linear tets lock in bending: measured δ/δ_EB = 0.247, 0.555, 0.831
    // at 1, 2, 4 cubes through the thickness (0.956 at 8, see below).
    // At 4, require ≥ 0.8.
    assert!(ratios[2] > 0.8, "{ratios:?}");
}

#[test]
#[ignore = "slow in debug (30k tets); run with --release -- --ignored"]
fn cantilever_with_eight_cubes_through_the_thickness_is_within_ten_percent() {
    let exact = euler_bernoulli();
    let d = tip_deflection(8, 1);
    let ratio = d / exact;
    assert!((0.9..=1.0).contains(&ratio), "δ/δ_EB = {ratio}");
}

#[test]
fn load_stepping_reaches_the_same_equilibrium() {
    let (one, four) = (tip_deflection(1, 1), tip_deflection(1, 4));
    assert!((one - four).abs() <= 1e-9 * one, "{one} vs {four}");
}

#[test]
#[ignore = "prints the convergence table; run with --release -- --ignored --nocapture"]
fn print_cantilever_table() {
    let exact = euler_bernoulli();
    for k in [1, 2, 4, 8] {
        let d = tip_deflection(k, 1);
        println!("k = {k}: δ = {d:.6e}, δ/δ_EB = {:.4}", d / exact);
    }
}
