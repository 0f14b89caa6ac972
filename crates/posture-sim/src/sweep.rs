//! Perturbation-magnitude sweeps: the same perturbation at growing magnitudes, for several
//! controllers, and the strategy each uses (the ankle-to-hip strategy curve of the papers).
//!
//! For every controller the magnitudes run in increasing order of `|magnitude|`; the first
//! magnitude at which the body falls (any seed) is the controller's last row (its peaks are
//! those before the fall), and larger magnitudes are not run. Controllers run in parallel
//! (rayon, on a pool of `threads` workers), and so do the seeds of one magnitude. Seeds are
//! `seed, seed + 1, ...` of the base scenario, the same for every magnitude and controller
//! (common random numbers), so a sweep is deterministic per seed.
//!
//! With more than one seed a row's peaks, ratio and times are the **means over the seeds**
//! of the per-seed values ([`crate::response`]); `fell` is whether any seed fell, `fell_at_s`
//! the earliest fall, and `fell_seeds` how many fell.

use serde::{Deserialize, Serialize};

use std::sync::atomic::AtomicBool;

use crate::closed_loop::{run_to_end, NullRecorder};
use crate::error::{Result, SimError};
use crate::perturbation::{Perturbation, PerturbationChannel, PerturbationKind};
use crate::scenario::{ControllerKind, Scenario};

/// What to sweep.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SweepSpec {
    /// Channel of the perturbation.
    pub channel: PerturbationChannel,
    /// Kind of the perturbation.
    pub kind: PerturbationKind,
    /// Start, s.
    pub start_s: f64,
    /// Duration, s.
    pub duration_s: f64,
    /// Frequency of a sine, Hz.
    pub frequency_hz: Option<f64>,
    /// Magnitudes (N m or m/s²), run in increasing `|magnitude|`.
    pub magnitudes: Vec<f64>,
    /// Controllers.
    pub controllers: Vec<ControllerKind>,
    /// Seeds per magnitude (>= 1).
    pub seeds: usize,
}

/// One row of the strategy table.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SweepRow {
    /// Magnitude, N m or m/s².
    pub magnitude: f64,
    /// Controller name (`lqr`, `nqr`).
    pub controller: String,
    /// Peak ankle angle deviation, deg, signed (mean over seeds).
    pub peak_ankle_deg: f64,
    /// Peak hip angle deviation, deg, signed (mean over seeds).
    pub peak_hip_deg: f64,
    /// Peak COP excursion, mm, signed (mean over seeds).
    pub peak_cop_mm: f64,
    /// `|peak hip| / |peak ankle|` (mean over seeds).
    pub hip_ankle_ratio: f64,
    /// Time to the ankle peak, s (mean over seeds).
    pub time_to_peak_ankle_s: f64,
    /// Time to the hip peak, s (mean over seeds).
    pub time_to_peak_hip_s: f64,
    /// Settling time, s (mean over the seeds that settled; `None` when none did).
    pub settling_time_s: Option<f64>,
    /// Any seed fell.
    pub fell: bool,
    /// Earliest fall, s.
    pub fell_at_s: Option<f64>,
    /// Seeds run.
    pub seeds: usize,
    /// Seeds that fell.
    pub fell_seeds: usize,
}

/// The time course of one row's first seed, for plots.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SweepTrace {
    /// Magnitude.
    pub magnitude: f64,
    /// Controller name.
    pub controller: String,
    /// Time, s.
    pub t_s: Vec<f64>,
    /// Ankle angle, deg.
    pub theta1_deg: Vec<f64>,
    /// Hip angle, deg.
    pub theta2_deg: Vec<f64>,
    /// Plant COP, mm.
    pub cop_mm: Vec<f64>,
}

/// The result of a sweep: rows per controller in increasing magnitude (controllers in the
/// order given), and with `traces` the first seed's time courses in the same order.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SweepResult {
    /// The strategy table.
    pub rows: Vec<SweepRow>,
    /// Time courses (empty unless asked for).
    pub traces: Vec<SweepTrace>,
}

/// Name of a controller as the rows give it.
pub fn controller_name(k: ControllerKind) -> String {
    k.name().to_string()
}

impl SweepSpec {
    /// Check the spec (with the base scenario's `dt`); errors name the parameter.
    pub fn validate(&self, dt_s: f64) -> Result<()> {
        if self.magnitudes.is_empty() {
            return Err(SimError::invalid(
                "magnitudes",
                "(none)",
                "at least one magnitude",
            ));
        }
        if self.controllers.is_empty() {
            return Err(SimError::invalid(
                "controllers",
                "(none)",
                "at least one controller",
            ));
        }
        if self.seeds == 0 {
            return Err(SimError::invalid("seeds", 0, "an integer >= 1"));
        }
        for (i, &m) in self.magnitudes.iter().enumerate() {
            self.perturbation(m)
                .validate_with_dt(&format!("magnitudes[{i}]"), dt_s)?;
        }
        Ok(())
    }

    /// The perturbation at magnitude `m`.
    pub fn perturbation(&self, m: f64) -> Perturbation {
        Perturbation {
            kind: self.kind,
            channel: self.channel,
            magnitude: m,
            start_s: self.start_s,
            duration_s: self.duration_s,
            frequency_hz: self.frequency_hz,
        }
    }

    /// The magnitudes in the order they run.
    pub fn ordered_magnitudes(&self) -> Vec<f64> {
        let mut m = self.magnitudes.clone();
        m.sort_by(|a, b| a.abs().total_cmp(&b.abs()));
        m
    }
}

