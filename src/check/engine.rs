//! The check itself, on flat coordinate vectors, behind an object-safe
//! trait so that it is compiled once (only the small adapters in
//! `targets.rs` are monomorphized per energy).

use super::Options;
use super::report::{Discrepancy, Entry, Report, Status, Taylor, TaylorStep};
use crate::error::Error;
use nalgebra::{DMatrix, DVector};
use std::panic::{AssertUnwindSafe, catch_unwind};

/// A remainder counts as measured only above this multiple of the estimated
/// round-off of the terms it is computed from; below, it is at round-off.
const RESOLUTION: f64 = 1e3;

/// Everything the check needs from the code under test, on flat coordinates.
pub(crate) trait Target {
    /// What is checked, for the report's title.
    fn description(&self) -> String;
    /// Number of coordinates.
    fn dimension(&self) -> usize;
    /// ℓ: the length scale of the point (> 0).
    fn length_scale(&self, x: &[f64]) -> f64;
    /// E(x).
    fn energy(&self, x: &[f64]) -> f64;
    /// The provided gradient.
    fn gradient(&self, x: &[f64]) -> DVector<f64>;
    /// The provided Hessian.
    fn hessian(&self, x: &[f64]) -> DMatrix<f64>;
    /// The provided combined method, if the target has one: its name and
    /// (E, g, H).
    fn combined(&self, x: &[f64]) -> Option<(&'static str, f64, DVector<f64>, DMatrix<f64>)>;
    /// (E, g, H) by AD.
    fn ad(&self, x: &[f64]) -> (f64, DVector<f64>, DMatrix<f64>);
    /// `true` when the provided gradient and Hessian are bit-identical to
    /// the AD default's (`ad::evaluate` / `ad::evaluate_stencil` at the
    /// same request): the code under test is ψ- (or E-) only, and its rows
    /// against AD compare AD with itself.
    fn is_ad_default(&self, x: &[f64]) -> bool;
    /// Name of coordinate i, e.g. `x1.y`, `F[(0,1)]`.
    fn coordinate_name(&self, i: usize) -> String;
    /// Name of gradient entry i, e.g. `gradient[4] (x1.y)`, `P[(0,1)]`.
    fn gradient_name(&self, i: usize) -> String;
    /// Name of Hessian entry (i, j).
    fn hessian_name(&self, i: usize, j: usize) -> String;
}

/// Runs every check on `t` at `x`; never panics on a bad energy.
pub(crate) fn run(t: &dyn Target, x: &[f64], o: &Options) -> Report {
    let mut report = Report::new(t.description(), o.clone());
    if let Err(e) = validate(t, x, o) {
        report.status = Status::InvalidInput(e);
        return report;
    }
    if let Err(payload) = catch_unwind(AssertUnwindSafe(|| measure(t, x, o, &mut report))) {
        let msg = payload
            .downcast_ref::<&str>()
            .map(|s| s.to_string())
            .or_else(|| payload.downcast_ref::<String>().cloned())
            .unwrap_or_else(|| "(non-string panic payload)".to_string());
        report.status = Status::Panicked(msg);
    }
    report
}

fn validate(t: &dyn Target, x: &[f64], o: &Options) -> Result<(), Error> {
    let n = t.dimension();
    if x.len() != n {
        return Err(Error::SizeMismatch {
            context: "derivative check: coordinates".into(),
            expected: n,
            got: x.len(),
        });
    }
    if let Some(i) = x.iter().position(|v| !v.is_finite()) {
        return Err(Error::NonFinite(format!(
            "derivative check point: {} = {}",
            t.coordinate_name(i),
            x[i]
        )));
    }
    let parameter = |name, value, reason| Error::InvalidParameter {
        name,
        value,
        reason,
    };
    for (name, value) in [
        ("ad_tolerance", o.ad_tolerance),
        ("fd_tolerance", o.fd_tolerance),
    ] {
        if value.is_nan() || value < 0.0 {
            return Err(parameter(name, value, "a tolerance must be >= 0 (or +inf)"));
        }
    }
    if o.min_order.is_nan() {
        return Err(parameter("min_order", o.min_order, "must not be NaN"));
    }
    if !(o.fd_step.is_finite() && o.fd_step > 0.0) {
        return Err(parameter("fd_step", o.fd_step, "must be finite and > 0"));
    }
    if o.epsilons.is_empty() {
        return Err(parameter("epsilons", 0.0, "needs at least one step"));
    }
    for (k, &e) in o.epsilons.iter().enumerate() {
        if !(e.is_finite() && e > 0.0) {
            return Err(parameter("epsilons", e, "steps must be finite and > 0"));
        }
        if k > 0 && e >= o.epsilons[k - 1] {
            return Err(parameter("epsilons", e, "steps must strictly decrease"));
        }
    }
    if let Some(d) = &o.direction {
        if d.len() != n {
            return Err(Error::SizeMismatch {
                context: "derivative check: Taylor direction".into(),
                expected: n,
                got: d.len(),
            });
        }
        if let Some(i) = d.iter().position(|v| !v.is_finite()) {
            return Err(Error::NonFinite(format!(
                "derivative check direction: component {i} = {}",
                d[i]
            )));
        }
        if d.iter().all(|&v| v == 0.0) {
            return Err(parameter("direction", 0.0, "must not be zero"));
        }
    }
    Ok(())
}

/// Records the first non-finite value found away from the test point.
#[derive(Default)]
struct FirstBad(Option<Status>);

impl FirstBad {
    fn note(&mut self, value: f64, what: impl FnOnce() -> String) {
        if self.0.is_none() && !value.is_finite() {
            self.0 = Some(if value.is_nan() {
                Status::NaN(what())
            } else {
                Status::Infinite(what())
            });
        }
    }
}

/// max |vᵢ|, NaN if any vᵢ is NaN (`f64::max` alone would skip it).
fn max_abs<'a>(v: impl IntoIterator<Item = &'a f64>) -> f64 {
    v.into_iter().fold(0.0, |m: f64, x| {
        if m.is_nan() || x.is_nan() {
            f64::NAN
        } else {
            m.max(x.abs())
        }
    })
}

