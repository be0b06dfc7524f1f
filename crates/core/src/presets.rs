//! The papers' controllers with their published parameters, ready made.
//!
//! [BaptistaPredictive], section 5 ([`baptista_predictive`]): the PUMA 560 links 2-3 arm, `M_d = diag(2.5, 2.5)`,
//! `K_d = diag(250, 2500)`, `B_d` critically damped, `K_P = diag(5000, 5000)`,
//! `K_D = diag(500, 500)`, the inner model with inertia and gravity 20 % low
//! and no Coriolis term, the wall estimated at `x_e = 0.5 m`, `k_e` unknown
//! to ICFT (eq. 13) and 1000 N/m, `ρ_e = 45` in the MPA's model,
//! `H_p = H_c = 2`, `Ω* = [−0.05, 0, 0.05]`, 1 ms. Where the paper gives no
//! value the choices of `experiments/baptista-predictive/mpa.toml` are used
//! (marked ASSUMED there): the domain `[0.40, 0.70]` m of `x_v`, a 20 Hz IMC filter
//! and the scaling criteria's trapezoids.
//!
//! ```
//! use forcectl_core::presets::baptista_predictive;
//! let icft = baptista_predictive::icft()?;
//! let mpa = baptista_predictive::mpa()?;
//! let model = baptista_predictive::inner_model();
//! # let _ = (icft, mpa, model);
//! # Ok::<(), forcectl_core::ParamError>(())
//! ```

/// [BaptistaPredictive] (Baptista, Sousa, Sá da Costa, "Predictive force
/// control of robot manipulators in nonrigid environments"), section 5.
pub mod baptista_predictive {
    use nalgebra::{Vector2, Vector3};

    use crate::filter::LowPass1;
    use crate::fuzzy::Mf;
    use crate::law::icft::{Icft, ImpedanceLoop};
    use crate::law::impedance::Impedance;
    use crate::law::mpa::{
        Alternatives, ForceModel, ForceMpa, FuzzyScalingMachine, LowerBound, ModelContact, Problem,
    };
    use crate::law::virtual_trajectory::{Stiffness, VirtualTrajectory};
    use crate::model::{Estimated, Planar2Link};
    use crate::plant::{Measurement, Wrench};
    use crate::ParamError;

    /// Control period, s.
    pub const PERIOD: f64 = 1e-3;

    /// The arm: PUMA 560 links 2 and 3 (uniform rods assumed).
    pub fn arm() -> Planar2Link<f64> {
        Planar2Link::puma_560_links_2_3()
    }

    /// The controller's model of the arm: inertia and gravity 20 % low, no
    /// Coriolis term (eq. 16).
    pub fn inner_model() -> Estimated<Planar2Link<f64>> {
        Estimated {
            model: arm(),
            inertia_scale: 0.8,
            gravity_scale: 0.8,
            coriolis_scale: 0.0,
        }
    }

    /// The target impedance (eqs 5-7): `M_d = diag(2.5, 2.5)`, `K_d =
    /// diag(250, 2500)`, `B_d` critically damped.
    pub fn impedance() -> Result<Impedance<f64, 2>, ParamError> {
        Impedance::critically_damped(Vector2::new(2.5, 2.5), Vector2::new(250.0, 2500.0))
    }

    /// The inner loop (eqs 7, 14-16): force along x, `K_P`, `K_D` on y.
    pub fn impedance_loop() -> Result<ImpedanceLoop<f64, 2>, ParamError> {
        ImpedanceLoop::new(
            impedance()?,
            0,
            Vector2::new(5000.0, 5000.0),
            Vector2::new(500.0, 500.0),
            1e-3,
        )
    }

    /// The controller's model of the arm, as the laws hold it.
    pub type Model = Estimated<Planar2Link<f64>>;

    /// ICFT with the virtual trajectory of eq. (13) (k_e unknown), `x_e = 0.5 m`.
    pub fn icft() -> Result<Icft<f64, 2, Model>, ParamError> {
        Ok(Icft {
            inner: impedance_loop()?,
            trajectory: VirtualTrajectory::new(250.0, 0.5, Stiffness::Unknown, 1e-3)?,
            model: inner_model(),
        })
    }

    /// The MPA's prediction model: eq. (17) with eq. (3), `k_e = 1000 N/m`,
    /// `ρ_e = 45`, 1 ms, bilateral contact.
    pub fn force_model() -> Result<ForceModel<f64>, ParamError> {
        let imp = impedance()?;
        Ok(ForceModel::new(
            imp.m_d()[0],
            imp.b_d()[0],
            imp.k_d()[0],
            1000.0,
            45.0,
            0.5,
            PERIOD,
            1,
        )?
        .with_contact(ModelContact::Bilateral))
    }

    /// The MPA with the fuzzy scaling machine: `H_p = H_c = 2`, `Ω* = [−0.05, 0, 0.05]`.
    pub fn mpa() -> Result<ForceMpa<f64, 2, 2, 3, Model>, ParamError> {
        let problem = Problem::new(
            force_model()?,
            2,
            2,
            0.4,
            0.7,
            f64::INFINITY,
            0,
            LowerBound::Interval,
        )?;
        let fuzzy = |e: crate::fuzzy::FuzzyError| match e {
            crate::fuzzy::FuzzyError::Param(p) => p,
            _ => ParamError::out_of_range("scaling"),
        };
        Ok(ForceMpa {
            inner: impedance_loop()?,
            problem,
            alternatives: Alternatives::fixed(&[-0.05, 0.0, 0.05])?,
            scaling: Some(FuzzyScalingMachine {
                small_error: Mf::trapezoid(-0.05, -0.005, 0.005, 0.05).map_err(fuzzy)?,
                small_change: Mf::trapezoid(-0.01, -0.001, 0.001, 0.01).map_err(fuzzy)?,
            }),
            imc_filter: Some(LowPass1::new(20.0, 1.0 / PERIOD)?),
            exhaustive: false,
            model: inner_model(),
        })
    }

    /// A measurement from the middle of the [BaptistaPredictive] run, to try a
    /// controller on: the tool at `(0.505, −0.3)` m (5 mm into the wall
    /// estimated at 0.5 m), elbow up, `q̇ = (0.1, −0.2)` rad/s, measured
    /// force `(5, 1)` N.
    pub fn measurement_in_contact() -> Measurement<f64, 2> {
        let q = arm()
            .inverse_kinematics(&Vector2::new(0.505, -0.3), true)
            // within reach of the 0.864 m arm by construction
            .unwrap_or_else(Vector2::zeros);
        Measurement {
            time: 0.0,
            q,
            qd: Vector2::new(0.1, -0.2),
            wrench: Wrench::from_force(Vector3::new(5.0, 1.0, 0.0)),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::baptista_predictive;
    use crate::model::Manipulator;

    #[test]
    fn the_sample_measurement_is_where_it_says() {
        let m = baptista_predictive::measurement_in_contact();
        let x = baptista_predictive::arm().position(&m.q);
        assert!(
            (x[0] - 0.505).abs() < 1e-12 && (x[1] + 0.3).abs() < 1e-12,
            "{x}"
        );
        // elbow up
        assert!(m.q[1] < 0.0);
    }
}
