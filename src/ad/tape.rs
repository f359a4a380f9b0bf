//! Tape-based second-order AD for small functions (a few to a few dozen
//! variables): the strategy behind [`crate::ad::psi_stress_tangent`] and
//! [`crate::ad::stencil_energy_gradient_hessian`].
//!
//! A [`TapeDual`] is 16 bytes: its value and the index of the tape node that
//! produced it. Each operation on non-constant numbers appends a [`Node`]
//! holding its (at most two) arguments and its local first and second
//! derivatives to a thread-local tape. After the function has run,
//! [`Pass::hessian`]
//!
//! 1. sweeps it backward for the adjoints v̄ₙ = ∂y/∂vₙ (reverse mode), giving
//!    ∇y = (v̄ of the variables), and flags the nodes the Hessian needs;
//! 2. sweeps it forward, computing the gradient ∇vₙ (w.r.t. the K
//!    variables) of the flagged nodes only — nodes whose gradient is a
//!    multiple of a unit vector (the variables, their scalings, functions of
//!    one variable) keep it as a (variable, coefficient) pair — and
//!    accumulates the Hessian of the output y as
//!
//!    ∇²y = Σₙ v̄ₙ Σ_{p,q ∈ args(n)} (∂²φₙ/∂v_p∂v_q) ∇v_p ∇v_qᵀ,
//!
//!    a sum over the *nonlinear* nodes only: sums, differences and scalings
//!    contribute nothing, a product a·b contributes v̄ (∇a∇bᵀ + ∇b∇aᵀ), a
//!    unary φ(u) contributes v̄ φ''(u) ∇u∇uᵀ. Products of two entries of F
//!    (one-hot gradients) touch a single Hessian entry.
//!
//! A compound operation of many arguments with closed-form derivatives
//! (det F, ‖F‖²: [`compound`]) is one node whose Hessian contribution comes
//! from its kind. Sums with constants, and products with the constants 0
//! and 1, record nothing. Nothing is allocated once the thread-local tape
//! has grown to the size of the largest function evaluated on the thread.
//! Passes nest (a function may itself start a pass); a number used outside
//! the pass that created it is a programming error and panics with a clear
//! message instead of returning wrong derivatives.

use super::compound::Kind;
use super::elementary::second_order_functions;
use super::scalar_traits::scalar_traits;
use nalgebra::SMatrix;
use num_dual::{DualNum, DualStruct, Mappable};
use num_traits::{FromPrimitive, Inv, Num, One, Signed, Zero};
use std::cell::{Cell, RefCell};
use std::cmp::Ordering;
use std::fmt;
use std::iter::{Product, Sum};
use std::ops::{
    Add, AddAssign, Div, DivAssign, Mul, MulAssign, Neg, Rem, RemAssign, Sub, SubAssign,
};

/// "No node": the node index of a constant, the `var` of a node whose
/// gradient is not a multiple of a unit vector.
const NONE: u32 = u32::MAX;
/// Local index of each pass's dummy node, the "argument" (with derivative 0)
/// of operations with fewer than two arguments: it spares the sweeps a branch.
/// Its gradient is 0 · e₀ (a one-variable gradient with coefficient 0).
const DUMMY: u32 = 0;

/// One recorded operation v = φ(a, b).
#[derive(Clone, Copy, Debug)]
struct Node {
    /// Arguments, as indices local to the pass (DUMMY if absent).
    a: u32,
    b: u32,
    /// If ∇v = c e_k (a variable, a scaling of one, a function of one
    /// variable): k; otherwise NONE.
    var: u32,
    /// Some local second derivative is nonzero.
    curved: bool,
    /// A compound operation ([`compound`]): `a` is its index in
    /// `Tape::compounds`; `b`, the derivatives and `c` are unused.
    compound: bool,
    c: f64,
    /// ∂φ/∂a, ∂φ/∂b.
    da: f64,
    db: f64,
    /// ∂²φ/∂a², ∂²φ/∂a∂b, ∂²φ/∂b².
    haa: f64,
    hab: f64,
    hbb: f64,
}

impl Node {
    /// The dummy node, or variable `var`.
    const fn leaf(var: u32, c: f64) -> Self {
        Self {
            a: DUMMY,
            b: DUMMY,
            var,
            curved: false,
            compound: false,
            c,
            da: 0.0,
            db: 0.0,
            haa: 0.0,
            hab: 0.0,
            hbb: 0.0,
        }
    }
}

