//! `simulate --out FILE.mcap`, read back with the `mcap` crate: the messages are exactly the
//! run's steps (compared with the same run's `--csv`, bit for bit), the metadata holds the
//! scenario, version, git revision and summary; bad input exits 2 and writes nothing.

mod common;

use std::collections::BTreeMap;
use std::path::Path;
use std::process::Output;

use serde_json::Value;

use common::{assert_success, entries, success_json, tmpdir};

/// Runs the binary (see [`common::run`]), which must exit rather than die by a signal.
fn run(args: &[&str]) -> Output {
    let out = common::run(args);
    assert!(out.status.code().is_some(), "killed by a signal");
    out
}

struct Read {
    /// topic -> messages (sequence, log time, publish time, JSON).
    topics: BTreeMap<String, Vec<(u32, u64, u64, Value)>>,
    metadata: BTreeMap<String, BTreeMap<String, String>>,
    summary: mcap::Summary,
}

fn read(path: &Path) -> Read {
    let bytes = std::fs::read(path).unwrap();
    let mut topics: BTreeMap<String, Vec<_>> = BTreeMap::new();
    for m in mcap::MessageStream::new(&bytes).unwrap() {
        let m = m.unwrap();
        let schema = m
            .channel
            .schema
            .as_ref()
            .expect("every channel has a schema");
        assert_eq!(schema.encoding, "jsonschema", "{}", m.channel.topic);
        assert_eq!(m.channel.message_encoding, "json", "{}", m.channel.topic);
        let v: Value = serde_json::from_slice(&m.data).unwrap();
        topics.entry(m.channel.topic.clone()).or_default().push((
            m.sequence,
            m.log_time,
            m.publish_time,
            v,
        ));
    }
    let summary = mcap::Summary::read(&bytes)
        .unwrap()
        .expect("summary section");
    let metadata = summary
        .metadata_indexes
        .iter()
        .map(|i| {
            let m = mcap::read::metadata(&bytes, i).unwrap();
            (m.name, m.metadata)
        })
        .collect();
    Read {
        topics,
        metadata,
        summary,
    }
}

