//! Hostile input (issue 17): output paths that are devices, FIFOs, symbolic links or the
//! inputs themselves; absurd sizes; closed pipes; malformed TOML. Each case runs the built
//! binary with a timeout, so that a regression to a hang fails instead of blocking CI.
//!
//! Nothing here can replace a system file: `/dev/null` is never used as an output; the
//! write-through of a device is tested on `/dev/full` only after the same code path was seen
//! to keep a FIFO in a temporary directory a FIFO.

mod common;

use std::os::unix::fs::FileTypeExt;
use std::path::Path;
use std::process::{Child, Command, Output, Stdio};
use std::time::{Duration, Instant};

use common::{bin, stderr, tmpdir};

/// Longest any case may take (each is refused up front or a run of at most a second).
const CASE_TIMEOUT: Duration = Duration::from_secs(60);

/// Wait for `child` at most [`CASE_TIMEOUT`]; kill it and fail past that.
fn wait(mut child: Child, what: &str) -> Output {
    let t0 = Instant::now();
    loop {
        if child.try_wait().unwrap().is_some() {
            return child.wait_with_output().unwrap();
        }
        if t0.elapsed() > CASE_TIMEOUT {
            let _ = child.kill();
            panic!("{what}: no answer within {CASE_TIMEOUT:?} (a hang)");
        }
        std::thread::sleep(Duration::from_millis(20));
    }
}

fn run_in(dir: &Path, args: &[&str]) -> Output {
    let child = Command::new(bin())
        .args(args)
        .current_dir(dir)
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    wait(child, &args.join(" "))
}

/// Exit code 2 and a message containing every word of `words`.
fn refused(o: &Output, words: &[&str], what: &str) {
    let e = stderr(o);
    assert_eq!(o.status.code(), Some(2), "{what}: {e}");
    for w in words {
        assert!(e.contains(w), "{what}: no `{w}` in: {e}");
    }
    assert!(!e.contains("panicked"), "{what}: {e}");
    assert!(e.lines().count() <= 8, "{what}: a long message: {e}");
}

/// No temporary file left in `dir`.
fn no_leftovers(dir: &Path, what: &str) {
    if !dir.exists() {
        return;
    }
    let left: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .filter_map(|e| e.ok())
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| n.contains(".tmp"))
        .collect();
    assert!(left.is_empty(), "{what}: left behind {left:?}");
}

#[allow(unsafe_code)] // libc::mkfifo (the workspace denies unsafe code elsewhere)
fn mkfifo(p: &Path) {
    let c = std::ffi::CString::new(p.as_os_str().as_encoded_bytes()).unwrap();
    // SAFETY: a valid NUL-terminated path.
    assert_eq!(unsafe { libc::mkfifo(c.as_ptr(), 0o644) }, 0, "mkfifo");
}

