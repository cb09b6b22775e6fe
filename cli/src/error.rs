//! Everything the CLI can fail with; each message names the file or option at fault.

use std::path::PathBuf;

/// A CLI failure. `main` prints it as `error: …` and exits with status 1.
#[derive(Debug, thiserror::Error)]
pub enum CliError {
    /// The input could not be opened or read.
    #[error("cannot read {path}: {source}")]
    Open {
        /// The input file.
        path: PathBuf,
        /// The operating system's reason.
        source: std::io::Error,
    },
    /// The input was read but is not a valid point cloud.
    #[error("{path}: {source}")]
    Parse {
        /// The input file.
        path: PathBuf,
        /// What is wrong with it.
        source: ri_io::ReadError,
    },
    /// The file was read but could not be mapped.
    #[error("{path}: {source}")]
    Map {
        /// The input file.
        path: PathBuf,
        /// Why.
        source: ri_io::MapError,
    },
    /// An option value makes no sense.
    #[error("{0}")]
    Usage(String),
    /// An output could not be produced or written.
    #[error("cannot write {path}: {detail}")]
    Write {
        /// The output file.
        path: PathBuf,
        /// Why.
        detail: String,
    },
    /// The simulator refused its configuration or failed.
    #[error("simulator: {0}")]
    Sim(String),
}
