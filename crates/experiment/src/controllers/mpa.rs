//! `kind = "mpa"`: model predictive force control by branch-and-bound with
//! the fuzzy scaling machine, [BaptistaPredictive] section 4
//! (`forcectl_core::law::mpa`), on the impedance inner loop.

use forcectl_config::ConfigError;
use forcectl_core::filter::LowPass1;
use forcectl_core::fuzzy::{Mf, MfKind};
use forcectl_core::law::mpa::{
    Alternatives, ForceModel, ForceMpa, FuzzyScalingMachine, LowerBound, ModelContact,
    MpaInternals, MpaReference, Problem, Status,
};
use forcectl_core::model::Manipulator;
use forcectl_core::record::{Record, Visitor};
use serde::{Deserialize, Serialize};

use super::impedance::{default_singular_damping, inner_loop, ImpedanceSpec, PdSpec};
use super::{Context, Driven, Kind, LoopController, Summary};
use crate::schema::MfSpec;
use crate::trajectory::Trajectory;

/// Horizon capacity of the MPA in experiments.
pub const MAX_HORIZON: usize = 8;
/// Alternatives capacity of the MPA in experiments.
pub const MAX_ALTERNATIVES: usize = 15;

/// The `[controller]` keys of the MPA.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Spec {
    /// The estimate `x_e` of the surface location along the force axis
    /// (task coordinates), m: the prediction model's, and `x_v`'s start.
    pub surface_estimate: f64,
    /// Damping of the least-squares Jacobian inverse near singularities, m.
    #[serde(default = "default_singular_damping")]
    pub singular_damping: f64,
    /// Target impedance.
    pub impedance: ImpedanceSpec,
    /// PD compensation of eq. (14).
    #[serde(default)]
    pub pd: PdSpec,
    /// The predictive algorithm.
    pub mpa: MpaSpec,
}

/// Solvers of the predictive problem.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Serialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum SolverKind {
    /// Branch-and-bound ([BaptistaPredictive] section 4.1).
    #[default]
    Bnb,
    /// Exhaustive enumeration (the reference).
    Exhaustive,
}

/// How the prediction model treats the tool off the surface.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Serialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum ModelContactKind {
    /// Eq. (3)'s spring for every penetration, negative ones included.
    #[default]
    Bilateral,
    /// Zero force without penetration.
    Unilateral,
}

impl From<ModelContactKind> for ModelContact {
    fn from(k: ModelContactKind) -> Self {
        match k {
            ModelContactKind::Bilateral => ModelContact::Bilateral,
            ModelContactKind::Unilateral => ModelContact::Unilateral,
        }
    }
}

/// Lower bounds of branch-and-bound.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Serialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum BoundKind {
    /// Interval enclosure of the reachable forces (tighter, proven valid).
    #[default]
    Interval,
    /// Zero.
    Zero,
}

impl From<BoundKind> for LowerBound {
    fn from(k: BoundKind) -> Self {
        match k {
            BoundKind::Interval => LowerBound::Interval,
            BoundKind::Zero => LowerBound::Zero,
        }
    }
}

/// `[controller.mpa.scaling]`: the fuzzy scaling machine, eqs (24)-(28).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ScalingSpec {
    /// μ_e, "small predicted error", over the error in N.
    pub small_error: MfSpec,
    /// μ_Δe, "small change in error", over N per control period.
    pub small_change: MfSpec,
}

/// `[controller.mpa]`: the predictive algorithm.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MpaSpec {
    /// Prediction horizon `H_p` (1-8).
    pub horizon: usize,
    /// Control horizon `H_c` (1..=H_p).
    pub control_horizon: usize,
    /// `Ω*`: the increments Δx_v to choose from, m (eq. 30); or give `lambdas`.
    #[serde(default)]
    pub alternatives: Option<Vec<f64>>,
    /// `λ_l` of eq. (23): alternatives `{0, λ_l·x_k⁺, λ_l·x_k⁻}` from the domain.
    #[serde(default)]
    pub lambdas: Option<Vec<f64>>,
    /// The domain `[X⁻, X⁺]` of `x_v`, m (the input constraint).
    pub xv_bounds: [f64; 2],
    /// Rate constraint `|Δx_v|` per period, m (default: none).
    #[serde(default)]
    pub rate_max: Option<f64>,
    /// The environment model's stiffness `k_e`, N/m.
    pub stiffness: f64,
    /// The environment model's damping `ρ_e`, N·s/m².
    pub damping: f64,
    /// The model off the surface (default bilateral).
    #[serde(default)]
    pub model_contact: ModelContactKind,
    /// Cut-off of the IMC filter on `e_m`, Hz (omit: no filter).
    #[serde(default)]
    pub imc_cutoff: Option<f64>,
    /// Semi-implicit Euler sub-steps per period in the prediction model.
    #[serde(default = "one")]
    pub substeps: u32,
    /// Node budget per solve (0: unlimited).
    #[serde(default)]
    pub node_budget: u32,
    /// Branch-and-bound lower bound.
    #[serde(default)]
    pub bound: BoundKind,
    /// Solver.
    #[serde(default)]
    pub solver: SolverKind,
    /// The fuzzy scaling machine (omit: γ = 1).
    #[serde(default)]
    pub scaling: Option<ScalingSpec>,
}

