//! Stabilogram diffusion function (`posture_metrics::stabilogram_diffusion`): exact
//! values on a short series, agreement with the textbook O(N L) loop, the statistics of seeded
//! random walks and white noise, and the errors for bad input.

use posture_metrics::MetricsError;
use posture_metrics::{stabilogram_diffusion, SdfCurve, DEFAULT_SDF_MAX_LAG_S};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Relative round-off bound for a sum of up to ~10^4 non-negative squared differences whose
/// summation order differs between the library (blocked, 8 partial sums) and the reference
/// loop: at most about `n * eps = 1e4 * 1.1e-16 = 1.1e-12` each; 1e-11 leaves a 10x margin.
const SUM_ORDER_REL_TOL: f64 = 1e-11;

/// Statistical tolerance, in standard errors. With a fixed seed the tests are deterministic;
/// 5 standard errors makes a false failure of one check a ~6e-7 event for a correct
/// implementation, while a wrong scaling (factor 2, wrong lag) is off by hundreds of SE.
const N_SE: f64 = 5.0;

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

/// Standard normal samples by Box-Muller (rand_distr is not a dependency of this crate).
fn gaussian(rng: &mut ChaCha8Rng, n: usize) -> Vec<f64> {
    let mut out = Vec::with_capacity(n + 1);
    while out.len() < n {
        let u1 = 1.0 - rng.random::<f64>(); // (0, 1]
        let u2 = rng.random::<f64>();
        let r = (-2.0 * u1.ln()).sqrt();
        let a = 2.0 * std::f64::consts::PI * u2;
        out.push(r * a.cos());
        out.push(r * a.sin());
    }
    out.truncate(n);
    out
}

/// The definition, literally: mean over the N - m pairs of the squared increment, in x units².
fn reference_msd(x: &[f64], max_lag: usize) -> Vec<f64> {
    (0..=max_lag)
        .map(|m| {
            let n_pairs = x.len() - m;
            (0..n_pairs).map(|k| (x[k + m] - x[k]).powi(2)).sum::<f64>() / n_pairs as f64
        })
        .collect()
}

#[test]
fn metrics_sdf_hand_computed() {
    // COP [0, 1, 3, 6] mm, dt = 1 s. Lag 1: (1 + 4 + 9) / 3; lag 2: (9 + 25) / 2; lag 3: 36 / 1.
    let cop = [0.0, 0.001, 0.003, 0.006];
    let sdf = stabilogram_diffusion(&cop, 1.0, 3.0).unwrap();
    assert_eq!(sdf.lags_s, vec![0.0, 1.0, 2.0, 3.0]);
    let expected = [0.0, 14.0 / 3.0, 17.0, 36.0];
    assert_eq!(sdf.msd_mm2.len(), expected.len());
    for (got, want) in sdf.msd_mm2.iter().zip(expected) {
        // mm conversion of 0.001 m etc. and 1e6 scaling: a few ulps.
        assert!(
            (got - want).abs() <= 1e-12 * want.max(1.0),
            "{:?}",
            sdf.msd_mm2
        );
    }
}

#[test]
fn metrics_sdf_lag_grid() {
    let cop = vec![0.0; 2000];
    // 10 s at 0.01 s is exactly 1000 lags despite 10 / 0.01 not being exact in binary.
    let sdf = stabilogram_diffusion(&cop, 0.01, DEFAULT_SDF_MAX_LAG_S).unwrap();
    assert_eq!(sdf.lags_s.len(), 1001);
    assert_eq!(sdf.msd_mm2.len(), 1001);
    for (m, &t) in sdf.lags_s.iter().enumerate() {
        assert_eq!(t, m as f64 * 0.01);
    }
    // A maximum lag between grid points is rounded down: 0.055 s at 0.01 s -> lags 0..=5.
    let sdf = stabilogram_diffusion(&cop, 0.01, 0.055).unwrap();
    assert_eq!(sdf.lags_s.len(), 6);
    // The longest admissible lag is the record length (N - 1) dt: one pair.
    let sdf = stabilogram_diffusion(&cop, 0.01, 19.99).unwrap();
    assert_eq!(sdf.lags_s.len(), 2000);
}

#[test]
fn metrics_sdf_matches_reference_loop_across_blocks() {
    // N and L are chosen to cross the library's 4096-sample cache blocks and its 8-lane
    // remainder handling: N = 10007 (prime), lags up to 5003 (> one block).
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    let mut x = gaussian(&mut rng, 10_007);
    // COP in metres around a 40 mm offset, with a slow drift.
    for (k, v) in x.iter_mut().enumerate() {
        *v = 0.04 + 1e-3 * *v + 1e-7 * k as f64;
    }
    let max_lag = 5003;
    let sdf = stabilogram_diffusion(&x, 1.0, max_lag as f64).unwrap();
    let reference = reference_msd(&x, max_lag);
    for (m, (got, want)) in sdf.msd_mm2.iter().zip(&reference).enumerate() {
        let want_mm2 = want * 1e6;
        assert!(
            (got - want_mm2).abs() <= SUM_ORDER_REL_TOL * want_mm2.abs(),
            "lag {m}: {got} vs {want_mm2}"
        );
    }
}

#[test]
fn metrics_sdf_of_constant_is_zero() {
    // Differences of equal numbers are exactly 0 in floating point, so exactly 0 is required
    // (an autocorrelation/FFT formula would leave round-off of order eps * 0.05^2).
    let cop = vec![0.0537; 3000];
    let sdf = stabilogram_diffusion(&cop, 0.01, 10.0).unwrap();
    assert!(
        sdf.msd_mm2.iter().all(|&v| v == 0.0),
        "{:?}",
        &sdf.msd_mm2[..5]
    );
}

