//! The incremental Mamdani fuzzy PI force controller for a robot with only a
//! position interface, [PositionInterface] section 2.2, eqs (8)-(11).
//!
//! ```text
//! e(k)   = F_d(k) − F_a(k)                                   (10)
//! de(k)  = (e(k) − e(k−1))/T_s                               (11), or e(k) − e(k−1), see [`Variation`]
//! ΔZ(k)  = k_m·FLC(K_i·e(k), K_p·de(k))                       (9): U(k+1) = U(k) + k_p·de + k_i·e
//! ```
//!
//! `FLC` is a Mamdani system (min, max, min implication, max aggregation,
//! centroid) with seven labels NL, NM, NS, Zero, PS, PM, PL on `[-1, 1]` for
//! both inputs and the output (equally spaced triangles, the outer two as
//! shoulders: Fig. 3 is missing) and the 7×7 rule table of Table 1
//! ([`TABLE_1`], rebuilt where the OCR lost it). Eq. (9)'s integral gain
//! acts on `e`, its proportional gain on the increment `de`: the scaling
//! factors `K_i`, `K_p` of Table 2 normalise the two inputs and `k_m` scales
//! the output. The increment goes to the position set-point through
//! [`PositionTask`] (the same tangential motion and slope feed-forward as
//! the admittance controller).

use nalgebra::SVector;

use crate::controller::{Controller, Output, TaskReference};
use crate::error::{check, ParamError};
use crate::fuzzy::{Connective, FuzzyError, FuzzySystem, Kind, Mf, Operators, Rule};
use crate::law::admittance::{held, valid, IncrementInternals, PositionTask, SlopeEstimate};
use crate::linalg::Elem;
use crate::model::Manipulator;
use crate::plant::{Command, Measurement};
use crate::real::{c, Real};

/// How the error variation `de` is formed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Variation {
    /// `de = (e(k) − e(k−1))/T_s`, N/s: eq. (11) as printed.
    Rate,
    /// `de = e(k) − e(k−1)`, N: the increment eq. (9)'s velocity form
    /// `U(k+1) = U(k) + k_p·de + k_i·e` needs for a PI (and Li & Gatland's).
    Difference,
}

/// Labels per variable.
pub const LABELS: usize = 7;

/// The fuzzy system of the controller: 2 inputs, 1 output, 7 sets, 49 rules.
pub type Flc<T> = FuzzySystem<T, 2, 1, LABELS, { LABELS * LABELS }>;

/// [PositionInterface] Table 1 as label indices −3 (NL) … 3 (PL): rows
/// `de` = PL, PM, PS, Zero, NS, NM, NL (the paper's order), columns `e` =
/// NL … PL. The OCR lost cells of every row but Zero; the legible ones are
/// kept and the rest filled so that the table is antisymmetric
/// (`cell(−de, −e) = −cell(de, e)`) and monotone, as the legible cells are
/// (one legible cell of row PM and one of row NS contradicted that and were
/// taken from their mirror). The same table as
/// `tests/fuzzy/position_interface_fuzzy_pi.toml`.
pub const TABLE_1: [[i8; LABELS]; LABELS] = [
    [1, 2, 2, 2, 3, 3, 3],
    [0, 1, 1, 2, 2, 3, 3],
    [-1, 0, 1, 1, 2, 2, 3],
    [-3, -2, -1, 0, 1, 2, 3],
    [-3, -2, -2, -1, -1, 0, 1],
    [-3, -3, -2, -2, -1, -1, 0],
    [-3, -3, -3, -2, -2, -2, -1],
];

/// The seven triangles on `[-1, 1]`: label `i` (0 = NL) peaks at `−1 + i/3`.
fn labels<T: Real>() -> Result<[Mf<T>; LABELS], FuzzyError> {
    let third = c::<T>(1.0 / 3.0);
    let at = |i: i32| -> T {
        let i = i.clamp(0, LABELS as i32 - 1);
        -T::one() + third * c::<T>(i as f64)
    };
    let mut out = [Mf::constant(T::zero())?; LABELS];
    for (i, m) in out.iter_mut().enumerate() {
        let i = i as i32;
        *m = Mf::triangle(at(i - 1), at(i), at(i + 1))?;
    }
    Ok(out)
}

