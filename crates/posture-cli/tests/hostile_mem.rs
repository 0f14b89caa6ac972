//! Issue 32, classes 3 to 5 as the user meets them: memory without bound (recordings without
//! a size, figures of long runs), a C3D parser panic printed before the clean error, and the
//! MCAP files of runs with undefined metrics. Peak memory is the child's `ru_maxrss`
//! (`wait4`).
//!
//! Benchmark of a 24 h run (not run here: a 24 h MCAP file takes about 9 minutes to write):
//! `/usr/bin/time -v posture-cli simulate --duration 86400 --plot d` (548 MB, the metrics'
//! series) and `posture-cli plot day.mcap -o d` (about 11 MB: independent of the length).

mod common;

use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use common::{bin, tmpdir};

/// Run the binary in `dir`; exit code, standard error, peak resident memory (bytes) and
/// wall time.
#[allow(unsafe_code)] // libc::wait4 (the workspace denies unsafe code elsewhere)
#[allow(clippy::zombie_processes)] // reaped by wait4, which also gives its peak memory
fn measured(dir: &Path, args: &[&str]) -> (Option<i32>, String, u64, Duration) {
    let t0 = Instant::now();
    let child = Command::new(bin())
        .args(args)
        .current_dir(dir)
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let pid = child.id() as libc::pid_t;
    let mut stderr = child.stderr.unwrap();
    let reader = std::thread::spawn(move || {
        let mut s = String::new();
        std::io::Read::read_to_string(&mut stderr, &mut s).unwrap();
        s
    });
    let mut status = 0;
    // SAFETY: plain FFI calls on a zeroed rusage owned here, for our own child.
    let mut usage: libc::rusage = unsafe { std::mem::zeroed() };
    let r = unsafe { libc::wait4(pid, &mut status, 0, &mut usage) };
    assert_eq!(r, pid, "wait4");
    let code = libc::WIFEXITED(status).then(|| libc::WEXITSTATUS(status));
    let err = reader.join().unwrap();
    (code, err, usage.ru_maxrss as u64 * 1024, t0.elapsed())
}

const MB: u64 = 1 << 20;

/// `analyze /dev/zero --format bds` reached 8.6 GB in 12 s: now refused at once, naming the
/// limit, in a few MB.
#[test]
fn dev_zero_as_a_recording_is_refused_at_once_in_bounded_memory() {
    let dir = tmpdir("mem-zero");
    for format in ["bds", "csv", "tsv"] {
        let mut args = vec!["analyze", "/dev/zero", "--format", format];
        if format != "bds" {
            args.extend(["--cop-ap", "a", "--cop-ml", "b", "--rate", "100"]);
        }
        let (code, err, rss, t) = measured(&dir, &args);
        assert_eq!(code, Some(2), "{format}: {err}");
        assert!(err.contains("MAX_LINE_BYTES"), "{format}: {err}");
        assert!(!err.contains("panicked"), "{err}");
        assert!(rss < 100 * MB, "{format}: {} MB", rss / MB);
        assert!(t < Duration::from_secs(5), "{format}: {t:?}");
    }
}

/// Byte 651 of the type-2 fixture set to 127 makes c3dio panic: only the clean error is
/// printed, no panic message or backtrace.
#[test]
fn a_c3dio_panic_prints_only_the_clean_error() {
    let dir = tmpdir("mem-c3d");
    let fixture = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../posture-io/tests/fixtures/c3d/bds00001_type2.c3d");
    let mut bytes = std::fs::read(fixture).unwrap();
    bytes[651] = 127;
    std::fs::write(dir.join("damaged.c3d"), &bytes).unwrap();
    let (code, err, _, _) = measured(&dir, &["analyze", "damaged.c3d"]);
    assert_eq!(code, Some(2), "{err}");
    assert!(err.contains("damaged.c3d"), "{err}");
    assert!(
        !err.contains("panicked") && !err.contains("backtrace"),
        "{err}"
    );
    assert!(err.lines().count() <= 3, "{err}");
}

/// `simulate --duration 0.01` (no COP speed or frequency) and a run that falls at once (no
/// sway metrics) write MCAP files that `plot` reads.
#[test]
fn runs_with_undefined_metrics_plot_from_their_files() {
    let dir = tmpdir("mem-null");
    for (name, extra) in [
        ("short", vec!["--duration", "0.01"]),
        (
            "fell",
            vec!["--duration", "1", "--initial-state", "0.6,0,0,0"],
        ),
    ] {
        let file = format!("{name}.mcap");
        let mut args = vec!["simulate", "--out", &file];
        args.extend(extra);
        let (code, err, _, _) = measured(&dir, &args);
        assert_eq!(code, Some(0), "{name}: {err}");
        let out = format!("{name}-figs");
        let (code, err, _, _) = measured(&dir, &["plot", &file, "-o", &out]);
        assert_eq!(code, Some(0), "plot {name}: {err}");
        assert_eq!(std::fs::read_dir(dir.join(&out)).unwrap().count(), 4);
    }
}

/// The figures' memory does not grow with the run: `plot` of a 20-minute run's file (160 MB
/// before: 478 MB an hour, 11.3 GB for a day) and `simulate --plot` of 2 h (356 MB before)
/// stay within a bound that also holds for 24 h. What still grows is the summary's metric
/// series (about 23 MB an hour, 548 MB for 24 h): `simulate --plot` of 2 h must stay under
/// 1/12 of 1 GB.
#[test]
fn figures_of_long_runs_take_bounded_memory() {
    let dir = tmpdir("mem-long");
    let (code, err, _, _) = measured(&dir, &["simulate", "--duration", "1200", "--out", "r.mcap"]);
    assert_eq!(code, Some(0), "{err}");
    let (code, err, rss, _) = measured(&dir, &["plot", "r.mcap", "-o", "figs"]);
    assert_eq!(code, Some(0), "{err}");
    assert!(rss < 60 * MB, "plot of a 20 min run: {} MB", rss / MB);
    let (code, err, rss, _) =
        measured(&dir, &["simulate", "--duration", "7200", "--plot", "figs2"]);
    assert_eq!(code, Some(0), "{err}");
    assert!(
        rss < 1024 * MB / 12,
        "simulate --plot of 2 h: {} MB",
        rss / MB
    );
}
