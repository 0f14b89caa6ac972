//! Estimates with 95% intervals over seeds.
//!
//! Every number a claim is judged on is an [`Estimate`]: the mean over `n` independent seeds
//! with a two-sided 95% interval. For a mean of `n >= 2` values the interval is Student's
//! `mean ± t_{0.975, n-1} s / sqrt(n)` (sample standard deviation `s`, `n - 1`); for a
//! proportion (how many seeds stood) it is Wilson's score interval, which stays inside
//! `[0, 1]` and is not empty at 0 or `n` successes; a deterministic quantity (one noise-free
//! run, a pole) has `n = 1` and an interval of zero width.

use serde::{Deserialize, Serialize};
use statrs::distribution::{ContinuousCDF, Normal, StudentsT};

/// Two-sided coverage of every interval.
pub const COVERAGE: f64 = 0.95;

/// A mean with its 95% interval over `n` seeds (the `ours` of a claim in `results.json`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Estimate {
    /// Mean over the seeds (or the value of a deterministic quantity).
    pub mean: f64,
    /// Lower end of the 95% interval.
    pub ci95_low: f64,
    /// Upper end of the 95% interval.
    pub ci95_high: f64,
    /// Number of independent values behind it (seeds; 1 for a deterministic quantity).
    pub n: usize,
}

impl Estimate {
    /// A deterministic value (`n = 1`, zero-width interval).
    pub fn exact(v: f64) -> Self {
        Self {
            mean: v,
            ci95_low: v,
            ci95_high: v,
            n: 1,
        }
    }

    /// Mean and Student-t interval of `values` (non-finite values are dropped first; `None`
    /// when none is left). One value gives a zero-width interval with `n = 1`.
    pub fn of(values: &[f64]) -> Option<Self> {
        let v: Vec<f64> = values.iter().copied().filter(|x| x.is_finite()).collect();
        let n = v.len();
        if n == 0 {
            return None;
        }
        let mean = v.iter().sum::<f64>() / n as f64;
        if n == 1 {
            return Some(Self::exact(mean));
        }
        let var = v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1) as f64;
        let half = t_quantile(n - 1) * (var / n as f64).sqrt();
        Some(Self {
            mean,
            ci95_low: mean - half,
            ci95_high: mean + half,
            n,
        })
    }

    /// Wilson score interval of `successes` out of `n` trials (`n >= 1`).
    pub fn proportion(successes: usize, n: usize) -> Self {
        if n == 0 {
            // No trials: nothing is known; a finite, uninformative estimate (JSON has no NaN).
            return Self {
                mean: 0.0,
                ci95_low: 0.0,
                ci95_high: 1.0,
                n: 0,
            };
        }
        let z = z_quantile();
        let nf = n as f64;
        let p = successes as f64 / nf;
        let denom = 1.0 + z * z / nf;
        let centre = (p + z * z / (2.0 * nf)) / denom;
        let half = z * (p * (1.0 - p) / nf + z * z / (4.0 * nf * nf)).sqrt() / denom;
        // At 0 (n) successes the lower (upper) end is 0 (1) exactly; the formula gives it only
        // to round-off.
        Self {
            mean: p,
            ci95_low: if successes == 0 {
                0.0
            } else {
                (centre - half).max(0.0)
            },
            ci95_high: if successes >= n {
                1.0
            } else {
                (centre + half).min(1.0)
            },
            n,
        }
    }

    /// The geometric mean and its interval: [`Estimate::of`] on the logarithms, mapped back
    /// (for ratios, which multiply). Non-positive values are dropped.
    pub fn geometric(values: &[f64]) -> Option<Self> {
        let logs: Vec<f64> = values
            .iter()
            .filter(|x| **x > 0.0)
            .map(|x| x.ln())
            .collect();
        Self::of(&logs).map(|e| Self {
            mean: e.mean.exp(),
            ci95_low: e.ci95_low.exp(),
            ci95_high: e.ci95_high.exp(),
            n: e.n,
        })
    }

    /// Whether the whole interval lies above `threshold`.
    pub fn above(&self, threshold: f64) -> bool {
        self.ci95_low > threshold
    }

    /// Whether the whole interval lies below `threshold`.
    pub fn below(&self, threshold: f64) -> bool {
        self.ci95_high < threshold
    }
}

/// `t_{0.975, df}`, the two-sided 95% quantile of Student's t with `df >= 1` degrees of freedom.
pub fn t_quantile(df: usize) -> f64 {
    StudentsT::new(0.0, 1.0, df.max(1) as f64)
        .map(|t| t.inverse_cdf(0.5 + COVERAGE / 2.0))
        .unwrap_or(f64::NAN)
}

/// `z_{0.975}` of the standard normal (1.96).
pub fn z_quantile() -> f64 {
    Normal::new(0.0, 1.0)
        .map(|n| n.inverse_cdf(0.5 + COVERAGE / 2.0))
        .unwrap_or(1.959_963_984_540_054)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Tabulated quantiles (any statistics table), to the table's 4 digits.
    const TABLE_TOL: f64 = 5e-4;

    #[test]
    fn t_and_z_quantiles_match_the_tables() {
        assert!((t_quantile(1) - 12.706).abs() < TABLE_TOL);
        assert!((t_quantile(9) - 2.262).abs() < TABLE_TOL);
        assert!((t_quantile(30) - 2.042).abs() < TABLE_TOL);
        assert!((z_quantile() - 1.960).abs() < TABLE_TOL);
    }

    #[test]
    fn mean_interval_by_hand() {
        // 1, 2, 3: mean 2, s = 1, half width t_{2} / sqrt(3) = 4.303 / 1.732.
        let e = Estimate::of(&[1.0, 2.0, 3.0]).unwrap();
        assert_eq!(e.n, 3);
        assert!((e.mean - 2.0).abs() < 1e-12);
        assert!((e.ci95_high - 2.0 - 4.302_652_7 / 3f64.sqrt()).abs() < 1e-6);
        assert!(Estimate::of(&[f64::NAN]).is_none());
        assert_eq!(Estimate::of(&[5.0]).unwrap(), Estimate::exact(5.0));
    }

    #[test]
    fn wilson_interval_by_hand() {
        // 10 of 10: lower end n / (n + z^2) = 10 / 13.8415 = 0.7225.
        let e = Estimate::proportion(10, 10);
        assert!((e.ci95_low - 10.0 / (10.0 + z_quantile().powi(2))).abs() < 1e-12);
        assert_eq!(e.ci95_high, 1.0);
        let h = Estimate::proportion(0, 3);
        assert_eq!(h.ci95_low, 0.0);
        assert!(h.ci95_high > 0.4);
    }

    #[test]
    fn geometric_mean_of_ratios() {
        let e = Estimate::geometric(&[2.0, 8.0]).unwrap();
        assert!((e.mean - 4.0).abs() < 1e-12);
        assert!(e.ci95_low < 4.0 && e.ci95_high > 4.0);
    }
}