fn one() -> u32 {
    1
}

type Law<const N: usize> =
    ForceMpa<f64, N, MAX_HORIZON, MAX_ALTERNATIVES, crate::model::Estimate<N>>;

fn mf<const N: usize>(c: &Context<N>, path: &str, m: &MfSpec) -> Result<Mf<f64>, ConfigError> {
    let kind = MfKind::from_name(&m.mf).ok_or_else(|| {
        c.cx.err(
            &format!("{path}.mf"),
            format!("unknown membership function `{}`", m.mf),
        )
    })?;
    Mf::new(kind, &m.params).map_err(|e| c.cx.err(&format!("{path}.params"), e))
}

/// Builds the MPA.
pub fn build<const N: usize>(
    s: &Spec,
    c: &Context<N>,
) -> Result<Box<dyn LoopController<N>>, ConfigError> {
    let inner = inner_loop(c, &s.impedance, &s.pd, s.singular_damping)?;
    let spec = &s.mpa;
    let p = "controller.mpa";
    let at = |key: &str| format!("{p}.{key}");
    let axis = inner.force_axis();
    let imp = inner.impedance();
    if spec.horizon == 0 || spec.horizon > MAX_HORIZON {
        return Err(c.cx.err(
            &at("horizon"),
            format!("must be between 1 and {MAX_HORIZON}"),
        ));
    }
    if spec.control_horizon == 0 || spec.control_horizon > spec.horizon {
        return Err(c
            .cx
            .err(&at("control_horizon"), "must be between 1 and `horizon`"));
    }
    let fields = [
        ("m_d", "controller.impedance.mass"),
        ("b_d", "controller.impedance.damping"),
        ("k_d", "controller.impedance.stiffness"),
        ("period", "run.control_period"),
        ("k_e", "controller.mpa.stiffness"),
        ("rho_e", "controller.mpa.damping"),
        ("x_e", "controller.surface_estimate"),
        ("substeps", "controller.mpa.substeps"),
        ("xv_bounds", "controller.mpa.xv_bounds"),
        ("rate_max", "controller.mpa.rate_max"),
        ("horizon", "controller.mpa.horizon"),
        ("control_horizon", "controller.mpa.control_horizon"),
    ];
    let model = ForceModel::new(
        imp.m_d()[axis],
        imp.b_d()[axis],
        imp.k_d()[axis],
        spec.stiffness,
        spec.damping,
        s.surface_estimate,
        c.dt,
        spec.substeps,
    )
    .map_err(|e| c.cx.param(e, &fields, p))?
    .with_contact(spec.model_contact.into());
    let [lo, hi] = spec.xv_bounds;
    c.cx.finite(&at("xv_bounds[0]"), lo)?;
    c.cx.finite(&at("xv_bounds[1]"), hi)?;
    if !(lo < hi) {
        return Err(c.cx.err(
            &at("xv_bounds"),
            format!("must be [X⁻, X⁺] with X⁻ < X⁺, got [{lo}, {hi}]"),
        ));
    }
    if !(lo <= s.surface_estimate && s.surface_estimate <= hi) {
        return Err(c.cx.err(
            &at("xv_bounds"),
            format!(
                "must contain the initial virtual position controller.surface_estimate = {}",
                s.surface_estimate
            ),
        ));
    }
    let problem = Problem::new(
        model,
        spec.horizon,
        spec.control_horizon,
        lo,
        hi,
        spec.rate_max.unwrap_or(f64::INFINITY),
        spec.node_budget,
        spec.bound.into(),
    )
    .map_err(|e| c.cx.param(e, &fields, p))?;
    let alternatives = match (&spec.alternatives, &spec.lambdas) {
        (Some(a), None) => {
            if a.is_empty() || a.len() > MAX_ALTERNATIVES {
                return Err(c.cx.err(
                    &at("alternatives"),
                    format!("needs 1 to {MAX_ALTERNATIVES} values, got {}", a.len()),
                ));
            }
            c.cx.each(&at("alternatives"), a, crate::context::Ctx::finite)?;
            Alternatives::fixed(a).map_err(|e| c.cx.err(&at("alternatives"), e))?
        }
        (None, Some(l)) => {
            if l.is_empty() || 2 * l.len() + 1 > MAX_ALTERNATIVES {
                return Err(c.cx.err(
                    &at("lambdas"),
                    format!("needs 1 to {} values", (MAX_ALTERNATIVES - 1) / 2),
                ));
            }
            for (i, &x) in l.iter().enumerate() {
                if !(x > 0.0 && x <= 1.0) {
                    return Err(c.cx.err(
                        &at(&format!("lambdas[{i}]")),
                        format!("must be in (0, 1], got {x}"),
                    ));
                }
            }
            Alternatives::domain(l).map_err(|e| c.cx.err(&at("lambdas"), e))?
        }
        (Some(_), Some(_)) => {
            return Err(c
                .cx
                .err(p, "give either `alternatives` or `lambdas`, not both"))
        }
        (None, None) => {
            return Err(c
                .cx
                .err(p, "needs `alternatives` (eq. 30) or `lambdas` (eq. 23)"))
        }
    };
    let scaling = match &spec.scaling {
        Some(sc) => Some(FuzzyScalingMachine {
            small_error: mf(c, &at("scaling.small_error"), &sc.small_error)?,
            small_change: mf(c, &at("scaling.small_change"), &sc.small_change)?,
        }),
        None => None,
    };
    let imc_filter = match spec.imc_cutoff {
        Some(fc) => {
            let fs = 1.0 / c.dt;
            if !(fc > 0.0 && fc < fs / 2.0) {
                return Err(c.cx.err(
                    &at("imc_cutoff"),
                    format!(
                        "must be in (0, {}) Hz (half the control rate), got {fc}",
                        fs / 2.0
                    ),
                ));
            }
            Some(LowPass1::new(fc, fs).map_err(|e| c.cx.param(e, &[], &at("imc_cutoff")))?)
        }
        None => None,
    };
    let law: Law<N> = ForceMpa {
        inner,
        problem,
        alternatives,
        scaling,
        imc_filter,
        exhaustive: spec.solver == SolverKind::Exhaustive,
        model: c.model.clone(),
    };
    Ok(Driven::<_, MpaSummary, N>::boxed(law))
}

