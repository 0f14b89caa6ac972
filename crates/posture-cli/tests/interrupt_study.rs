//! Issue #32, classes 1 and 7: Ctrl-C during a study exits 130 with a message that says what
//! was written (never exit 2 with an input error made up from a truncated run), an
//! interrupted simulation names what it wrote, and unbounded solver settings are refused.

mod common;

use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use common::{assert_exit_2_naming, bds_dir, bin, tmpdir};

/// Start `posture-cli ARGS`, send SIGINT after `after`, and return (exit code, stderr, the
/// time from the signal to the exit).
#[allow(unsafe_code)] // libc::kill (the workspace denies unsafe code elsewhere)
fn interrupted(args: &[std::ffi::OsString], after: Duration) -> (Option<i32>, String, Duration) {
    let child = Command::new(bin())
        .args(args)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    std::thread::sleep(after);
    let sent = Instant::now();
    // SAFETY: sending a signal to the child we spawned (not yet waited for).
    assert_eq!(
        unsafe { libc::kill(child.id() as libc::pid_t, libc::SIGINT) },
        0
    );
    let out = child.wait_with_output().unwrap();
    let took = sent.elapsed();
    (
        out.status.code(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
        took,
    )
}

fn os(v: &[&str]) -> Vec<std::ffi::OsString> {
    v.iter().map(Into::into).collect()
}

#[test]
fn ctrl_c_during_a_fit_exits_130_saying_nothing_was_written() {
    let trial = bds_dir().join("BDS00001.txt");
    let d = tmpdir("fit-interrupt");
    let toml = d.join("fitted.toml");
    // At 1.5 s and at 4 s the first evaluation (2000 seeds) is still running.
    for after_ms in [1500, 4000] {
        let mut args = os(&["fit"]);
        args.push(trial.clone().into());
        args.extend(os(&[
            "--controller",
            "lqr",
            "--seeds",
            "2000",
            "--budget",
            "5",
            "-o",
        ]));
        args.push(toml.clone().into());
        let (code, err, took) = interrupted(&args, Duration::from_millis(after_ms));
        assert_eq!(code, Some(130), "after {after_ms} ms: {err}");
        assert!(
            err.contains("fit interrupted") && err.contains("nothing was written"),
            "{err}"
        );
        assert!(
            !err.contains("invalid") && !err.contains("hold those steps"),
            "{err}"
        );
        assert!(took < Duration::from_secs(2), "exit {took:?} after SIGINT");
        assert!(
            !toml.exists(),
            "an interrupted fit wrote {}",
            toml.display()
        );
    }
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn an_interrupted_simulation_says_exactly_what_it_wrote() {
    let d = tmpdir("sim-interrupt-msg");
    let long = ["simulate", "--controller", "lqr", "--duration", "80000"];
    let (code, err, _) = interrupted(&os(&long), Duration::from_millis(800));
    assert_eq!(code, Some(130), "{err}");
    assert!(err.contains("no output file was asked for"), "{err}");
    assert!(!err.contains("output files hold"), "{err}");
    let csv = d.join("run.csv");
    let mut args = os(&long);
    args.push("--csv".into());
    args.push(csv.clone().into());
    let (code, err, _) = interrupted(&args, Duration::from_millis(800));
    assert_eq!(code, Some(130), "{err}");
    assert!(
        err.contains(&format!("{} holds those steps", csv.display())),
        "{err}"
    );
    assert!(csv.exists());
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn unbounded_solver_settings_are_refused_before_the_run() {
    let d = tmpdir("solver-limits");
    for (toml, name) in [
        (
            "[controller]\nkind = \"nqr\"\n[controller.nqr.newton]\nmax_iterations = 1000000000\ntolerance = 0.0\n",
            "controller.nqr.newton",
        ),
        (
            "[controller.nqr.newton]\ntolerance = 0.0\n",
            "controller.nqr.newton.tolerance",
        ),
        (
            "[controller.nqr.fallback]\nmax_iterations = 4000000000\n",
            "controller.nqr.fallback.max_iterations",
        ),
        (
            "[controller.nqr.line_search]\nmax_backtracks = 1000000000\n",
            "controller.nqr.line_search.max_backtracks",
        ),
        (
            "[controller.riccati]\nmax_iter = 1000000000\n",
            "controller.riccati.max_iter",
        ),
    ] {
        let path = d.join("s.toml");
        std::fs::write(&path, toml).unwrap();
        let out = Command::new(bin())
            .args(["simulate", "--duration", "0.1", "--scenario"])
            .arg(&path)
            .output()
            .unwrap();
        assert_exit_2_naming(&out, name);
    }
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn ctrl_c_during_a_perturbation_sweep_exits_130_saying_nothing_was_written() {
    let d = tmpdir("perturb-interrupt");
    let figs = d.join("figs");
    let mut args = os(&[
        "perturb",
        "--channel",
        "ankle",
        "--magnitudes",
        "1,2,3",
        "--seeds",
        "2000",
        "--controllers",
        "lqr",
        "--plot",
    ]);
    args.push(figs.clone().into());
    let (code, err, took) = interrupted(&args, Duration::from_millis(1500));
    assert_eq!(code, Some(130), "{err}");
    assert!(
        err.contains("perturb interrupted") && err.contains("nothing was written"),
        "{err}"
    );
    assert!(took < Duration::from_secs(2), "exit {took:?} after SIGINT");
    assert!(
        !figs.exists(),
        "an interrupted sweep wrote {}",
        figs.display()
    );
    let _ = std::fs::remove_dir_all(&d);
}
