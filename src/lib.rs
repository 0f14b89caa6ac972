//! # posture
//!
//! Facade crate of the posture toolkit. It re-exports the library crates, in their dependency
//! order (ARCHITECTURE.md section 1):
//!
//! - [`model`] (`posture-model`): body parameters, dynamics, centre of pressure,
//!   linearization, nondimensionalization, discretization, delays.
//! - [`metrics`] (`posture-metrics`): posturography on any time series (sway norms, energy,
//!   COP statistics, stabilogram diffusion function and its fit).
//! - [`mpc`] (`posture-mpc`): Riccati solvers, LQR, Kalman filter/predictor, the quartic
//!   MPC (NQR).
//! - [`sim`] (`posture-sim`): scenarios, the closed loop, recorders and ensembles.
//! - [`study`] (`posture-study`): fitting a scenario to force-plate recordings, and the
//!   reproduction study of both papers' claims with their verdicts.
//! - [`io`] (`posture-io`): files: MCAP writer and reader (schemas derived from the message
//!   types), SVG figures, atomic output files.
//!
//! See `ARCHITECTURE.md` conventions summarised in the README.

pub use posture_io as io;
pub use posture_metrics as metrics;
pub use posture_model as model;
pub use posture_mpc as mpc;
pub use posture_sim as sim;
pub use posture_study as study;
