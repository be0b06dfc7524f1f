//! Serial chains from Denavit-Hartenberg tables, standard and modified
//! (Craig) conventions.
//!
//! A row is `[a, α, d, θ]` (m, rad, m, rad) in that order in both
//! conventions, optionally followed by `σ` (0 revolute, 1 prismatic, the
//! HEMERO/Robotics-Toolbox column of [LlamaPA10]) and optionally by the link's
//! inertial parameters `m, c_x, c_y, c_z, I_xx, I_yy, I_zz, I_xy, I_yz, I_xz`
//! (kg, m, kg·m²: centre of mass and inertia about it in link frame `i`).
//! Accepted lengths: 4, 5, 14 (4 + inertia) and 15. For a revolute joint `θ`
//! is an offset added to `q_i`; for a prismatic one `d` is.
//!
//! - Modified (Craig 2005, eq. 3.6; [LlamaPA10]): the row holds `a_{i−1}, α_{i−1},
//!   d_i, θ_i` and `ⁱ⁻¹T_i = Rx(α_{i−1})·Tx(a_{i−1})·Rz(θ_i)·Tz(d_i)`; joint `i`
//!   moves about/along `z_i`; the tip is frame `n`.
//! - Standard (Spong et al. 2006, eq. 3.10): `ⁱ⁻¹T_i = Rz(θ_i)·Tz(d_i)·Tx(a_i)·Rx(α_i)`;
//!   joint `i` moves about/along `z_{i−1}`; the tip is frame `n`.

use forcectl_core::chain::{check_inertia, Chain, Joint, JointKind, Pose, SpatialInertia};
use nalgebra::{Matrix3, Vector3};

/// Which D-H convention a table follows.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum DhConvention {
    /// Standard (distal) D-H: `Rz(θ)·Tz(d)·Tx(a)·Rx(α)`.
    #[default]
    Standard,
    /// Modified (proximal, Craig) D-H: `Rx(α)·Tx(a)·Rz(θ)·Tz(d)`.
    Modified,
}

impl std::str::FromStr for DhConvention {
    type Err = DhError;
    fn from_str(s: &str) -> Result<Self, DhError> {
        match s {
            "standard" => Ok(Self::Standard),
            "modified" | "craig" => Ok(Self::Modified),
            other => Err(DhError::Convention(other.to_string())),
        }
    }
}

/// A D-H table that cannot be turned into a chain; each names the row
/// (numbered from 1, as in the papers' tables).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum DhError {
    /// A row of the wrong length.
    #[error("D-H row {row} has {len} values; expected 4 (a, alpha, d, theta), 5 (+ sigma), 14 (+ m, cx, cy, cz, Ixx, Iyy, Izz, Ixy, Iyz, Ixz) or 15")]
    RowLength {
        /// The row, from 1.
        row: usize,
        /// Its length.
        len: usize,
    },
    /// A value is NaN or infinite.
    #[error("D-H row {row}, column {column} ({name}) is not a finite number")]
    NotFinite {
        /// The row, from 1.
        row: usize,
        /// The column, from 1.
        column: usize,
        /// The column's name.
        name: &'static str,
    },
    /// `σ` neither 0 nor 1.
    #[error("D-H row {row}: sigma must be 0 (revolute) or 1 (prismatic), got {value}")]
    Sigma {
        /// The row, from 1.
        row: usize,
        /// The value.
        value: f64,
    },
    /// Negative mass.
    #[error("D-H row {row}: mass {mass} must not be negative")]
    NegativeMass {
        /// The row, from 1.
        row: usize,
        /// The mass.
        mass: f64,
    },
    /// Inertia not positive semi-definite or not physical.
    #[error("D-H row {row}: the inertia is not positive (semi-)definite or not physical")]
    BadInertia {
        /// The row, from 1.
        row: usize,
    },
    /// More rows than the capacity.
    #[error("D-H table has {rows} rows, more than the capacity {capacity}")]
    TooManyRows {
        /// Rows given.
        rows: usize,
        /// The capacity `N`.
        capacity: usize,
    },
    /// An unknown convention name.
    #[error("unknown D-H convention `{0}`: expected \"standard\" or \"modified\"")]
    Convention(String),
}

