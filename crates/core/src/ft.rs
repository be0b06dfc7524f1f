//! What stands between a 6-axis force/torque sensor's raw reading and the
//! contact wrench a controller wants: the strain-gauge calibration map
//! ([LlamaPA10] eq. (7.11)), the weight of the tool hanging on the sensor,
//! and the tare (zero offset). `no_std`, allocation-free: a sensor driver on
//! a microcontroller needs them as much as the simulator does.
//!
//! ```
//! use forcectl_core::ft::{Tare, ToolGravity};
//! use forcectl_core::plant::Wrench;
//! use forcectl_core::nalgebra::{Matrix3, Vector3};
//!
//! let tool = ToolGravity { mass: 0.5_f64, com: Vector3::new(0.0, 0.0, 0.05) };
//! // the sensor pointing up: holding the tool, the robot pushes it up with m·g
//! let up = tool.load(&Matrix3::identity(), &Vector3::new(0.0, 0.0, -9.81));
//! assert!((up.force.z - 4.905).abs() < 1e-12);
//! let g = Vector3::new(0.0, 0.0, -9.81);
//! let r = Matrix3::identity();                          // sensor orientation in the base frame
//! let idle = tool.load(&r, &g);                         // what it reads without contact
//! let tare = Tare::capture(&idle, &tool.load(&r, &g));  // zeroed there
//! let contact = tool.compensate(&tare.apply(&idle), &r, &g);
//! assert!(contact.force.norm() < 1e-12);
//! ```

use nalgebra::{Matrix3, Matrix6, Vector3, Vector6};

use crate::error::ParamError;
use crate::plant::Wrench;
use crate::real::{is_finite, Real};

fn to6<T: Real>(w: &Wrench<T>) -> Vector6<T> {
    let a = w.to_array();
    Vector6::new(a[0], a[1], a[2], a[3], a[4], a[5])
}

fn from6<T: Real>(v: &Vector6<T>) -> Wrench<T> {
    Wrench::from_array([v[0], v[1], v[2], v[3], v[4], v[5]])
}

/// The strain-gauge calibration of a 6-axis F/T sensor, [LlamaPA10]
/// eq. (7.11): `f_s = M_T·v_c + c_o`, the wrench `[F; T]` (N, N·m) from the
/// gauge voltages `v_c` (V).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FtCalibration<T: Real> {
    m_t: Matrix6<T>,
    m_t_inv: Matrix6<T>,
    c_o: Vector6<T>,
}

impl<T: Real> FtCalibration<T> {
    /// From the calibration file's matrix `M_T` and compensation vector
    /// `c_o`. Error: `M_T` singular (`"M_T"`), or not finite.
    pub fn new(m_t: Matrix6<T>, c_o: Vector6<T>) -> Result<Self, ParamError> {
        if !m_t.iter().chain(c_o.iter()).all(|x| is_finite(*x)) {
            return Err(ParamError::not_finite("M_T"));
        }
        let m_t_inv = m_t.try_inverse().ok_or(ParamError::singular("M_T"))?;
        if !m_t_inv.iter().all(|x| is_finite(*x)) {
            return Err(ParamError::singular("M_T"));
        }
        Ok(Self { m_t, m_t_inv, c_o })
    }

    /// [LlamaPA10] eq. (7.11): the wrench of gauge voltages `v`.
    pub fn wrench(&self, v: &Vector6<T>) -> Wrench<T> {
        from6(&(self.m_t * v + self.c_o))
    }

    /// The inverse, `v_c = M_T⁻¹·(f_s − c_o)`: the voltages a wrench
    /// produces (what a simulated sensor outputs).
    pub fn voltages(&self, f: &Wrench<T>) -> Vector6<T> {
        self.m_t_inv * (to6(f) - self.c_o)
    }
}

/// A tool of `mass` (kg) with centre of mass `com` (m, sensor frame) hanging
/// on the sensor; removes its weight from readings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ToolGravity<T: Real> {
    /// Tool mass, kg.
    pub mass: T,
    /// Centre of mass in the sensor frame, m.
    pub com: Vector3<T>,
}

