//! The phases of a contact task (`[task]`, see [`crate::schema::TaskSpec`]):
//! which law commands the robot, from which time the reference is read,
//! when to switch, and the figures of the switch into contact (the impact
//! force, the settling time).

use std::collections::BTreeMap;

use crate::controllers::LoopController;

/// The approach phase, built.
pub struct Approach<const N: usize> {
    /// The guarded move into the surface.
    pub law: Box<dyn LoopController<N>>,
    /// Contact when the measured force along the force axis exceeds this, N.
    pub threshold: f64,
    /// The move's whole travel, m.
    pub max_distance: f64,
    /// How long the travel takes, s.
    pub travel_time: f64,
    /// The force blend's length at the switch, s.
    pub ramp: f64,
}

/// The lift-off phase, built.
pub struct LiftOff<const N: usize> {
    /// The guarded move away from the surface.
    pub law: Box<dyn LoopController<N>>,
    /// When it starts (the unloading first), s of run time.
    pub start: f64,
    /// How long the unloading takes, s.
    pub unload: f64,
}

/// The phases of a task, built.
pub struct TaskPlan<const N: usize> {
    /// Make contact first.
    pub approach: Option<Approach<N>>,
    /// Leave the surface at the end.
    pub lift_off: Option<LiftOff<N>>,
}

/// The phase the task is in.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Stage {
    /// The guarded move towards the surface, since `since` (s).
    Approach {
        /// Run time it began, s.
        since: f64,
    },
    /// The control law, since `since` (s): the reference's time is `t − since`.
    Contact {
        /// Run time it began, s.
        since: f64,
    },
    /// The law with its desired force falling to zero, since `since`; the
    /// contact began at `contact`.
    Unload {
        /// Run time it began, s.
        since: f64,
        /// Run time the contact began, s.
        contact: f64,
    },
    /// The guarded move away, since `since`, the reference held at `t_ref`.
    LiftOff {
        /// Run time it began, s.
        since: f64,
        /// The reference's time it holds, s.
        t_ref: f64,
    },
}

impl Stage {
    /// The phase's name on `/task`.
    pub fn name(self) -> &'static str {
        match self {
            Stage::Approach { .. } => "approach",
            Stage::Contact { .. } => "contact",
            Stage::Unload { .. } => "unload",
            Stage::LiftOff { .. } => "lift_off",
        }
    }

    /// The reference's time at run time `t`, and whether the desired force
    /// is the reference's (else zero: approach and lift-off push nothing).
    pub fn reference_time(self, t: f64) -> (f64, bool) {
        match self {
            Stage::Approach { .. } => (0.0, false),
            Stage::Contact { since } => (t - since, true),
            Stage::Unload { contact, .. } => (t - contact, true),
            Stage::LiftOff { t_ref, .. } => (t_ref, false),
        }
    }
}

/// The figures of the switch into contact.
#[derive(Debug, Clone, Default)]
pub struct Landing {
    /// Run time of the switch, s.
    pub at: Option<f64>,
    /// Largest normal force within the impact window after the switch, N.
    pub impact: f64,
    /// The last time the force was outside the settling band, s (`None`: never).
    pub last_outside: Option<f64>,
    /// The last time scored (the end of the contact phase so far), s.
    pub last: f64,
}

/// The settling band: within this fraction of the desired force (or this
/// many newtons, whichever is larger) the force has settled.
pub const SETTLING_BAND: f64 = 0.05;
/// The smallest settling band, N.
pub const SETTLING_BAND_MIN: f64 = 0.5;
/// The impact window after the switch, s: the first bounce of a stiff
/// contact (a few ms), before the blended reference has risen much.
pub const IMPACT_WINDOW: f64 = 0.05;

impl Landing {
    /// Scores one contact-phase sample at run time `t`: normal force `f_n`,
    /// desired `f_d`.
    pub fn push(&mut self, t: f64, f_n: f64, f_d: f64) {
        let Some(at) = self.at else { return };
        if t - at <= IMPACT_WINDOW {
            self.impact = self.impact.max(f_n);
        }
        let band = (SETTLING_BAND * f_d.abs()).max(SETTLING_BAND_MIN);
        if !((f_n - f_d).abs() <= band) {
            self.last_outside = Some(t);
        }
        self.last = t;
    }

    /// The figures as metrics keys: `contact_at_s`, `impact_force_max`,
    /// `settling_time_s` (when the force settled before the contact phase
    /// ended) and `settled` (1 or 0).
    pub fn report(&self, dt: f64, extra: &mut BTreeMap<String, f64>) {
        let Some(at) = self.at else {
            extra.insert("settled".into(), 0.0);
            return;
        };
        extra.insert("contact_at_s".into(), at);
        extra.insert("impact_force_max".into(), self.impact);
        // settled: inside the band from some time on, for at least 0.1 s before the end
        let settled_from = self.last_outside.map_or(at, |t| t + dt);
        let settled = self.last - settled_from >= 0.1 - 1e-9;
        extra.insert("settled".into(), if settled { 1.0 } else { 0.0 });
        if settled {
            extra.insert("settling_time_s".into(), settled_from - at);
        }
    }
}
