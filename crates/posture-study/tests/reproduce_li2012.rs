//! The first paper's reproduction claims (quick study, no recordings).

use posture_study::reproduce::{
    reproduce, PaperSelection, ReproReport, ReproSettings, Verdict, CLAIM_IDS,
};

fn quick(settings: ReproSettings) -> ReproReport {
    reproduce(&settings, &[], &|_, _| {}, None).expect("study runs")
}

#[test]
fn every_claim_has_a_verdict_from_its_numbers() {
    let t0 = std::time::Instant::now();
    let r = quick(ReproSettings {
        paper: PaperSelection::Li2012,
        quick: true,
        ..ReproSettings::default()
    });
    eprintln!("{} runs in {:.1} s", r.runs, t0.elapsed().as_secs_f64());
    // The first paper's claims: those of the library's one list under `li2012.`.
    let ids: Vec<&str> = CLAIM_IDS
        .into_iter()
        .filter(|id| id.starts_with("li2012."))
        .collect();
    assert_eq!(ids.len(), 10, "{ids:?}");
    for id in ids {
        let c = r
            .claims
            .iter()
            .find(|c| c.id == id)
            .unwrap_or_else(|| panic!("{id} missing"));
        eprintln!("{id}: {} | {}", c.verdict.name(), c.why);
        for k in &c.conditions {
            eprintln!(
                "   {} -> {} ({:?})",
                k.label,
                k.verdict.name(),
                k.ours.map(|e| e.mean)
            );
        }
        for f in &c.figures {
            assert!(
                r.figures.iter().any(|g| &g.name == f),
                "{id}: figure {f} missing"
            );
        }
    }
    // Without recordings the Fig. 9 match cannot be judged.
    let fig9 = r.claims.iter().find(|c| c.id == "li2012.fig9_fit").unwrap();
    assert_eq!(fig9.verdict, Verdict::NotTestable);
    std::fs::write(
        std::env::temp_dir().join("li2012_quick.json"),
        serde_json::to_string_pretty(&r).unwrap(),
    )
    .unwrap();
}

/// Verdicts come from the numbers: the same runs judged against another threshold give
/// another verdict.
#[test]
fn a_threshold_moves_the_verdict() {
    let base = ReproSettings {
        paper: PaperSelection::Li2012,
        quick: true,
        seeds: Some(2),
        claims: vec!["li2012.lqr_ankle_exceeds_hip_always".into()],
        ..ReproSettings::default()
    };
    let r = quick(base.clone());
    assert_eq!(r.claims.len(), 1, "only the claim asked for");
    let c = &r.claims[0];
    // Our LQR's hip sways more than its ankle on every condition (ratio ankle/hip < 1).
    assert_eq!(c.verdict, Verdict::NotReproduced, "{}", c.why);
    let mut lax = base;
    lax.thresholds.exceed_ratio = 1e-3;
    let r2 = quick(lax);
    assert_ne!(
        r2.claims[0].verdict,
        Verdict::NotReproduced,
        "{}",
        r2.claims[0].why
    );
    // The runs are the same: only the judgement moved.
    let m = |r: &ReproReport| r.claims[0].conditions[0].ours.map(|e| e.mean);
    assert_eq!(m(&r), m(&r2));
}

#[test]
fn bad_settings_are_named() {
    let bad = ReproSettings {
        claims: vec!["li2012.no_such_claim".into()],
        ..ReproSettings::default()
    };
    let e = reproduce(&bad, &[], &|_, _| {}, None)
        .unwrap_err()
        .to_string();
    assert!(e.contains("claims") && e.contains("no_such_claim"), "{e}");
    let bad = ReproSettings {
        seeds: Some(1),
        ..ReproSettings::default()
    };
    let e = reproduce(&bad, &[], &|_, _| {}, None)
        .unwrap_err()
        .to_string();
    assert!(e.contains("seeds"), "{e}");
    let mut bad = ReproSettings::default();
    bad.thresholds.magnitude_factor = 0.5;
    let e = reproduce(&bad, &[], &|_, _| {}, None)
        .unwrap_err()
        .to_string();
    assert!(e.contains("thresholds.magnitude_factor"), "{e}");
}

/// What the table claim's finding rests on: the LQR on the linear plant, from rest, sways in
/// proportion to the noise (the Kalman predictor's gain does not depend on the noise level
/// without sensor noise, and everything else is linear), seed for seed.
#[test]
fn the_linear_lqr_sways_in_proportion_to_the_noise() {
    /// Round-off of 6000 steps of a linear recursion, relative.
    const LINEARITY_TOL: f64 = 1e-9;
    let mut s = posture_sim::Scenario::named("li2012").unwrap();
    s.body = posture_model::Body::winter();
    s.controller.kind = posture_sim::ControllerKind::Lqr;
    s.delays.sensory_s = 0.05;
    s.delays.motor_s = 0.05;
    let sway = |sigma: f64| {
        let mut t = s.clone();
        t.noise.sigma = sigma;
        let r = posture_sim::run(&t, &mut posture_sim::NullRecorder, None).unwrap();
        assert!(!r.fell);
        (r.metrics.ankle.mean_abs_deg, r.metrics.hip.rms_deg)
    };
    let (a1, h1) = sway(0.001);
    let (a2, h2) = sway(0.01);
    assert!((a2 / a1 - 10.0).abs() < 10.0 * LINEARITY_TOL, "{a1} {a2}");
    assert!((h2 / h1 - 10.0).abs() < 10.0 * LINEARITY_TOL, "{h1} {h2}");
}