impl<T: Real> ToolGravity<T> {
    /// What the tool's weight adds to the sensor's reading (sensor frame)
    /// when the sensor's orientation in the base frame is `r` and gravity is
    /// `g` (base frame). A reading is the force the robot exerts on what is
    /// beyond the sensor ([`Wrench`]): holding the tool up, that is minus
    /// its weight, `F = −m·Rᵀg`, `T = c × F`.
    pub fn load(&self, r: &Matrix3<T>, g: &Vector3<T>) -> Wrench<T> {
        let f = -(r.transpose() * g * self.mass);
        Wrench {
            force: f,
            torque: self.com.cross(&f),
        }
    }

    /// `measured − load`: the contact wrench alone.
    pub fn compensate(&self, measured: &Wrench<T>, r: &Matrix3<T>, g: &Vector3<T>) -> Wrench<T> {
        let l = self.load(r, g);
        Wrench {
            force: measured.force - l.force,
            torque: measured.torque - l.torque,
        }
    }
}

/// Tare: zeroes the sensor at a moment without contact. With a tool model,
/// the tool's weight at tare time is kept out of the offset, so the
/// compensation stays right when the orientation changes afterwards.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Tare<T: Real> {
    offset: Wrench<T>,
}

impl<T: Real> Tare<T> {
    /// Takes the offset from a reading `measured` without contact (minus
    /// the tool's weight `tool_load` at that moment, zero without a tool model).
    pub fn capture(measured: &Wrench<T>, tool_load: &Wrench<T>) -> Self {
        Self {
            offset: Wrench {
                force: measured.force - tool_load.force,
                torque: measured.torque - tool_load.torque,
            },
        }
    }

    /// The offset removed from each reading.
    pub fn offset(&self) -> Wrench<T> {
        self.offset
    }

    /// `measured − offset`.
    pub fn apply(&self, measured: &Wrench<T>) -> Wrench<T> {
        Wrench {
            force: measured.force - self.offset.force,
            torque: measured.torque - self.offset.torque,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::chain::Pose;

    fn amax(w: &Wrench<f64>) -> f64 {
        w.to_array().iter().fold(0.0, |m: f64, v| m.max(v.abs()))
    }

    fn sub(a: &Wrench<f64>, b: &Wrench<f64>) -> Wrench<f64> {
        Wrench {
            force: a.force - b.force,
            torque: a.torque - b.torque,
        }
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
        let f = Wrench::from_array([1.0, -2.0, 50.0, 0.1, 0.2, -0.3]);
        assert!(amax(&sub(&cal.wrench(&cal.voltages(&f)), &f)) < 1e-12);
        assert_eq!(
            FtCalibration::new(Matrix6::zeros(), c_o).unwrap_err(),
            ParamError::singular("M_T")
        );
        // tool of 0.5 kg, 5 cm below the sensor, sensor pointing down then
        // tilted; the robot presses on a surface with `contact` (sensor frame)
        let tool = ToolGravity {
            mass: 0.5,
            com: Vector3::new(0.0, 0.0, 0.05),
        };
        let g = Vector3::new(0.0, 0.0, -9.81);
        let down = Pose::<f64>::rot_x(core::f64::consts::PI).rot;
        let bias = Wrench::from_array([0.3, 0.0, -0.1, 0.0, 0.01, 0.0]);
        let add = |a: Wrench<f64>, b: &Wrench<f64>| Wrench {
            force: a.force + b.force,
            torque: a.torque + b.torque,
        };
        let reading =
            |r: &Matrix3<f64>, contact: &Wrench<f64>| add(add(tool.load(r, &g), &bias), contact);
        let tare = Tare::capture(&reading(&down, &Wrench::zero()), &tool.load(&down, &g));
        let tilted = Pose::<f64>::rot_y(0.4).rot * down;
        let contact = Wrench::from_array([0.0, 0.0, 20.0, 0.0, 0.0, 0.0]);
        let got = tool.compensate(&tare.apply(&reading(&tilted, &contact)), &tilted, &g);
        assert!(amax(&sub(&got, &contact)) < 1e-12);
        // pointing down (sensor z = base −z), the robot holds the tool up:
        // along base +z, the sensor's −z
        assert!((tool.load(&down, &g).force.z + 0.5 * 9.81).abs() < 1e-12);
        // and the torque of an off-axis tool is c × F
        let side = ToolGravity {
            mass: 1.0,
            com: Vector3::new(0.1, 0.0, 0.0),
        };
        let up = Matrix3::identity();
        let l = side.load(&up, &g);
        assert!((l.force.z - 9.81).abs() < 1e-12 && (l.torque.y + 0.981).abs() < 1e-12);
    }
}
