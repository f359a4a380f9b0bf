//! Tetrahedral bodies for a [`System`]: linear [`Tet4`] elements with a
//! material and lumped masses, from vertex indices or a whole [`TetMesh`].
//!
//! These builders sit on top of the system's core (vertices, terms, masses):
//! [`System`] itself knows neither meshes nor element types.

use crate::density::EnergyDensity;
use crate::error::{Error, Result};
use crate::mesh::TetMesh;
use crate::system::System;
use crate::term::Elements;
use crate::tet4::Tet4;
use std::ops::Range;

impl System {
    /// Adds linear tetrahedra with material `material` on existing vertices,
    /// whose *current* positions are the rest shape, and lumps
    /// `density` × V/4 mass onto each vertex of every tet of rest volume V.
    /// Returns the index of the new term.
    ///
    /// Errors: [`Error::InvalidParameter`] for a non-finite or non-positive
    /// density, [`Error::IndexOutOfRange`] / [`Error::Degenerate`] naming
    /// the offending tet.
    pub fn add_tets<M: EnergyDensity + Clone + 'static>(
        &mut self,
        name: impl Into<String>,
        tets: &[[usize; 4]],
        material: M,
        density: f64,
    ) -> Result<usize> {
        let name = name.into();
        if !density.is_finite() || density <= 0.0 {
            return Err(Error::InvalidParameter {
                name: "density",
                value: density,
                reason: "mass density must be finite and > 0",
            });
        }
        let n = self.num_vertices();
        let mut stencils = Vec::with_capacity(tets.len());
        for (e, t) in tets.iter().enumerate() {
            if let Some(&v) = t.iter().find(|&&v| v >= n) {
                return Err(Error::IndexOutOfRange {
                    index: v,
                    len: n,
                    context: format!("tet {e} of term `{name}`"),
                });
            }
            let rest = t.map(|v| self.position(v));
            let tet = Tet4::new(&rest, material.clone()).map_err(|err| match err {
                Error::Degenerate(msg) => {
                    Error::Degenerate(format!("tet {e} of term `{name}`: {msg}"))
                }
                other => other,
            })?;
            stencils.push(tet);
        }
        let term = Elements::new(name, tets.to_vec(), stencils)?;
        let masses: Vec<(usize, f64)> = term
            .indices()
            .iter()
            .zip(term.stencils())
            .flat_map(|(t, s)| {
                let m = density * s.rest_volume() / 4.0;
                t.iter().map(move |&v| (v, m))
            })
            .collect();
        let id = self.add_term(Box::new(term))?;
        for (v, m) in masses {
            self.add_mass(v, m)?;
        }
        Ok(id)
    }

    /// Appends the vertices of `mesh` and adds its tets (see
    /// [`add_tets`](Self::add_tets)); returns the new vertices' range.
    pub fn add_tet_mesh<M: EnergyDensity + Clone + 'static>(
        &mut self,
        name: impl Into<String>,
        mesh: &TetMesh,
        material: M,
        density: f64,
    ) -> Result<Range<usize>> {
        let range = self.add_vertices(&mesh.vertices)?;
        let tets: Vec<[usize; 4]> = mesh
            .tets
            .iter()
            .map(|t| t.map(|v| v + range.start))
            .collect();
        if let Err(err) = self.add_tets(name, &tets, material, density) {
            self.truncate_vertices(range.start);
            return Err(err);
        }
        Ok(range)
    }
}
