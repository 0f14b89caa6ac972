//! `posture-cli analyze`: JSON keys and values on bundled BDS trials, a CSV input, and bad input
//! (exit code 2, a message naming file, line and field).

mod common;

use std::path::{Path, PathBuf};
use std::process::Command;

use common::{
    assert_exit_2_naming, assert_success, bds_dir, bin, entries, success_json, text_of, tmpdir,
};

#[test]
fn analyze_bds_json_matches_the_published_values() {
    let dir = bds_dir();
    let out_dir = tmpdir("bds");
    let csv = out_dir.join("summary.csv");
    let out = Command::new(bin())
        .arg("analyze")
        .arg(dir.join("BDS00001.txt"))
        .arg(dir.join("BDS00139.txt"))
        .args(["--json", "--csv"])
        .arg(&csv)
        .output()
        .unwrap();
    let v = success_json(&out);
    let t = &v["trials"];
    assert_eq!(t.as_array().unwrap().len(), 2);
    let rel = |a: &serde_json::Value, b: f64| (a.as_f64().unwrap() - b).abs() / b;
    // BDSinfoCOP-subset.tsv, BDS00001 and BDS00139.
    assert!(rel(&t[0]["cop"]["area_cm2"], 0.9446915167229832) < 1e-6);
    assert!(rel(&t[0]["cop"]["mean_speed_cm_s"], 0.620189911656219) < 1e-6);
    assert!(rel(&t[0]["cop"]["mean_freq_hz"], 0.2565758824783575) < 1e-6);
    assert!(rel(&t[1]["cop"]["mean_freq_hz"], 0.2031594745719228) < 1e-6);
    assert_eq!(t[0]["n"], 6000);
    for k in ["rms_mm", "range_mm", "mean_speed_mm_s", "mean_freq_hz"] {
        assert!(t[0]["ap"][k].as_f64().unwrap() > 0.0, "{k}");
    }
    for k in [
        "critical_time_s",
        "critical_msd_mm2",
        "d_short_mm2_s",
        "d_long_mm2_s",
    ] {
        assert!(t[0]["sdf_ap"][k].is_number(), "{k}");
    }
    assert!(t[0]["file"].as_str().unwrap().ends_with("BDS00001.txt"));
    let rows = std::fs::read_to_string(&csv).unwrap();
    assert_eq!(rows.lines().count(), 3);

    // The table.
    let out = Command::new(bin())
        .arg("analyze")
        .arg(dir.join("BDS00001.txt"))
        .output()
        .unwrap();
    assert!(out.status.success());
    assert!(String::from_utf8_lossy(&out.stdout).contains("BDS00001.txt"));
}

#[test]
fn analyze_csv_with_columns_and_rate() {
    let d = tmpdir("csv");
    let f = d.join("t.csv");
    let mut s = String::from("copx,copy\n");
    for k in 0..400 {
        let t = k as f64 / 50.0;
        s.push_str(&format!("{},{}\n", (t * 2.0).sin(), (t * 3.0).cos() * 0.5));
    }
    std::fs::write(&f, s).unwrap();
    let out = Command::new(bin())
        .arg("analyze")
        .arg(&f)
        .args([
            "--cop-ap", "copx", "--cop-ml", "copy", "--units", "cm", "--rate", "50", "--json",
        ])
        .output()
        .unwrap();
    let v = success_json(&out);
    assert_eq!(v["trials"][0]["rate_hz"], 50.0);
    assert_eq!(v["trials"][0]["n"], 400);
}

#[test]
fn analyze_bad_input_exits_2_naming_file_line_field() {
    let d = tmpdir("bad");
    let f = d.join("bad.csv");
    std::fs::write(&f, "time,ap,ml\n0,1,2\n0.01,x1,2\n0.02,1,2\n").unwrap();
    let csv = d.join("never.csv");
    let out = Command::new(bin())
        .arg("analyze")
        .arg(&f)
        .args(["--cop-ap", "ap", "--cop-ml", "ml", "--csv"])
        .arg(&csv)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("bad.csv") && err.contains("line 3") && err.contains("field ap"),
        "{err}"
    );
    assert!(!csv.exists());

    let out = Command::new(bin())
        .arg("analyze")
        .arg(&f)
        .args(["--cop-ap", "nope", "--cop-ml", "ml"])
        .output()
        .unwrap();
    assert_exit_2_naming(&out, "\"nope\"");

    let out = Command::new(bin())
        .arg("analyze")
        .arg(d.join("missing.txt"))
        .args(["--format", "bds"])
        .output()
        .unwrap();
    assert_exit_2_naming(&out, "missing.txt");

    // csv without column options
    let out = Command::new(bin()).arg("analyze").arg(&f).output().unwrap();
    assert_eq!(out.status.code(), Some(2));
}

fn c3d_fixture(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../posture-io/tests/fixtures/c3d")
        .join(name)
}

fn run(args: &[&std::ffi::OsStr]) -> std::process::Output {
    Command::new(bin())
        .arg("analyze")
        .args(args)
        .output()
        .unwrap()
}

