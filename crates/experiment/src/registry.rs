//! The one place where the kinds of robot and of controller are listed.
//! Adding a kind is one line here (and its module); the experiment schema
//! (`model = "..."`, `kind = "..."`), the build, the run loop, the log and
//! Python follow.

use forcectl_config::ConfigError;
use serde::Deserialize;

use crate::context::Ctx;
use crate::controllers::{self, Context, LoopController};
use crate::robot::{Assembler, Inputs};
use crate::robots;

/// Declares the robot kinds: `variant(Spec) => build function`, with the
/// kind's name as `[robot] model` gives it.
macro_rules! robots {
    ($($(#[$doc:meta])* $name:literal => $variant:ident($spec:ty) => $build:path,)*) => {
        /// The `[robot]` table, by `model` (inferred from the keys when omitted).
        #[derive(Debug, Clone, Deserialize)]
        #[serde(deny_unknown_fields)]
        #[allow(clippy::large_enum_variant)]
        pub enum RobotSpec {
            $($(#[$doc])* #[serde(rename = $name)] $variant($spec),)*
        }

        impl RobotSpec {
            /// The kind's name.
            pub fn name(&self) -> &'static str {
                match self { $(RobotSpec::$variant(_) => $name,)* }
            }

            /// Builds the robot's plant and model from `inputs`, then
            /// hands them to `a`, which builds the rest around them.
            pub fn build<A: Assembler>(
                &self,
                cx: &Ctx,
                inputs: &Inputs,
                a: A,
            ) -> Result<A::Output, ConfigError> {
                match self { $(RobotSpec::$variant(s) => $build(s, cx, inputs, a),)* }
            }
        }
    };
}

/// Declares the controller kinds: `variant(module)`, the module holding
/// `Spec` and `build`, with the kind's name as `[controller] kind` gives it.
macro_rules! controllers {
    ($($(#[$doc:meta])* $name:literal => $variant:ident($module:ident),)*) => {
        /// The law of `[controller]`, by `kind`.
        #[derive(Debug, Clone, Deserialize)]
        #[serde(deny_unknown_fields)]
        // read once per run: the size of the largest kind's keys does not matter
        #[allow(clippy::large_enum_variant)]
        pub enum LawSpec {
            $($(#[$doc])* #[serde(rename = $name)] $variant(controllers::$module::Spec),)*
        }

        impl LawSpec {
            /// Every kind's name, in the registry's order.
            pub const NAMES: &'static [&'static str] = &[$($name,)*];

            /// The kind's name.
            pub fn name(&self) -> &'static str {
                match self { $(LawSpec::$variant(_) => $name,)* }
            }

            /// Builds the law, validated, ready to run.
            pub fn build<const N: usize>(
                &self,
                c: &Context<N>,
            ) -> Result<Box<dyn LoopController<N>>, ConfigError> {
                match self { $(LawSpec::$variant(s) => controllers::$module::build(s, c),)* }
            }
        }
    };
}

robots! {
    /// Two revolute joints in a vertical plane, gravity along −y.
    "planar_2link" => Planar2Link(robots::planar::Spec) => robots::planar::build,
    /// A serial chain from a URDF file.
    "urdf" => Urdf(robots::chain::UrdfSpec) => robots::chain::build_urdf,
    /// A serial chain from Denavit-Hartenberg rows.
    "dh" => Dh(robots::chain::DhSpec) => robots::chain::build_dh,
}

controllers! {
    /// Impedance control with force tracking ([BaptistaPredictive] section 3.2).
    "icft" => Icft(icft),
    /// Model predictive force control by branch-and-bound with the fuzzy
    /// scaling machine ([BaptistaPredictive] section 4).
    "mpa" => Mpa(mpa),
    /// Proportional force control through a position interface (the
    /// fixed-gain baseline of [RobustAdaptiveImpedance]).
    "force_p" => ForceP(force_p),
    /// Impedance control with the self-organising fuzzy corrector of the
    /// wall location ([MarquesFuzzyAdaptive] section 3).
    "fuzzy_adaptive" => FuzzyAdaptive(fuzzy_adaptive),
    /// Discrete admittance with feed-forward through a position interface
    /// ([PositionInterface] section 2.1).
    "admittance" => Admittance(admittance),
    /// The incremental Mamdani fuzzy PI through a position interface
    /// ([PositionInterface] section 2.2).
    "fuzzy_pi" => FuzzyPi(fuzzy_pi),
    /// Hybrid force/position control in joint space, fixed or fuzzy-tuned
    /// force gain ([LlamaPA10] sections 7.3-7.4).
    "hybrid" => Hybrid(hybrid),
    /// Force control along an unknown contour, fixed-gain P or the
    /// position-based adaptive law ([RobustAdaptiveImpedance] sections 5-7).
    "contour_force" => ContourForce(contour_force),
}
