//! Deterministic perturbations on top of the noise (ARCHITECTURE.md section 5): pulses, steps, ramps
//! and sines of ankle torque, hip torque (N m) or support-surface acceleration (m/s²).
//!
//! # When a perturbation acts
//!
//! A perturbation acts on the steps `k` whose start time `t = k dt` satisfies
//! `start_s <= t < start_s + duration_s` (times within [`TIME_TOLERANCE_DT`] `dt` of a bound
//! count as on it, so that a 0.2 s pulse at `dt = 0.01 s` is exactly 20 steps despite
//! rounding), with the value held over the step (zero-order hold, like the torques):
//!
//! | kind    | value at `t` inside the window                | after the window       |
//! | ------- | --------------------------------------------- | ---------------------- |
//! | `pulse` | `magnitude`                                   | 0                      |
//! | `step`  | `magnitude`                                   | `magnitude` (stays on) |
//! | `ramp`  | `magnitude (t - start_s) / duration_s` (0 at the first step, rising linearly) | `magnitude` (holds: a step with a linear onset) |
//! | `sine`  | `magnitude sin(2π frequency_hz (t - start_s))` (starts at phase 0) | 0 (stops, wherever the phase is) |
//!
//! Before `start_s` every kind is 0. A `step`'s `duration_s` only sets its response window
//! for the response metrics ([`crate::response`]); `frequency_hz` is required for a `sine`
//! and not allowed for the other kinds.
//!
//! # Where it acts (the closed loop, [`crate::closed_loop`])
//!
//! `ankle` and `hip` are joint torques (N m, positive in the direction of increasing angle)
//! added to the torque acting on the body during step `k`, at the point where the delayed
//! command and the torque noise are combined; so they move the COP through the foot like any
//! joint torque. `platform` is a horizontal support-surface acceleration (m/s², positive
//! anterior): the generalized forces and COP terms of [`posture_model::platform`]. The
//! controllers are not told about any of them: they see them only through the measurements.
//!
//! # Text form
//!
//! `CHANNEL:KIND:MAGNITUDE:START_S:DURATION_S[:FREQ_HZ]` (the CLI's repeatable `--perturb`
//! flag and Python's strings), e.g. `ankle:pulse:30:1.0:0.2` or `platform:sine:0.5:1:4:0.8`.
//! In TOML, `[[perturbation]]` tables with the fields of [`Perturbation`].

use std::fmt;
use std::str::FromStr;

use serde::{Deserialize, Serialize};

use crate::error::{Result, SimError};
use posture_model::Num;

/// Times within this fraction of `dt` of a window's bound count as on the bound.
pub const TIME_TOLERANCE_DT: f64 = 1e-9;

/// Largest magnitude accepted: 10⁵ N m or m/s² (guards against typos; a person's ankle
/// produces about 200 N m).
pub const MAX_MAGNITUDE: f64 = 1e5;

/// The time course of a perturbation (see the module docs for each).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
#[cfg_attr(feature = "clap", derive(clap::ValueEnum))]
pub enum PerturbationKind {
    /// Constant over the window, zero after.
    #[cfg_attr(feature = "clap", value(help = "Constant over the window, zero after"))]
    Pulse,
    /// Constant from the start on.
    #[cfg_attr(feature = "clap", value(help = "Constant from the start on"))]
    Step,
    /// Linear from 0 to the magnitude over the window, then held.
    #[cfg_attr(
        feature = "clap",
        value(help = "Linear from 0 to the magnitude over the window, then held")
    )]
    Ramp,
    /// A sine of the given frequency over the window, zero after.
    #[cfg_attr(
        feature = "clap",
        value(help = "A sine of --frequency over the window")
    )]
    Sine,
}

/// What a perturbation acts on.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
#[cfg_attr(feature = "clap", derive(clap::ValueEnum))]
pub enum PerturbationChannel {
    /// Ankle joint torque, N m (conjugate to `θ1`).
    #[cfg_attr(feature = "clap", value(help = "Ankle joint torque, N m"))]
    Ankle,
    /// Hip joint torque, N m (conjugate to `θ2`).
    #[cfg_attr(feature = "clap", value(help = "Hip joint torque, N m"))]
    Hip,
    /// Horizontal support-surface acceleration, m/s², positive anterior.
    #[cfg_attr(
        feature = "clap",
        value(help = "Support-surface (platform) acceleration, m/s^2, positive anterior")
    )]
    Platform,
}