struct Tape {
    nodes: Vec<Node>,
    /// The innermost active pass: its id (0: none) and the tape index of its
    /// dummy node (node indices in the pass are relative to it).
    pass: u32,
    base: usize,
    /// Last pass id handed out.
    counter: u32,
    /// Scratch for `finish`, per node: adjoint, flags (NEED, HESS) and dense
    /// gradient (K per node).
    adj: Vec<f64>,
    flags: Vec<u8>,
    grads: Vec<f64>,
    /// Scratch for `finish`: the nodes the forward sweep visits.
    work: Vec<u32>,
    /// Variables of the innermost active pass (K).
    k: usize,
    /// The compound operations ([`compound`]) of the active passes and
    /// their arguments.
    compounds: Vec<Compound>,
    cargs: Vec<CompoundArg>,
}

/// One recorded compound operation y = φ(x₁, …, xₙ): its arguments
/// (`cargs[args.0..args.1]`, one per xᵢ, in order), the kind of φ (which
/// gives its second derivatives) and the arguments' values.
#[derive(Clone, Copy, Debug)]
struct Compound {
    kind: Kind,
    args: (u32, u32),
    /// xᵢ is the pass's variable i for every i (the entries of F in a
    /// density's pass): the Hessian entries land at fixed positions.
    identity: bool,
    x: [f64; MAX_ARGS],
}

/// An argument xᵢ of a compound operation, whose gradient is cᵢ e_var
/// (c = 0 and node = DUMMY for a constant).
#[derive(Clone, Copy, Debug)]
struct CompoundArg {
    /// Its node (local index) and variable.
    node: u32,
    var: u32,
    c: f64,
    /// ∂φ/∂xᵢ, and cᵢ ∂φ/∂xᵢ (its share of ∇y).
    g: f64,
    cg: f64,
}

/// The node's dense gradient is needed by the Hessian.
const NEED: u8 = 1;
/// The node is curved with a nonzero adjoint: it contributes to the Hessian.
const HESS: u8 = 2;

impl Tape {
    const fn new() -> Self {
        Self {
            nodes: Vec::new(),
            pass: 0,
            base: 0,
            counter: 0,
            adj: Vec::new(),
            flags: Vec::new(),
            grads: Vec::new(),
            work: Vec::new(),
            k: 0,
            compounds: Vec::new(),
            cargs: Vec::new(),
        }
    }
}

thread_local! {
    /// This thread's tape. A `Cell` of a pointer needs no destructor, so
    /// reading it is a plain thread-local load (a `thread_local!` holding the
    /// tape itself would go through a lazily-initialized, destructor-checking
    /// accessor on every recorded operation).
    static TAPE_PTR: Cell<*const RefCell<Tape>> = const { Cell::new(std::ptr::null()) };
    /// Owns the tape behind `TAPE_PTR` and frees it when the thread exits.
    static TAPE_OWNER: TapeOwner = const { TapeOwner(Cell::new(std::ptr::null())) };
}

struct TapeOwner(Cell<*const RefCell<Tape>>);

impl Drop for TapeOwner {
    fn drop(&mut self) {
        let p = self.0.replace(std::ptr::null());
        if !p.is_null() {
            let _ = TAPE_PTR.try_with(|c| c.set(std::ptr::null()));
            // SAFETY: `p` came from `Box::into_raw` in `new_tape` and is
            // freed only here, once; TAPE_PTR no longer hands it out.
            drop(unsafe { Box::from_raw(p.cast_mut()) });
        }
    }
}

#[cold]
#[inline(never)]
fn new_tape() -> *const RefCell<Tape> {
    let p: *const RefCell<Tape> = Box::into_raw(Box::new(RefCell::new(Tape::new())));
    // If the owner is already gone (AD during thread teardown), the tape is
    // leaked: a few kilobytes, once, rather than a dangling pointer.
    let _ = TAPE_OWNER.try_with(|o| o.0.set(p));
    TAPE_PTR.with(|c| c.set(p));
    p
}

