//! Property tests of the body TOML parser (`Body::from_toml_str`, also reached through a
//! scenario's `[body]`): never panics; a body it accepts is physically meaningful, so its
//! linearization, poles and discretization are finite (no iterative routine ever sees a
//! non-finite matrix); what it refuses is bad input.
//!
//! `PROPTEST_CASES=100000 cargo test --release -p posture-sim --test proptest_body` for a
//! long run.

mod support;

use posture_model::{Body, DiscreteModel, LinearModel};
use proptest::prelude::*;

fn check(text: &str) {
    match Body::from_toml_str(text) {
        Ok(b) => {
            b.validate().expect("a parsed body validates");
            let lin = LinearModel::linearize(&b).unwrap_or_else(|e| panic!("{text:?}: {e}"));
            assert!(lin
                .poles()
                .iter()
                .all(|p| p.re.is_finite() && p.im.is_finite()));
            DiscreteModel::dimensionless(&b, 0.01).unwrap_or_else(|e| panic!("{text:?}: {e}"));
        }
        Err(e) => {
            assert!(e.is_bad_input(), "{text:?}: {e}");
        }
    }
}

/// Segment fields with values from tiny to absurd.
fn field_line() -> impl Strategy<Value = String> {
    let sections = prop::sample::select(vec!["leg", "trunk", "foot", "limits"]);
    let keys = prop::sample::select(support::KEYS.to_vec());
    let value = prop_oneof![
        prop::sample::select(support::VALUES.to_vec()).prop_map(str::to_string),
        (-1e3..1e3f64).prop_map(|v| format!("{v:?}")),
        any::<f64>().prop_map(|v| format!("{v:?}")),
    ];
    (sections, keys, value).prop_map(|(s, k, v)| format!("{s}.{k} = {v}"))
}

proptest! {
    #![proptest_config(support::config())]

    #[test]
    fn tomlish_text_never_panics(text in support::tomlish(10)) {
        check(&text);
    }

    #[test]
    fn any_field_values_never_panic(
        preset in prop::sample::select(vec!["li2012", "winter", "mihelj2003"]),
        lines in prop::collection::vec(field_line(), 0..6),
    ) {
        check(&format!("preset = \"{preset}\"\n{}", lines.join("\n")));
    }

    #[test]
    fn edited_presets_never_panic(edits in support::edits(6)) {
        check(&support::apply_text(&Body::winter().to_toml_string(), &edits));
    }
}

#[test]
fn the_examples_of_the_issue_are_errors() {
    for text in [
        "[trunk]\nmass = 1e300",
        "[trunk]\nmass = 1e-300",
        "height = 1e308",
        "gravity = 1e308",
        "[leg]\ninertia = 1e308",
        "[foot]\ntoe_x = 1e300",
    ] {
        let e = Body::from_toml_str(text).unwrap_err();
        assert!(e.is_bad_input(), "{text}: {e}");
        assert!(!e.to_string().contains("0000000000"), "{text}: {e}");
    }
}
