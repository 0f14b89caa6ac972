//! COP mean speed, Welch PSD and mean frequency, and the planar measures (prediction ellipse,
//! resultant speed and frequency) against closed forms and an independent direct-DFT Welch.

use std::f64::consts::PI;

use posture_metrics::{
    cop_axis_metrics, cop_metrics, f_quantile_2, mean_frequency_hz, mean_speed_mm_s,
    planar_cop_metrics, prediction_ellipse, prediction_ellipse_area_cm2,
    resultant_mean_frequency_hz, resultant_mean_speed_cm_s, sd_deg, welch, MetricsError,
    WelchOptions,
};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};

/// Round-off bound for sums of a few thousand f64 terms of order 1 (each about 1e-16 relative).
const ROUNDOFF: f64 = 1e-11;

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

fn name_of(e: MetricsError) -> String {
    match e {
        MetricsError::InvalidParameter(posture_metrics::InvalidParameter { name, .. }) => name,
        other => panic!("expected an invalid parameter, got {other:?}"),
    }
}

fn gaussian(n: usize, seed: u64) -> Vec<f64> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    (0..n).map(|_| StandardNormal.sample(&mut rng)).collect()
}

#[test]
fn mean_speed_of_a_ramp_and_of_a_sine() {
    // Ramp at v = 2 mm/s, N samples at 100 Hz: path v (N-1)/rate over duration N/rate.
    let (n, rate, v) = (1000, 100.0, 2e-3);
    let ramp: Vec<f64> = (0..n).map(|k| v * k as f64 / rate).collect();
    let s = mean_speed_mm_s(&ramp, rate).unwrap();
    assert!(rel(s, 2.0 * (n - 1) as f64 / n as f64) < ROUNDOFF, "{s}");

    // Sine of amplitude A at 0.5 Hz sampled at 100 Hz: its extrema fall on samples (every 50),
    // and it is monotonic between them, so the discrete path over 30 periods is exactly
    // 4 A per period = 120 A, over N = 6001 samples.
    let (a, n) = (3e-3, 6001);
    let sine: Vec<f64> = (0..n)
        .map(|k| a * (2.0 * PI * 0.5 * k as f64 / rate).sin())
        .collect();
    let s = mean_speed_mm_s(&sine, rate).unwrap();
    assert!(rel(s, 120.0 * 3.0 / (n as f64 / rate)) < ROUNDOFF, "{s}");
}

#[test]
fn mean_frequency_of_a_sine_on_a_bin() {
    // N = 6000 at 100 Hz: segments of 3000 samples (30 s), bins 1/30 Hz apart. A 3 Hz sine has
    // 90 whole cycles per segment; the periodic Hann window spreads it over bins 89, 90, 91 with
    // powers 1 : 4 : 1 and nothing else, so the mean frequency is exactly bin 90 = 3 Hz.
    let (n, rate) = (6000, 100.0);
    let x: Vec<f64> = (0..n)
        .map(|k| 0.01 * (2.0 * PI * 3.0 * k as f64 / rate + 0.3).sin())
        .collect();
    let mf = mean_frequency_hz(&x, rate).unwrap();
    assert!((mf - 3.0).abs() < 1e-9, "{mf}");
    let psd = welch(&x, rate, &WelchOptions::default()).unwrap();
    assert_eq!(psd.freqs_hz.len(), 1501);
    assert!((psd.freqs_hz[1500] - 50.0).abs() < 1e-12);
    let p90 = psd.density[90];
    assert!(rel(psd.density[89], p90 / 4.0) < 1e-9 && rel(psd.density[91], p90 / 4.0) < 1e-9);
    // Parseval with the density scaling: sum_k P_k df = sum (x w)² / sum w², which for a sine of
    // whole cycles under the Hann window is A² / 2.
    let df = rate / 3000.0;
    let power: f64 = psd.density.iter().sum::<f64>() * df;
    assert!(rel(power, 0.01 * 0.01 / 2.0) < 1e-9, "{power}");
}

/// The exact expectation of the Welch estimate for white noise of variance s2: for one
/// segment, `E|X_k|² = s2 (sum w² - |W_k|² / M)` (the mean removal takes the projection on the
/// constant out), with the periodic Hann window's DFT `W_0 = M/2`, `W_{±1} = -M/4`, else 0.
fn white_noise_expected_psd(m: usize, rate: f64, s2: f64) -> Vec<f64> {
    let mf = m as f64;
    let sw2 = 3.0 * mf / 8.0;
    (0..=m / 2)
        .map(|k| {
            let wk2 = match k {
                0 => (mf / 2.0).powi(2),
                1 => (mf / 4.0).powi(2),
                _ => 0.0,
            };
            let one_sided = if k == 0 || (m.is_multiple_of(2) && k == m / 2) {
                1.0
            } else {
                2.0
            };
            one_sided * s2 * (sw2 - wk2 / mf) / (rate * sw2)
        })
        .collect()
}