#[test]
fn mcap_holds_exactly_the_run_and_its_metadata() {
    let dir = tmpdir("roundtrip");
    let (csv, mcap) = (dir.join("run.csv"), dir.join("run.mcap"));
    let out = run(&[
        "simulate",
        "--scenario",
        "li2012",
        "--controller",
        "lqr",
        "--duration",
        "3",
        "--seed",
        "5",
        "--sensor-noise",
        "0.001",
        "--json",
        "--csv",
        csv.to_str().unwrap(),
        "--out",
        mcap.to_str().unwrap(),
    ]);
    assert_success(&out);
    assert_eq!(
        entries(&dir),
        ["run.csv", "run.mcap"],
        "no temporary files left"
    );
    let json: Value = serde_json::from_slice(&out.stdout).unwrap();
    let r = read(&mcap);

    // Channels.
    let want = [
        "/body",
        "/cop",
        "/estimate",
        "/measurement",
        "/noise",
        "/solver",
        "/state",
        "/torque",
    ];
    assert_eq!(
        r.topics.keys().map(String::as_str).collect::<Vec<_>>(),
        want
    );
    assert_eq!(r.summary.channels.len(), want.len());
    assert!(r
        .summary
        .chunk_indexes
        .iter()
        .all(|c| c.compression == "zstd"));
    let body_schema = r
        .summary
        .channels
        .values()
        .find(|c| c.topic == "/body")
        .unwrap()
        .schema
        .clone()
        .unwrap();
    assert_eq!(body_schema.name, "foxglove.SceneUpdate");

    // Every step, against the CSV of the same run.
    let text = std::fs::read_to_string(&csv).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    let steps = json["steps"].as_u64().unwrap() as usize;
    assert_eq!(steps, 300);
    assert_eq!(rows.len(), steps);
    for msgs in r.topics.values() {
        assert_eq!(msgs.len(), steps);
    }
    let col = |row: &[&str], name: &str| -> f64 {
        let i = header
            .iter()
            .position(|h| *h == name)
            .unwrap_or_else(|| panic!("no CSV column {name}"));
        row[i].parse().unwrap()
    };
    let dt_ns = 10_000_000u64;
    for (k, row) in rows.iter().enumerate() {
        let get = |topic: &str| {
            let (seq, log, publish, v) = &r.topics[topic][k];
            assert_eq!(*seq as usize, k);
            assert_eq!(*log, k as u64 * dt_ns, "log time = simulated time in ns");
            assert_eq!(publish, log);
            if topic != "/body" {
                assert_eq!(v["k"].as_u64().unwrap() as usize, k);
            }
            v.clone()
        };
        let f = |v: &Value, key: &str| {
            v[key]
                .as_f64()
                .unwrap_or_else(|| panic!("{key} missing: {v}"))
        };
        let state = get("/state");
        assert_eq!(f(&state, "t_s"), col(row, "t_s"));
        for (key, c) in [
            ("theta1_rad", "theta1_rad"),
            ("theta2_rad", "theta2_rad"),
            ("theta1_dot_rad_s", "theta1_dot_rad_s"),
            ("theta2_dot_rad_s", "theta2_dot_rad_s"),
        ] {
            assert_eq!(f(&state, key), col(row, c), "{key} at step {k}");
        }
        assert_eq!(f(&state, "theta1_deg"), col(row, "theta1_rad").to_degrees());
        let est = get("/estimate");
        assert_eq!(f(&est, "theta1_rad"), col(row, "est_theta1_rad"));
        assert_eq!(
            f(&est, "theta2_dot_rad_s"),
            col(row, "est_theta2_dot_rad_s")
        );
        let tq = get("/torque");
        assert_eq!(f(&tq, "commanded_ankle_nm"), col(row, "cmd_ankle_nm"));
        assert_eq!(f(&tq, "commanded_hip_nm"), col(row, "cmd_hip_nm"));
        assert_eq!(f(&tq, "applied_ankle_nm"), col(row, "torque_ankle_nm"));
        assert_eq!(f(&tq, "applied_hip_nm"), col(row, "torque_hip_nm"));
        let cop = get("/cop");
        assert_eq!(f(&cop, "plant_m"), col(row, "cop_m"));
        assert_eq!(f(&cop, "linear_m"), col(row, "cop_linear_m"));
        let solver = get("/solver");
        assert_eq!(solver["backend"], "lqr");
        assert_eq!(
            solver["iterations"].as_u64().unwrap() as f64,
            col(row, "iterations")
        );
        assert!(f(&solver, "time_s") >= 0.0);
        let noise = get("/noise");
        assert_eq!(noise["process_enters"], "state");
        assert_eq!(noise["process"].as_array().unwrap().len(), 4);
        assert!(noise["sensor"]
            .as_array()
            .unwrap()
            .iter()
            .any(|x| x.as_f64().unwrap() != 0.0));
        get("/measurement");
        let scene = get("/body");
        let e = &scene["entities"][0];
        assert_eq!(e["frame_id"], "world");
        assert_eq!(
            f(&e["spheres"][3]["pose"]["position"], "x"),
            col(row, "cop_m"),
            "COP marker"
        );
        // Hip above the ankle, leaning with theta1.
        let hip = &e["lines"][1]["points"][1];
        assert!(f(hip, "z") > 0.8);
        assert_eq!(f(hip, "x").signum(), col(row, "theta1_rad").signum());
    }

    // Metadata.
    assert_eq!(
        r.metadata.keys().collect::<Vec<_>>(),
        ["posture.run", "posture.summary"]
    );
    let run_md = &r.metadata["posture.run"];
    assert_eq!(run_md["tool_version"], env!("CARGO_PKG_VERSION"));
    assert!(!run_md["git_revision"].is_empty());
    let scenario: Value = serde_json::from_str(&run_md["scenario"]).unwrap();
    assert_eq!(scenario, json["scenario"]);
    let s = &r.metadata["posture.summary"];
    assert_eq!(s["truncated"], "false");
    assert_eq!(s["steps"], "300");
    let summary: Value = serde_json::from_str(&s["summary"]).unwrap();
    assert_eq!(summary["metrics"], json["metrics"]);
    assert_eq!(summary["truncated"], false);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn bad_input_exits_2_and_writes_nothing() {
    let dir = tmpdir("bad");
    let out_path = dir.join("x.mcap");
    let o = out_path.to_str().unwrap();
    for args in [
        vec!["simulate", "--noise=-1", "--out", o],
        vec!["simulate", "--delay", "0.105", "--out", o],
        vec!["simulate", "--seeds", "2", "--out", o],
        vec!["simulate", "--out", "/nonexistent-dir/x.mcap"],
        vec!["simulate", "--out", dir.to_str().unwrap()],
        vec![
            "simulate",
            "--duration",
            "1",
            "--out",
            o,
            "--plot",
            "/nonexistent-dir/figs",
        ],
    ] {
        let out = run(&args);
        assert_eq!(
            out.status.code(),
            Some(2),
            "{args:?}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        assert!(
            String::from_utf8_lossy(&out.stderr).contains("invalid"),
            "{args:?}"
        );
        assert!(
            entries(&dir).is_empty(),
            "{args:?} left {:?}",
            entries(&dir)
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn fall_of_the_nonlinear_plant_is_recorded_up_to_the_fall() {
    let dir = tmpdir("fall");
    let path = dir.join("fall.mcap");
    // A strong push and a weak controller: the body falls, the file holds the steps up to it.
    let out = run(&[
        "simulate",
        "--plant",
        "nonlinear",
        "--controller",
        "lqr",
        "--initial-state",
        "0.3,0,0.5,0",
        "--duration",
        "5",
        "--out",
        path.to_str().unwrap(),
        "--json",
    ]);
    let json = success_json(&out);
    let r = read(&path);
    let steps = json["steps"].as_u64().unwrap() as usize;
    assert_eq!(r.topics["/state"].len(), steps);
    let s = &r.metadata["posture.summary"];
    assert_eq!(s["fell"], json["fell"].to_string());
    assert_eq!(s["truncated"], "false");
    let _ = std::fs::remove_dir_all(&dir);
}
