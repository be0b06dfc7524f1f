//! `kind = "fuzzy_pi"`: the incremental Mamdani fuzzy PI through a position
//! interface, [PositionInterface] eqs (8)-(11), Table 1
//! (`forcectl_core::law::fuzzy_pi`), on the same task motion and
//! feed-forward as `admittance`.

use forcectl_config::ConfigError;
use forcectl_core::controller::TaskReference;
use forcectl_core::law::fuzzy_pi::{FuzzyPi, Variation, LABELS, TABLE_1};
use forcectl_core::model::Manipulator;
use serde::Deserialize;

use super::admittance::{position_task, TaskSpec};
use super::{Context, Driven, Interface, Kind, LoopController};
use crate::schema::Axes;
use crate::trajectory::Trajectory;

/// The `[controller]` keys of the fuzzy PI.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Spec {
    /// `K_i`: the factor on the force error `e`, 1/N.
    pub k_i: f64,
    /// `K_p`: the factor on its rate `de`, s/N.
    pub k_p: f64,
    /// `k_m`: the output gain, m per period.
    pub k_m: f64,
    /// How `de` is formed: `"rate"` ((e(k) − e(k−1))/T_s, N/s: eq. (11)
    /// as printed; the default) or `"difference"` (e(k) − e(k−1), N).
    #[serde(default)]
    pub de: VariationSpec,
    /// The rule table: `"table_1"` (default) or 7 rows of 7 labels of NL,
    /// NM, NS, Zero, PS, PM, PL; rows `de` = PL … NL (Table 1's order),
    /// columns `e` = NL … PL.
    #[serde(default)]
    pub rules: Option<Rules>,
    /// Points of the centroid's output grid (default 101, MATLAB's).
    #[serde(default = "resolution")]
    pub resolution: usize,
    /// Gains towards the target on the other task axes, 1/s (the force
    /// axis's entry unused).
    #[serde(default)]
    pub position_gain: Axes,
    /// The largest set-point speed along each other task axis, m/s
    /// ([PositionInterface]: 10 mm/s).
    pub max_speed: f64,
    /// The largest set-point step along the force axis per period, m.
    pub max_step: f64,
    /// The slope feed-forward of eq. (6) (default on).
    #[serde(default = "super::admittance::yes")]
    pub feed_forward: bool,
    /// The slope is learnt only above this contact force, N (default 1).
    #[serde(default = "super::admittance::one")]
    pub min_force: f64,
    /// Forgetting factor per period of the slope estimate, in (0, 1]
    /// (default 0.95).
    #[serde(default = "super::admittance::default_forgetting")]
    pub forgetting: f64,
    /// Damping of the least-squares Jacobian inverse near singularities, m.
    #[serde(default = "super::impedance::default_singular_damping")]
    pub singular_damping: f64,
}

impl Spec {
    fn task(&self) -> TaskSpec<'_> {
        TaskSpec {
            position_gain: &self.position_gain,
            max_speed: self.max_speed,
            max_step: self.max_step,
            feed_forward: self.feed_forward,
            min_force: self.min_force,
            forgetting: self.forgetting,
            singular_damping: self.singular_damping,
        }
    }
}

/// `controller.de`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum VariationSpec {
    /// Per second.
    #[default]
    Rate,
    /// Per period.
    Difference,
}

/// `controller.rules`.
#[derive(Debug, Clone, Deserialize)]
#[serde(untagged)]
pub enum Rules {
    /// `"table_1"`.
    Name(String),
    /// Rows of labels.
    Table(Vec<Vec<String>>),
}

fn resolution() -> usize {
    101
}

const NAMES: [&str; LABELS] = ["NL", "NM", "NS", "Zero", "PS", "PM", "PL"];

fn table<const N: usize>(
    c: &Context<N>,
    r: &Option<Rules>,
) -> Result<[[i8; LABELS]; LABELS], ConfigError> {
    let p = "controller.rules";
    let rows = match r {
        None => return Ok(TABLE_1),
        Some(Rules::Name(n)) if n == "table_1" => return Ok(TABLE_1),
        Some(Rules::Name(n)) => {
            return Err(c.cx.err(
                p,
                format!("unknown rule base \"{n}\": expected \"table_1\" or 7 rows of 7 labels"),
            ))
        }
        Some(Rules::Table(rows)) => rows,
    };
    if rows.len() != LABELS {
        return Err(c.cx.err(
            p,
            format!(
                "a rule table of {} rows: the fuzzy PI needs 7 rows (de = PL … NL) of 7 labels (e = NL … PL)",
                rows.len()
            ),
        ));
    }
    let mut out = [[0i8; LABELS]; LABELS];
    for (i, row) in rows.iter().enumerate() {
        if row.len() != LABELS {
            return Err(c.cx.err(
                &format!("{p}[{i}]"),
                format!(
                    "a row of {} labels: the fuzzy PI needs 7 per row (e = NL … PL)",
                    row.len()
                ),
            ));
        }
        for (j, l) in row.iter().enumerate() {
            let k = NAMES.iter().position(|n| n == l).ok_or_else(|| {
                c.cx.err(
                    &format!("{p}[{i}][{j}]"),
                    format!(
                        "unknown label \"{l}\": expected one of {}",
                        NAMES.join(", ")
                    ),
                )
            })?;
            out[i][j] = k as i8 - 3;
        }
    }
    Ok(out)
}

/// Builds the fuzzy PI.
pub fn build<const N: usize>(
    s: &Spec,
    c: &Context<N>,
) -> Result<Box<dyn LoopController<N>>, ConfigError> {
    let task = position_task(s.task(), c)?;
    let table = table(c, &s.rules)?;
    let variation = match s.de {
        VariationSpec::Rate => Variation::Rate,
        VariationSpec::Difference => Variation::Difference,
    };
    let law = FuzzyPi::new(
        task,
        s.k_i,
        s.k_p,
        s.k_m,
        variation,
        &table,
        s.resolution,
        c.model.clone(),
    )
    .map_err(|e| {
        c.cx.param(
            e,
            &[
                ("k_i", "controller.k_i"),
                ("k_p", "controller.k_p"),
                ("k_m", "controller.k_m"),
                ("resolution", "controller.resolution"),
            ],
            "controller",
        )
    })?;
    Ok(Driven::<_, (), N>::boxed(law))
}

impl<const N: usize, R: Manipulator<f64, N>> Kind<N> for FuzzyPi<f64, N, R> {
    const INTERFACE: Interface = Interface::Position;

    fn reference(&self, trajectory: &Trajectory, t: f64, _: f64) -> TaskReference<f64, N> {
        trajectory.task_reference(t)
    }
}