impl PerturbationKind {
    /// All kinds, in the order of the docs.
    pub const ALL: [Self; 4] = [Self::Pulse, Self::Step, Self::Ramp, Self::Sine];
    /// The name used in TOML and the text form.
    pub fn name(self) -> &'static str {
        match self {
            Self::Pulse => "pulse",
            Self::Step => "step",
            Self::Ramp => "ramp",
            Self::Sine => "sine",
        }
    }
}

impl PerturbationChannel {
    /// All channels.
    pub const ALL: [Self; 3] = [Self::Ankle, Self::Hip, Self::Platform];
    /// The name used in TOML and the text form.
    pub fn name(self) -> &'static str {
        match self {
            Self::Ankle => "ankle",
            Self::Hip => "hip",
            Self::Platform => "platform",
        }
    }
    /// Unit of the magnitude.
    pub fn unit(self) -> &'static str {
        match self {
            Self::Ankle | Self::Hip => "N m",
            Self::Platform => "m/s^2",
        }
    }
    /// Index into [`PerturbationValues`] (`[ankle, hip, platform]`).
    pub fn index(self) -> usize {
        match self {
            Self::Ankle => 0,
            Self::Hip => 1,
            Self::Platform => 2,
        }
    }
}

/// The one of `all` whose name (`name`) is `s` (trimmed); else an invalid `what` that lists
/// the names.
fn parse_named<T: Copy>(s: &str, what: &str, all: &[T], name: fn(T) -> &'static str) -> Result<T> {
    all.iter()
        .copied()
        .find(|&k| name(k) == s.trim())
        .ok_or_else(|| {
            let names = all.iter().map(|&x| name(x)).collect::<Vec<_>>().join(", ");
            SimError::invalid(what, s, format!("one of {names}"))
        })
}

impl FromStr for PerturbationKind {
    type Err = SimError;
    fn from_str(s: &str) -> Result<Self> {
        parse_named(s, "perturbation kind", &Self::ALL, Self::name)
    }
}

impl FromStr for PerturbationChannel {
    type Err = SimError;
    fn from_str(s: &str) -> Result<Self> {
        parse_named(s, "perturbation channel", &Self::ALL, Self::name)
    }
}

/// One perturbation: a `[[perturbation]]` table of a scenario.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Perturbation {
    /// Time course.
    pub kind: PerturbationKind,
    /// What it acts on.
    pub channel: PerturbationChannel,
    /// Magnitude (amplitude of a sine): N m for `ankle`, `hip`; m/s² for `platform`. Signed.
    pub magnitude: f64,
    /// Start time, s (>= 0).
    pub start_s: f64,
    /// Duration of the window, s (> 0).
    pub duration_s: f64,
    /// Frequency of a `sine`, Hz (only for `sine`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub frequency_hz: Option<f64>,
}

/// Values of the three channels at one step: `[ankle N m, hip N m, platform m/s²]`.
pub type PerturbationValues = [f64; 3];

