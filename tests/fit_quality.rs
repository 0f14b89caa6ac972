//! The default scenario against the recordings it was fitted to (the six eyes-open,
//! firm-surface trials of the two young adults in `shared/data/bds`), with the COP of both
//! low-pass filtered at 10 Hz as the data set's was, over 20 seeds.
//!
//! The fitting issue's bar (RMS and mean speed within 15%, SDF critical time within 25% of the
//! trials' mean) is **not** met: the model's COP is about 1.7 times too fast and 0.73 times too
//! small (the README's default-scenario section). That is a finding, reported as the verdict of
//! `realdata.default_scenario` by `posture-cli reproduce`, not an ignored test. This test guards
//! the bounds the fitted default does meet against regressions (the earlier white-state-noise
//! default swayed 12 times too fast).

mod common;

use common::{bds_dir, bds_trials};
use posture::sim::fit::{recorded_features, scenario_features, FeatureStats};
use posture::sim::Scenario;

/// The fitted trials (eyes open, firm surface; subjects 1 and 12).
const TRIALS: [&str; 6] = [
    "BDS00001.txt",
    "BDS00002.txt",
    "BDS00003.txt",
    "BDS00139.txt",
    "BDS00140.txt",
    "BDS00141.txt",
];
/// Seeds of the simulated side (the 20).
const SEEDS: usize = 20;

/// (recorded, simulated) feature statistics, or None without the data.
fn both() -> Option<(FeatureStats, FeatureStats)> {
    let Some(dir) = bds_dir() else {
        println!("NOTICE: shared/data/bds not found (set POSTURE_BDS_DIR); test skipped");
        return None;
    };
    let trials = bds_trials(&dir, &TRIALS);
    let lowpass = Some(posture::metrics::BDS_LOWPASS_HZ);
    let rec = recorded_features(&trials, lowpass).unwrap();
    let (sim, _, falls) = scenario_features(&Scenario::default(), SEEDS, 0, lowpass).unwrap();
    assert_eq!(falls, 0, "the default fell");
    Some((rec, sim))
}

fn ratios(rec: &FeatureStats, sim: &FeatureStats) -> (f64, f64, f64) {
    (
        sim.rms_mm.mean / rec.rms_mm.mean,
        sim.mean_speed_mm_s.mean / rec.mean_speed_mm_s.mean,
        sim.critical_time_s.unwrap().mean / rec.critical_time_s.unwrap().mean,
    )
}

/// What the fitted default does reach: the RMS within a factor 1.5 (the trials' own RMS spans
/// 2.1-5.6 mm), the mean speed within a factor 2 (it was 12 with white state noise), the
/// critical time within a factor 1.5 (the trials' own span 0.5-2.6 s).
const DEFAULT_RMS_FACTOR: f64 = 1.5;
const DEFAULT_SPEED_FACTOR: f64 = 2.0;
const DEFAULT_CRITICAL_TIME_FACTOR: f64 = 1.5;

#[test]
fn the_fitted_default_sways_within_the_bounds_it_reaches() {
    let Some((rec, sim)) = both() else { return };
    let (rms, speed, tc) = ratios(&rec, &sim);
    println!("simulated / recorded: RMS {rms:.3}, mean speed {speed:.3}, critical time {tc:.3}");
    let within = |r: f64, f: f64| r <= f && r >= 1.0 / f;
    assert!(within(rms, DEFAULT_RMS_FACTOR), "RMS ratio {rms}");
    assert!(within(speed, DEFAULT_SPEED_FACTOR), "speed ratio {speed}");
    assert!(
        within(tc, DEFAULT_CRITICAL_TIME_FACTOR),
        "critical time ratio {tc}"
    );
}