#[test]
fn analyze_c3d_detected_with_plates_and_errors() {
    let two = c3d_fixture("bds_two_plates_type4.c3d");
    // Detected by the extension, and by the content under another name.
    let d = tmpdir("c3d");
    let dat = d.join("trial.dat");
    std::fs::copy(&two, &dat).unwrap();
    for (file, plate) in [(&two, "2"), (&dat, "2"), (&two, "1")] {
        let out = run(&[
            file.as_os_str(),
            "--plate".as_ref(),
            plate.as_ref(),
            "--json".as_ref(),
        ]);
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
        assert_eq!(v["trials"][0]["n"], 3000);
        assert_eq!(v["trials"][0]["rate_hz"], 100.0);
    }
    // The two plates are two different trials.
    let rms = |plate: &str| {
        let out = run(&[
            two.as_os_str(),
            "--plate".as_ref(),
            plate.as_ref(),
            "--json".as_ref(),
        ]);
        let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
        v["trials"][0]["ap"]["rms_mm"].as_f64().unwrap()
    };
    assert!((rms("1") - rms("2")).abs() > 0.1);

    // A plate out of range, plate 0, --plate on a file that is not C3D.
    let out = run(&[two.as_os_str(), "--plate".as_ref(), "3".as_ref()]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("bds_two_plates_type4.c3d")
            && err.contains("plate")
            && err.contains("FORCE_PLATFORM:USED = 2"),
        "{err}"
    );
    let out = run(&[two.as_os_str(), "--plate".as_ref(), "0".as_ref()]);
    assert_eq!(out.status.code(), Some(2));
    let txt = d.join("t.csv");
    std::fs::write(&txt, "time,x,y\n0,1,2\n").unwrap();
    let out = run(&[txt.as_os_str(), "--plate".as_ref(), "1".as_ref()]);
    assert_exit_2_naming(&out, "--plate");

    // A truncated C3D: exit 2, the file and the data section named, no output left behind.
    let bytes = std::fs::read(c3d_fixture("bds00001_type2.c3d")).unwrap();
    let cut = d.join("cut.c3d");
    std::fs::write(&cut, &bytes[..bytes.len() / 3]).unwrap();
    let csv = d.join("never.csv");
    let figs = d.join("never-figs");
    let out = run(&[
        cut.as_os_str(),
        "--csv".as_ref(),
        csv.as_os_str(),
        "--plot".as_ref(),
        figs.as_os_str(),
    ]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("cut.c3d: data: truncated"), "{err}");
    assert!(!csv.exists() && !figs.join("cut_stabilogram.svg").exists());
}

#[test]
fn analyze_c3d_equals_its_bds_source() {
    let dir = bds_dir();
    let out = run(&[
        dir.join("BDS00001.txt").as_os_str(),
        c3d_fixture("bds00001_type2.c3d").as_os_str(),
        "--json".as_ref(),
    ]);
    let v = success_json(&out);
    let (b, c) = (&v["trials"][0], &v["trials"][1]);
    // posture-io's C3D_VS_BDS_REL_TOL (tests/c3d.rs): float32 channels, 6 printed decimals.
    for (group, key) in [
        ("cop", "area_cm2"),
        ("cop", "mean_speed_cm_s"),
        ("ap", "rms_mm"),
        ("ap", "mean_freq_hz"),
        ("sdf_ap", "critical_time_s"),
    ] {
        let (x, y) = (
            c[group][key].as_f64().unwrap(),
            b[group][key].as_f64().unwrap(),
        );
        assert!((x - y).abs() / y.abs() < 1e-5, "{group}.{key}: {x} vs {y}");
    }
}

#[test]
fn analyze_plot_writes_two_svgs_per_trial() {
    let d = tmpdir("plot");
    let figs = d.join("figs");
    let one = c3d_fixture("bds00001_type2.c3d");
    let two = c3d_fixture("bds_two_plates_type4.c3d");
    let out = run(&[
        one.as_os_str(),
        two.as_os_str(),
        "--plate".as_ref(),
        "1".as_ref(),
        "--plot".as_ref(),
        figs.as_os_str(),
    ]);
    assert_success(&out);
    let names = entries(&figs);
    assert_eq!(
        names,
        [
            "bds00001_type2_sdf.svg",
            "bds00001_type2_stabilogram.svg",
            "bds_two_plates_type4_sdf.svg",
            "bds_two_plates_type4_stabilogram.svg"
        ]
    );
    for n in &names {
        let svg = std::fs::read_to_string(figs.join(n)).unwrap();
        let doc = roxmltree::Document::parse(&svg).expect("valid SVG");
        assert_eq!(doc.root_element().tag_name().name(), "svg");
        let text = text_of(doc.root());
        let polylines = doc
            .descendants()
            .filter(|e| e.tag_name().name() == "polyline")
            .count();
        assert!(polylines > 10, "{n}: {polylines} polylines");
        if n.ends_with("_stabilogram.svg") {
            for want in [
                "Stabilogram",
                "AP COP (mm)",
                "ML COP (mm)",
                "95% prediction ellipse",
            ] {
                assert!(text.contains(want), "{n}: no {want:?}");
            }
        } else {
            for want in [
                "stabilogram diffusion function",
                "mean squared COP displacement",
            ] {
                assert!(text.contains(want), "{n}: no {want:?}");
            }
        }
    }

    // Two recordings with one stem would write the same figures: refused before anything.
    let other = d.join("x");
    std::fs::create_dir_all(&other).unwrap();
    let copy = other.join("bds00001_type2.c3d");
    std::fs::copy(&one, &copy).unwrap();
    let figs2 = d.join("figs2");
    let out = run(&[
        one.as_os_str(),
        copy.as_os_str(),
        "--plot".as_ref(),
        figs2.as_os_str(),
    ]);
    assert_exit_2_naming(&out, "--plot");
    assert!(!figs2.join("bds00001_type2_sdf.svg").exists());
}
