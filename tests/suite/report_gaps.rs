//! Helpers for the tests that hold an `ergon::check` report to their own
//! absolute bounds (stencils, elements, materials).

use ergon::check::Discrepancy;
use nalgebra::SVector;

/// max |provided − reference| over the entries of one row of a check
/// report (the gap at its worst entry); NaN when the row was not measured.
pub fn worst_gap(row: &Discrepancy, against_fd: bool) -> f64 {
    row.worst.as_ref().map_or(f64::NAN, |w| {
        let reference = if against_fd {
            w.fd.unwrap_or(f64::NAN)
        } else {
            w.ad
        };
        (w.provided - reference).abs()
    })
}

/// The length scale ℓ that `ergon::check` gives a stencil's or an element's
/// vertices (its FD step is `fd_step` · ℓ): the largest extent of their
/// bounding box, else the largest |coordinate|, else 1.
pub fn length_scale<const R: usize>(x: &[SVector<f64, R>]) -> f64 {
    let spread = (0..R)
        .map(|a| {
            let (lo, hi) = x
                .iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), p| {
                    (lo.min(p[a]), hi.max(p[a]))
                });
            hi - lo
        })
        .fold(0.0, f64::max);
    let largest = x.iter().map(|p| p.amax()).fold(0.0, f64::max);
    [spread, largest, 1.0]
        .into_iter()
        .find(|&v| v > 0.0)
        .unwrap_or(1.0)
}