#[test]
fn metrics_sdf_of_random_walk_is_linear() {
    // x_k = sum of N(0, s^2) steps. At lag m each increment is a sum of m steps, so
    // E[(x_{k+m} - x_k)^2] = s^2 m.
    //
    // Standard error of the SDF estimate (mean of M = N - m overlapping squared increments):
    // Var(d_k^2) = 2 (s^2 m)^2 and Cov(d_k^2, d_{k+j}^2) = 2 Cov(d_k, d_{k+j})^2
    // = 2 s^4 (m - |j|)^2 for |j| < m (Gaussian fourth moments; overlapping increments share
    // m - |j| steps). Summing over j: Var(mean) ~= (2 s^4 / M) sum_{|j|<m} (m - |j|)^2
    // = (2 s^4 / M) (2 m^3 + m) / 3 (end effects only reduce it).
    let s_mm = 0.2; // step standard deviation, mm
    let n = 100_000;
    let mut rng = ChaCha8Rng::seed_from_u64(2024);
    let steps = gaussian(&mut rng, n);
    let mut x = Vec::with_capacity(n);
    let mut acc = 0.0;
    for e in steps {
        acc += s_mm * 1e-3 * e;
        x.push(acc);
    }
    let dt = 0.01;
    let sdf = stabilogram_diffusion(&x, dt, 1.0).unwrap();
    assert_eq!(sdf.msd_mm2[0], 0.0);
    let s2 = s_mm * s_mm;
    for m in [1_usize, 2, 3, 5, 10, 20, 50, 100] {
        let expected = s2 * m as f64;
        let mf = m as f64;
        let se = s2 * (2.0 * (2.0 * mf.powi(3) + mf) / (3.0 * (n - m) as f64)).sqrt();
        let got = sdf.msd_mm2[m];
        assert!(
            (got - expected).abs() <= N_SE * se,
            "lag {m}: {got} vs {expected} (SE {se})"
        );
    }
}

#[test]
fn metrics_sdf_of_white_noise_is_flat() {
    // x_k iid N(0, sigma^2): for every lag m >= 1, E[(x_{k+m} - x_k)^2] = 2 sigma^2, and the
    // SDF is 0 at lag 0. Standard error: Var(d_k^2) = 2 (2 sigma^2)^2 = 8 sigma^4; d_k shares
    // one sample with d_{k-m} and d_{k+m} (Cov(d_k, d_{k+m}) = -sigma^2, so the squares have
    // covariance 2 sigma^4), no other term; Var(mean of M) ~= (8 + 2 * 2) sigma^4 / M.
    let sigma_mm = 2.0;
    let n = 100_000;
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let x: Vec<f64> = gaussian(&mut rng, n)
        .into_iter()
        .map(|e| sigma_mm * 1e-3 * e)
        .collect();
    let sdf = stabilogram_diffusion(&x, 0.01, DEFAULT_SDF_MAX_LAG_S).unwrap();
    assert_eq!(sdf.msd_mm2[0], 0.0);
    let s2 = sigma_mm * sigma_mm;
    for (m, &v) in sdf.msd_mm2.iter().enumerate().skip(1) {
        let se = s2 * (12.0 / (n - m) as f64).sqrt();
        assert!(
            (v - 2.0 * s2).abs() <= N_SE * se,
            "lag {m}: {v} vs {} (SE {se})",
            2.0 * s2
        );
    }
}

#[test]
fn metrics_sdf_curve_serializes_with_field_names() {
    let c = SdfCurve {
        lags_s: vec![0.0, 0.01],
        msd_mm2: vec![0.0, 1.5],
    };
    let text = toml::to_string(&c).unwrap();
    assert!(
        text.contains("lags_s = ") && text.contains("msd_mm2 = "),
        "{text}"
    );
    assert_eq!(toml::from_str::<SdfCurve>(&text).unwrap(), c);
}

#[test]
fn metrics_sdf_bad_input_names_the_parameter() {
    let cop = [0.0, 0.001, 0.002, 0.001];
    for dt in [0.0, -0.01, f64::NAN, f64::INFINITY] {
        let (name, value, valid) = param(stabilogram_diffusion(&cop, dt, 0.02).unwrap_err());
        assert_eq!(name, "dt");
        assert_eq!(value, dt.to_string());
        assert!(valid.contains("> 0"), "{valid}");
    }
    // Longer than the record (3 * 0.01 s), shorter than one dt, negative, non-finite.
    for max_lag in [0.05, 0.005, -1.0, f64::NAN] {
        let (name, value, _) = param(stabilogram_diffusion(&cop, 0.01, max_lag).unwrap_err());
        assert_eq!(name, "max_lag", "{max_lag}");
        assert_eq!(value, max_lag.to_string());
    }
    let (_, _, valid) = param(stabilogram_diffusion(&cop, 0.01, 0.05).unwrap_err());
    assert!(
        valid.contains("0.03"),
        "valid range should state the record length: {valid}"
    );

    let (name, _, valid) = param(stabilogram_diffusion(&[0.0], 0.01, 0.01).unwrap_err());
    assert_eq!(name, "cop");
    assert!(valid.contains("at least 2"), "{valid}");
    let (name, _, _) = param(stabilogram_diffusion(&[], 0.01, 0.01).unwrap_err());
    assert_eq!(name, "cop");
    let (name, value, _) =
        param(stabilogram_diffusion(&[0.0, 0.0, f64::NAN], 0.01, 0.01).unwrap_err());
    assert_eq!((name.as_str(), value.as_str()), ("cop[2]", "NaN"));
}
