//! Pictures: a small orthographic software rasterizer with flat shading.
//!
//! Enough to look at a simulation without leaving the terminal: project a
//! triangle surface (a cloth, the boundary of a tet mesh, a ground quad)
//! orthographically, shade each triangle by its normal (two-sided Lambert),
//! resolve visibility with a depth buffer, and write a PNG.
//!
//! ```no_run
//! use ergon::mesh::tet_box;
//! use ergon::render::{Camera, Canvas};
//! use nalgebra::Vector3;
//!
//! let mesh = tet_box([4, 4, 4], Vector3::new(1.0, 1.0, 1.0));
//! let camera = Camera::fit(&mesh.vertices, 0.6, 0.4);
//! let mut canvas = Canvas::new(320, 240);
//! canvas.draw(&camera, &mesh.vertices, &mesh.boundary(), [0.9, 0.4, 0.3]);
//! canvas.save_png("cube.png")?;
//! # Ok::<(), ergon::Error>(())
//! ```

use crate::error::{Error, Result};
use nalgebra::Vector3;
use std::io::Write;
use std::path::Path;

/// An orthographic camera looking at `center` from the direction given by
/// `azimuth` (about +z, from +x) and `elevation` (above the xy-plane), both in
/// radians, with +z up on screen. `half_height` is half the visible height in
/// world units.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Camera {
    /// The point at the image center.
    pub center: Vector3<f64>,
    /// Rotation of the view direction about +z, from +x (radians).
    pub azimuth: f64,
    /// Angle of the view direction above the xy-plane (radians).
    pub elevation: f64,
    /// Half the visible height, in world units.
    pub half_height: f64,
}

impl Camera {
    /// A camera that frames all `points` (with a 10 % margin) from the
    /// given direction.
    pub fn fit(points: &[Vector3<f64>], azimuth: f64, elevation: f64) -> Self {
        let mut cam = Self {
            center: Vector3::zeros(),
            azimuth,
            elevation,
            half_height: 1.0,
        };
        let finite = points.iter().filter(|p| p.iter().all(|v| v.is_finite()));
        let (lo, hi) = finite.fold(
            (
                Vector3::repeat(f64::INFINITY),
                Vector3::repeat(f64::NEG_INFINITY),
            ),
            |(lo, hi), p| (lo.inf(p), hi.sup(p)),
        );
        if lo.x <= hi.x {
            cam.center = (lo + hi) * 0.5;
            let (right, up, _) = cam.basis();
            let extent = points
                .iter()
                .filter(|p| p.iter().all(|v| v.is_finite()))
                .map(|p| {
                    let d = p - cam.center;
                    d.dot(&up).abs().max(d.dot(&right).abs() * 0.75)
                })
                .fold(0.0, f64::max);
            cam.half_height = (extent * 1.1).max(1e-9);
        }
        cam
    }

    /// Orthonormal (right, up, toward-viewer) vectors of the view.
    pub fn basis(&self) -> (Vector3<f64>, Vector3<f64>, Vector3<f64>) {
        let (sa, ca) = self.azimuth.sin_cos();
        let (se, ce) = self.elevation.sin_cos();
        let toward = Vector3::new(ce * ca, ce * sa, se);
        let right = Vector3::new(-sa, ca, 0.0);
        let up = toward.cross(&right);
        (right, up, toward)
    }
}

/// An RGB image with a depth buffer.
#[derive(Debug, Clone)]
pub struct Canvas {
    width: usize,
    height: usize,
    rgb: Vec<u8>,
    depth: Vec<f64>,
}

impl Canvas {
    /// A `width × height` canvas with a light vertical gradient background.
    pub fn new(width: usize, height: usize) -> Self {
        let mut rgb = Vec::with_capacity(3 * width * height);
        for y in 0..height {
            let t = y as f64 / height.max(1) as f64;
            let c = (235.0 - 40.0 * t) as u8;
            for _ in 0..width {
                rgb.extend_from_slice(&[c, c, (c as f64 * 1.03).min(255.0) as u8]);
            }
        }
        Self {
            width,
            height,
            rgb,
            depth: vec![f64::NEG_INFINITY; width * height],
        }
    }

    /// Width in pixels.
    pub fn width(&self) -> usize {
        self.width
    }

