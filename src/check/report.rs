//! The result of a derivative check: plain data plus a readable `Display`.

use super::Options;
use crate::error::{Error, Result};
use std::fmt;

/// The verdict of a derivative check.
#[derive(Debug, Clone, PartialEq)]
pub enum Status {
    /// Every check is within its tolerance.
    Passed,
    /// At least one check is outside its tolerance; see [`Report::failures`].
    Failed,
    /// A NaN appeared: in the energy or in a derivative, at the test point or
    /// at a point the check evaluated (finite-difference or Taylor step).
    /// The string says where.
    NaN(String),
    /// An infinity other than an inadmissible energy appeared: E = −∞, or an
    /// infinite derivative at an admissible point. The string says where.
    Infinite(String),
    /// E = +∞ at the test point: the state is outside the energy's domain
    /// (e.g. an inverted element), where derivatives are not defined.
    Inadmissible,
    /// The energy or one of its derivatives panicked; the panic message.
    Panicked(String),
    /// The check itself was given unusable input (non-finite coordinates,
    /// a direction of the wrong length, invalid [`Options`]).
    InvalidInput(Error),
}

impl fmt::Display for Status {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Status::Passed => write!(f, "PASSED"),
            Status::Failed => write!(f, "FAILED"),
            Status::NaN(what) => write!(f, "FAILED (NaN: {what})"),
            Status::Infinite(what) => write!(f, "FAILED (infinite: {what})"),
            Status::Inadmissible => write!(
                f,
                "FAILED (inadmissible: E = +inf at the test point, derivatives are not defined)"
            ),
            Status::Panicked(msg) => write!(f, "FAILED (the energy panicked: {msg})"),
            Status::InvalidInput(e) => write!(f, "NOT RUN (invalid input: {e})"),
        }
    }
}

/// One entry of a gradient or Hessian, with the three values compared.
#[derive(Debug, Clone, PartialEq)]
pub struct Entry {
    /// Row: the coordinate index (the entry index for a gradient).
    pub row: usize,
    /// Column for a Hessian entry, `None` for a gradient entry.
    pub col: Option<usize>,
    /// Human-readable name, e.g. `P[(1,2)]`, `gradient[4] (x1.y)`,
    /// `dP[(0,1)]/dF[(1,1)]`, `hessian[(4,7)] (x1.y, x2.y)`.
    pub name: String,
    /// The value computed by the code under test (hand-coded or default).
    pub provided: f64,
    /// The value from dual-number AD of the energy.
    pub ad: f64,
    /// The central finite-difference value; `None` where the difference
    /// step left the admissible set (E = +∞).
    pub fd: Option<f64>,
}

impl fmt::Display for Entry {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{}: provided {:+.9e}, AD {:+.9e}, FD ",
            self.name, self.provided, self.ad
        )?;
        match self.fd {
            Some(v) => write!(f, "{v:+.9e}"),
            None => write!(f, "n/a (step inadmissible)"),
        }
    }
}

/// The largest discrepancy of one comparison.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Discrepancy {
    /// max |provided − reference| / scale over the entries compared, where
    /// the scale is the natural size of the quantity (see [`crate::check`]);
    /// `None` when the comparison was not made.
    pub error: Option<f64>,
    /// The entry where the maximum is attained.
    pub worst: Option<Entry>,
}

impl Discrepancy {
    /// True when measured and not above `tolerance` (NaN is never within).
    pub fn within(&self, tolerance: f64) -> bool {
        matches!(self.error, Some(e) if e <= tolerance)
    }
}

/// Provided derivative compared with AD and with central finite differences.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Comparison {
    /// Against dual-number AD of the energy.
    pub ad: Discrepancy,
    /// Against central finite differences (of the energy for the gradient,
    /// of the provided gradient for the Hessian).
    pub fd: Discrepancy,
}

/// One step ε of a Taylor test.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TaylorStep {
    /// The step ε (relative: the perturbation is ε d with ‖d‖∞ = ℓ).
    pub epsilon: f64,
    /// The remainder; +∞ when x + ε d is inadmissible, NaN when NaN.
    pub remainder: f64,
    /// True when the remainder is at round-off level (indistinguishable
    /// from the floating-point error of the terms it is made of).
    pub round_off: bool,
    /// The observed order log(r₋/r)/log(ε₋/ε) from the previous step, when
    /// both remainders are finite and above round-off.
    pub order: Option<f64>,
}

