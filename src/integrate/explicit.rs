//! Explicit integrators: they need only forces f(x) = −∇W(x), never a
//! Hessian, and are conditionally stable (the lecture: "easy to implement,
//! conditionally stable").
//!
//! All of them integrate the first-order system ẋ = v, v̇ = a(x) with
//! a = M⁻¹ f(x) on free DOFs. Fixed DOFs follow their targets linearly over
//! the step: with x₀ the value at the start of the step and x̄ the target,
//! they move with the constant velocity (x̄ − x₀)/h and end the step exactly
//! at x̄ (kinematic boundary conditions).
//!
//! | integrator | update | order | stability on ẍ = −ω²x |
//! |---|---|---|---|
//! | [`RungeKutta::forward_euler`] | v⁺ = v + h a(x), x⁺ = x + h v | 1 | never (energy grows for every h) |
//! | [`SymplecticEuler`] | v⁺ = v + h a(x), x⁺ = x + h v⁺ | 1 | hω < 2, bounded energy error |
//! | [`RungeKutta::midpoint`] | y⁺ = y + h f(y + h/2 f(y)) | 2 | never, slowly |
//! | [`RungeKutta::heun`] | y⁺ = y + h/2 (f(y) + f(y + h f(y))) | 2 | never, slowly |
//! | [`RungeKutta::rk4`] | classic four-stage | 4 | hω ≤ 2√2 |

use crate::assembly::Assembly;
use crate::error::{Error, Result};
use crate::integrator::Dynamics;
use crate::integrator::{Integrator, check_time_step};
use crate::report::StepReport;
use crate::system::System;

/// Reusable buffers shared by the explicit integrators (allocated on the
/// first step, reused afterwards).
#[derive(Debug, Clone, Default)]
struct Work {
    x0: Vec<f64>,
    v0: Vec<f64>,
    xs: Vec<f64>,
    vs: Vec<f64>,
    g: Vec<f64>,
    kx: Vec<Vec<f64>>,
    kv: Vec<Vec<f64>>,
    /// Inverse mass per DOF, 0 on fixed DOFs.
    inv_mass: Vec<f64>,
    /// Velocity of each fixed DOF over the step (x̄ − x₀)/h, 0 elsewhere.
    v_fixed: Vec<f64>,
    /// The force evaluator, rebuilt when the system's revision changes.
    evaluator: Option<Assembly>,
}

impl Work {
    /// Sizes the buffers and reads the step's start state and Dirichlet data.
    fn begin(&mut self, system: &System, h: f64, stages: usize) -> Result<()> {
        check_time_step(h)?;
        system.validate(true)?;
        let n = system.num_dofs();
        for b in [
            &mut self.xs,
            &mut self.vs,
            &mut self.g,
            &mut self.inv_mass,
            &mut self.v_fixed,
        ] {
            b.resize(n, 0.0);
        }
        self.kx.resize_with(stages, Vec::new);
        self.kv.resize_with(stages, Vec::new);
        for k in self.kx.iter_mut().chain(self.kv.iter_mut()) {
            k.resize(n, 0.0);
        }
        self.x0.clear();
        self.x0.extend_from_slice(system.positions());
        self.v0.clear();
        self.v0.extend_from_slice(system.velocities());
        let (fixed, targets, masses) = (system.fixed(), system.targets(), system.masses());
        for d in 0..n {
            if fixed[d] {
                self.inv_mass[d] = 0.0;
                self.v_fixed[d] = (targets[d] - self.x0[d]) / h;
            } else {
                self.inv_mass[d] = 1.0 / masses[d / 3];
                self.v_fixed[d] = 0.0;
            }
        }
        Ok(())
    }

    /// a(x) = −M⁻¹ ∇W(x) on free DOFs, 0 on fixed ones, into `out`.
    fn acceleration(
        evaluator: &mut Option<Assembly>,
        system: &System,
        x: &[f64],
        g: &mut [f64],
        inv_mass: &[f64],
        out: &mut [f64],
    ) -> Result<()> {
        Assembly::current(evaluator, system)?.gradient(system, x, g);
        for ((o, gd), w) in out.iter_mut().zip(g.iter()).zip(inv_mass) {
            *o = -gd * w;
        }
        Ok(())
    }

