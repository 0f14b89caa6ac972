//! Ensembles: one scenario run with many seeds in parallel (rayon), and their statistics.

use std::sync::atomic::{AtomicBool, Ordering};

use serde::{Deserialize, Serialize};

use posture_metrics::{CopAxisMetrics, JointMetrics};

use crate::closed_loop::{run, Metrics, NullRecorder, RunSummary, Trajectory};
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
    crate::limits::check_seed_range("seed", scenario.seed, n as u64)?;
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

/// One scenario's outcome in [`simulate_each`]: `None` when it was not started.
pub type RunOutcome = Option<Result<(RunSummary, Trajectory)>>;

/// Every scenario's own outcome, in input order, for a caller that must say which scenario
/// failed (Python's `posture.sweep`): `Some(Ok(run))`, `Some(Err(e))` for a run that failed,
/// or `None` for a scenario not started because `stop` was set. A failed run sets `stop`, so
/// the runs in progress end after their current step (their outcome is then a `truncated`
/// run, not an error) and the rest are skipped; the first `Some(Err)` in input order is the
/// failure to report. `progress` is called after each run that started. The runs are those
/// of [`simulate_many`], bit for bit. Errors of its own: an invalid `threads`.
pub fn simulate_each(
    scenarios: &[Scenario],
    threads: usize,
    progress: &(dyn Fn() + Sync),
    stop: &AtomicBool,
) -> Result<Vec<RunOutcome>> {
    use rayon::prelude::*;
    crate::limits::check_threads("threads", threads as u64)?;
    let pool = thread_pool(threads)?;
    Ok(pool.install(|| {
        scenarios
            .par_iter()
            .map(|s| {
                if stop.load(Ordering::Relaxed) {
                    return None;
                }
                let mut traj = Trajectory::default();
                let r = run(s, &mut traj, Some(stop)).map(|summary| (summary, traj));
                if r.is_err() {
                    stop.store(true, Ordering::Relaxed);
                }
                progress();
                Some(r)
            })
            .collect()
    }))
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
    let pool = thread_pool(threads_within_memory(scenarios, threads))?;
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

/// Most memory the runs of an ensemble in flight together may take for their summaries'
/// series, bytes (512 MiB): each run keeps [`SUMMARY_BYTES_PER_STEP`] per step until it ends,
/// so sixteen 24 h runs at once took 16 x 0.55 GB. Fewer workers run long runs; the results
/// do not depend on how many run at once.
pub const ENSEMBLE_MEMORY_BYTES: usize = 512 << 20;

/// Memory a run keeps per step for its summary's metrics until it ends, bytes: five `f64`
/// series (40 bytes), up to twice that while they grow.
pub const SUMMARY_BYTES_PER_STEP: usize = 80;

/// `threads` (0: one per core), fewer when the longest of `scenarios` run that many at once
/// would keep more than [`ENSEMBLE_MEMORY_BYTES`]; at least one.
fn threads_within_memory(scenarios: &[Scenario], threads: usize) -> usize {
    let longest = scenarios.iter().map(Scenario::steps).max().unwrap_or(0);
    let per_run = longest.saturating_mul(SUMMARY_BYTES_PER_STEP).max(1);
    let fit = (ENSEMBLE_MEMORY_BYTES / per_run).max(1);
    let wanted = if threads == 0 {
        rayon::current_num_threads()
    } else {
        threads
    };
    if wanted <= fit {
        threads
    } else {
        fit
    }
}

/// A rayon pool of `threads` workers (0: one per core); an invalid `threads` when the system
/// cannot start it. The one pool builder of every parallel run (ensembles, sweeps, fits,
/// reproduction studies, Python's `sweep`).
pub fn thread_pool(threads: usize) -> Result<rayon::ThreadPool> {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| {
            SimError::invalid(
                "threads",
                threads,
                format!("a thread count the system can start ({e})"),
            )
        })
}