impl<const N: usize, const H: usize, const M: usize, R: Manipulator<f64, N>> Kind<N>
    for ForceMpa<f64, N, H, M, R>
{
    /// The force reference over the prediction horizon, and whether any of
    /// it is in a transition (the scaling machine is then off).
    fn reference(&self, trajectory: &Trajectory, t: f64, dt: f64) -> MpaReference<f64, N, H> {
        let now = trajectory.sample(t);
        let (x_d, xd_d) = trajectory.task_sample::<N>(&now);
        let mut f_d = [0.0; H];
        let mut transition = now.force_transition;
        for (i, f) in f_d.iter_mut().enumerate().take(self.problem.horizon()) {
            let r = trajectory.sample(t + (i + 1) as f64 * dt);
            *f = r.f_d;
            transition |= r.force_transition;
        }
        MpaReference {
            f_d,
            x_d,
            xd_d,
            transition,
        }
    }
}

/// The MPA's figures over a run: the metrics' extra keys.
#[derive(Debug, Clone, Default)]
pub struct MpaSummary {
    steps: u64,
    nodes: u64,
    nodes_max: u64,
    leaves: u64,
    pruned: u64,
    infeasible: u64,
    budget_exhausted: u64,
    gamma: f64,
    solve_ns: u128,
}

impl<const N: usize> Summary<MpaInternals<f64, N>> for MpaSummary {
    /// Periods without a solve (a measurement that is not finite) are not counted.
    fn add(&mut self, i: &MpaInternals<f64, N>, elapsed_ns: u64) {
        if i.inner.invalid_input {
            return;
        }
        let f = &i.figures;
        self.solve_ns += u128::from(elapsed_ns);
        self.steps += 1;
        self.nodes += u64::from(f.stats.nodes);
        self.nodes_max = self.nodes_max.max(u64::from(f.stats.nodes));
        self.leaves += u64::from(f.stats.leaves);
        self.pruned += u64::from(f.stats.pruned);
        self.infeasible += u64::from(f.stats.infeasible);
        self.budget_exhausted += u64::from(f.status == Status::BudgetExhausted);
        self.gamma += f.gamma;
    }
}

impl Record<f64> for MpaSummary {
    fn visit(&self, v: &mut dyn Visitor<f64>) {
        let n = self.steps.max(1) as f64;
        let considered = (self.nodes + self.infeasible) as f64;
        v.real(
            "bnb_budget_exhausted_steps",
            "periods whose solve ran out of node budget",
            self.budget_exhausted as f64,
        );
        v.real(
            "bnb_leaves_mean",
            "complete sequences evaluated per solve, mean",
            self.leaves as f64 / n,
        );
        v.real(
            "bnb_nodes_max",
            "branch-and-bound nodes per solve, max",
            self.nodes_max as f64,
        );
        v.real(
            "bnb_nodes_mean",
            "branch-and-bound nodes per solve, mean",
            self.nodes as f64 / n,
        );
        v.real(
            "bnb_pruned_fraction",
            "nodes pruned by the bound, of those considered",
            if considered > 0.0 {
                self.pruned as f64 / considered
            } else {
                0.0
            },
        );
        v.real("gamma_mean", "scaling factor γ, mean", self.gamma / n);
        v.real(
            "solve_time_mean_us",
            "wall time of one MPA period (solve and inner loop), mean, µs",
            self.solve_ns as f64 / n / 1e3,
        );
    }
}
