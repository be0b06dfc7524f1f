//! Force-sensor model: a sampled sensor (bias, seeded Gaussian noise,
//! quantisation, sample rate, delay; [`crate::sensor_model::SampledSensor`]),
//! then a low-pass filter at the control rate (what the controller sees).

use forcectl_core::filter::{Filter, FilterState};
use nalgebra::SVector;

use crate::sensor_model::{SampledParams, SampledSensor, SensorError};

/// What a simulated force sensor measures of the contact force.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Reading {
    /// The whole force the tool exerts (normal force and friction), base
    /// frame: what a real force/torque sensor gives.
    #[default]
    Wrench,
    /// The normal force alone, along the true surface normal (friction left
    /// out): the `f_n` of the contact law that [BaptistaPredictive]'s
    /// simulation hands its controller (eqs. 3, 7, 18). No real sensor can
    /// do this; it separates what the controller reads from what friction
    /// adds to it.
    Normal,
}

impl Reading {
    /// The force the sensor is exposed to: `total` for [`Wrench`](Self::Wrench),
    /// `normal` for [`Normal`](Self::Normal).
    pub fn select<V>(self, total: V, normal: V) -> V {
        match self {
            Self::Wrench => total,
            Self::Normal => normal,
        }
    }
}

/// A force sensor over `N` task axes.
#[derive(Debug, Clone)]
pub struct ForceSensor<const N: usize> {
    sampled: SampledSensor<N>,
    filter: Filter<f64>,
    filter_state: [FilterState<f64>; N],
    reading: Reading,
}

/// A standard deviation was negative or not finite.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
#[error("sensor noise standard deviation must be a finite number >= 0, got {0}")]
pub struct BadNoise(pub f64);

impl<const N: usize> ForceSensor<N> {
    /// A sensor with per-axis noise standard deviation `noise_std` (N),
    /// constant `bias` (N), a `filter` and the noise `seed`; a new sample at
    /// every read, no quantisation or delay.
    pub fn new(
        noise_std: SVector<f64, N>,
        bias: SVector<f64, N>,
        filter: Filter<f64>,
        seed: u64,
    ) -> Result<Self, BadNoise> {
        if let Some(s) = noise_std.iter().find(|s| !(s.is_finite() && **s >= 0.0)) {
            return Err(BadNoise(*s));
        }
        Self::sampled(
            SampledParams {
                noise_std,
                bias,
                seed,
                ..Default::default()
            },
            filter,
        )
        .map_err(|_| BadNoise(f64::NAN))
    }

    /// A sensor sampled as `params` say (noise, bias, quantisation, rate,
    /// delay), then filtered by `filter` at every read.
    pub fn sampled(params: SampledParams<N>, filter: Filter<f64>) -> Result<Self, SensorError> {
        Ok(Self {
            sampled: SampledSensor::new(params)?,
            filter,
            filter_state: [FilterState::default(); N],
            reading: Reading::Wrench,
        })
    }

    /// Measuring `reading` of the contact force (the whole force by default).
    pub fn with_reading(mut self, reading: Reading) -> Self {
        self.reading = reading;
        self
    }

    /// What this sensor measures of the contact force.
    pub fn reading(&self) -> Reading {
        self.reading
    }

    /// An ideal sensor: no noise, bias or filter.
    pub fn ideal() -> Self {
        Self::sampled(SampledParams::default(), Filter::None)
            .unwrap_or_else(|_| unreachable!("the default parameters are valid"))
    }

    /// Reads the sensor at time `t` (s, non-decreasing) when the true force
    /// is `true_force`: the sampled value (`true_force + bias + noise`,
    /// quantised, as of `t − delay` at the sample rate), filtered.
    pub fn sample_at(&mut self, t: f64, true_force: &SVector<f64, N>) -> SVector<f64, N> {
        let raw = self.sampled.read(t, true_force);
        let mut out = SVector::zeros();
        for i in 0..N {
            out[i] = self.filter.update(&mut self.filter_state[i], raw[i]);
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Vector2;

    #[test]
    fn seeded_noise_is_reproducible_with_the_right_spread() {
        let mk = || {
            ForceSensor::<2>::new(
                Vector2::new(0.5, 0.0),
                Vector2::new(0.0, 1.0),
                Filter::None,
                42,
            )
            .unwrap()
        };
        let (mut a, mut b) = (mk(), mk());
        let f = Vector2::new(10.0, 0.0);
        let mut sum = 0.0;
        let mut sq = 0.0;
        let n = 20000;
        for k in 0..n {
            let t = k as f64 * 1e-3;
            let x = a.sample_at(t, &f);
            assert_eq!(x, b.sample_at(t, &f));
            assert_eq!(x[1], 1.0);
            sum += x[0];
            sq += x[0] * x[0];
        }
        let mean = sum / n as f64;
        let std = (sq / n as f64 - mean * mean).sqrt();
        assert!((mean - 10.0).abs() < 0.02, "{mean}");
        assert!((std - 0.5).abs() < 0.02, "{std}");
        assert!(
            ForceSensor::<2>::new(Vector2::new(-1.0, 0.0), Vector2::zeros(), Filter::None, 0)
                .is_err()
        );
    }
}
