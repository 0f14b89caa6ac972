//! # posture-sim
//!
//! Simulation of the posture problem (ARCHITECTURE.md sections 4, 5 and 7):
//!
//! - [`scenario`]: everything a run needs, with units, defaults, validation and TOML.
//! - [`overrides`]: the one override type of the CLI's flags and Python's keywords.
//! - [`noise`]: the one noise-scaling rule (the paper's `σ` at 0.1 s, scaled to `dt`).
//! - [`closed_loop`]: plant, noise, delayed measurement, estimator, controller; recorders and
//!   the run summary with its metrics.
//! - [`controllers`]: the controller registry (the one place a controller is added).
//! - [`lqg`]: the second paper's LQG in the closed loop (design from a scenario, the
//!   activation the plant applies, the measured ankle torque, the `mihelj2003` scenario).
//! - [`poles`]: the poles of the LQR or LQG design by block, with the design matrices.
//! - [`floor`]: the predictability floor (no causal controller sways less).
//! - [`summary`]: what a run reports (falls, floor, metrics, solver statistics).
//! - [`perturbation`]: pulses, steps, ramps and sines of joint torque or platform acceleration.
//! - [`response`]: response metrics of a run with perturbations (peaks, settling, strategy).
//! - [`sweep`]: perturbation-magnitude sweeps over controllers (the strategy curve).
//! - [`ensemble`]: one scenario over many seeds, or many scenarios, in parallel.
//! - [`mod@fit`]: fitting a scenario's q, delay and noise to force-plate recordings (the AP SDF,
//!   RMS and mean speed of the low-pass filtered COP; Nelder-Mead with common random numbers).
//! - [`reproduce`]: the reproduction study: every claim of both papers under each condition
//!   (body, reading of the delay), our number with its 95% interval over seeds, and a verdict
//!   computed from the numbers against documented thresholds (`posture-io` writes the report).
//!
//! It depends on `posture-model` (physics), `posture-mpc` (controllers and estimators, which
//! take matrices and covariances, never a scenario) and `posture-metrics` (posturography).

pub mod closed_loop;
pub mod controllers;
pub mod ensemble;
pub mod error;
pub mod fit;
pub mod floor;
pub mod limits;
pub mod lqg;
pub mod muscle;
pub mod noise;
pub mod overrides;
pub mod perturbation;
pub mod poles;
pub mod reproduce;
pub mod response;
pub mod scenario;
pub mod summary;
pub mod sweep;

pub use closed_loop::{
    run, simulate, Metrics, NullRecorder, Recorder, RunSummary, SolverStats, StepRecord, Tee,
    Trajectory,
};
pub use ensemble::{
    run_ensemble, run_many, simulate_many, thread_pool, EnsembleMetrics, EnsembleStats, SdfStats,
};
pub use ensemble::{run_ensemble_until, simulate_each, simulate_many_until, RunOutcome};
pub use error::{Result, SimError};
pub use fit::{fit, FitParam, FitReport, FitSettings, RecordedTrial};
pub use floor::{predictability_floor, PredictabilityFloor};
pub use overrides::Overrides;
pub use perturbation::{Perturbation, PerturbationChannel, PerturbationKind};
pub use posture_core::{Classify, ErrorKind, InvalidParameter};
pub use scenario::{
    BaseOfSupport, ControllerKind, ControllerSpec, Delays, EstimatorKind, Noise, NoiseInput,
    PlantKind, PlantSpec, Scenario, Timing, DEFAULT_ACTIVATION_TAU_S, DEFAULT_NOISE,
    DEFAULT_NOISE_TAU_S, DEFAULT_Q, NAMED_SCENARIOS, SMALL_STATE_NOISE,
};
pub use summary::FallKind;
