//! Force-plate readers: the 120 bundled BDS trials (10 young adults, `data/bds`) against the
//! data set authors' published metrics, the AP axis decision, the generic table reader and its
//! errors.

mod common;

use std::path::Path;

use posture_io::forceplate::{
    analyze_recording, cop_from_forces, parse_bds, parse_table, read_bds, CopColumns, Delimiter,
    ForcePlateError, LengthUnit, RateSource, TableOptions,
};

/// The agreement asked of the published values: 1e-6 relative (they are printed to 16 digits;
/// the residual differences are round-off and scipy's numerical F quantile, about 1e-12).
const PUBLISHED_REL_TOL: f64 = 1e-6;

/// (trial, COParea, COPvelo, COPmfreq) from the published table.
fn published(dir: &Path) -> Vec<(String, f64, f64, f64)> {
    let text = std::fs::read_to_string(dir.join("BDSinfoCOP-subset.tsv")).unwrap();
    let mut lines = text.lines();
    let head: Vec<&str> = lines.next().unwrap().split('\t').collect();
    let col = |n: &str| head.iter().position(|h| *h == n).unwrap();
    let (a, v, f) = (col("COParea"), col("COPvelo"), col("COPmfreq"));
    lines
        .filter(|l| !l.trim().is_empty())
        .map(|l| {
            let p: Vec<&str> = l.split('\t').collect();
            (
                p[0].to_string(),
                p[a].parse().unwrap(),
                p[v].parse().unwrap(),
                p[f].parse().unwrap(),
            )
        })
        .collect()
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

#[test]
fn bds_trials_reproduce_the_published_metrics() {
    let dir = common::bds_dir();
    let rows = published(&dir);
    assert_eq!(rows.len(), 120);
    let mut worst = [0.0_f64; 3];
    let mut no_sdf_fit = Vec::new();
    for (trial, area, velo, mfreq) in &rows {
        let rec = read_bds(&dir.join(format!("{trial}.txt"))).unwrap();
        assert_eq!(rec.len(), 6000);
        assert!((rec.rate_hz - 100.0).abs() < 1e-9);
        let a = analyze_recording(&rec).unwrap();
        let e = [
            rel(a.cop.area_cm2, *area),
            rel(a.cop.mean_speed_cm_s, *velo),
            rel(a.cop.mean_freq_hz, *mfreq),
        ];
        println!(
            "{trial}: area {:.12} ({:.1e}) velo {:.12} ({:.1e}) mfreq {:.12} ({:.1e}) | AP rms {:.4} mm, speed {:.4} mm/s",
            a.cop.area_cm2, e[0], a.cop.mean_speed_cm_s, e[1], a.cop.mean_freq_hz, e[2],
            a.ap.rms_mm, a.ap.mean_speed_mm_s
        );
        for k in 0..3 {
            worst[k] = worst[k].max(e[k]);
        }
        if a.sdf_ap.is_none() {
            no_sdf_fit.push(trial.as_str());
        }
    }
    // The Collins-De Luca fit finds a critical point on every trial but one, whose long-term
    // line meets the short-term one at a negative lag (bds_sdf_fit_is_stable_... below).
    assert_eq!(no_sdf_fit, ["BDS00051"]);
    println!(
        "max relative error: area {:.2e}, velo {:.2e}, mfreq {:.2e}",
        worst[0], worst[1], worst[2]
    );
    for w in worst {
        assert!(w < PUBLISHED_REL_TOL, "{worst:?}");
    }
}

#[test]
fn bds_x_is_the_larger_sway_axis_and_matches_the_moments() {
    let dir = common::bds_dir();
    // Trials where COPx does not have the longer path, or Fx does not fluctuate more than Fy,
    // and the number where COPx has the larger SD.
    let (mut path_shorter, mut fx_smaller) = (Vec::new(), Vec::new());
    let mut sd_larger = 0;
    for (trial, ..) in published(&dir) {
        let path = dir.join(format!("{trial}.txt"));
        let rec = read_bds(&path).unwrap();
        let sd = |v: &[f64]| {
            let m = v.iter().sum::<f64>() / v.len() as f64;
            (v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / v.len() as f64).sqrt()
        };
        let path_len = |v: &[f64]| v.windows(2).map(|w| (w[1] - w[0]).abs()).sum::<f64>();
        if sd(&rec.ap_m) > sd(&rec.ml_m) {
            sd_larger += 1;
        }
        if path_len(&rec.ap_m) <= path_len(&rec.ml_m) {
            path_shorter.push(trial.clone());
        }
        let text = std::fs::read_to_string(&path).unwrap();
        let col = |i: usize| -> Vec<f64> {
            text.lines()
                .skip(1)
                .map(|l| l.split('\t').nth(i).unwrap().parse().unwrap())
                .collect()
        };
        if sd(&col(1)) <= sd(&col(2)) {
            fx_smaller.push(trial.clone());
        }
        // The same COP from the force and moment columns (COPx = -My/Fz, COPy = Mx/Fz).
        let fm = parse_table(
            &std::fs::read_to_string(&path).unwrap(),
            &path,
            &common::bds_forces_moments_options(),
        )
        .unwrap();
        for (a, b) in fm
            .ap_m
            .iter()
            .zip(&rec.ap_m)
            .chain(fm.ml_m.iter().zip(&rec.ml_m))
        {
            // The file prints 6 decimals: forces and moments to 1e-6, COP to 1e-8 m.
            assert!((a - b).abs() < 2e-6, "{trial}: {a} vs {b}");
        }
    }
    // COPx has the longer path in 114 of the 120 trials: every exception is subject 6's
    // (BDS00061 to BDS00072, whose ML sway is unusually large on half of the trials), none of
    // the nine other subjects'. Fx fluctuates more than Fy in 112: the exceptions are subject
    // 6's and BDS00114 (subject 10, eyes closed, foam).
    assert_eq!(
        path_shorter,
        ["BDS00061", "BDS00064", "BDS00066", "BDS00067", "BDS00069", "BDS00071"]
    );
    assert_eq!(
        fx_smaller,
        [
            "BDS00061", "BDS00062", "BDS00064", "BDS00066", "BDS00067", "BDS00069", "BDS00071",
            "BDS00114"
        ]
    );
    // 109 of 120: all but 11, of subjects 3, 6, 9, 10, 11 and 12, mostly on foam.
    assert_eq!(sd_larger, 109);
}

#[test]
fn cop_from_forces_with_an_offset() {
    // A 600 N load at (3 cm, -2 cm) on a surface 4 cm above the moment origin, with a shear.
    let (px, py, dz) = (0.03, -0.02, 0.04);
    let f = [5.0, -3.0, 600.0];
    let m = [py * f[2] - dz * f[1], dz * f[0] - px * f[2], 0.7];
    let (ap, ml) = cop_from_forces(f, m, [0.01, 0.0, dz]).unwrap();
    assert!((ap - (px - 0.01)).abs() < 1e-15 && (ml - py).abs() < 1e-15);
    // Action instead of reaction: all signs reversed, same COP.
    let neg = |v: [f64; 3]| v.map(|x| -x);
    let (ap2, ml2) = cop_from_forces(neg(f), neg(m), [0.01, 0.0, dz]).unwrap();
    assert!((ap2 - ap).abs() < 1e-15 && (ml2 - ml).abs() < 1e-15);
    assert!(cop_from_forces([0.0; 3], m, [0.0; 3]).is_none());
}

fn cop_csv(units: LengthUnit, rate: RateSource) -> TableOptions {
    TableOptions {
        delimiter: Delimiter::Comma,
        columns: CopColumns::Cop {
            ap: "ap".into(),
            ml: "ml".into(),
            units,
        },
        rate,
    }
}

#[test]
fn csv_with_named_columns_units_and_rate() {
    let text = "# comment\ntime,ml,ap\n0.0,1,10\n0.5,2,20\n1.0,3,30\n1.5,4,40\n";
    let r = parse_table(
        text,
        Path::new("x.csv"),
        &cop_csv(LengthUnit::Mm, RateSource::TimeColumn(None)),
    )
    .unwrap();
    assert_eq!(r.rate_hz, 2.0);
    assert_eq!(r.ap_m, vec![0.01, 0.02, 0.03, 0.04]);
    assert!((r.ml_m[3] - 0.004).abs() < 1e-18);
    let r = parse_table(
        text,
        Path::new("x.csv"),
        &cop_csv(LengthUnit::M, RateSource::Fixed(50.0)),
    )
    .unwrap();
    assert_eq!((r.rate_hz, r.ap_m[1]), (50.0, 20.0));
}

fn err_text(text: &str, opts: &TableOptions) -> String {
    let e = parse_table(text, Path::new("trial.csv"), opts).unwrap_err();
    assert!(e.is_bad_input());
    e.to_string()
}

#[test]
fn table_errors_name_file_line_and_field() {
    let o = cop_csv(LengthUnit::Mm, RateSource::TimeColumn(None));
    let e = err_text("time,x,ml\n0,1,2\n", &o);
    assert!(
        e.contains("trial.csv") && e.contains("line 1") && e.contains("\"ap\""),
        "{e}"
    );
    let e = err_text("time,ap,ml\n0,1,2\n0.1,abc,2\n0.2,1,2\n", &o);
    assert!(
        e.contains("line 3") && e.contains("field ap") && e.contains("abc"),
        "{e}"
    );
    let e = err_text("time,ap,ml\n0,1,2\n0.1,NaN,2\n0.2,1,2\n", &o);
    assert!(
        e.contains("line 3") && e.contains("field ap") && e.contains("NaN"),
        "{e}"
    );
    let e = err_text("time,ap,ml\n0,1,2\n", &o);
    assert!(e.contains("trial.csv") && e.contains("1 sample"), "{e}");
    let e = err_text("time,ap,ml\n0,1,2\n0.1,1,2\n0.3,1,2\n0.4,1,2\n", &o);
    assert!(
        e.contains("non-constant sampling rate") && e.contains("line 3 to line 4"),
        "{e}"
    );
    let e = err_text("time,ap,ml\n0,1,2\n0.1,1\n", &o);
    assert!(
        e.contains("line 3") && e.contains("2 fields where the header has 3"),
        "{e}"
    );
    let e = err_text("ap,ml\n0,1\n", &o);
    assert!(e.contains("no time column"), "{e}");
    let e = err_text(
        "ap,ml\n0,1\n1,2\n3,4\n",
        &cop_csv(LengthUnit::Mm, RateSource::Fixed(-1.0)),
    );
    assert!(e.contains("rate"), "{e}");
}

#[test]
fn bds_header_is_checked() {
    let e = parse_bds("Time[s]\tCOPx[cm]\n0.01\t1\n", Path::new("BDS1.txt")).unwrap_err();
    assert!(matches!(e, ForcePlateError::Header { line: 1, .. }), "{e}");
    assert!(e.to_string().contains("BDS1.txt"));
    let e = read_bds(Path::new("/nonexistent/BDS.txt")).unwrap_err();
    assert!(e.to_string().contains("/nonexistent/BDS.txt"));
}

/// The default SDF fit (fixed Collins & De Luca regions) on the 120 bundled trials: it finds a
/// critical point inside the range the SDF literature reports for quiet standing, and that
/// point moves little when the region bounds move by 20% each way, on all trials but three
/// named ones, where real sway has no clean two-region SDF.
#[test]
fn bds_sdf_fit_is_stable_across_the_bundled_trials() {
    use posture_metrics::{
        fit_sdf, fit_sdf_regions, max_lag_for_record, stabilogram_diffusion, SdfFitOptions,
        SdfRegions,
    };
    let dir = common::bds_dir();
    // Quiet-standing critical times in the literature lie around 0.5-2.5 s (Collins & De Luca
    // 1993: about 1 s); a procedure that puts a healthy trial outside 0.2-5 s is not finding
    // the short/long-term transition.
    const TC_RANGE_S: (f64, f64) = (0.2, 5.0);
    // Moving each bound by 20% moves a well-defined intersection by a fraction of the gap
    // between the regions; more than half of it (0.75 s) would mean the result is set by the
    // choice of bounds, not by the curve.
    const MAX_SHIFT_S: f64 = 0.75;
    let mut worst_shift: f64 = 0.0;
    let (mut no_fit, mut out_of_range, mut unstable) = (Vec::new(), Vec::new(), Vec::new());
    let mut tc_seen = (f64::INFINITY, 0.0_f64);
    for (trial, ..) in published(&dir) {
        let rec = read_bds(&dir.join(format!("{trial}.txt"))).unwrap();
        let dt = 1.0 / rec.rate_hz;
        let curve = stabilogram_diffusion(&rec.ap_m, dt, max_lag_for_record(rec.len() as f64 * dt))
            .unwrap();
        let free = fit_sdf(&curve, &SdfFitOptions::default()).ok();
        let free_s = free.map_or("none".into(), |f| format!("{:.3} s", f.critical_time_s));
        let base = match fit_sdf_regions(&curve, &SdfRegions::default()) {
            Ok(b) => b,
            Err(e) => {
                println!("{trial}: no critical point ({e}) | free breakpoint {free_s}");
                no_fit.push(trial);
                continue;
            }
        };
        let tc = base.critical_time_s;
        if !(TC_RANGE_S.0..=TC_RANGE_S.1).contains(&tc) {
            out_of_range.push(trial.clone());
        } else {
            tc_seen = (tc_seen.0.min(tc), tc_seen.1.max(tc));
        }
        let mut shift: f64 = 0.0;
        for (fs, fl) in [
            (0.8, 1.0),
            (1.2, 1.0),
            (1.0, 0.8),
            (1.0, 1.2),
            (0.8, 1.2),
            (1.2, 0.8),
        ] {
            let r = SdfRegions {
                short_max_s: SdfRegions::default().short_max_s * fs,
                long_min_s: SdfRegions::default().long_min_s * fl,
                ..SdfRegions::default()
            };
            // A bound's move that leaves no critical point is the least stable outcome.
            shift = match fit_sdf_regions(&curve, &r) {
                Ok(f) => shift.max((f.critical_time_s - tc).abs()),
                Err(_) => f64::INFINITY,
            };
        }
        println!(
            "{trial}: tc {tc:.3} s (bounds +-20%: max shift {shift:.3} s), msd {:.2} mm2, Ds {:.2} Dl {:.3} mm2/s | free breakpoint {free_s}",
            base.critical_msd_mm2,
            base.d_short_mm2_s,
            base.d_long_mm2_s,
        );
        if shift > MAX_SHIFT_S {
            unstable.push(trial);
        } else {
            worst_shift = worst_shift.max(shift);
        }
    }
    println!(
        "critical times {:.3}-{:.3} s; largest shift with the bounds {worst_shift:.3} s; no critical point {no_fit:?}, outside {TC_RANGE_S:?} s {out_of_range:?}, unstable {unstable:?}",
        tc_seen.0, tc_seen.1
    );
    assert!(worst_shift <= MAX_SHIFT_S, "{worst_shift}");
    // BDS00051 (subject 5, eyes closed, firm): the long-term line is the steeper at short lags
    // and meets the short-term one at -0.48 s. BDS00028 (subject 3, eyes open, firm): they meet
    // at 0.06 s, and a 20% move of a bound leaves no critical point. BDS00055 (subject 5, eyes
    // open, firm): its long-term slope is steeper than its short-term one (D 9.4 against
    // 7.1 mm²/s), and the point moves 0.80 s with the bounds.
    assert_eq!(no_fit, ["BDS00051"]);
    assert_eq!(out_of_range, ["BDS00028"]);
    assert_eq!(unstable, ["BDS00028", "BDS00055"]);
}