    /// Checks the end state (`xs`, `vs`) and writes it into the system.
    fn commit(
        &mut self,
        system: &mut System,
        h: f64,
        check_energy: bool,
        name: &str,
    ) -> Result<StepReport> {
        let targets = system.targets();
        for (d, &fixed) in system.fixed().iter().enumerate() {
            if fixed {
                self.xs[d] = targets[d];
                self.vs[d] = self.v_fixed[d];
            }
        }
        if !self.xs.iter().chain(self.vs.iter()).all(|v| v.is_finite()) {
            return Err(Error::NonFinite(format!(
                "state after a {name} step of h = {h:e} (time step above the stability limit?)"
            )));
        }
        if check_energy && !system.energy(&self.xs).is_finite() {
            return Err(Error::Inadmissible(format!(
                "the energy is not finite after a {name} step of h = {h:e} \
                 (an element inverted, a barrier was crossed, or the state diverged)"
            )));
        }
        let (x, v) = system.state_mut();
        x.copy_from_slice(&self.xs);
        v.copy_from_slice(&self.vs);
        let time = system.time() + h;
        system.set_time(time);
        Ok(StepReport {
            time,
            h,
            converged: true,
            newton: None,
        })
    }
}

/// An explicit Runge–Kutta method on (x, v), given by its Butcher tableau:
/// forward Euler, explicit midpoint, Heun (RK2) or the classic RK4.
///
/// ```
/// use ergon::explicit::RungeKutta;
/// use ergon::integrator::Integrator;
/// use ergon::prelude::*;
/// use ergon::System;
///
/// let mut sys = System::new();
/// sys.add_particles(&[Vector3::zeros()], 2.0)?;
/// sys.set_gravity(Vector3::new(0.0, 0.0, -10.0))?;
/// let mut rk4 = RungeKutta::rk4();
/// for _ in 0..10 {
///     rk4.step(&mut sys, 0.1)?;
/// }
/// // RK4 integrates constant acceleration exactly: z = −g t²/2.
/// assert!((sys.position(0).z + 5.0).abs() < 1e-12);
/// # Ok::<(), ergon::Error>(())
/// ```
#[derive(Debug, Clone)]
pub struct RungeKutta {
    name: &'static str,
    /// Strictly lower-triangular stage coefficients aᵢⱼ.
    a: Vec<Vec<f64>>,
    /// Weights bᵢ.
    b: Vec<f64>,
    dynamics: Dynamics,
    check_energy: bool,
    work: Work,
}

impl RungeKutta {
    fn new(name: &'static str, a: Vec<Vec<f64>>, b: Vec<f64>) -> Self {
        Self {
            name,
            a,
            b,
            dynamics: Dynamics::Newtonian,
            check_energy: true,
            work: Work::default(),
        }
    }

    /// Integrate M ẍ = f (default, [`Dynamics::Newtonian`]) or the
    /// first-order M ẋ = f ([`Dynamics::Overdamped`], the lecture's
    /// particle-on-line: forward Euler then gives x⁺ = x + h M⁻¹ f(x); the
    /// stored velocity is (x⁺ − x)/h).
    pub fn with_dynamics(mut self, dynamics: Dynamics) -> Self {
        self.dynamics = dynamics;
        self
    }

    /// Forward (explicit) Euler, the lecture's first form:
    /// v⁺ = v + h M⁻¹ f(x), x⁺ = x + h v.
    pub fn forward_euler() -> Self {
        Self::new("forward Euler", vec![vec![]], vec![1.0])
    }

    /// The explicit midpoint rule: y⁺ = y + h f(y + h/2 f(y)).
    pub fn midpoint() -> Self {
        Self::new("explicit midpoint", vec![vec![], vec![0.5]], vec![0.0, 1.0])
    }

    /// Heun's method (RK2): y⁺ = y + h/2 (f(y) + f(y + h f(y))).
    pub fn heun() -> Self {
        Self::new("Heun (RK2)", vec![vec![], vec![1.0]], vec![0.5, 0.5])
    }

    /// The classic fourth-order Runge–Kutta method.
    pub fn rk4() -> Self {
        Self::new(
            "RK4",
            vec![vec![], vec![0.5], vec![0.0, 0.5], vec![0.0, 0.0, 1.0]],
            vec![1.0 / 6.0, 1.0 / 3.0, 1.0 / 3.0, 1.0 / 6.0],
        )
    }

