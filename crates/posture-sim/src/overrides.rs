//! The one override type shared by the CLI's flags and Python's keyword arguments.
//!
//! [`Overrides`] is generated from the settings table ([`crate::settings`]): one field per
//! setting, named as the setting (the Python keyword; the flag is `--` + the name with `_` as
//! `-`), plus `body`, `delay`, `initial_state` and `perturbation`. `None` keeps the scenario's
//! value. [`Overrides::apply`] changes a scenario in one documented order and validates it.
//! Deserializable (unknown keys are errors naming the key), so a front end can build it from a
//! map of names to values.

use crate::error::Result;
use crate::scenario::Scenario;

pub use crate::settings::Overrides;

impl Overrides {
    /// Apply to `s` and validate the result: `body`, then `delay`, then every setting in the
    /// table's order (so `sensory_delay` and `motor_delay` override `delay`, and `activation`
    /// is applied after `controller`, which turns it off for the NQR:
    /// [`Scenario::set_controller_kind`]), then `initial_state` and `perturbation`.
    pub fn apply(&self, s: &mut Scenario) -> Result<()> {
        if let Some(b) = &self.body {
            s.body = b.clone();
        }
        if let Some(d) = self.delay {
            crate::settings::DELAY.set(s, crate::settings::Value::Real(d))?;
        }
        self.apply_settings(s);
        if let Some(x) = self.initial_state {
            s.initial_state = x;
        }
        if let Some(p) = &self.perturbation {
            s.perturbation = p.clone();
        }
        s.validate()
    }

    /// `s` with these overrides applied, validated.
    pub fn applied_to(&self, mut s: Scenario) -> Result<Scenario> {
        self.apply(&mut s)?;
        Ok(s)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn delay_first_then_separate_delays() {
        let o = Overrides {
            delay: Some(0.2),
            motor_delay: Some(0.05),
            ..Default::default()
        };
        let s = o.applied_to(Scenario::default()).unwrap();
        assert_eq!((s.delays.sensory_s, s.delays.motor_s), (0.2, 0.05));
    }

    #[test]
    fn unknown_keys_are_errors_naming_them() {
        let e = serde_json::from_str::<Overrides>(r#"{"nois": 0.1}"#).unwrap_err();
        assert!(e.to_string().contains("nois"), "{e}");
    }

    #[test]
    fn invalid_values_are_caught_by_validation() {
        let o = Overrides {
            q: Some(-1.0),
            ..Default::default()
        };
        let e = o.applied_to(Scenario::default()).unwrap_err();
        assert!(
            e.is_bad_input() && e.to_string().contains("controller.q"),
            "{e}"
        );
    }
}
