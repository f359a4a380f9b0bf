//! The MLS-MPM stepper: particles, materials, grid, boundaries, one
//! explicit step.

use super::boundary::{Collider, Placed, Walls};
use super::grid::{BLOCK, BLOCK3, Grid, HALO, HALO3, Node};
use super::material::ParticleMaterial;
use super::particles::Particle;
use super::timestep::{Cfl, StepReport};
use super::transfer::{gather, scatter};
use crate::error::{Error, Result, ensure_finite};
use nalgebra::{Matrix3, Vector3};
use rayon::prelude::*;
use std::sync::atomic::AtomicU32;
use std::sync::atomic::Ordering::Relaxed;
use std::sync::{Mutex, OnceLock};

/// Particles per chunk of the parallel counting sort (fixed, so that the
/// work split does not depend on the thread count).
const SORT_CHUNK: usize = 4096;

/// Explicit MLS-MPM with APIC transfers on a regular grid, driven by the
/// particles' [`EnergyDensity`](crate::EnergyDensity) through P(F).
///
/// One [`step`](Self::step):
/// 1. sort the particles by grid block (a stable counting sort);
/// 2. P2G: every block of particles scatters mass and momentum, with the
///    stress force fused in (MLS-MPM), into its own footprint buffer, in
///    parallel;
/// 3. grid update: every grid block sums the footprints that reach it in a
///    fixed order, turns momentum into velocity, adds gravity and applies
///    walls and colliders, in parallel;
/// 4. G2P: every particle gathers v and C, updates F ← (I + Δt C) F and its
///    plasticity, and moves, in parallel;
/// 5. on the first step and every 16th after it, the particle storage is
///    permuted into the sort's order, so that the transfers read particles
///    nearly in sequence ([`particles`](Self::particles) keeps the order
///    they were added in).
///
/// No floating-point sum depends on how the work is split, so any number
/// of threads gives the same bits. After the first step, a step allocates
/// nothing (unless the particles come to occupy more than twice as many
/// grid blocks as at the first step).
///
/// ```
/// use ergon::energies::NeoHookean;
/// use ergon::mpm::{Grid, Material, Mpm};
/// use ergon::prelude::*;
///
/// let mut mpm = Mpm::new(Grid::cube(1.0, 32)?);
/// let jelly = mpm.add_material(Material::elastic(NeoHookean::new(Lame::from_young_poisson(2e4, 0.4)?))?);
/// mpm.seed_box(jelly, Vector3::new(0.3, 0.3, 0.3), Vector3::new(0.6, 0.6, 0.6), 2, 1000.0)?;
/// mpm.set_gravity(Vector3::new(0.0, 0.0, -9.81))?;
/// let report = mpm.step(0.9 * mpm.suggested_dt())?;
/// assert!(report.dt <= report.bound);
/// assert!(mpm.step(10.0 * mpm.suggested_dt()).is_err()); // above the CFL bound
/// # Ok::<(), ergon::Error>(())
/// ```
pub struct Mpm {
    pub(crate) grid: Grid,
    /// The particles in storage order: sorted by grid block every
    /// [`REORDER_EVERY`] steps ([`Mpm::reorder`]).
    particles: Vec<Particle>,
    /// The index (in the order particles were added) of each stored
    /// particle.
    ids: Vec<u32>,
    /// `ids` is 0, 1, 2, … (nothing reordered since particles were added).
    in_order: bool,
    /// The particles in the order they were added, built on first use after
    /// they changed ([`Mpm::particles`]), and the buffer of the previous
    /// view, reused for the next.
    view: OnceLock<Vec<Particle>>,
    spare: Mutex<Vec<Particle>>,
    pub(crate) materials: Vec<Box<dyn ParticleMaterial>>,
    gravity: Vector3<f64>,
    walls: Walls,
    colliders: Vec<Collider>,
    cfl: Cfl,
    time: f64,
    /// Steps taken.
    steps: u64,
    /// (max particle speed, max wave speed) of the current state, if known.
    speeds: Option<(f64, f64)>,
    scratch: Scratch,
}