    /// Whether each step evaluates W at the end state and fails with
    /// [`Error::Inadmissible`] when it is not finite (default `true`; costs
    /// one energy evaluation per step).
    pub fn with_energy_check(mut self, check: bool) -> Self {
        self.check_energy = check;
        self
    }

    /// Number of force evaluations per step.
    pub fn stages(&self) -> usize {
        self.b.len()
    }
}

impl Integrator for RungeKutta {
    fn name(&self) -> &str {
        self.name
    }

    fn step(&mut self, system: &mut System, h: f64) -> Result<StepReport> {
        let stages = self.stages();
        let w = &mut self.work;
        w.begin(system, h, stages)?;
        let overdamped = self.dynamics == Dynamics::Overdamped;
        for i in 0..stages {
            // Stage state Yᵢ = y + h Σⱼ aᵢⱼ kⱼ.
            w.xs.copy_from_slice(&w.x0);
            w.vs.copy_from_slice(&w.v0);
            for (j, &aij) in self.a[i].iter().enumerate() {
                if aij != 0.0 {
                    let s = h * aij;
                    for d in 0..w.xs.len() {
                        w.xs[d] += s * w.kx[j][d];
                        w.vs[d] += s * w.kv[j][d];
                    }
                }
            }
            // kᵢ = f(Yᵢ): (Vᵢ, a(Xᵢ)) for M ẍ = f, (a(Xᵢ), 0) for M ẋ = f;
            // fixed DOFs move kinematically.
            Work::acceleration(
                &mut w.evaluator,
                system,
                &w.xs,
                &mut w.g,
                &w.inv_mass,
                &mut w.kv[i],
            )?;
            if overdamped {
                std::mem::swap(&mut w.kx[i], &mut w.kv[i]);
                w.kv[i].iter_mut().for_each(|k| *k = 0.0);
            } else {
                w.kx[i].copy_from_slice(&w.vs);
            }
            for (d, &fixed) in system.fixed().iter().enumerate() {
                if fixed {
                    w.kx[i][d] = w.v_fixed[d];
                }
            }
        }
        w.xs.copy_from_slice(&w.x0);
        w.vs.copy_from_slice(&w.v0);
        for (i, &bi) in self.b.iter().enumerate() {
            let s = h * bi;
            for d in 0..w.xs.len() {
                w.xs[d] += s * w.kx[i][d];
                w.vs[d] += s * w.kv[i][d];
            }
        }
        if overdamped {
            for d in 0..w.xs.len() {
                w.vs[d] = (w.xs[d] - w.x0[d]) / h;
            }
        }
        w.commit(system, h, self.check_energy, self.name)
    }
}

/// Symplectic (semi-implicit) Euler: v⁺ = v + h M⁻¹ f(x), x⁺ = x + h v⁺.
///
/// First order, one force evaluation per step, and symplectic: on a
/// harmonic oscillator it is stable for hω < 2 and its energy error stays
/// bounded over arbitrarily many steps.
#[derive(Debug, Clone)]
pub struct SymplecticEuler {
    check_energy: bool,
    work: Work,
}

impl Default for SymplecticEuler {
    fn default() -> Self {
        Self::new()
    }
}

impl SymplecticEuler {
    /// The integrator, with the end-of-step energy check on.
    pub fn new() -> Self {
        Self {
            check_energy: true,
            work: Work::default(),
        }
    }

    /// See [`RungeKutta::with_energy_check`].
    pub fn with_energy_check(mut self, check: bool) -> Self {
        self.check_energy = check;
        self
    }
}

impl Integrator for SymplecticEuler {
    fn name(&self) -> &str {
        "symplectic Euler"
    }

    fn step(&mut self, system: &mut System, h: f64) -> Result<StepReport> {
        let w = &mut self.work;
        w.begin(system, h, 1)?;
        Work::acceleration(
            &mut w.evaluator,
            system,
            &w.x0,
            &mut w.g,
            &w.inv_mass,
            &mut w.kv[0],
        )?;
        for d in 0..w.xs.len() {
            w.vs[d] = w.v0[d] + h * w.kv[0][d];
            w.xs[d] = w.x0[d] + h * w.vs[d];
        }
        w.commit(system, h, self.check_energy, "symplectic Euler")
    }
}
