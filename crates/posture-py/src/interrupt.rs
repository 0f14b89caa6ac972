//! Long calls that Ctrl-C stops: the work runs on a worker thread with the GIL released,
//! while the calling thread waits for it and, every [`SIGNAL_POLL_MS`], takes the GIL back
//! briefly to run Python's signal handlers (`Python::check_signals`). When a handler raises
//! (Ctrl-C's `KeyboardInterrupt`), the work's stop flag is set (the closed loop and the
//! ensembles stop after their current step), the worker is joined, and that exception is
//! returned, so `except KeyboardInterrupt` catches it as for any Python code.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc;
use std::time::Duration;

use pyo3::prelude::*;

/// How often a waiting call checks for signals, ms (Ctrl-C is answered within about this).
pub const SIGNAL_POLL_MS: u64 = 50;

/// Run `work(stop)` on a worker thread with the GIL released; a Python signal handler that
/// raises while it runs sets `stop` and its exception is returned (see the module docs). A
/// panic of the work is resumed on the calling thread (pyo3 turns it into `PanicException`).
pub fn run_interruptible<T: Send>(
    py: Python<'_>,
    work: impl FnOnce(&AtomicBool) -> T + Send,
) -> PyResult<T> {
    run_interruptible_polling(py, work, |_| Ok(()))
}

/// [`run_interruptible`] that also calls `poll` (with the GIL) at every signal check, after
/// the signal handlers; an error of `poll` stops the work as a raising handler does (for a
/// progress callback that raises).
pub fn run_interruptible_polling<T: Send>(
    py: Python<'_>,
    work: impl FnOnce(&AtomicBool) -> T + Send,
    mut poll: impl FnMut(Python<'_>) -> PyResult<()> + Send,
) -> PyResult<T> {
    let stop = AtomicBool::new(false);
    let (result, raised) = py.allow_threads(|| {
        std::thread::scope(|scope| {
            let (done_tx, done_rx) = mpsc::channel::<()>();
            let stop = &stop;
            let worker = scope.spawn(move || {
                let out = work(stop);
                let _ = done_tx.send(());
                out
            });
            let mut raised: Option<PyErr> = None;
            loop {
                match done_rx.recv_timeout(Duration::from_millis(SIGNAL_POLL_MS)) {
                    Ok(()) | Err(mpsc::RecvTimeoutError::Disconnected) => break,
                    Err(mpsc::RecvTimeoutError::Timeout) => {
                        if raised.is_none() {
                            if let Err(e) =
                                Python::with_gil(|py| py.check_signals().and_then(|()| poll(py)))
                            {
                                stop.store(true, Ordering::SeqCst);
                                raised = Some(e);
                            }
                        }
                    }
                }
            }
            (worker.join(), raised)
        })
    });
    if let Some(e) = raised {
        return Err(e);
    }
    match result {
        Ok(v) => Ok(v),
        Err(panic) => std::panic::resume_unwind(panic),
    }
}
