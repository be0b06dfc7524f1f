//! The control laws, one file (or folder) each. Every law implements
//! [`Controller`](crate::controller::Controller).
//!
//! - [`impedance`]: the second-order target impedance, [BaptistaPredictive] eqs (5)-(7).
//! - [`virtual_trajectory`]: the virtual position for force tracking, eqs (12)-(13).
//! - [`icft`]: impedance control with force tracking (ICFT), eqs (7), (14)-(16).
//! - [`mpa`]: model predictive force control by branch-and-bound with the
//!   fuzzy scaling machine, [BaptistaPredictive] section 4.
//! - [`fuzzy_adaptive`]: impedance control with the self-organising fuzzy
//!   corrector of the wall location, [MarquesFuzzyAdaptive] eqs (9)-(13).
//! - [`admittance`]: discrete admittance with feed-forward through a
//!   position interface, [PositionInterface] eqs (2)-(6).
//! - [`fuzzy_pi`]: the incremental Mamdani fuzzy PI through a position
//!   interface, [PositionInterface] eqs (8)-(11), Table 1.
//! - [`guarded`]: the guarded move of the approach and lift-off phases
//!   (along one task axis at a set speed, the rest held).
//! - [`hybrid`]: hybrid force/position control in joint space with the
//!   fuzzy supervisor of the force gain, [LlamaPA10] eqs (7.18)-(7.27).
//! - [`force_p`]: proportional force control through a position interface,
//!   the fixed-gain baseline of [RobustAdaptiveImpedance].
//! - [`adaptive_force`]: position-based adaptive force control on a contour
//!   (and its fixed-gain P comparison), [RobustAdaptiveImpedance] eqs (22), (31)-(40).
//! - [`hybrid_impedance`]: hybrid impedance control, [RobustAdaptiveImpedance] eqs (18)-(20).
//!
//! The keys in brackets are defined in `docs/references.md`.

pub mod adaptive_force;
pub mod admittance;
pub mod force_p;
pub mod fuzzy_adaptive;
pub mod fuzzy_pi;
pub mod guarded;
pub mod hybrid;
pub mod hybrid_impedance;
pub mod icft;
pub mod impedance;
pub mod mpa;
pub mod virtual_trajectory;
