//! MLS-MPM: conservation laws of the transfers, free fall on the discrete
//! parabola, homogeneous deformation, write-once (ψ-only vs hand-coded),
//! a self-weight column against its analytic compression, the CFL bound,
//! stability, determinism across thread counts and no allocation per step.

use ergon::ad::AdOnly;
use ergon::energies::{Corotated, HalfSpaceBarrier, NeoHookean};
use ergon::mesh::tet_box;
use ergon::mpm::{
    Cfl, Collider, Condition, Grid, Liquid, Material, Mpm, Path, Plasticity, Snow, Walls,
};
use ergon::prelude::*;
use std::sync::atomic::Ordering;

fn lame(young: f64, poisson: f64) -> Lame {
    Lame::from_young_poisson(young, poisson).unwrap()
}

fn neo_hookean() -> NeoHookean {
    NeoHookean::new(lame(2e4, 0.4))
}

/// ψ = μ/2 (I₁ − 3) − μ ln J + λ/2 ln² J, written as a user would: ψ only.
struct UserNeoHookean {
    mu: f64,
    lambda: f64,
}

impl EnergyDensity for UserNeoHookean {
    fn psi<T: Real, const D: usize>(&self, f: &SMatrix<T, D, D>) -> T {
        let j = det(f);
        if j <= 0.0 {
            return T::from(f64::INFINITY);
        }
        let ln_j = j.ln();
        (first_invariant(f) - D as f64) * (0.5 * self.mu) - ln_j * self.mu
            + ln_j * ln_j * (0.5 * self.lambda)
    }
}

fn skew(w: Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -w.z, w.y, w.z, 0.0, -w.x, -w.y, w.x, 0.0)
}

/// A prestrained, spinning, translating Neo-Hookean block in free flight
/// (no gravity, no walls), centre c.
fn free_block(per_axis: usize) -> (Mpm, Vector3<f64>) {
    let mut mpm = Mpm::new(Grid::cube(1.0, 32).unwrap());
    mpm.set_walls(Walls::none()).unwrap();
    let m = mpm.add_material(Material::elastic(neo_hookean()).unwrap());
    let (lo, hi) = (Vector3::new(0.35, 0.37, 0.4), Vector3::new(0.6, 0.6, 0.58));
    let all = mpm.seed_box(m, lo, hi, per_axis, 1000.0).unwrap();
    let c = (lo + hi) / 2.0;
    let omega = Vector3::new(0.3, -0.5, 2.0);
    let drift = Vector3::new(0.1, -0.05, 0.08);
    mpm.set_velocities(all.clone(), |x| {
        (drift + omega.cross(&(x - c)), skew(omega))
    })
    .unwrap();
    let f = Matrix3::new(1.04, 0.02, 0.0, -0.01, 0.97, 0.03, 0.0, 0.01, 1.02);
    mpm.set_deformation(all, f).unwrap();
    (mpm, c)
}

fn momentum(mpm: &Mpm) -> Vector3<f64> {
    mpm.particles().iter().map(|p| p.momentum()).sum()
}

fn angular_momentum(mpm: &Mpm, with_affine: bool) -> Vector3<f64> {
    let dx = mpm.grid().dx();
    mpm.particles()
        .iter()
        .map(|p| {
            if with_affine {
                p.angular_momentum(dx)
            } else {
                p.x.cross(&p.v) * p.mass
            }
        })
        .sum()
}

#[test]
fn free_flight_conserves_linear_and_angular_momentum() {
    let (mut mpm, _) = free_block(2);
    let (p0, l0) = (momentum(&mpm), angular_momentum(&mpm, true));
    let l0_particles = angular_momentum(&mpm, false);
    let scale_p: f64 = mpm.particles().iter().map(|p| p.mass * p.v.norm()).sum();
    let scale_l: f64 = mpm
        .particles()
        .iter()
        .map(|p| p.mass * p.x.norm() * p.v.norm())
        .sum();
    let dt = 0.9 * mpm.suggested_dt();
    let mut max_strain_change: f64 = 0.0;
    for _ in 0..100 {
        mpm.step(dt).unwrap();
        let f = mpm.particles()[0].f;
        max_strain_change = max_strain_change.max((f - Matrix3::identity()).norm());
    }
    let (p1, l1) = (momentum(&mpm), angular_momentum(&mpm, true));
    let dp = (p1 - p0).norm() / scale_p;
    let dl = (l1 - l0).norm() / scale_l;
    assert!(dp < 1e-13, "linear momentum drift {dp:e} (relative)");
    assert!(dl < 1e-12, "angular momentum drift {dl:e} (relative)");
    // The test can fail: without APIC's affine part the particle angular
    // momentum is not conserved, and the block is really deforming.
    let dl_particles = (angular_momentum(&mpm, false) - l0_particles).norm() / scale_l;
    assert!(dl_particles > 1e3 * dl.max(1e-15), "{dl_particles:e}");
    assert!(max_strain_change > 1e-2, "{max_strain_change}");
}