/// This thread's tape.
#[inline(always)]
fn tape() -> &'static RefCell<Tape> {
    let mut p = TAPE_PTR.with(Cell::get);
    if p.is_null() {
        p = new_tape();
    }
    // SAFETY: `p` points to this thread's live tape (set by `new_tape`,
    // cleared before it is freed at thread exit). The reference is used only
    // for the duration of one operation on this thread (never stored or sent
    // elsewhere), and all access goes through the RefCell.
    unsafe { &*p }
}

#[cold]
#[inline(never)]
fn foreign_number() -> ! {
    panic!(
        "ergon::ad: a dual number was used outside the AD pass that created it \
         (stored across calls or sent to another thread)"
    )
}

/// Appends v = φ(a, b) (local indices `a`, `b` of numbers from passes `pa`,
/// `pb`) with derivatives `d` = [∂a, ∂b, ∂aa, ∂ab, ∂bb]; returns its local
/// index and its pass.
#[inline(always)]
fn record(pa: u32, pb: u32, a: u32, b: u32, d: [f64; 5], curved: bool) -> (u32, u32) {
    {
        let t = &mut *tape().borrow_mut();
        if (pa != t.pass) | (pb != t.pass) {
            foreign_number();
        }
        let nodes = &t.nodes[t.base..];
        let (na, nb) = (&nodes[a as usize], &nodes[b as usize]);
        let [da, db, haa, hab, hbb] = d;
        // One-variable gradients stay so under functions of one argument and
        // combinations of two numbers in the same variable (the dummy has
        // c = 0).
        let (var, c) = if b == DUMMY || na.var == nb.var {
            (na.var, na.c * da + nb.c * db)
        } else {
            (NONE, 0.0)
        };
        let index = nodes.len() as u32;
        t.nodes.push(Node {
            a,
            b,
            var,
            curved,
            compound: false,
            c,
            da,
            db,
            haa,
            hab,
            hbb,
        });
        (index, t.pass)
    }
}

/// A number recorded on the thread-local tape: its value and its node.
#[derive(Clone, Copy)]
pub(crate) struct TapeDual {
    re: f64,
    /// Index of the node in its pass, or NONE for a constant.
    node: u32,
    /// Id of the pass the node belongs to (unused for constants).
    pass: u32,
}

impl TapeDual {
    /// A constant.
    #[inline(always)]
    pub(crate) fn constant(re: f64) -> Self {
        Self {
            re,
            node: NONE,
            pass: 0,
        }
    }

    #[inline(always)]
    fn is_const(&self) -> bool {
        self.node == NONE
    }

    /// v = φ(self) with φ(self.re) = `re`, φ' = `d`, φ'' = `h`.
    #[inline(always)]
    fn unary(&self, re: f64, d: f64, h: f64) -> Self {
        if self.is_const() {
            return Self::constant(re);
        }
        if h == 0.0 {
            if d == 1.0 {
                // A shift: same derivatives, same node.
                return Self { re, ..*self };
            }
            if d == 0.0 {
                return Self::constant(re);
            }
        }
        let (node, pass) = record(
            self.pass,
            self.pass,
            self.node,
            DUMMY,
            [d, 0.0, h, 0.0, 0.0],
            h != 0.0,
        );
        Self { re, node, pass }
    }

    /// v = φ(a, b) with value `re`, gradient (da, db) and local Hessian
    /// [[haa, hab], [hab, hbb]].
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    fn binary(a: &Self, b: &Self, re: f64, da: f64, db: f64, haa: f64, hab: f64, hbb: f64) -> Self {
        match (a.is_const(), b.is_const()) {
            (true, true) => Self::constant(re),
            (false, true) => a.unary(re, da, haa),
            (true, false) => b.unary(re, db, hbb),
            (false, false) => {
                let curved = haa != 0.0 || hab != 0.0 || hbb != 0.0;
                let (node, pass) = record(
                    a.pass,
                    b.pass,
                    a.node,
                    b.node,
                    [da, db, haa, hab, hbb],
                    curved,
                );
                Self { re, node, pass }
            }
        }
    }
}

/// The most arguments a compound operation takes (the 9 entries of a 3 × 3
/// F).
pub(crate) const MAX_ARGS: usize = 9;

