//! The C3D force-platform reader on fixtures written from shared BDS trials
//! (`scripts/make_c3d_fixtures.py`, ezc3d): the same metrics as the BDS source, type 2 and a
//! type 4 plate with a calibration matrix, plate selection, and bad files.

mod common;

use std::path::{Path, PathBuf};

use posture_io::forceplate::{
    analyze_recording, detect_format, parse_c3d, read_bds, read_c3d, CopRecording, FileFormat,
    ForcePlateError, TrialAnalysis,
};

/// Relative agreement asked of every metric on a C3D fixture with the metric on its BDS
/// source. The C3D COP comes from the forces and moments, the BDS reader's from the file's COP
/// columns: the two differ per sample by the BDS file's 6 printed decimals (COP to 1e-8 m,
/// moments to 1e-6 N m, i.e. 2e-9 m of COP) and the fixture's float32 channels (7 digits of a
/// 540 N force and a 43000 N mm moment: 1e-8 m). Against sample-to-sample steps of about 5e-5
/// m (path lengths, speeds) and sways of 3 mm, that is at most about 1e-6 relative (measured:
/// at most 2e-6 on the speed); 1e-5 leaves a margin and still fails for any real error (a
/// transposed calibration matrix or a wrong ORIGIN height moves the metrics by percent).
const C3D_VS_BDS_REL_TOL: f64 = 1e-5;

/// Per-sample agreement of the C3D COP with the BDS COP columns, m (the errors above).
const C3D_VS_BDS_SAMPLE_M: f64 = 5e-8;

fn fixture(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/fixtures/c3d")
        .join(name)
}

/// The first `n` samples of a BDS trial.
fn bds(dir: &Path, trial: &str, n: usize) -> CopRecording {
    let r = read_bds(&dir.join(format!("{trial}.txt"))).unwrap();
    CopRecording::new(
        r.source.clone(),
        r.rate_hz,
        r.ap_m[..n].to_vec(),
        r.ml_m[..n].to_vec(),
    )
    .unwrap()
}

fn metrics(a: &TrialAnalysis) -> Vec<(&'static str, f64)> {
    let mut v = vec![
        ("area_cm2", a.cop.area_cm2),
        ("mean_speed_cm_s", a.cop.mean_speed_cm_s),
        ("mean_freq_hz", a.cop.mean_freq_hz),
        ("ap.rms_mm", a.ap.rms_mm),
        ("ap.range_mm", a.ap.range_mm),
        ("ap.mean_speed_mm_s", a.ap.mean_speed_mm_s),
        ("ap.mean_freq_hz", a.ap.mean_freq_hz),
    ];
    // A fit that the record does not allow is None on both sides (compared by the caller).
    if let Some(s) = a.sdf_ap {
        v.extend([
            ("critical_time_s", s.critical_time_s),
            ("critical_msd_mm2", s.critical_msd_mm2),
            ("d_short_mm2_s", s.d_short_mm2_s),
            ("d_long_mm2_s", s.d_long_mm2_s),
        ]);
    }
    v
}

fn assert_same(c3d: &CopRecording, bds: &CopRecording, what: &str) {
    assert_eq!(c3d.len(), bds.len(), "{what}: samples");
    assert!((c3d.rate_hz - bds.rate_hz).abs() < 1e-9, "{what}: rate");
    let worst = c3d
        .ap_m
        .iter()
        .zip(&bds.ap_m)
        .chain(c3d.ml_m.iter().zip(&bds.ml_m))
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    println!("{what}: largest per-sample COP difference {worst:.2e} m");
    assert!(
        worst < C3D_VS_BDS_SAMPLE_M,
        "{what}: COP differs by {worst} m"
    );
    let (a, b) = (
        analyze_recording(c3d).unwrap(),
        analyze_recording(bds).unwrap(),
    );
    assert_eq!(a.sdf_ap.is_some(), b.sdf_ap.is_some(), "{what}: SDF fit");
    let mut worst_rel = 0.0_f64;
    for ((name, x), (_, y)) in metrics(&a).into_iter().zip(metrics(&b)) {
        let rel = (x - y).abs() / y.abs();
        worst_rel = worst_rel.max(rel);
        assert!(
            rel < C3D_VS_BDS_REL_TOL,
            "{what}: {name} {x} (C3D) vs {y} (BDS), {rel:.1e} relative"
        );
    }
    println!("{what}: largest relative metric difference {worst_rel:.1e}");
}

