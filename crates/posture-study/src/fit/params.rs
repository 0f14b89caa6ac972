//! The scenario parameters a fit can adjust: their names, units, scales, bounds, and how each
//! is read from and written into a scenario.

use serde::{Deserialize, Serialize};

use crate::error::{Result, StudyError};
use posture_sim::scenario::Scenario;

/// A scenario parameter the fit can adjust.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FitParam {
    /// The COP weight `q` (dimensionless), log scale.
    Q,
    /// The sensory and the motor delay (each, s; the loop delay is twice this), linear scale,
    /// rounded to whole steps of `dt`.
    Delay,
    /// The process-noise level `σ` (dimensionless, the scenario's noise input), log scale.
    Noise,
    /// The time constant of the band-limited torque noise, s, log scale (torque noise only).
    NoiseTau,
    /// The sensor-noise standard deviation (dimensionless), log scale.
    SensorNoise,
    /// The muscle activation time constant, s, log scale (the LQR with
    /// `controller.activation`, or the LQG).
    ActivationTau,
}

impl FitParam {
    /// Every parameter, in the order of their names.
    pub const ALL: [FitParam; 6] = [
        FitParam::Q,
        FitParam::Delay,
        FitParam::Noise,
        FitParam::NoiseTau,
        FitParam::SensorNoise,
        FitParam::ActivationTau,
    ];

    /// The name used by `--params` and in the reports.
    pub fn name(self) -> &'static str {
        match self {
            FitParam::Q => "q",
            FitParam::Delay => "delay",
            FitParam::Noise => "noise",
            FitParam::NoiseTau => "noise_tau",
            FitParam::SensorNoise => "sensor_noise",
            FitParam::ActivationTau => "activation_tau",
        }
    }

    /// Unit of the value, in words.
    pub fn unit(self) -> &'static str {
        match self {
            FitParam::Q | FitParam::Noise | FitParam::SensorNoise => "dimensionless",
            FitParam::Delay | FitParam::NoiseTau | FitParam::ActivationTau => "s",
        }
    }

    /// Parse a name (as [`FitParam::name`]).
    pub fn parse(name: &str) -> Result<Self> {
        Self::ALL
            .into_iter()
            .find(|p| p.name() == name.trim())
            .ok_or_else(|| {
                StudyError::invalid(
                    "params",
                    name,
                    format!(
                        "a comma-separated list of {}",
                        Self::ALL.map(|p| p.name()).join(", ")
                    ),
                )
            })
    }

    /// Whether the parameter is searched on a log scale.
    pub fn log_scale(self) -> bool {
        !matches!(self, FitParam::Delay)
    }

    /// Default bounds `(lo, hi)` for a scenario sampled at `dt_s`: `q` in [0.01, 1000]; the
    /// delay (each way) in [dt, 0.25] s (a loop delay up to 0.5 s, beyond every published
    /// estimate); `σ` in [1e-5, 0.1]; the torque-noise time constant in [0.01, 100] s (from
    /// white to a drift slower than a 60 s trial); the sensor noise in [1e-6, 0.1]; the
    /// activation time constant in [0.01, 1] s (from a fast twitch to ten times the second
    /// paper's 0.1 s).
    pub fn default_bounds(self, dt_s: f64) -> (f64, f64) {
        match self {
            FitParam::Q => (0.01, 1000.0),
            FitParam::Delay => (dt_s, 0.25_f64.max(dt_s)),
            FitParam::Noise => (1e-5, 0.1),
            FitParam::NoiseTau => (0.01, 100.0),
            FitParam::SensorNoise => (1e-6, 0.1),
            FitParam::ActivationTau => (0.01, 1.0),
        }
    }

    /// The parameter's value in a scenario (the delay: the mean of sensory and motor).
    pub fn get(self, s: &Scenario) -> f64 {
        match self {
            FitParam::Q => s.controller.q,
            FitParam::Delay => 0.5 * (s.delays.sensory_s + s.delays.motor_s),
            FitParam::Noise => s.noise.sigma,
            FitParam::NoiseTau => s.noise.tau_s,
            FitParam::SensorNoise => s.noise.sensor_sigma,
            FitParam::ActivationTau => s.controller.activation_tau_s,
        }
    }

    /// Set the parameter in a scenario (a delay rounded to whole steps of `dt`, at least one).
    pub fn set(self, s: &mut Scenario, v: f64) {
        match self {
            FitParam::Q => s.controller.q = v,
            FitParam::Delay => {
                let dt = s.timing.dt_s;
                let d = (v / dt).round().max(1.0) * dt;
                s.delays.sensory_s = d;
                s.delays.motor_s = d;
            }
            FitParam::Noise => s.noise.sigma = v,
            FitParam::NoiseTau => s.noise.tau_s = v,
            FitParam::SensorNoise => s.noise.sensor_sigma = v,
            FitParam::ActivationTau => s.controller.activation_tau_s = v,
        }
    }
}

/// Parse `--params`: a comma-separated list of distinct names.
pub fn parse_params(list: &str) -> Result<Vec<FitParam>> {
    let mut out = Vec::new();
    for name in list.split(',').filter(|n| !n.trim().is_empty()) {
        let p = FitParam::parse(name)?;
        if out.contains(&p) {
            return Err(StudyError::invalid(
                "params",
                list,
                format!("each parameter at most once ({} is repeated)", p.name()),
            ));
        }
        out.push(p);
    }
    if out.is_empty() {
        return Err(StudyError::invalid(
            "params",
            list,
            "at least one of q, delay, noise, noise_tau, sensor_noise, activation_tau",
        ));
    }
    Ok(out)
}