/// Records y = φ(x₁, …, xₙ), an operation of a known [`Kind`] whose value
/// `y` and gradient `g` (∂φ/∂xᵢ) the caller computed in closed form, as ONE
/// node instead of the dozens its arithmetic would record (det F and ‖F‖²:
/// see `src/ad/compound.rs`); its second derivatives come from the kind.
///
/// Only for arguments whose gradients are multiples of unit vectors (the
/// variables of the pass, their scalings and shifts: the entries of F in a
/// density's pass); `None` when some argument is anything else, and the
/// caller then computes φ with plain arithmetic.
pub(crate) fn compound(kind: Kind, x: &[TapeDual], y: f64, g: &[f64]) -> Option<TapeDual> {
    assert!(x.len() <= MAX_ARGS && g.len() == x.len());
    let t = &mut *tape().borrow_mut();
    let nodes = &t.nodes[t.base..];
    let mut args = [CompoundArg {
        node: DUMMY,
        var: 0,
        c: 0.0,
        g: 0.0,
        cg: 0.0,
    }; MAX_ARGS];
    let mut values = [0.0; MAX_ARGS];
    let (mut constant, mut identity) = (true, true);
    for (i, (xi, &gi)) in x.iter().zip(g).enumerate() {
        values[i] = xi.re;
        if xi.is_const() {
            identity = false;
            continue;
        }
        if xi.pass != t.pass {
            foreign_number();
        }
        let n = &nodes[xi.node as usize];
        if n.var == NONE {
            return None;
        }
        args[i] = CompoundArg {
            node: xi.node,
            var: n.var,
            c: n.c,
            g: gi,
            cg: n.c * gi,
        };
        identity &= n.var as usize == i && n.c == 1.0;
        constant = false;
    }
    if constant {
        return Some(TapeDual::constant(y));
    }
    let from = t.cargs.len() as u32;
    t.cargs.extend_from_slice(&args[..x.len()]);
    let index = nodes.len() as u32;
    let at = t.compounds.len() as u32;
    t.compounds.push(Compound {
        kind,
        args: (from, from + x.len() as u32),
        identity,
        x: values,
    });
    t.nodes.push(Node {
        a: at,
        b: DUMMY,
        var: NONE,
        curved: true,
        compound: true,
        c: 0.0,
        da: 0.0,
        db: 0.0,
        haa: 0.0,
        hab: 0.0,
        hbb: 0.0,
    });
    Some(TapeDual {
        re: y,
        node: index,
        pass: t.pass,
    })
}

/// An active AD pass: created by [`Pass::begin`], it owns the tape nodes
/// recorded after it; dropping it (also on unwinding) removes them.
pub(crate) struct Pass {
    id: u32,
    base: usize,
    /// The enclosing pass's id, base and K.
    prev: (u32, usize, usize),
    /// Lengths of the compound tables when the pass began.
    tables: [usize; 2],
}

/// The gradient of a node: a multiple of a unit vector, or stored densely.
#[derive(Clone, Copy)]
enum Grad<'a, const K: usize> {
    Unit(usize, f64),
    Dense(&'a [f64; K]),
}

impl Pass {
    /// Starts a pass and creates its `K` variables with values `x`.
    pub(crate) fn begin<const K: usize>(x: &[f64; K]) -> (Self, [TapeDual; K]) {
        {
            let t = &mut *tape().borrow_mut();
            t.counter = t.counter.wrapping_add(1).max(1);
            let id = t.counter;
            let base = t.nodes.len();
            let prev = (
                std::mem::replace(&mut t.pass, id),
                std::mem::replace(&mut t.base, base),
                std::mem::replace(&mut t.k, K),
            );
            let tables = [t.compounds.len(), t.cargs.len()];
            // The dummy, then the variables (one capacity check).
            t.nodes.extend(
                std::iter::once(Node::leaf(0, 0.0))
                    .chain((0..K as u32).map(|k| Node::leaf(k, 1.0))),
            );
            let vars = std::array::from_fn(|k| TapeDual {
                re: x[k],
                node: k as u32 + 1,
                pass: id,
            });
            (
                Self {
                    id,
                    base,
                    prev,
                    tables,
                },
                vars,
            )
        }
    }

    /// Ends the pass: the value of `y`, its gradient (written to `g`, of
    /// length K) and its Hessian (written to `h`, which must be zero).
    pub(crate) fn hessian<const K: usize>(
        self,
        y: TapeDual,
        g: &mut [f64],
        h: &mut SMatrix<f64, K, K>,
    ) -> f64 {
        assert_eq!(g.len(), K);
        g.fill(0.0);
        if y.is_const() {
            return y.re;
        }
        if y.pass != self.id {
            foreign_number();
        }
        finish_on::<K>(&mut tape().borrow_mut(), self.base, y.node, g, h);
        y.re
    }
}