/// Per-step work arrays, kept between steps.
#[derive(Default)]
struct Scratch {
    /// Block of each particle (then: its stencil base and offset).
    stencil: Vec<([usize; 3], Vector3<f64>)>,
    block_of: Vec<u32>,
    /// Particle indices sorted by block (each slot written once per step,
    /// by the chunk that owns it: integer stores, so plain relaxed atomics).
    order: Vec<AtomicU32>,
    /// Per sorting chunk and block: the particle count, then the chunk's
    /// cursor into `order` (chunk-major, `num_blocks` per chunk).
    counts: Vec<u32>,
    /// Start of each block's particles in `order` (num_blocks + 1).
    start: Vec<u32>,
    /// Blocks holding particles, increasing.
    active: Vec<u32>,
    /// Index into `active` of each block, or `u32::MAX`.
    active_of: Vec<u32>,
    /// One footprint buffer per active block.
    buffers: Vec<Node>,
    /// The particles (and their ids) in the sort's order, for
    /// [`Mpm::reorder`].
    next: Vec<Particle>,
    next_ids: Vec<u32>,
    /// The colliders at the step's end time.
    placed: Vec<Placed>,
}

impl Mpm {
    /// An empty simulation on `grid`: no gravity, separating walls
    /// ([`Walls::default`]), the default [`Cfl`].
    pub fn new(grid: Grid) -> Self {
        Self {
            grid,
            particles: Vec::new(),
            ids: Vec::new(),
            in_order: true,
            view: OnceLock::new(),
            spare: Mutex::new(Vec::new()),
            materials: Vec::new(),
            gravity: Vector3::zeros(),
            walls: Walls::default(),
            colliders: Vec::new(),
            cfl: Cfl::default(),
            time: 0.0,
            steps: 0,
            speeds: None,
            scratch: Scratch::default(),
        }
    }

    /// Adds a material (usually a [`Material`](super::Material)); returns
    /// its index for seeding.
    pub fn add_material(&mut self, material: impl ParticleMaterial + 'static) -> u32 {
        self.materials.push(Box::new(material));
        (self.materials.len() - 1) as u32
    }

    /// Sets gravity.
    ///
    /// # Errors
    /// [`Error::NonFinite`] for a non-finite vector.
    pub fn set_gravity(&mut self, g: Vector3<f64>) -> Result<()> {
        ensure_finite(g.iter(), || format!("MPM gravity {g:?}"))?;
        self.gravity = g;
        Ok(())
    }

    /// Sets the domain walls.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] (`"thickness"`) for a wall depth of 0 or
    /// more than a third of an axis.
    pub fn set_walls(&mut self, walls: Walls) -> Result<()> {
        let n = self.grid.nodes_per_axis().into_iter().min().unwrap_or(0);
        if walls.thickness == 0 || 3 * walls.thickness > n {
            return Err(Error::InvalidParameter {
                name: "thickness",
                value: walls.thickness as f64,
                reason: "walls must be at least one node and at most a third of the grid deep",
            });
        }
        self.walls = walls;
        Ok(())
    }

    /// Adds a kinematic collider (applied after the walls, in the order
    /// added).
    pub fn add_collider(&mut self, collider: Collider) {
        self.colliders.push(collider);
    }

    /// Sets the CFL settings.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] (`"courant"`) unless C is finite and > 0.
    pub fn set_cfl(&mut self, cfl: Cfl) -> Result<()> {
        crate::error::positive_parameter("courant", cfl.courant)?;
        self.cfl = cfl;
        Ok(())
    }

    /// The CFL settings.
    pub fn cfl(&self) -> Cfl {
        self.cfl
    }

    /// The grid (node masses and velocities of the last step).
    pub fn grid(&self) -> &Grid {
        &self.grid
    }