/// A Taylor test: remainders over a decreasing sequence of ε and the
/// observed order of convergence.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Taylor {
    /// One entry per ε, in the order of [`Options::epsilons`].
    pub steps: Vec<TaylorStep>,
    /// The median of the last (up to) three measured orders: the asymptotic
    /// order. `None` if no order could be measured.
    pub observed_order: Option<f64>,
    /// Whether the test passed: observed order ≥ [`Options::min_order`], or
    /// no order measurable because every remainder is at round-off.
    pub passed: bool,
    /// Why it failed (or how it passed without an order), when relevant.
    pub note: Option<String>,
}

/// The result of [`crate::check::density`], [`crate::check::stencil`] or
/// [`crate::check::tri3`].
///
/// Use [`passed`](Self::passed), [`assert`](Self::assert) (panics with the
/// readable report) or [`into_result`](Self::into_result). `{}` prints a
/// summary; `{:#}` also prints the Taylor tables of passing tests.
#[derive(Debug, Clone, PartialEq)]
pub struct Report {
    /// What was checked, e.g. `energy density NeoHookean in 3D`.
    pub subject: String,
    /// The verdict.
    pub status: Status,
    /// E(x) at the test point.
    pub energy: f64,
    /// ℓ, the length scale of the test point used to scale steps and errors.
    pub length_scale: f64,
    /// The provided gradient (P for a density) against AD and FD.
    pub gradient: Comparison,
    /// The provided Hessian (∂P/∂F for a density) against AD and FD.
    pub hessian: Comparison,
    /// max |H_ij − H_ji| / scale of the provided Hessian (entry (i, j), with
    /// `ad` the AD value of H_ij and `fd` that of FD).
    pub hessian_asymmetry: Discrepancy,
    /// For the full evaluation (`evaluate` with `Need::Hessian(None)`,
    /// what elements call): its largest relative disagreement with the
    /// gradient-only evaluation and with the Hessian reported above; `None`
    /// when there is none to check.
    pub combined: Option<f64>,
    /// `true` when the provided derivatives are bit-identical to the AD
    /// default (a ψ-only material, an E-only stencil): the rows against AD
    /// are then not an independent check (a note says so), the
    /// finite-difference and Taylor rows still are.
    pub ad_default: bool,
    /// |E(x + εd) − E(x) − ε g·d| = O(ε²), with the provided gradient g.
    pub gradient_taylor: Taylor,
    /// ‖g(x + εd) − g(x) − ε H d‖₂ = O(ε²), with the provided g and H.
    pub hessian_taylor: Taylor,
    /// One readable line per failed check.
    pub failures: Vec<String>,
    /// Remarks that are not failures, e.g. that the rows against AD are not
    /// independent for an AD-default target.
    pub notes: Vec<String>,
    /// The options (tolerances, steps, direction) the check ran with.
    pub options: Options,
}

impl Report {
    pub(crate) fn new(subject: String, options: Options) -> Self {
        Self {
            subject,
            status: Status::Failed,
            energy: f64::NAN,
            length_scale: f64::NAN,
            gradient: Comparison::default(),
            hessian: Comparison::default(),
            hessian_asymmetry: Discrepancy::default(),
            combined: None,
            ad_default: false,
            gradient_taylor: Taylor::default(),
            hessian_taylor: Taylor::default(),
            failures: Vec::new(),
            notes: Vec::new(),
            options,
        }
    }

    /// True when every check passed.
    pub fn passed(&self) -> bool {
        self.status == Status::Passed
    }

    /// Panics with the readable report unless every check passed; for tests.
    #[track_caller]
    pub fn assert(&self) {
        if !self.passed() {
            panic!("{self}");
        }
    }

    /// `Ok(self)` if every check passed; otherwise the input error for
    /// [`Status::InvalidInput`], else [`Error::DerivativeCheck`] carrying
    /// the report.
    pub fn into_result(self) -> Result<Self> {
        match self.status {
            Status::Passed => Ok(self),
            Status::InvalidInput(e) => Err(e),
            _ => Err(Error::DerivativeCheck(Box::new(self))),
        }
    }
}