impl Drop for Pass {
    fn drop(&mut self) {
        let mut t = tape().borrow_mut();
        t.nodes.truncate(self.base);
        let [c, a] = self.tables;
        t.compounds.truncate(c);
        t.cargs.truncate(a);
        (t.pass, t.base, t.k) = self.prev;
    }
}

/// The sweeps of [`Pass::hessian`] for the output node `y` (local index) of
/// the pass starting at `base` (see the module documentation).
#[inline(never)]
fn finish_on<const K: usize>(
    t: &mut Tape,
    base: usize,
    y: u32,
    g: &mut [f64],
    h: &mut SMatrix<f64, K, K>,
) {
    let nodes = &t.nodes[base..base + y as usize + 1];
    let m = nodes.len();
    // Slices, not Vecs, in the loops: stores through them cannot alias the
    // Vec headers, so pointers and lengths stay in registers.
    t.adj.clear();
    t.adj.resize(m, 0.0);
    let adj = &mut t.adj[..];
    adj[m - 1] = 1.0;

    // 1. Reverse sweep: adjoints v̄ (hence ∇y). For the Hessian, also flag
    // the curved nodes with v̄ ≠ 0 (HESS) and the nodes whose dense gradient
    // they need (NEED: arguments of flagged nodes; one-variable gradients
    // are never stored).
    t.flags.clear();
    t.flags.resize(m, 0);
    let flags = &mut t.flags[..];
    // The flagged nodes, in reverse tape order.
    let work = &mut t.work;
    work.clear();
    let (compounds, cargs) = (&t.compounds[..], &t.cargs[..]);
    for i in (1..m).rev() {
        let n = &nodes[i];
        let w = adj[i];
        let mut f = flags[i];
        if n.compound {
            // Its arguments have one-variable gradients: they need nothing.
            let cp = &compounds[n.a as usize];
            if w != 0.0 {
                for arg in &cargs[cp.args.0 as usize..cp.args.1 as usize] {
                    adj[arg.node as usize] += w * arg.g;
                }
                if n.curved {
                    f |= HESS;
                }
            }
            flags[i] = f;
            if f != 0 {
                work.push(i as u32);
            }
            continue;
        }
        let (a, b) = (n.a as usize, n.b as usize);
        if w != 0.0 {
            adj[a] += w * n.da;
            // Not the dummy: every unary node adding to its adjoint would
            // chain them all through one memory location.
            if b != DUMMY as usize {
                adj[b] += w * n.db;
            }
            if n.curved {
                f |= HESS;
            }
        }
        // Even with v̄ = 0 a node may feed a curved node: its gradient, and
        // so its arguments' gradients, are then needed all the same.
        if n.var != NONE {
            f &= !NEED;
        }
        flags[i] = f;
        if f != 0 {
            flags[a] |= NEED;
            flags[b] |= NEED;
            work.push(i as u32);
        }
    }
    // The variables are the local nodes 1..=K.
    for (k, gk) in g.iter_mut().enumerate().take(m.saturating_sub(1)) {
        *gk = adj[k + 1];
    }

    // 2. In tape order: dense gradients of the NEED nodes, and
    // ∇²y += v̄ₙ Σ ∂²φₙ ∇v_p ∇v_qᵀ for the HESS nodes.
    if t.grads.len() < m * K {
        t.grads.resize(m * K, 0.0);
    }
    let grads = &mut t.grads[..m * K];
    let flags = &t.flags[..m];
    let h = h.as_mut_slice();
    for &i in t.work.iter().rev() {
        let i = i as usize;
        let f = flags[i];
        let n = &nodes[i];
        if n.compound {
            let cp = &compounds[n.a as usize];
            let args = &cargs[cp.args.0 as usize..cp.args.1 as usize];
            if f & NEED != 0 {
                let gi = &mut grads[i * K..i * K + K];
                gi.fill(0.0);
                for arg in args {
                    gi[arg.var as usize] += arg.cg;
                }
            }
            if f & HESS != 0 {
                // w ∂²φ/∂x_p∂x_q (∇x_p∇x_qᵀ + ∇x_q∇x_pᵀ)
                //   = w ∂²φ/∂x_p∂x_q c_p c_q (e_k e_lᵀ + e_l e_kᵀ),
                // on the lower triangle.
                let w = adj[i];
                if cp.identity {
                    cp.kind.second_derivatives(&cp.x, |p, q, v| {
                        h[p.min(q) * K + p.max(q)] += w * v;
                    });
                } else {
                    cp.kind.second_derivatives(&cp.x, |p, q, v| {
                        let (ap, aq) = (&args[p], &args[q]);
                        let (k, l) = (ap.var as usize, aq.var as usize);
                        let twice = if p != q && k == l { 2.0 } else { 1.0 };
                        h[k.min(l) * K + k.max(l)] += twice * w * v * ap.c * aq.c;
                    });
                }
            }
            continue;
        }
        let (done, rest) = grads.split_at_mut(i * K);
        let grad = |j: u32| {
            let nj = &nodes[j as usize];
            if nj.var != NONE {
                Grad::Unit(nj.var as usize, nj.c)
            } else {
                Grad::Dense(dense_row::<K>(done, j as usize))
            }
        };
        let (ga, gb) = (grad(n.a), grad(n.b));
        if f & NEED != 0 {
            let gi: &mut [f64; K] = (&mut rest[..K]).try_into().expect("K entries");
            match (ga, gb) {
                (Grad::Unit(k, c), Grad::Unit(l, e)) => {
                    *gi = [0.0; K];
                    gi[k] += n.da * c;
                    gi[l] += n.db * e;
                }
                (Grad::Dense(p), Grad::Unit(k, c)) => {
                    *gi = p.map(|x| n.da * x);
                    gi[k] += n.db * c;
                }
                (Grad::Unit(k, c), Grad::Dense(q)) => {
                    *gi = q.map(|x| n.db * x);
                    gi[k] += n.da * c;
                }
                (Grad::Dense(p), Grad::Dense(q)) => {
                    *gi = std::array::from_fn(|k| n.da * p[k] + n.db * q[k]);
                }
            }
        }
        if f & HESS != 0 {
            let w = adj[i];
            if n.a == n.b {
                // φ(u, u), e.g. u · u: one square, (haa + 2 hab + hbb) ∇u∇uᵀ.
                let s = n.haa + 2.0 * n.hab + n.hbb;
                if s != 0.0 {
                    add_square::<K>(h, ga, w * s);
                }
            } else {
                if n.haa != 0.0 {
                    add_square::<K>(h, ga, w * n.haa);
                }
                if n.hab != 0.0 {
                    add_outer::<K>(h, ga, gb, w * n.hab);
                }
                if n.hbb != 0.0 {
                    add_square::<K>(h, gb, w * n.hbb);
                }
            }
        }
    }
    // Accumulated on the lower triangle (i ≥ j) only; mirrored so that the
    // result is exactly symmetric.
    for j in 0..K {
        for i in 0..j {
            h[j * K + i] = h[i * K + j];
        }
    }
}