    /// The particles, in the order they were added (seeding order: the
    /// ranges that seeding returns index this slice).
    ///
    /// The step keeps its own copy sorted by grid block (its transfers then
    /// read memory nearly in sequence); this view of it in the added order
    /// is rebuilt on the first call after a step (one permuted copy into a
    /// buffer kept from the previous call: no allocation after the first),
    /// so call it per frame of output rather than per particle.
    pub fn particles(&self) -> &[Particle] {
        if self.in_order {
            return &self.particles;
        }
        self.view.get_or_init(|| {
            let mut view =
                std::mem::take(&mut *self.spare.lock().unwrap_or_else(|e| e.into_inner()));
            view.clone_from(&self.particles);
            for (p, &id) in self.particles.iter().zip(&self.ids) {
                view[id as usize] = *p;
            }
            view
        })
    }

    /// The storage slots of the particles with indices (in the added
    /// order) in `range`, in that order.
    fn slots(&self, range: &std::ops::Range<usize>) -> Vec<usize> {
        if self.in_order {
            return range.clone().collect();
        }
        let mut slots = vec![0; range.len()];
        for (slot, &id) in self.ids.iter().enumerate() {
            if range.contains(&(id as usize)) {
                slots[id as usize - range.start] = slot;
            }
        }
        slots
    }

    /// The particles changed: the added-order view must be rebuilt.
    fn changed(&mut self) {
        if let Some(view) = self.view.take() {
            *self.spare.get_mut().unwrap_or_else(|e| e.into_inner()) = view;
        }
    }

    /// The number of materials.
    pub fn num_materials(&self) -> usize {
        self.materials.len()
    }

    /// Material `i`.
    pub fn material(&self, i: u32) -> Option<&dyn ParticleMaterial> {
        self.materials.get(i as usize).map(|m| m.as_ref())
    }

    /// The simulated time.
    pub fn time(&self) -> f64 {
        self.time
    }

    /// Sets the velocity and affine matrix C of every particle in `range`
    /// from a field `x ↦ (v, C)` (a rigid rotation ω × (x − c) has C =
    /// \[ω\]×).
    ///
    /// # Errors
    /// [`Error::IndexOutOfRange`] for a range past the particles,
    /// [`Error::NonFinite`] for a non-finite value (nothing is changed).
    pub fn set_velocities(
        &mut self,
        range: std::ops::Range<usize>,
        field: impl Fn(&Vector3<f64>) -> (Vector3<f64>, Matrix3<f64>),
    ) -> Result<()> {
        if range.end > self.particles.len() {
            return Err(Error::IndexOutOfRange {
                index: range.end,
                len: self.particles.len(),
                context: "MPM particle velocity range".into(),
            });
        }
        let slots = self.slots(&range);
        let values: Vec<_> = slots.iter().map(|&s| field(&self.particles[s].x)).collect();
        for (i, (v, c)) in values.iter().enumerate() {
            ensure_finite(v.iter().chain(c.iter()), || {
                format!("velocity of MPM particle {}", range.start + i)
            })?;
        }
        for (&s, (v, c)) in slots.iter().zip(values) {
            let p = &mut self.particles[s];
            p.v = v;
            p.c = c;
        }
        self.speeds = None;
        self.changed();
        Ok(())
    }

    /// Sets the deformation gradient of every particle in `range` (a
    /// prestrained state).
    ///
    /// # Errors
    /// As [`set_velocities`](Self::set_velocities).
    pub fn set_deformation(
        &mut self,
        range: std::ops::Range<usize>,
        f: Matrix3<f64>,
    ) -> Result<()> {
        if range.end > self.particles.len() {
            return Err(Error::IndexOutOfRange {
                index: range.end,
                len: self.particles.len(),
                context: "MPM particle deformation range".into(),
            });
        }
        ensure_finite(f.iter(), || format!("MPM deformation gradient {f:?}"))?;
        for s in self.slots(&range) {
            self.particles[s].f = f;
        }
        self.speeds = None;
        self.changed();
        Ok(())
    }