fn write_discrepancy(
    f: &mut fmt::Formatter<'_>,
    label: &str,
    d: &Discrepancy,
    tolerance: f64,
) -> fmt::Result {
    match d.error {
        None => writeln!(f, "  {label:<26} not measured"),
        Some(e) => {
            let ok = e <= tolerance;
            write!(
                f,
                "  {label:<26} {e:>10.3e} {} {tolerance:<8.1e} {}",
                if ok { "<=" } else { "> " },
                if ok { "ok  " } else { "FAIL" }
            )?;
            match &d.worst {
                Some(w) if !ok || f.alternate() => writeln!(f, "  worst {w}"),
                _ => writeln!(f),
            }
        }
    }
}

fn write_taylor(
    f: &mut fmt::Formatter<'_>,
    label: &str,
    t: &Taylor,
    min_order: f64,
) -> fmt::Result {
    if t.steps.is_empty() {
        return writeln!(f, "  {label:<26} not measured");
    }
    let verdict = if t.passed { "ok  " } else { "FAIL" };
    match t.observed_order {
        Some(o) => writeln!(
            f,
            "  {label:<26} observed order {o:.2} (need >= {min_order}) {verdict}"
        )?,
        None => writeln!(f, "  {label:<26} no order measurable {verdict}")?,
    }
    if let Some(note) = &t.note {
        writeln!(f, "      {note}")?;
    }
    if !t.passed || f.alternate() {
        writeln!(f, "      {:>10}  {:>12}  order", "epsilon", "remainder")?;
        for s in &t.steps {
            write!(f, "      {:>10.3e}  ", s.epsilon)?;
            if s.remainder == f64::INFINITY {
                writeln!(f, "{:>12}", "inadmissible")?;
                continue;
            }
            write!(f, "{:>12.3e}  ", s.remainder)?;
            match (s.order, s.round_off) {
                (Some(o), _) => writeln!(f, "{o:.2}")?,
                (None, true) => writeln!(f, "round-off")?,
                (None, false) => writeln!(f)?,
            }
        }
    }
    Ok(())
}

impl fmt::Display for Report {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(f, "derivative check {}: {}", self.status, self.subject)?;
        if let Status::InvalidInput(_) | Status::Panicked(_) | Status::Inadmissible = self.status {
            return Ok(());
        }
        writeln!(
            f,
            "  E(x) = {:.9e}, length scale l = {:.3e}",
            self.energy, self.length_scale
        )?;
        if self.gradient.ad.error.is_none() {
            return Ok(());
        }
        let o = &self.options;
        write_discrepancy(f, "gradient vs AD", &self.gradient.ad, o.ad_tolerance)?;
        write_discrepancy(f, "gradient vs FD", &self.gradient.fd, o.fd_tolerance)?;
        write_discrepancy(f, "Hessian vs AD", &self.hessian.ad, o.ad_tolerance)?;
        write_discrepancy(
            f,
            "Hessian vs FD of gradient",
            &self.hessian.fd,
            o.fd_tolerance,
        )?;
        write_discrepancy(
            f,
            "Hessian asymmetry",
            &self.hessian_asymmetry,
            o.ad_tolerance,
        )?;
        if let Some(c) = self.combined {
            let d = Discrepancy {
                error: Some(c),
                worst: None,
            };
            write_discrepancy(f, "evaluate(Hessian) vs separate", &d, o.ad_tolerance)?;
        }
        write_taylor(f, "Taylor gradient", &self.gradient_taylor, o.min_order)?;
        write_taylor(f, "Taylor Hessian", &self.hessian_taylor, o.min_order)?;
        if !self.failures.is_empty() {
            writeln!(f, "  failures:")?;
            for line in &self.failures {
                writeln!(f, "    - {line}")?;
            }
            let gradient_wrong = !(self.gradient.ad.within(o.ad_tolerance)
                && self.gradient.fd.within(o.fd_tolerance));
            let hessian_fd_wrong =
                !self.hessian.fd.within(o.fd_tolerance) || !self.hessian_taylor.passed;
            if gradient_wrong && hessian_fd_wrong {
                writeln!(
                    f,
                    "  note: the Hessian's FD and Taylor checks difference the provided gradient, \
                     so a wrong gradient fails them too"
                )?;
            }
        }
        for note in &self.notes {
            writeln!(f, "  note: {note}")?;
        }
        Ok(())
    }
}
