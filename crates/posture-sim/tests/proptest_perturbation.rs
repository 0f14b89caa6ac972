//! Property tests of the `--perturb CHANNEL:KIND:MAGNITUDE:START_S:DURATION_S[:FREQ_HZ]`
//! parser (`Perturbation::from_str`): never panics, every error is bad input naming
//! `perturb`, an accepted spec is valid, and valid specs round-trip exactly.
//!
//! `PROPTEST_CASES=100000 cargo test --release -p posture-sim --test proptest_perturbation`
//! for a long run.

use posture_sim::{Perturbation, PerturbationChannel, PerturbationKind};
use proptest::prelude::*;

fn check(text: &str) -> Result<(), TestCaseError> {
    match text.parse::<Perturbation>() {
        Ok(p) => {
            prop_assert!(p.validate("perturb").is_ok(), "{text:?} -> {p:?}");
            prop_assert!(p.magnitude.is_finite() && p.start_s >= 0.0 && p.duration_s > 0.0);
        }
        Err(e) => {
            prop_assert!(e.is_bad_input(), "{text:?}: {e}");
            prop_assert!(e.to_string().contains("perturb"), "{text:?}: {e}");
        }
    }
    Ok(())
}

proptest! {
    #[test]
    fn any_text_never_panics(text in any::<String>()) {
        check(&text)?;
    }

    #[test]
    fn spec_like_text_never_panics(
        text in "(ankle|hip|platform|x|)(:(pulse|step|ramp|sine|y|))?(:[-+0-9.eEinfaNI]{0,8}){0,5}"
    ) {
        check(&text)?;
    }

    #[test]
    fn valid_specs_round_trip(
        ch in 0usize..3,
        kind in 0usize..4,
        magnitude in -1e3f64..1e3,
        start in 0.0f64..100.0,
        duration in 1e-3f64..100.0,
        freq in 1e-3f64..10.0,
    ) {
        let channel = [PerturbationChannel::Ankle, PerturbationChannel::Hip, PerturbationChannel::Platform][ch];
        let kind = [PerturbationKind::Pulse, PerturbationKind::Step, PerturbationKind::Ramp, PerturbationKind::Sine][kind];
        let sine = kind == PerturbationKind::Sine;
        let mut text = format!("{}:{}:{magnitude:?}:{start:?}:{duration:?}", channel.name(), kind.name());
        if sine {
            text.push_str(&format!(":{freq:?}"));
        }
        let p: Perturbation = text.parse().unwrap();
        prop_assert_eq!(p, Perturbation {
            kind,
            channel,
            magnitude,
            start_s: start,
            duration_s: duration,
            frequency_hz: sine.then_some(freq),
        });
    }
}
