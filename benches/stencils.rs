//! ns per `Stencil::evaluate` call of each built-in stencil on the Newton
//! path (`Need::Hessian(Projection::Abs)`: energy, gradient and projected
//! Hessian, what the assembly calls): the hand-coded kernel against the AD
//! default (the same energy behind a wrapper that forwards only `energy`:
//! one tape pass, then the PSD test and, for indefinite blocks, the
//! eigen-decomposition), and a custom 3-vertex angle stencil written as E
//! only.
//!
//! `cargo bench --bench stencils`

use criterion::{Criterion, black_box, criterion_group, criterion_main};
use ergon::energies::{
    Anchor, Area, DihedralBending, Distance, HalfSpaceBarrier, Spring, VolumePreservation,
};
use ergon::prelude::*;
use std::time::Duration;

/// Forwards only `energy`: every derivative is the AD default.
struct EnergyOnly<'a, S>(&'a S);

impl<S: Stencil<N, K>, const N: usize, const K: usize> Stencil<N, K> for EnergyOnly<'_, S> {
    fn energy<T: Real>(&self, x: &[Vector3<T>; N]) -> T {
        self.0.energy(x)
    }
}

/// E = k/2 (θ − θ₀)², θ the angle at x₁ between x₀ − x₁ and x₂ − x₁, as a
/// user writes it (E only).
struct Angle {
    k: f64,
    theta0: f64,
}

impl Stencil<3, 9> for Angle {
    fn energy<T: Real>(&self, x: &[Vector3<T>; 3]) -> T {
        let (a, b) = (x[0] - x[1], x[2] - x[1]);
        let theta = norm(&cross(&a, &b)).atan2(dot(&a, &b));
        let d = theta - self.theta0;
        d * d * (0.5 * self.k)
    }
}

const ABS: Need = Need::Hessian(Projection::Abs);

fn pair<S: Stencil<N, K>, const N: usize, const K: usize>(
    c: &mut Criterion,
    name: &str,
    s: &S,
    x: &[Vector3<f64>; N],
) {
    let mut group = c.benchmark_group(format!("stencils/{name}"));
    group
        .measurement_time(Duration::from_secs(2))
        .warm_up_time(Duration::from_millis(500));
    group.bench_function("hand", |b| {
        b.iter(|| black_box(s).evaluate(black_box(x), ABS))
    });
    let ad_only = EnergyOnly(s);
    group.bench_function("ad", |b| {
        b.iter(|| black_box(&ad_only).evaluate(black_box(x), ABS))
    });
    group.finish();
}

fn stencils(c: &mut Criterion) {
    let v = |x: f64, y: f64, z: f64| Vector3::new(x, y, z);

    let rest2 = [v(0.0, 0.0, 0.0), v(1.0, 0.2, -0.1)];
    let x2 = [v(0.05, -0.02, 0.01), v(1.3, 0.1, 0.2)];
    pair(c, "distance", &Distance::new(&rest2).unwrap(), &x2);
    pair(c, "spring", &Spring::new(&rest2).unwrap(), &x2);

    let rest3 = [v(0.0, 0.0, 0.0), v(1.0, 0.0, 0.1), v(0.3, 0.9, 0.0)];
    let x3 = [v(0.02, 0.01, 0.0), v(1.2, 0.1, 0.0), v(0.2, 1.1, 0.3)];
    pair(c, "area", &Area::new(&rest3).unwrap(), &x3);
    let angle = Angle {
        k: 10.0,
        theta0: 1.2,
    };
    let mut group = c.benchmark_group("stencils/angle");
    group
        .measurement_time(Duration::from_secs(2))
        .warm_up_time(Duration::from_millis(500));
    group.bench_function("ad", |b| {
        b.iter(|| black_box(&angle).evaluate(black_box(&x3), ABS))
    });
    group.finish();

    let hinge = [
        v(0.0, 0.0, 0.0),
        v(1.0, 0.0, 0.0),
        v(0.4, 0.9, 0.1),
        v(0.6, -0.8, 0.2),
    ];
    let hinge_x = [
        v(0.01, 0.02, 0.0),
        v(1.1, -0.05, 0.03),
        v(0.3, 0.8, 0.4),
        v(0.5, -0.9, -0.3),
    ];
    pair(
        c,
        "dihedral_bending",
        &DihedralBending::new(&hinge).unwrap(),
        &hinge_x,
    );

    let tet = [
        v(0.0, 0.0, 0.0),
        v(1.0, 0.0, 0.0),
        v(0.1, 1.0, 0.0),
        v(0.2, 0.3, 1.0),
    ];
    let tet_x = [
        v(0.02, 0.0, 0.01),
        v(1.1, 0.1, 0.0),
        v(0.0, 0.9, 0.1),
        v(0.3, 0.2, 1.2),
    ];
    pair(
        c,
        "volume_preservation",
        &VolumePreservation::new(&tet).unwrap(),
        &tet_x,
    );

    pair(
        c,
        "anchor",
        &Anchor::new(v(0.1, 0.2, 0.3)).unwrap(),
        &[v(0.4, -0.1, 0.5)],
    );
    pair(
        c,
        "half_space_barrier",
        &HalfSpaceBarrier::new(v(0.0, 1.0, 0.0), 0.0, 0.1).unwrap(),
        &[v(0.3, 0.04, -0.2)],
    );
}

criterion_group!(benches, stencils);
criterion_main!(benches);
