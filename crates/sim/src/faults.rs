//! Fault injection: sensor and environment faults an experiment schedules.
//!
//! A [`FaultInjector`] sits between the plant and the controller. Sensor
//! faults rewrite the measurement the controller sees (the plant's truth is
//! untouched); environment faults are applied to the world through
//! [`EnvironmentFaults`] before each step.

use std::collections::VecDeque;

use forcectl_core::plant::{Measurement, Wrench};

/// What goes wrong.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum FaultKind<const N: usize> {
    /// The measurement stops updating: the sample taken as the dropout
    /// starts is repeated, with its time stamp, to its end.
    SensorDropout,
    /// `magnitude` is added to the sensor's wrench for the duration (a spike when short).
    Spike {
        /// Added wrench, N and N·m, sensor frame.
        magnitude: Wrench<f64>,
    },
    /// Force samples read NaN.
    NanSamples,
    /// A bias is added to the sensor's wrench from the start on, for the duration.
    BiasJump {
        /// Added wrench, N and N·m, sensor frame.
        bias: Wrench<f64>,
    },
    /// The environment stiffness is multiplied by `factor` (sponge to glass).
    StiffnessJump {
        /// Factor on `k_e`.
        factor: f64,
    },
    /// The surface disappears: no contact force.
    WallDisappears,
    /// Measurements arrive `delay` seconds late.
    DelaySpike {
        /// Delay, s.
        delay: f64,
    },
}

/// A fault active over `[start, start + duration)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ScheduledFault<const N: usize> {
    /// The fault.
    pub kind: FaultKind<N>,
    /// Start, s.
    pub start: f64,
    /// Duration, s (infinite: until the end).
    pub duration: f64,
}

impl<const N: usize> ScheduledFault<N> {
    fn active(&self, t: f64) -> bool {
        t >= self.start && t < self.start + self.duration
    }
}

/// Environment faults in force at one instant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EnvironmentFaults {
    /// Factor on the stiffness.
    pub stiffness_factor: f64,
    /// Whether the surface exists.
    pub surface_present: bool,
}

/// Applies scheduled faults.
#[derive(Debug, Clone)]
pub struct FaultInjector<const N: usize> {
    faults: Vec<ScheduledFault<N>>,
    history: VecDeque<Measurement<f64, N>>,
    held: Option<Measurement<f64, N>>,
    max_delay: f64,
}

impl<const N: usize> FaultInjector<N> {
    /// An injector for these faults.
    pub fn new(faults: Vec<ScheduledFault<N>>) -> Self {
        let max_delay = faults
            .iter()
            .filter_map(|f| match f.kind {
                FaultKind::DelaySpike { delay } => Some(delay),
                _ => None,
            })
            .fold(0.0, f64::max);
        Self {
            faults,
            history: VecDeque::new(),
            held: None,
            max_delay,
        }
    }

    /// No faults at all.
    pub fn is_empty(&self) -> bool {
        self.faults.is_empty()
    }

    /// The environment faults at time `t`.
    pub fn environment(&self, t: f64) -> EnvironmentFaults {
        let mut e = EnvironmentFaults {
            stiffness_factor: 1.0,
            surface_present: true,
        };
        for f in self.faults.iter().filter(|f| f.active(t)) {
            match f.kind {
                FaultKind::StiffnessJump { factor } => e.stiffness_factor *= factor,
                FaultKind::WallDisappears => e.surface_present = false,
                _ => {}
            }
        }
        e
    }

    /// The measurement the controller sees at time `t` instead of `m`.
    pub fn measurement(&mut self, t: f64, m: Measurement<f64, N>) -> Measurement<f64, N> {
        if self.max_delay > 0.0 {
            self.history.push_back(m);
            while self
                .history
                .front()
                .is_some_and(|h| h.time < t - self.max_delay - 1e-9)
            {
                self.history.pop_front();
            }
        }
        let mut out = m;
        let mut dropout = false;
        for f in self.faults.iter().filter(|f| f.active(t)) {
            match f.kind {
                FaultKind::DelaySpike { delay } => {
                    let want = t - delay;
                    if let Some(h) = self.history.iter().rev().find(|h| h.time <= want + 1e-9) {
                        out = *h;
                    } else if let Some(h) = self.history.front() {
                        out = *h;
                    }
                }
                FaultKind::SensorDropout => dropout = true,
                _ => {}
            }
        }
        let add = |w: &mut Wrench<f64>, d: &Wrench<f64>| {
            w.force += d.force;
            w.torque += d.torque;
        };
        for f in self.faults.iter().filter(|f| f.active(t)) {
            match f.kind {
                FaultKind::Spike { magnitude } => add(&mut out.wrench, &magnitude),
                FaultKind::BiasJump { bias } => add(&mut out.wrench, &bias),
                FaultKind::NanSamples => out.wrench = Wrench::from_array([f64::NAN; 6]),
                _ => {}
            }
        }
        if dropout {
            return *self.held.get_or_insert(out);
        }
        self.held = None;
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Vector2, Vector3};

    fn m(t: f64) -> Measurement<f64, 2> {
        Measurement {
            time: t,
            q: Vector2::new(t, 0.0),
            qd: Vector2::zeros(),
            wrench: Wrench::from_force(Vector3::new(10.0, 1.0, 0.0)),
        }
    }

    #[test]
    fn each_fault_does_what_it_says() {
        let mut inj = FaultInjector::new(vec![
            ScheduledFault {
                kind: FaultKind::SensorDropout,
                start: 0.010,
                duration: 0.005,
            },
            ScheduledFault {
                kind: FaultKind::Spike {
                    magnitude: Wrench::from_force(Vector3::new(50.0, 0.0, 0.0)),
                },
                start: 0.020,
                duration: 0.001,
            },
            ScheduledFault {
                kind: FaultKind::NanSamples,
                start: 0.030,
                duration: 0.002,
            },
            ScheduledFault {
                kind: FaultKind::DelaySpike { delay: 0.004 },
                start: 0.040,
                duration: 0.005,
            },
            ScheduledFault {
                kind: FaultKind::WallDisappears,
                start: 0.050,
                duration: f64::INFINITY,
            },
        ]);
        for k in 0..60 {
            let t = k as f64 * 1e-3;
            let out = inj.measurement(t, m(t));
            match k {
                10..=14 => assert_eq!(out.time, 0.010, "{k}"),
                20 => assert_eq!(out.wrench.force.x, 60.0),
                30 | 31 => assert!(out.wrench.force.x.is_nan()),
                40..=44 => assert!((out.time - (t - 0.004)).abs() < 1e-12, "{k} {}", out.time),
                _ => assert_eq!(out, m(t), "{k}"),
            }
        }
        assert!(inj.environment(0.049).surface_present);
        assert!(!inj.environment(0.05).surface_present);
    }
}