    /// Height in pixels.
    pub fn height(&self) -> usize {
        self.height
    }

    /// The color of pixel (x, y), y counted from the top.
    ///
    /// # Panics
    /// If x ≥ width or y ≥ height (never a silently wrapped neighbour);
    /// [`get_pixel`](Self::get_pixel) is the checked twin.
    pub fn pixel(&self, x: usize, y: usize) -> [u8; 3] {
        self.get_pixel(x, y).unwrap_or_else(|| {
            panic!(
                "pixel ({x}, {y}) outside the {} x {} canvas",
                self.width, self.height
            )
        })
    }

    /// The color of pixel (x, y), or `None` outside the canvas.
    pub fn get_pixel(&self, x: usize, y: usize) -> Option<[u8; 3]> {
        if x >= self.width || y >= self.height {
            return None;
        }
        let i = 3 * (y * self.width + x);
        Some([self.rgb[i], self.rgb[i + 1], self.rgb[i + 2]])
    }

    /// Draws triangles with flat two-sided Lambert shading in `color`
    /// (linear RGB in [0, 1]). Triangles with a non-finite or out-of-range
    /// vertex are skipped.
    pub fn draw(
        &mut self,
        camera: &Camera,
        vertices: &[Vector3<f64>],
        triangles: &[[usize; 3]],
        color: [f64; 3],
    ) {
        let (right, up, toward) = camera.basis();
        let light = (toward * 0.8 + up * 0.5 + right * 0.3).normalize();
        let scale = self.height as f64 / (2.0 * camera.half_height);
        let (cx, cy) = (self.width as f64 / 2.0, self.height as f64 / 2.0);
        let project = |p: &Vector3<f64>| {
            let d = p - camera.center;
            (
                cx + d.dot(&right) * scale,
                cy - d.dot(&up) * scale,
                d.dot(&toward),
            )
        };
        for t in triangles {
            let Some(p) = t
                .iter()
                .map(|&i| vertices.get(i).filter(|v| v.iter().all(|c| c.is_finite())))
                .collect::<Option<Vec<_>>>()
            else {
                continue;
            };
            let n = (p[1] - p[0]).cross(&(p[2] - p[0]));
            let Some(n) = n.try_normalize(0.0) else {
                continue;
            };
            let shade = 0.25 + 0.75 * n.dot(&light).abs();
            let rgb = color.map(|c| (255.0 * (c * shade).clamp(0.0, 1.0)) as u8);
            let q = [project(p[0]), project(p[1]), project(p[2])];
            self.fill(q, rgb);
        }
    }

    /// Rasterizes one projected triangle (screen x, screen y, depth).
    fn fill(&mut self, q: [(f64, f64, f64); 3], rgb: [u8; 3]) {
        let edge = |a: (f64, f64, f64), b: (f64, f64, f64), x: f64, y: f64| {
            (b.0 - a.0) * (y - a.1) - (b.1 - a.1) * (x - a.0)
        };
        let area = edge(q[0], q[1], q[2].0, q[2].1);
        if area.abs() < 1e-12 {
            return;
        }
        let x0 = q
            .iter()
            .map(|p| p.0)
            .fold(f64::INFINITY, f64::min)
            .floor()
            .max(0.0) as usize;
        let y0 = q
            .iter()
            .map(|p| p.1)
            .fold(f64::INFINITY, f64::min)
            .floor()
            .max(0.0) as usize;
        let x1 = (q
            .iter()
            .map(|p| p.0)
            .fold(f64::NEG_INFINITY, f64::max)
            .ceil())
        .min(self.width as f64 - 1.0);
        let y1 = (q
            .iter()
            .map(|p| p.1)
            .fold(f64::NEG_INFINITY, f64::max)
            .ceil())
        .min(self.height as f64 - 1.0);
        if x1 < 0.0 || y1 < 0.0 {
            return;
        }
        for y in y0..=y1 as usize {
            for x in x0..=x1 as usize {
                let (px, py) = (x as f64 + 0.5, y as f64 + 0.5);
                let w0 = edge(q[1], q[2], px, py) / area;
                let w1 = edge(q[2], q[0], px, py) / area;
                let w2 = 1.0 - w0 - w1;
                if w0 < 0.0 || w1 < 0.0 || w2 < 0.0 {
                    continue;
                }
                let z = w0 * q[0].2 + w1 * q[1].2 + w2 * q[2].2;
                let i = y * self.width + x;
                if z > self.depth[i] {
                    self.depth[i] = z;
                    self.rgb[3 * i..3 * i + 3].copy_from_slice(&rgb);
                }
            }
        }
    }

