//! The predictive force problem of [BaptistaPredictive] as a stand-alone
//! solver, for scripting and study (Python's `forcectl.mpa.ForceMpa`).
//!
//! [`MpaParams`] holds every parameter with the paper's values as defaults;
//! [`ForceMpaSolver`] solves one instance of eq. (20) by branch-and-bound or
//! exhaustively, or evaluates the cost of a given sequence. The names of the
//! contact model and the bound are those of `[controller.mpa]`.

use forcectl_core::law::impedance::critical_damping;
use forcectl_core::law::mpa::{cost, BranchAndBound, ForceModel, Input, Problem, Status};
use serde::{Deserialize, Serialize};

pub use crate::controllers::mpa::{BoundKind, ModelContactKind, MAX_ALTERNATIVES, MAX_HORIZON};

/// An invalid parameter, state or sequence: which, and what is wrong.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum SolverError {
    /// A parameter of [`MpaParams`].
    #[error("`{field}` {reason}")]
    Param {
        /// The parameter.
        field: &'static str,
        /// What is wrong.
        reason: String,
    },
    /// A field of [`MpaState`].
    #[error("state `{field}` {reason}")]
    State {
        /// The field.
        field: &'static str,
        /// What is wrong.
        reason: String,
    },
    /// The sequence given to [`ForceMpaSolver::cost`].
    #[error("`sequence` needs `control_horizon` = {expected} values, got {got}")]
    Sequence {
        /// `control_horizon`.
        expected: usize,
        /// The length given.
        got: usize,
    },
}

fn param(field: &'static str, reason: impl Into<String>) -> SolverError {
    SolverError::Param {
        field,
        reason: reason.into(),
    }
}

/// Parameters of the predictive problem; every field has [BaptistaPredictive]'s value
/// as default.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields, default)]
pub struct MpaParams {
    /// Prediction horizon `H_p` (1-8; default 2).
    pub horizon: usize,
    /// Control horizon `H_c` (1..=H_p; default 2).
    pub control_horizon: usize,
    /// The increments `Δx_v` to choose from, already scaled (m; default [−0.05, 0, 0.05]).
    pub alternatives: Vec<f64>,
    /// Target inertia `m_d` of the constrained axis (kg; default 2.5).
    pub m_d: f64,
    /// Target stiffness `k_d` (N/m; default 250).
    pub k_d: f64,
    /// Target damping `b_d` (N·s/m; default: critical, `2·sqrt(m_d·k_d)` = 50).
    pub b_d: Option<f64>,
    /// Environment model stiffness `k_e` (N/m; default 1000).
    pub k_e: f64,
    /// Environment model damping `ρ_e` (N·s/m²; default 45).
    pub rho_e: f64,
    /// Environment model location `x_e` (m; default 0.5).
    pub x_e: f64,
    /// Control period (s; default 0.001).
    pub period: f64,
    /// Semi-implicit Euler sub-steps per period (default 1).
    pub substeps: u32,
    /// `"bilateral"` (default) or `"unilateral"` contact in the model.
    pub model_contact: ModelContactKind,
    /// Input constraint `[X⁻, X⁺]` on `x_v` (m; default [0.4, 0.7]).
    pub xv_bounds: [f64; 2],
    /// Rate constraint on `|Δx_v|` (m; default none).
    pub rate_max: Option<f64>,
    /// Node budget (0: unlimited; default 0).
    pub node_budget: u32,
    /// `"interval"` (default) or `"zero"` lower bound.
    pub bound: BoundKind,
}

impl Default for MpaParams {
    fn default() -> Self {
        Self {
            horizon: 2,
            control_horizon: 2,
            alternatives: vec![-0.05, 0.0, 0.05],
            m_d: 2.5,
            k_d: 250.0,
            b_d: None,
            k_e: 1000.0,
            rho_e: 45.0,
            x_e: 0.5,
            period: 1e-3,
            substeps: 1,
            model_contact: ModelContactKind::Bilateral,
            xv_bounds: [0.4, 0.7],
            rate_max: None,
            node_budget: 0,
            bound: BoundKind::Interval,
        }
    }
}

/// One instance: the measured state and the corrected reference.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MpaState {
    /// Measured position along the constrained direction, m.
    pub x: f64,
    /// Measured velocity, m/s.
    pub xdot: f64,
    /// The last virtual position `x_v(k−1)`, m.
    pub xv_prev: f64,
    /// `f_dc(k+1) … f_dc(k+H_p)`, N (exactly `horizon` values).
    pub f_ref: Vec<f64>,
    /// A warm start of `control_horizon` increments (optional).
    #[serde(default)]
    pub warm_start: Option<Vec<f64>>,
}

