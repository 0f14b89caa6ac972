//! The reproduction study as a whole: every claim the issue names is present with a verdict,
//! and the claims set beside the bundled recordings are judged from them.

mod common;

use common::{bds_dir, bds_trials};
use posture::study::reproduce::{
    reproduce, PaperSelection, RecordedSubject, ReproSettings, Verdict, CLAIM_IDS,
};

/// Subject 1's and subject 12's eyes-open, firm-surface trials.
fn subjects() -> Vec<RecordedSubject> {
    let dir = bds_dir();
    let load = |names: &[&str]| bds_trials(&dir, names);
    vec![
        RecordedSubject {
            label: "BDS subject 1".into(),
            height_m: Some(1.575),
            mass_kg: Some(54.2),
            trials: load(&["BDS00001.txt", "BDS00002.txt", "BDS00003.txt"]),
        },
        RecordedSubject {
            label: "BDS subject 12".into(),
            height_m: Some(1.815),
            mass_kg: Some(67.8),
            trials: load(&["BDS00139.txt", "BDS00140.txt", "BDS00141.txt"]),
        },
    ]
}

#[test]
fn claims_beside_the_recordings() {
    let settings = ReproSettings {
        paper: PaperSelection::All,
        quick: true,
        claims: vec!["realdata.default_scenario".into(), "li2012.fig9_fit".into()],
        ..ReproSettings::default()
    };
    let r = reproduce(&settings, &subjects(), &|_, _| {}, None).expect("study runs");
    assert_eq!(r.claims.len(), 2);
    for c in &r.claims {
        eprintln!("{}: {} | {}", c.id, c.verdict.name(), c.why);
        for k in &c.conditions {
            eprintln!("  {} -> {} | {}", k.label, k.verdict.name(), k.why);
            for ch in &k.checks {
                eprintln!(
                    "     {} paper {:?} ours {:?} {:?} {}",
                    ch.label,
                    ch.paper_value,
                    ch.ours.map(|e| (e.mean, e.ci95_low, e.ci95_high)),
                    ch.outcome,
                    ch.note
                );
            }
        }
        assert_ne!(c.verdict, Verdict::NotTestable, "{}: {}", c.id, c.why);
        assert!(!c.figures.is_empty());
    }
    let real = &r
        .claims
        .iter()
        .find(|c| c.id == "realdata.default_scenario")
        .unwrap();
    // Pooled, subject 1, subject 12.
    assert_eq!(real.conditions.len(), 3);
    // The recordings have no joint angles: those checks are not testable, with ours reported.
    let joint = real.conditions[0]
        .checks
        .iter()
        .find(|c| c.label.starts_with("ankle angle SD"))
        .unwrap();
    assert!(joint.ours.is_some() && joint.paper_value.is_none());
}

#[test]
fn every_claim_of_the_issue_is_present() {
    let settings = ReproSettings {
        quick: true,
        seeds: Some(2),
        fit_budget: Some(4),
        ..ReproSettings::default()
    };
    let r = reproduce(&settings, &subjects(), &|_, _| {}, None).expect("study runs");
    let ids: Vec<&str> = r.claims.iter().map(|c| c.id.as_str()).collect();
    assert_eq!(ids, CLAIM_IDS.to_vec());
    for c in &r.claims {
        assert!(!c.conditions.is_empty(), "{}", c.id);
        assert!(!c.why.is_empty(), "{}", c.id);
        for f in &c.figures {
            let fig = r
                .figures
                .iter()
                .find(|g| &g.name == f)
                .expect("figure data");
            assert!(!fig.panels.is_empty(), "{f}");
        }
    }
}
