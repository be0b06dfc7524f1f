//! A sampled sensor: noise, bias, quantisation, sample rate, delay (what
//! stands between a true wrench and the number a controller reads; the
//! calibration map, tool gravity and tare are `forcectl_core::ft`).

use std::collections::VecDeque;

use nalgebra::SVector;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};

/// Invalid sensor parameters; each names the field.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum SensorError {
    /// Must be finite and >= 0.
    #[error("sensor `{0}` must be a finite number >= 0")]
    Negative(&'static str),
    /// Must be finite and > 0.
    #[error("sensor `{0}` must be a finite number > 0")]
    NotPositive(&'static str),
}

/// Parameters of a sampled sensor over `N` channels.
#[derive(Debug, Clone, PartialEq)]
pub struct SampledParams<const N: usize> {
    /// Gaussian noise standard deviation per channel (unit of the channel).
    pub noise_std: SVector<f64, N>,
    /// Constant bias per channel.
    pub bias: SVector<f64, N>,
    /// Quantisation step (1 LSB) per channel; 0 for none.
    pub resolution: SVector<f64, N>,
    /// Sample rate, Hz (`+∞`: a new sample at every read).
    pub rate: f64,
    /// Transport delay, s (a multiple of the sample period is exact; other
    /// delays round up to the next sample).
    pub delay: f64,
    /// Noise seed.
    pub seed: u64,
}

impl<const N: usize> Default for SampledParams<N> {
    fn default() -> Self {
        Self {
            noise_std: SVector::zeros(),
            bias: SVector::zeros(),
            resolution: SVector::zeros(),
            rate: f64::INFINITY,
            delay: 0.0,
            seed: 0,
        }
    }
}

/// A sampled sensor: at each sample instant `k/rate` it takes
/// `quantise(x + bias + noise)`; a read at time `t` returns the newest
/// sample taken at or before `t − delay` (zero-order hold).
#[derive(Debug, Clone)]
pub struct SampledSensor<const N: usize> {
    p: SampledParams<N>,
    noise: [Option<Normal<f64>>; N],
    rng: ChaCha8Rng,
    /// (sample time, value), oldest first.
    queue: VecDeque<(f64, SVector<f64, N>)>,
    held: SVector<f64, N>,
    next_sample: f64,
}

impl<const N: usize> SampledSensor<N> {
    /// A validated sensor.
    pub fn new(p: SampledParams<N>) -> Result<Self, SensorError> {
        let mut noise = [None; N];
        for (slot, &s) in noise.iter_mut().zip(p.noise_std.iter()) {
            if !(s.is_finite() && s >= 0.0) {
                return Err(SensorError::Negative("noise_std"));
            }
            if s > 0.0 {
                *slot = Normal::new(0.0, s).ok();
            }
        }
        if !p.bias.iter().all(|b| b.is_finite()) {
            return Err(SensorError::Negative("bias"));
        }
        if !p.resolution.iter().all(|r| r.is_finite() && *r >= 0.0) {
            return Err(SensorError::Negative("resolution"));
        }
        if !(p.rate > 0.0) {
            return Err(SensorError::NotPositive("rate"));
        }
        if !(p.delay.is_finite() && p.delay >= 0.0) {
            return Err(SensorError::Negative("delay"));
        }
        Ok(Self {
            rng: ChaCha8Rng::seed_from_u64(p.seed),
            p,
            noise,
            queue: VecDeque::new(),
            held: SVector::zeros(),
            next_sample: 0.0,
        })
    }

    fn take(&mut self, x: &SVector<f64, N>) -> SVector<f64, N> {
        let mut y = x + self.p.bias;
        for i in 0..N {
            if let Some(d) = &self.noise[i] {
                y[i] += d.sample(&mut self.rng);
            }
            let q = self.p.resolution[i];
            if q > 0.0 {
                y[i] = (y[i] / q).round() * q;
            }
        }
        y
    }

    /// Reads the sensor at time `t` (non-decreasing between calls) when the
    /// true value is `x` (taken as constant since the previous read).
    pub fn read(&mut self, t: f64, x: &SVector<f64, N>) -> SVector<f64, N> {
        if self.p.rate.is_infinite() {
            let y = self.take(x);
            self.queue.push_back((t, y));
        } else {
            let period = 1.0 / self.p.rate;
            while self.next_sample <= t + 1e-12 * period {
                let y = self.take(x);
                self.queue.push_back((self.next_sample, y));
                self.next_sample += period;
            }
        }
        let horizon = t - self.p.delay + 1e-12;
        while let Some(&(ts, y)) = self.queue.front() {
            if ts <= horizon {
                self.held = y;
                self.queue.pop_front();
            } else {
                break;
            }
        }
        self.held
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Vector1;

    #[test]
    fn rate_delay_and_quantisation() {
        let p = SampledParams::<1> {
            resolution: Vector1::new(0.5),
            rate: 100.0,
            delay: 0.02,
            ..Default::default()
        };
        let mut s = SampledSensor::new(p).unwrap();
        // a ramp x = t·100 read at 1 kHz: samples at 10 ms, seen 20 ms later
        let mut last = 0.0;
        for k in 0..=100 {
            let t = k as f64 * 1e-3;
            let y = s.read(t, &Vector1::new(t * 100.0))[0];
            if k == 50 {
                // newest sample at or before 0.03 s is the one at 0.03 s: x = 3.0
                assert!((y - 3.0).abs() < 1e-12, "{y}");
            }
            assert!(y >= last);
            assert!((y / 0.5 - (y / 0.5).round()).abs() < 1e-12);
            last = y;
        }
        assert!(SampledSensor::new(SampledParams::<1> {
            rate: 0.0,
            ..Default::default()
        })
        .is_err());
        assert!(SampledSensor::new(SampledParams::<1> {
            delay: -1.0,
            ..Default::default()
        })
        .is_err());
    }

    #[test]
    fn noise_and_bias_statistics() {
        let p = SampledParams::<1> {
            noise_std: Vector1::new(0.2),
            bias: Vector1::new(1.0),
            ..Default::default()
        };
        let mut s = SampledSensor::new(p).unwrap();
        let n = 20000;
        let (mut m, mut sq) = (0.0, 0.0);
        for k in 0..n {
            let y = s.read(k as f64, &Vector1::new(5.0))[0];
            m += y;
            sq += y * y;
        }
        let mean = m / n as f64;
        let std = (sq / n as f64 - mean * mean).sqrt();
        assert!(
            (mean - 6.0).abs() < 0.01 && (std - 0.2).abs() < 0.01,
            "{mean} {std}"
        );
    }
}