/// The Mamdani system of `table` (rows `de` PL … NL, columns `e` NL … PL,
/// entries −3 … 3), unit gains, over `resolution` output points.
pub fn flc<T: Real>(
    table: &[[i8; LABELS]; LABELS],
    resolution: usize,
) -> Result<Flc<T>, FuzzyError> {
    let ops = Operators {
        resolution,
        ..Operators::mamdani()
    };
    let mut f = Flc::<T>::new(Kind::Mamdani, ops)?;
    let e = f.add_input(-T::one(), T::one(), T::one())?;
    let de = f.add_input(-T::one(), T::one(), T::one())?;
    let u = f.add_output(-T::one(), T::one(), T::one(), T::zero())?;
    for m in labels::<T>()? {
        f.add_input_set(e, m)?;
        f.add_input_set(de, m)?;
        f.add_output_set(u, m)?;
    }
    for (r, row) in table.iter().enumerate() {
        let de_set = LABELS - 1 - r; // the first row is de = PL
        for (e_set, cell) in row.iter().enumerate() {
            if !(-3..=3).contains(cell) {
                return Err(FuzzyError::NoSuchSet((*cell + 3).max(0) as usize));
            }
            let out = (*cell + 3) as usize;
            f.add_rule(
                Rule::new(Connective::And, T::one())?
                    .when(de, de_set)?
                    .when(e, e_set)?
                    .then(u, out)?,
            )?;
        }
    }
    Ok(f)
}

/// Parameters of the fuzzy PI.
#[derive(Debug, Clone)]
pub struct FuzzyPi<T: Real, const N: usize, R> {
    task: PositionTask<T, N>,
    k_i: T,
    k_p: T,
    k_m: T,
    variation: Variation,
    flc: Flc<T>,
    /// The controller's model of the robot (its kinematics).
    pub model: R,
}

impl<T: Real, const N: usize, R> FuzzyPi<T, N, R> {
    /// The input factors `k_i > 0` (on `e`, 1/N) and `k_p > 0` (on `de`,
    /// s/N), the output gain `k_m > 0` (m), the rule `table` (entries −3 …
    /// 3, else `ParamError::out_of_range("table")` at the cell's row-major
    /// index), the centroid's `resolution` (2 … 1 000 001 points);
    /// `variation`: how `de` is formed.
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        task: PositionTask<T, N>,
        k_i: T,
        k_p: T,
        k_m: T,
        variation: Variation,
        table: &[[i8; LABELS]; LABELS],
        resolution: usize,
        model: R,
    ) -> Result<Self, ParamError> {
        check::positive(k_i, "k_i")?;
        check::positive(k_p, "k_p")?;
        check::positive(k_m, "k_m")?;
        for (i, v) in table.iter().flatten().enumerate() {
            if !(-3..=3).contains(v) {
                return Err(ParamError::out_of_range("table").at(i));
            }
        }
        let flc = flc(table, resolution).map_err(|_| ParamError::out_of_range("resolution"))?;
        Ok(Self {
            task,
            k_i,
            k_p,
            k_m,
            variation,
            flc,
            model,
        })
    }

    /// The task part.
    pub fn task(&self) -> &PositionTask<T, N> {
        &self.task
    }

    /// The increment `k_m·FLC(K_i·e, K_p·de)` of eq. (9), m.
    pub fn increment(&self, e: T, de: T) -> T {
        self.k_m * self.flc.eval(&[self.k_i * e, self.k_p * de]).first()
    }
}

/// State of the fuzzy PI.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FuzzyPiState<T: Real, const N: usize> {
    /// The joint set-point sent last, rad.
    pub q_c: SVector<T, N>,
    /// `e(k−1)`, N.
    pub e_prev: T,
    /// A period has run (`e_prev` is valid).
    pub started: bool,
    /// The surface slope learnt for the feed-forward.
    pub slope: SlopeEstimate<T>,
}

impl<T: Real, const N: usize, R: Manipulator<T, N>> Controller<T, N> for FuzzyPi<T, N, R> {
    type State = FuzzyPiState<T, N>;
    type Reference = TaskReference<T, N>;
    type Internals = IncrementInternals<T, N>;

    /// The set-point starts where the robot is.
    fn init(&self, meas: &Measurement<T, N>) -> Self::State {
        FuzzyPiState {
            q_c: meas.q,
            e_prev: T::zero(),
            started: false,
            slope: SlopeEstimate::new(),
        }
    }

