//! Shared plumbing of the examples: command line, progress bar, frame output
//! (ParaView .vtu/.pvd, Blender .obj, PNG snapshots) and plots. None of it is
//! physics; each example file holds its scene.
#![allow(dead_code)]

pub mod plot;

use clap::Parser;
use ergon::mesh::{Field, Surface, TetMesh, VtuSeries};
use ergon::prelude::*;
use ergon::render::{Camera, Canvas, ground_quad};
use ergon::{System, Tet4};
use indicatif::{ProgressBar, ProgressStyle};
use std::path::PathBuf;

/// Options every simulation example takes.
#[derive(Parser, Debug, Clone)]
pub struct Args {
    /// Number of frames to simulate.
    #[arg(long)]
    pub frames: Option<usize>,
    /// Time step h in seconds (one step per frame).
    #[arg(long)]
    pub h: Option<f64>,
    /// Output folder (default out/<example>).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Integrator: implicit, linearized, symplectic, rk4, xpbd (where offered).
    #[arg(long)]
    pub integrator: Option<String>,
    /// No progress bar.
    #[arg(long)]
    pub quiet: bool,
}

impl Args {
    /// Parses the command line; sets up `log` (RUST_LOG=debug shows every
    /// solver report).
    pub fn parse_for(name: &str) -> (Self, PathBuf) {
        let _ = env_logger::Builder::from_env(env_logger::Env::default().default_filter_or("warn"))
            .try_init();
        let args = Self::parse();
        let out = args
            .out
            .clone()
            .unwrap_or_else(|| PathBuf::from("out").join(name));
        (args, out)
    }
}

