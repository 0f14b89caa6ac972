//! `posture-cli reproduce` as a user runs it: bad input exits 2 naming the parameter and
//! writes nothing; a run writes the report directory complete (or, interrupted or failed,
//! not at all); an earlier report is replaced, a user's files never.

mod common;

use std::path::Path;
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

use common::{assert_exit, bds_dir, bin, entries, stderr, tmpdir};

fn reproduce(args: &[&str], out: &Path) -> Output {
    Command::new(bin())
        .arg("reproduce")
        .args(args)
        .arg("-o")
        .arg(out)
        .output()
        .unwrap()
}

/// The report's `results.json` in `report`, parsed.
fn results_json(report: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(report.join("results.json")).unwrap()).unwrap()
}

/// When the report's `results.json` in `report` was last written.
fn results_written(report: &Path) -> std::time::SystemTime {
    std::fs::metadata(report.join("results.json"))
        .unwrap()
        .modified()
        .unwrap()
}

/// The smallest study: the second paper's claims, quick, two seeds.
const SMALL: &[&str] = &["--paper", "mihelj2003", "--quick", "--seeds", "2"];

#[test]
fn bad_input_exits_2_naming_the_parameter_and_writes_nothing() {
    let d = tmpdir("bad");
    let out = d.join("report");
    let cases: &[(&[&str], &str)] = &[
        (&["--paper", "li2013"], "--paper"),
        (&["--seeds", "1"], "seeds"),
        (&["--seeds", "101"], "seeds"),
        (&["--seeds", "many"], "--seeds"),
        (&["--threads", "9999"], "threads"),
        (&["--fit-budget", "0"], "fit_budget"),
        (
            &["--threshold", "nonsense=1"],
            "--threshold name = nonsense",
        ),
        (&["--threshold", "magnitude_factor"], "--threshold"),
        (&["--threshold", "magnitude_factor=abc"], "magnitude_factor"),
        (
            &["--threshold", "magnitude_factor=0.5"],
            "thresholds.magnitude_factor",
        ),
        (
            &["--threshold", "stand_fraction=1.5"],
            "thresholds.stand_fraction",
        ),
        (
            &[
                "--threshold",
                "lead_min_s=0.1",
                "--threshold",
                "lead_min_s=0.2",
            ],
            "given twice",
        ),
    ];
    for (args, named) in cases {
        let o = reproduce(args, &out);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {}", stderr(&o));
        assert!(stderr(&o).contains(named), "{args:?}: {}", stderr(&o));
        assert!(entries(&d).is_empty(), "{args:?} left {:?}", entries(&d));
    }
    // An unknown threshold's error lists the valid names.
    let o = reproduce(&["--threshold", "nonsense=1"], &out);
    for name in ["magnitude_factor", "stand_fraction", "lead_min_s"] {
        assert!(stderr(&o).contains(name), "{}", stderr(&o));
    }
    // -o is required without --json.
    let o = Command::new(bin())
        .args(["reproduce", "--quick"])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("--output"), "{}", stderr(&o));
    std::fs::remove_dir_all(&d).unwrap();
}

#[test]
fn a_small_study_writes_the_four_outputs_and_prints_the_table() {
    let d = tmpdir("small");
    let out = d.join("report");
    let o = reproduce(SMALL, &out);
    assert_exit(&o, 0);
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(stdout.contains("Wrote"), "{stdout}");
    assert!(stdout.contains("Wall time"), "{stdout}");
    assert_eq!(
        entries(&out),
        ["figures", "report.html", "report.md", "results.json"]
    );
    assert_eq!(entries(&d), ["report"], "no temporary directory left");
    let json = results_json(&out);
    assert!(
        json["runs"].is_u64() && json["wall_s"].is_number(),
        "{json}"
    );
    let claims = json["claims"].as_array().unwrap();
    for c in claims {
        let id = c["id"].as_str().unwrap();
        assert!(id.starts_with("mihelj2003."), "{id}");
        assert!(stdout.contains(id), "the table lacks {id}: {stdout}");
        assert!(
            ["reproduced", "partly", "not_reproduced", "not_testable"]
                .contains(&c["verdict"].as_str().unwrap()),
            "{c}"
        );
    }
    for f in entries(&out.join("figures")) {
        assert!(f.ends_with(".svg"), "{f}");
    }
    if claims.is_empty() {
        println!("NOTICE: the study has no claims yet; the table and the figures were not checked");
    }
    std::fs::remove_dir_all(&d).unwrap();
}

#[test]
fn json_prints_results_json_and_writes_nothing_without_output() {
    let d = tmpdir("json");
    let o = Command::new(bin())
        .current_dir(&d)
        .arg("reproduce")
        .args(SMALL)
        .arg("--json")
        .output()
        .unwrap();
    assert_exit(&o, 0);
    let json: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert!(json["claims"].is_array(), "{json}");
    assert!(json["runs"].is_u64(), "{json}");
    assert!(entries(&d).is_empty(), "{:?}", entries(&d));
    std::fs::remove_dir_all(&d).unwrap();
}

