//! Reference trajectories: desired force and desired position over time,
//! and the references the control laws take from them.

use forcectl_core::controller::TaskReference;
use nalgebra::{Matrix3, SVector, Vector3};

/// The desired force and motion at one instant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Setpoint {
    /// Desired normal force `f_d`, N.
    pub f_d: f64,
    /// Desired tool position `x_d`, m, base frame (`z = 0` for planar arms).
    pub x_d: Vector3<f64>,
    /// Desired tool velocity `ẋ_d`, m/s, base frame.
    pub xd_d: Vector3<f64>,
    /// The force reference is changing (a transition), not constant.
    pub force_transition: bool,
}

/// Quintic smoothstep `s(τ) = 10τ³ − 15τ⁴ + 6τ⁵` on `[0, 1]` and its
/// derivative `ds/dτ`.
pub fn smoothstep5(tau: f64) -> (f64, f64) {
    let t = tau.clamp(0.0, 1.0);
    let s = t * t * t * (10.0 + t * (-15.0 + 6.0 * t));
    let ds = 30.0 * t * t * (1.0 - t) * (1.0 - t);
    (s, ds)
}

/// Desired force profiles.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ForceRef {
    /// A constant force, N.
    Constant(f64),
    /// A quintic smooth step from `from` to `to` over `[start, start + rise]`.
    SmoothStep {
        /// Initial force, N.
        from: f64,
        /// Final force, N.
        to: f64,
        /// Start, s.
        start: f64,
        /// Rise time, s (> 0).
        rise: f64,
    },
}

impl ForceRef {
    /// `f_d(t)` and whether `t` lies in a transition.
    pub fn sample(&self, t: f64) -> (f64, bool) {
        match *self {
            ForceRef::Constant(v) => (v, false),
            ForceRef::SmoothStep {
                from,
                to,
                start,
                rise,
            } => {
                let tau = (t - start) / rise;
                let (s, _) = smoothstep5(tau);
                (from + (to - from) * s, (0.0..1.0).contains(&tau))
            }
        }
    }
}

/// A target path as a tracker reads it: samples of the path at `rate`,
/// each seen `delay` seconds late and held until the next.
#[derive(Debug, Clone, PartialEq)]
pub struct Tracked {
    /// The target path: times (increasing, s) and points (m, base frame),
    /// linear between them, held outside.
    pub path: Vec<(f64, Vector3<f64>)>,
    /// The tracker's sample rate, Hz (> 0).
    pub rate: f64,
    /// The tracker's delay, s (>= 0).
    pub delay: f64,
}

impl Tracked {
    /// The path itself at `t` (linear between samples).
    pub fn truth(&self, t: f64) -> Vector3<f64> {
        let p = &self.path;
        let Some(first) = p.first() else {
            return Vector3::zeros();
        };
        if t <= first.0 {
            return first.1;
        }
        let k = p.partition_point(|s| s.0 <= t);
        if k >= p.len() {
            return p[p.len() - 1].1;
        }
        let (t0, a) = p[k - 1];
        let (t1, b) = p[k];
        a + (b - a) * ((t - t0) / (t1 - t0))
    }

    /// What the tracker reports at `t`: the path at the last sample instant
    /// at or before `t − delay`.
    pub fn read(&self, t: f64) -> Vector3<f64> {
        let period = 1.0 / self.rate;
        let seen = t - self.delay;
        // a sample instant k·period; the 1e-9 keeps exact instants on their own sample
        let k = (seen / period + 1e-9).floor();
        self.truth((k * period).max(self.path.first().map_or(0.0, |s| s.0)))
    }
}

/// Desired position profiles (base frame; planar arms leave `z = 0`).
#[derive(Debug, Clone, PartialEq)]
pub enum PositionRef {
    /// Hold a point, m.
    Constant(Vector3<f64>),
    /// Straight line from `from` to `to` with a quintic time law.
    Quintic {
        /// Start point, m.
        from: Vector3<f64>,
        /// End point, m.
        to: Vector3<f64>,
        /// Start time, s.
        start: f64,
        /// Duration, s (> 0).
        duration: f64,
    },
    /// A tracked target (its velocity is not measured: `ẋ_d = 0`).
    Tracked(std::sync::Arc<Tracked>),
    /// Through `at` at `t0`, at a constant `velocity` (a caller's reference
    /// of one period, continued).
    Linear {
        /// The position at `t0`, m.
        at: Vector3<f64>,
        /// The velocity, m/s.
        velocity: Vector3<f64>,
        /// The time of `at`, s.
        t0: f64,
    },
}

impl PositionRef {
    /// `(x_d(t), ẋ_d(t))`.
    pub fn sample(&self, t: f64) -> (Vector3<f64>, Vector3<f64>) {
        match *self {
            PositionRef::Constant(p) => (p, Vector3::zeros()),
            PositionRef::Tracked(ref tr) => (tr.read(t), Vector3::zeros()),
            PositionRef::Linear { at, velocity, t0 } => (at + velocity * (t - t0), velocity),
            PositionRef::Quintic {
                from,
                to,
                start,
                duration,
            } => {
                let (s, ds) = smoothstep5((t - start) / duration);
                let d = to - from;
                (from + d * s, d * (ds / duration))
            }
        }
    }

