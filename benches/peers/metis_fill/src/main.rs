//! Factor fill of the benchmark cube's Hessian pattern (`tet_box([k; 3])`,
//! clamped at x = 0, 3×3 blocks per vertex pair) under ergon's nested
//! dissection, faer's AMD and METIS `NodeND` (through `metis-sys`, vendored C;
//! issue 11 asked whether `metis` builds here and what it saves). Outside the
//! crate on purpose: ergon does not depend on METIS.
//!
//! `cd benches/peers/metis_fill && cargo run --release -- 20` (or 30).
use ergon::linear_solver::nested_dissection;
use ergon::mesh::tet_box;
use faer::sparse::linalg::cholesky::{
    factorize_symbolic_cholesky, CholeskySymbolicParams, SymmetricOrdering,
};
use faer::sparse::SymbolicSparseColMatRef;
use faer::Side;
use nalgebra::Vector3;
use std::collections::BTreeSet;

fn fill(n: usize, cp: &[usize], ri: &[usize], ord: SymmetricOrdering<'_, usize>) -> usize {
    let s = SymbolicSparseColMatRef::new_checked(n, n, cp, None, ri);
    factorize_symbolic_cholesky(s, Side::Lower, ord, CholeskySymbolicParams::default())
        .unwrap()
        .len_val()
}

fn inverse(p: &[usize]) -> Vec<usize> {
    let mut i = vec![0; p.len()];
    for (k, &v) in p.iter().enumerate() {
        i[v] = k;
    }
    i
}

fn main() {
    let k: usize = std::env::args().nth(1).map_or(20, |s| s.parse().unwrap());
    let mesh = tet_box([k; 3], Vector3::new(1.0, 1.0, 1.0));
    let nv = mesh.vertices.len();
    // Free vertices: x > 0 (clamped at x = 0), numbered in order.
    let mut id = vec![usize::MAX; nv];
    let mut m = 0;
    for (v, p) in mesh.vertices.iter().enumerate() {
        if p.x > 1e-12 {
            id[v] = m;
            m += 1;
        }
    }
    let mut adj = vec![BTreeSet::new(); m];
    for t in &mesh.tets {
        for &a in t {
            for &b in t {
                if id[a] != usize::MAX && id[b] != usize::MAX {
                    adj[id[a]].insert(id[b]);
                }
            }
        }
    }
    // Scalar pattern (both triangles, 3x3 blocks).
    let n = 3 * m;
    let (mut cp, mut ri) = (vec![0usize], Vec::new());
    for j in 0..n {
        for &b in &adj[j / 3] {
            for r in 0..3 {
                ri.push(3 * b + r);
            }
        }
        cp.push(ri.len());
    }
    println!(
        "{} tets, {} unknowns, {} nonzeros",
        mesh.tets.len(),
        n,
        ri.len()
    );
    let t = std::time::Instant::now();
    let nd = nested_dissection(n, &cp, &ri);
    let ndi = inverse(&nd);
    let t_nd = t.elapsed();
    let f_nd = fill(
        n,
        &cp,
        &ri,
        SymmetricOrdering::Custom(faer::perm::PermRef::new_checked(&nd, &ndi, n)),
    );
    let f_amd = fill(n, &cp, &ri, SymmetricOrdering::Amd);
    // METIS on the vertex graph (no self loops), expanded to DOF blocks.
    let (mut xadj, mut adjncy) = (vec![0i32], Vec::new());
    for (v, set) in adj.iter().enumerate() {
        for &b in set {
            if b != v {
                adjncy.push(b as i32);
            }
        }
        xadj.push(adjncy.len() as i32);
    }
    let mut nvtxs = m as i32;
    let (mut perm, mut iperm) = (vec![0i32; m], vec![0i32; m]);
    let t = std::time::Instant::now();
    let rc = unsafe {
        metis_sys::METIS_NodeND(
            &mut nvtxs,
            xadj.as_mut_ptr(),
            adjncy.as_mut_ptr(),
            std::ptr::null_mut(),
            std::ptr::null_mut(),
            perm.as_mut_ptr(),
            iperm.as_mut_ptr(),
        )
    };
    let t_metis = t.elapsed();
    assert_eq!(rc, 1, "METIS status");
    // METIS perm[i] = old vertex at new position i (fill-reducing order).
    let fwd: Vec<usize> = perm
        .iter()
        .flat_map(|&v| (0..3).map(move |r| 3 * v as usize + r))
        .collect();
    let inv = inverse(&fwd);
    let f_metis = fill(
        n,
        &cp,
        &ri,
        SymmetricOrdering::Custom(faer::perm::PermRef::new_checked(&fwd, &inv, n)),
    );
    println!("factor values: nested dissection (ergon) {:.2} M in {:.0} ms, faer AMD {:.2} M, METIS NodeND {:.2} M in {:.0} ms",
        f_nd as f64 / 1e6, t_nd.as_secs_f64() * 1e3, f_amd as f64 / 1e6, f_metis as f64 / 1e6, t_metis.as_secs_f64() * 1e3);
}
