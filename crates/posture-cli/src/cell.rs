//! Numbers in the human tables: an undefined metric (NaN or infinite, JSON `null`) is printed
//! as [`UNDEFINED`], never as `NaN`.
//!
//! A metric is undefined where its formula has nothing to measure: the mean frequency of a
//! COP that does not move (speed / RMS = 0 / 0), the mean speed of a single sample, the
//! hip/ankle ratio of a response without ankle motion, the standard deviation over one seed.

use std::fmt;

/// What a table prints for an undefined value (the README's "Undefined metrics").
pub const UNDEFINED: &str = "n/a";

/// `v` with `digits` decimals (`{:.digits}`), or [`UNDEFINED`] when `v` is not finite; width
/// and alignment of the format string apply to both.
#[derive(Debug, Clone, Copy)]
pub struct Fixed(pub f64, pub usize);

impl fmt::Display for Fixed {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.0.is_finite() {
            f.pad(&format!("{:.*}", self.1, self.0))
        } else {
            f.pad(UNDEFINED)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn undefined_values_print_the_marker() {
        assert_eq!(format!("{:>6}", Fixed(1.23456, 2)), "  1.23");
        assert_eq!(format!("{:>6}", Fixed(f64::NAN, 2)), "   n/a");
        assert_eq!(format!("{}", Fixed(f64::INFINITY, 3)), "n/a");
        assert_eq!(format!("{:<5}|", Fixed(-0.5, 1)), "-0.5 |");
    }
}