#[test]
fn type2_plate_gives_the_bds_metrics() {
    let dir = common::bds_dir();
    let c3d = read_c3d(&fixture("bds00001_type2.c3d"), 1).unwrap();
    assert_eq!(c3d.len(), 6000);
    assert_same(&c3d, &bds(&dir, "BDS00001", 6000), "type 2");
}

#[test]
fn type4_plate_with_calibration_and_plate_selection() {
    let dir = common::bds_dir();
    let path = fixture("bds_two_plates_type4.c3d");
    // Plate 2 (type 4, calibration matrix, ORIGIN written with a positive z).
    let p2 = read_c3d(&path, 2).unwrap();
    assert_same(&p2, &bds(&dir, "BDS00001", 3000), "type 4 (plate 2)");
    // Plate 1 (type 2, channels in another order) is another trial.
    let p1 = read_c3d(&path, 1).unwrap();
    assert_same(&p1, &bds(&dir, "BDS00002", 3000), "type 2 (plate 1)");
}

#[test]
fn type4_calibration_matrix_matters() {
    // Without the fixture's cross-talk terms the COP would be another: checked by reading the
    // type 4 plate's channels as if the plate were of type 2 (the TYPE parameter's byte of
    // plate 2 patched from 4 to 2). The sway differs by far more than the tolerance.
    let path = fixture("bds_two_plates_type4.c3d");
    let bytes = std::fs::read(&path).unwrap();
    let good = analyze_recording(&parse_c3d(&bytes, &path, 2).unwrap()).unwrap();
    let patched = patch_type(&bytes, 4, 2);
    match parse_c3d(&patched, &path, 2) {
        Ok(r) => {
            let bad = analyze_recording(&r).unwrap();
            let rel = (bad.ap.rms_mm - good.ap.rms_mm).abs() / good.ap.rms_mm;
            assert!(rel > 100.0 * C3D_VS_BDS_REL_TOL, "{rel}");
        }
        // The uncalibrated channels may also put the COP off the plate.
        Err(e) => assert!(e.to_string().contains("COP"), "{e}"),
    }
}

/// The bytes with the TYPE parameter's data (`[2, from]` as i16) changed to `[2, to]`.
fn patch_type(bytes: &[u8], from: i16, to: i16) -> Vec<u8> {
    let mut v = bytes.to_vec();
    let at = v
        .windows(4)
        .position(|w| w == b"TYPE")
        .expect("TYPE parameter");
    let data: Vec<u8> = [2_i16, from].iter().flat_map(|x| x.to_le_bytes()).collect();
    let rel = v[at..]
        .windows(4)
        .position(|w| w == data.as_slice())
        .expect("TYPE data");
    let p = at + rel + 2;
    v[p..p + 2].copy_from_slice(&to.to_le_bytes());
    v
}

fn c3d_error(bytes: &[u8], plate: usize) -> (String, String) {
    let source = Path::new("bad.c3d");
    match parse_c3d(bytes, source, plate) {
        Err(ForcePlateError::C3d {
            path,
            field,
            message,
        }) => {
            assert_eq!(path, source);
            let text = ForcePlateError::C3d {
                path: path.clone(),
                field: field.clone(),
                message: message.clone(),
            }
            .to_string();
            assert!(text.starts_with("bad.c3d: "), "{text}");
            (field, message)
        }
        Err(e) => panic!("expected a C3D error, got {e}"),
        Ok(r) => panic!("expected an error, read {} samples", r.len()),
    }
}

/// Replace the first occurrence of `from` by `to` (same length).
fn rename(bytes: &[u8], from: &[u8], to: &[u8]) -> Vec<u8> {
    assert_eq!(from.len(), to.len());
    let mut v = bytes.to_vec();
    let at = v
        .windows(from.len())
        .position(|w| w == from)
        .unwrap_or_else(|| panic!("{:?} not found", String::from_utf8_lossy(from)));
    v[at..at + to.len()].copy_from_slice(to);
    v
}

