//! Output: particles as VTK point clouds (velocity, J and von Mises per
//! particle, a `.pvd` series through [`VtuSeries`]) and as splats for the
//! PNG renderer.

use super::stepper::Mpm;
use crate::error::Result;
use crate::mesh::{Field, VtuSeries};
#[cfg(feature = "render")]
use crate::render::{Camera, Canvas};
use nalgebra::{Matrix3, Vector3};
use std::path::PathBuf;

/// Per-particle fields for ParaView.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct ParticleFields {
    /// Velocity v.
    pub velocity: Vec<Vector3<f64>>,
    /// J = det F of the elastic deformation gradient.
    pub j: Vec<f64>,
    /// The von Mises stress of the Cauchy stress σ = τ / J.
    pub von_mises: Vec<f64>,
    /// The material index (as a float, for colouring).
    pub material: Vec<f64>,
    /// The plastic state (Jₚ for snow).
    pub plastic: Vec<f64>,
}

impl Mpm {
    /// The particles' output fields.
    pub fn fields(&self) -> ParticleFields {
        let mut out = ParticleFields::default();
        for p in self.particles() {
            let j = p.f.determinant();
            let tau = self.materials[p.material as usize].kirchhoff(&p.f, p.plastic);
            out.velocity.push(p.v);
            out.j.push(j);
            out.von_mises.push(von_mises(&(tau / j)));
            out.material.push(p.material as f64);
            out.plastic.push(p.plastic);
        }
        out
    }

    /// Appends the current particles to `series` as a point cloud (one
    /// `VTK_VERTEX` cell per particle) at the current time; returns the
    /// frame's path.
    ///
    /// # Errors
    /// As [`VtuSeries::write_frame`] (I/O, non-finite positions).
    pub fn write_frame(&self, series: &mut VtuSeries) -> Result<PathBuf> {
        let x: Vec<Vector3<f64>> = self.particles().iter().map(|p| p.x).collect();
        let cells: Vec<[usize; 1]> = (0..x.len()).map(|i| [i]).collect();
        let f = self.fields();
        series.write_frame(
            self.time(),
            &x,
            &cells,
            &[
                Field::vectors("velocity", &f.velocity),
                Field::scalars("J", &f.j),
                Field::scalars("von_mises", &f.von_mises),
                Field::scalars("material", &f.material),
                Field::scalars("plastic", &f.plastic),
            ],
            &[],
        )
    }

    #[cfg(feature = "render")]
    /// Draws the particles of material `material` (all when `None`) as
    /// camera-facing square splats of half-width `radius` in `color`.
    pub fn draw_particles(
        &self,
        canvas: &mut Canvas,
        camera: &Camera,
        material: Option<u32>,
        radius: f64,
        color: [f64; 3],
    ) {
        let points: Vec<Vector3<f64>> = self
            .particles()
            .iter()
            .filter(|p| material.is_none_or(|m| p.material == m))
            .map(|p| p.x)
            .collect();
        let (vertices, triangles) = splats(camera, &points, radius);
        canvas.draw(camera, &vertices, &triangles, color);
    }
}

/// The von Mises stress √(3/2 s : s) of a stress σ, s its deviator.
pub fn von_mises(sigma: &Matrix3<f64>) -> f64 {
    let s = sigma - Matrix3::identity() * (sigma.trace() / 3.0);
    (1.5 * s.norm_squared()).sqrt()
}

#[cfg(feature = "render")]
/// Two triangles per point facing `camera`: a square of half-width
/// `radius` about each point (for [`Canvas::draw`]).
pub fn splats(
    camera: &Camera,
    points: &[Vector3<f64>],
    radius: f64,
) -> (Vec<Vector3<f64>>, Vec<[usize; 3]>) {
    let (right, up, _) = camera.basis();
    let (r, u) = (right * radius, up * radius);
    let mut vertices = Vec::with_capacity(4 * points.len());
    let mut triangles = Vec::with_capacity(2 * points.len());
    for (i, x) in points.iter().enumerate() {
        vertices.extend([x - r - u, x + r - u, x + r + u, x - r + u]);
        let b = 4 * i;
        triangles.push([b, b + 1, b + 2]);
        triangles.push([b, b + 2, b + 3]);
    }
    (vertices, triangles)
}
