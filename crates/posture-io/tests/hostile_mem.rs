//! Hostile inputs of issue 32 owned by the readers: memory without bound (BDS, CSV and TSV
//! files without a size: `/dev/zero`, FIFOs), panics of the C3D parser reaching standard
//! error, and the MCAP files of runs whose metrics are undefined.

use std::io::{Cursor, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::{Duration, Instant};

use posture_io::forceplate::{
    parse_c3d, parse_table, read_bds, read_table, CopColumns, Delimiter, ForcePlateError,
    LengthUnit, RateSource, TableOptions, MAX_LINE_BYTES, MAX_RECORDING_SAMPLES, MAX_TABLE_BYTES,
};
use posture_io::{McapOptions, McapRecorder, Provenance};

/// Panics reported by the process's panic hook (what would print "thread ... panicked" on
/// standard error), counted by a hook installed before any C3D file is parsed.
static REPORTED_PANICS: AtomicUsize = AtomicUsize::new(0);

fn count_reported_panics() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        let previous = std::panic::take_hook();
        std::panic::set_hook(Box::new(move |info| {
            REPORTED_PANICS.fetch_add(1, Ordering::SeqCst);
            previous(info);
        }));
    });
}

fn fixture(name: &str) -> Vec<u8> {
    std::fs::read(
        Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("tests/fixtures/c3d")
            .join(name),
    )
    .unwrap()
}

