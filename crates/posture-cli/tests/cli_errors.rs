//! Invalid input: exit code 2, one clear line on stderr naming the parameter, and no file
//! written. Runs the built binary.

mod common;

use std::process::Command;

use common::{assert_exit_2_naming, assert_success, bin, entries, success_json, tmpdir};

/// (arguments, a word the error message must contain)
fn bad_inputs(dir: &std::path::Path) -> Vec<(Vec<String>, &'static str)> {
    let missing = dir.join("nope.toml").display().to_string();
    let bad_body = dir.join("bad_body.toml");
    std::fs::write(&bad_body, "[trunk]\nmass = -3.0\n").unwrap();
    let bad_scen = dir.join("bad_scenario.toml");
    std::fs::write(&bad_scen, "seed = 1\nbogus_key = 1\n").unwrap();
    let s = |v: &[&str]| v.iter().map(|x| x.to_string()).collect::<Vec<_>>();
    vec![
        (s(&["--delay", "-0.1"]), "sensory_delay"),
        (s(&["--delay", "0.015"]), "nearest valid delays"),
        (s(&["--sensory-delay", "NaN"]), "sensory_delay"),
        (s(&["--motor-delay", "0.013"]), "motor_delay"),
        (s(&["--noise", "-1"]), "noise"),
        (s(&["--sensor-noise", "inf"]), "noise.sensor_sigma"),
        (s(&["--q", "-10"]), "q"),
        (s(&["--r1", "0"]), "r1"),
        (s(&["--r2", "-1"]), "r2"),
        (s(&["--cop-power", "3"]), "cop_power"),
        (s(&["--horizon", "0"]), "horizon_s"),
        // The look-ahead is the NQR's alone (the default LQR does not check it).
        (
            s(&["--controller", "nqr", "--horizon", "4.005"]),
            "horizon_s",
        ),
        (s(&["--dt", "0"]), "dt"),
        (s(&["--dt", "0.03"]), "nearest valid delays"),
        (s(&["--duration", "-5"]), "duration_s"),
        (s(&["--body", "giraffe"]), "giraffe"),
        (s(&["--height", "3.5", "--mass", "70"]), "height"),
        (s(&["--height", "1.7", "--mass", "0"]), "mass"),
        (s(&["--height", "1.7"]), "--mass"),
        (
            s(&["--height", "1.7", "--mass", "70", "--body", "winter"]),
            "--body",
        ),
        (s(&["--body-file", &missing]), "--body-file"),
        (
            vec!["--body-file".into(), bad_body.display().to_string()],
            "trunk.mass",
        ),
        (
            vec!["--scenario".into(), bad_scen.display().to_string()],
            "bogus_key",
        ),
        (s(&["--initial-state", "0.1,0,0"]), "initial-state"),
        (s(&["--initial-state", "2,0,0,0"]), "initial_state[0]"),
        (s(&["--controller", "pid"]), "controller"),
        (s(&["--plant", "rigid"]), "plant"),
        (s(&["--seeds", "0"]), "seeds"),
        (s(&["--noise", "lots"]), "noise"),
    ]
}

#[test]
fn each_invalid_input_exits_2_names_the_parameter_and_writes_nothing() {
    let dir = tmpdir("bad");
    let cases = bad_inputs(&dir);
    assert!(cases.len() >= 15);
    for (args, needle) in cases {
        let csv = dir.join("out.csv");
        let mut cmd = Command::new(bin());
        cmd.arg("simulate").args(&args);
        if !args.contains(&"--duration".to_string()) {
            cmd.args(["--duration", "1"]);
        }
        let out = cmd.arg("--csv").arg(&csv).output().unwrap();
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(
            out.status.code(),
            Some(2),
            "args {args:?}: expected exit 2, stderr: {stderr}"
        );
        assert!(
            stderr.contains(needle),
            "args {args:?}: stderr does not name `{needle}`: {stderr}"
        );
        assert!(out.stdout.is_empty(), "args {args:?}: printed to stdout");
        let left: Vec<_> = entries(&dir)
            .into_iter()
            .filter(|n| !n.ends_with(".toml"))
            .collect();
        assert!(left.is_empty(), "args {args:?}: files written: {left:?}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn linearize_rejects_bad_dt_with_exit_2() {
    let out = Command::new(bin())
        .args(["linearize", "--dt", "-1"])
        .output()
        .unwrap();
    assert_exit_2_naming(&out, "--dt");
}

#[test]
fn csv_is_written_completely_on_success() {
    let dir = tmpdir("ok");
    let csv = dir.join("run.csv");
    let out = Command::new(bin())
        .args([
            "simulate",
            "--scenario",
            "li2012",
            "--duration",
            "2",
            "--controller",
            "lqr",
            "--csv",
        ])
        .arg(&csv)
        .output()
        .unwrap();
    assert_success(&out);
    let text = std::fs::read_to_string(&csv).unwrap();
    // Header plus one line per step (2 s at 0.01 s).
    assert_eq!(text.lines().count(), 1 + 200);
    let names = entries(&dir);
    assert_eq!(names.len(), 1, "temporary files left: {names:?}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn json_has_the_stable_keys_and_same_seed_is_identical() {
    let run = |seed: &str| {
        let out = Command::new(bin())
            .args([
                "simulate",
                "--duration",
                "3",
                "--delay",
                "0.2",
                "--noise",
                "0.1",
                "--json",
                "--seed",
                seed,
            ])
            .output()
            .unwrap();
        success_json(&out)
    };
    let a = run("7");
    for key in [
        "scenario",
        "fell",
        "fell_at_s",
        "steps",
        "metrics",
        "solver",
    ] {
        assert!(a.get(key).is_some(), "missing key {key}");
    }
    for j in ["ankle", "hip"] {
        for k in [
            "mean_abs_deg",
            "l2_over_n_deg",
            "max_abs_deg",
            "rms_deg",
            "energy_j",
        ] {
            assert!(a["metrics"][j][k].is_number(), "metrics.{j}.{k}");
        }
    }
    for k in ["rms_mm", "range_mm"] {
        assert!(a["metrics"]["cop"][k].is_number());
    }
    for k in [
        "controller",
        "newton_iterations_mean",
        "fallbacks",
        "time_per_step_us",
    ] {
        assert!(a["solver"].get(k).is_some(), "solver.{k}");
    }
    for k in [
        "delays.sensory_s",
        "delays.motor_s",
        "timing.dt_s",
        "timing.duration_s",
        "noise.sigma",
        "controller.kind",
        "seed",
    ] {
        let v = k.split('.').fold(&a["scenario"], |v, part| &v[part]);
        assert!(!v.is_null(), "scenario.{k}");
    }
    assert_eq!(a["scenario"]["delays"]["sensory_s"], 0.2);
    let b = run("7");
    assert_eq!(
        a["metrics"], b["metrics"],
        "same seed must give identical metrics"
    );
    let c = run("8");
    assert_ne!(a["metrics"], c["metrics"], "different seeds must differ");
}
