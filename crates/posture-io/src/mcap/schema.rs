//! The messages of the `posture.*` channels and their JSON Schemas.
//!
//! Each message is a Rust type that derives `Serialize` (what the writer writes),
//! `Deserialize` (what the reader reads) and `schemars::JsonSchema`; the schema written into
//! the file is derived from the type by `schema_of`: field names, types, which fields are
//! required, and the descriptions (the fields' doc comments) come from the code below, so the
//! schema cannot drift from the messages. `additionalProperties: false` comes from
//! `deny_unknown_fields`.

use posture_mpc::Backend;
use schemars::generate::SchemaSettings;
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

/// The schema of `T` as JSON (draft 07, every subschema inline), titled `title` (the MCAP
/// schema name), with `description` in place of the type's doc comment where given.
pub(crate) fn schema_of<T: JsonSchema>(title: &str, description: Option<&str>) -> Vec<u8> {
    let mut schema = SchemaSettings::draft07()
        .with(|s| s.inline_subschemas = true)
        .into_generator()
        .into_root_schema_for::<T>();
    schema.insert("title".into(), title.into());
    if let Some(d) = description {
        schema.insert("description".into(), d.into());
    }
    serde_json::to_vec(&schema).expect("a JSON Schema serializes")
}

/// Description of `/state`.
pub(crate) const STATE_DESC: &str =
    "True state x(k) of the body at step k (leg angle theta1 from the vertical, \
     trunk angle theta2 relative to the leg, both positive forward)";
/// Description of `/estimate`.
pub(crate) const ESTIMATE_DESC: &str =
    "The controller's estimate xhat(k + n_a | k) at step k of the state at which \
     its command u_c(k) will act (after the motor delay n_a steps)";
/// Description of `/measurement`.
pub(crate) const MEASUREMENT_DESC: &str =
    "The delayed, noisy measurement y(k) = x(k - n_s) + sensor noise that the \
     controller received at step k (sensory delay n_s steps)";

/// A state of the body at step k (`/state`, `/estimate`, `/measurement`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct StateMsg {
    /// Step index k
    pub k: u64,
    /// Simulated time k dt, s
    pub t_s: f64,
    /// Leg (ankle) angle theta1 from the vertical, rad, positive forward
    pub theta1_rad: f64,
    /// Trunk (hip) angle theta2 relative to the leg, rad, positive flexing forward
    pub theta2_rad: f64,
    /// Ankle angular rate, rad/s
    pub theta1_dot_rad_s: f64,
    /// Hip angular rate, rad/s
    pub theta2_dot_rad_s: f64,
    /// Ankle angle theta1, deg
    pub theta1_deg: f64,
    /// Hip angle theta2, deg
    pub theta2_deg: f64,
    /// Ankle angular rate, deg/s
    pub theta1_dot_deg_s: f64,
    /// Hip angular rate, deg/s
    pub theta2_dot_deg_s: f64,
}

impl StateMsg {
    /// The message of state `x` (rad, rad/s) at step `k`.
    pub fn new(k: u64, t_s: f64, x: &[f64; 4]) -> Self {
        Self {
            k,
            t_s,
            theta1_rad: x[0],
            theta2_rad: x[1],
            theta1_dot_rad_s: x[2],
            theta2_dot_rad_s: x[3],
            theta1_deg: x[0].to_degrees(),
            theta2_deg: x[1].to_degrees(),
            theta1_dot_deg_s: x[2].to_degrees(),
            theta2_dot_deg_s: x[3].to_degrees(),
        }
    }

    /// `[theta1, theta2, theta1_dot, theta2_dot]`, rad and rad/s.
    pub fn state(&self) -> [f64; 4] {
        [
            self.theta1_rad,
            self.theta2_rad,
            self.theta1_dot_rad_s,
            self.theta2_dot_rad_s,
        ]
    }
}

