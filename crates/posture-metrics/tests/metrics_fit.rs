//! Two-region (Collins-De Luca) fit of an SDF (`posture_metrics::fit_sdf`): exact
//! recovery of a piecewise-linear curve, statistical recovery from a noisy one, global
//! optimality against a brute-force scan of the breakpoint, the options, and bad input.

use nalgebra::{Matrix3, Vector3};
use posture_metrics::MetricsError;
use posture_metrics::{
    fit_sdf, stabilogram_diffusion, SdfCurve, SdfFit, SdfFitOptions, DEFAULT_MIN_POINTS_PER_REGION,
};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Exact data must be recovered to this (absolute on times in s, relative on mm² and mm²/s):
/// the data themselves carry round-off of order 1e-15 relative, and the fit is a few
/// well-conditioned sums and divisions over ~1000 points (~1e-13).
const EXACT_TOL: f64 = 1e-9;

/// Statistical tolerance in standard errors for the noisy-curve test (seeded, deterministic;
/// false-failure probability of a correct fit ~6e-7 per check for a Gaussian estimator).
const N_SE: f64 = 5.0;

/// Relative slack allowed when comparing the library's SSE with a brute-force scan: the scan
/// evaluates the same objective at other breakpoints, so the library's exact minimum must not
/// be larger, up to the round-off of two independently computed sums (~1e-13 relative).
const SSE_REL_SLACK: f64 = 1e-10;

/// The lag grid of the first paper's SDF: 0 .. 10 s at 100 Hz.
fn lags() -> Vec<f64> {
    (0..=1000).map(|m| m as f64 * 0.01).collect()
}

/// Continuous two-line curve: `yc + b1 (t - tc)` for `t <= tc`, `yc + b2 (t - tc)` after.
fn two_lines(t: &[f64], tc: f64, yc: f64, b1: f64, b2: f64) -> Vec<f64> {
    t.iter()
        .map(|&t| {
            if t <= tc {
                yc + b1 * (t - tc)
            } else {
                yc + b2 * (t - tc)
            }
        })
        .collect()
}

/// [`fit_sdf`] of the curve `(t, y)` with the default options.
fn fit_default(t: Vec<f64>, y: Vec<f64>) -> SdfFit {
    let curve = SdfCurve {
        lags_s: t,
        msd_mm2: y,
    };
    fit_sdf(&curve, &SdfFitOptions::default()).unwrap()
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs().max(1.0)
}

fn param(e: MetricsError) -> (String, String, String) {
    match e {
        MetricsError::InvalidParameter(posture_metrics::InvalidParameter {
            name,
            value,
            valid,
        }) => (name, value, valid),
        other => panic!("expected an invalid parameter, got {other:?}"),
    }
}

