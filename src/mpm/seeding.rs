//! Seeding particles: a box on a regular sub-lattice, or a tet mesh with
//! volume-weighted samples per tet (so one [`TetMesh`] scene runs by FEM or
//! by MPM). Mass is density × volume.

use super::particles::Particle;
use super::stepper::Mpm;
use crate::error::{Error, Result, ensure_finite, positive_parameter};
use crate::mesh::TetMesh;
use nalgebra::{Matrix3, Vector3};
use std::ops::Range;

impl Mpm {
    /// Fills the box [`lo`, `hi`] with particles of `material` on a lattice
    /// of `per_axis` particles per grid cell and axis (2 gives the usual 8
    /// per cell), each of volume (Δx / per_axis)³ and mass `density` × that.
    /// Returns the new particles' index range.
    ///
    /// # Errors
    /// [`Error::NonFinite`] / [`Error::InvalidParameter`] for bad input
    /// (`"per_axis"` 0, `"density"`, an empty box),
    /// [`Error::IndexOutOfRange`] for an unknown material,
    /// [`Error::InvalidInput`] when a particle falls outside the grid.
    pub fn seed_box(
        &mut self,
        material: u32,
        lo: Vector3<f64>,
        hi: Vector3<f64>,
        per_axis: usize,
        density: f64,
    ) -> Result<Range<usize>> {
        ensure_finite(lo.iter().chain(hi.iter()), || {
            format!("seed box {lo:?}–{hi:?}")
        })?;
        positive_parameter("density", density)?;
        if per_axis == 0 {
            return Err(Error::InvalidParameter {
                name: "per_axis",
                value: 0.0,
                reason: "at least one particle per cell and axis",
            });
        }
        let h = self.grid().dx() / per_axis as f64;
        let count = (hi - lo).map(|l| (l / h).round().max(0.0) as usize);
        if count.iter().any(|&c| c == 0) {
            return Err(Error::InvalidParameter {
                name: "box",
                value: (hi - lo).min(),
                reason: "the seed box must be at least one particle spacing wide on every axis",
            });
        }
        let state = self.initial_state(material)?;
        let volume = h * h * h;
        let mut new = Vec::with_capacity(count.iter().product());
        for i in 0..count[0] {
            for j in 0..count[1] {
                for k in 0..count[2] {
                    let x = lo + Vector3::new(i as f64 + 0.5, j as f64 + 0.5, k as f64 + 0.5) * h;
                    new.push(Particle::at_rest(
                        x,
                        density * volume,
                        volume,
                        material,
                        state,
                    ));
                }
            }
        }
        self.push_particles(new)
    }

    /// Samples every tet of `mesh` with n = max(1, round(V / v₀)) points of
    /// volume V / n each, v₀ = (Δx / per_axis)³, so the particles' volumes
    /// sum to the mesh's exactly. The points are a deterministic
    /// low-discrepancy set (the R₃ sequence of Roberts, folded into the tet
    /// as in Rocchini and Cignoni, "Generating random points in a
    /// tetrahedron", 2000); mass is `density` × volume.
    ///
    /// # Errors
    /// As [`seed_box`](Self::seed_box); [`Error::IndexOutOfRange`] for a bad
    /// tet index and [`Error::Degenerate`] for a tet of volume ≤ 0 (naming
    /// it).
    pub fn seed_tet_mesh(
        &mut self,
        material: u32,
        mesh: &TetMesh,
        per_axis: usize,
        density: f64,
    ) -> Result<Range<usize>> {
        crate::mesh::check_positions(&mesh.vertices)?;
        crate::mesh::check_indices(&mesh.tets, mesh.vertices.len(), "tet")?;
        positive_parameter("density", density)?;
        if per_axis == 0 {
            return Err(Error::InvalidParameter {
                name: "per_axis",
                value: 0.0,
                reason: "at least one particle per cell and axis",
            });
        }
        let state = self.initial_state(material)?;
        let v0 = (self.grid().dx() / per_axis as f64).powi(3);
        let mut new = Vec::new();
        // R₃: the golden ratio's three-dimensional generalization.
        let phi = 1.220_744_084_605_759_5_f64;
        let alpha = Vector3::new(1.0 / phi, 1.0 / (phi * phi), 1.0 / (phi * phi * phi));
        for (e, t) in mesh.tets.iter().enumerate() {
            let x = t.map(|v| mesh.vertices[v]);
            let volume =
                Matrix3::from_columns(&[x[1] - x[0], x[2] - x[0], x[3] - x[0]]).determinant() / 6.0;
            if volume.is_nan() || volume <= 0.0 {
                return Err(Error::Degenerate(format!(
                    "tet {e} has volume {volume} (seeding MPM particles needs > 0)"
                )));
            }
            let n = ((volume / v0).round() as usize).max(1);
            for s in 0..n {
                // One sample: the centroid; more: R₃ points 1..=n.
                let b = if n == 1 {
                    Vector3::repeat(0.25)
                } else {
                    fold_into_tet(
                        (Vector3::repeat(0.5) + alpha * (s + 1) as f64).map(|c| c.fract()),
                    )
                };
                let p = x[0] * (1.0 - b.sum()) + x[1] * b[0] + x[2] * b[1] + x[3] * b[2];
                let v = volume / n as f64;
                new.push(Particle::at_rest(p, density * v, v, material, state));
            }
        }
        self.push_particles(new)
    }

    /// One particle of `material` at each of `points`, each of volume
    /// `volume` and mass `density` × `volume` (for shapes the other seeders
    /// do not make: filter a lattice, or place random points).
    ///
    /// # Errors
    /// As [`seed_box`](Self::seed_box) (`"volume"` must be finite and > 0).
    pub fn seed_points(
        &mut self,
        material: u32,
        points: &[Vector3<f64>],
        volume: f64,
        density: f64,
    ) -> Result<Range<usize>> {
        crate::mesh::check_positions(points)?;
        positive_parameter("volume", volume)?;
        positive_parameter("density", density)?;
        let state = self.initial_state(material)?;
        let new = points
            .iter()
            .map(|&x| Particle::at_rest(x, density * volume, volume, material, state))
            .collect();
        self.push_particles(new)
    }

    fn initial_state(&self, material: u32) -> Result<f64> {
        self.material(material)
            .map(|m| m.initial_state())
            .ok_or(Error::IndexOutOfRange {
                index: material as usize,
                len: self.num_materials(),
                context: "MPM material to seed".into(),
            })
    }
}

/// Barycentric coordinates (of vertices 1, 2, 3) of the unit-cube point `u`
/// folded into the unit tet, measure-preserving.
fn fold_into_tet(u: Vector3<f64>) -> Vector3<f64> {
    let (mut s, mut t, mut w) = (u[0], u[1], u[2]);
    if s + t > 1.0 {
        s = 1.0 - s;
        t = 1.0 - t;
    }
    if t + w > 1.0 {
        let tmp = w;
        w = 1.0 - s - t;
        t = 1.0 - tmp;
    } else if s + t + w > 1.0 {
        let tmp = w;
        w = s + t + w - 1.0;
        s = 1.0 - t - tmp;
    }
    Vector3::new(s, t, w)
}
