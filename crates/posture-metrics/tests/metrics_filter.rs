//! The zero-phase low-pass against closed forms: the squared magnitude of the bilinear
//! Butterworth section (exactly 1/2 at the cutoff), zero phase, constants and lines unchanged.

use posture_metrics::{lowpass_zero_phase, BDS_LOWPASS_HZ};
use std::f64::consts::PI;

/// Amplitude tolerance for a sine measured in the middle of a 20 s record, away from the ends:
/// the start-up transient of each pass has decayed by many orders of magnitude there, so only
/// rounding is left.
const SINE_GAIN_TOL: f64 = 1e-9;

/// `|H(e^{jw})|²` of the second-order Butterworth low-pass by the bilinear transform with
/// pre-warping (closed form): with `K = tan(pi fc / fs)` and `w` the digital frequency,
/// `|H|² = 1 / (1 + (tan(w / 2) / K)^4)`.
fn butterworth2_squared_gain(f: f64, fs: f64, fc: f64) -> f64 {
    let k = (PI * fc / fs).tan();
    let r = (PI * f / fs).tan() / k;
    1.0 / (1.0 + r.powi(4))
}

fn sine(f: f64, fs: f64, seconds: f64) -> Vec<f64> {
    (0..(fs * seconds) as usize)
        .map(|k| (2.0 * PI * f * k as f64 / fs).sin())
        .collect()
}

#[test]
fn a_sine_passes_with_the_squared_butterworth_gain_and_zero_phase() {
    let fs = 100.0;
    for f in [0.5, 3.0, BDS_LOWPASS_HZ, 20.0] {
        let x = sine(f, fs, 20.0);
        let y = lowpass_zero_phase(&x, fs, BDS_LOWPASS_HZ).unwrap();
        let g = butterworth2_squared_gain(f, fs, BDS_LOWPASS_HZ);
        // Zero phase: y = g x sample by sample in the middle of the record.
        for k in 500..1500 {
            assert!(
                (y[k] - g * x[k]).abs() < SINE_GAIN_TOL,
                "f {f} Hz, k {k}: {} vs {}",
                y[k],
                g * x[k]
            );
        }
    }
    assert!((butterworth2_squared_gain(10.0, 100.0, 10.0) - 0.5).abs() < 1e-15);
}

#[test]
fn constants_and_straight_lines_pass_unchanged() {
    let c = vec![0.0123; 50];
    let y = lowpass_zero_phase(&c, 100.0, 10.0).unwrap();
    assert!(y.iter().all(|v| (v - 0.0123).abs() < 1e-15));
    let line: Vec<f64> = (0..300).map(|k| 0.001 * k as f64 - 0.05).collect();
    let y = lowpass_zero_phase(&line, 100.0, 10.0).unwrap();
    // The zero-phase filter has unit DC gain and zero group delay, so a line passes unchanged
    // once the start-up transient of each pass (a step-state start on a ramp) has decayed: by
    // 50 samples in from either end at this rate, where the poles' radius is about 0.6.
    for (a, b) in y.iter().zip(&line).skip(50).take(200) {
        assert!((a - b).abs() < 1e-10, "{a} vs {b}");
    }
    // Near the ends it stays close (a 9-sample odd reflection, as scipy's filtfilt).
    for (a, b) in y.iter().zip(&line) {
        assert!((a - b).abs() < 1e-4, "{a} vs {b}");
    }
}

#[test]
fn white_noise_loses_the_power_above_the_cutoff() {
    use rand::SeedableRng;
    use rand_distr::{Distribution, StandardNormal};
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
    let x: Vec<f64> = (0..100_000)
        .map(|_| StandardNormal.sample(&mut rng))
        .collect();
    let y = lowpass_zero_phase(&x, 100.0, 10.0).unwrap();
    // Variance of filtered unit white noise = mean of the power gain |H|⁴ (the amplitude gain
    // of forward-backward filtering is |H|²) over [0, fs/2], by quadrature of the closed
    // form; the sampling error of a 1e5-sample variance is about 1%.
    let m = 100_000;
    let expected: f64 = (0..m)
        .map(|i| butterworth2_squared_gain(50.0 * (i as f64 + 0.5) / m as f64, 100.0, 10.0).powi(2))
        .sum::<f64>()
        / m as f64;
    let var = y.iter().map(|v| v * v).sum::<f64>() / y.len() as f64;
    assert!((var / expected - 1.0).abs() < 0.03, "{var} vs {expected}");
}

#[test]
fn bad_input_names_the_parameter() {
    let x = sine(1.0, 100.0, 1.0);
    let e = lowpass_zero_phase(&x, 100.0, 50.0).unwrap_err().to_string();
    assert!(e.contains("cutoff") && e.contains("Nyquist"), "{e}");
    let e = lowpass_zero_phase(&x, 0.0, 10.0).unwrap_err().to_string();
    assert!(e.contains("rate"), "{e}");
    let e = lowpass_zero_phase(&[1.0], 100.0, 10.0)
        .unwrap_err()
        .to_string();
    assert!(e.contains("at least 2"), "{e}");
    let mut y = x.clone();
    y[3] = f64::NAN;
    let e = lowpass_zero_phase(&y, 100.0, 10.0).unwrap_err().to_string();
    assert!(e.contains("series[3]"), "{e}");
    // Two samples: the padding shrinks to one sample and the result is finite.
    let z = lowpass_zero_phase(&[0.0, 1.0], 100.0, 10.0).unwrap();
    assert!(z.iter().all(|v| v.is_finite()));
}