#[test]
fn free_fall_follows_the_discrete_parabola() {
    let (mut mpm, _) = free_block(2);
    let g = Vector3::new(0.0, -1.0, -9.81);
    mpm.set_gravity(g).unwrap();
    let mass: f64 = mpm.particles().iter().map(|p| p.mass).sum();
    let com = |mpm: &Mpm| -> Vector3<f64> {
        mpm.particles()
            .iter()
            .map(|p| p.x * p.mass)
            .sum::<Vector3<f64>>()
            / mass
    };
    let (x0, v0) = (com(&mpm), momentum(&mpm) / mass);
    let dt = 2e-4;
    let n = 100;
    for _ in 0..n {
        mpm.step(dt).unwrap();
    }
    let nf = n as f64;
    // v_k = v₀ + k Δt g, x_n = x₀ + Δt Σ_{k=1..n} v_k.
    let expected = x0 + v0 * (nf * dt) + g * (dt * dt * nf * (nf + 1.0) / 2.0);
    let err = (com(&mpm) - expected).norm();
    let fell = (com(&mpm) - x0).norm();
    assert!(
        err < 1e-13,
        "centre of mass off the discrete parabola by {err:e} m"
    );
    assert!(fell > 1e-3, "{fell}");
    // The continuous parabola differs from the discrete one by n Δt² g / 2.
    let continuous = x0 + v0 * (nf * dt) + g * (0.5 * (nf * dt).powi(2));
    assert!((com(&mpm) - continuous).norm() > 1e3 * err.max(1e-16));
}

#[test]
fn homogeneous_deformation_gives_material_stress_and_no_interior_force() {
    let mut mpm = Mpm::new(Grid::cube(1.0, 24).unwrap());
    mpm.set_walls(Walls::none()).unwrap();
    let lame = lame(1e4, 0.3);
    let m = mpm.add_material(Material::elastic(NeoHookean::new(lame)).unwrap());
    let all = mpm
        .seed_box(m, Vector3::repeat(0.25), Vector3::repeat(0.75), 2, 1000.0)
        .unwrap();
    let f = Matrix3::new(1.1, 0.05, 0.0, 0.02, 0.95, -0.03, 0.01, 0.0, 1.05);
    mpm.set_deformation(all, f).unwrap();
    // The particle stress is P(F) Fᵀ with P of the material, here against
    // the closed form μ (F − F⁻ᵀ) + λ ln J F⁻ᵀ written out.
    let (j, f_inv_t) = (f.determinant(), f.try_inverse().unwrap().transpose());
    let p = (f - f_inv_t) * lame.mu + f_inv_t * (lame.lambda * j.ln());
    let tau = mpm.material(m).unwrap().kirchhoff(&f, 1.0);
    assert!((tau - p * f.transpose()).norm() < 1e-12 * tau.norm());
    let fields = mpm.fields();
    let s = p * f.transpose() / j;
    let dev = s - Matrix3::identity() * (s.trace() / 3.0);
    let vm = (1.5 * dev.norm_squared()).sqrt();
    assert!(
        fields
            .von_mises
            .iter()
            .all(|&v| (v - vm).abs() < 1e-12 * vm)
    );
    assert!(fields.j.iter().all(|&x| (x - j).abs() < 1e-14));

    // One step from rest: node velocities are Δt f / m. Inside the block
    // (2 cells from its faces) the forces cancel node by node; on its
    // boundary they do not.
    let dt = 1e-4;
    mpm.step(dt).unwrap();
    let dx = mpm.grid().dx();
    let (mut interior, mut boundary): (f64, f64) = (0.0, 0.0);
    let mut counted = 0;
    for i in 0..25 {
        for jj in 0..25 {
            for k in 0..25 {
                let Some((mass, v)) = mpm.grid().node([i, jj, k]) else {
                    continue;
                };
                if mass == 0.0 {
                    continue;
                }
                let force = v.norm() * mass / dt;
                let x = Vector3::new(i as f64, jj as f64, k as f64) * dx;
                let inside = x
                    .iter()
                    .all(|&c| c > 0.25 + 2.0 * dx && c < 0.75 - 2.0 * dx);
                if inside {
                    interior = interior.max(force);
                    counted += 1;
                } else {
                    boundary = boundary.max(force);
                }
            }
        }
    }
    assert!(counted >= 300, "{counted}");
    assert!(boundary > 1.0, "boundary force {boundary}");
    assert!(
        interior < 1e-11 * boundary,
        "interior {interior:e} vs boundary {boundary:e}"
    );
}

