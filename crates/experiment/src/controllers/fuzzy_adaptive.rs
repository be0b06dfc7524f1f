//! `kind = "fuzzy_adaptive"`: impedance control whose target position is the
//! wall-location estimate of eq. (9) corrected by a self-organising fuzzy
//! controller, [MarquesFuzzyAdaptive] section 3
//! (`forcectl_core::law::fuzzy_adaptive`).
//!
//! The estimates `surface_estimate` and `stiffness_estimate` are time
//! profiles (a number, or pieces as `environment.stiffness` takes them), so
//! situation i) of the paper (eq. (9) with the true, moving wall) is the
//! same controller with `correction = "off"` and the environment's profiles.

use forcectl_config::ConfigError;
use forcectl_core::controller::{Controller, Output};
use forcectl_core::law::fuzzy_adaptive::{
    AdaptiveReference, Correction, FuzzyAdaptive, FuzzyAdaptiveInternals, FuzzyAdaptiveState,
    FuzzyCorrector, Scaling, DIRECT_SETS, INVERSE_SETS, TABLE_1, TABLE_2,
};
use forcectl_core::model::Estimated;
use forcectl_core::plant::Measurement;
use forcectl_sim::profile::Profile;
use serde::Deserialize;

use super::impedance::{default_singular_damping, inner_loop, ImpedanceSpec, PdSpec};
use super::{Context, Driven, Kind, LoopController};
use crate::context::Ctx;
use crate::model::Model;
use crate::parts::profile;
use crate::schema::ProfileSpec;
use crate::trajectory::Trajectory;

/// The `[controller]` keys of the fuzzy adaptive corrector.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Spec {
    /// The controller's estimate `x̂_e` of the wall location along the force
    /// axis (task coordinates), m: a number or a time profile.
    pub surface_estimate: ProfileSpec,
    /// The estimate `k̂_e` of the wall stiffness used by eq. (9), N/m: a
    /// number or a time profile, `> 0`.
    pub stiffness_estimate: ProfileSpec,
    /// `"off"` (d = 0), `"fixed"` (the direct controller alone) or
    /// `"adaptive"` (with the inverse model, eq. (10)); default adaptive.
    #[serde(default)]
    pub correction: CorrectionSpec,
    /// The direct controller's scaling factors (Table 1's system).
    pub direct: ScalingSpec,
    /// The inverse model's scaling factors (Table 2's system); `out` is the
    /// learning rate `g_δ`.
    pub inverse: ScalingSpec,
    /// The direct controller's initial rule base: `"table_1"` (default),
    /// `"zero"` (every centre 0, situation iv) or 3 rows of 3 labels of
    /// NB, NM, ZE, PM, PB (rows e_f N, ZE, P; columns Δe_f N, ZE, P).
    #[serde(default = "table_1")]
    pub initial_rules: RulesSpec,
    /// The inverse model's rule base: `"table_2"` (default) or 5 rows of 5
    /// labels of NB, NS, ZE, PS, PB (rows e_f, columns Δe_f, both NB..PB).
    #[serde(default = "table_2")]
    pub inverse_rules: RulesSpec,
    /// Eq. (10) shifts the rules whose share of the activation `a_l/Σa`
    /// exceeded this one step before; 0 (default) is the paper's `a_l > 0`.
    #[serde(default)]
    pub learn_threshold: f64,
    /// Damping of the least-squares Jacobian inverse near singularities, m.
    #[serde(default = "default_singular_damping")]
    pub singular_damping: f64,
    /// Target impedance.
    pub impedance: ImpedanceSpec,
    /// PD compensation on the position axes.
    #[serde(default)]
    pub pd: PdSpec,
}

/// `controller.correction`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum CorrectionSpec {
    /// No correction.
    Off,
    /// The direct fuzzy controller, not adapted.
    Fixed,
    /// Adapted by the inverse model.
    #[default]
    Adaptive,
}

/// `controller.direct`, `controller.inverse`: scaling factors.
#[derive(Debug, Clone, Copy, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ScalingSpec {
    /// Factor on the force error, 1/N.
    pub e: f64,
    /// Factor on its difference, 1/N.
    pub de: f64,
    /// Output factor: m (direct) or normalised centre shift per step (inverse).
    pub out: f64,
}

/// A rule base: a name or a table of labels.
#[derive(Debug, Clone, Deserialize)]
#[serde(untagged)]
pub enum RulesSpec {
    /// `"table_1"`, `"table_2"` or `"zero"`.
    Name(String),
    /// Rows of labels.
    Table(Vec<Vec<String>>),
}

fn table_1() -> RulesSpec {
    RulesSpec::Name("table_1".into())
}

fn table_2() -> RulesSpec {
    RulesSpec::Name("table_2".into())
}

/// The rule table at `path` as normalised centres: `S` rows of `S` labels
/// from `labels` (equidistant over `[-1, 1]`), or a name from `named`.
fn rules<const S: usize>(
    cx: &Ctx,
    path: &str,
    spec: &RulesSpec,
    labels: [&str; 5],
    named: &[(&str, [[f64; S]; S])],
    what: &str,
) -> Result<[[f64; S]; S], ConfigError> {
    let rows = match spec {
        RulesSpec::Name(n) => {
            return named
                .iter()
                .find(|(k, _)| k == n)
                .map(|(_, t)| *t)
                .ok_or_else(|| {
                    let names: Vec<_> = named.iter().map(|(k, _)| format!("\"{k}\"")).collect();
                    cx.err(
                        path,
                        format!(
                            "unknown rule base \"{n}\": expected {} or {S} rows of {S} labels",
                            names.join(", ")
                        ),
                    )
                })
        }
        RulesSpec::Table(rows) => rows,
    };
    if rows.len() != S {
        return Err(cx.err(
            path,
            format!(
                "a rule table of {} rows: {what} needs {S} rows of {S} labels",
                rows.len()
            ),
        ));
    }
    let mut out = [[0.0; S]; S];
    for (i, row) in rows.iter().enumerate() {
        if row.len() != S {
            return Err(cx.err(
                &format!("{path}[{i}]"),
                format!("a row of {} labels: {what} needs {S} per row", row.len()),
            ));
        }
        for (j, label) in row.iter().enumerate() {
            let k = labels.iter().position(|l| l == label).ok_or_else(|| {
                cx.err(
                    &format!("{path}[{i}][{j}]"),
                    format!(
                        "unknown label \"{label}\": expected one of {}",
                        labels.join(", ")
                    ),
                )
            })?;
            out[i][j] = -1.0 + 0.5 * k as f64;
        }
    }
    Ok(out)
}