/// Row `j` of the dense gradients (K per node).
#[inline(always)]
fn dense_row<const K: usize>(grads: &[f64], j: usize) -> &[f64; K] {
    grads[j * K..j * K + K].try_into().expect("K entries")
}

/// H += s u uᵀ on the lower triangle (H column-major, K × K).
#[inline(always)]
fn add_square<const K: usize>(h: &mut [f64], u: Grad<'_, K>, s: f64) {
    match u {
        Grad::Unit(k, a) => h[k * K + k] += s * a * a,
        Grad::Dense(p) => {
            for (j, col) in h.chunks_exact_mut(K).enumerate() {
                let sj = s * p[j];
                if sj != 0.0 {
                    for (hij, pi) in col[j..].iter_mut().zip(&p[j..]) {
                        *hij += pi * sj;
                    }
                }
            }
        }
    }
}

/// H += s (u vᵀ + v uᵀ) on the lower triangle (H column-major, K × K).
#[inline(always)]
fn add_outer<const K: usize>(h: &mut [f64], u: Grad<'_, K>, v: Grad<'_, K>, s: f64) {
    match (u, v) {
        (Grad::Unit(k, a), Grad::Unit(l, b)) => {
            let x = s * a * b;
            let (r, c) = if k >= l { (k, l) } else { (l, k) };
            h[c * K + r] += if k == l { 2.0 * x } else { x };
        }
        (Grad::Unit(k, a), Grad::Dense(d)) | (Grad::Dense(d), Grad::Unit(k, a)) => {
            // column k (rows ≥ k) and row k (columns < k); (k, k) twice.
            let sa = s * a;
            for (j, dj) in d.iter().enumerate().take(k) {
                h[j * K + k] += sa * dj;
            }
            h[k * K + k] += 2.0 * sa * d[k];
            for (j, dj) in d.iter().enumerate().skip(k + 1) {
                h[k * K + j] += sa * dj;
            }
        }
        (Grad::Dense(p), Grad::Dense(q)) => {
            for (j, col) in h.chunks_exact_mut(K).enumerate() {
                let (pj, qj) = (s * p[j], s * q[j]);
                for ((hij, pi), qi) in col[j..].iter_mut().zip(&p[j..]).zip(&q[j..]) {
                    *hij += pi * qj + qi * pj;
                }
            }
        }
    }
}