/// The jelly scene of the FEM example: the same Neo-Hookean 0.5 m cube,
/// seeded from the same tet mesh, dropped at 1 m/s onto the ground.
fn jelly<M: EnergyDensity + 'static>(material: M, cells: usize) -> Mpm {
    let mut mpm = Mpm::new(
        Grid::new(
            Vector3::new(-0.5, -0.5, -0.1),
            1.0 / cells as f64,
            [cells + 1; 3],
        )
        .unwrap(),
    );
    let m = mpm.add_material(Material::elastic(material).unwrap());
    let mut mesh = tet_box([6, 6, 6], Vector3::new(0.5, 0.5, 0.5));
    for p in &mut mesh.vertices {
        *p += Vector3::new(-0.25, -0.25, 0.1);
    }
    let all = mpm.seed_tet_mesh(m, &mesh, 2, 1000.0).unwrap();
    mpm.set_velocities(all, |_| (Vector3::new(0.0, 0.0, -1.0), Matrix3::zeros()))
        .unwrap();
    mpm.set_gravity(Vector3::new(0.0, 0.0, -9.81)).unwrap();
    let ground = HalfSpaceBarrier::new(Vector3::z(), 0.0, 0.02).unwrap();
    mpm.add_collider(Collider::half_space(&ground, Condition::Separating));
    mpm
}

#[test]
fn psi_only_neo_hookean_matches_the_hand_coded_one() {
    let l = lame(2e4, 0.4);
    let mut hand = jelly(NeoHookean::new(l), 16);
    let mut user = jelly(
        UserNeoHookean {
            mu: l.mu,
            lambda: l.lambda,
        },
        16,
    );
    let mut ad = jelly(AdOnly(NeoHookean::new(l)), 16);
    let mut worst: f64 = 0.0;
    let mut dt = 0.0;
    let mut lowest = f64::INFINITY;
    for _ in 0..200 {
        dt = 0.9 * hand.suggested_dt();
        hand.step(dt).unwrap();
        user.step(dt).unwrap();
        ad.step(dt).unwrap();
        lowest = hand
            .particles()
            .iter()
            .map(|p| p.x.z)
            .fold(lowest, f64::min);
    }
    let scale = hand
        .particles()
        .iter()
        .map(|p| p.x.norm() + p.f.norm())
        .fold(0.0, f64::max);
    for other in [&user, &ad] {
        for (a, b) in hand.particles().iter().zip(other.particles()) {
            let d = (a.x - b.x).norm() + (a.f - b.f).norm() + dt * (a.v - b.v).norm();
            worst = worst.max(d / scale);
        }
    }
    assert!(
        worst < 1e-9,
        "ψ-only vs hand-coded: relative difference {worst:e}"
    );
    // It hit the ground and deformed.
    let most_compressed = hand
        .particles()
        .iter()
        .map(|p| p.f.determinant())
        .fold(f64::INFINITY, f64::min);
    assert!(
        lowest < 0.05 && most_compressed < 0.99,
        "{lowest} {most_compressed}"
    );
}

