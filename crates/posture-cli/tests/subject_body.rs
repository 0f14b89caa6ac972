//! `--height M --mass KG` (a body of Winter's anthropometry scaled to a subject, as `fit` has
//! always taken it) on every command that takes a body: the body is the library's
//! `Body::from_height_mass`, the same as a body file naming the scaled values would give.

mod common;

use std::process::Command;

use common::{bin, success_json};

#[test]
fn simulate_and_linearize_take_a_subjects_height_and_mass() {
    let lin = success_json(
        &Command::new(bin())
            .args(["linearize", "--height", "1.8", "--mass", "80", "--json"])
            .output()
            .unwrap(),
    );
    assert_eq!(lin["body"]["height"], 1.8);
    // Winter's segment fractions add up to the whole body.
    let total = lin["total_mass_kg"].as_f64().unwrap();
    assert!((total - 80.0).abs() < 1e-9, "total mass {total}");
    let expected =
        serde_json::to_value(posture_model::Body::from_height_mass(1.8, 80.0).unwrap()).unwrap();
    assert_eq!(lin["body"], expected);

    let run = success_json(
        &Command::new(bin())
            .args(["simulate", "--height", "1.8", "--mass", "80"])
            .args(["--duration", "5", "--json"])
            .output()
            .unwrap(),
    );
    assert_eq!(run["scenario"]["body"], expected);
    // The rest of the scenario is the default's: only the body changed.
    let default = success_json(
        &Command::new(bin())
            .args(["simulate", "--duration", "5", "--json"])
            .output()
            .unwrap(),
    );
    let (mut a, mut b) = (run["scenario"].clone(), default["scenario"].clone());
    a.as_object_mut().unwrap().remove("body");
    b.as_object_mut().unwrap().remove("body");
    assert_eq!(a, b);
    assert_ne!(
        run["metrics"], default["metrics"],
        "a different body sways differently"
    );
}
