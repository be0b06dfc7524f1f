//! What stands between a true wrench and the number a controller reads:
//! a sampled sensor (noise, bias, quantisation, sample rate, delay), the
//! strain-gauge calibration map of an F/T sensor (seed 003 eq. 7.11), tool
//! gravity compensation and tare.

use std::collections::VecDeque;

use nalgebra::{Matrix3, Matrix6, SVector, Vector3, Vector6};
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
    /// The calibration matrix cannot be inverted.
    #[error("F/T calibration matrix M_T is singular")]
    Singular,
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

/// The strain-gauge calibration of a 6-axis F/T sensor, seed 003 eq. (7.11):
/// `f_s = M_T·v_c + c_o`, wrench `[F; T]` (N, N·m) from gauge voltages `v_c` (V).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FtCalibration {
    m_t: Matrix6<f64>,
    m_t_inv: Matrix6<f64>,
    c_o: Vector6<f64>,
}

impl FtCalibration {
    /// From the calibration file's matrix `M_T` and compensation vector `c_o`.
    pub fn new(m_t: Matrix6<f64>, c_o: Vector6<f64>) -> Result<Self, SensorError> {
        let m_t_inv = m_t.try_inverse().ok_or(SensorError::Singular)?;
        if !m_t_inv.iter().all(|x| x.is_finite()) {
            return Err(SensorError::Singular);
        }
        Ok(Self { m_t, m_t_inv, c_o })
    }

    /// Eq. (7.11): the wrench of gauge voltages `v`.
    pub fn wrench(&self, v: &Vector6<f64>) -> Vector6<f64> {
        self.m_t * v + self.c_o
    }

    /// The inverse, `v_c = M_T⁻¹·(f_s − c_o)`: the voltages a wrench produces
    /// (what a simulated sensor outputs).
    pub fn voltages(&self, f: &Vector6<f64>) -> Vector6<f64> {
        self.m_t_inv * (f - self.c_o)
    }
}

/// A tool of `mass` (kg) with centre of mass `com` (m, sensor frame) hanging
/// on the sensor; removes its weight from readings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ToolGravity {
    /// Tool mass, kg.
    pub mass: f64,
    /// Centre of mass in the sensor frame, m.
    pub com: Vector3<f64>,
}

impl ToolGravity {
    /// The wrench `[F; T]` the tool's weight puts on the sensor (sensor
    /// frame) when the sensor's orientation in the base frame is `r` and
    /// gravity is `g` (base frame): `F = m·Rᵀg`, `T = c × F`.
    pub fn load(&self, r: &Matrix3<f64>, g: &Vector3<f64>) -> Vector6<f64> {
        let f = r.transpose() * g * self.mass;
        let t = self.com.cross(&f);
        Vector6::new(f.x, f.y, f.z, t.x, t.y, t.z)
    }

    /// `measured − load`: the contact wrench alone.
    pub fn compensate(
        &self,
        measured: &Vector6<f64>,
        r: &Matrix3<f64>,
        g: &Vector3<f64>,
    ) -> Vector6<f64> {
        measured - self.load(r, g)
    }
}

/// Tare: zeroes the sensor at a moment without contact. With a tool model,
/// the tool's weight at tare time is kept out of the offset, so the
/// compensation stays right when the orientation changes afterwards.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Tare {
    offset: Vector6<f64>,
}

impl Tare {
    /// Takes the offset from a reading `measured` without contact (minus
    /// the tool's weight `tool_load` at that moment, zero without a tool model).
    pub fn capture(measured: &Vector6<f64>, tool_load: &Vector6<f64>) -> Self {
        Self {
            offset: measured - tool_load,
        }
    }

    /// The offset removed from each reading.
    pub fn offset(&self) -> Vector6<f64> {
        self.offset
    }

    /// `measured − offset`.
    pub fn apply(&self, measured: &Vector6<f64>) -> Vector6<f64> {
        measured - self.offset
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

    #[test]
    fn calibration_round_trip_and_gravity_tare() {
        let m_t = Matrix6::from_fn(|i, j| {
            if i == j {
                10.0 + i as f64
            } else {
                0.3 * (i as f64 - j as f64)
            }
        });
        let c_o = Vector6::new(0.1, -0.2, 0.3, 0.01, 0.0, -0.02);
        let cal = FtCalibration::new(m_t, c_o).unwrap();
        let f = Vector6::new(1.0, -2.0, 50.0, 0.1, 0.2, -0.3);
        assert!((cal.wrench(&cal.voltages(&f)) - f).amax() < 1e-12);
        assert!(FtCalibration::new(Matrix6::zeros(), c_o).is_err());
        // tool of 0.5 kg, 5 cm below the sensor, sensor pointing down then tilted
        let tool = ToolGravity {
            mass: 0.5,
            com: Vector3::new(0.0, 0.0, 0.05),
        };
        let g = Vector3::new(0.0, 0.0, -9.81);
        let down = forcectl_core::chain::Pose::<f64>::rot_x(std::f64::consts::PI).rot;
        let bias = Vector6::new(0.3, 0.0, -0.1, 0.0, 0.01, 0.0);
        let reading = |r: &Matrix3<f64>, contact: &Vector6<f64>| tool.load(r, &g) + bias + contact;
        let tare = Tare::capture(&reading(&down, &Vector6::zeros()), &tool.load(&down, &g));
        let tilted = forcectl_core::chain::Pose::<f64>::rot_y(0.4).rot * down;
        let contact = Vector6::new(0.0, 0.0, 20.0, 0.0, 0.0, 0.0);
        let got = tool.compensate(&tare.apply(&reading(&tilted, &contact)), &tilted, &g);
        assert!((got - contact).amax() < 1e-12);
        assert!((tool.load(&down, &g)[2] - 0.5 * 9.81).abs() < 1e-12);
    }
}