impl Perturbation {
    /// Check the fields on their own (`name` is how the caller knows this perturbation, e.g.
    /// `perturbation[0]`); the error names the field, its value and the valid range.
    pub fn validate(&self, name: &str) -> Result<()> {
        let bad = |field: &str, v: f64, valid: &str| {
            Err(SimError::invalid(format!("{name}.{field}"), v, valid))
        };
        if !(self.magnitude.is_finite() && self.magnitude.abs() <= MAX_MAGNITUDE) {
            return bad(
                "magnitude",
                self.magnitude,
                &format!(
                    "a finite number with magnitude <= {MAX_MAGNITUDE:e} ({})",
                    self.channel.unit()
                ),
            );
        }
        if !(self.start_s.is_finite() && self.start_s >= 0.0) {
            return bad("start_s", self.start_s, "a finite number of seconds >= 0");
        }
        if !(self.duration_s.is_finite() && self.duration_s > 0.0) {
            return bad(
                "duration_s",
                self.duration_s,
                "a finite number of seconds > 0",
            );
        }
        match (self.kind, self.frequency_hz) {
            (PerturbationKind::Sine, None) => Err(SimError::invalid(
                format!("{name}.frequency_hz"),
                "missing",
                "a frequency in Hz > 0 (required for kind = sine)",
            )),
            (PerturbationKind::Sine, Some(f)) if !(f.is_finite() && f > 0.0) => {
                bad("frequency_hz", f, "a finite frequency in Hz > 0")
            }
            (k, Some(f)) if k != PerturbationKind::Sine => Err(SimError::invalid(
                format!("{name}.frequency_hz"),
                f,
                format!("absent: only a sine has a frequency (kind = {})", k.name()),
            )),
            _ => Ok(()),
        }
    }

    /// Check against the sampling interval `dt_s` (s): a sine below the Nyquist frequency
    /// `1 / (2 dt)`, and a window of at least one step.
    pub fn validate_with_dt(&self, name: &str, dt_s: f64) -> Result<()> {
        self.validate(name)?;
        if let Some(f) = self.frequency_hz {
            let nyquist = 0.5 / dt_s;
            if f >= nyquist {
                return Err(SimError::invalid(
                    format!("{name}.frequency_hz"),
                    f,
                    format!("a frequency below the Nyquist frequency 1/(2 dt) = {nyquist} Hz"),
                ));
            }
        }
        if self.duration_s < dt_s * (1.0 - TIME_TOLERANCE_DT) {
            return Err(SimError::invalid(
                format!("{name}.duration_s"),
                self.duration_s,
                format!("at least one sampling interval dt = {dt_s} s"),
            ));
        }
        Ok(())
    }

    /// End of the window, s.
    pub fn end_s(&self) -> f64 {
        self.start_s + self.duration_s
    }

    /// The value (N m or m/s²) acting during the step that starts at `t_s` (s); `dt_s` is the
    /// sampling interval, which sets the tolerance of the window's bounds.
    pub fn value_at(&self, t_s: f64, dt_s: f64) -> f64 {
        let eps = TIME_TOLERANCE_DT * dt_s;
        if t_s < self.start_s - eps {
            return 0.0;
        }
        let inside = t_s < self.end_s() - eps;
        let s = (t_s - self.start_s).max(0.0);
        match self.kind {
            PerturbationKind::Pulse if inside => self.magnitude,
            PerturbationKind::Step => self.magnitude,
            PerturbationKind::Ramp if inside => self.magnitude * (s / self.duration_s),
            PerturbationKind::Ramp => self.magnitude,
            PerturbationKind::Sine if inside => {
                let f = self.frequency_hz.unwrap_or(0.0);
                self.magnitude * (2.0 * std::f64::consts::PI * f * s).sin()
            }
            _ => 0.0,
        }
    }

    /// Whether the step starting at `t_s` is inside the window.
    pub fn active_at(&self, t_s: f64, dt_s: f64) -> bool {
        let eps = TIME_TOLERANCE_DT * dt_s;
        t_s >= self.start_s - eps && t_s < self.end_s() - eps
    }
}

/// The summed values of all `perturbations` on the three channels for the step at `t_s`.
pub fn values_at(perturbations: &[Perturbation], t_s: f64, dt_s: f64) -> PerturbationValues {
    let mut v = [0.0; 3];
    for p in perturbations {
        v[p.channel.index()] += p.value_at(t_s, dt_s);
    }
    v
}

