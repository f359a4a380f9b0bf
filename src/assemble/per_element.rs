//! Tetrahedra whose material varies per element: a fiber field, graded
//! stiffness, regions of different models of one type.
//!
//! [`System::add_tets`] copies one material onto every tet. A material
//! field instead gives each tet its own value, from a closure that sees the
//! tet ([`TetInfo`]: its number, vertices and rest positions) or from a
//! slice with one material per tet. Under the hood this is what one would
//! build by hand: one [`Tet4`] per tet (each owning its material), one
//! [`Elements`](crate::Elements) term ([`System::add_elements`]) and the
//! lumped masses ρ V/4 per vertex ([`System::add_mass`]).
//!
//! ```
//! use ergon::prelude::*;
//! use ergon::{energies::HolzapfelGasserOgden, mesh::tet_box, System};
//!
//! let mesh = tet_box([3, 1, 1], Vector3::new(3.0, 1.0, 1.0));
//! let base = HolzapfelGasserOgden::new(
//!     Lame::from_young_poisson(1e4, 0.3)?, 2e3, 1.0, 0.0, Vector3::x())?;
//! let mut sys = System::new();
//! // Fibers wound around the x axis, turning with x (a helix).
//! let body = sys.add_tet_mesh_per_element("muscle", &mesh, 1000.0, |tet| {
//!     let c = tet.centroid();
//!     base.with_fiber(Vector3::new(1.0, -(c.z - 0.5), c.y - 0.5))
//! })?;
//! assert_eq!(body.len(), mesh.vertices.len());
//! # Ok::<(), ergon::Error>(())
//! ```

use crate::density::EnergyDensity;
use crate::error::{Error, Result};
use crate::mesh::TetMesh;
use crate::system::System;
use crate::tet4::Tet4;
use nalgebra::Vector3;
use std::ops::Range;

/// What a per-element material closure sees of one tet.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TetInfo {
    /// The tet's number within the call (0-based, the order of `tets`).
    pub index: usize,
    /// Its global vertex indices.
    pub vertices: [usize; 4],
    /// The vertices' rest positions.
    pub rest: [Vector3<f64>; 4],
}

impl TetInfo {
    /// The rest centroid, ¼ Σ Xₐ.
    pub fn centroid(&self) -> Vector3<f64> {
        self.rest.iter().sum::<Vector3<f64>>() / 4.0
    }
}

/// Validates the density and builds one [`Tet4`] per tet, before anything
/// is added to a system. `position(v)` is the rest position of vertex `v`
/// (global index, `v < n`).
fn build_tets<M, F>(
    name: &str,
    tets: &[[usize; 4]],
    n: usize,
    position: impl Fn(usize) -> Vector3<f64>,
    density: f64,
    mut material: F,
) -> Result<Vec<Tet4<M>>>
where
    M: EnergyDensity,
    F: FnMut(&TetInfo) -> Result<M>,
{
    if !density.is_finite() || density <= 0.0 {
        return Err(Error::InvalidParameter {
            name: "density",
            value: density,
            reason: "mass density must be finite and > 0",
        });
    }
    let mut stencils = Vec::with_capacity(tets.len());
    for (e, t) in tets.iter().enumerate() {
        if let Some(&v) = t.iter().find(|&&v| v >= n) {
            return Err(Error::IndexOutOfRange {
                index: v,
                len: n,
                context: format!("tet {e} of term `{name}`"),
            });
        }
        let info = TetInfo {
            index: e,
            vertices: *t,
            rest: t.map(&position),
        };
        let m = material(&info)?;
        let tet = Tet4::new(&info.rest, m).map_err(|err| match err {
            Error::Degenerate(msg) => Error::Degenerate(format!("tet {e} of term `{name}`: {msg}")),
            other => other,
        })?;
        stencils.push(tet);
    }
    Ok(stencils)
}

impl System {
    /// Adds one [`Elements`](crate::Elements) term of built tets and their
    /// lumped masses (vertex by vertex, in tet order).
    fn commit_tets<M: EnergyDensity + 'static>(
        &mut self,
        name: String,
        tets: &[[usize; 4]],
        density: f64,
        stencils: Vec<Tet4<M>>,
    ) -> Result<usize> {
        let masses: Vec<f64> = stencils
            .iter()
            .map(|s| density * s.rest_volume() / 4.0)
            .collect();
        let id = self.add_elements(name, tets.to_vec(), stencils)?;
        for (t, m) in tets.iter().zip(masses) {
            for &v in t {
                self.add_mass(v, m)?;
            }
        }
        Ok(id)
    }

    /// Adds linear tetrahedra on existing vertices (whose current positions
    /// are the rest shape) with one material per tet, `material(&tet)`, and
    /// lumps `density` × V/4 onto each vertex of every tet of rest volume V.
    /// Returns the index of the new term. The result is the same, bit for
    /// bit, as building the [`Tet4`]s by hand, [`System::add_elements`] and
    /// [`System::add_mass`] per vertex in tet order.
    ///
    /// Errors: [`Error::InvalidParameter`] for a non-finite or non-positive
    /// density; [`Error::IndexOutOfRange`] / [`Error::Degenerate`] naming
    /// the tet and term; the closure's own error, returned as is, for the
    /// first tet whose material it rejects. Nothing is added on error.
    pub fn add_tets_per_element<M, F>(
        &mut self,
        name: impl Into<String>,
        tets: &[[usize; 4]],
        density: f64,
        material: F,
    ) -> Result<usize>
    where
        M: EnergyDensity + 'static,
        F: FnMut(&TetInfo) -> Result<M>,
    {
        let name = name.into();
        let n = self.num_vertices();
        let stencils = build_tets(&name, tets, n, |v| self.position(v), density, material)?;
        self.commit_tets(name, tets, density, stencils)
    }

    /// [`add_tets_per_element`](Self::add_tets_per_element) with the
    /// materials given as a slice, one per tet (`materials.len()` must equal
    /// `tets.len()`, else [`Error::InvalidParameter`]).
    pub fn add_tets_with_materials<M: EnergyDensity + Clone + 'static>(
        &mut self,
        name: impl Into<String>,
        tets: &[[usize; 4]],
        density: f64,
        materials: &[M],
    ) -> Result<usize> {
        if materials.len() != tets.len() {
            return Err(Error::InvalidParameter {
                name: "materials",
                value: materials.len() as f64,
                reason: "one material per tet is needed",
            });
        }
        self.add_tets_per_element(name, tets, density, |t| Ok(materials[t.index].clone()))
    }

    /// Appends the vertices of `mesh` and adds its tets with one material
    /// per tet (see [`add_tets_per_element`](Self::add_tets_per_element);
    /// `TetInfo::vertices` are global indices); returns the new vertices'
    /// range. Nothing is added on error.
    pub fn add_tet_mesh_per_element<M, F>(
        &mut self,
        name: impl Into<String>,
        mesh: &TetMesh,
        density: f64,
        material: F,
    ) -> Result<Range<usize>>
    where
        M: EnergyDensity + 'static,
        F: FnMut(&TetInfo) -> Result<M>,
    {
        let name = name.into();
        let first = self.num_vertices();
        let tets: Vec<[usize; 4]> = mesh.tets.iter().map(|t| t.map(|v| v + first)).collect();
        let n = first + mesh.vertices.len();
        let position = |v: usize| mesh.vertices[v - first];
        let stencils = build_tets(&name, &tets, n, position, density, material)?;
        let range = self.add_vertices(&mesh.vertices)?;
        self.commit_tets(name, &tets, density, stencils)?;
        Ok(range)
    }
}