/// One row of a D-H table.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DhRow {
    /// Link length `a` (`a_{i−1}` in the modified convention), m.
    pub a: f64,
    /// Link twist `α` (`α_{i−1}` in the modified convention), rad.
    pub alpha: f64,
    /// Link offset `d_i`, m (the offset added to `q` if prismatic).
    pub d: f64,
    /// Joint angle `θ_i`, rad (the offset added to `q` if revolute).
    pub theta: f64,
    /// Revolute or prismatic.
    pub kind: JointKind,
    /// The link's inertia in link frame `i`.
    pub inertia: SpatialInertia<f64>,
}

const NAMES: [&str; 15] = [
    "a", "alpha", "d", "theta", "sigma", "m", "cx", "cy", "cz", "Ixx", "Iyy", "Izz", "Ixy", "Iyz",
    "Ixz",
];

impl DhRow {
    /// A massless revolute row.
    pub fn revolute(a: f64, alpha: f64, d: f64, theta: f64) -> Self {
        Self {
            a,
            alpha,
            d,
            theta,
            kind: JointKind::Revolute,
            inertia: SpatialInertia::zero(),
        }
    }

    /// Parses row number `row` (from 1) of a table; see the module docs.
    pub fn from_slice(row: usize, v: &[f64]) -> Result<Self, DhError> {
        let (has_sigma, has_inertia) = match v.len() {
            4 => (false, false),
            5 => (true, false),
            14 => (false, true),
            15 => (true, true),
            len => return Err(DhError::RowLength { row, len }),
        };
        for (k, x) in v.iter().enumerate() {
            if !x.is_finite() {
                let idx = if has_sigma || k < 4 { k } else { k + 1 };
                return Err(DhError::NotFinite {
                    row,
                    column: k + 1,
                    name: NAMES.get(idx).copied().unwrap_or("?"),
                });
            }
        }
        let mut r = Self::revolute(v[0], v[1], v[2], v[3]);
        let rest = if has_sigma {
            let value = v[4];
            r.kind = if value == 0.0 {
                JointKind::Revolute
            } else if value == 1.0 {
                JointKind::Prismatic
            } else {
                return Err(DhError::Sigma { row, value });
            };
            &v[5..]
        } else {
            &v[4..]
        };
        if has_inertia {
            let m = rest[0];
            if m < 0.0 {
                return Err(DhError::NegativeMass { row, mass: m });
            }
            let (ixx, iyy, izz, ixy, iyz, ixz) =
                (rest[4], rest[5], rest[6], rest[7], rest[8], rest[9]);
            let ic = Matrix3::new(ixx, ixy, ixz, ixy, iyy, iyz, ixz, iyz, izz);
            check_inertia(&ic).map_err(|_| DhError::BadInertia { row })?;
            r.inertia =
                SpatialInertia::from_com_unchecked(m, Vector3::new(rest[1], rest[2], rest[3]), ic);
        }
        Ok(r)
    }

    /// `Rz(θ)·Tz(d)` with the joint's offset, as a pose.
    fn z_part(&self) -> Pose<f64> {
        Pose::rot_z(self.theta).compose(&Pose::translation(0.0, 0.0, self.d))
    }

    /// `Tx(a)·Rx(α)` (commute), as a pose.
    fn x_part(&self) -> Pose<f64> {
        Pose::translation(self.a, 0.0, 0.0).compose(&Pose::rot_x(self.alpha))
    }
}

/// Parses a whole table (rows numbered from 1 in errors).
pub fn parse_rows<R: AsRef<[f64]>>(rows: &[R]) -> Result<Vec<DhRow>, DhError> {
    rows.iter()
        .enumerate()
        .map(|(i, r)| DhRow::from_slice(i + 1, r.as_ref()))
        .collect()
}

