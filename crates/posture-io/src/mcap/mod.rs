//! [MCAP](https://mcap.dev) files of a run: [`McapRecorder`] streams a run into a file as it is
//! simulated (a [`posture_sim::Recorder`]; memory does not grow with the duration),
//! [`write_run`] writes one held in memory, [`read_run`] reads one back as a [`crate::RunFile`].
//!
//! # Layout
//!
//! Every channel carries JSON messages (message encoding `json`) described by a JSON Schema
//! (schema encoding `jsonschema`). Log and publish time of every message is the simulated time
//! `k dt` in nanoseconds (the run starts at time 0), the sequence number is the step `k`.
//!
//! | topic          | schema                 | per step `k`                                                    |
//! | -------------- | ---------------------- | --------------------------------------------------------------- |
//! | `/state`       | `posture.State`        | true state `x(k)`: angles in rad and deg, rates in rad/s, deg/s |
//! | `/estimate`    | `posture.Estimate`     | the controller's estimate `x̂(k + n_a / k)`, same fields         |
//! | `/measurement` | `posture.Measurement`  | the delayed, noisy measurement `y(k)` of `x(k - n_s)`           |
//! | `/torque`      | `posture.Torque`       | commanded `u_c(k)` and applied `u(k)` joint torques, N m        |
//! | `/cop`         | `posture.Cop`          | centre of pressure of the plant and linearized, m and mm        |
//! | `/noise`       | `posture.Noise`        | process and sensor noise drawn (dimensionless)                  |
//! | `/solver`      | `posture.SolverStatus` | backend, iterations, decrement, fell back, wall-clock time      |
//! | `/body`        | `foxglove.SceneUpdate` | stick figure for Foxglove's 3D panel (frame `world`)            |
//! | `/perturbation` | `posture.Perturbation` | ankle and hip torque (N m) and platform acceleration (m/s²) perturbations acting, and whether one is active; only in files of runs with perturbations |
//!
//! The `posture.*` schemas are derived from the message types of [`schema`] (`schemars`); the
//! `/body` schema is Foxglove's published `foxglove.SceneUpdate` (see [`scene`]).
//!
//! Two metadata records: [`METADATA_RUN`] (written first: the full scenario as JSON and TOML,
//! the tool, its version and git revision, the units) and [`METADATA_SUMMARY`] (written last:
//! the summary metrics as JSON, the stabilogram diffusion function `sdf_curve` as JSON when
//! the run has one, and whether the run was `truncated`, for example by Ctrl-C). A metric
//! undefined for the run (a run of one step has no COP speed or frequency; a run that falls
//! within its first step has no sway metrics) is NaN in Rust and `null` in the summary's JSON
//! (JSON has no NaN); [`read_run`] reads such a `null` back as NaN, Python's `read_mcap` gives
//! `None`. Chunks are
//! zstd-compressed and indexed (summary section with statistics, chunk and metadata indexes),
//! so the file opens in Foxglove and in the official `mcap` readers.

pub mod reader;
pub mod scene;
pub mod schema;
pub mod writer;

pub use reader::{read_run, read_run_bytes, read_run_plot};
pub use writer::{check_mcap_output, write_run, McapRecorder};

/// Topic of the true state.
pub const TOPIC_STATE: &str = "/state";
/// Topic of the controller's estimate.
pub const TOPIC_ESTIMATE: &str = "/estimate";
/// Topic of the delayed measurement.
pub const TOPIC_MEASUREMENT: &str = "/measurement";
/// Topic of the commanded and applied torques.
pub const TOPIC_TORQUE: &str = "/torque";
/// Topic of the centre of pressure.
pub const TOPIC_COP: &str = "/cop";
/// Topic of the noise drawn.
pub const TOPIC_NOISE: &str = "/noise";
/// Topic of the controller status.
pub const TOPIC_SOLVER: &str = "/solver";
/// Topic of the stick figure (`foxglove.SceneUpdate`).
pub const TOPIC_BODY: &str = "/body";
/// Topic of the perturbations acting (only in files of runs with perturbations, written after
/// the [`TOPICS`] of each step).
pub const TOPIC_PERTURBATION: &str = "/perturbation";
/// Every topic of every file, in the order the messages of one step are written.
pub const TOPICS: [&str; 8] = [
    TOPIC_STATE,
    TOPIC_ESTIMATE,
    TOPIC_MEASUREMENT,
    TOPIC_TORQUE,
    TOPIC_COP,
    TOPIC_NOISE,
    TOPIC_SOLVER,
    TOPIC_BODY,
];
/// Name of the metadata record written first (scenario, tool version, git revision).
pub const METADATA_RUN: &str = "posture.run";
/// Name of the metadata record written last (summary metrics, SDF curve, truncated).
pub const METADATA_SUMMARY: &str = "posture.summary";
/// Frame of the 3D scene.
pub const SCENE_FRAME: &str = "world";
/// The units, as written into the [`METADATA_RUN`] record.
pub const UNITS: &str = "SI: time s, angles rad (deg where a field name says so), rates rad/s, \
     torques N m, COP m (mm where a field name says so); noise dimensionless (time / sqrt(L/g), \
     torque / (M g L)); log time = simulated time in ns";

/// Who wrote a file (the [`METADATA_RUN`] record's `tool`, `tool_version`, `git_revision`).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Provenance {
    /// The program (`posture-cli`, `posture-py`).
    pub tool: String,
    /// Its version.
    pub tool_version: String,
    /// Git revision it was built from (`unknown` when it was built outside git).
    pub git_revision: String,
}

impl Provenance {
    /// `tool` at `tool_version`, built from `git_revision`.
    pub fn new(
        tool: impl Into<String>,
        tool_version: impl Into<String>,
        git_revision: impl Into<String>,
    ) -> Self {
        Self {
            tool: tool.into(),
            tool_version: tool_version.into(),
            git_revision: git_revision.into(),
        }
    }
}

/// Options of [`McapRecorder`].
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct McapOptions {
    /// Write 0 for the controller's wall-clock time (deterministic files, for golden tests).
    pub zero_solver_time: bool,
}

/// Simulated time in ns.
pub(crate) fn time_ns(t_s: f64) -> u64 {
    (t_s * 1e9).round() as u64
}
