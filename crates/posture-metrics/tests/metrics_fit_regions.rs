//! The classic fixed-region Collins & De Luca SDF fit (`posture_metrics::fit_sdf_regions`, the
//! project's default procedure): exact recovery of a two-line curve, agreement with an
//! independent least-squares solve on noisy data, the region options and bad input. Its
//! stability on real recordings is tested in `posture-io`'s `forceplate` tests.

use nalgebra::{Matrix2, Vector2};
use posture_metrics::{
    fit_sdf_default, fit_sdf_regions, MetricsError, SdfCurve, SdfRegions, CDL_LONG_MAX_S,
    CDL_LONG_MIN_S, CDL_SHORT_MAX_S,
};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Exact data must be recovered to this (absolute on s, relative on mm² and mm²/s): the data
/// carry round-off of ~1e-15 relative and the fit is a few well-conditioned sums over ~1000
/// points (~1e-13).
const EXACT_TOL: f64 = 1e-9;

/// Agreement with the independent normal-equations solve: two ways of computing the same
/// least-squares line over a few hundred points (centred sums against a 2x2 LU), ~1e-12.
const SOLVE_TOL: f64 = 1e-9;

/// The first paper's lag grid: 0 .. 10 s at 100 Hz.
fn lags(max_s: f64) -> Vec<f64> {
    (0..=(max_s * 100.0).round() as usize)
        .map(|m| m as f64 * 0.01)
        .collect()
}

fn two_lines(t: &[f64], tc: f64, yc: f64, b1: f64, b2: f64) -> Vec<f64> {
    t.iter()
        .map(|&t| yc + if t <= tc { b1 } else { b2 } * (t - tc))
        .collect()
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs().max(1.0)
}

fn name_of(e: MetricsError) -> String {
    match e {
        MetricsError::InvalidParameter(posture_metrics::InvalidParameter { name, .. }) => name,
        other => panic!("expected an invalid parameter, got {other:?}"),
    }
}

/// Independent reference line: least squares by the 2x2 normal equations, nalgebra LU.
fn ols(t: &[f64], y: &[f64]) -> (f64, f64) {
    let mut a = Matrix2::<f64>::zeros();
    let mut r = Vector2::<f64>::zeros();
    for (&ti, &yi) in t.iter().zip(y) {
        let x = Vector2::new(1.0, ti);
        a += x * x.transpose();
        r += x * yi;
    }
    let beta = a.lu().solve(&r).expect("regular normal equations");
    (beta[0], beta[1])
}

#[test]
fn regions_fit_recovers_two_exact_lines_meeting_between_the_regions() {
    // Critical point at 1.7 s, inside the gap (1, 2.5) s between the regions: every point of
    // each region lies on its own line, so both lines and their intersection are exact.
    let t = lags(10.0);
    let (tc, yc, b1, b2) = (1.7, 30.0, 20.0, 2.0);
    let y = two_lines(&t, tc, yc, b1, b2);
    let curve = SdfCurve {
        lags_s: t,
        msd_mm2: y,
    };
    let fit = fit_sdf_default(&curve).unwrap();
    assert!((fit.critical_time_s - tc).abs() <= EXACT_TOL, "{fit:?}");
    assert!(rel(fit.critical_msd_mm2, yc) <= EXACT_TOL, "{fit:?}");
    assert!(rel(fit.d_short_mm2_s, b1 / 2.0) <= EXACT_TOL, "{fit:?}");
    assert!(rel(fit.d_long_mm2_s, b2 / 2.0) <= EXACT_TOL, "{fit:?}");
    assert!(fit.sse_mm4 <= 1e-18 * 1000.0 * yc * yc, "{fit:?}");
    // Short region (0, 1] at 100 Hz: lags 0.01 .. 1.00 (100 points); long [2.5, 10]: 751.
    assert_eq!(fit.n_points, 100 + 751);
    assert_eq!(fit.short_term.start_s, 0.01);
    // The lines are extended to meet at the critical point for a figure.
    assert_eq!(fit.short_term.end_s, fit.critical_time_s);
    assert_eq!(fit.long_term.start_s, fit.critical_time_s);
    assert_eq!(fit.long_term.end_s, 10.0);
    // The default is the classic regions.
    assert_eq!(SdfRegions::default(), SdfRegions::collins_de_luca());
    assert_eq!(
        (CDL_SHORT_MAX_S, CDL_LONG_MIN_S, CDL_LONG_MAX_S),
        (1.0, 2.5, 10.0)
    );
}