/// How to solve.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Method {
    /// Branch-and-bound.
    Bnb,
    /// Exhaustive enumeration.
    Exhaustive,
}

/// A solve's result.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MpaSolution {
    /// The optimal increments (`control_horizon` values), m.
    pub sequence: Vec<f64>,
    /// Their cost, eq. (20), N² (infinite when infeasible).
    pub cost: f64,
    /// Nodes visited.
    pub nodes: u32,
    /// Leaves reached.
    pub leaves: u32,
    /// Children pruned by the bound.
    pub pruned: u32,
    /// `optimal`, `budget_exhausted`, `infeasible` or `invalid_input`.
    pub status: &'static str,
}

/// The solver: problem, alternatives and a branch-and-bound workspace.
pub struct ForceMpaSolver {
    params: MpaParams,
    problem: Problem<f64>,
    ws: Box<BranchAndBound<f64, MAX_HORIZON, MAX_ALTERNATIVES>>,
}

fn positive(name: &'static str, v: f64) -> Result<f64, SolverError> {
    if v.is_finite() && v > 0.0 {
        Ok(v)
    } else {
        Err(param(name, format!("must be greater than zero, got {v}")))
    }
}

fn non_negative(name: &'static str, v: f64) -> Result<f64, SolverError> {
    if v.is_finite() && v >= 0.0 {
        Ok(v)
    } else {
        Err(param(name, format!("must not be negative, got {v}")))
    }
}

impl ForceMpaSolver {
    /// Validates the parameters.
    pub fn new(params: MpaParams) -> Result<Self, SolverError> {
        let p = &params;
        if p.horizon == 0 || p.horizon > MAX_HORIZON {
            return Err(param(
                "horizon",
                format!("must be between 1 and {MAX_HORIZON}, got {}", p.horizon),
            ));
        }
        if p.control_horizon == 0 || p.control_horizon > p.horizon {
            return Err(param(
                "control_horizon",
                format!(
                    "must be between 1 and `horizon` ({}), got {}",
                    p.horizon, p.control_horizon
                ),
            ));
        }
        if p.alternatives.is_empty() || p.alternatives.len() > MAX_ALTERNATIVES {
            return Err(param(
                "alternatives",
                format!(
                    "needs 1 to {MAX_ALTERNATIVES} values, got {}",
                    p.alternatives.len()
                ),
            ));
        }
        if let Some(a) = p.alternatives.iter().find(|a| !a.is_finite()) {
            return Err(param("alternatives", format!("must be finite, got {a}")));
        }
        let m_d = positive("m_d", p.m_d)?;
        let k_d = non_negative("k_d", p.k_d)?;
        let b_d = match p.b_d {
            Some(b) => non_negative("b_d", b)?,
            None => critical_damping(m_d, k_d),
        };
        if !p.x_e.is_finite() {
            return Err(param("x_e", format!("must be finite, got {}", p.x_e)));
        }
        let model = ForceModel::new(
            m_d,
            b_d,
            k_d,
            non_negative("k_e", p.k_e)?,
            non_negative("rho_e", p.rho_e)?,
            p.x_e,
            positive("period", p.period)?,
            p.substeps,
        )
        .map_err(|e| param(e.field(), e.reason().to_string()))?
        .with_contact(p.model_contact.into());
        let [lo, hi] = p.xv_bounds;
        if !(lo <= hi) {
            return Err(param(
                "xv_bounds",
                format!("must be [X⁻, X⁺] with X⁻ <= X⁺, got [{lo}, {hi}]"),
            ));
        }
        let rate = match p.rate_max {
            Some(r) => positive("rate_max", r)?,
            None => f64::INFINITY,
        };
        let problem = Problem::new(
            model,
            p.horizon,
            p.control_horizon,
            lo,
            hi,
            rate,
            p.node_budget,
            p.bound.into(),
        )
        .map_err(|e| param(e.field(), e.reason().to_string()))?;
        Ok(Self {
            params,
            problem,
            ws: Box::new(BranchAndBound::new()),
        })
    }

    /// The parameters in use.
    pub fn params(&self) -> &MpaParams {
        &self.params
    }

