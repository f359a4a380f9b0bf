//! Stage 6, minimize: Newton's method on an objective, its line search and its reports.

pub mod line_search;
pub mod newton;
pub mod report;