/// Joint torques conjugate to theta1 and theta2
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct TorqueMsg {
    /// Step index k
    pub k: u64,
    /// Simulated time k dt, s
    pub t_s: f64,
    /// Ankle torque u_c(k) commanded at step k (acts at k + n_a), N m
    pub commanded_ankle_nm: f64,
    /// Hip torque u_c(k) commanded at step k (acts at k + n_a), N m
    pub commanded_hip_nm: f64,
    /// Ankle torque u(k) acting on the body during step k, N m: the delayed command plus the motor noise, or with muscles (the LQG, the LQR with activation) the muscle's activation torque, which that sum drives; plus any ankle perturbation
    pub applied_ankle_nm: f64,
    /// Hip torque u(k) acting on the body during step k, N m: the delayed command plus the motor noise, or with muscles (the LQG, the LQR with activation) the muscle's activation torque, which that sum drives; plus any hip perturbation
    pub applied_hip_nm: f64,
}

/// Centre of pressure (antero-posterior)
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct CopMsg {
    /// Step index k
    pub k: u64,
    /// Simulated time k dt, s
    pub t_s: f64,
    /// COP of the simulated plant, m from the ankle's ground projection, positive anterior (the linearized COP for the linear plant)
    pub plant_m: f64,
    /// Linearized COP COP* + C x + D u, m
    pub linear_m: f64,
    /// plant_m in mm
    pub plant_mm: f64,
    /// linear_m in mm
    pub linear_mm: f64,
}

/// Where the process noise enters: the four dimensionless states, or the two dimensionless
/// joint torques (first two entries; the others 0)
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "lowercase")]
// No doc comments on the variants: schemars would turn them into a `oneOf` and change the
// schemas written into every MCAP file; the enum's doc says what each value means.
#[allow(missing_docs)]
pub enum ProcessEnters {
    State,
    Torque,
}

/// Noise drawn at step k
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct NoiseMsg {
    /// Step index k
    pub k: u64,
    /// Simulated time k dt, s
    pub t_s: f64,
    /// Where the process noise enters: the four dimensionless states, or the two dimensionless joint torques (first two entries; the others 0)
    pub process_enters: ProcessEnters,
    /// Process noise drawn at step k (dimensionless: the first paper's units, time / sqrt(L/g), torque / (M g L))
    pub process: [f64; 4],
    /// Sensor noise added to the measurement at step k (dimensionless state units)
    pub sensor: [f64; 4],
}

/// Algorithm that produced the command
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "lowercase")]
// No doc comments on the variants: schemars would turn them into a `oneOf` and change the
// schemas written into every MCAP file; the enum's doc says what each value means.
#[allow(missing_docs)]
pub enum BackendName {
    Lqr,
    Newton,
    Clarabel,
}

impl From<Backend> for BackendName {
    fn from(b: Backend) -> Self {
        match b {
            Backend::Lqr => Self::Lqr,
            Backend::Newton => Self::Newton,
            Backend::Clarabel => Self::Clarabel,
        }
    }
}

impl From<BackendName> for Backend {
    fn from(b: BackendName) -> Self {
        match b {
            BackendName::Lqr => Self::Lqr,
            BackendName::Newton => Self::Newton,
            BackendName::Clarabel => Self::Clarabel,
        }
    }
}

/// Status of the controller call at step k
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct SolverMsg {
    /// Step index k
    pub k: u64,
    /// Simulated time k dt, s
    pub t_s: f64,
    /// Algorithm that produced the command
    pub backend: BackendName,
    /// Iterations of that backend (0 for the LQR)
    pub iterations: u64,
    /// Final Newton decrement lambda^2/2 (Newton) or duality gap (Clarabel), 0 for the LQR; absent when not finite
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schemars(with = "f64")]
    pub decrement: Option<f64>,
    /// Newton failed and Clarabel was used
    pub fell_back: bool,
    /// Wall-clock time of the controller call, s (not simulated time; 0 in deterministic golden files)
    pub time_s: f64,
}

/// Deterministic perturbations acting during step k (the sums over the scenario's
/// perturbations per channel; only in files of runs with perturbations)
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct PerturbationMsg {
    /// Step index k
    pub k: u64,
    /// Simulated time k dt, s
    pub t_s: f64,
    /// Ankle torque perturbation acting during step k (included in the applied ankle torque), N m
    pub ankle_nm: f64,
    /// Hip torque perturbation acting during step k (included in the applied hip torque), N m
    pub hip_nm: f64,
    /// Support-surface (platform) acceleration during step k, m/s^2, positive anterior
    pub platform_m_s2: f64,
    /// Whether step k is inside the window of any perturbation
    pub active: bool,
}