    /// Adds particles (used by seeding); they must lie inside the grid.
    pub(crate) fn push_particles(&mut self, new: Vec<Particle>) -> Result<std::ops::Range<usize>> {
        for (i, p) in new.iter().enumerate() {
            if self.grid.stencil(&p.x).is_none() {
                return Err(Error::InvalidInput(format!(
                    "seeded particle {i} at {:?} lies outside the grid's interior [{:?}, {:?}] (its stencil needs half a cell more)",
                    p.x,
                    self.grid.origin(),
                    self.grid.upper()
                )));
            }
            if p.material as usize >= self.materials.len() {
                return Err(Error::IndexOutOfRange {
                    index: p.material as usize,
                    len: self.materials.len(),
                    context: "MPM material of seeded particles".into(),
                });
            }
        }
        let start = self.particles.len();
        self.particles.extend(new);
        self.ids.extend(start as u32..self.particles.len() as u32);
        self.speeds = None;
        self.changed();
        Ok(start..self.particles.len())
    }

    /// Largest particle speed and wave speed of the current state (kept
    /// from the last step, computed after seeding or setting velocities).
    fn speeds(&self) -> (f64, f64) {
        self.speeds.unwrap_or_else(|| {
            let materials = &self.materials;
            self.particles
                .par_iter()
                .map(|p| speeds_of(p, materials[p.material as usize].as_ref()))
                .reduce(|| (0.0, 0.0), max2)
        })
    }

    /// The CFL bound of the current state ([`Cfl::bound`]): the largest
    /// step [`step`](Self::step) accepts.
    pub fn suggested_dt(&self) -> f64 {
        let (v, c) = self.speeds();
        self.cfl.bound(self.grid.dx(), c, v)
    }

    /// Advances by `duration` in equal substeps of at most `fraction` (in
    /// (0, 1]) of the CFL bound, rechecking the bound after every substep.
    /// Returns the number of substeps.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] for a bad `duration` or `fraction`; as
    /// [`step`](Self::step).
    pub fn advance(&mut self, duration: f64, fraction: f64) -> Result<usize> {
        if !(duration.is_finite() && duration >= 0.0) {
            return Err(Error::InvalidParameter {
                name: "duration",
                value: duration,
                reason: "must be finite and >= 0",
            });
        }
        if !(fraction > 0.0 && fraction <= 1.0) {
            return Err(Error::InvalidParameter {
                name: "fraction",
                value: fraction,
                reason: "the fraction of the CFL bound must be in (0, 1]",
            });
        }
        let end = self.time + duration;
        let mut steps = 0;
        while end - self.time > 1e-12 * duration.max(f64::MIN_POSITIVE) {
            let left = end - self.time;
            let dt = fraction * self.suggested_dt();
            // Equal substeps over what is left at the current bound.
            let n = (left / dt).ceil().max(1.0);
            let dt = if n == 1.0 { left } else { left / n };
            self.step(dt)?;
            steps += 1;
        }
        Ok(steps)
    }

    /// One explicit MLS-MPM step of `dt`.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] for `dt` not finite and > 0,
    /// [`Error::TimeStepTooLarge`] for `dt` above [`suggested_dt`] (when
    /// [`Cfl::enforce`] is on), [`Error::Inadmissible`] when a particle has
    /// left the grid or its position is not finite (nothing is changed).
    ///
    /// [`suggested_dt`]: Self::suggested_dt
    pub fn step(&mut self, dt: f64) -> Result<StepReport> {
        let (v, c) = self.speeds();
        self.speeds = Some((v, c));
        let bound = self.cfl.bound(self.grid.dx(), c, v);
        self.cfl.check(dt, bound)?;
        self.sort()?;
        self.p2g(dt);
        self.grid_update(dt);
        let (v, c) = self.g2p(dt);
        self.steps += 1;
        if self.steps % REORDER_EVERY == 1 {
            self.reorder();
        }
        self.changed();
        self.speeds = Some((v, c));
        self.time += dt;
        Ok(StepReport {
            dt,
            time: self.time,
            bound,
            suggested_dt: self.cfl.bound(self.grid.dx(), c, v),
            max_speed: v,
            active_blocks: self.scratch.active.len(),
        })
    }

