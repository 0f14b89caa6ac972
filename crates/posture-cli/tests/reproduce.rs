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
    assert!(!claims.is_empty(), "no claims: {json}");
    let figures = entries(&out.join("figures"));
    assert!(!figures.is_empty(), "no figures");
    for f in figures {
        assert!(f.ends_with(".svg"), "{f}");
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
    let bds = bds_dir();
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
    // The whole quick study takes minutes: it cannot have finished within 0.5 s.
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

/// `reproduce` with `args` and `--json`, run in `cwd` with the data's environment variables
/// removed, then `envs` set.
fn reproduce_json_in(cwd: &Path, args: &[&str], envs: &[(&str, &Path)]) -> Output {
    let mut c = Command::new(bin());
    c.current_dir(cwd)
        .arg("reproduce")
        .args(args)
        .arg("--json")
        .env_remove(posture_io::data::BDS_DIR_ENV)
        .env_remove(posture_io::data::DATA_DIR_ENV);
    for (k, v) in envs {
        c.env(k, v);
    }
    c.output().unwrap()
}

/// The claim `id` of a results.json on standard output.
fn claim_of(o: &Output, id: &str) -> serde_json::Value {
    assert_exit(o, 0);
    let json: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let claims = json["claims"].as_array().unwrap();
    claims
        .iter()
        .find(|c| c["id"] == id)
        .unwrap_or_else(|| panic!("no {id} in {json}"))
        .clone()
}

const REALDATA: &[&str] = &[
    "--claim",
    "realdata.default_scenario",
    "--quick",
    "--seeds",
    "2",
];

#[test]
fn the_bundled_recordings_are_the_default_from_any_working_directory() {
    // Run outside the checkout, without --recordings or the environment variables: the
    // recordings are the repository's data/bds, found from where the binary was built.
    let d = tmpdir("default-recordings");
    let o = reproduce_json_in(&d, REALDATA, &[]);
    assert!(!stderr(&o).contains("warning"), "{}", stderr(&o));
    let c = claim_of(&o, "realdata.default_scenario");
    assert_ne!(c["verdict"], "not_testable", "{c}");
    // All subjects pooled, then each of the ten.
    let labels: Vec<&str> = c["conditions"]
        .as_array()
        .unwrap()
        .iter()
        .map(|k| k["label"].as_str().unwrap())
        .collect();
    assert_eq!(labels.len(), 11, "{labels:?}");
    assert!(
        labels[0].contains("all subjects pooled (30 trials)"),
        "{labels:?}"
    );
    for s in [1, 2, 3, 5, 6, 8, 9, 10, 11, 12] {
        let name = format!("BDS subject {s} (");
        assert!(
            labels.iter().any(|l| l.contains(&name)),
            "{name}: {labels:?}"
        );
    }
    assert!(entries(&d).is_empty(), "{:?}", entries(&d));
    std::fs::remove_dir_all(&d).unwrap();
}

#[test]
fn the_environment_points_the_default_elsewhere_and_a_missing_folder_says_where_it_looked() {
    let d = tmpdir("env-recordings");
    // $POSTURE_BDS_DIR names the BDS folder itself: a copy of the bundled table with one
    // subject's three trials reads as that one subject.
    let one = d.join("one-subject");
    std::fs::create_dir(&one).unwrap();
    let src = bds_dir();
    let table = std::fs::read_to_string(src.join("BDSinfoCOP-subset.tsv")).unwrap();
    let mut lines = table.lines();
    let mut kept = vec![lines.next().unwrap().to_string()];
    for l in lines.filter(|l| l.split('\t').nth(1) == Some("2")) {
        kept.push(l.to_string());
        let trial = l.split('\t').next().unwrap();
        std::fs::copy(
            src.join(format!("{trial}.txt")),
            one.join(format!("{trial}.txt")),
        )
        .unwrap();
    }
    std::fs::write(one.join("BDSinfoCOP-subset.tsv"), kept.join("\n") + "\n").unwrap();
    let o = reproduce_json_in(&d, REALDATA, &[("POSTURE_BDS_DIR", &one)]);
    let c = claim_of(&o, "realdata.default_scenario");
    assert_ne!(c["verdict"], "not_testable", "{c}");
    let labels: Vec<&str> = c["conditions"]
        .as_array()
        .unwrap()
        .iter()
        .map(|k| k["label"].as_str().unwrap())
        .collect();
    assert_eq!(labels.len(), 1, "{labels:?}");
    assert!(labels[0].contains("BDS subject 2 ("), "{labels:?}");
    // $POSTURE_DATA_DIR names the data root; one without bds/ is missing data: the study runs
    // without recordings, and the warning says where it looked and how to point at the data.
    for (var, dir, looked) in [
        (
            "POSTURE_DATA_DIR",
            d.join("no-data"),
            d.join("no-data").join("bds"),
        ),
        ("POSTURE_BDS_DIR", d.join("no-bds"), d.join("no-bds")),
    ] {
        let o = reproduce_json_in(&d, REALDATA, &[(var, &dir)]);
        let c = claim_of(&o, "realdata.default_scenario");
        assert_eq!(c["verdict"], "not_testable", "{var}: {c}");
        let err = stderr(&o);
        for part in [
            "warning",
            looked.to_str().unwrap(),
            var,
            "--recordings DIR",
            "POSTURE_BDS_DIR=DIR",
        ] {
            assert!(err.contains(part), "{var}: no {part:?} in {err}");
        }
    }
    std::fs::remove_dir_all(&d).unwrap();
}
