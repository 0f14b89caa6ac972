//! Property tests of the scenario TOML parser (`Scenario::from_toml_str`): on any text it
//! returns, never panics; what it accepts is valid and round-trips through TOML; what it
//! refuses is bad input (exit code 2, Python `ValueError`) with a message.
//!
//! `PROPTEST_CASES=100000 cargo test --release -p posture-sim --test proptest_scenario` for a
//! long run (the default is `support::CI_CASES` per property).

mod support;

use posture_sim::Scenario;
use proptest::prelude::*;

fn check(text: &str) {
    match Scenario::from_toml_str(text) {
        Ok(s) => {
            s.validate().expect("a parsed scenario validates");
            let again = Scenario::from_toml_str(&s.to_toml_string())
                .unwrap_or_else(|e| panic!("round trip of {text:?}: {e}"));
            assert_eq!(again, s, "round trip of {text:?}");
        }
        Err(e) => {
            assert!(e.is_bad_input(), "{text:?}: {e}");
            assert!(!e.to_string().is_empty());
        }
    }
}

fn valid_texts() -> Vec<String> {
    vec![
        Scenario::default().to_toml_string(),
        Scenario::named("li2012").unwrap().to_toml_string(),
        "seed = 3\ninitial_state = [0.01, 0, 0, 0]\nbody = \"winter\"\n[timing]\ndt_s = 0.02\nduration_s = 5\n[delays]\nsensory_s = 0.04\n[controller]\nkind = \"lqr\"\n".to_string(),
    ]
}

proptest! {
    #![proptest_config(support::config())]

    #[test]
    fn tomlish_text_never_panics(text in support::tomlish(14)) {
        check(&text);
    }

    #[test]
    fn edited_valid_scenarios_never_panic(which in 0usize..3, edits in support::edits(6)) {
        let base = &valid_texts()[which];
        check(&support::apply_text(base, &edits));
    }

    #[test]
    fn valid_scenarios_with_one_line_added_never_panic(
        which in 0usize..3,
        line in support::line(),
        at in 0.0..1.0f64,
    ) {
        let base = &valid_texts()[which];
        let lines: Vec<&str> = base.lines().collect();
        let i = ((at * lines.len() as f64) as usize).min(lines.len());
        let mut v: Vec<String> = lines.iter().map(|s| s.to_string()).collect();
        v.insert(i, line);
        check(&v.join("\n"));
    }
}

#[test]
fn the_examples_of_the_issue_are_errors() {
    for text in [
        "initial_state = [0.1, 0.2, 0.3, 0.4, \"junk\", {a=1}]",
        "initial_state = [0.1, 0.2, 0.3, 0.4, 0.5]",
        "initial_state = [0.1, 0.2, 0.3]",
        "initial_state = [0.1, 0.2, 0.3, \"x\"]",
        "body = 5",
        "[body]\ntrunk = { mass = 1e300 }",
        "[controller]\nq = 1e308",
        "[controller]\nr2 = 1e308",
        "[noise]\nsensor_sigma = 1e308",
        "[timing]\ndt_s = 1e-300",
        "[timing]\nduration_s = 0.001",
        "[delays]\nsensory_s = 1e7",
        "[controller]\nhorizon_s = 1e6",
    ] {
        let e = Scenario::from_toml_str(text).unwrap_err();
        assert!(e.is_bad_input(), "{text}: {e}");
        let m = e.to_string();
        assert!(m.len() < 400, "{text}: a long message: {m}");
        assert!(
            !m.contains("00000000000000000000"),
            "{text}: unreadable number: {m}"
        );
    }
    assert_eq!(
        Scenario::from_toml_str("initial_state = [0.1, 0, 0, 0]")
            .unwrap()
            .initial_state,
        [0.1, 0.0, 0.0, 0.0]
    );
}
