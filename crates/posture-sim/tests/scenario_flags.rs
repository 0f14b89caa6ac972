//! Settings that were silently ignored or refused for the wrong reason (issue 32, class 10):
//! a TOML section given as an array, the LQG's estimator and activation, and the NQR's
//! look-ahead checks applied to the other controllers.

use posture_sim::{ControllerKind, EstimatorKind, Overrides, Scenario};

fn refused(text: &str) -> String {
    let e = Scenario::from_toml_str(text).expect_err(text);
    assert!(e.is_bad_input(), "{text}: {e}");
    e.to_string()
}

#[test]
fn every_section_of_the_toml_must_be_a_table() {
    // serde reads a struct from a sequence by position: each of these used to be accepted.
    for (text, name) in [
        ("timing = [0.02, 3.0]", "timing"),
        ("delays = [0.1, 0.1]", "delays"),
        ("noise = [0.01, \"state\", 0.0, 0.1]", "noise"),
        ("plant = [\"linear\", \"ignore\"]", "plant"),
        (
            "[controller]\nkind = \"lqr\"\nriccati = [1e-9, 100]",
            "controller.riccati",
        ),
        (
            "[controller.nqr]\nnewton = [1e-6, 10, false]",
            "controller.nqr.newton",
        ),
    ] {
        let e = refused(text);
        assert!(
            e.contains(&format!("invalid {name} = [")) && e.contains("a table"),
            "{text}: {e}"
        );
    }
    // An element of [[perturbation]] given as an array.
    let e = refused("perturbation = [[\"pulse\", \"ankle\", 30.0, 1.0, 0.2]]");
    assert!(
        e.contains("perturbation[0]") && e.contains("a table"),
        "{e}"
    );
    // The table forms still read.
    let s = Scenario::from_toml_str("[timing]\ndt_s = 0.02\nduration_s = 3.0").unwrap();
    assert_eq!((s.timing.dt_s, s.timing.duration_s), (0.02, 3.0));
    // Arrays that are arrays, and a body given by name, are unchanged.
    let s = Scenario::from_toml_str("initial_state = [0.01, 0, 0, 0]\nbody = \"li2012\"").unwrap();
    assert_eq!(s.initial_state[0], 0.01);
}

#[test]
fn the_lqg_runs_its_own_observer_so_estimator_exact_is_refused() {
    let e = refused("estimator = \"exact\"\n[controller]\nkind = \"lqg\"");
    assert!(
        e.contains("invalid estimator = exact") && e.contains("kalman with the lqg"),
        "{e}"
    );
    let o = Overrides {
        controller: Some(ControllerKind::Lqg),
        estimator: Some(EstimatorKind::Exact),
        ..Default::default()
    };
    let e = o.applied_to(Scenario::default()).unwrap_err();
    assert!(
        e.is_bad_input() && e.to_string().contains("estimator"),
        "{e}"
    );
    // The LQR still takes it (without activation).
    let o = Overrides {
        controller: Some(ControllerKind::Lqr),
        activation: Some(false),
        estimator: Some(EstimatorKind::Exact),
        ..Default::default()
    };
    o.applied_to(Scenario::default()).unwrap();
}

#[test]
fn the_lqg_always_has_activation_so_false_is_refused_as_true_is_for_the_nqr() {
    let o = Overrides {
        controller: Some(ControllerKind::Lqg),
        activation: Some(false),
        ..Default::default()
    };
    let e = o.applied_to(Scenario::default()).unwrap_err().to_string();
    assert!(
        e.contains("invalid controller.activation = false") && e.contains("true with the lqg"),
        "{e}"
    );
    let e = refused("[controller]\nkind = \"lqg\"\nactivation = false");
    assert!(e.contains("controller.activation"), "{e}");
    // Choosing the LQG (from any scenario, or in a TOML without `activation`) has it on.
    for base in [Scenario::named("li2012").unwrap(), Scenario::default()] {
        let o = Overrides {
            controller: Some(ControllerKind::Lqg),
            ..Default::default()
        };
        assert!(o.applied_to(base).unwrap().controller.activation);
    }
    let s = Scenario::from_toml_str("[controller]\nkind = \"lqg\"").unwrap();
    assert!(s.controller.activation);
    let m = Scenario::named("mihelj2003").unwrap();
    assert!(m.controller.activation);
    // What a scenario writes reads back.
    assert_eq!(Scenario::from_toml_str(&m.to_toml_string()).unwrap(), m);
}

#[test]
fn the_look_ahead_checks_apply_to_the_nqr_only() {
    // dt 0.03 does not divide the 4 s look-ahead; dt 0.0001 makes it 40000 steps. Neither
    // matters to the LQR or the LQG, which have no look-ahead.
    for kind in [ControllerKind::Lqr, ControllerKind::Lqg] {
        for (dt, delay, duration) in [(0.03, 0.09, 1.0), (0.0001, 0.1, 0.1)] {
            let o = Overrides {
                controller: Some(kind),
                dt: Some(dt),
                delay: Some(delay),
                duration: Some(duration),
                ..Default::default()
            };
            o.applied_to(Scenario::default())
                .unwrap_or_else(|e| panic!("{kind:?} dt {dt}: {e}"));
        }
    }
    for (dt, delay) in [(0.03, 0.09), (0.0001, 0.1)] {
        let o = Overrides {
            controller: Some(ControllerKind::Nqr),
            dt: Some(dt),
            delay: Some(delay),
            duration: Some(0.1),
            ..Default::default()
        };
        let e = o.applied_to(Scenario::default()).unwrap_err().to_string();
        assert!(e.contains("controller.horizon_s"), "{e}");
    }
}
