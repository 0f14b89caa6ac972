//! Issue 32, class 8: no meaningless result is presented as a result. A motionless recording
//! is not fitted, a perturbation that starts after the run ends is refused, the human tables
//! print an undefined metric as `n/a` (never `NaN`), one seed has no standard deviation, and
//! the seeds of an ensemble never wrap from 2^64 - 1 to 0.

mod common;

use std::process::Output;

use common::{assert_exit_2_naming, assert_success, run, stderr, tmpdir};

fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

/// Succeeded, and its table has no `NaN`/`inf` but the `n/a` marker.
#[track_caller]
fn table_marks_undefined(o: &Output, what: &str) -> String {
    assert_success(o);
    let t = stdout(o);
    assert!(!t.contains("NaN"), "{what}: NaN printed as a value:\n{t}");
    for w in t.split(|c: char| c.is_whitespace() || c == ',') {
        assert!(
            !["inf", "-inf"].contains(&w),
            "{what}: `{w}` printed as a value:\n{t}"
        );
    }
    assert!(t.contains("n/a"), "{what}: no n/a marker:\n{t}");
    t
}

/// A CSV recording of `n` samples at 100 Hz whose COP never moves.
fn motionless_csv(tag: &str) -> std::path::PathBuf {
    let d = tmpdir(tag);
    let p = d.join("still.csv");
    let mut s = String::from("t,copx,copy\n");
    for i in 0..2000 {
        s.push_str(&format!("{},0.01,0.02\n", i as f64 / 100.0));
    }
    std::fs::write(&p, s).unwrap();
    p
}

#[test]
fn a_motionless_recording_is_not_fitted() {
    let p = motionless_csv("still-fit");
    let f = p.to_str().unwrap();
    let o = run(&[
        "fit", f, "--rate", "100", "--cop-ap", "copx", "--cop-ml", "copy", "--budget", "2",
        "--seeds", "1",
    ]);
    assert_exit_2_naming(&o, "still.csv");
    let e = stderr(&o);
    assert!(e.contains("recording") && e.contains("motionless"), "{e}");
    assert!(!stdout(&o).contains("Objective"), "{}", stdout(&o));
}

#[test]
fn a_perturbation_after_the_run_is_refused() {
    let o = run(&[
        "simulate",
        "--duration",
        "2",
        "--perturb",
        "ankle:pulse:10:100:0.2",
    ]);
    assert_exit_2_naming(&o, "--perturb");
    assert!(stderr(&o).contains("timing.duration_s"), "{}", stderr(&o));
    let o = run(&[
        "perturb",
        "--channel",
        "ankle",
        "--magnitudes",
        "10",
        "--duration",
        "0.2",
        "--run-duration",
        "0.5",
    ]);
    assert_exit_2_naming(&o, "--run-duration");
    // One step before the end is still a perturbation (it acts for that step).
    let o = run(&[
        "simulate",
        "--duration",
        "2",
        "--perturb",
        "ankle:pulse:10:1.99:0.2",
    ]);
    assert_success(&o);
}

#[test]
fn undefined_metrics_print_as_a_marker() {
    // One step: no speed, no frequency.
    let o = run(&["simulate", "--duration", "0.01"]);
    let t = table_marks_undefined(&o, "simulate --duration 0.01");
    assert!(t.contains("mean speed n/a mm/s"), "{t}");
    // The JSON of the same run gives null.
    let o = run(&["simulate", "--duration", "0.01", "--json"]);
    assert_success(&o);
    let j: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert!(
        j["summary"]["metrics"]["cop"]["mean_speed_mm_s"].is_null(),
        "{}",
        j["summary"]["metrics"]["cop"]
    );
    // A run that falls at its first step.
    let o = run(&[
        "simulate",
        "--initial-state",
        "0.9,0,0,0",
        "--duration",
        "1",
    ]);
    table_marks_undefined(&o, "a fall at once");
    // A constant COP.
    let p = motionless_csv("still-analyze");
    let o = run(&[
        "analyze",
        p.to_str().unwrap(),
        "--rate",
        "100",
        "--cop-ap",
        "copx",
        "--cop-ml",
        "copy",
    ]);
    table_marks_undefined(&o, "analyze of a constant COP");
    // A zero perturbation without noise: no ankle motion, no hip/ankle ratio.
    let o = run(&[
        "perturb",
        "--channel",
        "ankle",
        "--magnitudes",
        "0",
        "--duration",
        "0.2",
        "--noise",
        "0",
        "--controllers",
        "lqr",
    ]);
    table_marks_undefined(&o, "perturb --magnitudes 0");
}

#[test]
fn one_seed_has_no_standard_deviation() {
    let o = run(&["simulate", "--duration", "1", "--seeds", "1"]);
    let t = table_marks_undefined(&o, "--seeds 1");
    assert!(!t.contains("+- 0.0000"), "a standard deviation of 0:\n{t}");
    let o = run(&["simulate", "--duration", "1", "--seeds", "2"]);
    assert_success(&o);
    assert!(!stdout(&o).contains("+- n/a"), "{}", stdout(&o));
}

#[test]
fn ensemble_seeds_do_not_wrap() {
    let max = u64::MAX.to_string();
    let o = run(&[
        "simulate",
        "--duration",
        "0.1",
        "--seed",
        &max,
        "--seeds",
        "2",
    ]);
    assert_exit_2_naming(&o, "seed");
    assert!(
        stderr(&o).contains("18446744073709551614"),
        "{}",
        stderr(&o)
    );
    let o = run(&[
        "simulate",
        "--duration",
        "0.1",
        "--seed",
        &max,
        "--seeds",
        "1",
    ]);
    assert_success(&o);
}