    /// Stencils of every particle and the counting sort by block.
    // The four phases stay out of line (one call each per step), so that
    // profiles attribute the step's cost to them.
    #[inline(never)]
    fn sort(&mut self) -> Result<()> {
        let grid = &self.grid;
        let n = self.particles.len();
        let nb = grid.num_blocks();
        let s = &mut self.scratch;
        if s.active_of.len() != nb {
            s.active_of = vec![u32::MAX; nb];
            s.start = vec![0; nb + 1];
            s.active = Vec::with_capacity(nb);
        }
        s.stencil.resize(n, ([0; 3], Vector3::zeros()));
        s.block_of.resize(n, 0);
        if s.order.len() != n {
            s.order = (0..n).map(|_| AtomicU32::new(0)).collect();
        }
        // Stencils in parallel (each particle independent).
        s.stencil
            .par_iter_mut()
            .zip(s.block_of.par_iter_mut())
            .zip(self.particles.par_iter())
            .for_each(|((st, b), p)| match grid.stencil(&p.x) {
                Some(found) => {
                    *st = found;
                    let [i, j, k] = found.0;
                    *b = grid.block_index([i / BLOCK, j / BLOCK, k / BLOCK]) as u32;
                }
                None => *b = u32::MAX,
            });
        if let Some(i) = s.block_of.iter().position(|&b| b == u32::MAX) {
            return Err(Error::Inadmissible(format!(
                "MPM particle {} at {:?} left the grid [{:?}, {:?}] (or is not finite)",
                self.ids[i],
                self.particles[i].x,
                grid.origin(),
                grid.upper()
            )));
        }
        // Stable counting sort (particles of a block keep their order), in
        // parallel over fixed chunks of particles: per-chunk histograms, one
        // serial prefix sum over (block, chunk), then each chunk places its
        // particles. The chunks do not depend on the thread count, and the
        // result is the serial stable sort's.
        let chunks = n.div_ceil(SORT_CHUNK);
        s.counts.resize(chunks * nb, 0);
        s.counts
            .par_chunks_mut(nb)
            .zip(s.block_of.par_chunks(SORT_CHUNK))
            .for_each(|(count, blocks)| {
                count.fill(0);
                for &b in blocks {
                    count[b as usize] += 1;
                }
            });
        s.active_of.fill(u32::MAX);
        s.active.clear();
        let mut run = 0u32;
        for b in 0..nb {
            s.start[b] = run;
            for c in 0..chunks {
                let k = &mut s.counts[c * nb + b];
                let count = *k;
                *k = run;
                run += count;
            }
            if run > s.start[b] {
                s.active_of[b] = s.active.len() as u32;
                s.active.push(b as u32);
            }
        }
        s.start[nb] = run;
        let order = &s.order;
        s.counts
            .par_chunks_mut(nb)
            .zip(s.block_of.par_chunks(SORT_CHUNK))
            .enumerate()
            .for_each(|(c, (cursor, blocks))| {
                for (i, &b) in blocks.iter().enumerate() {
                    let slot = &mut cursor[b as usize];
                    order[*slot as usize].store((c * SORT_CHUNK + i) as u32, Relaxed);
                    *slot += 1;
                }
            });
        Ok(())
    }

    /// P2G into one footprint buffer per active block.
    #[inline(never)]
    fn p2g(&mut self, dt: f64) {
        let s = &mut self.scratch;
        let need = s.active.len() * HALO3;
        if s.buffers.len() < need {
            let room = (2 * s.active.len()).min(self.grid.num_blocks()) * HALO3;
            s.buffers.resize(room.max(need), [0.0; 4]);
        }
        let (grid, particles, materials) = (&self.grid, &self.particles, &self.materials);
        let (order, start, stencil) = (&s.order, &s.start, &s.stencil);
        let dx = grid.dx();
        s.buffers[..need]
            .par_chunks_mut(HALO3)
            .zip(s.active.par_iter())
            .for_each(|(buf, &b)| {
                let buf: &mut [Node; HALO3] = buf.try_into().expect("one footprint");
                buf.fill([0.0; 4]);
                let [ox, oy, oz] = grid.block_coords(b as usize);
                let origin = [ox * BLOCK, oy * BLOCK, oz * BLOCK];
                let list = &order[start[b as usize] as usize..start[b as usize + 1] as usize];
                for (k, p) in list.iter().enumerate() {
                    // The particles of a block are nearly contiguous (stored in
                    // the last step's sort order), but those that changed
                    // block are not: ask for one a few ahead.
                    if let Some(next) = list.get(k + PREFETCH_AHEAD) {
                        let next = next.load(Relaxed) as usize;
                        prefetch(&particles[next]);
                        prefetch(&stencil[next]);
                    }
                    let p = p.load(Relaxed) as usize;
                    let particle = &particles[p];
                    let (base, fx) = &stencil[p];
                    let tau = materials[particle.material as usize]
                        .kirchhoff(&particle.f, particle.plastic);
                    let local = [
                        base[0] - origin[0],
                        base[1] - origin[1],
                        base[2] - origin[2],
                    ];
                    scatter(buf, local, fx, particle, &tau, dt, dx);
                }
            });
    }

