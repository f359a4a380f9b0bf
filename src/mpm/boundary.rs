//! Boundary conditions on grid velocities: the domain walls and kinematic
//! colliders (planes, spheres) moving on prescribed paths.
//!
//! Every condition acts in the grid update on nodes inside the obstacle,
//! on the node velocity relative to the obstacle's velocity there.

use crate::energies::HalfSpaceBarrier;
use crate::error::{Error, Result, ensure_finite, positive_parameter};
use nalgebra::Vector3;
use std::sync::Arc;

/// What a wall or collider does to a node velocity v (relative to the
/// obstacle) with outward obstacle normal n.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Condition {
    /// v = 0: material sticks.
    Sticky,
    /// v ← v − (v·n) n: material slides along.
    Slip,
    /// v ← v − min(v·n, 0) n: material slides, and may leave.
    #[default]
    Separating,
}

impl Condition {
    /// Applies the condition to relative velocity `v` at unit normal `n`.
    #[inline]
    pub fn apply(self, v: Vector3<f64>, n: &Vector3<f64>) -> Vector3<f64> {
        match self {
            Condition::Sticky => Vector3::zeros(),
            Condition::Slip => v - n * v.dot(n),
            Condition::Separating => v - n * v.dot(n).min(0.0),
        }
    }
}

/// The six faces of the grid box, each a wall `thickness` nodes deep.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Walls {
    /// The condition on the low and high face of x, y, z:
    /// `[x_low, x_high, y_low, y_high, z_low, z_high]`, `None` for no wall.
    pub faces: [Option<Condition>; 6],
    /// Wall depth in nodes (≥ 1): nodes with index `< thickness` or
    /// `≥ n − thickness` on an axis are in that axis' walls.
    pub thickness: usize,
}

impl Default for Walls {
    /// Separating walls on every face, 3 nodes deep.
    fn default() -> Self {
        Self::all(Condition::Separating)
    }
}

impl Walls {
    /// The same condition on every face, 3 nodes deep.
    pub fn all(condition: Condition) -> Self {
        Self {
            faces: [Some(condition); 6],
            thickness: 3,
        }
    }

    /// No walls (particles leaving the grid make the step fail).
    pub fn none() -> Self {
        Self {
            faces: [None; 6],
            thickness: 3,
        }
    }
}

/// A user motion t ↦ (x(t), ẋ(t)).
pub type Motion = Arc<dyn Fn(f64) -> (Vector3<f64>, Vector3<f64>) + Send + Sync>;

/// A prescribed motion: position and velocity at time t.
#[derive(Clone)]
pub enum Path {
    /// At rest at a point.
    Fixed(Vector3<f64>),
    /// x(t) = start + velocity t.
    Linear {
        /// Position at t = 0.
        start: Vector3<f64>,
        /// Constant velocity.
        velocity: Vector3<f64>,
    },
    /// Any motion: t ↦ (x(t), ẋ(t)).
    Custom(Motion),
}

impl std::fmt::Debug for Path {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Path::Fixed(p) => f.debug_tuple("Fixed").field(p).finish(),
            Path::Linear { start, velocity } => f
                .debug_struct("Linear")
                .field("start", start)
                .field("velocity", velocity)
                .finish(),
            Path::Custom(_) => f.write_str("Custom(..)"),
        }
    }
}

impl Path {
    /// Position and velocity at time `t`.
    pub fn at(&self, t: f64) -> (Vector3<f64>, Vector3<f64>) {
        match self {
            Path::Fixed(p) => (*p, Vector3::zeros()),
            Path::Linear { start, velocity } => (start + velocity * t, *velocity),
            Path::Custom(f) => f(t),
        }
    }
}

/// The shape of a kinematic collider, placed at the point its path gives.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Shape {
    /// The half-space behind a plane through the point with unit outward
    /// normal `normal`: solid where (y − x(t))·normal ≤ 0.
    Plane {
        /// Unit outward normal.
        normal: Vector3<f64>,
    },
    /// A ball of `radius` about the point.
    Sphere {
        /// Radius > 0.
        radius: f64,
    },
}

/// A kinematic obstacle: a shape on a path with a boundary condition.
#[derive(Debug, Clone)]
pub struct Collider {
    shape: Shape,
    path: Path,
    condition: Condition,
}

impl Collider {
    /// A plane through `point` with outward `normal` (normalized), at rest.
    ///
    /// # Errors
    /// [`Error::NonFinite`] for non-finite input, [`Error::InvalidParameter`]
    /// (`"normal"`) for a zero normal.
    pub fn plane(point: Vector3<f64>, normal: Vector3<f64>, condition: Condition) -> Result<Self> {
        ensure_finite(point.iter().chain(normal.iter()), || {
            format!("plane collider point {point:?}, normal {normal:?}")
        })?;
        let len = normal.norm();
        if len == 0.0 {
            return Err(Error::InvalidParameter {
                name: "normal",
                value: len,
                reason: "a plane collider needs a nonzero normal",
            });
        }
        Ok(Self {
            shape: Shape::Plane {
                normal: normal / len,
            },
            path: Path::Fixed(point),
            condition,
        })
    }

    /// The ground of the FEM scenes as a collider: the half-space
    /// `normal`·x ≥ `offset` of a [`HalfSpaceBarrier`] is free, the rest is
    /// solid (the barrier's d̂ and stiffness play no role here).
    pub fn half_space(ground: &HalfSpaceBarrier, condition: Condition) -> Self {
        let n = ground.normal();
        Self {
            shape: Shape::Plane { normal: n },
            path: Path::Fixed(n * ground.offset()),
            condition,
        }
    }

    /// A sphere of `radius` moving on `path`.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] (`"radius"`) unless the radius is finite
    /// and > 0; [`Error::NonFinite`] if the path at t = 0 is not finite.
    pub fn sphere(radius: f64, path: Path, condition: Condition) -> Result<Self> {
        positive_parameter("radius", radius)?;
        let (x, v) = path.at(0.0);
        ensure_finite(x.iter().chain(v.iter()), || {
            format!("sphere collider path at t = 0: {x:?}, {v:?}")
        })?;
        Ok(Self {
            shape: Shape::Sphere { radius },
            path,
            condition,
        })
    }

    /// The same collider moving on `path` instead.
    pub fn with_path(mut self, path: Path) -> Self {
        self.path = path;
        self
    }

    /// The shape.
    pub fn shape(&self) -> Shape {
        self.shape
    }

    /// The path.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// The collider at time `t`, ready to test nodes.
    pub(crate) fn placed(&self, t: f64) -> Placed {
        let (x, v) = self.path.at(t);
        Placed {
            shape: self.shape,
            x,
            v,
            condition: self.condition,
        }
    }
}

/// A collider at one instant.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Placed {
    shape: Shape,
    x: Vector3<f64>,
    v: Vector3<f64>,
    condition: Condition,
}

impl Placed {
    /// Applies the collider to velocity `v` of a node at `y`.
    #[inline]
    pub(crate) fn apply(&self, y: &Vector3<f64>, v: Vector3<f64>) -> Vector3<f64> {
        let d = y - self.x;
        let normal = match self.shape {
            Shape::Plane { normal } => {
                // Nodes on the plane belong to the solid.
                if d.dot(&normal) > 0.0 {
                    return v;
                }
                normal
            }
            Shape::Sphere { radius } => {
                let r2 = d.norm_squared();
                if r2 > radius * radius {
                    return v;
                }
                let r = r2.sqrt();
                if r > 0.0 { d / r } else { Vector3::z() }
            }
        };
        self.condition.apply(v - self.v, &normal) + self.v
    }
}
