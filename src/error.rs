//! The crate's typed error.

use std::path::{Path, PathBuf};
use thiserror::Error;

/// Everything in ergon that can fail returns `Result<_, Error>`.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum Error {
    /// A material or stencil parameter is outside its admissible range.
    #[error("invalid parameter `{name}` = {value}: {reason}")]
    InvalidParameter {
        /// Name of the parameter (`"young"`, `"poisson"`, `"stiffness"`, ...).
        name: &'static str,
        /// The rejected value.
        value: f64,
        /// Why it is rejected.
        reason: &'static str,
    },
    /// A rest configuration cannot define an element (zero volume, zero
    /// length, collinear vertices, ...).
    #[error("degenerate rest configuration: {0}")]
    Degenerate(String),
    /// An input coordinate, mass or parameter is NaN or infinite.
    #[error("non-finite input: {0}")]
    NonFinite(String),
    /// A deformed state where the energy is not defined (inverted element for
    /// a model with `ln J`, penetrated barrier, ...): the energy is `+∞` there
    /// and derivatives are not defined.
    #[error("inadmissible state: {0}")]
    Inadmissible(String),
    /// An index refers past the end of an array.
    #[error("index {index} out of range (len {len}) in {context}")]
    IndexOutOfRange {
        /// The offending index.
        index: usize,
        /// The length it was checked against.
        len: usize,
        /// Where it was found, e.g. `"element 12 of term `tets`"`.
        context: String,
    },
    /// Two inputs that must agree in size do not.
    #[error("size mismatch in {context}: expected {expected}, got {got}")]
    SizeMismatch {
        /// Where the mismatch was found.
        context: String,
        /// The expected size.
        expected: usize,
        /// The size that was given.
        got: usize,
    },
    /// A vertex mass is not finite or negative, or a vertex with a free DOF
    /// has no mass in a dynamic simulation.
    #[error(
        "vertex {vertex} has mass {mass}: masses must be finite and >= 0, and > 0 on free vertices of a dynamic simulation"
    )]
    InvalidMass {
        /// The vertex.
        vertex: usize,
        /// Its mass.
        mass: f64,
    },
    /// More than 2³² entries of some kind (`what`) in one assembly: the
    /// gather maps index them with 32 bits.
    #[error("{count} {what} exceed the 32-bit index range of the assembly (at most {max})", max = u32::MAX)]
    IndexOverflow {
        /// What overflowed (`"gradient entries"`, `"Hessian block entries"`, ...).
        what: &'static str,
        /// How many there are.
        count: usize,
    },
    /// An evaluator ([`crate::assembly::Assembly`]) used with a system that
    /// changed structurally (vertices, terms or Dirichlet mask) after it was
    /// built: build a new one (or use [`crate::assembly::Assembly::current`]).
    #[error(
        "stale evaluator: built for system revision {built_for}, the system is at revision {current}"
    )]
    StaleEvaluator {
        /// The [`revision`](crate::System::revision) it was built for.
        built_for: u64,
        /// The system's revision now.
        current: u64,
    },
    /// A derivative check ([`crate::check`]) did not pass: the full report
    /// (its Display is the readable table).
    #[error("{0}")]
    DerivativeCheck(Box<crate::check::Report>),
    /// A linear solve failed, with the cause.
    #[error("linear solver failed: {0}")]
    LinearSolver(#[from] LinearSolveFailure),
    /// A malformed input file (mesh formats), with the line number.
    #[error(transparent)]
    Parse(#[from] crate::mesh::ParseError),
    /// Reading or writing a file failed.
    #[error("I/O error{}: {message}", .path.as_ref().map(|p| format!(" on {}", p.display())).unwrap_or_default())]
    Io {
        /// The file, when known.
        path: Option<PathBuf>,
        /// The kind of I/O error.
        kind: std::io::ErrorKind,
        /// The error message.
        message: String,
    },
    /// An explicit time step above its stability (CFL) bound.
    #[error("time step {dt} exceeds the stability bound {bound} (CFL)")]
    TimeStepTooLarge {
        /// The requested step.
        dt: f64,
        /// The bound it exceeds.
        bound: f64,
    },
    /// An input that is invalid for a reason no other variant names (an
    /// empty or repeated field name, ...).
    #[error("invalid input: {0}")]
    InvalidInput(String),
}

/// Why a linear solve failed ([`Error::LinearSolver`]).
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum LinearSolveFailure {
    /// The symbolic Cholesky analysis failed (faer's error).
    #[error("symbolic Cholesky: {0:?}")]
    Symbolic(faer::sparse::FaerError),
    /// The workspace of the named solver could not be allocated.
    #[error("out of memory for the {0} workspace")]
    OutOfMemory(&'static str),
    /// A column of the matrix has no stored diagonal entry.
    #[error("column {column} has no diagonal entry")]
    MissingDiagonal {
        /// The column.
        column: usize,
    },
    /// The matrix is not positive definite, even after shifting its
    /// diagonal by up to `shift`.
    #[error("matrix not positive definite even with diagonal shift {shift:.3e}")]
    NotPositiveDefinite {
        /// The largest diagonal shift tried.
        shift: f64,
    },
    /// The named result (`"Cholesky solution"`, `"CG iterate"`) is not
    /// finite.
    #[error("non-finite {0}")]
    NonFinite(&'static str),
}

impl Error {
    /// [`Error::Io`] for an I/O error on the file at `path`.
    pub fn io(path: &Path, e: &std::io::Error) -> Self {
        Error::Io {
            path: Some(path.to_path_buf()),
            kind: e.kind(),
            message: e.to_string(),
        }
    }
}

impl Error {
    /// This error with `context` prepended to its message, for the variants
    /// that carry one (non-finite, inadmissible, degenerate, invalid
    /// input): e.g. the load step a quasi-static solve failed in.
    /// Other variants are returned unchanged (their fields already locate
    /// the problem).
    pub fn in_context(self, context: impl std::fmt::Display) -> Self {
        match self {
            Error::NonFinite(m) => Error::NonFinite(format!("{context}: {m}")),
            Error::Inadmissible(m) => Error::Inadmissible(format!("{context}: {m}")),
            Error::Degenerate(m) => Error::Degenerate(format!("{context}: {m}")),
            Error::InvalidInput(m) => Error::InvalidInput(format!("{context}: {m}")),
            other => other,
        }
    }

    /// This error with `path` filled in if it is an [`Error::Io`] that
    /// names no file yet (the writers take any `Write`; the `save_*`
    /// functions that opened the file add its path this way). Other errors
    /// are returned unchanged.
    pub fn at_path(self, path: &Path) -> Self {
        match self {
            Error::Io {
                path: None,
                kind,
                message,
            } => Error::Io {
                path: Some(path.to_path_buf()),
                kind,
                message,
            },
            other => other,
        }
    }
}

impl From<std::io::Error> for Error {
    fn from(e: std::io::Error) -> Self {
        Error::Io {
            path: None,
            kind: e.kind(),
            message: e.to_string(),
        }
    }
}

/// `Result` with ergon's [`Error`](enum@Error).
pub type Result<T, E = Error> = std::result::Result<T, E>;

/// `Ok(value)` if `value` is finite and > 0, else
/// [`Error::InvalidParameter`] naming it:
/// the check every stiffness, modulus or length parameter needs.
///
/// ```
/// assert_eq!(ergon::error::positive_parameter("stiffness", 2.0), Ok(2.0));
/// assert!(ergon::error::positive_parameter("stiffness", f64::NAN).is_err());
/// ```
pub fn positive_parameter(name: &'static str, value: f64) -> Result<f64> {
    if value.is_finite() && value > 0.0 {
        Ok(value)
    } else {
        Err(Error::InvalidParameter {
            name,
            value,
            reason: "must be finite and > 0",
        })
    }
}

/// Returns [`Error::NonFinite`](crate::Error::NonFinite) naming `what` unless every value is finite.
pub(crate) fn ensure_finite<'a>(
    values: impl IntoIterator<Item = &'a f64>,
    what: impl FnOnce() -> String,
) -> Result<()> {
    if values.into_iter().all(|v| v.is_finite()) {
        Ok(())
    } else {
        Err(Error::NonFinite(what()))
    }
}