/// Mean and (sample) standard deviation of each scalar metric over an ensemble, with the
/// same names as [`Metrics`] (`mean.ankle.mean_abs_deg`, `std.cop.rms_mm`, ...).
///
/// Every field of the per-joint and COP metrics is averaged over all runs (a fallen run
/// contributes the metrics of its samples before the fall, as in its own summary). The SDF fit
/// is summarized by its four scalar results over the runs that have one (`sdf_runs`; a run
/// too short to fit has none); `mean.sdf` is absent when no run has a fit.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EnsembleStats {
    /// Number of runs.
    pub runs: usize,
    /// Runs that fell.
    pub fell: usize,
    /// When each run that fell did, s, in seed order.
    pub fell_at_s: Vec<f64>,
    /// Runs with an SDF fit (the runs `mean.sdf` and `std.sdf` are taken over).
    pub sdf_runs: usize,
    /// Mean of each metric.
    pub mean: EnsembleMetrics,
    /// Sample standard deviation of each metric (divisor `n - 1`). Undefined (NaN; `null` in
    /// JSON, `n/a` in the CLI's table) for one run, and for the SDF with fewer than two fits:
    /// one seed says nothing about the spread over seeds.
    pub std: EnsembleMetrics,
}

/// One statistic (mean or standard deviation) of every scalar metric, see [`EnsembleStats`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct EnsembleMetrics {
    /// Ankle metrics, see [`JointMetrics`].
    pub ankle: JointMetrics,
    /// Hip metrics.
    pub hip: JointMetrics,
    /// AP COP metrics, see [`CopAxisMetrics`].
    pub cop: CopAxisMetrics,
    /// The SDF fit's scalar results, over the runs that have a fit.
    pub sdf: Option<SdfStats>,
}

/// The scalar results of a stabilogram-diffusion fit (see [`posture_metrics::SdfFit`]), as
/// averaged over an ensemble.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SdfStats {
    /// Critical time, s.
    pub critical_time_s: f64,
    /// SDF at the critical time, mm².
    pub critical_msd_mm2: f64,
    /// Short-term diffusion coefficient, mm²/s.
    pub d_short_mm2_s: f64,
    /// Long-term diffusion coefficient, mm²/s.
    pub d_long_mm2_s: f64,
}

/// Mean and sample standard deviation of `xs` (divisor `n - 1`; std NaN, undefined, for one
/// value; both NaN for none).
fn mean_std(xs: impl Iterator<Item = f64> + Clone) -> (f64, f64) {
    let n = xs.clone().count() as f64;
    let mean = xs.clone().sum::<f64>() / n;
    let var = if n > 1.0 {
        xs.map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0)
    } else {
        f64::NAN
    };
    (mean, var.sqrt())
}

/// `(mean, std)` of a struct of `f64` fields over `items`, field by field. The field list is
/// the struct's whole literal, so a field added to the struct and not here fails to compile.
macro_rules! field_stats {
    ($items:expr, $ty:ident { $($field:ident),* $(,)? }) => {{
        let items = &$items;
        let mut mean = $ty { $($field: 0.0),* };
        let mut std = mean;
        $(
            (mean.$field, std.$field) = mean_std(items.iter().map(|x| x.$field));
        )*
        (mean, std)
    }};
}

impl EnsembleStats {
    /// Statistics over `runs`.
    pub fn of(runs: &[RunSummary]) -> Self {
        let joint = |pick: fn(&Metrics) -> JointMetrics| {
            let items: Vec<JointMetrics> = runs.iter().map(|r| pick(&r.metrics)).collect();
            field_stats!(
                items,
                JointMetrics {
                    mean_abs_deg,
                    l2_over_n_deg,
                    max_abs_deg,
                    rms_deg,
                    energy_j,
                    sd_deg
                }
            )
        };
        let (ankle_mean, ankle_std) = joint(|m| m.ankle);
        let (hip_mean, hip_std) = joint(|m| m.hip);
        let cops: Vec<CopAxisMetrics> = runs.iter().map(|r| r.metrics.cop).collect();
        let (cop_mean, cop_std) = field_stats!(
            cops,
            CopAxisMetrics {
                rms_mm,
                range_mm,
                mean_speed_mm_s,
                mean_freq_hz
            }
        );
        let fits: Vec<SdfStats> = runs
            .iter()
            .filter_map(|r| r.metrics.sdf.as_ref())
            .map(|f| SdfStats {
                critical_time_s: f.critical_time_s,
                critical_msd_mm2: f.critical_msd_mm2,
                d_short_mm2_s: f.d_short_mm2_s,
                d_long_mm2_s: f.d_long_mm2_s,
            })
            .collect();
        let (sdf_mean, sdf_std) = if fits.is_empty() {
            (None, None)
        } else {
            let (m, s) = field_stats!(
                fits,
                SdfStats {
                    critical_time_s,
                    critical_msd_mm2,
                    d_short_mm2_s,
                    d_long_mm2_s
                }
            );
            (Some(m), Some(s))
        };
        Self {
            runs: runs.len(),
            fell: runs.iter().filter(|r| r.fell).count(),
            fell_at_s: runs.iter().filter_map(|r| r.fell_at_s).collect(),
            sdf_runs: fits.len(),
            mean: EnsembleMetrics {
                ankle: ankle_mean,
                hip: hip_mean,
                cop: cop_mean,
                sdf: sdf_mean,
            },
            std: EnsembleMetrics {
                ankle: ankle_std,
                hip: hip_std,
                cop: cop_std,
                sdf: sdf_std,
            },
        }
    }
}