/// A column of height L under its own weight on a sticky ground, ν = 0 (so
/// the 3D block is exactly a 1D bar): released from rest, it oscillates
/// about the static compression of its top, ρ g L² / (2E) (the prismatic
/// bar under its own weight: Timoshenko and Goodier, *Theory of
/// Elasticity*, 3rd ed., §101). The fixed-free bar's modes have periods
/// T/(2k − 1), T = 4L/c, c = √(E/ρ), so the mean over whole periods T is
/// the static value. Measured: −2.1 % at 64 cells per metre (the test),
/// +0.4 % at 128: the error is the grid's O(Δx) boundary layer.
#[test]
fn self_weight_column_settles_at_rho_g_l2_over_2e() {
    let (rho, young, g, height) = (1000.0, 1.5e5, 9.81, 0.3);
    let cells: usize = 64;
    let dx = 1.0 / cells as f64;
    let mut mpm = Mpm::new(
        Grid::new(
            Vector3::new(-0.25, -0.25, -8.0 * dx),
            dx,
            [cells / 2 + 1, cells / 2 + 1, cells / 2 + 9],
        )
        .unwrap(),
    );
    mpm.set_walls(Walls::none()).unwrap();
    let m = mpm.add_material(
        Material::elastic(NeoHookean::new(Lame::new(young / 2.0, 0.0).unwrap())).unwrap(),
    );
    let w = 2.0 * dx;
    let column = mpm
        .seed_box(
            m,
            Vector3::new(-w, -w, 0.0),
            Vector3::new(w, w, height),
            2,
            rho,
        )
        .unwrap();
    mpm.set_gravity(Vector3::new(0.0, 0.0, -g)).unwrap();
    mpm.add_collider(Collider::plane(Vector3::zeros(), Vector3::z(), Condition::Sticky).unwrap());
    let top_z = mpm.particles()[column.clone()]
        .iter()
        .map(|p| p.x.z)
        .fold(f64::MIN, f64::max);
    let top: Vec<usize> = column
        .filter(|&i| mpm.particles()[i].x.z == top_z)
        .collect();
    let mean_top =
        |mpm: &Mpm| top.iter().map(|&i| mpm.particles()[i].x.z).sum::<f64>() / top.len() as f64;
    let period = 4.0 * height / (young / rho).sqrt();
    let periods = 2.0;
    let steps = 600.0 * periods;
    let dt = periods * period / steps;
    let z0 = mean_top(&mpm);
    let mut sum = 0.0;
    for _ in 0..steps as usize {
        mpm.step(dt).unwrap();
        sum += z0 - mean_top(&mpm);
    }
    let mean_drop = sum / steps;
    let expected = rho * g * height * height / (2.0 * young);
    let rel = (mean_drop - expected).abs() / expected;
    assert!(
        rel < 0.03,
        "mean drop of the top {mean_drop:e} m vs ρgL²/(2E) = {expected:e} m ({rel:.3})"
    );
}

#[test]
fn the_cfl_bound_is_enforced_unless_opted_out() {
    let mut mpm = jelly(neo_hookean(), 16);
    let bound = mpm.suggested_dt();
    // c = √((λ + 2μ)/ρ) and the 1 m/s drop: Δt = C Δx / (c + |v|).
    let l = lame(2e4, 0.4);
    let c = ((l.lambda + 2.0 * l.mu) / 1000.0).sqrt();
    let expected = 0.5 * (1.0 / 16.0) / (c + 1.0);
    assert!(
        (bound - expected).abs() < 1e-12 * expected,
        "{bound} vs {expected}"
    );
    match mpm.step(1.01 * bound) {
        Err(Error::TimeStepTooLarge { dt, bound: b }) => assert!(dt > b),
        other => panic!("expected TimeStepTooLarge, got {other:?}"),
    }
    assert_eq!(mpm.time(), 0.0, "a refused step changes nothing");
    assert!(matches!(
        mpm.step(f64::NAN),
        Err(Error::InvalidParameter { name: "dt", .. })
    ));
    let report = mpm.step(bound).unwrap();
    assert_eq!(report.dt, bound);
    assert!(report.suggested_dt > 0.0 && report.suggested_dt < bound * 1.5);
    mpm.set_cfl(Cfl {
        enforce: false,
        ..Cfl::default()
    })
    .unwrap();
    let report = mpm.step(1.5 * mpm.suggested_dt()).unwrap();
    assert!(report.dt > report.bound);
}

