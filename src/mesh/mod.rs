//! Meshes: the discretization of the real world into vertices and simplices.
//!
//! Plain data (vertex positions and index arrays); the assembly is the only
//! part of ergon that turns them into energy terms.
//!
//! # Files
//! | format | read | write |
//! |---|---|---|
//! | Gmsh `.msh` ASCII v2, v4.1 | [`parse_msh`], [`read_msh`] | [`write_msh`], [`save_msh`] |
//! | TetGen `.node` + `.ele` | [`parse_tetgen`], [`read_tetgen`] | [`write_tetgen`], [`save_tetgen`] |
//! | Wavefront `.obj` | [`parse_obj`], [`read_obj`] | [`write_obj`], [`save_obj`], [`Surface::write_obj`] |
//! | VTK `.vtu` + `.pvd` (ParaView) | — | [`write_vtu`], [`write_pvd`], [`VtuSeries`] |
//!
//! `parse_*` take the file's contents as `&str` and are pure; `read_*` read
//! a path. No reader panics: any malformed input gives a [`ParseError`]
//! with the format, the 1-based line number and a typed [`ParseErrorKind`]
//! (converted into [`crate::Error::Parse`] by the path functions and by
//! `?`). `write_*` take any [`std::io::Write`], `save_*` a path; they
//! reject NaN or infinite coordinates and out-of-range indices, and write
//! floats in their shortest round-trip form, so reading a written file back
//! gives the same `f64` bits.

mod generate;
mod msh;
mod obj;
mod parse;
mod tetgen;
mod vtk;

pub use generate::{
    tet_box, tri_grid, tri_rectangle, try_tet_box, try_tri_grid, try_tri_rectangle,
};
pub use msh::{Msh, MshVersion, parse_msh, read_msh, save_msh, write_msh};
pub use obj::{Surface, parse_obj, read_obj, save_obj, write_obj};
pub use parse::{Format, ParseError, ParseErrorKind};
pub use tetgen::{parse_tetgen, read_tetgen, save_tetgen, write_tetgen};
pub use vtk::{
    Field, FieldData, VtkCell, VtkPoint, VtuSeries, save_pvd, save_vtu, write_pvd, write_vtu,
};

use crate::error::{Error, Result, ensure_finite};
use nalgebra::{Vector2, Vector3};

/// [`Error::NonFinite`] unless every coordinate of point `i` is finite.
pub(crate) fn check_point(i: usize, p: &[f64]) -> Result<()> {
    ensure_finite(p, || format!("position of vertex {i}: {p:?}"))
}

/// [`Error::NonFinite`] unless every vertex position is finite.
pub(crate) fn check_positions(vertices: &[Vector3<f64>]) -> Result<()> {
    for (i, p) in vertices.iter().enumerate() {
        check_point(i, p.as_slice())?;
    }
    Ok(())
}

/// [`Error::IndexOutOfRange`] unless every index of every element is below
/// `len`.
pub(crate) fn check_indices<const N: usize>(
    elements: &[[usize; N]],
    len: usize,
    what: &str,
) -> Result<()> {
    for (e, element) in elements.iter().enumerate() {
        if let Some(&index) = element.iter().find(|&&i| i >= len) {
            return Err(Error::IndexOutOfRange {
                index,
                len,
                context: format!("{what} {e}"),
            });
        }
    }
    Ok(())
}

/// A tetrahedral volume mesh.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct TetMesh {
    /// Vertex positions.
    pub vertices: Vec<Vector3<f64>>,
    /// Tetrahedra as 4 vertex indices, positively oriented
    /// (det[x₁ − x₀, x₂ − x₀, x₃ − x₀] > 0) by the generators.
    pub tets: Vec<[usize; 4]>,
}

/// A triangle surface mesh in 3D (cloth, boundary surfaces).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct TriMesh {
    /// Vertex positions.
    pub vertices: Vec<Vector3<f64>>,
    /// Triangles as 3 vertex indices.
    pub triangles: Vec<[usize; 3]>,
}

/// A triangle mesh in the plane (plane-strain elasticity).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct TriMesh2 {
    /// Vertex positions.
    pub vertices: Vec<Vector2<f64>>,
    /// Triangles as 3 vertex indices, counter-clockwise.
    pub triangles: Vec<[usize; 3]>,
}

impl TetMesh {
    /// The boundary surface: every triangle face that belongs to exactly one
    /// tetrahedron, oriented with its normal pointing out of the volume.
    pub fn boundary(&self) -> Vec<[usize; 3]> {
        use std::collections::HashMap;
        let mut count: HashMap<[usize; 3], ([usize; 3], usize)> = HashMap::new();
        for t in &self.tets {
            // Faces opposite each vertex, ordered so the normal points outward
            // for a positively oriented tet.
            for f in [
                [t[1], t[2], t[3]],
                [t[0], t[3], t[2]],
                [t[0], t[1], t[3]],
                [t[0], t[2], t[1]],
            ] {
                let mut key = f;
                key.sort_unstable();
                count.entry(key).or_insert((f, 0)).1 += 1;
            }
        }
        let mut faces: Vec<[usize; 3]> = count
            .into_values()
            .filter(|(_, n)| *n == 1)
            .map(|(f, _)| f)
            .collect();
        faces.sort_unstable();
        faces
    }
}
