//! From the six numbers a force/torque device reports to the wrench a
//! controller reads: core's calibration ([`FtCalibration`]), tare
//! ([`Tare`]) and tool gravity ([`ToolGravity`]), with the sensor's
//! orientation from the robot's forward kinematics at the measured joint
//! positions, and the result turned into the base frame the robot models
//! take a wrench in.

use std::sync::{Arc, Mutex};

use forcectl_config::ConfigError;
use forcectl_core::chain::Pose;
use forcectl_core::ft::{FtCalibration, Tare, ToolGravity};
use forcectl_core::plant::Wrench;
use forcectl_drivers::sim::Mount;
use nalgebra::{Matrix3, Matrix6, Quaternion, SVector, UnitQuaternion, Vector3, Vector6};
use serde::Deserialize;

use crate::context::Ctx;
use crate::plant::{Kinematics, SurfaceBox};

/// `[hardware.sensor] calibration`: `f = M·v + c` ([LlamaPA10] eq. (7.11)).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CalibrationSpec {
    /// `M`, 6 rows of 6: the wrench `[Fx, Fy, Fz, Tx, Ty, Tz]` from the
    /// device's six values.
    pub matrix: Vec<Vec<f64>>,
    /// `c`, N and N·m (default: zero).
    #[serde(default)]
    pub offset: Option<Vec<f64>>,
}

/// `[hardware.sensor] tool`: what hangs on the sensor.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ToolSpec {
    /// kg.
    pub mass: f64,
    /// Centre of mass in the sensor frame, m (default: the sensor's origin).
    #[serde(default)]
    pub com: Option<Vec<f64>>,
}

/// The robot's kinematics, shared by the run (the log's poses) and the
/// sensor (its orientation).
pub(crate) struct SharedKinematics<const N: usize>(Arc<Mutex<Box<dyn Kinematics<N>>>>);

impl<const N: usize> SharedKinematics<N> {
    pub(crate) fn new(k: Box<dyn Kinematics<N>>) -> Self {
        Self(Arc::new(Mutex::new(k)))
    }

    fn with<R>(&self, f: impl FnOnce(&dyn Kinematics<N>) -> R) -> R {
        let k = self.0.lock().unwrap_or_else(|p| p.into_inner());
        f(k.as_ref())
    }

    pub(crate) fn clone_box(&self) -> Box<dyn Kinematics<N>> {
        Box::new(Self(self.0.clone()))
    }

    /// The orientation of the robot's last frame in the base frame at `q`:
    /// the tool's, else the last link's (planar arms); `None` for a robot
    /// that has neither.
    pub(crate) fn orientation(&self, q: &SVector<f64, N>) -> Option<Matrix3<f64>> {
        self.with(|k| {
            let (_, _, tool) = k.tool(q, &SVector::zeros());
            tool.or_else(|| {
                let links = k.links(q)?;
                let (_, o) = links.last()?;
                Some(UnitQuaternion::from_quaternion(Quaternion::new(
                    o[3], o[0], o[1], o[2],
                )))
            })
            .map(|u| u.to_rotation_matrix().into_inner())
        })
    }
}

impl<const N: usize> Kinematics<N> for SharedKinematics<N> {
    fn tool(
        &self,
        q: &SVector<f64, N>,
        qd: &SVector<f64, N>,
    ) -> (Vector3<f64>, Vector3<f64>, Option<UnitQuaternion<f64>>) {
        self.with(|k| k.tool(q, qd))
    }

    fn links(&self, q: &SVector<f64, N>) -> Option<[([f64; 3], [f64; 4]); N]> {
        self.with(|k| k.links(q))
    }

    fn surface(&self) -> Option<SurfaceBox> {
        self.with(|k| k.surface())
    }
}

/// What the plant does to each sample.
pub(crate) struct WrenchPath<const N: usize> {
    calibration: Option<FtCalibration<f64>>,
    tool: Option<ToolGravity<f64>>,
    /// The tool a rehearsed sensor carries.
    rehearse_tool: Option<ToolGravity<f64>>,
    gravity: Vector3<f64>,
    /// The sensor in the robot's last frame.
    mount: Matrix3<f64>,
    base_frame: bool,
    kinematics: SharedKinematics<N>,
    want_tare: bool,
    tare: Option<Tare<f64>>,
}

/// The `[hardware.sensor]` keys the path is built from.
pub(crate) struct PathSpec<'a> {
    pub calibration: Option<&'a CalibrationSpec>,
    pub tool: Option<&'a ToolSpec>,
    pub rehearse_tool: Option<&'a ToolSpec>,
    pub mount: Option<&'a [f64]>,
    pub gravity: Option<&'a [f64]>,
    pub frame: Option<&'a str>,
    pub tare: bool,
}

const KEY: &str = "hardware.sensor";

fn tool(cx: &Ctx, key: &str, t: &ToolSpec) -> Result<ToolGravity<f64>, ConfigError> {
    let mass = cx.non_negative(&format!("{key}.mass"), t.mass)?;
    let com = match &t.com {
        Some(c) => {
            let k = format!("{key}.com");
            cx.exactly(&k, c, 3, "x, y, z in the sensor frame, m")?;
            Vector3::new(c[0], c[1], c[2])
        }
        None => Vector3::zeros(),
    };
    Ok(ToolGravity { mass, com })
}