#[test]
fn bad_files_name_file_and_field() {
    let bytes = std::fs::read(fixture("bds00001_type2.c3d")).unwrap();

    // Plate numbers.
    let (field, message) = c3d_error(&bytes, 2);
    assert_eq!(field, "plate");
    assert!(message.contains("FORCE_PLATFORM:USED = 1"), "{message}");
    assert!(matches!(
        parse_c3d(&bytes, Path::new("x.c3d"), 0),
        Err(ForcePlateError::InvalidOption(_))
    ));
    let two = std::fs::read(fixture("bds_two_plates_type4.c3d")).unwrap();
    let (field, message) = c3d_error(&two, 3);
    assert_eq!(field, "plate");
    assert!(message.contains("valid 1 to 2"), "{message}");

    // Truncated: inside the data, inside the parameters, inside the header.
    let (field, message) = c3d_error(&bytes[..bytes.len() / 2], 1);
    assert_eq!(field, "data");
    assert!(
        message.contains("truncated") && message.contains("6000 frames"),
        "{message}"
    );
    let (field, message) = c3d_error(&bytes[..700], 1);
    assert!(field == "parameters" || field == "data", "{field}");
    assert!(message.contains("truncated"), "{message}");
    let (field, _) = c3d_error(&bytes[..100], 1);
    assert_eq!(field, "header");

    // Not a C3D file.
    let (field, message) = c3d_error(&[b'x'; 2048], 1);
    assert_eq!(field, "header");
    assert!(message.contains("not a C3D file"), "{message}");

    // No FORCE_PLATFORM group (the group's name changed), a missing parameter.
    let none = rename(&bytes, b"FORCE_PLATFORM", b"FORCE_PLATFOXX");
    let (field, message) = c3d_error(&none, 1);
    assert_eq!(field, "FORCE_PLATFORM");
    assert!(message.contains("no FORCE_PLATFORM"), "{message}");
    let no_channel = rename(&bytes, b"CHANNEL", b"CHANNEX");
    let (field, message) = c3d_error(&no_channel, 1);
    assert_eq!(field, "FORCE_PLATFORM:CHANNEL");
    assert_eq!(message, "missing");
    let no_cal = rename(&two, b"CAL_MATRIX", b"CAL_MATRIY");
    let (field, _) = c3d_error(&no_cal, 2);
    assert_eq!(field, "FORCE_PLATFORM:CAL_MATRIX");
    // ... which plate 1, of type 2, does not need.
    assert!(parse_c3d(&no_cal, Path::new("x.c3d"), 1).is_ok());

    // Parameters that claim more channels than the header's frames hold.
    let mut more = bytes.clone();
    more[4..6].copy_from_slice(&5_u16.to_le_bytes());
    let (field, message) = c3d_error(&more, 1);
    assert_eq!(field, "ANALOG:USED");
    assert!(message.contains("7 channels"), "{message}");

    // Moments in a unit that is not one.
    let volts = rename(&bytes, b"Nmm", b"Vmm");
    let (field, message) = c3d_error(&volts, 1);
    assert_eq!(field, "ANALOG:UNITS");
    assert!(message.contains("Vmm"), "{message}");
    // Moments in N m while the data are in N mm: the COP is 1000 times too far, off the plate.
    let mut nm = bytes.clone();
    for _ in 0..3 {
        nm = rename(&nm, b"Nmm", b"N m");
    }
    let (field, message) = c3d_error(&nm, 1);
    assert_eq!(field, "COP");
    assert!(message.contains("off plate 1"), "{message}");
}

#[test]
fn truncation_anywhere_is_an_error_and_never_a_panic() {
    let bytes = std::fs::read(fixture("bds_two_plates_type4.c3d")).unwrap();
    // The file's last 512-byte block holds the last frames and padding; any cut before the
    // last frame's end is an error.
    let data_end = bytes.len() - 512;
    let mut cut = 0;
    while cut < data_end {
        let r = parse_c3d(&bytes[..cut], Path::new("cut.c3d"), 2);
        assert!(
            matches!(r, Err(ForcePlateError::C3d { .. })),
            "cut at {cut}: {:?}",
            r.map(|r| r.len())
        );
        cut += 997;
    }
}

#[test]
fn format_detection_by_extension_and_content() {
    let path = fixture("bds00001_type2.c3d");
    assert_eq!(detect_format(&path), FileFormat::C3d);
    let dir = std::env::temp_dir().join(format!("posture-io-c3d-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let renamed = dir.join("trial.dat");
    std::fs::copy(&path, &renamed).unwrap();
    assert_eq!(detect_format(&renamed), FileFormat::C3d);
    let csv = dir.join("t.csv");
    std::fs::write(&csv, "time,x\n0,1\n").unwrap();
    assert_eq!(detect_format(&csv), FileFormat::Csv);
    let txt = dir.join("t.txt");
    std::fs::write(&txt, "P\u{1}abc").unwrap();
    assert_eq!(detect_format(&txt), FileFormat::Tsv);
    let _ = std::fs::remove_dir_all(&dir);
}