/// The core law with the estimates' time profiles.
pub struct Law<const N: usize> {
    law: FuzzyAdaptive<f64, N, Estimated<Model<N>>>,
    surface: Profile,
    stiffness: Profile,
}

/// Builds the fuzzy adaptive corrector on the impedance loop.
pub fn build<const N: usize>(
    s: &Spec,
    c: &Context<N>,
) -> Result<Box<dyn LoopController<N>>, ConfigError> {
    let inner = inner_loop(c, &s.impedance, &s.pd, s.singular_damping)?;
    let surface = profile(c.cx, "controller.surface_estimate", &s.surface_estimate)?;
    let stiffness = profile(c.cx, "controller.stiffness_estimate", &s.stiffness_estimate)?;
    if let ProfileSpec::Constant(k) = s.stiffness_estimate {
        c.cx.positive("controller.stiffness_estimate", k)?;
    }
    let mode = match s.correction {
        CorrectionSpec::Off => Correction::Off,
        CorrectionSpec::Fixed => Correction::Fixed,
        CorrectionSpec::Adaptive => Correction::Adaptive,
    };
    let initial = rules::<DIRECT_SETS>(
        c.cx,
        "controller.initial_rules",
        &s.initial_rules,
        ["NB", "NM", "ZE", "PM", "PB"],
        &[
            ("table_1", TABLE_1),
            ("zero", [[0.0; DIRECT_SETS]; DIRECT_SETS]),
        ],
        "the direct fuzzy controller (Table 1)",
    )?;
    let inverse_table = rules::<INVERSE_SETS>(
        c.cx,
        "controller.inverse_rules",
        &s.inverse_rules,
        ["NB", "NS", "ZE", "PS", "PB"],
        &[("table_2", TABLE_2)],
        "the fuzzy inverse model (Table 2)",
    )?;
    let scaling = |v: &ScalingSpec| Scaling {
        e: v.e,
        de: v.de,
        out: v.out,
    };
    let fields = [
        ("g_e", "controller.direct.e"),
        ("g_de", "controller.direct.de"),
        ("g_d", "controller.direct.out"),
        ("g_e_inverse", "controller.inverse.e"),
        ("g_de_inverse", "controller.inverse.de"),
        ("g_delta", "controller.inverse.out"),
        ("learn_threshold", "controller.learn_threshold"),
    ];
    let corrector = FuzzyCorrector::new(
        mode,
        scaling(&s.direct),
        scaling(&s.inverse),
        initial,
        inverse_table,
        s.learn_threshold,
    )
    .map_err(|e| match e.field() {
        "g_e" | "g_de" | "g_e_inverse" | "g_de_inverse" => c.cx.err(
            fields
                .iter()
                .find(|f| f.0 == e.field())
                .map_or("controller", |f| f.1),
            "must be a finite, non-zero scaling factor",
        ),
        "learn_threshold" => c.err("learn_threshold", "must lie in [0, 1)"),
        _ => c.cx.param(e, &fields, "controller"),
    })?;
    let k_d = inner.impedance().k_d()[c.force_axis];
    let law = FuzzyAdaptive::new(inner, corrector, c.model.clone()).map_err(|e| {
        if e.field() == "g_delta" {
            let bound = corrector.learning_rate_bound(k_d);
            c.err(
                "inverse.out",
                format!(
                    "the learning rate {} makes eq. (10)'s adaptation diverge: it must stay below \
                     {bound:.4} = 2/(g_d·|g_e'|·s·k_d) with g_d = {}, g_e' = {}, the inverse \
                     model's largest slope s = {:.3} and k_d = {k_d} N/m (the stiffest contact \
                     the impedance can make)",
                    s.inverse.out,
                    s.direct.out,
                    s.inverse.e,
                    corrector.inverse_slope(),
                ),
            )
        } else {
            c.cx.param(e, &fields, "controller")
        }
    })?;
    Ok(Driven::<_, (), N>::boxed(Law {
        law,
        surface,
        stiffness,
    }))
}

impl<const N: usize> Controller<f64, N> for Law<N> {
    type State = FuzzyAdaptiveState<f64>;
    type Reference = AdaptiveReference<f64, N>;
    type Internals = FuzzyAdaptiveInternals<f64, N>;

    fn init(&self, meas: &Measurement<f64, N>) -> Self::State {
        self.law.init(meas)
    }

    fn update(
        &self,
        state: &mut Self::State,
        meas: &Measurement<f64, N>,
        r: &Self::Reference,
    ) -> Output<f64, N, Self::Internals> {
        self.law.update(state, meas, r)
    }
}

impl<const N: usize> Kind<N> for Law<N> {
    fn reference(&self, trajectory: &Trajectory, t: f64, _: f64) -> AdaptiveReference<f64, N> {
        AdaptiveReference {
            task: trajectory.task_reference(t),
            x_e: self.surface.eval(t),
            k_e: self.stiffness.eval(t),
        }
    }
}
