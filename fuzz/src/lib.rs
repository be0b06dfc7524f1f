//! The fuzz targets' bodies (see `entries`).
pub mod entries;
