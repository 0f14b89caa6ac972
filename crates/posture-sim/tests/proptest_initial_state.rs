//! Property tests of the `--initial-state` parser (`posture_sim::limits::parse_state`): never
//! panics; accepts exactly four finite numbers and returns them exactly.
//!
//! `PROPTEST_CASES=100000 cargo test --release -p posture-sim --test proptest_initial_state`
//! for a long run.

mod support;

use posture_sim::limits::parse_state;
use proptest::prelude::*;

proptest! {
    #![proptest_config(support::config())]

    #[test]
    fn any_text_never_panics(text in any::<String>()) {
        if let Ok(x) = parse_state("--initial-state", &text) {
            prop_assert!(x.iter().all(|v| v.is_finite()));
            prop_assert_eq!(text.split(',').count(), 4);
        }
    }

    #[test]
    fn numberish_text_never_panics(text in "[-+0-9.eEinfaINFA, ]{0,40}") {
        match parse_state("--initial-state", &text) {
            Ok(x) => prop_assert!(x.iter().all(|v| v.is_finite())),
            Err(e) => prop_assert!(e.is_bad_input() && e.to_string().contains("--initial-state")),
        }
    }

    #[test]
    fn four_finite_numbers_round_trip(x in prop::array::uniform4(any::<f64>().prop_filter("finite", |v| v.is_finite()))) {
        let text = format!("{:?},{:?}, {:?} ,{:?}", x[0], x[1], x[2], x[3]);
        prop_assert_eq!(parse_state("--initial-state", &text).unwrap(), x);
    }
}
