//! The `mihelj2003` claims of `posture-cli reproduce` (issue 15): every claim is present with
//! the verdict its numbers give, a changed threshold changes a verdict, and every claim's
//! figures are in the report with data.
//!
//! The numbers are printed (`cargo test --release -p posture-sim --test reproduce_mihelj --
//! --nocapture`); the full study's timing is an ignored test (`-- --ignored --nocapture`).

use std::sync::OnceLock;

use posture_study::reproduce::{
    reproduce, verdict::verdict_of, Claim, Outcome, PaperSelection, ReproReport, ReproSettings,
    Thresholds, Verdict,
};

const IDS: [&str; 4] = [
    "mihelj2003.open_loop_poles",
    "mihelj2003.only_pendulum_poles_move",
    "mihelj2003.command_leads_torque_100ms",
    "mihelj2003.ankle_then_hip_strategy",
];

/// Wall time the quick mihelj2003 study must stay under on the 2-core machine, s (the issue's
/// quick report has 3 minutes for both papers; this part is asked to take well under 30 s).
const QUICK_WALL_S: f64 = 30.0;

fn settings(thresholds: Thresholds) -> ReproSettings {
    ReproSettings {
        paper: PaperSelection::Mihelj2003,
        quick: true,
        thresholds,
        ..ReproSettings::default()
    }
}

fn run(thresholds: Thresholds) -> ReproReport {
    reproduce(&settings(thresholds), &[], &|_, _| {}, None).unwrap()
}

fn quick() -> &'static ReproReport {
    static R: OnceLock<ReproReport> = OnceLock::new();
    R.get_or_init(|| run(Thresholds::default()))
}

fn claim<'a>(r: &'a ReproReport, id: &str) -> &'a Claim {
    r.claims
        .iter()
        .find(|c| c.id == id)
        .unwrap_or_else(|| panic!("claim {id} missing"))
}

fn print(r: &ReproReport) {
    for c in &r.claims {
        println!("{} -> {}: {}", c.id, c.verdict.name(), c.why);
        for cond in &c.conditions {
            println!("  [{}] {}: {}", cond.verdict.name(), cond.label, cond.why);
            for k in &cond.checks {
                println!(
                    "    {:?} {} {} ours {:?} {}",
                    k.outcome, k.label, k.rule, k.ours, k.note
                );
            }
        }
    }
    println!("runs {}, wall {:.2} s", r.runs, r.wall_s);
}

#[test]
fn every_claim_is_present_with_the_verdict_of_its_numbers() {
    let r = quick();
    print(r);
    assert!(!r.interrupted);
    assert!(
        r.wall_s < QUICK_WALL_S,
        "quick mihelj2003 took {} s",
        r.wall_s
    );
    let ids: Vec<&str> = r.claims.iter().map(|c| c.id.as_str()).collect();
    assert_eq!(ids, IDS);
    for c in &r.claims {
        assert_eq!(c.paper, "mihelj2003");
        assert!(!c.statement.is_empty() && !c.why.is_empty());
        assert!(!c.conditions.is_empty());
        for cond in &c.conditions {
            assert_eq!(cond.verdict, verdict_of(&cond.checks), "{}", cond.label);
        }
        assert_eq!(
            c.verdict,
            Verdict::combine(c.conditions.iter().map(|x| x.verdict))
        );
        assert_eq!(c.ours, c.conditions[0].ours);
    }

    // Open-loop poles: the delay and activation poles are those of the paper's 0.1 s delay
    // and time constant; the pendulum's numbers are not printed; two are unstable.
    let ol = claim(r, IDS[0]);
    assert_eq!(ol.verdict, Verdict::Reproduced);
    for cond in &ol.conditions {
        let pend = cond
            .checks
            .iter()
            .find(|k| k.label.starts_with("pendulum poles, 1/s"))
            .unwrap();
        assert_eq!(pend.outcome, Outcome::NotTestable);
        assert!(cond.ours.unwrap().mean < 1e-5, "{:?}", cond.ours);
    }

    // Only the pendulum poles move: the Pade poles stay under both designs, one activation
    // pole moves under the regulator, both under the observer.
    let mv = claim(r, IDS[1]);
    assert_eq!(mv.conditions.len(), 4);
    for cond in &mv.conditions {
        assert_eq!(cond.verdict, Verdict::Partly, "{}", cond.why);
        let out = |part: &str, block: &str| -> Vec<Outcome> {
            cond.checks
                .iter()
                .filter(|k| k.label.starts_with(&format!("{part}: {block}")))
                .map(|k| k.outcome)
                .collect()
        };
        assert_eq!(out("regulator", "Padé"), vec![Outcome::Pass; 8]);
        assert_eq!(out("observer", "Padé"), vec![Outcome::Pass; 8]);
        let mut reg = out("regulator", "activation");
        reg.sort_by_key(|o| *o as u8);
        assert_eq!(reg, vec![Outcome::Pass, Outcome::Fail]);
        assert_eq!(out("observer", "activation"), vec![Outcome::Fail; 2]);
    }
    assert_eq!(mv.verdict, Verdict::Partly);

    // The command leads the torque by more than 0.1 s where the LQG stands (the paper's
    // condition stands); every seed of the winter body at a 0.2 s loop with the Pade order 4
    // falls, and that condition is not testable.
    let lead = claim(r, IDS[2]);
    let paper = &lead.conditions[0];
    assert_eq!(paper.verdict, Verdict::Reproduced, "{}", paper.why);
    let e = paper.ours.unwrap();
    assert_eq!(e.n, 3);
    assert!(e.ci95_low > 0.1 && e.ci95_high < 0.3, "{e:?}");
    let winter4 = lead
        .conditions
        .iter()
        .find(|c| {
            c.body == "winter" && c.label.contains("200 ms loop") && !c.label.contains("Padé")
        })
        .unwrap();
    assert_eq!(winter4.verdict, Verdict::NotTestable, "{}", winter4.why);

    // Strategy: no switch; the LQG is hip-dominated at every size.
    let st = claim(r, IDS[3]);
    let lqg = &st.conditions[0];
    let growth = lqg.checks[0].ours.unwrap().mean;
    assert!(growth < 1.5, "{growth}");
    assert_eq!(lqg.checks[0].outcome, Outcome::Fail);
    assert_eq!(
        lqg.checks[1].outcome,
        Outcome::Fail,
        "smallest pulse is hip-dominated"
    );
    assert_ne!(st.verdict, Verdict::Reproduced);
}