    /// Sums the footprints into the grid and updates node velocities.
    #[inline(never)]
    fn grid_update(&mut self, dt: f64) {
        let grid = &mut self.grid;
        let s = &self.scratch;
        let blocks = grid.blocks();
        let n = grid.nodes_per_axis();
        // Touched: blocks some footprint reaches (an active block or its
        // successor on any axis).
        grid.touched.fill(false);
        for &b in &s.active {
            let c = grid.block_coords(b as usize);
            for d in 0..8 {
                let t = [c[0] + (d >> 2), c[1] + ((d >> 1) & 1), c[2] + (d & 1)];
                if (0..3).all(|a| t[a] < blocks[a]) {
                    let i = grid.block_index(t);
                    grid.touched[i] = true;
                }
            }
        }
        let t_new = self.time + dt;
        let mut placed = std::mem::take(&mut self.scratch.placed);
        placed.clear();
        placed.extend(self.colliders.iter().map(|c| c.placed(t_new)));
        let s = &self.scratch;
        let g = self.gravity;
        let walls = self.walls;
        let buffers = &s.buffers;
        let active_of = &s.active_of;
        let geometry = GridGeometry {
            origin: grid.origin(),
            dx: grid.dx(),
            blocks,
            n,
        };
        let collider_list = &placed;
        let touched = std::mem::take(&mut grid.touched);
        grid.nodes
            .par_chunks_mut(BLOCK3)
            .enumerate()
            .filter(|(b, _)| touched[*b])
            .for_each(|(b, nodes)| {
                let c = geometry.block_coords(b);
                nodes.fill([0.0; 4]);
                // Sources in a fixed order: δ = (0,0,0), (0,0,1), …, (1,1,1).
                for d in 0..8 {
                    let delta = [d >> 2, (d >> 1) & 1, d & 1];
                    if (0..3).any(|a| c[a] < delta[a]) {
                        continue;
                    }
                    let src = geometry.block_index([0, 1, 2].map(|a| c[a] - delta[a]));
                    let slot = active_of[src];
                    if slot == u32::MAX {
                        continue;
                    }
                    let buf = &buffers[slot as usize * HALO3..(slot as usize + 1) * HALO3];
                    // Node l of this block is node l + δ BLOCK of the source's
                    // footprint; a shifted axis overlaps only l < 2.
                    let range = delta.map(|dl| if dl == 1 { HALO - BLOCK } else { BLOCK });
                    for i in 0..range[0] {
                        for j in 0..range[1] {
                            for k in 0..range[2] {
                                let from = ((i + delta[0] * BLOCK) * HALO + j + delta[1] * BLOCK)
                                    * HALO
                                    + k
                                    + delta[2] * BLOCK;
                                let to = (i * BLOCK + j) * BLOCK + k;
                                let (a, f) = (&mut nodes[to], &buf[from]);
                                a[0] += f[0];
                                a[1] += f[1];
                                a[2] += f[2];
                                a[3] += f[3];
                            }
                        }
                    }
                }
                // Momentum → velocity, gravity, walls, colliders.
                for (l, node) in nodes.iter_mut().enumerate() {
                    let m = node[0];
                    if m <= 0.0 {
                        *node = [0.0; 4];
                        continue;
                    }
                    let local = [l / (BLOCK * BLOCK), (l / BLOCK) % BLOCK, l % BLOCK];
                    let ijk = Grid::node_coords(c, local);
                    let mut v = Vector3::new(node[1], node[2], node[3]) / m + g * dt;
                    for (a, &i) in ijk.iter().enumerate() {
                        let (lo, hi) = (walls.faces[2 * a], walls.faces[2 * a + 1]);
                        // The wall's outward normal points into the domain.
                        if let Some(cond) = lo.filter(|_| i < walls.thickness) {
                            v = cond.apply(v, &Vector3::ith(a, 1.0));
                        }
                        if let Some(cond) = hi.filter(|_| i + walls.thickness >= geometry.n[a]) {
                            v = cond.apply(v, &-Vector3::ith(a, 1.0));
                        }
                    }
                    if !collider_list.is_empty() {
                        let y = geometry.node_position(ijk);
                        for col in collider_list {
                            v = col.apply(&y, v);
                        }
                    }
                    *node = [m, v[0], v[1], v[2]];
                }
            });
        grid.touched = touched;
        self.scratch.placed = placed;
    }

