//! Every setting of the library's table (`posture_sim::settings`) walked once: the default
//! `posture-cli simulate --help` states, the one `simulate --json` runs with and the one of
//! `Scenario::default()` are the same value (Python's `Scenario()` getters are checked against
//! the same table by `crates/posture-py/tests/test_settings.py`). The scenario flags of
//! `perturb`, `fit` and `poles` are the same flags with the same help.

mod common;

use common::{bin, run};
use posture_sim::settings::{Setting, Value, DELAY, SETTINGS};
use posture_sim::Scenario;

fn stdout(args: &[&str]) -> String {
    let o = run(args);
    assert!(o.status.success(), "{args:?}: {}", common::stderr(&o));
    String::from_utf8(o.stdout).unwrap()
}

/// The help text of `flag` in a `--help` page (the lines after its own, to the blank line).
fn help_of(page: &str, flag: &str) -> Option<String> {
    let mut lines = page.lines();
    lines.find(|l| {
        let t = l.trim_start();
        t == flag || t.starts_with(&format!("{flag} "))
    })?;
    Some(
        lines
            .take_while(|l| !l.trim().is_empty())
            .map(str::trim)
            .collect::<Vec<_>>()
            .join(" "),
    )
}

/// The `[default: X]` of a flag's help.
fn stated_default(page: &str, flag: &str) -> String {
    let h = help_of(page, flag).unwrap_or_else(|| panic!("{flag} not in the help"));
    let (_, rest) = h
        .rsplit_once("[default: ")
        .unwrap_or_else(|| panic!("{flag}: no default in {h:?}"));
    rest.trim_end_matches(']').to_string()
}

/// How the CLI writes a value.
fn on_the_command_line(v: Value) -> String {
    match v {
        Value::Bool(true) => "on".into(),
        Value::Bool(false) => "off".into(),
        v => v.to_string(),
    }
}

fn as_json(v: Value) -> serde_json::Value {
    match v {
        Value::Real(x) => serde_json::json!(x),
        Value::Int(n) => serde_json::json!(n),
        Value::Bool(b) => serde_json::json!(b),
        Value::Name(n) => serde_json::json!(n),
    }
}

fn flags() -> Vec<&'static Setting> {
    std::iter::once(&DELAY)
        .chain(SETTINGS.iter().copied())
        .collect()
}

#[test]
fn help_json_and_the_library_agree_on_every_default() {
    assert!(bin().exists());
    let help = stdout(&["simulate", "--help"]);
    let json: serde_json::Value = serde_json::from_str(&stdout(&["simulate", "--json"])).unwrap();
    let sc = &json["scenario"];
    let default = Scenario::default();
    assert_eq!(serde_json::to_value(&default).unwrap(), *sc);
    for st in flags() {
        let v = st.get(&default);
        assert_eq!(v, st.default_value(), "{}", st.name);
        assert_eq!(
            stated_default(&help, &st.flag()),
            on_the_command_line(v),
            "{}: --help against Scenario::default()",
            st.name
        );
        if std::ptr::eq(st, &DELAY) {
            for k in ["sensory_s", "motor_s"] {
                assert_eq!(sc["delays"][k], as_json(v), "delay");
            }
            continue;
        }
        let at = st.key.split('.').fold(sc, |j, k| &j[k]);
        assert_eq!(
            *at,
            as_json(v),
            "{}: --json against Scenario::default()",
            st.name
        );
    }
    // The body is not a table setting; its help states the default scenario's too.
    assert!(
        stated_default(&help, "--body").starts_with(&format!("{};", default.body.name)),
        "{:?}",
        help_of(&help, "--body")
    );
}

/// The defaults of the named scenarios are no flag's default: the help says whose it is.
#[test]
fn the_help_says_whose_defaults_they_are() {
    let help = stdout(&["simulate", "--help"]);
    assert!(help_of(&help, "--scenario <NAME|FILE.toml>")
        .unwrap()
        .contains("a flag's `[default: X]` is the default scenario's"));
    // The case of issue 27: each of these was stated wrong.
    for (flag, want) in [
        ("--noise", "0.002"),
        ("--noise-tau", "2"),
        ("--q", "0.02"),
        ("--activation-tau", "0.4"),
    ] {
        assert_eq!(stated_default(&help, flag), want, "{flag}");
    }
}

#[test]
fn the_commands_that_take_a_scenario_have_the_same_flags() {
    let simulate = stdout(&["simulate", "--help"]);
    for cmd in ["perturb", "fit", "poles"] {
        let page = stdout(&[cmd, "--help"]);
        for st in flags() {
            if cmd == "perturb" && st.name == "duration" {
                assert!(help_of(&page, "--run-duration <S>").is_some());
                continue;
            }
            assert_eq!(
                help_of(&page, &st.flag()),
                help_of(&simulate, &st.flag()),
                "{cmd} {}",
                st.flag()
            );
        }
    }
}

/// A choice takes the library enum's names, and only those.
#[test]
fn a_choice_flag_takes_the_names_of_its_setting() {
    for st in SETTINGS {
        if let posture_sim::settings::Kind::Choice(c) = st.kind {
            for name in c.names() {
                let o = run(&["poles", &st.flag(), name, "--json"]);
                // `poles` designs without simulating; a choice it cannot design for is an
                // error naming a setting, never a parse error.
                let e = common::stderr(&o);
                assert!(!e.contains("invalid value"), "{} {name}: {e}", st.flag());
            }
            let o = run(&["simulate", &st.flag(), "nonsense"]);
            assert_eq!(o.status.code(), Some(2), "{}", st.flag());
            let e = common::stderr(&o);
            for name in c.names() {
                assert!(e.contains(name), "{}: {e}", st.flag());
            }
        }
    }
}
