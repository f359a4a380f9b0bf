//! The surface primitives that take part in contact.

use crate::error::{Error, Result};
use crate::mesh::TetMesh;

/// Triangles, their edges and vertices, in global vertex indices: the
/// boundary of tet meshes, cloth triangles, or both in one system.
///
/// Edges are the unique edges of the triangles, sorted; vertices the unique
/// vertices, sorted. Point–triangle pairs are formed between every surface
/// vertex and triangle, edge–edge pairs between edges, skipping pairs that
/// share a vertex.
///
/// ```
/// use ergon::contact::surface::ContactSurface;
/// use ergon::mesh::tet_box;
/// use nalgebra::Vector3;
///
/// let cube = tet_box([1, 1, 1], Vector3::new(1.0, 1.0, 1.0));
/// let s = ContactSurface::from_tet_mesh(&cube, 0);
/// assert_eq!(s.triangles().len(), 12);   // 6 faces × 2
/// assert_eq!(s.edges().len(), 18);       // 12 cube edges + 6 diagonals
/// assert_eq!(s.vertices().len(), 8);
/// ```
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ContactSurface {
    triangles: Vec<[usize; 3]>,
    edges: Vec<[usize; 2]>,
    vertices: Vec<usize>,
}

impl ContactSurface {
    /// An empty surface.
    pub fn new() -> Self {
        Self::default()
    }

    /// The surface of triangles `triangles` (global vertex indices).
    ///
    /// Errors: [`Error::Degenerate`] for a triangle that repeats a vertex.
    pub fn from_triangles(triangles: &[[usize; 3]]) -> Result<Self> {
        let mut s = Self::new();
        s.add_triangles(triangles)?;
        Ok(s)
    }

    /// The boundary triangles of `mesh`, its vertex indices shifted by
    /// `offset` (the start of its vertices in the system).
    pub fn from_tet_mesh(mesh: &TetMesh, offset: usize) -> Self {
        let tris: Vec<[usize; 3]> = mesh
            .boundary()
            .iter()
            .map(|t| t.map(|v| v + offset))
            .collect();
        Self::from_triangles(&tris).expect("tet mesh boundary faces have 3 vertices")
    }

    /// Adds triangles (global indices), e.g. another body's surface.
    ///
    /// Errors: [`Error::Degenerate`] for a triangle that repeats a vertex.
    pub fn add_triangles(&mut self, triangles: &[[usize; 3]]) -> Result<()> {
        for (i, t) in triangles.iter().enumerate() {
            if t[0] == t[1] || t[1] == t[2] || t[0] == t[2] {
                return Err(Error::Degenerate(format!(
                    "contact triangle {i} repeats a vertex: {t:?}"
                )));
            }
        }
        self.triangles.extend_from_slice(triangles);
        let mut edges: Vec<[usize; 2]> = self
            .triangles
            .iter()
            .flat_map(|t| [[t[0], t[1]], [t[1], t[2]], [t[2], t[0]]])
            .map(|[a, b]| [a.min(b), a.max(b)])
            .collect();
        edges.sort_unstable();
        edges.dedup();
        self.edges = edges;
        let mut vertices: Vec<usize> = self.triangles.iter().flatten().copied().collect();
        vertices.sort_unstable();
        vertices.dedup();
        self.vertices = vertices;
        Ok(())
    }

    /// Appends another surface.
    pub fn extend(&mut self, other: &ContactSurface) {
        self.add_triangles(&other.triangles)
            .expect("triangles were checked when added");
    }

    /// The triangles.
    pub fn triangles(&self) -> &[[usize; 3]] {
        &self.triangles
    }

    /// The unique edges (sorted, each `[a, b]` with a < b).
    pub fn edges(&self) -> &[[usize; 2]] {
        &self.edges
    }

    /// The unique vertices (sorted).
    pub fn vertices(&self) -> &[usize] {
        &self.vertices
    }

    /// The largest vertex index + 1 (0 when empty).
    pub fn vertex_bound(&self) -> usize {
        self.vertices.last().map_or(0, |v| v + 1)
    }
}
