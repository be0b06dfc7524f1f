//! Force-sensor model: bias, seeded Gaussian noise, then a low-pass filter
//! (what the controller sees).

use forcectl_core::filter::{Filter, FilterState};
use nalgebra::SVector;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};

/// A force sensor over `N` task axes.
#[derive(Debug, Clone)]
pub struct ForceSensor<const N: usize> {
    noise: [Option<Normal<f64>>; N],
    bias: SVector<f64, N>,
    filter: Filter<f64>,
    filter_state: [FilterState<f64>; N],
    rng: ChaCha8Rng,
}

/// A standard deviation was negative or not finite.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
#[error("sensor noise standard deviation must be a finite number >= 0, got {0}")]
pub struct BadNoise(pub f64);

impl<const N: usize> ForceSensor<N> {
    /// A sensor with per-axis noise standard deviation `noise_std` (N),
    /// constant `bias` (N), a `filter` and the noise `seed`.
    pub fn new(
        noise_std: SVector<f64, N>,
        bias: SVector<f64, N>,
        filter: Filter<f64>,
        seed: u64,
    ) -> Result<Self, BadNoise> {
        let mut noise = [None; N];
        for (slot, &s) in noise.iter_mut().zip(noise_std.iter()) {
            if !(s.is_finite() && s >= 0.0) {
                return Err(BadNoise(s));
            }
            if s > 0.0 {
                *slot = Some(Normal::new(0.0, s).map_err(|_| BadNoise(s))?);
            }
        }
        Ok(Self {
            noise,
            bias,
            filter,
            filter_state: [FilterState::default(); N],
            rng: ChaCha8Rng::seed_from_u64(seed),
        })
    }

    /// An ideal sensor: no noise, bias or filter.
    pub fn ideal() -> Self {
        Self {
            noise: [None; N],
            bias: SVector::zeros(),
            filter: Filter::None,
            filter_state: [FilterState::default(); N],
            rng: ChaCha8Rng::seed_from_u64(0),
        }
    }

    /// Samples the sensor once: `true_force + bias + noise`, filtered.
    pub fn sample(&mut self, true_force: &SVector<f64, N>) -> SVector<f64, N> {
        let mut out = SVector::zeros();
        for i in 0..N {
            let noise = match &self.noise[i] {
                Some(d) => d.sample(&mut self.rng),
                None => 0.0,
            };
            let raw = true_force[i] + self.bias[i] + noise;
            out[i] = self.filter.update(&mut self.filter_state[i], raw);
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
        for _ in 0..n {
            let x = a.sample(&f);
            assert_eq!(x, b.sample(&f));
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
