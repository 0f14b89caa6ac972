//! [`McapRecorder`]: the run streamed into an MCAP file as it is simulated; [`write_run`]: a
//! run held in memory written to a file (complete or absent, see [`crate::atomic`]).

use std::collections::BTreeMap;
use std::io::{Seek, Write};
use std::path::Path;

use mcap::records::{MessageHeader, Metadata};
use mcap::{Compression, WriteOptions, Writer};
use posture_model::Body;
use posture_sim::{Recorder, RunSummary, Scenario, StepRecord};
use serde::Serialize;

use super::scene::{scene_update, scene_update_schema, SCENE_UPDATE_SCHEMA_NAME};
use super::schema::{
    schema_of, CopMsg, NoiseMsg, PerturbationMsg, ProcessEnters, SolverMsg, StateMsg, TorqueMsg,
    ESTIMATE_DESC, MEASUREMENT_DESC, STATE_DESC,
};
use super::{
    time_ns, McapOptions, Provenance, METADATA_RUN, METADATA_SUMMARY, TOPIC_BODY, TOPIC_COP,
    TOPIC_ESTIMATE, TOPIC_MEASUREMENT, TOPIC_NOISE, TOPIC_PERTURBATION, TOPIC_SOLVER, TOPIC_STATE,
    TOPIC_TORQUE, UNITS,
};
use crate::atomic::AtomicFile;
use crate::error::{IoError, Result};
use crate::run::RunFile;
use crate::scenario_view;

/// Channel ids.
struct Channels {
    state: u16,
    estimate: u16,
    measurement: u16,
    torque: u16,
    cop: u16,
    noise: u16,
    solver: u16,
    body: u16,
}

/// The `/perturbation` channel of a run with perturbations.
struct PerturbationChannel {
    id: u16,
    perturbations: Vec<posture_sim::Perturbation>,
    dt_s: f64,
}

/// Streams a run into an MCAP file (the layout of [`crate::mcap`]).
pub struct McapRecorder<W: Write + Seek> {
    writer: Writer<W>,
    channels: Channels,
    body: Body,
    noise_enters: ProcessEnters,
    options: McapOptions,
    buf: Vec<u8>,
    perturbation: Option<PerturbationChannel>,
}

/// The writer options used for every file.
fn write_options(provenance: &Provenance) -> WriteOptions {
    WriteOptions::new()
        .compression(Some(Compression::Zstd))
        // Single-threaded compression: no worker threads, bounded memory, deterministic.
        .compression_threads(0)
        .library(format!(
            "{} {} / {}",
            provenance.tool,
            provenance.tool_version,
            mcap::LIBRARY_IDENTIFIER
        ))
}

fn json<T: Serialize>(v: &T) -> Result<String> {
    serde_json::to_string(v).map_err(|e| IoError::Mcap(format!("cannot encode JSON: {e}")))
}