/// The jelly at 0.9× the suggested step: bounded for `steps` steps (the
/// kinetic energy never exceeds what the drop can give).
fn jelly_stays_bounded(steps: usize) {
    let mut mpm = jelly(neo_hookean(), 16);
    let mut max_speed: f64 = 0.0;
    for _ in 0..steps {
        let dt = 0.9 * mpm.suggested_dt();
        let r = mpm.step(dt).unwrap();
        max_speed = max_speed.max(r.max_speed);
    }
    // Free fall from 0.1 m at 1 m/s reaches √(1 + 2 g 0.1) ≈ 1.7 m/s.
    assert!(max_speed < 2.5, "max speed {max_speed}");
    let lowest = mpm
        .particles()
        .iter()
        .map(|p| p.x.z)
        .fold(f64::INFINITY, f64::min);
    assert!(lowest > -0.05, "{lowest}");
    assert!(mpm.particles().iter().all(|p| p.f.determinant() > 0.5));
}

#[test]
fn jelly_stays_bounded_for_300_steps() {
    jelly_stays_bounded(300);
}

/// `cargo test --test mpm -- --ignored` (run by .ci/run).
#[test]
#[ignore = "10⁴ steps: run by .ci/run"]
fn jelly_stays_bounded_for_10k_steps_at_0_9_of_the_bound() {
    jelly_stays_bounded(10_000);
}

/// Two materials (Neo-Hookean jelly, corotated snow), a moving sphere and
/// a ground plane: ≥ 20k particles, so every parallel stage splits.
fn busy_scene() -> Mpm {
    let mut mpm = Mpm::new(Grid::cube(1.0, 48).unwrap());
    let jelly = mpm.add_material(Material::elastic(neo_hookean()).unwrap());
    let snow =
        mpm.add_material(Material::new(Corotated::new(lame(1.4e5, 0.2)), Snow::default()).unwrap());
    let a = mpm
        .seed_box(
            jelly,
            Vector3::new(0.2, 0.2, 0.1),
            Vector3::new(0.5, 0.5, 0.4),
            2,
            1000.0,
        )
        .unwrap();
    let b = mpm
        .seed_box(
            snow,
            Vector3::new(0.45, 0.45, 0.45),
            Vector3::new(0.75, 0.75, 0.75),
            2,
            400.0,
        )
        .unwrap();
    assert!(b.end >= 20_000, "{}", b.end);
    // The snow starts compressed past its critical compression: it yields.
    mpm.set_deformation(
        b.clone(),
        Matrix3::from_diagonal(&Vector3::new(0.95, 0.97, 1.0)),
    )
    .unwrap();
    mpm.set_velocities(a, |_| (Vector3::new(1.0, 1.0, 0.0), Matrix3::zeros()))
        .unwrap();
    mpm.set_velocities(b, |_| (Vector3::new(-1.0, -1.0, -2.0), Matrix3::zeros()))
        .unwrap();
    mpm.set_gravity(Vector3::new(0.0, 0.0, -9.81)).unwrap();
    mpm.add_collider(
        Collider::sphere(
            0.1,
            Path::Linear {
                start: Vector3::new(0.62, 0.3, 0.25),
                velocity: Vector3::new(-2.0, 0.0, 0.0),
            },
            Condition::Slip,
        )
        .unwrap(),
    );
    mpm.set_walls(Walls::all(Condition::Sticky)).unwrap();
    mpm
}

#[test]
fn one_two_and_three_threads_give_the_same_bits() {
    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| {
            let mut mpm = busy_scene();
            let dt = 0.5 * mpm.suggested_dt();
            for _ in 0..8 {
                mpm.step(dt).unwrap();
            }
            mpm.particles().to_vec()
        })
    };
    let one = run(1);
    assert!(one.iter().any(|p| p.plastic != 1.0), "the snow yielded");
    for threads in [2, 3] {
        let other = run(threads);
        for (i, (a, b)) in one.iter().zip(&other).enumerate() {
            assert!(
                a.x.iter()
                    .chain(a.v.iter())
                    .chain(a.c.iter())
                    .chain(a.f.iter())
                    .zip(
                        b.x.iter()
                            .chain(b.v.iter())
                            .chain(b.c.iter())
                            .chain(b.f.iter())
                    )
                    .all(|(u, v)| u.to_bits() == v.to_bits())
                    && a.plastic.to_bits() == b.plastic.to_bits(),
                "particle {i} differs with {threads} threads"
            );
        }
    }
}

