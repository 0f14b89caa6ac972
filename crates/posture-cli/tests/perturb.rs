//! `posture-cli simulate --perturb` (the `response` object) and `posture-cli perturb` (the
//! strategy table, its JSON, its figures, a fall ending a row, and bad input).

mod common;

use std::process::Output;

use common::{run, tmpdir};

fn json_of(out: &Output) -> serde_json::Value {
    assert!(
        out.status.success(),
        "exit {:?}: {}",
        out.status,
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).unwrap()
}

#[test]
fn simulate_with_a_perturbation_reports_its_response() {
    let base = [
        "simulate",
        "--controller",
        "lqr",
        "--duration",
        "4",
        "--noise",
        "0",
        "--json",
    ];
    let v = json_of(&run(
        &[&base[..], &["--perturb", "ankle:pulse:30:1:0.2"]].concat()
    ));
    let r = &v["response"];
    assert_eq!(r.as_array().unwrap().len(), 1, "{r}");
    let r = &r[0];
    assert_eq!(r["perturbation"], "ankle:pulse:30:1:0.2");
    // 30 N m forward (positive angle direction) for 0.2 s tips the body forward.
    assert!(r["peak_ankle_deg"].as_f64().unwrap() > 0.01, "{r}");
    let ratio = r["hip_ankle_ratio"].as_f64().unwrap();
    let expect =
        r["peak_hip_deg"].as_f64().unwrap().abs() / r["peak_ankle_deg"].as_f64().unwrap().abs();
    assert!((ratio - expect).abs() <= 1e-12 * expect, "{r}");
    assert!(r["time_to_peak_ankle_s"].as_f64().unwrap() > 0.0);
    // Without perturbations there is no `response` key.
    let v = json_of(&run(&base));
    assert!(v.get("response").is_none(), "{v}");
    // The table names the response.
    let out = run(&[
        "simulate",
        "--controller",
        "lqr",
        "--duration",
        "3",
        "--perturb",
        "hip:pulse:-10:1:0.1",
    ]);
    assert!(out.status.success());
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        text.contains("hip:pulse:-10:1:0.1") && text.contains("hip/ankle"),
        "{text}"
    );
}

#[test]
fn bad_perturb_flags_are_input_errors_naming_the_field() {
    for (arg, needle) in [
        ("knee:pulse:1:0:1", "unknown channel"),
        ("ankle:sine:1:0:1", "frequency_hz"),
        ("ankle:pulse:1:0", "fields"),
    ] {
        let out = run(&["simulate", "--duration", "1", "--perturb", arg]);
        assert_eq!(out.status.code(), Some(2), "{arg}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains(needle), "{arg}: {err}");
    }
    let out = run(&[
        "perturb",
        "--channel",
        "ankle",
        "--magnitudes",
        "1",
        "--controller",
        "lqr",
    ]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("--controllers"));
}

#[test]
fn perturb_sweep_json_table_and_figures() {
    let dir = tmpdir("sweep");
    let args = [
        "perturb",
        "--channel",
        "ankle",
        "--kind",
        "pulse",
        "--duration",
        "0.2",
        "--start",
        "0.5",
        "--window",
        "1.5",
        "--magnitudes",
        "5000,10,20",
        "--controllers",
        "lqr",
    ];
    let plot = dir.join("figs");
    let v = json_of(&run(&[
        &args[..],
        &["--json", "--plot", plot.to_str().unwrap()],
    ]
    .concat()));
    let rows = v["sweep"].as_array().unwrap();
    let mags: Vec<f64> = rows
        .iter()
        .map(|r| r["magnitude"].as_f64().unwrap())
        .collect();
    assert_eq!(mags, vec![10.0, 20.0, 5000.0], "increasing |magnitude|");
    for r in rows {
        for key in [
            "magnitude",
            "controller",
            "peak_ankle_deg",
            "peak_hip_deg",
            "peak_cop_mm",
            "hip_ankle_ratio",
            "fell",
            "fell_at_s",
        ] {
            assert!(r.get(key).is_some(), "{key} missing in {r}");
        }
        assert_eq!(r["controller"], "lqr");
    }
    assert_eq!(rows[0]["fell"], false);
    assert!(rows[0]["fell_at_s"].is_null());
    // 5000 N m at the ankle: a fall ends the row (and the sweep stops growing), not the command.
    assert_eq!(rows[2]["fell"], true);
    assert!(rows[2]["fell_at_s"].as_f64().unwrap() >= 0.5);
    let a20 = rows[1]["peak_ankle_deg"].as_f64().unwrap();
    let a10 = rows[0]["peak_ankle_deg"].as_f64().unwrap();
    assert!(a20.abs() > a10.abs());
    for f in ["ratio.svg", "response_lqr.svg"] {
        let svg = std::fs::read_to_string(plot.join(f)).unwrap_or_else(|e| panic!("{f}: {e}"));
        assert!(svg.starts_with("<svg") && svg.len() > 1000, "{f}");
    }
    // The same sweep again: the same rows (deterministic per seed), and the table.
    let again = json_of(&run(&[&args[..], &["--json"]].concat()));
    assert_eq!(again["sweep"], v["sweep"]);
    let out = run(&args);
    assert!(out.status.success());
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        text.contains("hip/ankle") && text.contains("yes at"),
        "{text}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}
