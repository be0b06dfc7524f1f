//! Time series of a run at the control rate, for Python and plots.

use std::collections::BTreeMap;

use forcectl_core::record::{Record, Visitor};

/// Column names of the joint torques.
const TAU: [&str; 8] = [
    "tau1", "tau2", "tau3", "tau4", "tau5", "tau6", "tau7", "tau8",
];

/// The series of a run: `t`, `force` (the force the metrics score: true in
/// simulation, else measured), `force_ref`, `force_measured`, `friction`,
/// `position`, `position_ref` (the first position-controlled task axis),
/// `position_error`, `x` (the force axis), `tau1` … `tauN`, `penetration`,
/// `supervised`, `position_x`, `position_y`, `position_z` (the tool in the
/// task frame, m; z = 0 on the planar arm), `orientation_error` (rad, the
/// tool's rotation from its start orientation on chains; NaN on the planar
/// arm), then every real and count field of the controller's
/// internals by its name (`x_v`, `gamma`, ...; NaN while the supervisor's
/// reaction drives; `controller_<name>` for a field named like a column above).
#[derive(Debug, Clone, Default)]
pub struct Series {
    /// Column names and their values.
    pub columns: BTreeMap<String, Vec<f64>>,
    fixed: Vec<Vec<f64>>,
    controller: Vec<(String, Vec<f64>)>,
    discovered: bool,
    capacity: usize,
    joints: usize,
}

/// One period's values.
pub(crate) struct Row<'a> {
    pub t: f64,
    pub force: f64,
    pub force_ref: f64,
    pub force_measured: f64,
    pub friction: f64,
    pub position: f64,
    pub position_ref: f64,
    pub position_error: f64,
    pub x: f64,
    pub position_task: [f64; 3],
    pub orientation_error: f64,
    pub tau: &'a [f64],
    pub penetration: f64,
    pub supervised: bool,
    pub internals: Option<&'a dyn Record<f64>>,
}

const FIXED: [&str; 15] = [
    "t",
    "force",
    "force_ref",
    "force_measured",
    "friction",
    "position",
    "position_ref",
    "position_error",
    "x",
    "penetration",
    "supervised",
    "position_x",
    "position_y",
    "position_z",
    "orientation_error",
];

/// Appends a record's reals and counts to the controller columns, in order.
struct Append<'a> {
    columns: &'a mut Vec<(String, Vec<f64>)>,
    next: usize,
    discover: bool,
    capacity: usize,
}

impl Append<'_> {
    fn put(&mut self, name: &str, v: f64) {
        if self.discover {
            let mut col = Vec::with_capacity(self.capacity);
            col.push(v);
            self.columns.push((name.to_string(), col));
        } else if let Some((_, col)) = self.columns.get_mut(self.next) {
            col.push(v);
        }
        self.next += 1;
    }
}

impl Visitor<f64> for Append<'_> {
    fn real(&mut self, name: &str, _: &str, value: f64) {
        self.put(name, value)
    }
    fn reals(&mut self, _: &str, _: &str, _: &[f64]) {}
    fn flag(&mut self, _: &str, _: &str, _: bool) {}
    fn count(&mut self, name: &str, _: &str, value: u64) {
        self.put(name, value as f64)
    }
    fn label(&mut self, _: &str, _: &str, _: &str, _: &[&str]) {}
    fn labels(&mut self, _: &str, _: &str, _: &[&str]) {}
    fn text(&mut self, _: &str, _: &str, _: Option<&str>) {}
}

impl Series {
    /// Room for `steps` periods of a robot of `joints` joints.
    pub(crate) fn new(steps: usize, joints: usize) -> Self {
        Self {
            columns: BTreeMap::new(),
            fixed: (0..FIXED.len() + joints.min(TAU.len()))
                .map(|_| Vec::with_capacity(steps))
                .collect(),
            controller: Vec::new(),
            discovered: false,
            capacity: steps,
            joints: joints.min(TAU.len()),
        }
    }

    /// Periods recorded.
    pub fn len(&self) -> usize {
        self.columns
            .get("t")
            .or_else(|| self.fixed.first())
            .map_or(0, Vec::len)
    }

    /// No period recorded.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    pub(crate) fn push(&mut self, r: &Row) {
        let values = [
            r.t,
            r.force,
            r.force_ref,
            r.force_measured,
            r.friction,
            r.position,
            r.position_ref,
            r.position_error,
            r.x,
            r.penetration,
            if r.supervised { 1.0 } else { 0.0 },
            r.position_task[0],
            r.position_task[1],
            r.position_task[2],
            r.orientation_error,
        ];
        for (col, v) in self.fixed.iter_mut().zip(values.iter().chain(r.tau.iter())) {
            col.push(*v);
        }
        let rows = self.fixed.first().map_or(0, Vec::len);
        match r.internals {
            Some(rec) => {
                let discover = !self.discovered;
                self.discovered = true;
                let mut a = Append {
                    columns: &mut self.controller,
                    next: 0,
                    discover,
                    capacity: self.capacity,
                };
                rec.visit(&mut a);
                if discover {
                    // a controller that first ran after some periods: NaN before
                    for (_, col) in &mut self.controller {
                        let missing = rows.saturating_sub(col.len());
                        col.splice(0..0, std::iter::repeat_n(f64::NAN, missing));
                    }
                }
            }
            None => {
                for (_, col) in &mut self.controller {
                    col.push(f64::NAN);
                }
            }
        }
    }

    /// Moves the columns into [`columns`](Self::columns) by name.
    pub(crate) fn seal(mut self) -> Self {
        let mut columns = BTreeMap::new();
        let names = FIXED
            .iter()
            .copied()
            .chain(TAU[..self.joints].iter().copied());
        for (name, col) in names.zip(std::mem::take(&mut self.fixed)) {
            columns.insert(name.to_string(), col);
        }
        for (name, col) in std::mem::take(&mut self.controller) {
            // a field named like a fixed column keeps its own, prefixed
            let key = if columns.contains_key(&name) {
                format!("controller_{name}")
            } else {
                name
            };
            columns.insert(key, col);
        }
        self.columns = columns;
        self
    }
}
