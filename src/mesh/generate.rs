//! Mesh generators.

use super::{TetMesh, TriMesh, TriMesh2};
use crate::error::{Error, Result};
use crate::math::det;
use nalgebra::{Matrix3, Vector2, Vector3};

/// Checks the counts (each ≥ 1, named `n[i]`) and sizes (finite and > 0,
/// named `size.x`, ...) of a generator, and returns the product of the
/// counts plus one per axis (the vertex count) and the element count
/// `per_cell · Π n`, both with checked arithmetic.
fn checked_sizes(n: &[usize], size: &[f64], per_cell: usize) -> Result<(usize, usize)> {
    const COUNT: [&str; 3] = ["n[0]", "n[1]", "n[2]"];
    const SIZE: [&str; 3] = ["size.x", "size.y", "size.z"];
    for (i, &c) in n.iter().enumerate() {
        if c == 0 {
            return Err(Error::InvalidParameter {
                name: COUNT[i],
                value: 0.0,
                reason: "a mesh generator needs at least one cell per axis",
            });
        }
    }
    for (i, &l) in size.iter().enumerate() {
        if !(l.is_finite() && l > 0.0) {
            return Err(Error::InvalidParameter {
                name: SIZE[i],
                value: l,
                reason: "the extent must be finite and > 0",
            });
        }
    }
    let too_large = || Error::InvalidParameter {
        name: "n",
        value: n.iter().map(|&c| c as f64).product(),
        reason: "the mesh size (cells, vertices or bytes) overflows usize",
    };
    let vertices = n
        .iter()
        .try_fold(1usize, |p, &c| p.checked_mul(c.checked_add(1)?))
        .ok_or_else(too_large)?;
    let cells = n
        .iter()
        .try_fold(per_cell, |p, &c| p.checked_mul(c))
        .ok_or_else(too_large)?;
    // Bytes of the two arrays, checked too (Vec panics past isize::MAX).
    vertices
        .checked_mul(24)
        .zip(cells.checked_mul(32))
        .filter(|&(a, b)| a <= isize::MAX as usize && b <= isize::MAX as usize)
        .ok_or_else(too_large)?;
    Ok((vertices, cells))
}

/// An empty `Vec` with room for `n` items, or an error (not an abort) when
/// the memory cannot be had.
fn reserve<T>(n: usize) -> Result<Vec<T>> {
    let mut v = Vec::new();
    v.try_reserve_exact(n)
        .map_err(|_| Error::InvalidParameter {
            name: "n",
            value: n as f64,
            reason: "the mesh does not fit in memory",
        })?;
    Ok(v)
}

/// A box `[0, size.x] × [0, size.y] × [0, size.z]` split into
/// `n[0] × n[1] × n[2]` cubes of 6 tetrahedra each (Freudenthal–Kuhn
/// subdivision along each cube's main diagonal, conforming across cubes),
/// every tetrahedron positively oriented. Vertex (i, j, k) has index
/// `i + (n[0] + 1) (j + (n[1] + 1) k)`.
///
/// # Panics
/// If a count is zero, an extent is not finite and positive, or the mesh
/// is too large for memory; [`try_tet_box`] is the checked twin.
pub fn tet_box(n: [usize; 3], size: Vector3<f64>) -> TetMesh {
    try_tet_box(n, size).unwrap_or_else(|e| panic!("tet_box: {e}"))
}

/// [`tet_box`], checked: [`Error::InvalidParameter`] for a zero count
/// (`"n[0]"`, ...), an extent that is not finite and positive
/// (`"size.x"`, ...), or a mesh whose size overflows or cannot be allocated
/// (`"n"`), before anything is allocated.
pub fn try_tet_box(n: [usize; 3], size: Vector3<f64>) -> Result<TetMesh> {
    let (num_vertices, num_tets) = checked_sizes(&n, size.as_slice(), 6)?;
    let [nx, ny, nz] = n;
    let id = |i: usize, j: usize, k: usize| i + (nx + 1) * (j + (ny + 1) * k);
    let mut tets = reserve(num_tets)?;
    let mut vertices = reserve(num_vertices)?;
    for k in 0..=nz {
        for j in 0..=ny {
            for i in 0..=nx {
                vertices.push(Vector3::new(
                    size.x * i as f64 / nx as f64,
                    size.y * j as f64 / ny as f64,
                    size.z * k as f64 / nz as f64,
                ));
            }
        }
    }
    const PERMUTATIONS: [[usize; 3]; 6] = [
        [0, 1, 2],
        [0, 2, 1],
        [1, 0, 2],
        [1, 2, 0],
        [2, 0, 1],
        [2, 1, 0],
    ];
    for k in 0..nz {
        for j in 0..ny {
            for i in 0..nx {
                for p in PERMUTATIONS {
                    // Walk from corner (0,0,0) to (1,1,1) of the cube, one
                    // axis at a time in the order p.
                    let mut c = [0usize; 3];
                    let mut t = [id(i, j, k); 4];
                    for (step, &axis) in p.iter().enumerate() {
                        c[axis] = 1;
                        t[step + 1] = id(i + c[0], j + c[1], k + c[2]);
                    }
                    let e = |a: usize| vertices[t[a]] - vertices[t[0]];
                    if det(&Matrix3::from_columns(&[e(1), e(2), e(3)])) < 0.0 {
                        t.swap(2, 3);
                    }
                    tets.push(t);
                }
            }
        }
    }
    Ok(TetMesh { vertices, tets })
}