#[test]
fn regions_fit_equals_an_independent_least_squares_solve_on_noisy_curves() {
    let mut rng = ChaCha8Rng::seed_from_u64(20261215);
    for case in 0..20 {
        let t = lags(10.0);
        let tc = rng.random_range(0.5..3.5);
        let b1 = rng.random_range(5.0..50.0);
        let b2 = rng.random_range(-2.0..b1 / 4.0);
        let y: Vec<f64> = two_lines(&t, tc, b1 * tc, b1, b2)
            .into_iter()
            .map(|v| v + rng.random_range(-1.0..1.0) * 0.05 * b1)
            .collect();
        let regions = SdfRegions {
            short_min_s: 0.0,
            short_max_s: rng.random_range(0.6..1.4),
            long_min_s: rng.random_range(2.0..3.0),
            long_max_s: 10.0,
        };
        let curve = SdfCurve {
            lags_s: t.clone(),
            msd_mm2: y.clone(),
        };
        let fit = match fit_sdf_regions(&curve, &regions) {
            Ok(f) => f,
            Err(e) => panic!("case {case}: {e}"),
        };
        let pick = |lo: f64, hi: f64, lo_incl: bool| -> (Vec<f64>, Vec<f64>) {
            t.iter()
                .zip(&y)
                .filter(|(&ti, _)| {
                    (if lo_incl {
                        ti >= lo - 1e-12
                    } else {
                        ti > lo + 1e-12
                    }) && ti <= hi + 1e-12
                })
                .map(|(&a, &b)| (a, b))
                .unzip()
        };
        let (st, sy) = pick(regions.short_min_s, regions.short_max_s, false);
        let (lt, ly) = pick(regions.long_min_s, regions.long_max_s, true);
        let (a_s, b_s) = ols(&st, &sy);
        let (a_l, b_l) = ols(&lt, &ly);
        let tc_ref = (a_l - a_s) / (b_s - b_l);
        assert_eq!(fit.n_points, st.len() + lt.len(), "case {case}");
        assert!(
            rel(fit.short_term.slope_mm2_s, b_s) <= SOLVE_TOL,
            "case {case}"
        );
        assert!(
            rel(fit.short_term.intercept_mm2, a_s) <= SOLVE_TOL,
            "case {case}"
        );
        assert!(
            rel(fit.long_term.slope_mm2_s, b_l) <= SOLVE_TOL,
            "case {case}"
        );
        assert!(
            rel(fit.long_term.intercept_mm2, a_l) <= SOLVE_TOL,
            "case {case}"
        );
        assert!(rel(fit.critical_time_s, tc_ref) <= SOLVE_TOL, "case {case}");
        assert!(
            rel(fit.critical_msd_mm2, a_s + b_s * tc_ref) <= SOLVE_TOL,
            "case {case}"
        );
    }
}

#[test]
fn regions_fit_rejects_bad_regions_short_curves_and_parallel_lines() {
    let t = lags(10.0);
    let curve = SdfCurve {
        msd_mm2: two_lines(&t, 1.7, 30.0, 20.0, 2.0),
        lags_s: t,
    };
    let with = |f: fn(&mut SdfRegions)| {
        let mut r = SdfRegions::default();
        f(&mut r);
        fit_sdf_regions(&curve, &r).map_err(name_of)
    };
    assert_eq!(
        with(|r| r.short_max_s = f64::NAN).unwrap_err(),
        "short_max_s"
    );
    assert_eq!(with(|r| r.short_min_s = -1.0).unwrap_err(), "short_min_s");
    assert_eq!(with(|r| r.short_max_s = 0.0).unwrap_err(), "short_max_s");
    assert_eq!(with(|r| r.long_min_s = 0.5).unwrap_err(), "long_min_s");
    assert_eq!(with(|r| r.long_max_s = 2.0).unwrap_err(), "long_max_s");
    // A region with a single point (short-term (0, 0.01]) cannot carry a line.
    assert_eq!(with(|r| r.short_max_s = 0.01).unwrap_err(), "short_max_s");

    // A record too short for the long-term region: lags up to 2 s only.
    let t2 = lags(2.0);
    let short = SdfCurve {
        msd_mm2: t2.iter().map(|&v| 3.0 * v).collect(),
        lags_s: t2,
    };
    let e = fit_sdf_regions(&short, &SdfRegions::default()).unwrap_err();
    assert!(e.to_string().contains("long_min_s"), "{e}");
    assert!(e.to_string().contains("at least 2 SDF points"), "{e}");

    // One straight line: the two regions' lines are parallel, there is no critical point.
    let t3 = lags(10.0);
    let straight = SdfCurve {
        msd_mm2: t3.iter().map(|&v| 3.0 * v).collect(),
        lags_s: t3,
    };
    let e = fit_sdf_regions(&straight, &SdfRegions::default()).unwrap_err();
    assert_eq!(name_of(e), "msd_mm2");

    // Lines that meet beyond the last lag (a long-term slope a little below the short-term).
    let t4 = lags(10.0);
    let late = SdfCurve {
        msd_mm2: two_lines(&t4, 1.7, 30.0, 20.0, 19.99)
            .into_iter()
            .enumerate()
            .map(|(i, v)| if i > 250 { v + 5.0 } else { v })
            .collect(),
        lags_s: t4,
    };
    assert_eq!(
        name_of(fit_sdf_regions(&late, &SdfRegions::default()).unwrap_err()),
        "msd_mm2"
    );

    // Mismatched and non-increasing series.
    let bad = SdfCurve {
        lags_s: vec![0.0, 0.5, 0.5, 3.0, 4.0],
        msd_mm2: vec![0.0, 1.0, 2.0, 3.0, 4.0],
    };
    assert_eq!(
        name_of(fit_sdf_regions(&bad, &SdfRegions::default()).unwrap_err()),
        "lags_s[2]"
    );
    let bad = SdfCurve {
        lags_s: vec![0.0, 0.5, 1.0],
        msd_mm2: vec![0.0, 1.0],
    };
    assert_eq!(
        name_of(fit_sdf_regions(&bad, &SdfRegions::default()).unwrap_err()),
        "msd_mm2"
    );
}
