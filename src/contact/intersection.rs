//! Independent intersection checks: triangle–triangle intersection by
//! orientation predicates (no distances, no barrier code), brute force over
//! all triangle pairs of a surface.

use nalgebra::Vector3;

/// Signed volume (×6) of the tet (a, b, c, d): > 0 when d is on the side
/// of (a, b, c) that its normal (b − a) × (c − a) points to.
#[inline]
pub fn orient3d(a: &Vector3<f64>, b: &Vector3<f64>, c: &Vector3<f64>, d: &Vector3<f64>) -> f64 {
    (b - a).cross(&(c - a)).dot(&(d - a))
}

/// `true` when the segment p–q crosses the triangle (a, b, c) (closed: a
/// touching configuration counts). Orientations within round-off of zero,
/// |·| ≤ 10⁻¹⁰ L³ (L the largest extent of the five points), count as
/// coplanar: a segment lying in the triangle's plane is not a crossing (flat
/// faces of one body, whose triangles are coplanar up to round-off, would
/// otherwise be reported).
pub fn segment_triangle(
    p: &Vector3<f64>,
    q: &Vector3<f64>,
    a: &Vector3<f64>,
    b: &Vector3<f64>,
    c: &Vector3<f64>,
) -> bool {
    let lo = p.inf(q).inf(a).inf(b).inf(c);
    let hi = p.sup(q).sup(a).sup(b).sup(c);
    let eps = 1e-10 * (hi - lo).max().powi(3);
    let sign = |v: f64| {
        if v > eps {
            1
        } else if v < -eps {
            -1
        } else {
            0
        }
    };
    let (sp, sq) = (sign(orient3d(a, b, c, p)), sign(orient3d(a, b, c, q)));
    if sp * sq > 0 || (sp == 0 && sq == 0) {
        return false;
    }
    let (u, v, w) = (
        sign(orient3d(p, q, a, b)),
        sign(orient3d(p, q, b, c)),
        sign(orient3d(p, q, c, a)),
    );
    (u >= 0 && v >= 0 && w >= 0) || (u <= 0 && v <= 0 && w <= 0)
}

/// `true` when two triangles intersect: an edge of one crosses the other.
pub fn triangles_intersect(t: &[Vector3<f64>; 3], s: &[Vector3<f64>; 3]) -> bool {
    (0..3).any(|i| segment_triangle(&t[i], &t[(i + 1) % 3], &s[0], &s[1], &s[2]))
        || (0..3).any(|i| segment_triangle(&s[i], &s[(i + 1) % 3], &t[0], &t[1], &t[2]))
}

/// The first pair of `triangles` (global vertex indices into the flat
/// positions `x`) that intersect, skipping pairs that share a vertex; brute
/// force with a bounding-box prefilter.
pub fn first_intersection(triangles: &[[usize; 3]], x: &[f64]) -> Option<(usize, usize)> {
    let p = |v: usize| Vector3::new(x[3 * v], x[3 * v + 1], x[3 * v + 2]);
    let tris: Vec<[Vector3<f64>; 3]> = triangles.iter().map(|t| t.map(p)).collect();
    let boxes: Vec<(Vector3<f64>, Vector3<f64>)> = tris
        .iter()
        .map(|t| (t[0].inf(&t[1]).inf(&t[2]), t[0].sup(&t[1]).sup(&t[2])))
        .collect();
    for i in 0..tris.len() {
        for j in i + 1..tris.len() {
            if triangles[i].iter().any(|v| triangles[j].contains(v)) {
                continue;
            }
            let (a, b) = (&boxes[i], &boxes[j]);
            if (0..3).any(|k| a.1[k] < b.0[k] || b.1[k] < a.0[k]) {
                continue;
            }
            if triangles_intersect(&tris[i], &tris[j]) {
                return Some((i, j));
            }
        }
    }
    None
}
