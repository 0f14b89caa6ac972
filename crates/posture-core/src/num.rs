//! The compact number format of error messages.

/// A formatted value made readable: a string that is a finite number outside the everyday
/// range (`1e308` printed by `{}` as 309 digits) is rewritten as [`Num`] writes it; any
/// other string is returned as is. [`crate::InvalidParameter::new`] passes every value
/// through this.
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