/// Run the sweep on `base` (its own perturbations are replaced by the swept one; its seed is
/// the first seed). `progress` is called after every run (from worker threads); `traces`
/// keeps the first seed's time courses. `threads` as in [`crate::run_ensemble`].
pub fn run_sweep(
    base: &Scenario,
    spec: &SweepSpec,
    threads: usize,
    traces: bool,
    progress: &(dyn Fn() + Sync),
) -> Result<SweepResult> {
    run_sweep_until(base, spec, threads, traces, progress, None)
}

/// [`run_sweep`] that `stop` (a Ctrl-C handler's flag, Python's signal check) ends: every run
/// in progress stops within a step (a Newton iteration for the NQR), the runs not started are
/// skipped, and the sweep is [`SimError::Interrupted`], never a
/// table of truncated runs.
pub fn run_sweep_until(
    base: &Scenario,
    spec: &SweepSpec,
    threads: usize,
    traces: bool,
    progress: &(dyn Fn() + Sync),
    stop: Option<&AtomicBool>,
) -> Result<SweepResult> {
    use rayon::prelude::*;
    let cancel = posture_core::Cancel::from_option(stop);
    base.validate()?;
    spec.validate(base.timing.dt_s)?;
    crate::limits::check_seed_range("seed", base.seed, spec.seeds as u64)?;
    let pool = crate::thread_pool(threads)?;
    let magnitudes = spec.ordered_magnitudes();
    let per_controller: Vec<Result<(Vec<SweepRow>, Vec<SweepTrace>)>> = pool.install(|| {
        spec.controllers
            .par_iter()
            .map(|&kind| {
                let mut rows = Vec::new();
                let mut tr = Vec::new();
                for &m in &magnitudes {
                    let mut sc = base.clone();
                    sc.set_controller_kind(kind);
                    sc.perturbation = vec![spec.perturbation(m)];
                    sc.validate()?;
                    let runs: Vec<Result<_>> = (0..spec.seeds as u64)
                        .into_par_iter()
                        .map(|i| {
                            let s = Scenario {
                                seed: sc.seed.wrapping_add(i),
                                ..sc.clone()
                            };
                            cancel.check()?;
                            let out = if i == 0 && traces {
                                let mut t = crate::Trajectory::default();
                                run_to_end(&s, &mut t, stop).map(|sum| (sum, Some(t)))
                            } else {
                                run_to_end(&s, &mut NullRecorder, stop).map(|sum| (sum, None))
                            };
                            progress();
                            out
                        })
                        .collect();
                    let runs: Vec<_> = runs.into_iter().collect::<Result<_>>()?;
                    let row = row_of(m, kind, &runs.iter().map(|r| &r.0).collect::<Vec<_>>());
                    if let Some(Some(t)) = runs.first().map(|r| &r.1) {
                        tr.push(SweepTrace {
                            magnitude: m,
                            controller: controller_name(kind),
                            t_s: t.t_s.clone(),
                            theta1_deg: t.state.iter().map(|x| x[0].to_degrees()).collect(),
                            theta2_deg: t.state.iter().map(|x| x[1].to_degrees()).collect(),
                            cop_mm: t.cop_m.iter().map(|c| 1e3 * c).collect(),
                        });
                    }
                    let fell = row.fell;
                    rows.push(row);
                    if fell {
                        break;
                    }
                }
                Ok((rows, tr))
            })
            .collect()
    });
    let mut out = SweepResult {
        rows: Vec::new(),
        traces: Vec::new(),
    };
    for r in per_controller {
        let (rows, tr) = r?;
        out.rows.extend(rows);
        out.traces.extend(tr);
    }
    Ok(out)
}

fn row_of(m: f64, kind: ControllerKind, runs: &[&crate::RunSummary]) -> SweepRow {
    let resp: Vec<&crate::response::PerturbationResponse> = runs
        .iter()
        .filter_map(|r| r.response.as_ref().and_then(|v| v.first()))
        .collect();
    let mean = |f: &dyn Fn(&crate::response::PerturbationResponse) -> f64| {
        resp.iter().map(|r| f(r)).sum::<f64>() / resp.len().max(1) as f64
    };
    let settled: Vec<f64> = resp.iter().filter_map(|r| r.settling_time_s).collect();
    let fell_at = runs
        .iter()
        .filter_map(|r| r.fell_at_s)
        .fold(None, |a: Option<f64>, t| Some(a.map_or(t, |a| a.min(t))));
    SweepRow {
        magnitude: m,
        controller: controller_name(kind),
        peak_ankle_deg: mean(&|r| r.peak_ankle_deg),
        peak_hip_deg: mean(&|r| r.peak_hip_deg),
        peak_cop_mm: mean(&|r| r.peak_cop_mm),
        hip_ankle_ratio: mean(&|r| r.hip_ankle_ratio),
        time_to_peak_ankle_s: mean(&|r| r.time_to_peak_ankle_s),
        time_to_peak_hip_s: mean(&|r| r.time_to_peak_hip_s),
        settling_time_s: (!settled.is_empty())
            .then(|| settled.iter().sum::<f64>() / settled.len() as f64),
        fell: runs.iter().any(|r| r.fell),
        fell_at_s: fell_at,
        seeds: runs.len(),
        fell_seeds: runs.iter().filter(|r| r.fell).count(),
    }
}