#[test]
fn changing_a_threshold_changes_the_verdict() {
    let base = quick();
    let strict = run(Thresholds {
        pole_rel_tol: 1e-12,
        lead_min_s: 1.0,
        pole_move_tol: 10.0,
        ..Thresholds::default()
    });
    print(&strict);
    // The pole values are printed to six decimals: a relative tolerance of 1e-12 fails them.
    assert_eq!(claim(base, IDS[0]).verdict, Verdict::Reproduced);
    assert_eq!(claim(&strict, IDS[0]).verdict, Verdict::Partly);
    // A lead of at least 1 s is not what the LQG gives.
    assert_eq!(
        claim(base, IDS[2]).conditions[0].verdict,
        Verdict::Reproduced
    );
    assert_eq!(
        claim(&strict, IDS[2]).conditions[0].verdict,
        Verdict::NotReproduced
    );
    // With "moved" meaning more than 10 times the pole's magnitude, nothing moves (the observer
    // moves an activation pole by 6.5 times its magnitude at most).
    assert_eq!(claim(base, IDS[1]).verdict, Verdict::Partly);
    assert_eq!(claim(&strict, IDS[1]).verdict, Verdict::Reproduced);
}

#[test]
fn every_claims_figures_are_in_the_report_with_data() {
    let r = quick();
    for c in &r.claims {
        assert!(!c.figures.is_empty(), "{}", c.id);
        for name in &c.figures {
            assert!(name.starts_with("mihelj2003_"), "{name}");
            assert!(
                name.chars()
                    .all(|ch| ch.is_ascii_alphanumeric() || ch == '_'),
                "{name}"
            );
            let f = r
                .figures
                .iter()
                .find(|f| &f.name == name)
                .unwrap_or_else(|| panic!("figure {name} of {} missing", c.id));
            assert!(!f.panels.is_empty(), "{name}");
            assert!(f.columns >= 1);
            for p in &f.panels {
                assert!(
                    p.series
                        .iter()
                        .any(|s| !s.x.is_empty() && s.x.len() == s.y.len()),
                    "{name}: panel {} has no data",
                    p.title
                );
                for s in &p.series {
                    assert_eq!(s.x.len(), s.y.len(), "{name}: {}", s.label);
                    if p.y_log {
                        assert!(s.y.iter().all(|y| *y > 0.0), "{name}: {}", s.label);
                    }
                    if p.x_log {
                        assert!(s.x.iter().all(|x| *x > 0.0), "{name}: {}", s.label);
                    }
                }
            }
        }
    }
    let mut names: Vec<&str> = r.figures.iter().map(|f| f.name.as_str()).collect();
    names.sort_unstable();
    names.dedup();
    assert_eq!(names.len(), r.figures.len(), "figure names are unique");
}