/// The short mode `cargo test --all-targets` runs: the scene `run` of example
/// `name` for 2 frames, no progress bar, into a fresh folder under the
/// system's temporary directory, which must then hold some output (and is
/// removed).
pub fn run_short(
    name: &str,
    run: impl FnOnce(&Args, &std::path::Path) -> Result<()>,
) -> Result<()> {
    let out = std::env::temp_dir().join(format!("ergon-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    let args = Args {
        frames: Some(2),
        h: None,
        out: Some(out.clone()),
        integrator: None,
        quiet: true,
    };
    run(&args, &out)?;
    let files = std::fs::read_dir(&out)?.count();
    std::fs::remove_dir_all(&out)?;
    if files == 0 {
        return Err(Error::InvalidInput(format!(
            "nothing written to {}",
            out.display()
        )));
    }
    Ok(())
}

/// A progress bar over `frames` (hidden with `--quiet`).
pub fn progress(frames: usize, quiet: bool) -> ProgressBar {
    if quiet {
        return ProgressBar::hidden();
    }
    let bar = ProgressBar::new(frames as u64);
    bar.set_style(
        ProgressStyle::with_template("{bar:30} {pos}/{len} frames {per_sec} {msg}")
            .expect("valid template"),
    );
    bar
}

/// Per-vertex positions of the system as points.
pub fn points(sys: &System) -> Vec<Vector3<f64>> {
    (0..sys.num_vertices()).map(|v| sys.position(v)).collect()
}

/// Per-tet energy density ψ(F) and von Mises stress of the Cauchy stress
/// σ = P Fᵀ / J, for ParaView.
pub fn tet_fields<M: EnergyDensity + Clone>(
    mesh: &TetMesh,
    material: &M,
    x: &[Vector3<f64>],
) -> (Vec<f64>, Vec<f64>) {
    mesh.tets
        .iter()
        .map(|t| {
            let rest = t.map(|v| mesh.vertices[v]);
            let tet = Tet4::new(&rest, material.clone()).expect("valid mesh");
            let f = tet.deformation_gradient(&t.map(|v| x[v]));
            let (psi, p) = (material.psi(&f), material.first_piola(&f));
            let sigma = p * f.transpose() / det(&f);
            let s = sigma - Matrix3::identity() * (sigma.trace() / 3.0);
            (psi, (1.5 * norm_squared(&s)).sqrt())
        })
        .unzip()
}

/// Writes frames of a tet mesh: .vtu/.pvd (velocity, ψ, von Mises), the
/// boundary as .obj, and PNG snapshots.
pub struct TetFrames<M> {
    mesh: TetMesh,
    material: M,
    offset: usize,
    series: VtuSeries,
    surface: Surface,
    boundary: Vec<[usize; 3]>,
    out: PathBuf,
    camera: Option<Camera>,
}

impl<M: EnergyDensity + Clone> TetFrames<M> {
    /// Frames of `mesh` (its vertices start at `offset` in the system).
    pub fn new(out: &std::path::Path, mesh: &TetMesh, material: M, offset: usize) -> Result<Self> {
        Ok(Self {
            surface: Surface::boundary(mesh),
            boundary: mesh.boundary(),
            series: VtuSeries::new(out, "frame")?,
            mesh: mesh.clone(),
            material,
            offset,
            out: out.to_path_buf(),
            camera: None,
        })
    }

    /// Writes frame `k` at the system's time; a PNG too when `png` is set.
    pub fn write(&mut self, sys: &System, k: usize, png: bool) -> Result<()> {
        let n = self.mesh.vertices.len();
        let x: Vec<_> = (0..n).map(|v| sys.position(self.offset + v)).collect();
        let v: Vec<_> = (0..n).map(|i| sys.velocity(self.offset + i)).collect();
        let (psi, mises) = tet_fields(&self.mesh, &self.material, &x);
        self.series.write_frame(
            sys.time(),
            &x,
            &self.mesh.tets,
            &[Field::vectors("velocity", &v)],
            &[
                Field::scalars("energy_density", &psi),
                Field::scalars("von_mises", &mises),
            ],
        )?;
        self.surface
            .save_obj(self.out.join(format!("surface_{k:06}.obj")), &x)?;
        if png {
            let cam = *self.camera.get_or_insert_with(|| {
                let mut pts = x.clone();
                pts.extend(ground_quad(Vector3::zeros(), 0.5).0);
                Camera::fit(&pts, 0.7, 0.35)
            });
            snapshot(
                &self.out.join(format!("snapshot_{k:06}.png")),
                &cam,
                &[(&x, &self.boundary, [0.9, 0.35, 0.3])],
                true,
            )?;
        }
        Ok(())
    }
}

/// Positions, triangles and color of one surface to draw.
pub type Drawable<'a> = (&'a [Vector3<f64>], &'a [[usize; 3]], [f64; 3]);

/// Renders surfaces (and the ground z = 0 when `ground`) into a PNG.
pub fn snapshot(
    path: &std::path::Path,
    camera: &Camera,
    surfaces: &[Drawable<'_>],
    ground: bool,
) -> Result<()> {
    let mut canvas = Canvas::new(480, 360);
    if ground {
        let (gv, gt) = ground_quad(
            Vector3::new(camera.center.x, camera.center.y, 0.0),
            1.5 * camera.half_height,
        );
        canvas.draw(camera, &gv, &gt, [0.62, 0.64, 0.6]);
    }
    for (x, tris, color) in surfaces {
        canvas.draw(camera, x, tris, *color);
    }
    canvas.save_png(path)
}

/// The unique edges `[a, b]` (a < b) of a triangle mesh, sorted.
pub fn edges(triangles: &[[usize; 3]]) -> Vec<[usize; 2]> {
    let mut e: Vec<[usize; 2]> = triangles
        .iter()
        .flat_map(|t| (0..3).map(move |i| [t[i], t[(i + 1) % 3]]))
        .map(|[a, b]| [a.min(b), a.max(b)])
        .collect();
    e.sort_unstable();
    e.dedup();
    e
}

/// The hinges of every interior edge of a consistently oriented triangle
/// mesh, in `DihedralBending`'s order `[x0, x1, x2, x3]`: (x0, x1) the
/// shared edge, triangles (x0, x1, x2) and (x0, x3, x1).
pub fn hinges(triangles: &[[usize; 3]]) -> Vec<[usize; 4]> {
    let mut opposite = std::collections::BTreeMap::new();
    for t in triangles {
        for i in 0..3 {
            opposite.insert((t[i], t[(i + 1) % 3]), t[(i + 2) % 3]);
        }
    }
    opposite
        .iter()
        .filter(|&(&(a, b), _)| a < b)
        .filter_map(|(&(a, b), &c)| opposite.get(&(b, a)).map(|&d| [a, b, c, d]))
        .collect()
}
