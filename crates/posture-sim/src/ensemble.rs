//! Ensembles: one scenario run with many seeds in parallel (rayon), and their statistics.

use std::sync::atomic::{AtomicBool, Ordering};

use serde::{Deserialize, Serialize};

use crate::closed_loop::{run, NullRecorder, RunSummary, Trajectory};
use crate::error::{Result, SimError};
use crate::scenario::Scenario;

/// Run `scenario` with seeds `scenario.seed, scenario.seed + 1, ..., + n - 1` on `threads`
/// worker threads (0: rayon's default, one per core). `progress` is called after each run
/// finishes (from worker threads). Results are in seed order, and each is identical to a
/// single run with that seed.
///
/// `n` must lie in `[1, MAX_SEEDS]` and `threads` in `[0, MAX_THREADS]`
/// ([`crate::limits`]); both are checked before anything is allocated.
pub fn run_ensemble(
    scenario: &Scenario,
    n: usize,
    threads: usize,
    progress: &(dyn Fn() + Sync),
) -> Result<Vec<RunSummary>> {
    run_ensemble_until(scenario, n, threads, progress, None)
}

/// [`run_ensemble`] that `stop` (set from another thread: a Ctrl-C handler, Python's signal
/// check) ends early: the run in progress on each worker stops after its current step and
/// the runs not started are skipped, so the result then holds fewer runs, the last ones
/// `truncated`. A caller that was interrupted usually discards it.
pub fn run_ensemble_until(
    scenario: &Scenario,
    n: usize,
    threads: usize,
    progress: &(dyn Fn() + Sync),
    stop: Option<&AtomicBool>,
) -> Result<Vec<RunSummary>> {
    crate::limits::check_seeds("seeds", n as u64)?;
    crate::limits::check_threads("threads", threads as u64)?;
    scenario.validate()?;
    let scenarios: Vec<Scenario> = (0..n as u64)
        .map(|i| Scenario {
            seed: scenario.seed.wrapping_add(i),
            ..scenario.clone()
        })
        .collect();
    par_map(&scenarios, threads, progress, stop, |s| {
        run(s, &mut NullRecorder, stop)
    })
}

/// Run several scenarios in parallel on `threads` worker threads (0: one per core); results
/// in input order. Only the summaries are kept.
pub fn run_many(
    scenarios: &[Scenario],
    threads: usize,
    progress: &(dyn Fn() + Sync),
) -> Result<Vec<RunSummary>> {
    par_map(scenarios, threads, progress, None, |s| {
        run(s, &mut NullRecorder, None)
    })
}

/// Like [`run_many`], keeping every run's whole trajectory in memory as well.
pub fn simulate_many(
    scenarios: &[Scenario],
    threads: usize,
    progress: &(dyn Fn() + Sync),
) -> Result<Vec<(RunSummary, Trajectory)>> {
    simulate_many_until(scenarios, threads, progress, None)
}

/// [`simulate_many`] that `stop` ends early, as [`run_ensemble_until`].
pub fn simulate_many_until(
    scenarios: &[Scenario],
    threads: usize,
    progress: &(dyn Fn() + Sync),
    stop: Option<&AtomicBool>,
) -> Result<Vec<(RunSummary, Trajectory)>> {
    par_map(scenarios, threads, progress, stop, |s| {
        let mut traj = Trajectory::default();
        let summary = run(s, &mut traj, stop)?;
        Ok((summary, traj))
    })
}

/// `f` over `scenarios` on a pool of `threads` workers (0: one per core), in input order;
/// once `stop` is set, the scenarios not yet started are skipped.
fn par_map<T: Send>(
    scenarios: &[Scenario],
    threads: usize,
    progress: &(dyn Fn() + Sync),
    stop: Option<&AtomicBool>,
    f: impl Fn(&Scenario) -> Result<T> + Sync,
) -> Result<Vec<T>> {
    use rayon::prelude::*;
    crate::limits::check_threads("threads", threads as u64)?;
    let stopped = || stop.is_some_and(|s| s.load(Ordering::Relaxed));
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| {
            SimError::invalid(
                "threads",
                threads,
                format!("a thread count the system can start ({e})"),
            )
        })?;
    pool.install(|| {
        let out: Result<Vec<Option<T>>> = scenarios
            .par_iter()
            .map(|s| {
                if stopped() {
                    return Ok(None);
                }
                let r = f(s);
                progress();
                r.map(Some)
            })
            .collect();
        Ok(out?.into_iter().flatten().collect())
    })
}

/// Mean and (sample) standard deviation of each scalar metric over an ensemble, with the same
/// keys as [`crate::closed_loop::Metrics`] flattened into `group.name` pairs.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EnsembleStats {
    /// Number of runs.
    pub runs: usize,
    /// Runs that fell.
    pub fell: usize,
    /// When each run that fell did, s, in seed order.
    pub fell_at_s: Vec<f64>,
    /// Mean of each metric (`{"ankle": {"mean_abs_deg": ..}, ..}`).
    pub mean: serde_json::Value,
    /// Sample standard deviation (divisor `n - 1`; 0 for one run) of each metric.
    pub std: serde_json::Value,
}

impl EnsembleStats {
    /// Statistics over `runs` (metrics that are absent in some run, such as an SDF fit of a run
    /// that fell early, are averaged over the runs that have them).
    pub fn of(runs: &[RunSummary]) -> Self {
        let values: Vec<serde_json::Value> = runs
            .iter()
            .map(|r| serde_json::to_value(&r.metrics).unwrap_or(serde_json::Value::Null))
            .collect();
        let (mean, std) = stats_tree(&values);
        Self {
            runs: runs.len(),
            fell: runs.iter().filter(|r| r.fell).count(),
            fell_at_s: runs.iter().filter_map(|r| r.fell_at_s).collect(),
            mean,
            std,
        }
    }
}

/// Mean and sample std of every numeric leaf of a list of JSON trees of the same shape.
fn stats_tree(values: &[serde_json::Value]) -> (serde_json::Value, serde_json::Value) {
    use serde_json::Value;
    let first = values.iter().find(|v| !v.is_null());
    match first {
        Some(Value::Object(map)) => {
            let mut m = serde_json::Map::new();
            let mut s = serde_json::Map::new();
            for key in map.keys() {
                let sub: Vec<Value> = values
                    .iter()
                    .map(|v| v.get(key).cloned().unwrap_or(Value::Null))
                    .collect();
                let (a, b) = stats_tree(&sub);
                m.insert(key.clone(), a);
                s.insert(key.clone(), b);
            }
            (Value::Object(m), Value::Object(s))
        }
        Some(Value::Number(_)) => {
            let xs: Vec<f64> = values.iter().filter_map(|v| v.as_f64()).collect();
            let n = xs.len() as f64;
            let mean = xs.iter().sum::<f64>() / n;
            let var = if xs.len() > 1 {
                xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0)
            } else {
                0.0
            };
            (serde_json::json!(mean), serde_json::json!(var.sqrt()))
        }
        _ => (Value::Null, Value::Null),
    }
}