/// The step keeps its storage sorted by grid block (re-sorted every few
/// steps); `particles()` stays in the order they were added, and the
/// setters reach the particles their ranges name.
#[test]
fn particles_keep_their_indices_while_the_storage_is_resorted() {
    let mut mpm = busy_scene();
    let first_half = 0..mpm.particles().len() / 2;
    let dt = 2e-4;
    for step in 0..40 {
        let before = mpm.particles().to_vec();
        mpm.step(dt).unwrap();
        let after = mpm.particles();
        assert_eq!(after.len(), before.len());
        for (i, (a, b)) in after.iter().zip(&before).enumerate() {
            // G2P moves each particle by v dt with its new velocity: the
            // same particle, at the same index.
            assert_eq!(a.x, b.x + a.v * dt, "particle {i}, step {step}");
            assert_eq!(
                (a.mass, a.volume, a.material),
                (b.mass, b.volume, b.material)
            );
        }
    }
    // After the re-sorting, a range still names the same particles.
    let materials: Vec<u32> = mpm.particles().iter().map(|p| p.material).collect();
    mpm.set_velocities(first_half.clone(), |_| {
        (Vector3::new(0.0, 0.0, 3.0), Matrix3::zeros())
    })
    .unwrap();
    for (i, p) in mpm.particles().iter().enumerate() {
        assert_eq!(p.material, materials[i]);
        assert_eq!(
            first_half.contains(&i),
            p.v == Vector3::new(0.0, 0.0, 3.0),
            "particle {i}"
        );
    }
    let f = Matrix3::from_diagonal_element(1.01);
    mpm.set_deformation(first_half.clone(), f).unwrap();
    assert!(
        mpm.particles()
            .iter()
            .enumerate()
            .all(|(i, p)| first_half.contains(&i) == (p.f == f))
    );
}

#[test]
fn snow_clamps_singular_values_and_keeps_the_total_volume() {
    let snow = Snow::default();
    let f = Matrix3::new(1.05, 0.02, 0.0, 0.0, 0.9, 0.01, 0.03, 0.0, 1.0);
    let mut jp = 1.0;
    let fe = snow.project(&f, &mut jp);
    let s = fe.svd(false, false).singular_values;
    assert!(
        s.iter()
            .all(|&x| (1.0 - 2.5e-2 - 1e-12..=1.0 + 7.5e-3 + 1e-12).contains(&x)),
        "{s}"
    );
    // J = Jₑ Jₚ is what it was.
    assert!((fe.determinant() * jp - f.determinant()).abs() < 1e-12);
    assert!(jp != 1.0 && snow.hardening(jp) != 1.0);
    // Inside the elastic range, nothing changes.
    let small = Matrix3::new(1.001, 0.0, 0.0, 0.0, 0.999, 0.0, 0.0, 0.0, 1.0);
    let mut jp = 1.0;
    assert!((snow.project(&small, &mut jp) - small).norm() < 1e-14 && (jp - 1.0).abs() < 1e-15);
    assert!(Snow::new(1.5, 0.01, 10.0).is_err() && Snow::new(0.1, 0.01, f64::NAN).is_err());
}

#[path = "common/mpm_scene.rs"]
mod mpm_scene;
use mpm_scene::{WeaklyCompressible, mpm3d};

/// The fluid of `benches/mpm.rs` on a 16³ grid: a block of 1,024
/// particles collapsing under gravity between separating walls.
fn dam_break(plasticity: impl Plasticity + 'static) -> Mpm {
    mpm3d(
        Material::new(WeaklyCompressible { k: 400.0 }, plasticity).unwrap(),
        16,
    )
}