// ---------------------------------------------------------------------------
// Arithmetic
// ---------------------------------------------------------------------------

impl Add for TapeDual {
    type Output = Self;
    #[inline]
    fn add(self, b: Self) -> Self {
        Self::binary(&self, &b, self.re + b.re, 1.0, 1.0, 0.0, 0.0, 0.0)
    }
}

impl Sub for TapeDual {
    type Output = Self;
    #[inline]
    fn sub(self, b: Self) -> Self {
        Self::binary(&self, &b, self.re - b.re, 1.0, -1.0, 0.0, 0.0, 0.0)
    }
}

impl Mul for TapeDual {
    type Output = Self;
    #[inline]
    fn mul(self, b: Self) -> Self {
        Self::binary(&self, &b, self.re * b.re, b.re, self.re, 0.0, 1.0, 0.0)
    }
}

impl Div for TapeDual {
    type Output = Self;
    #[inline]
    fn div(self, b: Self) -> Self {
        let r = b.re.recip();
        let q = self.re * r;
        // ∂(a/b)/∂b = −a/b², ∂²/∂a∂b = −1/b², ∂²/∂b² = 2a/b³
        Self::binary(&self, &b, q, r, -q * r, 0.0, -r * r, 2.0 * q * r * r)
    }
}

impl Rem for TapeDual {
    type Output = Self;
    /// a mod b = a − b trunc(a/b), differentiated where trunc is locally
    /// constant.
    #[inline]
    fn rem(self, b: Self) -> Self {
        let q = (self.re / b.re).trunc();
        Self::binary(&self, &b, self.re % b.re, 1.0, -q, 0.0, 0.0, 0.0)
    }
}

impl Neg for TapeDual {
    type Output = Self;
    #[inline]
    fn neg(self) -> Self {
        self.unary(-self.re, -1.0, 0.0)
    }
}

impl Neg for &TapeDual {
    type Output = TapeDual;
    #[inline]
    fn neg(self) -> TapeDual {
        -*self
    }
}

impl Add<f64> for TapeDual {
    type Output = Self;
    #[inline]
    fn add(self, c: f64) -> Self {
        Self {
            re: self.re + c,
            ..self
        }
    }
}

impl Sub<f64> for TapeDual {
    type Output = Self;
    #[inline]
    fn sub(self, c: f64) -> Self {
        Self {
            re: self.re - c,
            ..self
        }
    }
}

impl Mul<f64> for TapeDual {
    type Output = Self;
    #[inline]
    fn mul(self, c: f64) -> Self {
        self.unary(self.re * c, c, 0.0)
    }
}

impl Div<f64> for TapeDual {
    type Output = Self;
    #[inline]
    fn div(self, c: f64) -> Self {
        self.unary(self.re / c, c.recip(), 0.0)
    }
}

impl Rem<f64> for TapeDual {
    type Output = Self;
    /// a mod c: the derivatives of a, the value a.re mod c.
    #[inline]
    fn rem(self, c: f64) -> Self {
        Self {
            re: self.re % c,
            ..self
        }
    }
}

// ---------------------------------------------------------------------------
// num-traits, comparisons, formatting
// ---------------------------------------------------------------------------

scalar_traits!([] TapeDual);