/// The chain of a D-H table; the tip is frame `n`, gravity `(0, 0, −9.81)`
/// in frame 0.
pub fn chain<const N: usize>(
    rows: &[DhRow],
    convention: DhConvention,
) -> Result<Chain<f64, N>, DhError> {
    if rows.len() > N {
        return Err(DhError::TooManyRows {
            rows: rows.len(),
            capacity: N,
        });
    }
    let z = Vector3::z();
    let mut joints = Vec::with_capacity(rows.len());
    let mut tip = Pose::identity();
    match convention {
        DhConvention::Modified => {
            // frame i = Rx(α_{i−1})·Tx(a_{i−1})·Rz(θ_i)·Tz(d_i)·[Rz(q) | Tz(q)];
            // the joint motion commutes with Rz(θ)·Tz(d), so the joint frame is frame i.
            for r in rows {
                let placement = r.x_part().compose(&r.z_part());
                joints.push(Joint {
                    kind: r.kind,
                    placement,
                    axis: z,
                    inertia: r.inertia,
                    limits: Default::default(),
                });
            }
        }
        DhConvention::Standard => {
            // frame i = frame_{i−1}·[Rz(q) | Tz(q)]·A_i, A_i = Rz(θ_i)·Tz(d_i)·Tx(a_i)·Rx(α_i):
            // body i's joint frame is frame_{i−1} moved by q_i; link i's frame is A_i from it.
            let mut prev = Pose::identity();
            for r in rows {
                let a_i = r.z_part().compose(&r.x_part());
                joints.push(Joint {
                    kind: r.kind,
                    placement: prev,
                    axis: z,
                    inertia: r.inertia.to_parent(&a_i),
                    limits: Default::default(),
                });
                prev = a_i;
            }
            tip = prev;
        }
    }
    Chain::new(&joints, tip).map_err(|_| DhError::TooManyRows {
        rows: rows.len(),
        capacity: N,
    })
}

/// Parses rows and builds the chain in one go.
pub fn chain_from_rows<const N: usize, R: AsRef<[f64]>>(
    rows: &[R],
    convention: DhConvention,
) -> Result<Chain<f64, N>, DhError> {
    chain(&parse_rows(rows)?, convention)
}

/// The 6-DOF reduced Mitsubishi PA10-7CE of [LlamaPA10], Table 7.2 (modified,
/// Craig convention; joint S3 of the 7-DOF arm locked), 15-column rows.
///
/// Kinematics are the table's, with one correction: the table prints row 3's
/// angle as `q_2 + π/2`; read as `q_3 + π/2` (each row has its own joint).
///
/// Inertial parameters: [LlamaPA10] omits the dynamic model (it points to
/// Salinas 2011). The masses, centres of mass and inertias here are
/// **assumed** values of plausible magnitude for a 40 kg arm of this
/// geometry, for simulation; they are not identified parameters.
pub fn pa10_rows() -> [[f64; 15]; 6] {
    use std::f64::consts::FRAC_PI_2 as H;
    [
        // a_{i-1}, alpha_{i-1}, d_i, theta_i, sigma, m, cx, cy, cz, Ixx, Iyy, Izz, Ixy, Iyz, Ixz
        [
            0.0, 0.0, 0.317, 0.0, 0.0, 9.78, 0.0, 0.01, -0.09, 0.15, 0.15, 0.05, 0.0, 0.002, 0.0,
        ],
        [
            0.0, -H, 0.0, -H, 0.0, 8.41, 0.2, 0.0, 0.03, 0.035, 0.29, 0.28, 0.002, 0.0, 0.001,
        ],
        [
            0.45, 0.0, 0.0, H, 0.0, 3.51, 0.0, -0.18, 0.02, 0.08, 0.012, 0.08, 0.0, 0.001, 0.0,
        ],
        [
            0.0, H, 0.48, 0.0, 0.0, 4.31, 0.0, 0.01, -0.12, 0.05, 0.05, 0.01, 0.0, 0.0, 0.0,
        ],
        [
            0.0, -H, 0.0, 0.0, 0.0, 3.45, 0.0, -0.03, 0.0, 0.015, 0.01, 0.015, 0.0, 0.0, 0.0,
        ],
        [
            0.0, H, 0.07, 0.0, 0.0, 1.46, 0.0, 0.0, -0.02, 0.003, 0.003, 0.002, 0.0, 0.0, 0.0,
        ],
    ]
}