fn gaussian(rng: &mut ChaCha8Rng) -> f64 {
    let u1 = 1.0 - rng.random::<f64>();
    let u2 = rng.random::<f64>();
    (-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos()
}

/// Independent reference: least-squares continuous fit with the join fixed at `tc`, by the
/// normal equations of the basis `[1, min(t - tc, 0), max(t - tc, 0)]` solved with nalgebra's
/// LU. Returns the residual sum of squares.
fn hinge_sse(t: &[f64], y: &[f64], tc: f64) -> f64 {
    let mut a = Matrix3::<f64>::zeros();
    let mut rhs = Vector3::<f64>::zeros();
    for (&ti, &yi) in t.iter().zip(y) {
        let x = Vector3::new(1.0, (ti - tc).min(0.0), (ti - tc).max(0.0));
        a += x * x.transpose();
        rhs += x * yi;
    }
    let beta = a
        .lu()
        .solve(&rhs)
        .expect("reference normal equations are regular");
    t.iter()
        .zip(y)
        .map(|(&ti, &yi)| {
            let x = Vector3::new(1.0, (ti - tc).min(0.0), (ti - tc).max(0.0));
            (yi - x.dot(&beta)).powi(2)
        })
        .sum()
}

fn assert_consistent(fit: &SdfFit) {
    // The reported lines must be the ones the scalars describe, and meet at the critical point.
    assert_eq!(fit.short_term.slope_mm2_s, 2.0 * fit.d_short_mm2_s);
    assert_eq!(fit.long_term.slope_mm2_s, 2.0 * fit.d_long_mm2_s);
    let tc = fit.critical_time_s;
    assert!(
        rel(fit.short_term.value_at(tc), fit.critical_msd_mm2) <= EXACT_TOL,
        "{fit:?}"
    );
    assert!(
        rel(fit.long_term.value_at(tc), fit.critical_msd_mm2) <= EXACT_TOL,
        "{fit:?}"
    );
    assert_eq!(fit.short_term.end_s, tc);
    assert_eq!(fit.long_term.start_s, tc);
}

#[test]
fn metrics_fit_recovers_exact_breakpoint_between_grid_lags() {
    // Short-term D = 10 mm²/s through the origin, critical point at 1.234 s (between the lags
    // 1.23 and 1.24), long-term D = 1 mm²/s.
    let t = lags();
    let (tc, b1, b2) = (1.234, 20.0, 2.0);
    let y = two_lines(&t, tc, b1 * tc, b1, b2);
    let fit = fit_sdf(
        &SdfCurve {
            lags_s: t.clone(),
            msd_mm2: y,
        },
        &SdfFitOptions::default(),
    )
    .unwrap();
    assert!((fit.critical_time_s - tc).abs() <= EXACT_TOL, "{fit:?}");
    assert!(rel(fit.critical_msd_mm2, b1 * tc) <= EXACT_TOL, "{fit:?}");
    assert!(rel(fit.d_short_mm2_s, 10.0) <= EXACT_TOL, "{fit:?}");
    assert!(rel(fit.d_long_mm2_s, 1.0) <= EXACT_TOL, "{fit:?}");
    assert!(fit.short_term.intercept_mm2.abs() <= EXACT_TOL, "{fit:?}");
    assert!(fit.sse_mm4 <= EXACT_TOL, "{fit:?}");
    // Default range: every lag but Δt = 0.
    assert_eq!(fit.n_points, 1000);
    assert_eq!(fit.short_term.start_s, 0.01);
    assert_eq!(fit.long_term.end_s, 10.0);
    assert_consistent(&fit);
}

#[test]
fn metrics_fit_recovers_exact_breakpoint_on_a_grid_lag() {
    let t = lags();
    let (tc, yc, b1, b2) = (2.0, 7.0, 3.0, -0.5);
    let y = two_lines(&t, tc, yc, b1, b2);
    let fit = fit_default(t, y);
    assert!((fit.critical_time_s - tc).abs() <= EXACT_TOL, "{fit:?}");
    assert!(rel(fit.critical_msd_mm2, yc) <= EXACT_TOL, "{fit:?}");
    assert!(rel(fit.d_short_mm2_s, b1 / 2.0) <= EXACT_TOL, "{fit:?}");
    assert!(rel(fit.d_long_mm2_s, b2 / 2.0) <= EXACT_TOL, "{fit:?}");
    assert_consistent(&fit);
}

#[test]
fn metrics_fit_excludes_the_origin_by_default() {
    // An SDF with a white-noise floor: 0 at Δt = 0, then 5 + 20 t up to 0.8 s, then 2 mm²/s.
    let t = lags();
    let mut y = two_lines(&t, 0.8, 5.0 + 20.0 * 0.8, 20.0, 2.0);
    y[0] = 0.0;
    let curve = SdfCurve {
        lags_s: t,
        msd_mm2: y,
    };
    let fit = fit_sdf(&curve, &SdfFitOptions::default()).unwrap();
    assert!((fit.critical_time_s - 0.8).abs() <= EXACT_TOL, "{fit:?}");
    assert!(
        rel(fit.short_term.intercept_mm2, 5.0) <= EXACT_TOL,
        "{fit:?}"
    );
    assert!(fit.sse_mm4 <= EXACT_TOL, "{fit:?}");
    // Including the origin, the point (0, 0) cannot be fitted by a line with intercept 5:
    // the residual sum of squares becomes of order 5² = 25 (shared among nearby points).
    let with_origin = SdfFitOptions {
        fit_min_lag_s: Some(0.0),
        ..SdfFitOptions::default()
    };
    let fit0 = fit_sdf(&curve, &with_origin).unwrap();
    assert_eq!(fit0.n_points, 1001);
    assert_eq!(fit0.short_term.start_s, 0.0);
    assert!(fit0.sse_mm4 > 1.0, "{fit0:?}");
}

#[test]
fn metrics_fit_straight_line_gives_equal_coefficients() {
    // A pure random-walk SDF (one slope): any breakpoint fits; both D must equal slope / 2.
    let t = lags();
    let y: Vec<f64> = t.iter().map(|&t| 0.3 + 4.0 * t).collect();
    let fit = fit_default(t, y);
    assert!(rel(fit.d_short_mm2_s, 2.0) <= EXACT_TOL, "{fit:?}");
    assert!(rel(fit.d_long_mm2_s, 2.0) <= EXACT_TOL, "{fit:?}");
    assert!(
        rel(fit.short_term.intercept_mm2, 0.3) <= EXACT_TOL,
        "{fit:?}"
    );
    assert!(fit.sse_mm4 <= EXACT_TOL, "{fit:?}");
}

#[test]
fn metrics_fit_noisy_curve_within_statistical_tolerance() {
    // Same curve as the exact test plus iid N(0, sigma²) noise, sigma = 0.5 mm².
    //
    // Standard errors (independent-line approximations, which bound those of the continuous
    // fit from above): the short line has n_s = 123 points over 1.22 s, so
    // S_tt = n_s span² / 12 = 15.3 s² and SE(slope) = sigma / sqrt(S_tt) = 0.128 mm²/s,
    // SE(D_s) = 0.064. The long line has n_l = 877 points over 8.77 s: S_tt = 5621 s²,
    // SE(D_l) = 0.5 sigma / sqrt(S_tt) = 0.0033. The critical time moves by the error of the
    // difference of the two lines at tc divided by their slope difference (18 mm²/s): the line
    // values at tc (an end of each segment) have SE sigma sqrt(1/n + (tc - t_mean)² / S_tt)
    // = 0.090 (short) and 0.034 (long) mm², so SE(tc) = sqrt(0.090² + 0.034²) / 18 = 0.0054 s,
    // and SE(critical msd) <= 0.090 mm².
    const SE_D_SHORT: f64 = 0.064;
    const SE_D_LONG: f64 = 0.0033;
    const SE_TC: f64 = 0.0054;
    const SE_YC: f64 = 0.090;
    let sigma = 0.5;
    let t = lags();
    let (tc, b1, b2) = (1.234, 20.0, 2.0);
    let mut rng = ChaCha8Rng::seed_from_u64(99);
    let y: Vec<f64> = two_lines(&t, tc, b1 * tc, b1, b2)
        .into_iter()
        .map(|v| v + sigma * gaussian(&mut rng))
        .collect();
    let fit = fit_default(t, y);
    assert!((fit.critical_time_s - tc).abs() <= N_SE * SE_TC, "{fit:?}");
    assert!(
        (fit.critical_msd_mm2 - b1 * tc).abs() <= N_SE * SE_YC,
        "{fit:?}"
    );
    assert!(
        (fit.d_short_mm2_s - 10.0).abs() <= N_SE * SE_D_SHORT,
        "{fit:?}"
    );
    assert!(
        (fit.d_long_mm2_s - 1.0).abs() <= N_SE * SE_D_LONG,
        "{fit:?}"
    );
    // Residuals: E[SSE] = (n - 4) sigma² with SD sigma² sqrt(2 (n - 4)) (chi-square).
    let n = fit.n_points as f64;
    let sse_sd = sigma * sigma * (2.0 * (n - 4.0)).sqrt();
    assert!(
        (fit.sse_mm4 - (n - 4.0) * sigma * sigma).abs() <= N_SE * sse_sd,
        "{fit:?}"
    );
    assert_consistent(&fit);
}

#[test]
fn metrics_fit_is_the_global_minimum_over_breakpoints() {
    // A curved, noisy SDF (saturating exponential plus drift, like a real COP) has no true
    // breakpoint, so the minimum must be found, not recognised. Compare with a brute-force scan
    // of the breakpoint every 0.5 ms, each solved by an independent reference; also with a
    // restricted breakpoint range.
    let t = lags();
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let y: Vec<f64> = t
        .iter()
        .map(|&t| 30.0 * (1.0 - (-t / 0.7_f64).exp()) + 1.5 * t + 0.8 * gaussian(&mut rng))
        .collect();
    let curve = SdfCurve {
        lags_s: t.clone(),
        msd_mm2: y.clone(),
    };
    let (tf, yf) = (&t[1..], &y[1..]); // the default fit range excludes Δt = 0
    for (bmin, bmax) in [
        (None, None),
        (Some(3.0), Some(5.0)),
        (Some(0.1234), Some(0.4321)),
    ] {
        let opts = SdfFitOptions {
            breakpoint_min_s: bmin,
            breakpoint_max_s: bmax,
            ..SdfFitOptions::default()
        };
        let fit = fit_sdf(&curve, &opts).unwrap();
        let m = DEFAULT_MIN_POINTS_PER_REGION;
        let lo = bmin.unwrap_or(tf[m - 1]).max(tf[m - 1]);
        let hi = bmax.unwrap_or(tf[tf.len() - m]).min(tf[tf.len() - m]);
        assert!(
            fit.critical_time_s >= lo && fit.critical_time_s <= hi,
            "{fit:?}"
        );
        // The reported SSE is the objective at the reported breakpoint.
        let at_fit = hinge_sse(tf, yf, fit.critical_time_s);
        assert!(
            rel(fit.sse_mm4, at_fit) <= SSE_REL_SLACK,
            "{} vs {at_fit}",
            fit.sse_mm4
        );
        let steps = ((hi - lo) / 0.0005).ceil() as usize;
        let (mut best_sse, mut best_tc) = (f64::INFINITY, f64::NAN);
        for i in 0..=steps {
            let tc = (lo + i as f64 * 0.0005).min(hi);
            let sse = hinge_sse(tf, yf, tc);
            if sse < best_sse {
                (best_sse, best_tc) = (sse, tc);
            }
        }
        assert!(
            fit.sse_mm4 <= best_sse * (1.0 + SSE_REL_SLACK),
            "range {bmin:?}..{bmax:?}: fit {fit:?} worse than scan {best_sse} at {best_tc}"
        );
        // The objective is sharply curved near its minimum here: the scan's best breakpoint
        // lies within a few scan steps of the exact one.
        assert!(
            (fit.critical_time_s - best_tc).abs() <= 0.002,
            "{fit:?} vs {best_tc}"
        );
    }
}

#[test]
fn metrics_fit_options_restrict_the_points() {
    let t = lags();
    let y = two_lines(&t, 1.5, 30.0, 20.0, 2.0);
    let curve = SdfCurve {
        lags_s: t,
        msd_mm2: y,
    };
    let opts = SdfFitOptions {
        fit_min_lag_s: Some(0.1),
        fit_max_lag_s: Some(5.0),
        ..SdfFitOptions::default()
    };
    let fit = fit_sdf(&curve, &opts).unwrap();
    assert_eq!(fit.n_points, 491); // lags 0.10 .. 5.00 at 0.01 s
    assert_eq!(fit.short_term.start_s, 0.1);
    assert_eq!(fit.long_term.end_s, 5.0);
    assert!((fit.critical_time_s - 1.5).abs() <= EXACT_TOL, "{fit:?}");
}

#[test]
fn metrics_fit_of_sdf_of_noise_plus_walk_end_to_end() {
    // Serialization of the fit keeps the documented field names, on a fit of a real SDF.
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let mut x = Vec::with_capacity(6000);
    let mut walk = 0.0;
    for _ in 0..6000 {
        walk += 1e-4 * gaussian(&mut rng);
        x.push(walk + 5e-4 * gaussian(&mut rng));
    }
    let sdf = stabilogram_diffusion(&x, 0.01, 10.0).unwrap();
    let fit = fit_sdf(&sdf, &SdfFitOptions::default()).unwrap();
    assert!(fit.sse_mm4.is_finite() && fit.n_points == 1000, "{fit:?}");
    let text = toml::to_string(&fit).unwrap();
    for key in [
        "critical_time_s",
        "critical_msd_mm2",
        "d_short_mm2_s",
        "d_long_mm2_s",
        "slope_mm2_s",
        "intercept_mm2",
    ] {
        assert!(
            text.contains(&format!("{key} = ")),
            "{key} missing in {text}"
        );
    }
    assert_eq!(toml::from_str::<SdfFit>(&text).unwrap(), fit);
}

#[test]
fn metrics_fit_bad_input_names_the_parameter() {
    let t = lags();
    let y = two_lines(&t, 1.0, 20.0, 20.0, 2.0);
    let good = SdfCurve {
        lags_s: t.clone(),
        msd_mm2: y.clone(),
    };
    let d = SdfFitOptions::default();
    let name_of = |c: &SdfCurve, o: &SdfFitOptions| param(fit_sdf(c, o).unwrap_err()).0;

    let short = SdfCurve {
        lags_s: t.clone(),
        msd_mm2: y[..10].to_vec(),
    };
    assert_eq!(name_of(&short, &d), "msd_mm2");
    let mut bad_t = t.clone();
    bad_t[3] = bad_t[2];
    assert_eq!(
        name_of(
            &SdfCurve {
                lags_s: bad_t,
                msd_mm2: y.clone()
            },
            &d
        ),
        "lags_s[3]"
    );
    let mut nan_y = y.clone();
    nan_y[5] = f64::NAN;
    assert_eq!(
        name_of(
            &SdfCurve {
                lags_s: t.clone(),
                msd_mm2: nan_y
            },
            &d
        ),
        "msd_mm2[5]"
    );
    let tiny = SdfCurve {
        lags_s: t[..6].to_vec(),
        msd_mm2: y[..6].to_vec(),
    };
    assert_eq!(name_of(&tiny, &d), "lags_s"); // 5 points with lag > 0 < 2 * 3
    let empty = SdfCurve {
        lags_s: vec![],
        msd_mm2: vec![],
    };
    assert_eq!(name_of(&empty, &d), "lags_s");

    // Options that leave no valid fit, with the parameter the error names.
    let bad_options = [
        (
            SdfFitOptions {
                min_points_per_region: 1,
                ..d
            },
            "min_points_per_region",
        ),
        (
            SdfFitOptions {
                fit_max_lag_s: Some(0.03),
                ..d
            },
            "fit_max_lag_s",
        ),
        (
            SdfFitOptions {
                fit_min_lag_s: Some(9.97),
                ..d
            },
            "fit_min_lag_s",
        ),
        (
            SdfFitOptions {
                fit_min_lag_s: Some(f64::NAN),
                ..d
            },
            "fit_min_lag_s",
        ),
        (
            SdfFitOptions {
                breakpoint_min_s: Some(4.0),
                breakpoint_max_s: Some(3.0),
                ..d
            },
            "breakpoint_min_s",
        ),
        (
            SdfFitOptions {
                breakpoint_min_s: Some(20.0),
                ..d
            },
            "breakpoint_min_s",
        ),
    ];
    for (o, name) in &bad_options {
        assert_eq!(name_of(&good, o), *name, "{o:?}");
    }
    let o = SdfFitOptions {
        breakpoint_max_s: Some(0.02),
        ..d
    };
    let (name, value, valid) = param(fit_sdf(&good, &o).unwrap_err());
    assert_eq!(
        (name.as_str(), value.as_str()),
        ("breakpoint_max_s", "0.02")
    );
    assert!(
        valid.contains("0.03"),
        "valid range should state the admissible lags: {valid}"
    );
    let o = SdfFitOptions {
        breakpoint_max_s: Some(f64::INFINITY),
        ..d
    };
    assert_eq!(name_of(&good, &o), "breakpoint_max_s");
}