    /// Points along the path (for reachability checks).
    pub fn path_points(&self, n: usize) -> Vec<Vector3<f64>> {
        match *self {
            PositionRef::Constant(p) | PositionRef::Linear { at: p, .. } => vec![p],
            PositionRef::Quintic { from, to, .. } => (0..=n)
                .map(|i| from + (to - from) * (i as f64 / n as f64))
                .collect(),
            PositionRef::Tracked(ref tr) => tr.path.iter().map(|s| s.1).collect(),
        }
    }
}

/// Force and position references together, with the task frame the
/// controller works in.
#[derive(Debug, Clone, PartialEq)]
pub struct Trajectory {
    /// `f_d(t)`.
    pub force: ForceRef,
    /// `x_d(t)`, base frame.
    pub position: PositionRef,
    /// Coordinates of the position (2: planar arm, 3: chain).
    pub dims: usize,
    /// The task frame in the base frame (identity for planar arms).
    pub frame: Matrix3<f64>,
    /// A blend of the force reference from another force (a task's switch
    /// into contact), `None`: the profile as given.
    pub blend: Option<Blend>,
    /// The desired force unloaded to zero from a time on (a task's
    /// lift-off), `None`: never.
    pub unload: Option<Unload>,
}

/// The desired force scaled by `1 − s((t − start)/length)` from `start`
/// on (a quintic smooth step to zero, zero after).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Unload {
    /// When the unloading starts, s (the reference's time).
    pub start: f64,
    /// How long it takes, s (> 0).
    pub length: f64,
}

/// The desired force blended from `from` into the profile over `[0, ramp]`:
/// the offset from the profile's start decays with a quintic smooth step,
/// `f_d'(t) = f_d(t) + (from − f_d(0))·(1 − s(t/ramp))`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Blend {
    /// The force blended from, N.
    pub from: f64,
    /// The blend's length, s (> 0).
    pub ramp: f64,
}

impl Trajectory {
    /// A base-frame point or velocity in the `N` task coordinates: the
    /// first `dims` are `R_fᵀ·p` (translation), the rest (orientation) zero.
    pub fn task<const N: usize>(&self, p: &Vector3<f64>) -> SVector<f64, N> {
        let t = self.frame.transpose() * p;
        SVector::from_fn(|i, _| if i < self.dims.min(3) { t[i] } else { 0.0 })
    }

    /// `(x_d, ẋ_d)` in task coordinates.
    pub fn task_sample<const N: usize>(&self, s: &Setpoint) -> (SVector<f64, N>, SVector<f64, N>) {
        (self.task(&s.x_d), self.task(&s.xd_d))
    }

    /// [`TaskReference`] at time `t`: `f_d`, and `x_d`, `ẋ_d` in task coordinates.
    pub fn task_reference<const N: usize>(&self, t: f64) -> TaskReference<f64, N> {
        let s = self.sample(t);
        let (x_d, xd_d) = self.task_sample::<N>(&s);
        TaskReference {
            f_d: s.f_d,
            x_d,
            xd_d,
        }
    }

    /// The reference at time `t`.
    pub fn sample(&self, t: f64) -> Setpoint {
        let (mut f_d, mut force_transition) = self.force.sample(t);
        if let Some(b) = self.blend.filter(|b| t < b.ramp) {
            // the offset at the switch decays: a constant reference is reached
            // by a smooth step from `from`, a rising one is not pulled down first
            let (s, _) = smoothstep5(t / b.ramp);
            let (at_start, _) = self.force.sample(0.0);
            f_d += (b.from - at_start) * (1.0 - s);
            force_transition = true;
        }
        if let Some(u) = self.unload.filter(|u| t >= u.start) {
            let (s, _) = smoothstep5((t - u.start) / u.length);
            f_d *= 1.0 - s;
            force_transition = s < 1.0;
        }
        let (x_d, xd_d) = self.position.sample(t);
        Setpoint {
            f_d,
            x_d,
            xd_d,
            force_transition,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_tracker_samples_late_and_holds() {
        let tr = Tracked {
            path: vec![(0.0, Vector3::zeros()), (1.0, Vector3::new(0.01, 0.0, 0.0))],
            rate: 20.0,
            delay: 0.1,
        };
        // at t = 0.53: seen at 0.43, the sample of 0.40 → 4 mm
        assert!((tr.read(0.53).x - 0.004).abs() < 1e-12);
        assert!((tr.read(0.5).x - 0.004).abs() < 1e-12);
        assert!((tr.truth(0.5).x - 0.005).abs() < 1e-12);
        assert_eq!(tr.read(0.05), Vector3::zeros());
        assert!((tr.read(5.0).x - 0.01).abs() < 1e-15);
    }

    #[test]
    fn smoothstep_ends_and_midpoint() {
        assert_eq!(smoothstep5(0.0), (0.0, 0.0));
        assert_eq!(smoothstep5(1.0), (1.0, 0.0));
        let (s, ds) = smoothstep5(0.5);
        assert!((s - 0.5).abs() < 1e-15 && (ds - 1.875).abs() < 1e-12);
    }

    #[test]
    fn quintic_velocity_is_derivative() {
        let p = PositionRef::Quintic {
            from: Vector3::new(0.5, -0.2, 0.0),
            to: Vector3::new(0.5, -0.6, 0.0),
            start: 0.0,
            duration: 3.0,
        };
        let h = 1e-6;
        let t = 1.1;
        let num = (p.sample(t + h).0 - p.sample(t - h).0) / (2.0 * h);
        assert!((num - p.sample(t).1).norm() < 1e-8);
        assert_eq!(p.sample(5.0).0, Vector3::new(0.5, -0.6, 0.0));
    }
}