/// The PA10 chain of [`pa10_rows`].
pub fn pa10<const N: usize>() -> Result<Chain<f64, N>, DhError> {
    chain_from_rows(&pa10_rows(), DhConvention::Modified)
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::SVector;

    /// Craig's `ⁱ⁻¹T_i` multiplied out directly.
    fn craig_fk(rows: &[DhRow], q: &[f64]) -> Pose<f64> {
        rows.iter().zip(q).fold(Pose::identity(), |acc, (r, &qi)| {
            acc.compose(&Pose::rot_x(r.alpha))
                .compose(&Pose::translation(r.a, 0.0, 0.0))
                .compose(&Pose::rot_z(r.theta + qi))
                .compose(&Pose::translation(0.0, 0.0, r.d))
        })
    }

    #[test]
    fn modified_matches_craig_product() {
        let rows = parse_rows(&pa10_rows()).unwrap();
        let ch: Chain<f64, 7> = chain(&rows, DhConvention::Modified).unwrap();
        let q = [0.1, -0.4, 0.7, 0.3, -1.1, 0.5];
        let qv = SVector::<f64, 7>::from_fn(|i, _| q.get(i).copied().unwrap_or(0.0));
        let a = ch.forward_kinematics(&qv);
        let b = craig_fk(&rows, &q);
        assert!((a.pos - b.pos).amax() < 1e-14 && (a.rot - b.rot).amax() < 1e-14);
        // at q = 0 the arm points straight up: 0.317 + 0.45 + 0.48 + 0.07
        let up = ch.forward_kinematics(&SVector::zeros());
        assert!(
            (up.pos - Vector3::new(0.0, 0.0, 1.317)).amax() < 1e-12,
            "{}",
            up.pos
        );
    }

    #[test]
    fn standard_matches_spong_product_with_prismatic() {
        let rows = parse_rows(&[
            vec![0.3, 0.5, 0.2, 0.1],
            vec![0.1, -1.0, 0.4, 0.0, 1.0],
            vec![0.2, 0.3, 0.0, -0.2],
        ])
        .unwrap();
        let ch: Chain<f64, 7> = chain(&rows, DhConvention::Standard).unwrap();
        let q = [0.4, 0.05, -0.8];
        let qv = SVector::<f64, 7>::from_fn(|i, _| q.get(i).copied().unwrap_or(0.0));
        let direct = rows.iter().zip(q).fold(Pose::identity(), |acc, (r, qi)| {
            let (th, d) = match r.kind {
                JointKind::Revolute => (r.theta + qi, r.d),
                JointKind::Prismatic => (r.theta, r.d + qi),
            };
            acc.compose(&Pose::rot_z(th))
                .compose(&Pose::translation(0.0, 0.0, d))
                .compose(&Pose::translation(r.a, 0.0, 0.0))
                .compose(&Pose::rot_x(r.alpha))
        });
        let got = ch.forward_kinematics(&qv);
        assert!((got.pos - direct.pos).amax() < 1e-14 && (got.rot - direct.rot).amax() < 1e-14);
    }

    #[test]
    fn bad_rows_name_the_row() {
        let e = parse_rows(&[vec![0.0; 4], vec![0.0; 6]]).unwrap_err();
        assert_eq!(e, DhError::RowLength { row: 2, len: 6 });
        assert!(e.to_string().contains("row 2"));
        let e = parse_rows(&[vec![0.0, 0.0, 0.0, 0.0, 2.0]]).unwrap_err();
        assert!(matches!(e, DhError::Sigma { row: 1, .. }));
        let mut r = pa10_rows()[0].to_vec();
        r[5] = -1.0;
        assert!(matches!(
            DhRow::from_slice(3, &r),
            Err(DhError::NegativeMass { row: 3, .. })
        ));
        r[5] = 1.0;
        r[9] = -0.1;
        assert!(matches!(
            DhRow::from_slice(4, &r),
            Err(DhError::BadInertia { row: 4 })
        ));
        r[9] = f64::NAN;
        let e = DhRow::from_slice(5, &r).unwrap_err();
        assert_eq!(
            e.to_string(),
            "D-H row 5, column 10 (Ixx) is not a finite number"
        );
    }
}
