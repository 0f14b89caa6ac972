//! # posture-io
//!
//! Files of the posture toolkit (ARCHITECTURE.md section 1): everything that reads or writes a file,
//! so that the CLI and the Python package write the same files from the same code.
//!
//! - [`mcap`]: a run as an [MCAP](https://mcap.dev) file. [`McapRecorder`] streams a run as it
//!   is simulated (a `posture_sim::Recorder`), [`write_run`] writes one held in memory,
//!   [`read_run`] reads one back as a [`RunFile`] (scenario, summary, every step). Channels
//!   `/state`, `/estimate`, `/measurement` (`posture.State`-like: angles in rad and deg, rates
//!   in rad/s and deg/s), `/torque` (N m), `/cop` (m and mm), `/noise` (dimensionless),
//!   `/solver` (backend, iterations, wall-clock s) and `/body` (`foxglove.SceneUpdate`, m);
//!   JSON messages whose JSON Schemas are derived from the message types
//!   ([`mcap::schema`], `schemars`). Log time is the simulated time in ns.
//! - [`figures`]: the first paper's figures as SVG from a [`RunFile`] (COP in mm, angles in
//!   deg, torques in N m, the stabilogram diffusion function in mm² against s), and a
//!   recording's stabilogram and SDF ([`figures::recording`]).
//! - [`forceplate`]: force-plate recordings (BDS text, generic CSV/TSV with COP or force and
//!   moment columns, C3D force platforms of types 2 and 4) and their posturography metrics.
//! - [`data`]: where the repository's bundled recordings (`data/bds/`, `data/pds/`) are, from
//!   any working directory (the checkout the program was built from, or `$POSTURE_BDS_DIR` /
//!   `$POSTURE_DATA_DIR`), with an error that says where it looked when they are not there.
//! - [`csv`]: a run streamed as CSV, one row per step ([`CsvRecorder`], columns in
//!   [`CSV_HEADER`]).
//! - [`report`]: the reproduction report of `posture_study::reproduce` ([`write_report`]):
//!   `report.html` (self-contained, inline SVG), `report.md`, `results.json` (described by
//!   `schemas/reproduce.schema.json`) and `figures/NAME.svg`.
//! - [`atomic`]: output files that are complete or absent (temporary name, renamed when
//!   complete), and the checks of output paths made before a run starts.
//!
//! Units are SI throughout (s, m, rad, N m), with degrees and millimetres only where a field
//! or axis name says so. Errors are one [`IoError`] enum whose [`IoError::is_bad_input`] tells
//! bad input (a file that is not one of ours, an unusable output path) from failures (a write
//! error, a full disk).

pub mod atomic;
pub mod csv;
pub mod data;
pub mod descriptor;
pub mod error;
pub mod figures;
pub mod forceplate;
pub mod mcap;
pub mod report;
pub mod run;
mod scenario_view;

pub use atomic::{check_distinct, check_seekable_output_file, file_identity};
pub use atomic::{check_output_dir, check_output_file, AtomicFile};
pub use csv::{CsvRecorder, CSV_HEADER};
pub use error::{IoError, Result};
pub use figures::{plot_run_file, render, write_figures, FIGURES};
pub use mcap::{
    check_mcap_output, read_run, read_run_bytes, read_run_plot, write_run, McapOptions,
    McapRecorder, Provenance,
};
pub use posture_core::{Classify, ErrorKind, InvalidParameter};
pub use report::{
    render_figure, render_html, render_markdown, results_json, write_report, ReportFiles,
};
pub use run::RunFile;