fn calibration(cx: &Ctx, c: &CalibrationSpec) -> Result<FtCalibration<f64>, ConfigError> {
    let key = format!("{KEY}.calibration.matrix");
    if c.matrix.len() != 6 {
        return Err(cx.err(
            &key,
            format!("needs 6 rows of 6 values, got {} rows", c.matrix.len()),
        ));
    }
    for (i, row) in c.matrix.iter().enumerate() {
        cx.exactly(&format!("{key}[{i}]"), row, 6, "a row of the 6×6 matrix")?;
    }
    let m = Matrix6::from_fn(|i, j| c.matrix[i][j]);
    let offset = match &c.offset {
        Some(o) => {
            let k = format!("{KEY}.calibration.offset");
            cx.exactly(&k, o, 6, "Fx, Fy, Fz in N, Tx, Ty, Tz in N·m")?;
            Vector6::from_column_slice(o)
        }
        None => Vector6::zeros(),
    };
    FtCalibration::new(m, offset).map_err(|e| cx.err(&key, format!("{e}: not invertible")))
}

impl<const N: usize> WrenchPath<N> {
    /// The path of `spec` for a robot of `kinematics`, probed at `q0`.
    pub(crate) fn new(
        cx: &Ctx,
        spec: &PathSpec,
        kinematics: SharedKinematics<N>,
        q0: &SVector<f64, N>,
    ) -> Result<Self, ConfigError> {
        let calibration = spec.calibration.map(|c| calibration(cx, c)).transpose()?;
        let t = spec
            .tool
            .map(|t| tool(cx, &format!("{KEY}.tool"), t))
            .transpose()?;
        let rehearse_tool = match spec.rehearse_tool {
            Some(r) => Some(tool(cx, &format!("{KEY}.rehearse_tool"), r)?),
            None => t,
        };
        let mount = match spec.mount {
            Some(m) => {
                let k = format!("{KEY}.mount");
                cx.exactly(&k, m, 3, "roll, pitch, yaw in rad")?;
                Pose::from_xyz_rpy([0.0; 3], [m[0], m[1], m[2]]).rot
            }
            None => Matrix3::identity(),
        };
        let gravity = match spec.gravity {
            Some(g) => {
                let k = format!("{KEY}.gravity");
                cx.exactly(&k, g, 3, "x, y, z in the base frame, m/s²")?;
                Vector3::new(g[0], g[1], g[2])
            }
            // the robot models' convention: planar arms in a vertical x–y
            // plane (gravity along −y), chains on a horizontal base (−z)
            None if N == 2 => Vector3::new(0.0, -9.81, 0.0),
            None => Vector3::new(0.0, 0.0, -9.81),
        };
        let base_frame = match spec.frame {
            None | Some("sensor") => false,
            Some("base") => true,
            Some(f) => {
                return Err(cx.err(
                    &format!("{KEY}.frame"),
                    format!("unknown frame `{f}`: one of sensor, base"),
                ))
            }
        };
        if kinematics.orientation(q0).is_none() && (t.is_some() || rehearse_tool.is_some()) {
            return Err(cx.err(
                &format!("{KEY}.tool"),
                "the robot model gives no orientation for the sensor: its tool's weight cannot be compensated",
            ));
        }
        Ok(Self {
            calibration,
            tool: t,
            rehearse_tool,
            gravity,
            mount,
            base_frame,
            kinematics,
            want_tare: spec.tare,
            tare: None,
        })
    }

    /// The sensor's orientation in the base frame at `q` (identity for a
    /// robot whose model gives none).
    pub(crate) fn rotation(&self, q: &SVector<f64, N>) -> Matrix3<f64> {
        self.kinematics
            .orientation(q)
            .map_or(Matrix3::identity(), |r| r * self.mount)
    }

    /// How a rehearsed sensor is mounted: this path's frame, tool (or
    /// `rehearse_tool`), gravity and calibration, so that it reports what
    /// the real sensor would.
    pub(crate) fn rehearsal_mount(&self) -> Mount {
        Mount {
            tool: self.rehearse_tool,
            gravity: self.gravity,
            base_frame: self.base_frame,
            calibration: self.calibration,
        }
    }

    /// The wrench in the base frame (at the sensor's origin) from the
    /// device's six values `raw`, the sensor at orientation `r`: calibrated,
    /// tared (on the first sample, if asked: the tool's weight at that
    /// moment is kept out of the offset), the tool's weight removed.
    pub(crate) fn wrench(&mut self, raw: [f64; 6], r: &Matrix3<f64>) -> Wrench<f64> {
        let w = match &self.calibration {
            Some(c) => c.wrench(&Vector6::from_column_slice(&raw)),
            None => Wrench::from_array(raw),
        };
        // in the sensor frame
        let w = if self.base_frame {
            rotate(&r.transpose(), &w)
        } else {
            w
        };
        let load = self
            .tool
            .map_or(Wrench::zero(), |t| t.load(r, &self.gravity));
        if self.want_tare && self.tare.is_none() {
            self.tare = Some(Tare::capture(&w, &load));
        }
        let w = match &self.tare {
            Some(t) => t.apply(&w),
            None => w,
        };
        let w = match &self.tool {
            Some(t) => t.compensate(&w, r, &self.gravity),
            None => w,
        };
        rotate(r, &w)
    }
}

/// `w` with its force and torque turned by `r`.
fn rotate(r: &Matrix3<f64>, w: &Wrench<f64>) -> Wrench<f64> {
    Wrench {
        force: r * w.force,
        torque: r * w.torque,
    }
}
