//! Behaviour regression: for the same flags and seed, `simulate --json` gives the same metrics
//! to the last bit as before the workspace was restructured (issue 10). The expected values in
//! `golden/regression/cases.json` were recorded with the tool at commit 77dab8c; they cover
//! LQR and NQR, Kalman and exact estimators, linear and nonlinear plants, dt 0.01/0.02/0.1,
//! separate sensory and motor delays, sensor noise and a diverging run. (The torque-noise case
//! was dropped when torque noise became band-limited, issue 11: a deliberate change of meaning.)
//!
//! Since the base of support is checked on the linear plant too (issue 11), the linear cases
//! run with `--base-of-support ignore`, as the tool ran them then. For the one case that falls
//! (diverges) only the fall and the step count are compared: the metrics of a fallen run now
//! exclude the sample of the fall, by design.
//!
//! The SDF's two-region fit (`sdf`) is not compared: its procedure changed by design (issue 14)
//! from a free-breakpoint fit to the classic fixed Collins & De Luca regions, because the free
//! breakpoint wandered to long lags on real recordings. The SDF curve it fits is computed as
//! before and is covered by the sway metrics here; the new fit has its own tests.
//!
//! Only the keys recorded then are compared (later versions may add keys); numbers must be
//! identical (`serde_json` writes the shortest representation that round-trips, so equal text
//! is equal bits).

mod common;

use std::process::Command;

use serde_json::Value;

use common::bin;

/// Keys whose meaning changed by design since the recording (see the module doc).
const CHANGED_BY_DESIGN: &[&str] = &["sdf"];

/// Every key of `expected` is in `actual` with the identical value (recursively), except
/// [`CHANGED_BY_DESIGN`].
fn assert_subset(path: &str, expected: &Value, actual: &Value) {
    match (expected, actual) {
        (Value::Object(e), Value::Object(a)) => {
            for (k, v) in e {
                if CHANGED_BY_DESIGN.contains(&k.as_str()) {
                    continue;
                }
                let sub = format!("{path}.{k}");
                let got = a.get(k).unwrap_or_else(|| panic!("{sub}: missing"));
                assert_subset(&sub, v, got);
            }
        }
        _ => assert_eq!(expected, actual, "{path} differs"),
    }
}

#[test]
fn simulate_json_metrics_are_bit_identical_to_the_recorded_ones() {
    let text = include_str!("golden/regression/cases.json");
    let cases: serde_json::Map<String, Value> = serde_json::from_str(text).unwrap();
    assert!(cases.len() >= 8);
    for (name, case) in &cases {
        let flags: Vec<String> = case["flags"]
            .as_array()
            .unwrap()
            .iter()
            .map(|f| f.as_str().unwrap().to_string())
            .collect();
        // The cases were recorded before the default young adult was fitted (LQR, torque
        // noise); they leave the controller weights and the noise input at the values the
        // li2012 scenario still has (NQR settings, q = 10, white state noise), and check the
        // base of support unless they say otherwise, as the default then did.
        let mut pinned = vec!["--scenario".to_string(), "li2012".to_string()];
        if !flags.iter().any(|f| f == "--base-of-support") {
            pinned.extend(["--base-of-support".to_string(), "check".to_string()]);
        }
        let out = Command::new(bin())
            .arg("simulate")
            .args(&pinned)
            .args(&flags)
            .arg("--json")
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "{name}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        let got: Value = serde_json::from_slice(&out.stdout).unwrap();
        assert_subset(name, &case["expected"], &got);
    }
}
