//! Library side of the `touchdown` command line: recording a run's [`Outputs`](touchdown_sim::Outputs)
//! into named columns ([`series`]), writing them as CSV or JSON ([`writer`]), per-run metrics and the
//! `summary.md` table ([`summary`]), and line plots as SVG and PNG ([`plot`]).
//!
//! Everything here works on plain column vectors, so it can be exercised on synthetic data and
//! reused on results read back from a CSV file. The binary (`src/bin/touchdown.rs`) stays thin.
#![forbid(unsafe_code)]
pub mod commands;
pub mod figures;
pub mod modal;
pub mod package;
pub mod parallel;
pub mod plot;
pub mod progress;
pub mod series;
pub mod summary;
pub mod system_modes;
pub mod writer;

pub use series::{column_index, output_times, resample, Column, Recorder, Table, COLUMNS};
pub use summary::{
    landing_mode, leg_load_peak, leg_load_series, settle_time, write_summary_json, write_summary_md, LandingMode, LegSummary, RunSummary, SummaryOptions,
};

/// Errors of the CLI library. Every message names the offending file, column or value.
#[derive(Debug, thiserror::Error)]
pub enum CliError {
    /// Reading or writing failed.
    #[error("I/O error on {what}: {source}")]
    Io {
        /// What was being read or written (a path or "output").
        what: String,
        /// The underlying error.
        #[source]
        source: std::io::Error,
    },
    /// A CSV file could not be read or written.
    #[error("CSV error: {0}")]
    Csv(String),
    /// A JSON document could not be written.
    #[error("JSON error: {0}")]
    Json(String),
    /// A column the computation needs is not in the table.
    #[error("missing column `{0}`")]
    MissingColumn(String),
    /// The data cannot be used (too short, non-monotonic time, mismatched lengths...).
    #[error("bad data in `{name}`: {reason}")]
    BadData {
        /// The column, series or parameter at fault.
        name: String,
        /// What is wrong with it.
        reason: String,
    },
    /// The plotting backend failed.
    #[error("plot error ({what}): {reason}")]
    Plot {
        /// The figure being drawn.
        what: String,
        /// The backend's message.
        reason: String,
    },
}

impl CliError {
    pub(crate) fn bad(name: impl Into<String>, reason: impl Into<String>) -> CliError {
        CliError::BadData { name: name.into(), reason: reason.into() }
    }
}