/// A cloth grid in the plane z = 0: `[0, size.x] × [0, size.y]` split into
/// `n[0] × n[1]` squares of 2 triangles each (alternating diagonals), normals
/// along +z. Vertex (i, j) has index `i + (n[0] + 1) j`.
///
/// # Panics
/// As [`tri_rectangle`]; [`try_tri_grid`] is the checked twin.
pub fn tri_grid(n: [usize; 2], size: Vector2<f64>) -> TriMesh {
    try_tri_grid(n, size).unwrap_or_else(|e| panic!("tri_grid: {e}"))
}

/// [`tri_grid`], checked (errors as [`try_tri_rectangle`]).
pub fn try_tri_grid(n: [usize; 2], size: Vector2<f64>) -> Result<TriMesh> {
    let flat = try_tri_rectangle(n, size)?;
    Ok(TriMesh {
        vertices: flat
            .vertices
            .iter()
            .map(|p| Vector3::new(p.x, p.y, 0.0))
            .collect(),
        triangles: flat.triangles,
    })
}

/// A rectangle `[0, size.x] × [0, size.y]` split into `n[0] × n[1]` squares of
/// 2 counter-clockwise triangles each, with alternating diagonals. Vertex
/// (i, j) has index `i + (n[0] + 1) j`.
///
/// # Panics
/// If a count is zero, an extent is not finite and positive, or the mesh
/// is too large for memory; [`try_tri_rectangle`] is the checked twin.
pub fn tri_rectangle(n: [usize; 2], size: Vector2<f64>) -> TriMesh2 {
    try_tri_rectangle(n, size).unwrap_or_else(|e| panic!("tri_rectangle: {e}"))
}

/// [`tri_rectangle`], checked: [`Error::InvalidParameter`] for a zero count
/// (`"n[0]"`, `"n[1]"`), an extent that is not finite and positive
/// (`"size.x"`, `"size.y"`), or a mesh whose size overflows or cannot be
/// allocated (`"n"`), before anything is allocated.
pub fn try_tri_rectangle(n: [usize; 2], size: Vector2<f64>) -> Result<TriMesh2> {
    let (num_vertices, num_triangles) = checked_sizes(&n, size.as_slice(), 2)?;
    let [nx, ny] = n;
    let id = |i: usize, j: usize| i + (nx + 1) * j;
    let mut triangles = reserve(num_triangles)?;
    let mut vertices = reserve(num_vertices)?;
    for j in 0..=ny {
        for i in 0..=nx {
            vertices.push(Vector2::new(
                size.x * i as f64 / nx as f64,
                size.y * j as f64 / ny as f64,
            ));
        }
    }
    for j in 0..ny {
        for i in 0..nx {
            let (a, b, c, d) = (id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j + 1));
            if (i + j) % 2 == 0 {
                triangles.push([a, b, c]);
                triangles.push([a, c, d]);
            } else {
                triangles.push([a, b, d]);
                triangles.push([b, c, d]);
            }
        }
    }
    Ok(TriMesh2 {
        vertices,
        triangles,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tet_box_is_positively_oriented_and_fills_the_volume() {
        let m = tet_box([3, 2, 2], Vector3::new(3.0, 1.0, 2.0));
        assert_eq!(m.tets.len(), 6 * 12);
        assert_eq!(m.vertices.len(), 4 * 3 * 3);
        let volume: f64 = m
            .tets
            .iter()
            .map(|t| {
                let e = |a: usize| m.vertices[t[a]] - m.vertices[t[0]];
                let v = det(&Matrix3::from_columns(&[e(1), e(2), e(3)])) / 6.0;
                assert!(v > 0.0);
                v
            })
            .sum();
        assert!((volume - 6.0).abs() < 1e-12);
        // Boundary of a box: 2 triangles per boundary square.
        let squares = 2 * (3 * 2 + 3 * 2 + 2 * 2);
        assert_eq!(m.boundary().len(), 2 * squares);
    }

    #[test]
    fn tri_rectangle_is_counter_clockwise() {
        let m = tri_rectangle([4, 3], Vector2::new(2.0, 1.5));
        assert_eq!(m.triangles.len(), 24);
        let area: f64 = m
            .triangles
            .iter()
            .map(|t| {
                let (a, b, c) = (m.vertices[t[0]], m.vertices[t[1]], m.vertices[t[2]]);
                let cross = (b - a).perp(&(c - a));
                assert!(cross > 0.0);
                cross / 2.0
            })
            .sum();
        assert!((area - 3.0).abs() < 1e-12);
    }
}