impl<W: Write + Seek> McapRecorder<W> {
    /// Start the file: header, schemas, channels and the [`METADATA_RUN`] record.
    pub fn new(
        out: W,
        scenario: &Scenario,
        provenance: &Provenance,
        options: McapOptions,
    ) -> Result<Self> {
        let mut writer = write_options(provenance).create(out)?;
        let mut add = |topic: &str, schema_name: &str, schema: Vec<u8>| -> Result<u16> {
            let schema_id = writer.add_schema(schema_name, "jsonschema", &schema)?;
            Ok(writer.add_channel(schema_id, topic, "json", &BTreeMap::new())?)
        };
        let channels = Channels {
            state: add(
                TOPIC_STATE,
                "posture.State",
                schema_of::<StateMsg>("posture.State", Some(STATE_DESC)),
            )?,
            estimate: add(
                TOPIC_ESTIMATE,
                "posture.Estimate",
                schema_of::<StateMsg>("posture.Estimate", Some(ESTIMATE_DESC)),
            )?,
            measurement: add(
                TOPIC_MEASUREMENT,
                "posture.Measurement",
                schema_of::<StateMsg>("posture.Measurement", Some(MEASUREMENT_DESC)),
            )?,
            torque: add(
                TOPIC_TORQUE,
                "posture.Torque",
                schema_of::<TorqueMsg>("posture.Torque", None),
            )?,
            cop: add(
                TOPIC_COP,
                "posture.Cop",
                schema_of::<CopMsg>("posture.Cop", None),
            )?,
            noise: add(
                TOPIC_NOISE,
                "posture.Noise",
                schema_of::<NoiseMsg>("posture.Noise", None),
            )?,
            solver: add(
                TOPIC_SOLVER,
                "posture.SolverStatus",
                schema_of::<SolverMsg>("posture.SolverStatus", None),
            )?,
            body: add(TOPIC_BODY, SCENE_UPDATE_SCHEMA_NAME, scene_update_schema())?,
        };
        let perturbations = scenario_view::perturbations(scenario);
        let perturbation = if perturbations.is_empty() {
            None
        } else {
            Some(PerturbationChannel {
                id: add(
                    TOPIC_PERTURBATION,
                    "posture.Perturbation",
                    schema_of::<PerturbationMsg>("posture.Perturbation", None),
                )?,
                perturbations: perturbations.to_vec(),
                dt_s: scenario_view::dt_s(scenario),
            })
        };
        let mut meta = BTreeMap::new();
        meta.insert("tool".to_string(), provenance.tool.clone());
        meta.insert("tool_version".to_string(), provenance.tool_version.clone());
        meta.insert("git_revision".to_string(), provenance.git_revision.clone());
        meta.insert("scenario".to_string(), json(scenario)?);
        meta.insert("scenario_toml".to_string(), scenario.to_toml_string());
        meta.insert("units".to_string(), UNITS.to_string());
        writer.write_metadata(&Metadata {
            name: METADATA_RUN.to_string(),
            metadata: meta,
        })?;
        Ok(Self {
            writer,
            channels,
            body: scenario_view::body(scenario).clone(),
            noise_enters: scenario_view::noise_enters(scenario),
            options,
            buf: Vec::with_capacity(4096),
            perturbation,
        })
    }

    fn put<T: Serialize>(&mut self, channel_id: u16, r: &StepRecord, msg: &T) -> Result<()> {
        self.buf.clear();
        serde_json::to_writer(&mut self.buf, msg)
            .map_err(|e| IoError::Mcap(format!("cannot encode JSON: {e}")))?;
        let time = time_ns(r.t_s);
        let header = MessageHeader {
            channel_id,
            sequence: r.k as u32,
            log_time: time,
            publish_time: time,
        };
        self.writer.write_to_known_channel(&header, &self.buf)?;
        Ok(())
    }

    /// Write the eight messages of one step (nine in a run with perturbations).
    pub fn write_step(&mut self, r: &StepRecord) -> Result<()> {
        check_finite(r)?;
        let k = r.k as u64;
        let t_s = r.t_s;
        let c = &self.channels;
        let (state, estimate, measurement) = (c.state, c.estimate, c.measurement);
        let (torque, cop, noise, solver, body) = (c.torque, c.cop, c.noise, c.solver, c.body);
        self.put(state, r, &StateMsg::new(k, t_s, &r.state))?;
        self.put(estimate, r, &StateMsg::new(k, t_s, &r.estimate))?;
        self.put(measurement, r, &StateMsg::new(k, t_s, &r.measurement))?;
        let msg = TorqueMsg {
            k,
            t_s,
            commanded_ankle_nm: r.command[0],
            commanded_hip_nm: r.command[1],
            applied_ankle_nm: r.torque[0],
            applied_hip_nm: r.torque[1],
        };
        self.put(torque, r, &msg)?;
        let msg = CopMsg {
            k,
            t_s,
            plant_m: r.cop_m,
            linear_m: r.cop_linear_m,
            plant_mm: 1e3 * r.cop_m,
            linear_mm: 1e3 * r.cop_linear_m,
        };
        self.put(cop, r, &msg)?;
        let msg = NoiseMsg {
            k,
            t_s,
            process_enters: self.noise_enters,
            process: r.process_noise,
            sensor: r.sensor_noise,
        };
        self.put(noise, r, &msg)?;
        let s = &r.status;
        let msg = SolverMsg {
            k,
            t_s,
            backend: s.backend.into(),
            iterations: s.iterations as u64,
            decrement: Some(s.decrement).filter(|d| d.is_finite()),
            fell_back: s.fell_back,
            time_s: if self.options.zero_solver_time {
                0.0
            } else {
                s.time_s
            },
        };
        self.put(solver, r, &msg)?;
        let scene = scene_update(&self.body, r);
        self.put(body, r, &scene)?;
        if let Some(p) = &self.perturbation {
            let v = posture_sim::perturbation::values_at(&p.perturbations, t_s, p.dt_s);
            let msg = PerturbationMsg {
                k,
                t_s,
                ankle_nm: v[0],
                hip_nm: v[1],
                platform_m_s2: v[2],
                active: p.perturbations.iter().any(|q| q.active_at(t_s, p.dt_s)),
            };
            let id = p.id;
            self.put(id, r, &msg)?;
        }
        Ok(())
    }