#[test]
fn liquid_plasticity_keeps_only_the_volume_change_and_the_fluid_motion() {
    // The projection: Fₑ = J^{1/3} I, with the trial's J.
    let f = Matrix3::new(1.3, 0.4, 0.0, -0.2, 0.8, 0.1, 0.05, 0.0, 1.1);
    let fe = Liquid.project(&f, &mut 1.0);
    let c = f.determinant().cbrt();
    assert!((fe - Matrix3::from_diagonal_element(c)).norm() < 1e-15);
    assert!((fe.determinant() - f.determinant()).abs() < 1e-14);
    // A ψ of J gives a stress τ = ψ'(J) J I of J alone, so the motion is
    // the same with or without the projection; without it F piles up shear.
    let (mut elastic, mut liquid) = (dam_break(ergon::mpm::Elastic), dam_break(Liquid));
    for _ in 0..800 {
        elastic.step(8e-4).unwrap();
        liquid.step(8e-4).unwrap();
    }
    let mut shear = 0.0f64;
    for (a, b) in elastic.particles().iter().zip(liquid.particles()) {
        assert!((a.x - b.x).norm() < 1e-9, "{} vs {}", a.x, b.x);
        let j = b.f.determinant();
        assert!((b.f - Matrix3::from_diagonal_element(j.cbrt())).norm() < 1e-15);
        assert!((a.f.determinant() - j).abs() < 1e-9);
        shear = shear.max(a.f.norm());
    }
    assert!(
        shear > 5.0,
        "the elastic F stayed near isotropic: |F| ≤ {shear}"
    );
}

#[test]
fn tet_mesh_seeding_is_volume_weighted() {
    let mut mpm = Mpm::new(Grid::cube(1.0, 32).unwrap());
    let m = mpm.add_material(Material::elastic(neo_hookean()).unwrap());
    let mut mesh = tet_box([3, 2, 2], Vector3::new(0.5, 0.3, 0.2));
    for p in &mut mesh.vertices {
        *p += Vector3::repeat(0.2);
    }
    let all = mpm.seed_tet_mesh(m, &mesh, 2, 800.0).unwrap();
    let particles = &mpm.particles()[all];
    let volume: f64 = particles.iter().map(|p| p.volume).sum();
    assert!((volume - 0.5 * 0.3 * 0.2).abs() < 1e-14, "{volume}");
    assert!(
        particles
            .iter()
            .all(|p| (p.mass - 800.0 * p.volume).abs() < 1e-15)
    );
    // About 8 particles per cell, each inside the mesh's box.
    let expected = (0.5 * 0.3 * 0.2) / (1.0f64 / 64.0).powi(3);
    assert!(
        (particles.len() as f64 - expected).abs() < 0.1 * expected,
        "{}",
        particles.len()
    );
    assert!(particles.iter().all(|p| {
        p.x.iter()
            .zip([0.7, 0.5, 0.4])
            .all(|(&c, h)| c > 0.2 && c < h)
    }));
    // A flat tet is refused, naming it.
    let mut bad = mesh.clone();
    bad.tets[1] = [0, 0, 1, 2];
    assert!(
        matches!(mpm.seed_tet_mesh(m, &bad, 2, 800.0), Err(Error::Degenerate(s)) if s.contains("tet 1"))
    );
}

#[test]
fn colliders_and_walls_keep_material_out() {
    let mut mpm = busy_scene();
    for _ in 0..100 {
        let dt = 0.9 * mpm.suggested_dt();
        mpm.step(dt).unwrap();
    }
    let t = mpm.time();
    let center = Vector3::new(0.62 - 2.0 * t, 0.3, 0.25);
    let dx = mpm.grid().dx();
    let touching = mpm
        .particles()
        .iter()
        .filter(|p| (p.x - center).norm() < 0.1 + dx)
        .count();
    let closest = mpm
        .particles()
        .iter()
        .map(|p| (p.x - center).norm())
        .fold(f64::INFINITY, f64::min);
    assert!(
        touching > 100,
        "the sphere touched {touching} particles (closest {closest}, t = {t})"
    );
    for p in mpm.particles() {
        assert!(
            (p.x - center).norm() > 0.1 - 1.5 * dx,
            "particle inside the sphere at {:?}",
            p.x
        );
        assert!(p.x.iter().all(|&c| c > dx && c < 1.0 - dx), "{:?}", p.x);
    }
}

