//! `[sensor]`: the simulated force sensor.

use forcectl_config::ConfigError;
use forcectl_core::filter::{Butterworth2, Filter, LowPass1};
use forcectl_sim::sensor::{ForceSensor, Reading};
use forcectl_sim::sensor_model::SampledParams;

use crate::context::Ctx;
use crate::schema::{Axes, FilterSpec, SensorReports, SensorSpec};

/// One value per channel, finite (and `>= 0` when `non_negative`).
fn channel_values<const C: usize>(
    cx: &Ctx,
    path: &str,
    a: &Axes,
    channels: &str,
    non_negative: bool,
) -> Result<nalgebra::SVector<f64, C>, ConfigError> {
    let v = cx.axes_checked(path, a, C, channels, |p, x| {
        if non_negative {
            cx.non_negative(p, x)
        } else {
            cx.finite(p, x)
        }
    })?;
    Ok(nalgebra::SVector::from_column_slice(&v))
}

/// A sensor of `C` channels named `channels` (for messages), at control
/// period `dt` (the filter runs at that rate).
pub fn force_sensor<const C: usize>(
    cx: &Ctx,
    s: &SensorSpec,
    dt: f64,
    channels: &str,
) -> Result<ForceSensor<C>, ConfigError> {
    let noise_std = channel_values::<C>(cx, "sensor.noise_std", &s.noise_std, channels, true)?;
    let bias = channel_values::<C>(cx, "sensor.bias", &s.bias, channels, false)?;
    let resolution = channel_values::<C>(cx, "sensor.resolution", &s.resolution, channels, true)?;
    let fs = 1.0 / dt;
    let cutoff = |c: f64| -> Result<f64, ConfigError> {
        cx.positive("sensor.filter.cutoff", c)?;
        if c >= fs / 2.0 {
            return Err(cx.err(
                "sensor.filter.cutoff",
                format!(
                    "must be below half the control rate ({} Hz), got {c} Hz",
                    fs / 2.0
                ),
            ));
        }
        Ok(c)
    };
    let map = &[("cutoff", "sensor.filter.cutoff")];
    let filter = match s.filter {
        FilterSpec::None => Filter::None,
        FilterSpec::FirstOrder { cutoff: c } => Filter::FirstOrder(
            LowPass1::new(cutoff(c)?, fs).map_err(|e| cx.param(e, map, "sensor.filter"))?,
        ),
        FilterSpec::Butterworth2 { cutoff: c } => Filter::Butterworth2(
            Butterworth2::new(cutoff(c)?, fs).map_err(|e| cx.param(e, map, "sensor.filter"))?,
        ),
    };
    let rate = match s.rate {
        Some(r) => cx.positive("sensor.rate", r)?,
        None => f64::INFINITY,
    };
    let params = SampledParams {
        noise_std,
        bias,
        resolution,
        rate,
        delay: cx.non_negative("sensor.delay", s.delay)?,
        seed: s.seed,
    };
    let reading = match s.reports {
        SensorReports::Wrench => Reading::Wrench,
        SensorReports::Normal => Reading::Normal,
    };
    Ok(ForceSensor::sampled(params, filter)
        .map_err(|e| cx.err("sensor", e))?
        .with_reading(reading))
}
