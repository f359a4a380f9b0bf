//! Assembly: energy, gradient and sparse Hessian of a System against
//! dense references and finite differences; determinism across thread
//! counts; typed errors for bad input.

#![allow(clippy::needless_range_loop)]

use crate::common::{Anchor, Spring, deform};
use ergon::assembly::Assembly;
use ergon::energies::NeoHookean;
use ergon::mesh::tet_box;
use ergon::prelude::*;
use ergon::term::{packed_index, packed_len};
use ergon::{Error, Projection, System};

/// A heterogeneous system: a Neo-Hookean box, springs between some
/// vertices, anchors on others, gravity and a point force; vertex 0 fixed,
/// vertex 1 fixed in z only.
fn system() -> System {
    let mut sys = System::new();
    let mesh = tet_box([3, 2, 2], Vector3::new(1.5, 1.0, 1.0));
    let lame = Lame::from_young_poisson(1e4, 0.3).unwrap();
    sys.add_tet_mesh("tets", &mesh, NeoHookean::new(lame), 10.0)
        .unwrap();
    let n = sys.num_vertices();
    let springs: Vec<[usize; 2]> = (0..n - 5).step_by(4).map(|v| [v, v + 5]).collect();
    let stencils = springs
        .iter()
        .map(|&[a, b]| Spring {
            k: 50.0,
            rest: 0.8 * (sys.position(a) - sys.position(b)).norm(),
        })
        .collect();
    sys.add_elements("springs", springs, stencils).unwrap();
    let anchors: Vec<[usize; 1]> = vec![[3], [7], [n - 1]];
    let stencils = anchors
        .iter()
        .map(|&[v]| Anchor {
            k: 30.0,
            p: sys.position(v) + Vector3::new(0.1, -0.2, 0.05),
        })
        .collect();
    sys.add_elements("anchors", anchors, stencils).unwrap();
    sys.set_gravity(Vector3::new(0.0, 0.0, -9.81)).unwrap();
    sys.set_force(5, Vector3::new(1.0, 2.0, 3.0)).unwrap();
    sys.fix_vertex(0).unwrap();
    sys.fix_dof(1, 2).unwrap();
    // Deformed state.
    for v in 0..n {
        let p = deform(&sys.position(v), 1.0);
        sys.positions_mut()[3 * v..3 * v + 3].copy_from_slice(p.as_slice());
    }
    sys
}

#[test]
fn gradient_matches_finite_differences() {
    let sys = system();
    let x = sys.positions().to_vec();
    let mut g = vec![0.0; sys.num_dofs()];
    sys.gradient(&x, &mut g).unwrap();
    let h = 1e-6;
    let mut xp = x.clone();
    for d in (0..sys.num_dofs()).step_by(7) {
        xp[d] = x[d] + h;
        let ep = sys.energy(&xp);
        xp[d] = x[d] - h;
        let em = sys.energy(&xp);
        xp[d] = x[d];
        let fd = (ep - em) / (2.0 * h);
        assert!(
            (fd - g[d]).abs() <= 1e-6 * (1.0 + g[d].abs()),
            "dof {d}: fd {fd} vs {}",
            g[d]
        );
    }
}

#[test]
fn energy_is_sum_of_terms_and_external_potential() {
    let sys = system();
    let x = sys.positions();
    let mut w: f64 = sys.terms().iter().map(|t| t.value(x)).sum();
    for v in 0..sys.num_vertices() {
        let f = sys.masses()[v] * sys.gravity()
            + Vector3::from_column_slice(&sys.forces()[3 * v..3 * v + 3]);
        w -= f.dot(&sys.position(v));
    }
    assert!((sys.energy(x) - w).abs() <= 1e-12 * w.abs());
}

/// Dense reference Hessian of W over all DOFs from the element Hessians.
fn dense_hessian(sys: &System, x: &[f64], projection: Projection) -> Vec<Vec<f64>> {
    let n = sys.num_dofs();
    let mut h = vec![vec![0.0; n]; n];
    for term in sys.terms() {
        let k = term.block_size();
        let mut dofs = vec![0; term.len() * k];
        term.dofs(&mut dofs);
        let mut g = vec![0.0; term.len() * k];
        let p = packed_len(k);
        let mut blocks = vec![0.0; term.len() * p];
        term.hessians(x, &mut g, &mut blocks, projection);
        for e in 0..term.len() {
            for b in 0..k {
                for a in 0..k {
                    let v = blocks[e * p + packed_index(k, a.max(b), a.min(b))];
                    h[dofs[e * k + a]][dofs[e * k + b]] += v;
                }
            }
        }
    }
    h
}

