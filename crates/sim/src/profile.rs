//! Piecewise time profiles: `k_e(t)` of [BaptistaPredictive] eq. (29), a moving wall.

/// One piece of a [`Profile`]. Time `t` is the simulation time in seconds.
#[derive(Debug, Clone, PartialEq)]
pub enum Piece {
    /// `value`.
    Constant {
        /// The constant value.
        value: f64,
    },
    /// `offset + amplitude·sin(omega·t + phase)` (omega in rad/s).
    Sine {
        /// Mean value.
        offset: f64,
        /// Amplitude.
        amplitude: f64,
        /// Angular frequency, rad/s.
        omega: f64,
        /// Phase, rad.
        phase: f64,
    },
    /// `offset + amplitude·sin(exp(rate·t))`: a sine whose phase grows
    /// exponentially, [MarquesFuzzyAdaptive]'s wall `x_e(t)` and stiffness `k_e(t)`.
    SineExp {
        /// Mean value.
        offset: f64,
        /// Amplitude.
        amplitude: f64,
        /// Growth rate of the phase, 1/s.
        rate: f64,
    },
    /// `scale·exp(−rate·(t − t0))`.
    Exp {
        /// Value at `t0`.
        scale: f64,
        /// Decay rate, 1/s.
        rate: f64,
        /// Reference time, s.
        t0: f64,
    },
    /// Linear from `from` at `t0` to `to` at `t1`, constant outside.
    Ramp {
        /// Value at and before `t0`.
        from: f64,
        /// Value at and after `t1`.
        to: f64,
        /// Start time, s.
        t0: f64,
        /// End time, s.
        t1: f64,
    },
}

impl Piece {
    /// The value at time `t`.
    pub fn eval(&self, t: f64) -> f64 {
        match *self {
            Piece::Constant { value } => value,
            Piece::Sine {
                offset,
                amplitude,
                omega,
                phase,
            } => offset + amplitude * (omega * t + phase).sin(),
            Piece::SineExp {
                offset,
                amplitude,
                rate,
            } => offset + amplitude * (rate * t).exp().sin(),
            Piece::Exp { scale, rate, t0 } => scale * (-rate * (t - t0)).exp(),
            Piece::Ramp { from, to, t0, t1 } => {
                if t <= t0 || t1 <= t0 {
                    if t >= t1 {
                        to
                    } else {
                        from
                    }
                } else if t >= t1 {
                    to
                } else {
                    from + (to - from) * (t - t0) / (t1 - t0)
                }
            }
        }
    }
}

/// A time profile: pieces in order, each valid up to its `until` time
/// (exclusive); the last piece holds for ever.
#[derive(Debug, Clone, PartialEq)]
pub struct Segment {
    /// End of this piece's interval, s (omit on the last piece).
    pub until: Option<f64>,
    /// The piece.
    pub piece: Piece,
}

/// A piecewise profile of time.
#[derive(Debug, Clone, PartialEq)]
pub enum Profile {
    /// A constant.
    Constant(f64),
    /// Pieces, each up to its `until`.
    Piecewise(Vec<Segment>),
}

impl Profile {
    /// The value at time `t`.
    pub fn eval(&self, t: f64) -> f64 {
        match self {
            Profile::Constant(v) => *v,
            Profile::Piecewise(segments) => {
                for s in segments {
                    match s.until {
                        Some(until) if t >= until => continue,
                        _ => return s.piece.eval(t),
                    }
                }
                segments.last().map_or(0.0, |s| s.piece.eval(t))
            }
        }
    }

    /// [BaptistaPredictive], eq. (29) with the amplitude of the sine as printed (1 N/m):
    /// `k_e = 1000 + sin(πt/2)` for `t < 2`, `1000·exp(−0.25(t − 2))` after.
    pub fn baptista_stiffness() -> Self {
        Profile::Piecewise(vec![
            Segment {
                until: Some(2.0),
                piece: Piece::Sine {
                    offset: 1000.0,
                    amplitude: 1.0,
                    omega: std::f64::consts::FRAC_PI_2,
                    phase: 0.0,
                },
            },
            Segment {
                until: None,
                piece: Piece::Exp {
                    scale: 1000.0,
                    rate: 0.25,
                    t0: 2.0,
                },
            },
        ])
    }

    /// The smallest value over `[t0, t1]`, sampled every `dt` (for validation
    /// of, e.g., a stiffness that must stay positive).
    pub fn min_over(&self, t0: f64, t1: f64, dt: f64) -> f64 {
        let n = ((t1 - t0) / dt).ceil().max(0.0) as usize;
        (0..=n)
            .map(|i| self.eval((t0 + i as f64 * dt).min(t1)))
            .fold(f64::INFINITY, f64::min)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn eq29_values() {
        let k = Profile::baptista_stiffness();
        assert_eq!(k.eval(0.0), 1000.0);
        assert!((k.eval(1.0) - 1001.0).abs() < 1e-12);
        assert!((k.eval(2.0) - 1000.0).abs() < 1e-12);
        assert!((k.eval(3.0) - 1000.0 * (-0.25f64).exp()).abs() < 1e-9);
        // continuous at the switch
        assert!((k.eval(2.0 - 1e-9) - k.eval(2.0)).abs() < 1e-6);
    }

    #[test]
    fn ramp() {
        let p = Piece::Ramp {
            from: 0.5,
            to: 0.512,
            t0: 0.0,
            t1: 3.0,
        };
        assert_eq!(p.eval(-1.0), 0.5);
        assert!((p.eval(1.5) - 0.506).abs() < 1e-12);
        assert_eq!(p.eval(4.0), 0.512);
    }
}
