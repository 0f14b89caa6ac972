//! Issue #32, class 1: every solver limit a scenario can set is bounded, and a run's stop flag
//! reaches inside the NQR's Newton loop, so that Ctrl-C / SIGTERM stop even a run whose
//! single controller step is long.

use std::sync::atomic::AtomicBool;

use posture_sim::limits::{
    MAX_BACKTRACKS, MAX_FALLBACK_ITERATIONS, MAX_NEWTON_ITERATIONS, MAX_RICCATI_ITERATIONS,
    NEWTON_TOLERANCE_RANGE,
};
use posture_sim::{run, run_to_end, ControllerKind, ErrorKind, NullRecorder, Scenario};

fn nqr() -> Scenario {
    let mut s = Scenario::default();
    s.set_controller_kind(ControllerKind::Nqr);
    s
}

/// The error of validating `s`, which must be bad input naming `name` and quoting `valid`.
fn refused(s: &Scenario, name: &str, valid: &str) {
    let e = s.validate().expect_err(name);
    assert_eq!(e.kind(), ErrorKind::BadInput, "{e}");
    let m = e.to_string();
    assert!(m.contains(name) && m.contains(valid), "{name}: {m}");
}

#[test]
fn unbounded_solver_settings_are_refused_by_their_toml_key() {
    let mut s = nqr();
    s.controller.nqr.newton.max_iterations = 1_000_000_000;
    refused(
        &s,
        "invalid controller.nqr.newton.max_iterations = 1000000000",
        &MAX_NEWTON_ITERATIONS.to_string(),
    );
    s.controller.nqr.newton.max_iterations = MAX_NEWTON_ITERATIONS;
    s.validate().unwrap();

    let mut s = nqr();
    s.controller.nqr.newton.tolerance = 0.0;
    refused(&s, "invalid controller.nqr.newton.tolerance = 0", "1e-16");
    s.controller.nqr.newton.tolerance = NEWTON_TOLERANCE_RANGE.0;
    s.validate().unwrap();
    s.controller.nqr.newton.tolerance = 2.0;
    refused(&s, "controller.nqr.newton.tolerance", "1e-16");

    let mut s = nqr();
    s.controller.nqr.line_search.max_backtracks = MAX_BACKTRACKS + 1;
    refused(
        &s,
        "controller.nqr.line_search.max_backtracks",
        &MAX_BACKTRACKS.to_string(),
    );

    let mut s = nqr();
    s.controller.nqr.fallback.max_iterations = u32::MAX;
    refused(
        &s,
        "controller.nqr.fallback.max_iterations",
        &MAX_FALLBACK_ITERATIONS.to_string(),
    );

    let mut s = Scenario::default();
    s.controller.riccati.max_iter = 1_000_000_000;
    refused(
        &s,
        "invalid controller.riccati.max_iter = 1000000000",
        &MAX_RICCATI_ITERATIONS.to_string(),
    );
}

#[test]
fn a_run_that_must_be_complete_is_an_interruption_when_stopped() {
    let s = Scenario::default();
    let stop = AtomicBool::new(true);
    let e = run_to_end(&s, &mut NullRecorder, Some(&stop)).unwrap_err();
    assert_eq!(e.kind(), ErrorKind::Interrupted, "{e}");
    let summary = run(&s, &mut NullRecorder, Some(&stop)).unwrap();
    assert!(summary.truncated);
    let done = run_to_end(&s, &mut NullRecorder, None).unwrap();
    assert!(!done.truncated);
}