#[test]
fn an_earlier_report_is_replaced_and_a_users_directory_refused() {
    let d = tmpdir("replace");
    let out = d.join("report");
    let o = reproduce(SMALL, &out);
    assert_exit(&o, 0);
    let before = results_written(&out);
    std::thread::sleep(Duration::from_millis(20));
    let o = reproduce(SMALL, &out);
    assert_exit(&o, 0);
    let after = results_written(&out);
    assert!(after > before, "the earlier report was not replaced");
    assert_eq!(entries(&d), ["report"]);
    // A file this command did not write: refused before the study, and kept.
    std::fs::write(out.join("notes.txt"), "mine").unwrap();
    let o = reproduce(SMALL, &out);
    assert_exit(&o, 2);
    assert!(stderr(&o).contains("--output"), "{}", stderr(&o));
    assert!(stderr(&o).contains("notes.txt"), "{}", stderr(&o));
    assert_eq!(
        std::fs::read_to_string(out.join("notes.txt")).unwrap(),
        "mine"
    );
    assert_eq!(entries(&d), ["report"]);
    // A file as DIR.
    let f = d.join("file");
    std::fs::write(&f, "x").unwrap();
    let o = reproduce(SMALL, &f);
    assert_exit(&o, 2);
    assert!(stderr(&o).contains("not a directory"), "{}", stderr(&o));
    std::fs::remove_dir_all(&d).unwrap();
}

#[test]
fn a_failed_run_leaves_no_directory() {
    // Recordings that cannot be read: the error names the file, exit 2, and neither DIR nor
    // its temporary directory is left.
    let d = tmpdir("failed");
    let broken = d.join("broken-bds");
    std::fs::create_dir(&broken).unwrap();
    let out = d.join("report");
    let o = reproduce(
        &[
            "--quick",
            "--seeds",
            "2",
            "--recordings",
            broken.to_str().unwrap(),
        ],
        &out,
    );
    assert_exit(&o, 2);
    assert!(
        stderr(&o).contains("BDSinfoCOP-subset.tsv"),
        "{}",
        stderr(&o)
    );
    assert_eq!(entries(&d), ["broken-bds"]);
    std::fs::remove_dir_all(&d).unwrap();
}

#[test]
fn missing_recordings_warn_and_the_report_says_why() {
    let d = tmpdir("norec");
    let out = d.join("report");
    let missing = d.join("no-such-bds");
    let o = reproduce(
        &[
            "--paper",
            "li2012",
            "--claim",
            "li2012.fig9_fit",
            "--quick",
            "--seeds",
            "2",
            "--recordings",
            missing.to_str().unwrap(),
        ],
        &out,
    );
    if o.status.code() != Some(0) {
        panic!("{}", stderr(&o));
    }
    let err = stderr(&o);
    assert!(
        err.contains("warning") && err.contains("no-such-bds"),
        "{err}"
    );
    // The report's explanation says why (in the Markdown and HTML report).
    for f in ["report.md", "report.html"] {
        let text = std::fs::read_to_string(out.join(f)).unwrap();
        assert!(text.contains("No recordings were read"), "{f}: {text}");
    }
    std::fs::remove_dir_all(&d).unwrap();
}

#[test]
#[allow(unsafe_code)] // libc::kill (the workspace denies unsafe code elsewhere)
fn ctrl_c_exits_130_and_leaves_no_directory() {
    let Some(bds) = bds_dir() else { return };
    let d = tmpdir("sigint");
    let out = d.join("report");
    let child = Command::new(bin())
        .arg("reproduce")
        .args(["--quick", "--seeds", "2", "--recordings"])
        .arg(&bds)
        .arg("-o")
        .arg(&out)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let pid = child.id();
    // The temporary directory is created before the study starts.
    let start = Instant::now();
    while entries(&d).is_empty() && start.elapsed() < Duration::from_secs(60) {
        std::thread::sleep(Duration::from_millis(10));
    }
    std::thread::sleep(Duration::from_millis(500));
    // SAFETY: sending a signal to the child we spawned (not yet waited for).
    assert_eq!(unsafe { libc::kill(pid as libc::pid_t, libc::SIGINT) }, 0);
    let o = child.wait_with_output().unwrap();
    if o.status.code() == Some(0) {
        let json = results_json(&out);
        assert!(
            json["claims"].as_array().unwrap().is_empty(),
            "a study with claims finished within 0.5 s"
        );
        println!("NOTICE: the study has no claims yet and ended before Ctrl-C; test skipped");
        std::fs::remove_dir_all(&d).unwrap();
        return;
    }
    assert_exit(&o, 130);
    assert!(stderr(&o).contains("interrupted"), "{}", stderr(&o));
    assert!(entries(&d).is_empty(), "left {:?}", entries(&d));
    std::fs::remove_dir_all(&d).unwrap();
}

#[test]
fn claim_selects_the_claims_run() {
    let d = tmpdir("claim");
    let out = d.join("report");
    let o = reproduce(
        &[
            "--paper",
            "mihelj2003",
            "--quick",
            "--seeds",
            "2",
            "--claim",
            "mihelj2003.open_loop_poles",
        ],
        &out,
    );
    assert_exit(&o, 0);
    let json = results_json(&out);
    let ids: Vec<&str> = json["claims"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| c["id"].as_str().unwrap())
        .collect();
    assert_eq!(ids, ["mihelj2003.open_loop_poles"]);
    std::fs::remove_dir_all(&d).unwrap();
}