fn trapz_mean_frequency(f: &[f64], p: &[f64]) -> f64 {
    let (mut num, mut den) = (0.0, 0.0);
    for k in 1..f.len() {
        let df = f[k] - f[k - 1];
        num += 0.5 * df * (f[k] * p[k] + f[k - 1] * p[k - 1]);
        den += 0.5 * df * (p[k] + p[k - 1]);
    }
    num / den
}

#[test]
fn mean_frequency_of_white_noise() {
    let (n, rate) = (60000, 100.0);
    let x = gaussian(n, 7);
    let m = n / 2;
    let expected_p = white_noise_expected_psd(m, rate, 1.0);
    let freqs: Vec<f64> = (0..=m / 2).map(|k| k as f64 * rate / m as f64).collect();
    let expected = trapz_mean_frequency(&freqs, &expected_p);
    // The flat interior makes this Nyquist / 2 = 25 Hz up to the edge bins (a few 1e-5 Hz).
    assert!((expected - 25.0).abs() < 1e-3, "{expected}");
    let mf = mean_frequency_hz(&x, rate).unwrap();
    // Sampling spread: 3 half-overlapping segments of 15001 bins each, each bin's estimate
    // chi-squared with about 2 x 3 dof; the weighted mean's relative spread is about
    // 0.58 / sqrt(3 * 15000 / 1.2) = 0.3%. 1.5% is five of those.
    assert!(rel(mf, expected) < 0.015, "{mf} vs {expected}");
    // The expected density itself: the average interior bin is 2 s2 / rate.
    let psd = welch(&x, rate, &WelchOptions::default()).unwrap();
    let mean_interior: f64 = psd.density[2..m / 2].iter().sum::<f64>() / (m / 2 - 2) as f64;
    assert!(rel(mean_interior, 2.0 / rate) < 0.02, "{mean_interior}");
}

/// Welch's PSD by its definition (scipy.signal.welch defaults), with an O(M²) direct DFT.
fn direct_welch(x: &[f64], rate: f64) -> (Vec<f64>, Vec<f64>) {
    let n = x.len();
    let m = n.div_ceil(2);
    let v = m / 2;
    let step = m - v;
    let segs = (n - v) / step;
    let w: Vec<f64> = (0..m)
        .map(|i| (PI * i as f64 / m as f64).sin().powi(2)) // = 0.5 - 0.5 cos(2 pi i / m)
        .collect();
    let u: f64 = w.iter().map(|a| a * a).sum();
    let nb = m / 2 + 1;
    let mut p = vec![0.0; nb];
    for s in 0..segs {
        let seg = &x[s * step..s * step + m];
        let mean = seg.iter().sum::<f64>() / m as f64;
        for (k, pk) in p.iter_mut().enumerate() {
            let (mut re, mut im) = (0.0, 0.0);
            for (j, (&xj, &wj)) in seg.iter().zip(&w).enumerate() {
                let th = -2.0 * PI * (k * j % m) as f64 / m as f64;
                re += (xj - mean) * wj * th.cos();
                im += (xj - mean) * wj * th.sin();
            }
            let two = if k == 0 || (m.is_multiple_of(2) && k == m / 2) {
                1.0
            } else {
                2.0
            };
            *pk += two * (re * re + im * im) / (rate * u) / segs as f64;
        }
    }
    let f = (0..nb).map(|k| k as f64 * rate / m as f64).collect();
    (f, p)
}

#[test]
fn welch_of_a_random_walk_matches_a_direct_dft() {
    let steps = gaussian(401, 11);
    for n in [400_usize, 401, 37] {
        let mut x = Vec::with_capacity(n);
        let mut c = 0.02; // an offset, removed by the detrend
        for s in &steps[..n] {
            c += 1e-4 * s;
            x.push(c);
        }
        let rate = 100.0;
        let (f, p) = direct_welch(&x, rate);
        let psd = welch(&x, rate, &WelchOptions::default()).unwrap();
        assert_eq!(psd.freqs_hz.len(), f.len(), "n = {n}");
        let pmax = p.iter().cloned().fold(0.0, f64::max);
        for k in 0..f.len() {
            assert!((psd.freqs_hz[k] - f[k]).abs() < 1e-12);
            assert!(
                (psd.density[k] - p[k]).abs() < 1e-10 * pmax,
                "n = {n}, bin {k}: {} vs {}",
                psd.density[k],
                p[k]
            );
        }
        let mf = mean_frequency_hz(&x, rate).unwrap();
        assert!(rel(mf, trapz_mean_frequency(&f, &p)) < 1e-9, "n = {n}");
    }
}

