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
    /// An option value makes no sense.
    #[error("{0}")]
    Usage(String),
    /// The grid the options describe would not fit in memory.
    #[error(
        "the grid would have {cols} × {rows} = {cells} cells at {cell_size_m} m; \
         use a larger --cell or a smaller --bounds (limit {limit} cells)"
    )]
    GridTooLarge {
        /// Columns.
        cols: u64,
        /// Rows.
        rows: u64,
        /// Cells.
        cells: u64,
        /// Cell size.
        cell_size_m: f64,
        /// The limit.
        limit: u64,
    },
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