    fn check_state(&self, s: &MpaState) -> Result<(), SolverError> {
        let state = |field, reason: String| SolverError::State { field, reason };
        if s.f_ref.len() != self.params.horizon {
            return Err(state(
                "f_ref",
                format!(
                    "needs `horizon` = {} values, got {}",
                    self.params.horizon,
                    s.f_ref.len()
                ),
            ));
        }
        if let Some(w) = &s.warm_start {
            if w.len() != self.params.control_horizon {
                return Err(state(
                    "warm_start",
                    format!(
                        "needs `control_horizon` = {} values, got {}",
                        self.params.control_horizon,
                        w.len()
                    ),
                ));
            }
        }
        for (name, v) in [("x", s.x), ("xdot", s.xdot), ("xv_prev", s.xv_prev)] {
            if !v.is_finite() {
                return Err(state(name, format!("must be finite, got {v}")));
            }
        }
        Ok(())
    }

    /// Solves eq. (20) for one state.
    pub fn solve(&mut self, s: &MpaState, method: Method) -> Result<MpaSolution, SolverError> {
        self.check_state(s)?;
        let input = Input {
            x: s.x,
            xdot: s.xdot,
            xv_prev: s.xv_prev,
            f_ref: &s.f_ref,
            alternatives: &self.params.alternatives,
            warm_start: s.warm_start.as_deref(),
        };
        let sol = match method {
            Method::Bnb => self.ws.solve(&self.problem, &input),
            Method::Exhaustive => self.ws.solve_exhaustive(&self.problem, &input),
        };
        let feasible = matches!(sol.status, Status::Optimal | Status::BudgetExhausted);
        Ok(MpaSolution {
            sequence: sol.sequence[..self.params.control_horizon].to_vec(),
            cost: if feasible { sol.cost } else { f64::INFINITY },
            nodes: sol.stats.nodes,
            leaves: sol.stats.leaves,
            pruned: sol.stats.pruned,
            status: sol.status.name(),
        })
    }

    /// The cost of eq. (20) of `sequence` (`control_horizon` increments);
    /// infinite if it leaves the input constraint.
    pub fn cost(&self, s: &MpaState, sequence: &[f64]) -> Result<f64, SolverError> {
        self.check_state(s)?;
        if sequence.len() != self.params.control_horizon {
            return Err(SolverError::Sequence {
                expected: self.params.control_horizon,
                got: sequence.len(),
            });
        }
        let input = Input {
            x: s.x,
            xdot: s.xdot,
            xv_prev: s.xv_prev,
            f_ref: &s.f_ref,
            alternatives: &self.params.alternatives,
            warm_start: None,
        };
        let c = cost(&self.problem, &input, sequence);
        Ok(if c >= f64::MAX { f64::INFINITY } else { c })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_the_papers_and_solvers_agree() {
        let mut s = ForceMpaSolver::new(MpaParams::default()).unwrap();
        let st = MpaState {
            x: 0.509,
            xdot: 0.01,
            xv_prev: 0.55,
            f_ref: vec![9.5, 9.6],
            warm_start: None,
        };
        let a = s.solve(&st, Method::Bnb).unwrap();
        let b = s.solve(&st, Method::Exhaustive).unwrap();
        assert_eq!(a.cost, b.cost);
        assert_eq!(s.cost(&st, &a.sequence).unwrap(), a.cost);
        assert!(a.nodes <= b.nodes + 2);
        assert_eq!(a.status, "optimal");
    }

    #[test]
    fn bad_parameters_are_named() {
        let p = MpaParams {
            control_horizon: 3,
            ..Default::default()
        };
        let e = ForceMpaSolver::new(p).err().unwrap().to_string();
        assert!(
            e.starts_with("`control_horizon` must be between 1 and `horizon` (2)"),
            "{e}"
        );
        let e: Result<MpaParams, _> = serde_json::from_str(r#"{"horizn": 3}"#);
        assert!(e
            .unwrap_err()
            .to_string()
            .contains("unknown field `horizn`"));
        let mut s = ForceMpaSolver::new(MpaParams::default()).unwrap();
        let st = MpaState {
            x: 0.5,
            xdot: 0.0,
            xv_prev: 0.5,
            f_ref: vec![1.0],
            warm_start: None,
        };
        assert!(s
            .solve(&st, Method::Bnb)
            .unwrap_err()
            .to_string()
            .contains("`f_ref` needs `horizon` = 2"));
        let e: Result<MpaParams, _> = serde_json::from_str(r#"{"bound": "tight"}"#);
        assert!(e
            .unwrap_err()
            .to_string()
            .contains("unknown variant `tight`"));
    }
}
