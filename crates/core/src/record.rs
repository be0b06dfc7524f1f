//! How a value reports its fields: a controller's internals each period, a
//! log message, a run's figures. No allocation, no serde: a [`Record`]
//! visits its fields, by name, with a one-line description (the paper's
//! symbol and the SI unit), and a [`Visitor`] does what it wants with them.
//! forcectl's log writes them as JSON and derives the channel's JSON
//! schema from the same visit, so a message and its schema cannot drift;
//! Python turns them into dicts; an embedded loop can send them over a wire.
//!
//! ```
//! use forcectl_core::record::{Record, Visitor};
//!
//! #[derive(Clone, Copy)]
//! struct Internals { x_v: f64, singular: bool }
//!
//! impl Record<f64> for Internals {
//!     fn visit(&self, v: &mut dyn Visitor<f64>) {
//!         v.real("x_v", "virtual position x_v, m", self.x_v);
//!         v.flag("singular", "the Jacobian was singular", self.singular);
//!     }
//! }
//!
//! struct Names(usize);
//! impl Visitor<f64> for Names {
//!     fn real(&mut self, _: &str, _: &str, _: f64) { self.0 += 1 }
//!     fn reals(&mut self, _: &str, _: &str, _: &[f64]) { self.0 += 1 }
//!     fn flag(&mut self, _: &str, _: &str, _: bool) { self.0 += 1 }
//!     fn count(&mut self, _: &str, _: &str, _: u64) { self.0 += 1 }
//!     fn label(&mut self, _: &str, _: &str, _: &str, _: &'static [&'static str]) { self.0 += 1 }
//!     fn labels(&mut self, _: &str, _: &str, _: &[&str]) { self.0 += 1 }
//!     fn text(&mut self, _: &str, _: &str, _: Option<&str>) { self.0 += 1 }
//! }
//! let mut n = Names(0);
//! Internals { x_v: 0.5, singular: false }.visit(&mut n);
//! assert_eq!(n.0, 2);
//! ```

/// Receives the fields of a [`Record`], in order. `name` is the field's key
/// (`snake_case`), `doc` says what it is with its unit.
pub trait Visitor<T> {
    /// A real number (NaN and infinity are possible: a sample that is not
    /// finite is reported as it is).
    fn real(&mut self, name: &str, doc: &str, value: T);
    /// A vector of reals (per axis, per joint); its length is fixed for a
    /// given record.
    fn reals(&mut self, name: &str, doc: &str, values: &[T]);
    /// A yes/no flag.
    fn flag(&mut self, name: &str, doc: &str, value: bool);
    /// A count.
    fn count(&mut self, name: &str, doc: &str, value: u64);
    /// A word, one of `choices` (or free text when `choices` is empty).
    fn label(&mut self, name: &str, doc: &str, value: &str, choices: &'static [&'static str]);
    /// A list of words (joint names).
    fn labels(&mut self, name: &str, doc: &str, values: &[&str]);
    /// Free text, or nothing (`None`: a null).
    fn text(&mut self, name: &str, doc: &str, value: Option<&str>);
}

/// A value that reports its fields to a [`Visitor`].
pub trait Record<T> {
    /// Visits every field, always the same fields in the same order.
    fn visit(&self, v: &mut dyn Visitor<T>);
}

/// No fields.
impl<T> Record<T> for () {
    fn visit(&self, _: &mut dyn Visitor<T>) {}
}

impl<T, R: Record<T> + ?Sized> Record<T> for &R {
    fn visit(&self, v: &mut dyn Visitor<T>) {
        (**self).visit(v)
    }
}