#[test]
fn f_quantile_with_two_numerator_dof() {
    // Tabulated: F(0.95; 2, 10) = 4.1028, F(0.99; 2, 20) = 5.8489; and d2 -> inf gives
    // chi²(0.95; 2) / 2 = -ln(0.05) = 2.9957.
    assert!((f_quantile_2(0.95, 10.0).unwrap() - 4.1028).abs() < 1e-4);
    assert!((f_quantile_2(0.99, 20.0).unwrap() - 5.8489).abs() < 1e-4);
    assert!((f_quantile_2(0.95, 1e12).unwrap() + 0.05_f64.ln()).abs() < 1e-9);
    // It inverts the CDF 1 - (1 + 2x/d2)^(-d2/2).
    for (p, d2) in [(0.95, 5998.0), (0.5, 3.0), (0.01, 50.0)] {
        let x = f_quantile_2(p, d2).unwrap();
        let cdf = 1.0 - (1.0 + 2.0 * x / d2).powf(-d2 / 2.0);
        assert!((cdf - p).abs() < 1e-12, "{p} {d2}");
    }
    assert_eq!(name_of(f_quantile_2(1.0, 3.0).unwrap_err()), "p");
    assert_eq!(name_of(f_quantile_2(0.5, 0.0).unwrap_err()), "d2");
}

#[test]
fn prediction_ellipse_of_a_gaussian_sample() {
    // Covariance with sd 4 mm and 2 mm and correlation 0.6, about a 5 cm offset.
    let (sa, sb, r) = (4e-3, 2e-3, 0.6);
    let n = 200_000;
    let (z1, z2) = (gaussian(n, 1), gaussian(n, 2));
    let ap: Vec<f64> = z1.iter().map(|z| 0.05 + sa * z).collect();
    let ml: Vec<f64> = z1
        .iter()
        .zip(&z2)
        .map(|(a, b)| sb * (r * a + (1.0 - r * r).sqrt() * b))
        .collect();
    let area = prediction_ellipse_area_cm2(&ap, &ml, 0.95).unwrap();
    // Population 95% ellipse: pi sqrt(det Sigma) chi²(0.95; 2) with chi² = -2 ln 0.05.
    let analytic = PI * sa * sb * (1.0 - r * r).sqrt() * (-2.0 * 0.05_f64.ln()) * 1e4;
    // The sample determinant's relative sd is about 2 / sqrt(n) = 0.45%; allow 2%.
    assert!(rel(area, analytic) < 0.02, "{area} vs {analytic}");

    // Independently on a small sample: semi-axes from the eigenvalues of the sample covariance.
    let k = 50;
    let (a, b) = (&ap[..k], &ml[..k]);
    let cov = |x: &[f64], y: &[f64]| {
        let mx = x.iter().sum::<f64>() / k as f64;
        let my = y.iter().sum::<f64>() / k as f64;
        x.iter()
            .zip(y)
            .map(|(p, q)| (p - mx) * (q - my))
            .sum::<f64>()
            / (k - 1) as f64
    };
    let s = nalgebra::Matrix2::new(cov(a, a), cov(a, b), cov(b, a), cov(b, b));
    let eig = s.symmetric_eigen().eigenvalues;
    let kf = k as f64;
    let d2 = kf - 2.0;
    let f = (d2 / 2.0) * (0.05_f64.powf(-2.0 / d2) - 1.0);
    let c = f * 2.0 * (kf - 1.0) * (kf + 1.0) / (kf * (kf - 2.0));
    let expected = PI * (eig[0] * c).sqrt() * (eig[1] * c).sqrt() * 1e4;
    let got = prediction_ellipse_area_cm2(a, b, 0.95).unwrap();
    assert!(rel(got, expected) < 1e-10, "{got} vs {expected}");

    // The drawn ellipse: the same covariance and quantile, semi-axes sqrt(c lambda), its
    // outline on (x - m)' S^-1 (x - m) = c, and the area of the outline's polygon.
    let e = prediction_ellipse(a, b, 0.95).unwrap();
    assert_eq!(e.area_cm2, got);
    assert!(rel(e.k2, c) < 1e-12);
    let (lmax, lmin) = (eig[0].max(eig[1]), eig[0].min(eig[1]));
    assert!(rel(e.semi_axes_m[0], (c * lmax).sqrt()) < 1e-10);
    assert!(rel(e.semi_axes_m[1], (c * lmin).sqrt()) < 1e-10);
    let inv = s.try_inverse().unwrap();
    let outline = e.outline(720);
    assert_eq!(outline.first(), outline.last());
    for &(x, y) in &outline {
        let d = nalgebra::Vector2::new(x - e.center_m[0], y - e.center_m[1]);
        let q = (d.transpose() * inv * d)[(0, 0)];
        assert!(rel(q, c) < 1e-9, "{q} vs {c}");
    }
    let shoelace: f64 = outline
        .windows(2)
        .map(|w| w[0].0 * w[1].1 - w[1].0 * w[0].1)
        .sum::<f64>()
        .abs()
        * 0.5
        * 1e4;
    // A 720-gon inscribed in the ellipse: area smaller by (2 pi / 720)^2 / 6 = 1.3e-5.
    assert!(rel(shoelace, got) < 2e-5, "{shoelace} vs {got}");
}