fn tmpdir(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("posture-io-mem-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Issue 32, class 4: byte 651 of the type-2 fixture set to 127 makes c3dio panic; the reader
/// turns it into a clean error, and the panic hook reports nothing.
#[test]
fn c3dio_panic_is_a_clean_error_and_prints_nothing() {
    count_reported_panics();
    let mut bytes = fixture("bds00001_type2.c3d");
    bytes[651] = 127;
    let before = REPORTED_PANICS.load(Ordering::SeqCst);
    let r = parse_c3d(&bytes, Path::new("damaged.c3d"), 1);
    assert!(matches!(r, Err(ForcePlateError::C3d { .. })), "{r:?}");
    assert_eq!(
        REPORTED_PANICS.load(Ordering::SeqCst),
        before,
        "the panic of c3dio reached the panic hook (printed on standard error)"
    );
}

/// Deterministic seeded mutations of both fixtures (1 to 4 bytes each, anywhere in the
/// parameter section and header, and some anywhere in the file): never a panic out of the
/// reader and never one reported on standard error.
#[test]
fn seeded_c3d_mutations_never_panic_nor_print_a_panic() {
    count_reported_panics();
    let mut seed: u64 = 0x9E37_79B9_7F4A_7C15;
    let mut rng = move || {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        seed
    };
    let before = REPORTED_PANICS.load(Ordering::SeqCst);
    let mut errors = 0;
    for (name, plate) in [("bds00001_type2.c3d", 1), ("bds_two_plates_type4.c3d", 2)] {
        let original = fixture(name);
        for i in 0..200 {
            let mut bytes = original.clone();
            // Most mutations in the header and parameter blocks, where c3dio's indexing is.
            let span = if i % 4 == 0 { bytes.len() } else { 8 * 512 };
            for _ in 0..1 + rng() % 4 {
                let at = (rng() as usize) % span;
                bytes[at] = rng() as u8;
            }
            let r = std::panic::catch_unwind(|| {
                parse_c3d(&bytes, Path::new("mutated.c3d"), plate).is_err()
            });
            errors += usize::from(r.expect("parse_c3d panicked"));
        }
    }
    assert!(
        errors > 50,
        "the mutations should damage most files ({errors})"
    );
    assert_eq!(
        REPORTED_PANICS.load(Ordering::SeqCst),
        before,
        "a panic of c3dio reached the panic hook (printed on standard error)"
    );
}

fn bds_opts() -> TableOptions {
    TableOptions {
        delimiter: Delimiter::Comma,
        columns: CopColumns::Cop {
            ap: "ap".into(),
            ml: "ml".into(),
            units: LengthUnit::M,
        },
        rate: RateSource::Fixed(100.0),
    }
}

/// Issue 32, class 3: `/dev/zero` (no size, no newline) is refused after one line's limit,
/// at once, for BDS and tables alike.
#[test]
fn dev_zero_is_refused_quickly() {
    let t0 = Instant::now();
    let e = read_bds(Path::new("/dev/zero")).unwrap_err().to_string();
    assert!(
        e.contains("MAX_LINE_BYTES") && e.contains("/dev/zero"),
        "{e}"
    );
    let e = read_table(Path::new("/dev/zero"), &bds_opts())
        .unwrap_err()
        .to_string();
    assert!(e.contains("MAX_LINE_BYTES"), "{e}");
    assert!(t0.elapsed() < Duration::from_secs(2), "{:?}", t0.elapsed());
}

/// A regular file over MAX_TABLE_BYTES is refused on its size, before it is read (a sparse
/// file: no disk used).
#[test]
fn a_file_over_the_byte_limit_is_refused_before_reading() {
    let dir = tmpdir("big");
    let path = dir.join("big.csv");
    let f = std::fs::File::create(&path).unwrap();
    f.set_len(MAX_TABLE_BYTES + 1).unwrap();
    let t0 = Instant::now();
    let e = read_table(&path, &bds_opts()).unwrap_err().to_string();
    assert!(
        e.contains("MAX_TABLE_BYTES") && e.contains(&(MAX_TABLE_BYTES + 1).to_string()),
        "{e}"
    );
    assert!(t0.elapsed() < Duration::from_secs(1));
    let e = read_bds(&path).unwrap_err().to_string();
    assert!(e.contains("MAX_TABLE_BYTES"), "{e}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// A FIFO has no size: the byte limit is enforced while reading (blank lines are skipped and
/// never stored, so only the limit stops this one).
#[test]
fn a_stream_over_the_byte_limit_is_refused_while_reading() {
    let dir = tmpdir("fifo");
    let fifo = dir.join("f.csv");
    let ok = std::process::Command::new("mkfifo")
        .arg(&fifo)
        .status()
        .unwrap();
    assert!(ok.success());
    let writer_path = fifo.clone();
    let writer = std::thread::spawn(move || {
        let mut f = std::fs::OpenOptions::new()
            .write(true)
            .open(&writer_path)
            .unwrap();
        f.write_all(b"ap,ml\n").unwrap();
        let mut blank = vec![b' '; MAX_LINE_BYTES - 1];
        blank.push(b'\n');
        // Stops when the reader closes the FIFO (broken pipe).
        while f.write_all(&blank).is_ok() {}
    });
    let e = read_table(&fifo, &bds_opts()).unwrap_err().to_string();
    assert!(e.contains("MAX_TABLE_BYTES"), "{e}");
    writer.join().unwrap();
    let _ = std::fs::remove_dir_all(&dir);
}

/// More rows than MAX_RECORDING_SAMPLES are refused (and exactly that many accepted).
#[test]
fn more_samples_than_the_limit_are_refused() {
    let mut text = String::with_capacity(4 * MAX_RECORDING_SAMPLES + 16);
    text.push_str("ap,ml\n");
    for k in 0..MAX_RECORDING_SAMPLES {
        text.push_str(if k % 2 == 0 { "0,1\n" } else { "1,0\n" });
    }
    let rec = parse_table(&text, Path::new("max.csv"), &bds_opts()).unwrap();
    assert_eq!(rec.len(), MAX_RECORDING_SAMPLES);
    drop(rec);
    text.push_str("0,0\n");
    let e = parse_table(&text, Path::new("over.csv"), &bds_opts())
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("MAX_RECORDING_SAMPLES") && e.contains(&MAX_RECORDING_SAMPLES.to_string()),
        "{e}"
    );
}

/// Issue 32, class 5: a run of one step (undefined COP speed and frequency, written as JSON
/// `null`) reads back from its MCAP file, the undefined metrics as NaN.
#[test]
fn mcap_of_a_run_with_undefined_metrics_reads_back() {
    let mut sc = posture_sim::Scenario::default();
    posture_sim::Overrides {
        duration: Some(0.01),
        ..Default::default()
    }
    .apply(&mut sc)
    .unwrap();
    let prov = Provenance::new("test", "0", "unknown");
    let mut rec =
        McapRecorder::new(Cursor::new(Vec::new()), &sc, &prov, McapOptions::default()).unwrap();
    let summary = posture_sim::run(&sc, &mut rec, None).unwrap();
    assert!(summary.metrics.cop.mean_speed_mm_s.is_nan(), "the case");
    let bytes = rec.finish(&summary).unwrap().into_inner();
    let back = posture_io::read_run_bytes(&bytes, Path::new("short.mcap")).unwrap();
    assert_eq!(back.len(), summary.steps);
    assert!(back.summary.metrics.cop.mean_speed_mm_s.is_nan());
    assert!(back.summary.metrics.cop.mean_freq_hz.is_nan());
    assert_eq!(back.summary.metrics.ankle, summary.metrics.ankle);
    assert_eq!(back.summary.steps, summary.steps);
}

/// A run that falls within its first step (every sway metric undefined) reads back too.
#[test]
fn mcap_of_a_run_that_falls_at_once_reads_back() {
    let mut sc = posture_sim::Scenario::default();
    posture_sim::Overrides {
        duration: Some(1.0),
        initial_state: Some([0.6, 0.0, 0.0, 0.0]),
        ..Default::default()
    }
    .apply(&mut sc)
    .unwrap();
    let prov = Provenance::new("test", "0", "unknown");
    let mut rec =
        McapRecorder::new(Cursor::new(Vec::new()), &sc, &prov, McapOptions::default()).unwrap();
    let summary = posture_sim::run(&sc, &mut rec, None).unwrap();
    assert!(summary.fell, "the case");
    let bytes = rec.finish(&summary).unwrap().into_inner();
    let back = posture_io::read_run_bytes(&bytes, Path::new("fell.mcap")).unwrap();
    assert!(back.summary.fell);
    assert_eq!(back.summary.steps, summary.steps);
    let (a, b) = (&summary.metrics, &back.summary.metrics);
    assert!(a.ankle.mean_abs_deg.is_nan(), "the case: undefined metrics");
    for (x, y) in [
        (a.ankle.mean_abs_deg, b.ankle.mean_abs_deg),
        (a.ankle.sd_deg, b.ankle.sd_deg),
        (a.hip.rms_deg, b.hip.rms_deg),
        (a.cop.rms_mm, b.cop.rms_mm),
        (a.cop.mean_freq_hz, b.cop.mean_freq_hz),
    ] {
        assert!(x == y || (x.is_nan() && y.is_nan()), "{x} read back as {y}");
    }
}