    fn update(
        &self,
        s: &mut Self::State,
        meas: &Measurement<T, N>,
        r: &TaskReference<T, N>,
    ) -> Output<T, N, Self::Internals> {
        let f_e = self.model.task_force(&meas.q, &meas.wrench);
        if !valid(meas, &f_e, r) {
            return held(s.q_c);
        }
        let a = self.task.force_axis();
        let x = self.model.position(&meas.q);
        // [PositionInterface] eqs (10), (11)
        let e = r.f_d - f_e.at(a);
        let de = match (s.started, self.variation) {
            (false, _) => T::zero(),
            (true, Variation::Rate) => (e - s.e_prev) / self.task.period(),
            (true, Variation::Difference) => e - s.e_prev,
        };
        s.e_prev = e;
        s.started = true;
        // [PositionInterface] eq. (9), incremental: ΔU = k_m·FLC(K_i·e, K_p·de)
        let dz = self.increment(e, de);
        let step = self.task.step(
            &self.model,
            &meas.q,
            &mut s.q_c,
            &mut s.slope,
            &x,
            &f_e,
            &r.x_d,
            dz,
        );
        Output {
            command: Command::Position(s.q_c),
            internals: IncrementInternals {
                force_error: e,
                dz,
                dz_f: step.dz_f,
                dx_c: step.dx_c,
                q_c: s.q_c,
                singular: step.singular,
                invalid_input: false,
            },
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::Planar2Link;
    use crate::plant::Wrench;
    use nalgebra::{Vector2, Vector3};

    fn law() -> FuzzyPi<f64, 2, Planar2Link<f64>> {
        let task = PositionTask::new(
            1,
            Vector2::zeros(),
            0.01,
            1e-3,
            0.02,
            false,
            0.5,
            0.95,
            1e-3,
        )
        .unwrap();
        FuzzyPi::new(
            task,
            0.0167,
            0.3333,
            9e-6,
            Variation::Rate,
            &TABLE_1,
            101,
            Planar2Link::puma_560_links_2_3(),
        )
        .unwrap()
    }

    #[test]
    fn eq9_one_step_by_hand() {
        let c = law();
        let arm = c.model;
        let q = arm
            .inverse_kinematics(&Vector2::new(0.5, -0.3), true)
            .unwrap();
        let m = |f: f64| Measurement {
            time: 0.0,
            q,
            qd: Vector2::zeros(),
            wrench: Wrench::from_force(Vector3::new(0.0, f, 0.0)),
        };
        let r = TaskReference {
            f_d: 10.0,
            x_d: Vector2::new(0.5, 0.0),
            xd_d: Vector2::zeros(),
        };
        let mut s = c.init(&m(0.0));
        // first period: e = 10 N, de = 0: e_n = 0.167, de_n = 0 (row Zero: the output is e's label)
        let out = c.update(&mut s, &m(0.0), &r);
        // e_n = 0.167 lies about halfway between Zero (peak 0) and PS (peak 1/3);
        // row Zero maps them to Zero and PS, cut at their memberships
        let e_n: f64 = 0.167;
        let mu_ps = e_n * 3.0;
        let mu_zero = 1.0 - mu_ps;
        assert!((mu_ps - 0.501).abs() < 1e-12 && (mu_zero - 0.499).abs() < 1e-12);
        // centroid by hand on the 101-point grid
        let tri = |x: f64, a: f64, b: f64, cc: f64| -> f64 {
            if x <= a || x >= cc {
                0.0
            } else if x <= b {
                (x - a) / (b - a)
            } else {
                (cc - x) / (cc - b)
            }
        };
        let (mut num, mut den) = (0.0, 0.0);
        for k in 0..101 {
            let x = -1.0 + 2.0 * k as f64 / 100.0;
            let mu = tri(x, -1.0 / 3.0, 0.0, 1.0 / 3.0)
                .min(mu_zero)
                .max(tri(x, 0.0, 1.0 / 3.0, 2.0 / 3.0).min(mu_ps));
            num += x * mu;
            den += mu;
        }
        let want = 9e-6 * num / den;
        assert!(
            (out.internals.dz - want).abs() < 1e-15,
            "{} {want}",
            out.internals.dz
        );
        assert!(out.internals.dz > 0.0 && out.internals.dz < 9e-6 / 3.0);
        // second period, e = 9 N: de = (9 − 10)/0.02 = −50 N/s, de_n = −16.7 → clamped to NL
        let out = c.update(&mut s, &m(1.0), &r);
        let want = c.increment(9.0, -50.0);
        assert_eq!(out.internals.dz, want);
        // row NL at e_n ≈ 0.15: NM/NS (−2, −2 at Zero and PS): the increment is negative
        assert!(want < 0.0);
    }

    #[test]
    fn the_table_is_antisymmetric_and_bad_tables_are_refused() {
        for r in 0..LABELS {
            for col in 0..LABELS {
                assert_eq!(TABLE_1[r][col], -TABLE_1[LABELS - 1 - r][LABELS - 1 - col]);
            }
        }
        let c = law();
        let mut bad = TABLE_1;
        bad[2][4] = 5;
        let task = *c.task();
        assert_eq!(
            FuzzyPi::new(
                task,
                0.0167,
                0.3333,
                9e-6,
                Variation::Rate,
                &bad,
                101,
                c.model
            )
            .unwrap_err(),
            ParamError::out_of_range("table").at(2 * 7 + 4)
        );
        assert!(FuzzyPi::new(
            task,
            0.0,
            0.3333,
            9e-6,
            Variation::Rate,
            &TABLE_1,
            101,
            c.model
        )
        .is_err());
        assert!(FuzzyPi::new(
            task,
            0.0167,
            0.3333,
            9e-6,
            Variation::Rate,
            &TABLE_1,
            1,
            c.model
        )
        .is_err());
        // odd symmetry of the whole controller
        assert!((c.increment(3.0, 2.0) + c.increment(-3.0, -2.0)).abs() < 1e-18);
    }
}
