//! A planar contact surface in the arm's plane, with its contact law and
//! time-varying stiffness and location.

use nalgebra::Vector2;

use crate::contact::{Friction, FrictionStep, NormalLaw};
use crate::profile::Profile;

/// A straight surface through two points; material on the side the normal
/// points to.
#[derive(Debug, Clone, PartialEq)]
pub struct Line {
    /// A point on the surface at `offset = 0`, m.
    pub origin: Vector2<f64>,
    /// Unit normal pointing into the material.
    pub normal: Vector2<f64>,
    /// Unit tangent (the sliding direction), `normal` turned by −90°.
    pub tangent: Vector2<f64>,
}

impl Line {
    /// The line through `a` and `b`, with the material on the side of
    /// `inward` (a direction, need not be unit or exactly normal). `None` if
    /// `a == b` or `inward` is parallel to the line.
    pub fn through(a: Vector2<f64>, b: Vector2<f64>, inward: Vector2<f64>) -> Option<Self> {
        let d = b - a;
        let len = d.norm();
        if !(len > 0.0) {
            return None;
        }
        let tangent = d / len;
        let mut normal = Vector2::new(tangent.y, -tangent.x);
        let side = normal.dot(&inward);
        if side.abs() < 1e-12 {
            return None;
        }
        if side < 0.0 {
            normal = -normal;
        }
        let tangent = Vector2::new(-normal.y, normal.x);
        Some(Self {
            origin: a,
            normal,
            tangent,
        })
    }
}

/// Environment configuration: surface, contact law, stiffness and location
/// profiles, friction.
#[derive(Debug, Clone, PartialEq)]
pub struct ContactSpec {
    /// The normal-force law.
    pub law: NormalLaw,
    /// Stiffness `k_e(t)`, N/m.
    pub stiffness: Profile,
    /// Friction along the surface.
    pub friction: Friction,
}

/// A surface with its contact behaviour.
#[derive(Debug, Clone, PartialEq)]
pub struct Environment {
    /// Geometry at `t = 0`.
    pub line: Line,
    /// Displacement of the surface along its normal over time, m (positive:
    /// into the material, i.e. the surface recedes from the tool).
    pub offset: Profile,
    /// Contact law and friction.
    pub contact: ContactSpec,
}

/// The contact state at one instant.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ContactState {
    /// Penetration depth `δ`, m (negative: distance to the surface).
    pub penetration: f64,
    /// Normal force `f_n >= 0`, N.
    pub normal_force: f64,
    /// Tangential (friction) force, N, along the surface tangent.
    pub tangential_force: f64,
    /// Sliding velocity along the tangent, m/s.
    pub sliding_velocity: f64,
    /// Stiffness in force, N/m.
    pub stiffness: f64,
    /// Force the tool exerts on the environment, task frame, N.
    pub force: Vector2<f64>,
    /// Its normal part, `f_n` along the surface normal, N.
    pub normal_part: Vector2<f64>,
    /// The friction bristle's elastic force, N, along the tangent (the
    /// stiction state; zero for the regularised law).
    pub stiction: f64,
    /// The tool's coordinate along the tangent, m.
    pub tangent_position: f64,
}

/// What [`Environment::at`] gives: its time-varying parts at one instant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EnvironmentAt {
    /// The surface's offset along its normal, m.
    pub offset: f64,
    /// Its rate, m/s.
    pub offset_rate: f64,
    /// The contact stiffness before any fault's factor, N/m.
    pub stiffness: f64,
}

impl Environment {
    /// The contact at tool position `p` and velocity `v`, time `t`.
    pub fn contact(&self, t: f64, p: &Vector2<f64>, v: &Vector2<f64>) -> ContactState {
        self.contact_scaled(t, p, v, 1.0)
    }

    /// [`contact`](Self::contact) with the stiffness multiplied by `factor`
    /// (an injected stiffness jump).
    pub fn contact_scaled(
        &self,
        t: f64,
        p: &Vector2<f64>,
        v: &Vector2<f64>,
        factor: f64,
    ) -> ContactState {
        self.contact_within(t, p, v, factor, &FrictionStep::default())
    }

