//! Places the errors found while building an experiment: every message
//! names the key it concerns, at its line and column in the file.

use std::path::{Path, PathBuf};

use forcectl_config::{ConfigError, Locator};
use forcectl_core::ParamError;
use nalgebra::SVector;

use crate::schema::Axes;

/// Places the errors of one experiment text.
pub struct Ctx<'a> {
    loc: &'a Locator<'a>,
}

impl<'a> Ctx<'a> {
    /// Errors placed by `loc`.
    pub fn new(loc: &'a Locator<'a>) -> Self {
        Self { loc }
    }

    /// An error at `path` (a dotted key path of the experiment).
    pub fn err(&self, path: &str, msg: impl std::fmt::Display) -> ConfigError {
        self.loc.error(path, msg)
    }

    /// A core [`ParamError`] placed at the key it concerns: `fields` maps
    /// the core's field names (`m_d`) to key paths (`controller.impedance.mass`);
    /// an unmapped field is reported at `fallback`.
    pub fn param(&self, e: ParamError, fields: &[(&str, &str)], fallback: &str) -> ConfigError {
        match fields.iter().find(|(f, _)| *f == e.field()) {
            Some((_, path)) => {
                // an element of an array as written; a number given for every
                // axis is reported at its key
                let path = match e.index() {
                    Some(i) => self.element(path, i),
                    None => path.to_string(),
                };
                self.err(&path, e.reason())
            }
            None => self.err(fallback, e),
        }
    }

    /// `path[i]` when the text has an array there, else `path` (one number
    /// given for every axis).
    pub fn element(&self, path: &str, i: usize) -> String {
        let at = format!("{path}[{i}]");
        if self.loc.has(&at) {
            at
        } else {
            path.to_string()
        }
    }

    /// A finite number.
    pub fn finite(&self, path: &str, v: f64) -> Result<f64, ConfigError> {
        if v.is_finite() {
            Ok(v)
        } else {
            Err(self.err(path, format!("must be a finite number, got {v}")))
        }
    }

    /// A finite number `> 0`.
    pub fn positive(&self, path: &str, v: f64) -> Result<f64, ConfigError> {
        if v.is_finite() && v > 0.0 {
            Ok(v)
        } else {
            Err(self.err(path, format!("must be greater than zero, got {v}")))
        }
    }

    /// A finite number `>= 0`.
    pub fn non_negative(&self, path: &str, v: f64) -> Result<f64, ConfigError> {
        if v.is_finite() && v >= 0.0 {
            Ok(v)
        } else {
            Err(self.err(path, format!("must not be negative, got {v}")))
        }
    }

    /// `a` for `N` axes named `names` (one value, or `N`).
    pub fn axes<const N: usize>(
        &self,
        path: &str,
        a: &Axes,
        names: &str,
    ) -> Result<SVector<f64, N>, ConfigError> {
        Ok(SVector::from_column_slice(&self.axes_n(path, a, N, names)?))
    }

    /// [`axes`](Self::axes) for a count known at run time.
    pub fn axes_n(
        &self,
        path: &str,
        a: &Axes,
        n: usize,
        names: &str,
    ) -> Result<Vec<f64>, ConfigError> {
        a.values(n).ok_or_else(|| {
            self.err(
                path,
                format!(
                    "needs {n} values ({names}) or one for all, got {}",
                    a.0.len()
                ),
            )
        })
    }

    /// [`axes_n`](Self::axes_n) with each value checked by `f`, placed at
    /// `path` when one number was given for all, else at `path[i]`.
    pub fn axes_checked(
        &self,
        path: &str,
        a: &Axes,
        n: usize,
        names: &str,
        f: impl Fn(&str, f64) -> Result<f64, ConfigError>,
    ) -> Result<Vec<f64>, ConfigError> {
        let v = self.axes_n(path, a, n, names)?;
        if a.is_splat() {
            f(path, v[0])?;
        } else {
            for (i, x) in v.iter().enumerate() {
                f(&format!("{path}[{i}]"), *x)?;
            }
        }
        Ok(v)
    }

    /// Exactly `n` finite values.
    pub fn exactly(&self, path: &str, v: &[f64], n: usize, what: &str) -> Result<(), ConfigError> {
        if v.len() != n {
            return Err(self.err(path, format!("needs {n} values ({what}), got {}", v.len())));
        }
        self.each(path, v, Ctx::finite)
    }

    /// Every element by `f`, placed at its index.
    pub fn each(
        &self,
        path: &str,
        v: &[f64],
        f: fn(&Self, &str, f64) -> Result<f64, ConfigError>,
    ) -> Result<(), ConfigError> {
        for (i, &x) in v.iter().enumerate() {
            f(self, &format!("{path}[{i}]"), x)?;
        }
        Ok(())
    }

    /// The directory relative paths in the experiment are resolved against.
    pub fn base_dir(&self) -> PathBuf {
        self.loc
            .file()
            .and_then(|f| f.parent())
            .map(Path::to_path_buf)
            .unwrap_or_default()
    }
}