fn positive_or(a: f64, b: f64) -> f64 {
    if a > 0.0 {
        a
    } else if b > 0.0 {
        b
    } else {
        f64::MIN_POSITIVE
    }
}

/// The entry maximizing |provided − reference| (NaN wins) and the maximum / scale.
fn worst_of(
    indices: impl Iterator<Item = (usize, usize)>,
    mut pair: impl FnMut(usize, usize) -> (f64, f64),
    scale: f64,
) -> (Option<f64>, Option<(usize, usize)>) {
    let mut best: Option<(f64, (usize, usize))> = None;
    for (i, j) in indices {
        let (p, r) = pair(i, j);
        let e = (p - r).abs() / scale;
        let better = match best {
            None => true,
            Some((b, _)) => e > b || (e.is_nan() && !b.is_nan()),
        };
        if better {
            best = Some((e, (i, j)));
        }
    }
    (best.map(|b| b.0), best.map(|b| b.1))
}

/// SplitMix64: a tiny reproducible generator for the default direction.
struct SplitMix64(u64);

impl SplitMix64 {
    fn next_f64(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
        (z >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
    }
}

/// The Taylor direction, scaled so that ‖d‖∞ = ℓ.
fn direction(o: &Options, n: usize, l: f64) -> DVector<f64> {
    let mut d = match &o.direction {
        Some(d) => DVector::from_column_slice(d),
        None => {
            let mut rng = SplitMix64(o.seed);
            DVector::from_fn(n, |_, _| rng.next_f64())
        }
    };
    let m = max_abs(d.iter());
    if m > 0.0 {
        d *= l / m;
    }
    d
}

/// Orders, observed order and verdict of a Taylor sequence.
fn assess(steps: &mut [TaylorStep], min_order: f64) -> Taylor {
    let measured = |s: &TaylorStep| s.remainder.is_finite() && !s.round_off;
    let mut orders = Vec::new();
    for k in 1..steps.len() {
        if measured(&steps[k - 1]) && measured(&steps[k]) {
            let o = (steps[k - 1].remainder / steps[k].remainder).ln()
                / (steps[k - 1].epsilon / steps[k].epsilon).ln();
            steps[k].order = Some(o);
            orders.push(o);
        }
    }
    let admissible = steps.iter().filter(|s| s.remainder.is_finite()).count();
    let any_measured = steps.iter().any(measured);
    let (observed_order, passed, note) = if let Some(tail) = orders.len().checked_sub(3) {
        let mut last = orders[tail..].to_vec();
        last.sort_by(f64::total_cmp);
        let o = last[1];
        let note = (o < min_order).then(|| {
            format!("the remainder decreases as O(eps^{o:.2}), not O(eps^2): the derivative is inconsistent")
        });
        (Some(o), o >= min_order, note)
    } else if !orders.is_empty() {
        let o = orders.iter().sum::<f64>() / orders.len() as f64;
        let note = Some(format!(
            "only {} order(s) measurable before round-off",
            orders.len()
        ));
        (Some(o), o >= min_order, note)
    } else if admissible == 0 {
        let note = "every step x + eps d is inadmissible or NaN: pass smaller epsilons";
        (None, false, Some(note.to_string()))
    } else if any_measured {
        let note = "no two consecutive remainders above round-off: pass other epsilons";
        (None, false, Some(note.to_string()))
    } else {
        let note = "every remainder is at round-off level: consistent to machine precision";
        (None, true, Some(note.to_string()))
    };
    // `min_order = −∞` disables the test (Options' docs): whatever the
    // steps showed, it passes.
    let passed = passed || min_order == f64::NEG_INFINITY;
    Taylor {
        steps: steps.to_vec(),
        observed_order,
        passed,
        note,
    }
}

/// E, the provided g and H, and AD's g and H at the test point.
struct AtPoint {
    e0: f64,
    g: DVector<f64>,
    h: DMatrix<f64>,
    g_ad: DVector<f64>,
    h_ad: DMatrix<f64>,
}

/// The natural scales of the comparisons (see the module docs of `check`).
struct Scales {
    /// ℓ, the length scale of x.
    l: f64,
    g: f64,
    h: f64,
    e: f64,
    /// ‖x‖∞ / ℓ (at least 1): the amplification of the rounding of x.
    offset: f64,
}

/// Central finite differences at x, column by column.
struct FiniteDifferences {
    g: DVector<f64>,
    h: DMatrix<f64>,
    /// Whether coordinate i's column was measured (both steps admissible).
    ok: Vec<bool>,
}

/// What the steps of a check have found so far.
#[derive(Default)]
struct Findings {
    bad: FirstBad,
    failures: Vec<String>,
}

/// Every check at x, in order: the point itself, the combined method,
/// finite differences, the comparisons, the Taylor tests.
fn measure(t: &dyn Target, x: &[f64], o: &Options, r: &mut Report) {
    let Some(p) = evaluate_at_point(t, x, r) else {
        return;
    };
    let s = scales(t, x, &p);
    r.length_scale = s.l;
    let mut found = Findings::default();
    check_combined(t, x, o, &p, &s, r, &mut found);
    let fd = finite_differences(t, x, o, s.l, &mut found);
    compare(t, o, &p, &fd, &s, r, &mut found);
    taylor_tests(t, x, o, &p, &s, r, &mut found);
    r.failures = found.failures;
    r.status = match found.bad.0 {
        Some(status) => status,
        None if r.failures.is_empty() => Status::Passed,
        None => Status::Failed,
    };
}

/// E, g and H (provided and AD) at x, or `None` with `r.status` set when x
/// is inadmissible or something there is not finite.
fn evaluate_at_point(t: &dyn Target, x: &[f64], r: &mut Report) -> Option<AtPoint> {
    let e0 = t.energy(x);
    r.energy = e0;
    if e0.is_nan() {
        r.status = Status::NaN("the energy E(x) at the test point is NaN".into());
        return None;
    }
    if e0 == f64::INFINITY {
        r.status = Status::Inadmissible;
        return None;
    }
    if e0 == f64::NEG_INFINITY {
        r.status = Status::Infinite("the energy E(x) at the test point is -inf".into());
        return None;
    }
    let g = t.gradient(x);
    let h = t.hessian(x);
    let (_, g_ad, h_ad) = t.ad(x);
    if let Some(status) = non_finite_at_point(t, &g, &h, &g_ad, &h_ad) {
        r.status = status;
        return None;
    }
    r.ad_default = t.is_ad_default(x);
    if r.ad_default {
        r.notes.push(
            "the derivatives are the AD default (nothing hand-coded: bit-identical to `ad::evaluate`), \
             so the rows against AD compare AD with itself and are NOT an independent check; \
             the finite-difference and Taylor rows are"
                .to_string(),
        );
    }
    Some(AtPoint {
        e0,
        g,
        h,
        g_ad,
        h_ad,
    })
}

/// Natural scales: the size of g, or of the gradient change over a
/// deformation of size ℓ, whichever is larger (and so on).
fn scales(t: &dyn Target, x: &[f64], p: &AtPoint) -> Scales {
    let l = t.length_scale(x);
    let g_norm = max_abs(p.g_ad.iter());
    let h_norm = max_abs(p.h_ad.iter());
    let g = positive_or(g_norm.max(h_norm * l), p.e0.abs() / l);
    let h = positive_or(h_norm.max(g_norm / l), p.e0.abs() / (l * l));
    Scales {
        l,
        g,
        h,
        e: p.e0.abs().max(g * l),
        // Coordinates far from the origin (relative to ℓ) carry an absolute
        // rounding error ε‖x‖∞ that differences of them amplify by ‖x‖∞ / ℓ.
        offset: (max_abs(x.iter()) / l).max(1.0),
    }
}

/// The combined method (if any) against the separate methods.
fn check_combined(
    t: &dyn Target,
    x: &[f64],
    o: &Options,
    p: &AtPoint,
    s: &Scales,
    r: &mut Report,
    found: &mut Findings,
) {
    let Some((name, e_c, g_c, h_c)) = t.combined(x) else {
        return;
    };
    let parts = [
        ("energy", (e_c - p.e0).abs() / s.e),
        ("gradient", max_abs((&g_c - &p.g).iter()) / s.g),
        ("Hessian", max_abs((&h_c - &p.h).iter()) / s.h),
    ];
    let (part, worst) = parts.iter().copied().fold(("energy", 0.0), |a, b| {
        if b.1 > a.1 || b.1.is_nan() { b } else { a }
    });
    r.combined = Some(worst);
    found.bad.note(worst, || {
        format!("`{name}` returns a non-finite {part} at the test point")
    });
    if worst.is_nan() || worst > o.ad_tolerance {
        found.failures.push(format!(
            "`{name}` disagrees with the separate methods: {part} differs by {worst:.3e} (relative) > {:.1e}",
            o.ad_tolerance
        ));
    }
}

/// Central finite differences: of E for the gradient, of the provided
/// gradient for the Hessian (one column per coordinate).
fn finite_differences(
    t: &dyn Target,
    x: &[f64],
    o: &Options,
    l: f64,
    found: &mut Findings,
) -> FiniteDifferences {
    let n = t.dimension();
    let step = o.fd_step * l;
    let mut xp = x.to_vec();
    let mut g_fd = DVector::from_element(n, f64::NAN);
    let mut h_fd = DMatrix::from_element(n, n, f64::NAN);
    let mut fd_ok = vec![true; n];
    let mut inadmissible = Vec::new();
    let bad = &mut found.bad;
    for i in 0..n {
        let xi = x[i];
        xp[i] = xi + step;
        let (hp, ep) = (xp[i] - xi, t.energy(&xp));
        let gp = ep.is_finite().then(|| t.gradient(&xp));
        xp[i] = xi - step;
        let (hm, em) = (xi - xp[i], t.energy(&xp));
        let gm = em.is_finite().then(|| t.gradient(&xp));
        xp[i] = xi;
        let at = |sign: &str| {
            format!(
                "at x {sign} h e_{i} ({}, h = {step:.3e}, a finite-difference step)",
                t.coordinate_name(i)
            )
        };
        for (e, sign) in [(ep, "+"), (em, "-")] {
            if e != f64::INFINITY {
                bad.note(e, || format!("the energy is {e} {}", at(sign)));
            }
        }
        let (Some(gp), Some(gm)) = (gp, gm) else {
            fd_ok[i] = false;
            if ep == f64::INFINITY || em == f64::INFINITY {
                inadmissible.push(t.coordinate_name(i));
            }
            continue;
        };
        for (gv, sign) in [(&gp, "+"), (&gm, "-")] {
            if let Some(k) = gv.iter().position(|v| !v.is_finite()) {
                bad.note(gv[k], || {
                    format!(
                        "the provided {} is {} {}",
                        t.gradient_name(k),
                        gv[k],
                        at(sign)
                    )
                });
            }
        }
        g_fd[i] = (ep - em) / (hp + hm);
        h_fd.set_column(i, &((&gp - &gm) / (hp + hm)));
    }
    if !inadmissible.is_empty() {
        found.failures.push(format!(
            "finite differences with h = {step:.3e} leave the admissible set (E = +inf) along {}: pass a smaller fd_step",
            inadmissible.join(", ")
        ));
    }
    FiniteDifferences {
        g: g_fd,
        h: h_fd,
        ok: fd_ok,
    }
}

/// The provided g and H against AD and finite differences, and H against
/// its transpose: the worst entries into `r`, the failures into `found`.
fn compare(
    t: &dyn Target,
    o: &Options,
    p: &AtPoint,
    fd: &FiniteDifferences,
    s: &Scales,
    r: &mut Report,
    found: &mut Findings,
) {
    let n = t.dimension();
    let (g, h, g_ad, h_ad) = (&p.g, &p.h, &p.g_ad, &p.h_ad);
    let (g_fd, h_fd, fd_ok) = (&fd.g, &fd.h, &fd.ok);
    let fd_value = |v: f64, col: usize| fd_ok[col].then_some(v);
    let grad_entry = |i: usize| Entry {
        row: i,
        col: None,
        name: t.gradient_name(i),
        provided: g[i],
        ad: g_ad[i],
        fd: fd_value(g_fd[i], i),
    };
    let hess_entry = |i: usize, j: usize| Entry {
        row: i,
        col: Some(j),
        name: t.hessian_name(i, j),
        provided: h[(i, j)],
        ad: h_ad[(i, j)],
        fd: fd_value(h_fd[(i, j)], j),
    };
    let discrepancy =
        |(error, at): (Option<f64>, Option<(usize, usize)>), hessian: bool| Discrepancy {
            error,
            worst: at.map(|(i, j)| {
                if hessian {
                    hess_entry(i, j)
                } else {
                    grad_entry(i)
                }
            }),
        };
    let all = || (0..n).map(|i| (i, 0));
    let admissible = || (0..n).filter(|&i| fd_ok[i]).map(|i| (i, 0));
    let all_entries = || (0..n).flat_map(move |j| (0..n).map(move |i| (i, j)));
    let admissible_entries = || all_entries().filter(|&(_, j)| fd_ok[j]);
    r.gradient.ad = discrepancy(worst_of(all(), |i, _| (g[i], g_ad[i]), s.g), false);
    r.gradient.fd = discrepancy(worst_of(admissible(), |i, _| (g[i], g_fd[i]), s.g), false);
    r.hessian.ad = discrepancy(
        worst_of(all_entries(), |i, j| (h[(i, j)], h_ad[(i, j)]), s.h),
        true,
    );
    r.hessian.fd = discrepancy(
        worst_of(admissible_entries(), |i, j| (h[(i, j)], h_fd[(i, j)]), s.h),
        true,
    );
    r.hessian_asymmetry = discrepancy(
        worst_of(
            all_entries().filter(|&(i, j)| i < j),
            |i, j| (h[(i, j)], h[(j, i)]),
            s.h,
        ),
        true,
    );
    if n == 1 {
        r.hessian_asymmetry.error = Some(0.0);
    }
    let checks = [
        ("gradient vs AD", &r.gradient.ad, o.ad_tolerance),
        ("gradient vs FD", &r.gradient.fd, o.fd_tolerance),
        ("Hessian vs AD", &r.hessian.ad, o.ad_tolerance),
        ("Hessian vs FD of gradient", &r.hessian.fd, o.fd_tolerance),
        ("Hessian asymmetry", &r.hessian_asymmetry, o.ad_tolerance),
    ];
    for (label, d, tol) in checks {
        if d.within(tol) {
            continue;
        }
        match (d.error, &d.worst) {
            (Some(e), Some(w)) => found.failures.push(format!(
                "{label}: max relative error {e:.3e} > {tol:.1e} at {w}"
            )),
            (Some(e), None) => found.failures.push(format!("{label}: {e:.3e} > {tol:.1e}")),
            (None, _) => found.failures.push(format!("{label}: not measured")),
        }
    }
}

/// Taylor tests along d: the remainders of E (gradient) and of g (Hessian)
/// at the steps `o.epsilons`, and their observed orders.
fn taylor_tests(
    t: &dyn Target,
    x: &[f64],
    o: &Options,
    p: &AtPoint,
    s: &Scales,
    r: &mut Report,
    found: &mut Findings,
) {
    let n = t.dimension();
    let (e0, g) = (p.e0, &p.g);
    let d = direction(o, n, s.l);
    let gd = g.dot(&d);
    let hd = &p.h * &d;
    let (g_norm2, hd_norm2) = (g.norm(), hd.norm());
    let sqrt_n = (n as f64).sqrt();
    let mut energy_steps = Vec::with_capacity(o.epsilons.len());
    let mut gradient_steps = Vec::with_capacity(o.epsilons.len());
    let mut xe = DVector::from_column_slice(x);
    for &eps in &o.epsilons {
        xe.copy_from_slice(x);
        xe.axpy(eps, &d, 1.0);
        let e1 = t.energy(xe.as_slice());
        let at = || format!("at x + eps d (eps = {eps:.3e}, a Taylor step)");
        let (mut re, mut rg) = (f64::INFINITY, f64::INFINITY);
        let (mut re_noise, mut rg_noise) = (0.0, 0.0);
        if e1 != f64::INFINITY {
            found
                .bad
                .note(e1, || format!("the energy is {e1} {}", at()));
            re = (e1 - e0 - eps * gd).abs();
            re_noise = f64::EPSILON * (e1.abs() + e0.abs() + (eps * gd).abs() + s.offset * s.e);
            let g1 = t.gradient(xe.as_slice());
            if let Some(k) = g1.iter().position(|v| !v.is_finite()) {
                found.bad.note(g1[k], || {
                    format!("the provided {} is {} {}", t.gradient_name(k), g1[k], at())
                });
            }
            let mut res = g1.clone();
            res -= g;
            res.axpy(-eps, &hd, 1.0);
            rg = res.norm();
            rg_noise =
                f64::EPSILON * (g1.norm() + g_norm2 + eps * hd_norm2 + s.offset * sqrt_n * s.g);
        }
        let step = |remainder: f64, noise: f64| TaylorStep {
            epsilon: eps,
            remainder,
            round_off: remainder.is_finite() && remainder <= RESOLUTION * noise,
            order: None,
        };
        energy_steps.push(step(re, re_noise));
        gradient_steps.push(step(rg, rg_noise));
    }
    r.gradient_taylor = assess(&mut energy_steps, o.min_order);
    r.hessian_taylor = assess(&mut gradient_steps, o.min_order);
    for (label, taylor) in [
        (
            "Taylor test of the gradient, |E(x+eps d) - E(x) - eps g.d|",
            &r.gradient_taylor,
        ),
        (
            "Taylor test of the Hessian, |g(x+eps d) - g(x) - eps H d|",
            &r.hessian_taylor,
        ),
    ] {
        if !taylor.passed {
            let what = match taylor.observed_order {
                Some(order) => format!("observed order {order:.2} < {}", o.min_order),
                None => taylor.note.clone().unwrap_or_default(),
            };
            found.failures.push(format!("{label}: {what}"));
        }
    }
}

/// The first non-finite entry of the provided or AD derivatives at x.
fn non_finite_at_point(
    t: &dyn Target,
    g: &DVector<f64>,
    h: &DMatrix<f64>,
    g_ad: &DVector<f64>,
    h_ad: &DMatrix<f64>,
) -> Option<Status> {
    let n = t.dimension();
    let status = |v: f64, msg: String| {
        Some(if v.is_nan() {
            Status::NaN(msg)
        } else {
            Status::Infinite(msg)
        })
    };
    let sources = [("provided", g, g_ad, "AD"), ("AD", g_ad, g, "provided")];
    for (label, v, other, other_label) in sources {
        if let Some(i) = v.iter().position(|x| !x.is_finite()) {
            return status(
                v[i],
                format!(
                    "the {label} {} is {} at the test point ({other_label}: {})",
                    t.gradient_name(i),
                    v[i],
                    other[i]
                ),
            );
        }
    }
    let sources = [("provided", h, h_ad, "AD"), ("AD", h_ad, h, "provided")];
    for (label, m, other, other_label) in sources {
        if let Some(k) = m.iter().position(|x| !x.is_finite()) {
            let (i, j) = (k % n, k / n);
            return status(
                m[(i, j)],
                format!(
                    "the {label} {} is {} at the test point ({other_label}: {})",
                    t.hessian_name(i, j),
                    m[(i, j)],
                    other[(i, j)]
                ),
            );
        }
    }
    None
}