impl fmt::Debug for TapeDual {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let mut d = f.debug_struct("TapeDual");
        d.field("re", &self.re);
        if !self.is_const() {
            d.field("node", &self.node);
        }
        d.finish()
    }
}

impl fmt::Display for TapeDual {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        fmt::Display::fmt(&self.re, f)?;
        if !self.is_const() {
            write!(f, " (tape node {})", self.node)?;
        }
        Ok(())
    }
}

// ---------------------------------------------------------------------------
// DualNum: elementary functions (value, φ', φ'')
// ---------------------------------------------------------------------------

impl DualNum for TapeDual {
    type Primitive = f64;
    const NDERIV: usize = 2;
    type InnerDual = f64;

    #[inline]
    fn from_re(re: f64) -> Self {
        Self::constant(re)
    }

    #[inline]
    fn scale(self, factor: &f64) -> Self {
        self * *factor
    }

    /// θ = atan2(a, b): ∂θ/∂a = b/r², ∂θ/∂b = −a/r², ∂²θ/∂a² = −2ab/r⁴,
    /// ∂²θ/∂a∂b = (a² − b²)/r⁴, ∂²θ/∂b² = 2ab/r⁴ (r² = a² + b²).
    #[inline]
    fn atan2(&self, other: Self) -> Self {
        let (a, b) = (self.re, other.re);
        let r2 = (a * a + b * b).recip();
        let r4 = r2 * r2;
        Self::binary(
            self,
            &other,
            a.atan2(b),
            b * r2,
            -a * r2,
            -2.0 * a * b * r4,
            (a * a - b * b) * r4,
            2.0 * a * b * r4,
        )
    }

    second_order_functions!(unary);
}

#[cfg(test)]
mod tests {
    use super::*;

    fn recorded() -> usize {
        tape().borrow().nodes.len()
    }

    #[test]
    fn shifts_and_constants_record_nothing() {
        let (pass, [x, y]) = Pass::begin(&[2.0, 3.0]);
        let n0 = recorded();
        let z = (x + 1.0) - 0.5 + TapeDual::constant(4.0) * 1.0 + y * 0.0;
        assert_eq!(recorded(), n0, "x + c and c · y with c ∈ {{0, 1}} are free");
        let w = z * y;
        assert_eq!(recorded(), n0 + 1, "only the product is recorded");
        let mut g = [0.0; 2];
        let mut h = SMatrix::<f64, 2, 2>::zeros();
        // w = (x + 4.5) y: ∇ = (y, x + 4.5), ∇² = [[0, 1], [1, 0]]
        let v = pass.hessian(w, &mut g, &mut h);
        assert_eq!((v, g), (19.5, [3.0, 6.5]));
        assert_eq!(h, SMatrix::<f64, 2, 2>::new(0.0, 1.0, 1.0, 0.0));
        assert_eq!(recorded(), 0, "the pass removed its nodes");
    }

    #[test]
    fn det_and_norm_of_the_variables_record_one_node_each() {
        use crate::math::{det, norm_squared};
        let x: [f64; 9] = std::array::from_fn(|k| 1.0 + 0.1 * k as f64 * (k % 2) as f64);
        let (pass, v) = Pass::begin(&x);
        let f = SMatrix::<TapeDual, 3, 3>::from_column_slice(&v);
        let n0 = recorded();
        let (j, i1) = (det(&f), norm_squared(&f));
        assert_eq!(recorded(), n0 + 2, "one compound node each");
        let i4 = crate::math::fourth_invariant(&f, &nalgebra::Vector3::new(0.6, 0.0, 0.8));
        assert_eq!(recorded(), n0 + 3);
        let _ = det(&(f * f));
        assert!(recorded() > n0 + 10, "dense arguments take the arithmetic");
        let y = j * i1 + i4 * i4;
        let mut g = [0.0; 9];
        let mut h = SMatrix::<f64, 9, 9>::zeros();
        let value = pass.hessian(y, &mut g, &mut h);
        let fr = SMatrix::<f64, 3, 3>::from_column_slice(&x);
        let a = nalgebra::Vector3::new(0.6, 0.0, 0.8);
        let i4r = crate::math::fourth_invariant(&fr, &a);
        assert_eq!(value, det(&fr) * norm_squared(&fr) + i4r * i4r);
        assert_eq!(h, h.transpose());
    }
}