/// Issue item 1: FIFOs, symbolic links and devices are written through or followed, never
/// replaced by a regular file; `/dev/full` is an I/O error naming it.
#[test]
fn special_outputs_are_written_through_never_replaced() {
    let d = tmpdir("special");
    // A FIFO: written through to a reader.
    let fifo = d.join("pipe.csv");
    mkfifo(&fifo);
    let reader = {
        let fifo = fifo.clone();
        std::thread::spawn(move || std::fs::read_to_string(fifo).unwrap())
    };
    let o = run_in(&d, &["simulate", "--duration", "0.2", "--csv", "pipe.csv"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let got = reader.join().unwrap();
    assert!(got.starts_with("t_s,theta1_rad"), "{got:.80}");
    assert_eq!(got.lines().count(), 21, "header and 20 steps");
    assert!(std::fs::symlink_metadata(&fifo)
        .unwrap()
        .file_type()
        .is_fifo());
    no_leftovers(&d, "FIFO");

    // MCAP needs seeks: a FIFO is refused up front (and stays a FIFO).
    let o = run_in(&d, &["simulate", "--duration", "0.2", "--out", "pipe.csv"]);
    refused(&o, &["--out", "FIFO", "regular file"], "--out FIFO");
    assert!(std::fs::symlink_metadata(&fifo)
        .unwrap()
        .file_type()
        .is_fifo());

    // A symbolic link to a regular file: the target is replaced, the link stays a link.
    std::fs::write(d.join("target.csv"), "old").unwrap();
    std::os::unix::fs::symlink("target.csv", d.join("link.csv")).unwrap();
    let o = run_in(&d, &["simulate", "--duration", "0.2", "--csv", "link.csv"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let meta = std::fs::symlink_metadata(d.join("link.csv")).unwrap();
    assert!(meta.file_type().is_symlink(), "the link was replaced");
    let target = std::fs::read_to_string(d.join("target.csv")).unwrap();
    assert!(target.starts_with("t_s,"), "{target:.40}");
    no_leftovers(&d, "symlink");

    // A dangling link is refused.
    std::os::unix::fs::symlink("nowhere/x.csv", d.join("dangling.csv")).unwrap();
    let o = run_in(
        &d,
        &["simulate", "--duration", "0.2", "--csv", "dangling.csv"],
    );
    refused(&o, &["--csv", "symbolic link"], "dangling link");

    // A device: /dev/full is written through, its "no space" is an I/O error naming it, and
    // it stays a character device.
    let o = run_in(&d, &["simulate", "--duration", "0.2", "--csv", "/dev/full"]);
    let e = stderr(&o);
    assert_eq!(o.status.code(), Some(1), "{e}");
    assert!(e.contains("/dev/full") && e.contains("No space"), "{e}");
    assert_eq!(e.matches("No space").count(), 1, "the cause said once: {e}");
    assert!(!e.to_lowercase().contains("solver"), "{e}");
    let full = std::fs::symlink_metadata("/dev/full").unwrap();
    assert!(full.file_type().is_char_device());
    let _ = std::fs::remove_dir_all(&d);
}

/// Issue items 2 and 3: an output equal to an input or to another output (canonical paths)
/// is refused before the run, and nothing is written.
#[test]
fn outputs_equal_to_inputs_are_refused() {
    let d = tmpdir("same");
    let scen = "seed = 1\n[timing]\nduration_s = 0.2\n";
    std::fs::write(d.join("s.toml"), scen).unwrap();
    std::fs::write(d.join("b.toml"), "preset = \"winter\"\n").unwrap();
    std::fs::create_dir(d.join("sub")).unwrap();
    std::os::unix::fs::symlink("s.toml", d.join("alias.toml")).unwrap();
    let cases: Vec<(Vec<&str>, &[&str])> = vec![
        (
            vec!["--scenario", "s.toml", "--out", "s.toml"],
            &["--out", "--scenario"],
        ),
        (
            vec!["--scenario", "s.toml", "--csv", "./sub/../s.toml"],
            &["--csv", "--scenario"],
        ),
        (
            vec!["--scenario", "s.toml", "--csv", "alias.toml"],
            &["--csv", "--scenario"],
        ),
        (
            vec![
                "--body-file",
                "b.toml",
                "--csv",
                "b.toml",
                "--duration",
                "0.2",
            ],
            &["--csv", "--body-file"],
        ),
        (
            vec!["--csv", "a.csv", "--out", "./a.csv", "--duration", "0.2"],
            &["--out", "--csv"],
        ),
        (
            vec!["--csv", "a.csv", "--plot", "a.csv", "--duration", "0.2"],
            &["--plot", "--csv"],
        ),
        (
            vec!["--csv", "sub/cop.svg", "--plot", "sub", "--duration", "0.2"],
            &["--plot", "--csv"],
        ),
    ];
    for (args, words) in cases {
        let mut v = vec!["simulate"];
        v.extend(&args);
        let o = run_in(&d, &v);
        refused(&o, words, &args.join(" "));
        assert_eq!(std::fs::read_to_string(d.join("s.toml")).unwrap(), scen);
        assert_eq!(
            std::fs::read_to_string(d.join("b.toml")).unwrap(),
            "preset = \"winter\"\n"
        );
        assert!(!d.join("a.csv").exists(), "{args:?}");
        no_leftovers(&d, &args.join(" "));
    }
    // plot: an output figure equal to the input (an MCAP file renamed to a figure's name;
    // `simulate --out` itself refuses a name that ends in .svg).
    let o = run_in(
        &d,
        &["simulate", "--duration", "0.2", "--out", "figs/run.mcap"],
    );
    assert_eq!(o.status.code(), Some(2), "no figs dir yet: {}", stderr(&o));
    std::fs::create_dir(d.join("figs")).unwrap();
    let o = run_in(
        &d,
        &["simulate", "--duration", "0.2", "--out", "figs/run.mcap"],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    std::fs::rename(d.join("figs/run.mcap"), d.join("figs/cop.svg")).unwrap();
    let o = run_in(&d, &["plot", "figs/cop.svg", "-o", "figs"]);
    refused(&o, &["--output", "FILE.mcap"], "plot onto its input");
    let _ = std::fs::remove_dir_all(&d);
}

/// Issue items 4, 7, 11, 12, 13, 14: absurd values are refused up front (exit 2, quickly),
/// naming the parameter with a readable number.
#[test]
fn absurd_values_are_refused_up_front() {
    let d = tmpdir("absurd");
    std::fs::write(d.join("heavy.toml"), "[trunk]\nmass = 1e300\n").unwrap();
    std::fs::write(
        d.join("junk.toml"),
        "initial_state = [0.1, 0.2, 0.3, 0.4, \"junk\", {a=1}]\n",
    )
    .unwrap();
    std::fs::write(
        d.join("five.toml"),
        "initial_state = [0.1, 0.2, 0.3, 0.4, 0.5]\n",
    )
    .unwrap();
    std::fs::write(d.join("bodytab.toml"), "[body]\nfoo = 1\n").unwrap();
    let cases: Vec<(Vec<&str>, Vec<&str>)> = vec![
        (
            vec!["linearize", "--body-file", "heavy.toml"],
            vec!["trunk.mass", "1e300"],
        ),
        (
            vec!["simulate", "--body-file", "heavy.toml"],
            vec!["trunk.mass", "1e300"],
        ),
        (
            vec!["simulate", "--seeds", "18446744073709551615"],
            vec!["--seeds", "10000"],
        ),
        (vec!["simulate", "--seeds", "1000000000"], vec!["--seeds"]),
        (
            vec!["simulate", "--seeds", "2", "--threads", "1000000"],
            vec!["--threads"],
        ),
        (
            vec!["simulate", "--delay", "1e7"],
            vec!["sensory_delay", "10000000", "[0, 2]"],
        ),
        (vec!["simulate", "--delay", "1e5"], vec!["sensory_delay"]),
        (
            vec!["simulate", "--sensory-delay", "1e12"],
            vec!["sensory_delay", "1e12"],
        ),
        (vec!["simulate", "--horizon", "1e6"], vec!["horizon_s"]),
        (vec!["simulate", "--duration", "1e6"], vec!["duration_s"]),
        (
            vec!["simulate", "--duration", "1e6", "--controller", "lqr"],
            vec!["duration_s"],
        ),
        (
            vec!["simulate", "--duration", "0.005"],
            vec!["duration_s", "dt_s"],
        ),
        (
            vec!["simulate", "--dt", "1e-300"],
            vec!["timing.dt_s", "1e-300"],
        ),
        (vec!["linearize", "--dt", "50"], vec!["--dt", "50"]),
        (vec!["linearize", "--dt", "1000"], vec!["--dt"]),
        (
            vec!["simulate", "--scenario", "junk.toml"],
            vec!["initial_state", "four"],
        ),
        (
            vec!["simulate", "--scenario", "five.toml"],
            vec!["initial_state", "four"],
        ),
        (
            vec!["simulate", "--scenario", "bodytab.toml"],
            vec!["scenario", "`body`", "foo"],
        ),
        (
            vec!["simulate", "--q", "1e308"],
            vec!["controller.q", "1e308"],
        ),
        (
            vec!["simulate", "--r2", "1e308"],
            vec!["controller.r2", "1e308"],
        ),
        (
            vec!["simulate", "--sensor-noise", "1e308"],
            vec!["noise.sensor_sigma", "1e308"],
        ),
        (
            vec!["simulate", "--noise", "100"],
            vec!["noise.sigma", "100"],
        ),
        (
            vec![
                "simulate",
                "--initial-state",
                "0,0",
                "--initial-state",
                "0,0",
            ],
            vec!["--initial-state"],
        ),
        (
            vec!["simulate", "--initial-state", "0,0,0,0,0"],
            vec!["--initial-state"],
        ),
        (
            vec!["simulate", "--cop-power", "34"],
            vec!["cop_power", "32"],
        ),
    ];
    for (args, words) in cases {
        let t0 = Instant::now();
        let o = run_in(&d, &args);
        refused(&o, &words, &args.join(" "));
        assert!(
            !stderr(&o).contains("00000000000"),
            "{args:?}: {}",
            stderr(&o)
        );
        assert!(
            t0.elapsed() < Duration::from_secs(20),
            "{args:?} took {:?}: not refused up front",
            t0.elapsed()
        );
    }
    let _ = std::fs::remove_dir_all(&d);
}

/// Issue item 6: a closed pipe ends the program quietly (141, no panic); `> /dev/full` is an
/// I/O error (exit 1).
#[test]
fn closed_or_full_stdout_is_not_a_panic() {
    let mut child = Command::new(bin())
        .args(["simulate", "--duration", "1", "--json"])
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    drop(child.stdout.take());
    let o = wait(child, "closed pipe");
    assert_eq!(o.status.code(), Some(141), "{}", stderr(&o));
    assert!(stderr(&o).is_empty(), "{}", stderr(&o));

    let full = std::fs::OpenOptions::new()
        .write(true)
        .open("/dev/full")
        .unwrap();
    let child = Command::new(bin())
        .args(["scenarios"])
        .stdout(Stdio::from(full))
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let o = wait(child, "/dev/full");
    let e = stderr(&o);
    assert_eq!(o.status.code(), Some(1), "{e}");
    assert!(
        e.contains("standard output") && !e.contains("panicked"),
        "{e}"
    );
    assert_eq!(e.matches("No space").count(), 1, "the cause said once: {e}");
}

/// `--out` writes MCAP, so a name that says another format is refused before the run (no
/// file made); `.MCAP` and a name without an extension are accepted.
#[test]
fn out_refuses_a_name_of_another_format() {
    let d = tmpdir("mcapname");
    for name in ["run.csv", "run.json"] {
        let o = run_in(&d, &["simulate", "--duration", "0.2", "--out", name]);
        refused(&o, &["--out", name, ".mcap", "--csv"], name);
        assert!(!d.join(name).exists(), "{name} was created");
        no_leftovers(&d, name);
    }
    for name in ["run.MCAP", "run"] {
        let o = run_in(&d, &["simulate", "--duration", "0.2", "--out", name]);
        assert!(o.status.success(), "{name}: {}", stderr(&o));
        assert!(d.join(name).is_file(), "{name}");
    }
    let _ = std::fs::remove_dir_all(&d);
}

/// Issue item 10: failed runs leave no temporary file; a 245-character file name works
/// (the temporary name stays within the 255-byte limit); `--out DIR/` is refused.
#[test]
fn temporary_files_never_stay_and_long_names_work() {
    let d = tmpdir("tmp");
    let o = run_in(&d, &["simulate", "--duration", "0.2", "--out", "newdir/"]);
    refused(&o, &["--out", "directory"], "--out newdir/");
    no_leftovers(&d, "--out newdir/");
    assert!(!d.join("newdir").exists());

    let long = format!("{}.csv", "n".repeat(241));
    assert_eq!(long.len(), 245);
    let o = run_in(&d, &["simulate", "--duration", "0.2", "--csv", &long]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(d.join(&long).is_file());
    no_leftovers(&d, "long name");

    // A failure during the run (a diverging ... ) is covered by --csv /dev/full above; an
    // output directory that refuses files fails before the run, quickly.
    let t0 = Instant::now();
    let o = run_in(
        &d,
        &[
            "simulate",
            "--duration",
            "600",
            "--plot",
            "/proc/posture-figs",
        ],
    );
    refused(&o, &["--plot", "cannot create files"], "--plot /proc/...");
    assert!(t0.elapsed() < Duration::from_secs(20), "{:?}", t0.elapsed());
    let _ = std::fs::remove_dir_all(&d);
}

/// Issue item 14: control characters of a body name are escaped on the terminal.
#[test]
fn control_characters_in_names_are_escaped() {
    let d = tmpdir("ctl");
    std::fs::write(
        d.join("evil.toml"),
        "preset = \"winter\"\nname = \"evil\\u001b[31m\\u0007\\nname\"\n",
    )
    .unwrap();
    let o = run_in(&d, &["linearize", "--body-file", "evil.toml"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(
        !out.contains('\u{1b}') && !out.contains('\u{7}'),
        "raw control characters"
    );
    assert!(out.contains("evil\\u{1b}[31m\\u{7}\\nname"), "{out:.200}");
    let _ = std::fs::remove_dir_all(&d);
}

/// Issue item 5: `plot` of a run whose angles alternate +-1e308 is refused with a message,
/// quickly (it hung padding the axis to infinity).
#[test]
fn plot_of_absurd_values_is_refused() {
    let d = tmpdir("plot");
    let o = run_in(&d, &["simulate", "--duration", "0.5", "--out", "run.mcap"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let mut run = posture_io::read_run(&d.join("run.mcap")).unwrap();
    // +-1e306 rad: the MCAP file holds degrees, +-5.7e307 (finite).
    for (k, s) in run.trajectory.state.iter_mut().enumerate() {
        s[0] = if k % 2 == 0 { 1e306 } else { -1e306 };
    }
    posture_io::write_run(
        &d.join("absurd.mcap"),
        &run,
        &posture_io::Provenance::new("test", "0", "none"),
        posture_io::McapOptions::default(),
    )
    .unwrap();
    let o = run_in(&d, &["plot", "absurd.mcap", "-o", "figs"]);
    let e = stderr(&o);
    assert_eq!(o.status.code(), Some(1), "{e}");
    assert!(e.contains("drawable range") && e.contains("e307"), "{e}");
    assert!(!d.join("figs").join("cop.svg").exists());
    no_leftovers(&d.join("figs"), "plot");
    let _ = std::fs::remove_dir_all(&d);
}

/// Issue item 14: a run that falls within its first step says its metrics mean nothing (the
/// energy of one sample is 0, not a result).
#[test]
fn a_fall_in_the_first_step_says_so() {
    let d = tmpdir("fall");
    let o = run_in(
        &d,
        &[
            "simulate",
            "--initial-state",
            "0.9,0,0,0",
            "--duration",
            "1",
        ],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(out.contains("fell within its first step"), "{out}");
    // A run whose metrics cover more than one sample says nothing of the kind.
    let o = run_in(
        &d,
        &[
            "simulate",
            "--noise-input",
            "state",
            "--noise",
            "1",
            "--duration",
            "1",
        ],
    );
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(out.contains("FELL") && !out.contains("first step"), "{out}");
    assert!(!out.contains("-0.0000"), "{out}");
    let _ = std::fs::remove_dir_all(&d);
}