#[test]
fn bad_input_gives_typed_errors() {
    let mut mpm = Mpm::new(Grid::cube(1.0, 8).unwrap());
    assert!(Grid::new(Vector3::zeros(), 0.0, [4; 3]).is_err());
    assert!(Grid::new(Vector3::zeros(), 0.1, [2, 4, 4]).is_err());
    assert!(matches!(
        mpm.seed_box(0, Vector3::repeat(0.2), Vector3::repeat(0.4), 2, 1.0),
        Err(Error::IndexOutOfRange { .. })
    ));
    let m = mpm.add_material(Material::elastic(neo_hookean()).unwrap());
    assert!(matches!(
        mpm.seed_box(m, Vector3::repeat(0.5), Vector3::repeat(1.5), 2, 1.0),
        Err(Error::InvalidInput(_))
    ));
    assert!(
        mpm.seed_box(m, Vector3::repeat(0.2), Vector3::repeat(0.4), 2, -1.0)
            .is_err()
    );
    let all = mpm
        .seed_box(m, Vector3::repeat(0.4), Vector3::repeat(0.6), 2, 1.0)
        .unwrap();
    assert!(
        mpm.set_velocities(all.clone(), |_| (
            Vector3::repeat(f64::NAN),
            Matrix3::zeros()
        ))
        .is_err()
    );
    assert!(
        mpm.set_velocities(0..all.end + 1, |_| (Vector3::zeros(), Matrix3::zeros()))
            .is_err()
    );
    assert!(
        mpm.set_gravity(Vector3::new(0.0, f64::INFINITY, 0.0))
            .is_err()
    );
    assert!(
        mpm.set_walls(Walls {
            thickness: 0,
            ..Walls::default()
        })
        .is_err()
    );
    assert!(Collider::sphere(-1.0, Path::Fixed(Vector3::zeros()), Condition::Slip).is_err());
    assert!(Collider::plane(Vector3::zeros(), Vector3::zeros(), Condition::Slip).is_err());
    // A J-only ψ has no shear wave but a bulk one; a ψ with no stiffness
    // at rest needs an explicit modulus.
    struct Nothing;
    impl EnergyDensity for Nothing {
        fn psi<T: Real, const D: usize>(&self, f: &SMatrix<T, D, D>) -> T {
            f[(0, 0)] * 0.0
        }
    }
    assert!(Material::elastic(Nothing).is_err());
    assert!(Material::elastic(Nothing).is_err_and(|e| matches!(
        e,
        Error::InvalidParameter {
            name: "wave modulus",
            ..
        }
    )));
    // Particles flung out of a grid without walls: a typed error, no panic.
    mpm.set_walls(Walls::none()).unwrap();
    mpm.set_velocities(all, |_| (Vector3::new(100.0, 0.0, 0.0), Matrix3::zeros()))
        .unwrap();
    mpm.set_cfl(Cfl {
        enforce: false,
        ..Cfl::default()
    })
    .unwrap();
    let mut result = Ok(());
    for _ in 0..100 {
        if let Err(e) = mpm.step(1e-3) {
            result = Err(e);
            break;
        }
    }
    assert!(matches!(result, Err(Error::Inadmissible(s)) if s.contains("left the grid")));
}

// ---------------------------------------------------------------------------
// No allocation per step after the first: a counting allocator that counts
// only on the threads of the pool under test.
// ---------------------------------------------------------------------------

#[path = "common/counting_alloc.rs"]
mod counting_alloc;
use counting_alloc::{ALLOCATIONS, COUNTED};

#[test]
fn no_allocation_per_step_after_the_first() {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(2)
        .start_handler(|_| COUNTED.with(|c| c.set(true)))
        .build()
        .unwrap();
    // Each rayon thread registers once with crossbeam's epoch GC on its
    // first steal: warm the pool up (see tests/allocation.rs).
    for _ in 0..20 {
        pool.broadcast(|_| {
            use rayon::prelude::*;
            (0..10_000).into_par_iter().for_each(|i| {
                std::hint::black_box(i);
            });
        });
    }
    pool.install(|| {
        let mut mpm = busy_scene();
        let dt = 0.5 * mpm.suggested_dt();
        mpm.step(dt).unwrap();
        let before = ALLOCATIONS.load(Ordering::SeqCst);
        for _ in 0..20 {
            mpm.step(dt).unwrap();
        }
        let n = ALLOCATIONS.load(Ordering::SeqCst) - before;
        assert_eq!(n, 0, "20 MPM steps allocated {n} times");
    });
}