#[test]
fn sparse_hessian_matches_dense_reference_on_free_dofs() {
    let sys = system();
    let x = sys.positions().to_vec();
    let mut asm = Assembly::new(&sys).unwrap();
    let mut g = vec![0.0; sys.num_dofs()];
    for projection in [Projection::None, Projection::Abs, Projection::Clamp(0.0)] {
        asm.gradient_hessian(&sys, &x, &mut g, projection).unwrap();
        let dense = dense_hessian(&sys, &x, projection);
        let free = asm.free_dofs().to_vec();
        assert_eq!(free.len(), sys.num_dofs() - 4);
        let h = asm.hessian();
        let mut seen = 0.0;
        let mut sparse = vec![vec![0.0; free.len()]; free.len()];
        for j in 0..free.len() {
            for (i, v) in h
                .symbolic()
                .row_idx_of_col_raw(j)
                .iter()
                .zip(h.val_of_col(j))
            {
                sparse[*i][j] = *v;
                seen += 1.0;
            }
        }
        assert!(seen > 0.0);
        let scale = dense.iter().flatten().fold(0.0f64, |m, v| m.max(v.abs()));
        for (i, &di) in free.iter().enumerate() {
            for (j, &dj) in free.iter().enumerate() {
                assert!(
                    (sparse[i][j] - dense[di][dj]).abs() <= 1e-12 * scale,
                    "{projection:?} ({i}, {j})"
                );
            }
        }
        // Gradient from gradient_hessian equals the gradient-only path: bit
        // for bit for the hand-coded Neo-Hookean, to rounding for the AD
        // stencils (a forward pass there, the tape's reverse sweep here).
        let mut g2 = vec![0.0; sys.num_dofs()];
        asm.gradient(&sys, &x, &mut g2);
        let gscale = g.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        for (i, (a, b)) in g.iter().zip(&g2).enumerate() {
            assert!((a - b).abs() <= 1e-14 * gscale, "gradient {i}: {a} vs {b}");
        }
    }
}

#[test]
fn hessian_matches_finite_difference_of_gradient() {
    let sys = system();
    let x = sys.positions().to_vec();
    let mut asm = Assembly::new(&sys).unwrap();
    let mut g = vec![0.0; sys.num_dofs()];
    asm.gradient_hessian(&sys, &x, &mut g, Projection::None)
        .unwrap();
    let free = asm.free_dofs().to_vec();
    let h = asm.hessian();
    let eps = 1e-6;
    let (mut gp, mut gm) = (vec![0.0; x.len()], vec![0.0; x.len()]);
    let mut xp = x.clone();
    let mut asm2 = Assembly::new(&sys).unwrap();
    for j in (0..free.len()).step_by(11) {
        xp[free[j]] = x[free[j]] + eps;
        asm2.gradient(&sys, &xp, &mut gp);
        xp[free[j]] = x[free[j]] - eps;
        asm2.gradient(&sys, &xp, &mut gm);
        xp[free[j]] = x[free[j]];
        let mut col = vec![0.0; free.len()];
        for (i, v) in h
            .symbolic()
            .row_idx_of_col_raw(j)
            .iter()
            .zip(h.val_of_col(j))
        {
            col[*i] = *v;
        }
        for (i, &di) in free.iter().enumerate() {
            let fd = (gp[di] - gm[di]) / (2.0 * eps);
            assert!(
                (fd - col[i]).abs() <= 1e-5 * (1.0 + col[i].abs()),
                "({i}, {j}): fd {fd} vs {}",
                col[i]
            );
        }
    }
}

fn evaluate(threads: usize) -> (f64, Vec<f64>, Vec<f64>) {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap();
    pool.install(|| {
        let mut sys = System::new();
        let mesh = tet_box([8, 4, 4], Vector3::new(2.0, 1.0, 1.0));
        sys.add_tet_mesh(
            "tets",
            &mesh,
            NeoHookean::new(Lame::from_young_poisson(1e5, 0.4).unwrap()),
            1.0,
        )
        .unwrap();
        sys.fix_vertex(0).unwrap();
        for v in 0..sys.num_vertices() {
            let p = deform(&sys.position(v), 1.0);
            sys.positions_mut()[3 * v..3 * v + 3].copy_from_slice(p.as_slice());
        }
        let x = sys.positions().to_vec();
        let mut asm = Assembly::new(&sys).unwrap();
        let mut g = vec![0.0; sys.num_dofs()];
        asm.gradient_hessian(&sys, &x, &mut g, Projection::Abs)
            .unwrap();
        (sys.energy(&x), g, asm.hessian().val().to_vec())
    })
}

