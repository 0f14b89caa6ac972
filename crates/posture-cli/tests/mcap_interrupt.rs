//! Ctrl-C during `simulate --out`: the file is finished with what was simulated, marked
//! truncated, readable; never corrupt, and no temporary file stays behind.

mod common;

use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use common::{bin, entries, tmpdir};

/// Start a long run, wait until it writes, send `signal`, and check what it left.
#[allow(unsafe_code)] // libc::kill (the workspace denies unsafe code elsewhere)
fn interrupt_with(signal: libc::c_int, name: &str) {
    let dir = tmpdir(name);
    let path = dir.join("long.mcap");
    let figs = dir.join("figs");
    let child = Command::new(bin())
        .args([
            "simulate",
            "--scenario",
            "li2012",
            "--controller",
            "lqr",
            "--duration",
            "80000",
            "--out",
        ])
        .arg(&path)
        .arg("--plot")
        .arg(&figs)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let pid = child.id();
    // The temporary name is `.long.mcap.<hash>.<pid>.tmp` (posture_io::atomic).
    let find_tmp = || {
        std::fs::read_dir(&dir).ok().and_then(|rd| {
            rd.filter_map(|e| e.ok()).map(|e| e.path()).find(|p| {
                let n = p.file_name().unwrap().to_string_lossy().into_owned();
                n.starts_with(".long.mcap.") && n.ends_with(&format!(".{pid}.tmp"))
            })
        })
    };
    let start = Instant::now();
    while find_tmp().is_none() && start.elapsed() < Duration::from_secs(60) {
        std::thread::sleep(Duration::from_millis(10));
    }
    let tmp = find_tmp().expect("the run never started writing");
    std::thread::sleep(Duration::from_millis(400));
    // SAFETY: sending a signal to the child we spawned (still running: not yet waited for).
    assert_eq!(unsafe { libc::kill(pid as libc::pid_t, signal) }, 0);
    let out = child.wait_with_output().unwrap();
    assert!(!tmp.exists(), "the temporary file {} stayed", tmp.display());
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(
        out.status.code(),
        Some(130),
        "exit status {:?}: {stderr}",
        out.status
    );
    assert!(stderr.contains("interrupted"), "{stderr}");
    assert!(String::from_utf8_lossy(&out.stdout).contains("interrupted"));
    assert_eq!(
        entries(&dir),
        ["figs", "long.mcap"],
        "no temporary file left"
    );
    assert_eq!(
        entries(&figs),
        ["angles.svg", "cop.svg", "sdf.svg", "torques.svg"]
    );

    // A valid, complete MCAP file with the steps simulated, marked truncated.
    let bytes = std::fs::read(&path).unwrap();
    let mut n_state = 0usize;
    let mut last_k = None;
    for m in mcap::MessageStream::new(&bytes).unwrap() {
        let m = m.expect("every message reads back");
        if m.channel.topic == "/state" {
            assert_eq!(m.sequence as usize, n_state);
            last_k = Some(m.sequence);
            n_state += 1;
        }
    }
    let summary = mcap::Summary::read(&bytes)
        .unwrap()
        .expect("finished: summary section present");
    let stats = summary.stats.as_ref().unwrap();
    assert_eq!(stats.message_count as usize, 8 * n_state);
    assert!(n_state > 0 && n_state < 10_000_000, "{n_state} steps");
    assert_eq!(
        stats.message_end_time,
        u64::from(last_k.unwrap()) * 10_000_000
    );
    let md: Vec<_> = summary
        .metadata_indexes
        .iter()
        .map(|i| mcap::read::metadata(&bytes, i).unwrap())
        .collect();
    assert_eq!(md.len(), 2);
    assert_eq!(md[1].name, "posture.summary");
    assert_eq!(md[1].metadata["truncated"], "true");
    assert_eq!(md[1].metadata["steps"], n_state.to_string());
    let s: serde_json::Value = serde_json::from_str(&md[1].metadata["summary"]).unwrap();
    assert_eq!(s["truncated"], true);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn sigint_leaves_a_complete_file_marked_truncated() {
    interrupt_with(libc::SIGINT, "sigint");
}

#[test]
fn sigterm_leaves_a_complete_file_marked_truncated() {
    interrupt_with(libc::SIGTERM, "sigterm");
}
