//! # forcectl-config
//!
//! What every forcectl input file shares: an invalid input is a
//! [`ConfigError`] that names its place (`FILE:LINE:COLUMN: what is wrong`,
//! exit code 2 in the CLI); [`Locator`] finds the place of a dotted key path
//! in a TOML text, for errors found after deserialisation; [`overrides`]
//! applies `--set KEY=VALUE` to a TOML text; [`tagged`] deserialises TOML
//! whose tables choose their kind by a tag key (`kind = "icft"`) without
//! losing the places of errors inside them.

mod error;
mod locate;
pub mod overrides;
pub mod tagged;

pub use error::{line_column, offset_of, toml_error, ConfigError, Place};
pub use locate::Locator;