    /// Encodes the canvas as PNG into `w`.
    pub fn write_png(&self, w: impl Write) -> Result<()> {
        let mut encoder = png::Encoder::new(w, self.width as u32, self.height as u32);
        encoder.set_color(png::ColorType::Rgb);
        encoder.set_depth(png::BitDepth::Eight);
        let io = |e: png::EncodingError| match e {
            png::EncodingError::IoError(e) => Error::from(e),
            other => Error::InvalidInput(format!("PNG encoding: {other}")),
        };
        let mut writer = encoder.write_header().map_err(io)?;
        writer.write_image_data(&self.rgb).map_err(io)
    }

    /// Writes the canvas as a PNG file (creating parent folders).
    pub fn save_png(&self, path: impl AsRef<Path>) -> Result<()> {
        let path = path.as_ref();
        if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
            std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, &e))?;
        }
        let file = std::fs::File::create(path).map_err(|e| Error::io(path, &e))?;
        // Flushed explicitly: a BufWriter dropped with data still buffered
        // would lose a write error (a full disk) silently.
        let mut w = std::io::BufWriter::new(file);
        self.write_png(&mut w).map_err(|e| e.at_path(path))?;
        w.flush().map_err(|e| Error::io(path, &e))
    }
}

/// A square ground quad of half-size `half` centered at `center` in the
/// plane z = `center.z`, as 4 vertices and 2 triangles (for [`Canvas::draw`]).
pub fn ground_quad(center: Vector3<f64>, half: f64) -> (Vec<Vector3<f64>>, Vec<[usize; 3]>) {
    let v = [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)]
        .map(|(a, b)| center + Vector3::new(a * half, b * half, 0.0));
    (v.to_vec(), vec![[0, 1, 2], [0, 2, 3]])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_triangle_facing_the_camera_covers_the_center_and_occludes_one_behind() {
        let cam = Camera {
            center: Vector3::zeros(),
            azimuth: 0.0,
            elevation: 0.0,
            half_height: 1.0,
        };
        let mut c = Canvas::new(64, 64);
        let background = c.pixel(32, 32);
        // Camera looks along −x: triangles in planes x = const.
        let front = [
            Vector3::new(1.0, -0.5, -0.5),
            Vector3::new(1.0, 0.5, -0.5),
            Vector3::new(1.0, 0.0, 0.5),
        ];
        let back = front.map(|p| p - Vector3::new(2.0, 0.0, 0.0));
        c.draw(&cam, &back, &[[0, 1, 2]], [0.0, 0.0, 1.0]);
        c.draw(&cam, &front, &[[0, 1, 2]], [1.0, 0.0, 0.0]);
        let center = c.pixel(32, 32);
        assert_ne!(center, background);
        assert!(
            center[0] > 100 && center[2] == 0,
            "front (red) wins: {center:?}"
        );
        // A corner far outside the triangle keeps the background.
        assert_eq!(c.pixel(1, 1), Canvas::new(64, 64).pixel(1, 1));
        // Drawing order does not matter: depth test.
        let mut d = Canvas::new(64, 64);
        d.draw(&cam, &front, &[[0, 1, 2]], [1.0, 0.0, 0.0]);
        d.draw(&cam, &back, &[[0, 1, 2]], [0.0, 0.0, 1.0]);
        assert_eq!(d.pixel(32, 32), center);
    }

    #[test]
    fn png_has_signature_and_non_finite_vertices_are_skipped() {
        let mut c = Canvas::new(8, 8);
        let cam = Camera::fit(&[Vector3::zeros(), Vector3::repeat(1.0)], 0.3, 0.3);
        let bad = [Vector3::zeros(), Vector3::repeat(f64::NAN), Vector3::x()];
        c.draw(&cam, &bad, &[[0, 1, 2], [0, 1, 7]], [1.0, 1.0, 1.0]);
        let mut bytes = Vec::new();
        c.write_png(&mut bytes).unwrap();
        assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n");
    }
}
