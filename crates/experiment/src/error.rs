//! Errors of loading and running experiments.

pub use forcectl_config::{line_column, ConfigError, Place};

/// Anything that can go wrong in a run.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// The experiment is invalid (exit code 2).
    #[error(transparent)]
    Config(#[from] ConfigError),
    /// Writing or reading the log failed.
    #[error(transparent)]
    Log(#[from] forcectl_log::LogError),
    /// Any other I/O failure.
    #[error("{context}: {source}")]
    Io {
        /// What was being done.
        context: String,
        /// The cause.
        source: std::io::Error,
    },
}

impl Error {
    /// The CLI's exit code for this error (see INTERFACE.md).
    pub fn exit_code(&self) -> i32 {
        match self {
            Error::Config(_) => 2,
            _ => 1,
        }
    }
}