/// Check every perturbation of a scenario (`perturbation[i]`) against `dt_s` and the run's
/// duration `duration_s` (s): each must start at least one step before the run ends
/// (`start_s + dt <= duration_s`), or the run never applies it and its response (a peak of
/// 0 deg with an undefined hip/ankle ratio) would be presented as a result.
pub fn validate_all(perturbations: &[Perturbation], dt_s: f64, duration_s: f64) -> Result<()> {
    for (i, p) in perturbations.iter().enumerate() {
        p.validate_with_dt(&format!("perturbation[{i}]"), dt_s)?;
        if p.start_s + dt_s > duration_s * (1.0 + TIME_TOLERANCE_DT) + TIME_TOLERANCE_DT * dt_s {
            return Err(SimError::invalid(
                format!("perturbation[{i}].start_s (--perturb)"),
                Num(p.start_s),
                format!(
                    "a start at least one step before the run ends: at most timing.duration_s - dt = {} s \
                     (a perturbation that starts after the run has no response; a longer \
                     --duration / --run-duration or an earlier start)",
                    Num(duration_s - dt_s)
                ),
            ));
        }
    }
    Ok(())
}

/// The syntax of the text form, for error messages.
pub const TEXT_FORM: &str = "CHANNEL:KIND:MAGNITUDE:START_S:DURATION_S[:FREQ_HZ] with CHANNEL one of ankle, hip, platform and KIND one of pulse, step, ramp, sine (FREQ_HZ for a sine only), e.g. ankle:pulse:30:1.0:0.2";

impl FromStr for Perturbation {
    type Err = SimError;
    /// Parse `CHANNEL:KIND:MAGNITUDE:START_S:DURATION_S[:FREQ_HZ]` and validate it (errors name
    /// `perturb` and the text).
    fn from_str(text: &str) -> Result<Self> {
        let whole = |why: String| SimError::invalid("perturb", text, format!("{why}; {TEXT_FORM}"));
        let parts: Vec<&str> = text.split(':').map(str::trim).collect();
        if !(5..=6).contains(&parts.len()) {
            return Err(whole(format!("{} fields, need 5 or 6", parts.len())));
        }
        let channel: PerturbationChannel = parts[0]
            .parse()
            .map_err(|_| whole(format!("unknown channel `{}`", parts[0])))?;
        let kind: PerturbationKind = parts[1]
            .parse()
            .map_err(|_| whole(format!("unknown kind `{}`", parts[1])))?;
        let num = |i: usize, what: &str| -> Result<f64> {
            parts[i]
                .parse::<f64>()
                .map_err(|_| whole(format!("{what} `{}` is not a number", parts[i])))
        };
        let p = Perturbation {
            kind,
            channel,
            magnitude: num(2, "MAGNITUDE")?,
            start_s: num(3, "START_S")?,
            duration_s: num(4, "DURATION_S")?,
            frequency_hz: if parts.len() == 6 {
                Some(num(5, "FREQ_HZ")?)
            } else {
                None
            },
        };
        p.validate("perturb")?;
        Ok(p)
    }
}

