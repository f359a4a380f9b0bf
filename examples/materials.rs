//! Prints ψ, P and an AD-vs-closed-form check for every built-in material.
use ergon::energies::*;
use ergon::prelude::*;

fn report<M: EnergyDensity>(name: &str, m: &M, f: &Matrix3<f64>) {
    let psi = m.psi(f);
    let p = m.first_piola(f);
    let a: SMatrix<f64, 9, 9> = m.tangent(f);
    let p_ad = ergon::ad::first_piola(m, f);
    let a_ad: SMatrix<f64, 9, 9> = ergon::ad::tangent(m, f);
    println!(
        "{name:<18} psi = {psi:>12.5e}  |P| = {:>11.5e}  |P - P_ad|/|P| = {:.1e}  |A - A_ad|/|A| = {:.1e}",
        p.norm(),
        (p - p_ad).norm() / p.norm(),
        (a - a_ad).norm() / a.norm()
    );
}

fn main() -> Result<()> {
    let lame = Lame::from_young_poisson(1e5, 0.4)?;
    let f = Matrix3::new(1.2, 0.1, -0.05, 0.02, 0.9, 0.1, 0.03, -0.1, 1.05);
    report("LinearElastic", &LinearElastic::new(lame), &f);
    report("StVK", &StVK::new(lame), &f);
    report("Corotated", &Corotated::new(lame), &f);
    report("NeoHookean", &NeoHookean::new(lame), &f);
    report("StableNeoHookean", &StableNeoHookean::new(lame)?, &f);
    report("Arap", &Arap::new(lame), &f);
    report("MooneyRivlin", &MooneyRivlin::from_lame(lame, 0.3)?, &f);
    Ok(())
}

/// `cargo test --all-targets` runs the example (CI: the README's test command).
#[test]
fn runs() -> Result<()> {
    main()
}
