//! What the impedance-based kinds (ICFT, the MPA) share: the target
//! impedance ([BaptistaPredictive] eqs (5)-(7)), the PD compensation of
//! eq. (14) and the inner loop they make.

use std::fmt;

use forcectl_config::ConfigError;
use forcectl_core::law::icft::ImpedanceLoop;
use forcectl_core::law::impedance::Impedance;
use serde::de::{self, Deserializer, SeqAccess, Visitor};
use serde::Deserialize;

use super::Context;
use crate::schema::Axes;

/// `controller.impedance`: the target impedance of eq. (5).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ImpedanceSpec {
    /// `M_d` diagonal, kg.
    pub mass: Axes,
    /// `K_d` diagonal, N/m.
    pub stiffness: Axes,
    /// `B_d` diagonal, N·s/m, or `"critical"`.
    #[serde(default)]
    pub damping: DampingSpec,
}

/// Target damping: `"critical"`, or values per axis.
#[derive(Debug, Clone, PartialEq, Default)]
pub enum DampingSpec {
    /// `b_d = 2·sqrt(m_d·k_d)`.
    #[default]
    Critical,
    /// Explicit `b_d`, N·s/m.
    Values(Axes),
}

impl<'de> Deserialize<'de> for DampingSpec {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = DampingSpec;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("\"critical\", a number or an array of numbers (one per axis)")
            }
            fn visit_str<E: de::Error>(self, v: &str) -> Result<DampingSpec, E> {
                if v == "critical" {
                    Ok(DampingSpec::Critical)
                } else {
                    Err(E::invalid_value(de::Unexpected::Str(v), &self))
                }
            }
            fn visit_f64<E: de::Error>(self, v: f64) -> Result<DampingSpec, E> {
                Ok(DampingSpec::Values(Axes::splat(v)))
            }
            fn visit_i64<E: de::Error>(self, v: i64) -> Result<DampingSpec, E> {
                self.visit_f64(v as f64)
            }
            fn visit_u64<E: de::Error>(self, v: u64) -> Result<DampingSpec, E> {
                self.visit_f64(v as f64)
            }
            fn visit_seq<A: SeqAccess<'de>>(self, seq: A) -> Result<DampingSpec, A::Error> {
                Axes::deserialize(de::value::SeqAccessDeserializer::new(seq))
                    .map(DampingSpec::Values)
            }
        }
        d.deserialize_any(V)
    }
}

/// `controller.pd`: the PD compensation of eq. (14) on the position axes.
#[derive(Debug, Clone, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct PdSpec {
    /// `K_P`, 1/s².
    #[serde(default)]
    pub kp: Axes,
    /// `K_D`, 1/s.
    #[serde(default)]
    pub kd: Axes,
}

/// Damping of the least-squares Jacobian inverse near singularities, m
/// (the default of `singular_damping`).
pub fn default_singular_damping() -> f64 {
    1e-3
}

/// The inner loop (eqs 7, 14-16) of `imp` and `pd`, every value placed.
pub fn inner_loop<const N: usize>(
    c: &Context<N>,
    imp: &ImpedanceSpec,
    pd: &PdSpec,
    singular_damping: f64,
) -> Result<ImpedanceLoop<f64, N>, ConfigError> {
    let names = c.axis_names;
    let m_d =
        c.cx.axes::<N>("controller.impedance.mass", &imp.mass, names)?;
    let k_d =
        c.cx.axes::<N>("controller.impedance.stiffness", &imp.stiffness, names)?;
    let fields = [
        ("m_d", "controller.impedance.mass"),
        ("b_d", "controller.impedance.damping"),
        ("k_d", "controller.impedance.stiffness"),
        ("zeta", "controller.impedance.damping"),
        ("kp", "controller.pd.kp"),
        ("kd", "controller.pd.kd"),
        ("singular_damping", "controller.singular_damping"),
    ];
    let place = |e| c.cx.param(e, &fields, "controller");
    let impedance = match &imp.damping {
        DampingSpec::Critical => Impedance::critically_damped(m_d, k_d),
        DampingSpec::Values(b) => Impedance::new(
            m_d,
            c.cx.axes::<N>("controller.impedance.damping", b, names)?,
            k_d,
        ),
    }
    .map_err(place)?;
    if !(k_d[c.force_axis] > 0.0) {
        return Err(c.cx.err(
            &c.cx.element("controller.impedance.stiffness", c.force_axis),
            "must be greater than zero on the force axis (eqs 12-13 divide by k_d)",
        ));
    }
    ImpedanceLoop::new(
        impedance,
        c.force_axis,
        c.cx.axes::<N>("controller.pd.kp", &pd.kp, names)?,
        c.cx.axes::<N>("controller.pd.kd", &pd.kd, names)?,
        singular_damping,
    )
    .map_err(place)
}