    /// [`contact_scaled`](Self::contact_scaled) within a world's
    /// integration sub-step: the friction's stiction state, anchor and
    /// gains from `step` (see [`crate::contact::Friction::tangential`]).
    pub fn contact_within(
        &self,
        t: f64,
        p: &Vector2<f64>,
        v: &Vector2<f64>,
        factor: f64,
        step: &FrictionStep<1>,
    ) -> ContactState {
        self.contact_within_at(&self.at(t), p, v, factor, step)
    }

    /// The environment's time-varying parts at time `t`: the surface's
    /// offset and its rate (a central difference over ±1 µs), the stiffness.
    pub fn at(&self, t: f64) -> EnvironmentAt {
        let h = 1e-6;
        EnvironmentAt {
            offset: self.offset.eval(t),
            offset_rate: (self.offset.eval(t + h) - self.offset.eval(t - h)) / (2.0 * h),
            stiffness: self.contact.stiffness.eval(t),
        }
    }

    /// [`contact_within`](Self::contact_within) at an instant whose
    /// time-varying parts [`at`](Self::at) gave (a world's sub-step shares
    /// them between the evaluations at one time): the same operations.
    pub fn contact_within_at(
        &self,
        at: &EnvironmentAt,
        p: &Vector2<f64>,
        v: &Vector2<f64>,
        factor: f64,
        step: &FrictionStep<1>,
    ) -> ContactState {
        let n = self.line.normal;
        let penetration = (p - self.line.origin).dot(&n) - at.offset;
        let penetration_rate = v.dot(&n) - at.offset_rate;
        let k_e = (at.stiffness * factor).max(0.0);
        let f_n = self.contact.law.force(k_e, penetration, penetration_rate);
        let sliding = v.dot(&self.line.tangent);
        let along = (p - self.line.origin).dot(&self.line.tangent);
        let point = nalgebra::Vector1::new(along);
        let f = self.contact.friction.tangential(
            f_n,
            step,
            &step.slip(&point),
            &nalgebra::Vector1::new(sliding),
        );
        let f_t = f.force[0];
        ContactState {
            penetration,
            normal_force: f_n,
            tangential_force: f_t,
            sliding_velocity: sliding,
            stiffness: k_e,
            force: n * f_n + self.line.tangent * f_t,
            normal_part: n * f_n,
            stiction: f.elastic[0],
            tangent_position: along,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn inclined_wall_penetration() {
        // [BaptistaPredictive]'s wall: from (0.5, −0.2) to (0.512, −0.6), material at +x
        let line = Line::through(
            Vector2::new(0.5, -0.2),
            Vector2::new(0.512, -0.6),
            Vector2::new(1.0, 0.0),
        )
        .unwrap();
        assert!(line.normal.x > 0.99);
        let env = Environment {
            line,
            offset: Profile::Constant(0.0),
            contact: ContactSpec {
                law: NormalLaw::MarhefkaOrin { rho: 45.0 },
                stiffness: Profile::Constant(1000.0),
                friction: Friction::default(),
            },
        };
        // half-way down the wall is at x = 0.506: a tool at 0.506 just touches
        let c = env.contact(0.0, &Vector2::new(0.506, -0.4), &Vector2::zeros());
        assert!(c.penetration.abs() < 1e-12);
        let c = env.contact(0.0, &Vector2::new(0.516, -0.4), &Vector2::zeros());
        assert!((c.penetration - 0.01 * line_cos()).abs() < 1e-12);
        assert!(c.normal_force > 0.0 && c.force.x > 0.0);
    }

    fn line_cos() -> f64 {
        // cos of the wall's tilt: 0.4/sqrt(0.4² + 0.012²)
        0.4 / (0.4f64.powi(2) + 0.012f64.powi(2)).sqrt()
    }
}
