//! The local engine of `posture.sweep` (python/posture/_sweep.py): every scenario on a pool
//! of worker threads with the GIL released, as `simulate_many`, but each run's outcome kept
//! apart, so that a failure names the scenario that caused it, plus a progress count.

use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

use posture_sim::{RunSummary, Scenario, SimError, Trajectory};
use pyo3::prelude::*;
use pyo3::types::PyList;
use rayon::prelude::*;

use crate::convert::count;
use crate::errors::sim_err;
use crate::interrupt::run_interruptible_polling;
use crate::scenario::PyScenario;
use crate::simulate::result_object;

/// One run's outcome; `None` for a scenario skipped after another one failed.
type Outcome = Option<Result<(RunSummary, Trajectory), SimError>>;

/// Run ``scenarios`` in parallel on ``threads`` worker threads (0: one per core) with the GIL
/// released, as :func:`simulate_many` (the same runs, bit for bit), calling ``progress(done)``
/// (with the GIL, from the calling thread, about every 50 ms while the count grows). Private
/// engine of :func:`posture.sweep`; use that.
///
/// Raises the first failed scenario's error (``ValueError`` / ``SolverError``, as
/// :func:`simulate`) with the attribute ``scenario_index`` set to its position; the scenarios
/// not yet started when one fails are skipped.
#[pyfunction]
#[pyo3(signature = (scenarios, threads = 0, progress = None))]
pub fn _simulate_indexed<'py>(
    py: Python<'py>,
    scenarios: Vec<PyRef<'py, PyScenario>>,
    threads: i64,
    progress: Option<Py<PyAny>>,
) -> PyResult<Bound<'py, PyList>> {
    let threads = count("threads", threads, "an integer >= 0 (0: one per core)")?;
    let threads = posture_sim::limits::check_threads("threads", threads as u64).map_err(sim_err)?;
    let scs: Vec<Scenario> = scenarios.iter().map(|s| s.inner.clone()).collect();
    drop(scenarios);
    let pool = posture_sim::thread_pool(threads).map_err(sim_err)?;
    let done = AtomicUsize::new(0);
    let mut reported = 0;
    let poll = |py: Python<'_>| -> PyResult<()> {
        let n = done.load(Ordering::Relaxed);
        if let Some(cb) = &progress {
            if n != reported {
                reported = n;
                cb.call1(py, (n,))?;
            }
        }
        Ok(())
    };
    let outcomes: Vec<Outcome> = run_interruptible_polling(
        py,
        |stop: &AtomicBool| {
            pool.install(|| {
                scs.par_iter()
                    .map(|s| {
                        if stop.load(Ordering::Relaxed) {
                            return None;
                        }
                        let mut traj = Trajectory::default();
                        let r = posture_sim::run(s, &mut traj, Some(stop)).map(|sum| (sum, traj));
                        if r.is_err() {
                            stop.store(true, Ordering::Relaxed);
                        }
                        done.fetch_add(1, Ordering::Relaxed);
                        Some(r)
                    })
                    .collect()
            })
        },
        poll,
    )?;
    // The first failure in input order (a run stopped because another failed is not one).
    let mut runs = Vec::with_capacity(outcomes.len());
    let mut skipped = false;
    for (i, o) in outcomes.into_iter().enumerate() {
        match o {
            Some(Ok(run)) => runs.push(run),
            Some(Err(e)) => {
                let err = sim_err(e);
                err.value(py).setattr("scenario_index", i)?;
                return Err(err);
            }
            None => skipped = true,
        }
    }
    if skipped {
        // Cannot happen: a scenario is skipped only after another one failed.
        return Err(crate::errors::internal(
            "a scenario was skipped without a failure",
        ));
    }
    let list = PyList::empty(py);
    for ((summary, traj), sc) in runs.into_iter().zip(scs) {
        list.append(result_object(py, summary, traj, sc)?)?;
    }
    Ok(list)
}
