//! The error type of `posture-model`.

use thiserror::Error;

/// Everything that can go wrong in `posture-model`. Each variant names the parameter, the
/// value that was given and what would have been valid, so that a front end can print it as is.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum ModelError {
    /// A parameter is non-finite, out of range or inconsistent with another.
    #[error("invalid {name} = {value}: {valid}")]
    InvalidParameter {
        /// Parameter name as the user knows it (for example `trunk.com`).
        name: String,
        /// The offending value, formatted.
        value: String,
        /// The valid range or set, in words.
        valid: String,
    },
    /// A delay that is not a whole number of sampling intervals.
    #[error(
        "invalid {name} = {} s: not a multiple of dt = {} s; nearest valid delays are {} s and {} s",
        Num(*value_s), Num(*dt_s), Num(*below_s), Num(*above_s)
    )]
    DelayNotMultiple {
        /// `sensory_delay` or `motor_delay`.
        name: String,
        /// The delay given, s.
        value_s: f64,
        /// The sampling interval, s.
        dt_s: f64,
        /// Nearest valid delay below, s.
        below_s: f64,
        /// Nearest valid delay above, s.
        above_s: f64,
    },
    /// A body preset name that does not exist.
    #[error("unknown body preset `{name}`: valid presets are {valid}")]
    UnknownPreset {
        /// The name given.
        name: String,
        /// The valid names, comma separated.
        valid: String,
    },
    /// A body file that cannot be parsed.
    #[error("cannot parse body TOML: {0}")]
    Toml(String),
    /// A matrix that must be invertible is singular (degenerate parameters).
    #[error("singular matrix in {0}")]
    Singular(String),
}

impl ModelError {
    /// `true` when the caller's input caused the error (every variant but a singular matrix,
    /// which is a degenerate computation); the one classification behind exit codes and Python
    /// exception types.
    pub fn is_bad_input(&self) -> bool {
        !matches!(self, Self::Singular(_))
    }

    /// Shorthand for [`ModelError::InvalidParameter`].
    pub fn invalid(
        name: impl Into<String>,
        value: impl ToString,
        valid: impl Into<String>,
    ) -> Self {
        Self::InvalidParameter {
            name: name.into(),
            value: compact(value.to_string()),
            valid: valid.into(),
        }
    }
}

/// A formatted value made readable: a string that is a finite number outside the everyday
/// range (`1e308` printed by `{}` as 309 digits) is rewritten as [`Num`] writes it; any
/// other string is returned as is. Every `invalid(...)` constructor of the libraries passes
/// its value through this.
pub fn compact(value: String) -> String {
    match value.parse::<f64>() {
        // Integers up to 20 digits (any u64) are left alone; a float's `{}` is longer or has
        // a decimal point.
        Ok(v) if v.is_finite() && value.len() > 12 && (value.contains('.') || value.len() > 20) => {
            Num(v).to_string()
        }
        _ => value,
    }
}

/// A number formatted for a message: as `{}` in the everyday range, in scientific notation
/// (`1e308`, `2.5e-12`) when it is huge or tiny, so that an absurd input such as `1e308` reads
/// as itself instead of 309 digits. Non-finite values print as `NaN`, `inf`, `-inf`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Num(pub f64);

impl std::fmt::Display for Num {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let v = self.0;
        let a = v.abs();
        if v.is_finite() && v != 0.0 && !(1e-4..1e9).contains(&a) {
            write!(f, "{v:e}")
        } else {
            write!(f, "{v}")
        }
    }
}

/// [`Num`] as a string.
pub fn fmt_num(v: f64) -> String {
    Num(v).to_string()
}

/// Result alias of this crate.
pub type Result<T> = std::result::Result<T, ModelError>;