    /// Write the [`METADATA_SUMMARY`] record and the summary section; hand back the output.
    pub fn finish(mut self, summary: &RunSummary) -> Result<W> {
        let mut meta = BTreeMap::new();
        meta.insert("summary".to_string(), json(summary)?);
        if let Some(curve) = &summary.sdf_curve {
            meta.insert("sdf_curve".to_string(), json(curve)?);
        }
        meta.insert("truncated".to_string(), summary.truncated.to_string());
        meta.insert("steps".to_string(), summary.steps.to_string());
        meta.insert("fell".to_string(), summary.fell.to_string());
        self.writer.write_metadata(&Metadata {
            name: METADATA_SUMMARY.to_string(),
            metadata: meta,
        })?;
        self.writer.finish()?;
        Ok(self.writer.into_inner())
    }
}

impl<W: Write + Seek> Recorder for McapRecorder<W> {
    fn record(&mut self, step: &StepRecord) -> std::result::Result<(), String> {
        self.write_step(step)
            .map_err(|e| format!("cannot write the MCAP file at step {}: {e}", step.k))
    }
}

/// An MCAP output `path` (parameter `name`) must be usable before anything is written: a
/// regular file in an existing directory ([`crate::check_seekable_output_file`]: not standard
/// output, a device or a FIFO, since MCAP is written with seeks), whose name ends in `.mcap` or
/// has no extension. MCAP bytes are written whatever the name says, so a name such as
/// `run.csv` or `run.json` is refused rather than filled with MCAP. The one check of the CLI's
/// `--out` and Python's `write_mcap`.
///
/// # Errors
/// [`IoError::InvalidOutput`] naming `name`, `path` and the reason.
pub fn check_mcap_output(name: &str, path: &Path) -> Result<()> {
    crate::atomic::check_seekable_output_file(name, path)?;
    match path.extension().and_then(|e| e.to_str()) {
        Some(e) if !e.eq_ignore_ascii_case("mcap") => Err(IoError::output(
            name,
            path,
            "an MCAP file is written, so its name must end in .mcap (or have no extension)",
        )),
        _ => Ok(()),
    }
}

/// Write `run` to the MCAP file `path` (complete or absent: under a temporary name, renamed
/// when complete). `path` must pass [`check_mcap_output`] (else [`IoError::InvalidOutput`]
/// naming `path`).
pub fn write_run(
    path: &Path,
    run: &RunFile,
    provenance: &Provenance,
    options: McapOptions,
) -> Result<()> {
    check_mcap_output("path", path)?;
    let mut rec = McapRecorder::new(
        AtomicFile::create_seekable(path)?,
        &run.scenario,
        provenance,
        options,
    )?;
    for k in 0..run.len() {
        rec.write_step(&run.step(k))?;
    }
    rec.finish(&run.summary)?.commit()
}

/// JSON has no NaN or infinity: a non-finite value of the trajectory is an error (the
/// closed loop stops diverging runs long before, so this means a bug, not a user error).
fn check_finite(r: &StepRecord) -> Result<()> {
    let all = r
        .state
        .iter()
        .chain(&r.estimate)
        .chain(&r.measurement)
        .chain(&r.command)
        .chain(&r.torque)
        .chain(&r.process_noise)
        .chain(&r.sensor_noise)
        .chain([&r.cop_m, &r.cop_linear_m, &r.t_s, &r.status.time_s]);
    for &value in all {
        if !value.is_finite() {
            return Err(IoError::NonFinite { value, t_s: r.t_s });
        }
    }
    Ok(())
}