impl fmt::Display for Perturbation {
    /// The text form (parses back to the same perturbation).
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{}:{}:{}:{}:{}",
            self.channel.name(),
            self.kind.name(),
            self.magnitude,
            self.start_s,
            self.duration_s
        )?;
        if let Some(hz) = self.frequency_hz {
            write!(f, ":{hz}")?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn p(text: &str) -> Perturbation {
        text.parse().unwrap()
    }

    #[test]
    fn kinds_and_channels_parse_by_name_and_list_the_names_otherwise() {
        for k in PerturbationKind::ALL {
            assert_eq!(format!(" {} ", k.name()).parse::<PerturbationKind>(), Ok(k));
        }
        for c in PerturbationChannel::ALL {
            assert_eq!(
                format!(" {} ", c.name()).parse::<PerturbationChannel>(),
                Ok(c)
            );
        }
        assert_eq!(
            "Pulse".parse::<PerturbationKind>().unwrap_err().to_string(),
            "invalid perturbation kind = Pulse: one of pulse, step, ramp, sine"
        );
        assert_eq!(
            "knee"
                .parse::<PerturbationChannel>()
                .unwrap_err()
                .to_string(),
            "invalid perturbation channel = knee: one of ankle, hip, platform"
        );
    }

    #[test]
    fn text_form_round_trips_and_names_bad_fields() {
        for t in [
            "ankle:pulse:30:1:0.2",
            "hip:step:-5:0.5:1",
            "platform:ramp:1.5:1:0.3",
            "platform:sine:0.5:1:4:0.8",
        ] {
            assert_eq!(p(t).to_string(), t);
            assert_eq!(p(&p(t).to_string()), p(t));
        }
        for (bad, needle) in [
            ("knee:pulse:1:0:1", "unknown channel"),
            ("ankle:kick:1:0:1", "unknown kind"),
            ("ankle:pulse:x:0:1", "MAGNITUDE"),
            ("ankle:pulse:1:0", "4 fields"),
            ("ankle:pulse:1:-1:1", "perturb.start_s"),
            ("ankle:pulse:1:0:0", "perturb.duration_s"),
            ("ankle:pulse:nan:0:1", "perturb.magnitude"),
            ("ankle:sine:1:0:1", "perturb.frequency_hz"),
            ("ankle:pulse:1:0:1:2", "perturb.frequency_hz"),
            ("ankle:sine:1:0:1:-2", "perturb.frequency_hz"),
        ] {
            let e = bad.parse::<Perturbation>().unwrap_err();
            assert!(e.is_bad_input(), "{bad}");
            assert!(e.to_string().contains(needle), "{bad}: {e}");
        }
    }

    #[test]
    fn a_pulse_acts_on_exactly_its_steps() {
        // 0.2 s at dt 0.01 from 1.0 s: steps 100..=119, despite k * 0.01 rounding.
        let dt = 0.01;
        let q = p("ankle:pulse:30:1.0:0.2");
        let on: Vec<usize> = (0..300)
            .filter(|&k| q.value_at(k as f64 * dt, dt) != 0.0)
            .collect();
        assert_eq!(on, (100..120).collect::<Vec<_>>());
        assert!(on.iter().all(|&k| q.value_at(k as f64 * dt, dt) == 30.0));
        // Start times that are not representable (0.3, 0.7) still give whole steps.
        let q = p("hip:pulse:1:0.3:0.7");
        let n = (0..200).filter(|&k| q.active_at(k as f64 * dt, dt)).count();
        assert_eq!(n, 70);
    }

    #[test]
    fn step_ramp_and_sine_at_their_ends() {
        let dt = 0.01;
        let s = p("ankle:step:2:1:0.5");
        assert_eq!(s.value_at(0.99, dt), 0.0);
        assert_eq!(s.value_at(1.0, dt), 2.0);
        assert_eq!(s.value_at(100.0, dt), 2.0);
        let r = p("platform:ramp:2:1:0.5");
        assert_eq!(r.value_at(1.0, dt), 0.0);
        assert!((r.value_at(1.25, dt) - 1.0).abs() < 1e-12);
        assert!((r.value_at(1.49, dt) - 2.0 * 0.49 / 0.5).abs() < 1e-12);
        assert_eq!(r.value_at(1.5, dt), 2.0, "a ramp holds its magnitude");
        assert_eq!(r.value_at(9.0, dt), 2.0);
        let w = p("hip:sine:3:1:1:0.25");
        assert_eq!(w.value_at(1.0, dt), 0.0);
        assert!(
            (w.value_at(2.0 - dt, dt) - 3.0 * (2.0 * std::f64::consts::PI * 0.25 * 0.99).sin())
                .abs()
                < 1e-12
        );
        assert_eq!(
            w.value_at(2.0, dt),
            0.0,
            "a sine stops at the end of its window"
        );
    }

    #[test]
    fn channels_sum_and_nyquist_is_checked() {
        let dt = 0.01;
        let ps = [
            p("ankle:pulse:1:0:1"),
            p("ankle:pulse:2:0:1"),
            p("platform:step:3:0:1"),
        ];
        assert_eq!(values_at(&ps, 0.5, dt), [3.0, 0.0, 3.0]);
        let e = validate_all(&[p("ankle:sine:1:0:1:60")], dt, 60.0).unwrap_err();
        assert!(
            e.to_string().contains("perturbation[0].frequency_hz"),
            "{e}"
        );
        let e = validate_all(&[p("ankle:pulse:1:0:0.001")], dt, 60.0).unwrap_err();
        assert!(e.to_string().contains("perturbation[0].duration_s"), "{e}");
    }
}
