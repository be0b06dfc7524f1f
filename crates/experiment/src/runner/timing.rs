//! How a paced loop kept time: the wall-clock period between the starts
//! of consecutive control periods, and the periods that overran (the
//! work of one period ended after the next period's deadline).

use std::collections::BTreeMap;
use std::time::Instant;

/// The loop's timing, kept without allocating in the loop (the buffer is
/// sized for the whole run up front).
#[derive(Debug, Clone)]
pub(crate) struct LoopTiming {
    periods: Vec<f64>,
    missed: u64,
    last: Option<Instant>,
}

impl LoopTiming {
    /// For a run of `steps` periods.
    pub fn new(steps: usize) -> Self {
        Self {
            periods: Vec::with_capacity(steps),
            missed: 0,
            last: None,
        }
    }

    /// A period starts now; `late` if the previous one ended past this
    /// period's deadline.
    pub fn tick(&mut self, late: bool) {
        let now = Instant::now();
        if late {
            self.missed += 1;
        }
        if let Some(l) = self.last {
            if self.periods.len() < self.periods.capacity() {
                self.periods.push((now - l).as_secs_f64());
            }
        }
        self.last = Some(now);
    }

    /// `loop_period_median`, `loop_period_p99`, `loop_period_max` (s) and
    /// `missed_deadlines` into `extra` (the metrics' extra figures).
    pub fn report(&self, extra: &mut BTreeMap<String, f64>) {
        let mut p = self.periods.clone();
        p.sort_by(f64::total_cmp);
        let at = |q: f64| -> f64 {
            if p.is_empty() {
                return f64::NAN;
            }
            // nearest rank
            let i = ((q * p.len() as f64).ceil() as usize).clamp(1, p.len()) - 1;
            p[i]
        };
        extra.insert("loop_period_median".into(), at(0.5));
        extra.insert("loop_period_p99".into(), at(0.99));
        extra.insert(
            "loop_period_max".into(),
            p.last().copied().unwrap_or(f64::NAN),
        );
        extra.insert("missed_deadlines".into(), self.missed as f64);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quantiles_by_nearest_rank() {
        let mut t = LoopTiming::new(100);
        t.periods = (1..=100).map(|k| k as f64).collect();
        t.missed = 3;
        let mut e = BTreeMap::new();
        t.report(&mut e);
        assert_eq!(e["loop_period_median"], 50.0);
        assert_eq!(e["loop_period_p99"], 99.0);
        assert_eq!(e["loop_period_max"], 100.0);
        assert_eq!(e["missed_deadlines"], 3.0);
    }
}
