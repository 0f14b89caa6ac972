//! The one override type shared by the CLI's flags and Python's keyword arguments.
//!
//! Each field is named as the flag (`--sensory-delay` is `sensory_delay`) and the Python
//! keyword are; `None` keeps the scenario's value. [`Overrides::apply`] changes a scenario in
//! one documented order and validates it. Deserializable (unknown keys are errors naming the
//! key), so a front end can build it from a map of names to values.

use serde::{Deserialize, Serialize};

use posture_model::Body;

use crate::error::Result;
use crate::scenario::{
    BaseOfSupport, ControllerKind, EstimatorKind, NoiseInput, PlantKind, Scenario,
};

/// Field-by-field changes to a [`Scenario`], in the front ends' names and SI units.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Overrides {
    /// The body.
    pub body: Option<Body>,
    /// Sensory and motor delay, s, each (applied before `sensory_delay`, `motor_delay`).
    pub delay: Option<f64>,
    /// Sensory delay, s.
    pub sensory_delay: Option<f64>,
    /// Motor delay, s.
    pub motor_delay: Option<f64>,
    /// Process-noise level `σ` (dimensionless, defined at 0.1 s).
    pub noise: Option<f64>,
    /// Where the process noise enters.
    pub noise_input: Option<NoiseInput>,
    /// Sensor-noise standard deviation (dimensionless).
    pub sensor_noise: Option<f64>,
    /// Time constant of the band-limited torque noise, s.
    pub noise_tau: Option<f64>,
    /// The controller.
    pub controller: Option<ControllerKind>,
    /// COP weight.
    pub q: Option<f64>,
    /// Ankle-torque weight.
    pub r1: Option<f64>,
    /// Hip-torque weight.
    pub r2: Option<f64>,
    /// Even power of the NQR's COP cost.
    pub cop_power: Option<u32>,
    /// NQR look-ahead, s.
    pub horizon: Option<f64>,
    /// Sampling interval, s.
    pub dt: Option<f64>,
    /// Simulated duration, s.
    pub duration: Option<f64>,
    /// The plant.
    pub plant: Option<PlantKind>,
    /// Whether the COP leaving the foot ends a run.
    pub base_of_support: Option<BaseOfSupport>,
    /// The estimator.
    pub estimator: Option<EstimatorKind>,
    /// Seed of the noise generator.
    pub seed: Option<u64>,
    /// Initial state `[θ1, θ2, θ̇1, θ̇2]`, rad and rad/s.
    pub initial_state: Option<[f64; 4]>,
    /// Muscle activation for the LQR (`controller.activation`). Applied after `controller`,
    /// which turns it off for the NQR ([`Scenario::set_controller_kind`]); `Some(true)` with
    /// the NQR is then an error.
    pub activation: Option<bool>,
    /// Muscle activation time constant, s.
    pub activation_tau: Option<f64>,
    /// LQG Padé order of the delay model.
    pub pade_order: Option<usize>,
    /// Perturbations: replace the scenario's list (see [`crate::perturbation`]).
    pub perturbation: Option<Vec<crate::perturbation::Perturbation>>,
}

impl Overrides {
    /// Apply to `s` (`delay` first, then the separate delays) and validate the result.
    pub fn apply(&self, s: &mut Scenario) -> Result<()> {
        fn set<T: Clone>(field: &mut T, v: &Option<T>) {
            if let Some(v) = v {
                *field = v.clone();
            }
        }
        set(&mut s.body, &self.body);
        set(&mut s.delays.sensory_s, &self.delay);
        set(&mut s.delays.motor_s, &self.delay);
        set(&mut s.delays.sensory_s, &self.sensory_delay);
        set(&mut s.delays.motor_s, &self.motor_delay);
        set(&mut s.noise.sigma, &self.noise);
        set(&mut s.noise.input, &self.noise_input);
        set(&mut s.noise.sensor_sigma, &self.sensor_noise);
        set(&mut s.noise.tau_s, &self.noise_tau);
        if let Some(kind) = self.controller {
            s.set_controller_kind(kind);
        }
        set(&mut s.controller.q, &self.q);
        set(&mut s.controller.r1, &self.r1);
        set(&mut s.controller.r2, &self.r2);
        set(&mut s.controller.cop_power, &self.cop_power);
        set(&mut s.controller.horizon_s, &self.horizon);
        set(&mut s.timing.dt_s, &self.dt);
        set(&mut s.timing.duration_s, &self.duration);
        set(&mut s.plant.kind, &self.plant);
        set(&mut s.plant.base_of_support, &self.base_of_support);
        set(&mut s.estimator, &self.estimator);
        set(&mut s.seed, &self.seed);
        set(&mut s.initial_state, &self.initial_state);
        set(&mut s.controller.activation, &self.activation);
        set(&mut s.controller.activation_tau_s, &self.activation_tau);
        set(&mut s.controller.pade_order, &self.pade_order);
        set(&mut s.perturbation, &self.perturbation);
        s.validate()
    }

    /// `s` with these overrides applied, validated.
    pub fn applied_to(&self, mut s: Scenario) -> Result<Scenario> {
        self.apply(&mut s)?;
        Ok(s)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn delay_first_then_separate_delays() {
        let o = Overrides {
            delay: Some(0.2),
            motor_delay: Some(0.05),
            ..Default::default()
        };
        let s = o.applied_to(Scenario::default()).unwrap();
        assert_eq!((s.delays.sensory_s, s.delays.motor_s), (0.2, 0.05));
    }

    #[test]
    fn unknown_keys_are_errors_naming_them() {
        let e = serde_json::from_str::<Overrides>(r#"{"nois": 0.1}"#).unwrap_err();
        assert!(e.to_string().contains("nois"), "{e}");
    }

    #[test]
    fn invalid_values_are_caught_by_validation() {
        let o = Overrides {
            q: Some(-1.0),
            ..Default::default()
        };
        let e = o.applied_to(Scenario::default()).unwrap_err();
        assert!(
            e.is_bad_input() && e.to_string().contains("controller.q"),
            "{e}"
        );
    }
}
