//! The local engine of `posture.sweep` (python/posture/_sweep.py): every scenario on a pool
//! of worker threads with the GIL released, as `simulate_many`, but each run's outcome kept
//! apart, so that a failure names the scenario that caused it, plus a progress count.

use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

use posture_sim::{RunOutcome, Scenario};
use pyo3::prelude::*;
use pyo3::types::PyList;

use crate::convert::{count, Int};
use crate::errors::sim_err;
use crate::interrupt::run_interruptible_polling;
use crate::scenario::PyScenario;
use crate::simulate::result_object;

/// Run ``scenarios`` in parallel on ``threads`` worker threads (0: one per core) with the GIL
/// released, as :func:`simulate_many` (the same runs, bit for bit), calling ``progress(done)``
/// (with the GIL, from the calling thread, about every 50 ms while the count grows). Private
/// engine of :func:`posture.sweep`; use that.
///
/// Raises the first failed scenario's error (``ValueError`` / ``SolverError``, as
/// :func:`simulate`) with the attribute ``scenario_index`` set to its position; the scenarios
/// not yet started when one fails are skipped.
#[pyfunction]
#[pyo3(signature = (scenarios, threads = Int::Small(0), progress = None), text_signature = "(scenarios, threads=0, progress=None)")]
pub fn _simulate_indexed<'py>(
    py: Python<'py>,
    scenarios: Vec<PyRef<'py, PyScenario>>,
    threads: Int,
    progress: Option<Py<PyAny>>,
) -> PyResult<Bound<'py, PyList>> {
    let threads = count("threads", threads, "an integer >= 0 (0: one per core)")?;
    let threads = posture_sim::limits::check_threads("threads", threads as u64).map_err(sim_err)?;
    let scs: Vec<Scenario> = scenarios.iter().map(|s| s.inner.clone()).collect();
    drop(scenarios);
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
    let count_one = || {
        done.fetch_add(1, Ordering::Relaxed);
    };
    let outcomes: Vec<RunOutcome> = run_interruptible_polling(
        py,
        |stop: &AtomicBool| posture_sim::simulate_each(&scs, threads, &count_one, stop),
        poll,
    )?
    .map_err(sim_err)?;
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