#[test]
fn bit_identical_for_one_and_two_threads() {
    let (e1, g1, h1) = evaluate(1);
    let (e2, g2, h2) = evaluate(2);
    assert_eq!(e1.to_bits(), e2.to_bits());
    assert!(g1.iter().zip(&g2).all(|(a, b)| a.to_bits() == b.to_bits()));
    assert!(h1.iter().zip(&h2).all(|(a, b)| a.to_bits() == b.to_bits()));
    assert_eq!(h1.len(), h2.len());
}

#[test]
fn bad_input_gives_typed_errors_naming_the_element() {
    let mut sys = System::new();
    sys.add_particles(&[Vector3::zeros(), Vector3::x()], 1.0)
        .unwrap();
    let err = sys
        .add_elements(
            "springs",
            vec![[0, 1], [1, 5]],
            vec![Spring { k: 1.0, rest: 1.0 }; 2],
        )
        .unwrap_err();
    match err {
        Error::IndexOutOfRange {
            index: 5,
            len: 2,
            context,
        } => assert!(
            context.contains("element 1") && context.contains("springs"),
            "{context}"
        ),
        other => panic!("unexpected {other:?}"),
    }
    assert!(matches!(
        sys.add_vertices(&[Vector3::new(f64::NAN, 0.0, 0.0)]),
        Err(Error::NonFinite(_))
    ));
    assert!(matches!(
        sys.set_mass(0, f64::INFINITY),
        Err(Error::InvalidMass { vertex: 0, .. })
    ));
    assert!(matches!(
        sys.add_particles(&[Vector3::zeros()], -1.0),
        Err(Error::InvalidMass { .. })
    ));
    // A free massless vertex is rejected for dynamics, accepted for statics
    // and once fixed.
    let v = sys.add_vertices(&[Vector3::y()]).unwrap().start;
    assert!(matches!(
        sys.validate(true),
        Err(Error::InvalidMass { vertex, .. }) if vertex == v
    ));
    assert!(sys.validate(false).is_ok());
    sys.fix_vertex(v).unwrap();
    assert!(sys.validate(true).is_ok());
    // Degenerate tets are named.
    let mut sys = System::new();
    sys.add_vertices(&[
        Vector3::zeros(),
        Vector3::x(),
        Vector3::y(),
        Vector3::z(),
        Vector3::new(1.0, 1.0, 0.0),
    ])
    .unwrap();
    let lame = Lame::from_young_poisson(1e4, 0.3).unwrap();
    let err = sys
        .add_tets(
            "tets",
            &[[0, 1, 2, 3], [0, 1, 2, 4]],
            NeoHookean::new(lame),
            1.0,
        )
        .unwrap_err();
    assert!(
        matches!(&err, Error::Degenerate(m) if m.contains("tet 1")),
        "{err:?}"
    );
    assert!(matches!(
        sys.add_tets("tets", &[[0, 1, 2, 3]], NeoHookean::new(lame), 0.0),
        Err(Error::InvalidParameter {
            name: "density",
            ..
        })
    ));
    // Nothing was added by the failed calls.
    assert!(sys.terms().is_empty());
    assert_eq!(sys.total_mass(), 0.0);
}

#[test]
fn tet_masses_lump_density_times_volume() {
    let mut sys = System::new();
    let mesh = tet_box([2, 3, 1], Vector3::new(2.0, 3.0, 0.5));
    let lame = Lame::from_young_poisson(1e4, 0.3).unwrap();
    sys.add_tet_mesh("tets", &mesh, NeoHookean::new(lame), 7.0)
        .unwrap();
    assert!((sys.total_mass() - 7.0 * 3.0).abs() < 1e-12);
    // Corner (0,0,0) belongs to the tets of one cube that touch it: with the
    // Freudenthal split all 6 tets share the main diagonal's corner.
    assert!((sys.masses()[0] - 7.0 * 6.0 * (0.5 / 6.0) / 4.0).abs() < 1e-12);
}