#[test]
fn resultant_speed_and_frequency() {
    // A circle of radius R at 0.5 Hz: the path of the inscribed polygon, 2 N R sin(pi f / rate)
    // per sample step, over duration N / rate.
    let (n, rate, rr) = (6000, 100.0, 0.01);
    let th: Vec<f64> = (0..n).map(|k| 2.0 * PI * 0.5 * k as f64 / rate).collect();
    let ap: Vec<f64> = th.iter().map(|t| rr * t.cos()).collect();
    let ml: Vec<f64> = th.iter().map(|t| rr * t.sin()).collect();
    let v = resultant_mean_speed_cm_s(&ap, &ml, rate).unwrap();
    let chord = 2.0 * rr * (PI * 0.5 / rate).sin();
    assert!(rel(v, (n - 1) as f64 * chord / (n as f64 / rate) * 100.0) < ROUNDOFF);
    // Two sines on bins 3 Hz and 6 Hz with amplitudes 1 and 2: the resultant is weighted by
    // the bin sums, which are proportional to the squared amplitudes: (3 + 4 * 6) / 5.
    let a: Vec<f64> = (0..n)
        .map(|k| (2.0 * PI * 3.0 * k as f64 / rate).sin())
        .collect();
    let b: Vec<f64> = (0..n)
        .map(|k| 2.0 * (2.0 * PI * 6.0 * k as f64 / rate).cos())
        .collect();
    let mf = resultant_mean_frequency_hz(&a, &b, rate).unwrap();
    assert!((mf - 27.0 / 5.0).abs() < 1e-9, "{mf}");
    // A constant axis has no weight.
    let zero = vec![0.0; n];
    assert!((resultant_mean_frequency_hz(&a, &zero, rate).unwrap() - 3.0).abs() < 1e-9);
    let p = planar_cop_metrics(&a, &b, rate).unwrap();
    assert_eq!(p.mean_freq_hz, mf);
}

#[test]
fn axis_metrics_keep_rms_and_range_bit_identical() {
    let x: Vec<f64> = gaussian(3000, 5).iter().map(|z| 0.04 + 3e-3 * z).collect();
    let a = cop_axis_metrics(&x, 100.0).unwrap();
    let c = cop_metrics(&x).unwrap();
    assert_eq!(a.rms_mm.to_bits(), c.rms_mm.to_bits());
    assert_eq!(a.range_mm.to_bits(), c.range_mm.to_bits());
    assert_eq!(a.mean_speed_mm_s, mean_speed_mm_s(&x, 100.0).unwrap());
    assert_eq!(a.mean_freq_hz, mean_frequency_hz(&x, 100.0).unwrap());
    assert_eq!(posture_metrics::CopMetrics::from(a), c);
}

#[test]
fn sd_deg_is_the_population_sd() {
    let phi = [0.1_f64.to_radians(), 0.3_f64.to_radians()];
    assert!((sd_deg(&phi).unwrap() - 0.1).abs() < 1e-12);
    assert_eq!(name_of(sd_deg(&[]).unwrap_err()), "phi");
}

#[test]
fn bad_input_is_named() {
    assert_eq!(name_of(mean_speed_mm_s(&[0.0], 100.0).unwrap_err()), "cop");
    assert_eq!(
        name_of(mean_speed_mm_s(&[0.0, 1.0], 0.0).unwrap_err()),
        "rate"
    );
    assert_eq!(
        name_of(mean_frequency_hz(&[0.0, f64::NAN, 1.0], 100.0).unwrap_err()),
        "cop[1]"
    );
    assert_eq!(
        name_of(mean_frequency_hz(&[0.0, 1.0], 100.0).unwrap_err()),
        "cop"
    );
    assert_eq!(
        name_of(prediction_ellipse_area_cm2(&[0.0; 4], &[0.0; 3], 0.95).unwrap_err()),
        "ml"
    );
    assert_eq!(
        name_of(resultant_mean_speed_cm_s(&[0.0, f64::INFINITY], &[0.0; 2], 1.0).unwrap_err()),
        "ap[1]"
    );
    let opts = WelchOptions {
        nperseg: Some(10),
        noverlap: Some(10),
    };
    assert_eq!(
        name_of(welch(&[0.0; 20], 1.0, &opts).unwrap_err()),
        "noverlap"
    );
    // A constant series has no power: NaN, not an error.
    assert!(mean_frequency_hz(&[0.5; 10], 10.0).unwrap().is_nan());
}