#[cfg(test)]
mod tests {

    /// Long runs run fewer at once, so that their summaries' series stay within
    /// ENSEMBLE_MEMORY_BYTES (sixteen 24 h runs took 16 x 0.55 GB); short ones as asked.
    #[test]
    fn long_runs_run_fewer_at_once() {
        let mut day = Scenario::default();
        day.timing.duration_s = 86_400.0;
        day.timing.dt_s = 0.01;
        let many = vec![day.clone(); 16];
        assert_eq!(threads_within_memory(&many, 16), 1);
        assert_eq!(threads_within_memory(&many, 0), 1);
        let mut hours = day.clone();
        hours.timing.duration_s = 8.0 * 3600.0;
        let n = threads_within_memory(&vec![hours; 16], 16);
        assert!(
            n * 2_880_000 * SUMMARY_BYTES_PER_STEP <= ENSEMBLE_MEMORY_BYTES && n == 2,
            "{n}"
        );
        let minute = Scenario::default();
        assert_eq!(threads_within_memory(&vec![minute.clone(); 16], 16), 16);
        assert_eq!(threads_within_memory(&vec![minute; 16], 0), 0);
    }

    use super::*;

    /// Short runs of the default scenario with seeds 0.., the second one invalid when `bad`.
    fn scenarios(bad: bool) -> Vec<Scenario> {
        (0..3)
            .map(|i| {
                let mut s = Scenario::default();
                s.timing.duration_s = 0.5;
                s.seed = i;
                if bad && i == 1 {
                    s.timing.duration_s = -1.0;
                }
                s
            })
            .collect()
    }

    /// The trajectories of `simulate_each` are those of `simulate_many`, bit for bit, in
    /// input order, and `progress` counts every run.
    #[test]
    fn simulate_each_runs_are_those_of_simulate_many() {
        let scs = scenarios(false);
        let many = simulate_many(&scs, 2, &|| {}).unwrap();
        let count = std::sync::atomic::AtomicUsize::new(0);
        let stop = AtomicBool::new(false);
        let each = simulate_each(
            &scs,
            2,
            &|| {
                count.fetch_add(1, Ordering::Relaxed);
            },
            &stop,
        )
        .unwrap();
        assert_eq!(each.len(), 3);
        assert_eq!(count.load(Ordering::Relaxed), 3);
        assert!(!stop.load(Ordering::Relaxed));
        for (e, (m_summary, m_traj)) in each.into_iter().zip(many) {
            let (summary, traj) = e.expect("started").expect("ran");
            // Everything but the measured solver times.
            assert_eq!(traj.state, m_traj.state);
            assert_eq!(traj.torque, m_traj.torque);
            assert_eq!(traj.cop_m, m_traj.cop_m);
            assert_eq!(summary.metrics, m_summary.metrics);
        }
    }

    /// A failing scenario's error stays at its index and sets `stop`; on one thread the
    /// scenario after it is then not started.
    #[test]
    fn simulate_each_keeps_the_failure_at_its_index_and_stops() {
        let stop = AtomicBool::new(false);
        let each = simulate_each(&scenarios(true), 1, &|| {}, &stop).unwrap();
        assert!(matches!(each[0], Some(Ok(_))));
        let err = match &each[1] {
            Some(Err(e)) => e.to_string(),
            other => panic!("expected the error of scenario 1, got {other:?}"),
        };
        assert!(err.contains("duration"), "{err}");
        assert!(each[2].is_none(), "scenario 2 started after the failure");
        assert!(stop.load(Ordering::Relaxed));
        assert!(simulate_each(&scenarios(false), MAX_THREADS_PLUS_ONE, &|| {}, &stop).is_err());
    }

    const MAX_THREADS_PLUS_ONE: usize = crate::limits::MAX_THREADS + 1;
}