    /// G2P: velocities, affine matrices, F, plasticity, positions. Returns
    /// the largest particle speed and wave speed after the step.
    ///
    /// Runs block by block in the sort's order, like the P2G: a block's
    /// particles all read the same 6³ nodes, which stay in the cache, where
    /// the user's order would read 27 nodes from anywhere in the grid per
    /// particle. Each particle is still updated on its own, so the order
    /// changes no bits.
    #[inline(never)]
    fn g2p(&mut self, dt: f64) -> (f64, f64) {
        let grid = &self.grid;
        let (bs, ls) = grid.strides();
        let dx = grid.dx();
        let nodes = &grid.nodes;
        let materials = &self.materials;
        let s = &self.scratch;
        let (order, start, stencil) = (&s.order, &s.start, &s.stencil);
        let particles = Disjoint(self.particles.as_mut_ptr());
        let n = self.particles.len();
        s.active
            .par_iter()
            .map(|&b| {
                let list = &order[start[b as usize] as usize..start[b as usize + 1] as usize];
                let mut speeds = (0.0, 0.0);
                for (k, p) in list.iter().enumerate() {
                    if let Some(next) = list.get(k + PREFETCH_AHEAD) {
                        let next = next.load(Relaxed) as usize;
                        prefetch(particles.at(next));
                        prefetch(&stencil[next]);
                    }
                    let i = p.load(Relaxed) as usize;
                    assert!(i < n);
                    // SAFETY: `order` is a permutation of 0..n (the counting
                    // sort places every particle in exactly one slot) and the
                    // blocks' lists are disjoint slices of it, so particle `i`
                    // is reached by this iteration only: no other reference
                    // to it exists while this one lives. `i` < n was checked.
                    let p = unsafe { &mut *particles.at(i) };
                    let (base, fx) = &stencil[i];
                    // Storage offset of node base + t along each axis.
                    let mut index = [[0; 3]; 3];
                    for (a, ia) in index.iter_mut().enumerate() {
                        for (t, it) in ia.iter_mut().enumerate() {
                            let i = base[a] + t;
                            *it = (i / BLOCK) * bs[a] + (i % BLOCK) * ls[a];
                        }
                    }
                    let (v, c) = gather(nodes, index, fx, dx);
                    let material = materials[p.material as usize].as_ref();
                    p.v = v;
                    p.c = c;
                    let mut f = (Matrix3::identity() + c * dt) * p.f;
                    material.project(&mut f, &mut p.plastic);
                    p.f = f;
                    p.x += v * dt;
                    speeds = max2(speeds, speeds_of(p, material));
                }
                speeds
            })
            .reduce(|| (0.0, 0.0), max2)
    }

    /// Every [`REORDER_EVERY`] steps: the storage permuted into this step's
    /// sort order (by grid block), so that the next steps' transfers read
    /// the particles nearly in sequence instead of from anywhere in memory
    /// (particles move less than a cell per step, so the order stays good
    /// for many steps). The slots depend on the particles alone, not on the
    /// thread count; the added-order view ([`Mpm::particles`]) is unchanged.
    #[inline(never)]
    fn reorder(&mut self) {
        let s = &mut self.scratch;
        s.next.clear();
        s.next.extend(
            s.order
                .iter()
                .map(|i| self.particles[i.load(Relaxed) as usize]),
        );
        s.next_ids.clear();
        s.next_ids
            .extend(s.order.iter().map(|i| self.ids[i.load(Relaxed) as usize]));
        std::mem::swap(&mut self.particles, &mut s.next);
        std::mem::swap(&mut self.ids, &mut s.next_ids);
        self.in_order = false;
    }
}

/// The particles' storage, shared by the G2P's blocks, each of which
/// updates only its own particles (see [`Mpm::g2p`]).
#[derive(Clone, Copy)]
struct Disjoint(*mut Particle);

impl Disjoint {
    /// The address of particle `i` (computing it is safe; dereferencing it
    /// is not).
    #[inline(always)]
    fn at(self, i: usize) -> *mut Particle {
        self.0.wrapping_add(i)
    }
}

// SAFETY: the pointer is only dereferenced at indices that one task owns
// alone (the G2P's SAFETY comment), and `Particle` is `Send`.
unsafe impl Send for Disjoint {}
// SAFETY: as for `Send`: no two tasks reach the same particle.
unsafe impl Sync for Disjoint {}

/// The plain-number geometry of a grid, shared by the parallel update.
#[derive(Clone, Copy)]
struct GridGeometry {
    origin: Vector3<f64>,
    dx: f64,
    blocks: [usize; 3],
    n: [usize; 3],
}

impl GridGeometry {
    fn block_coords(&self, b: usize) -> [usize; 3] {
        let z = b % self.blocks[2];
        let y = (b / self.blocks[2]) % self.blocks[1];
        [b / (self.blocks[1] * self.blocks[2]), y, z]
    }
    fn block_index(&self, b: [usize; 3]) -> usize {
        (b[0] * self.blocks[1] + b[1]) * self.blocks[2] + b[2]
    }
    fn node_position(&self, ijk: [usize; 3]) -> Vector3<f64> {
        Vector3::from_fn(|a, _| self.origin[a] + ijk[a] as f64 * self.dx)
    }
}

/// How many particles ahead the P2G prefetches.
const PREFETCH_AHEAD: usize = 4;

/// Steps between two [`Mpm::reorder`]s of the particle storage (and the
/// first step reorders: seeding order is arbitrary). Measured on the
/// 64k-particle fluid: BENCHMARKS.md, session 10.
const REORDER_EVERY: u64 = 16;

/// Hints the CPU to load the `T` at `x` into the cache (every 64-byte
/// line of it). Any address is allowed: a prefetch never faults.
#[inline(always)]
fn prefetch<T>(x: *const T) {
    #[cfg(target_arch = "x86_64")]
    {
        use std::arch::x86_64::{_MM_HINT_T0, _mm_prefetch};
        let p = x.cast::<i8>();
        for offset in (0..std::mem::size_of::<T>()).step_by(64) {
            // SAFETY: a prefetch never faults, reads nothing into the
            // program and changes no memory, whatever the address.
            unsafe { _mm_prefetch::<_MM_HINT_T0>(p.wrapping_add(offset)) };
        }
    }
    #[cfg(not(target_arch = "x86_64"))]
    let _ = x;
}

/// (speed, wave speed) of one particle.
#[inline]
fn speeds_of(p: &Particle, material: &dyn ParticleMaterial) -> (f64, f64) {
    let c2 = material.wave_modulus(p.plastic) * p.volume / p.mass;
    (p.v.norm(), c2.sqrt())
}

/// Component-wise max, NaN-propagating (a NaN speed gives a NaN bound, which
/// every step then refuses).
#[inline]
fn max2(a: (f64, f64), b: (f64, f64)) -> (f64, f64) {
    let m = |x: f64, y: f64| {
        if x.is_nan() || y.is_nan() {
            f64::NAN
        } else {
            x.max(y)
        }
    };
    (m(a.0, b.0), m(a.1, b.1))
}
