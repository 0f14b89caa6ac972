//! The default scenario against the recordings it was fitted to (the six eyes-open,
//! firm-surface trials of subjects 1 and 12 in the bundled `data/bds`), with the COP of both
//! low-pass filtered at 10 Hz as the data set's was, over 20 seeds.
//!
//! The fitting issue's bar: the default's AP COP RMS and mean speed within 15%, and its SDF
//! critical time within 25%, of the trials' mean (20 seeds). The default is the LQR with
//! first-order muscle activation fitted to these trials (the README's default-scenario
//! section); without the muscle no fit met the bar (its COP moved 1.7 times too fast).

mod common;

use common::{bds_dir, bds_trials};
use posture::sim::Scenario;
use posture::study::fit::{recorded_features, scenario_features, FeatureStats};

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

/// (recorded, simulated) feature statistics.
fn both() -> (FeatureStats, FeatureStats) {
    let trials = bds_trials(&bds_dir(), &TRIALS);
    let lowpass = Some(posture::metrics::BDS_LOWPASS_HZ);
    let rec = recorded_features(&trials, lowpass).unwrap();
    let (sim, _, falls) = scenario_features(&Scenario::default(), SEEDS, 0, lowpass).unwrap();
    assert_eq!(falls, 0, "the default fell");
    (rec, sim)
}

fn ratios(rec: &FeatureStats, sim: &FeatureStats) -> (f64, f64, f64) {
    (
        sim.rms_mm.mean / rec.rms_mm.mean,
        sim.mean_speed_mm_s.mean / rec.mean_speed_mm_s.mean,
        sim.critical_time_s.unwrap().mean / rec.critical_time_s.unwrap().mean,
    )
}

/// The bar: RMS and mean speed within 15%, critical time within 25%.
const RMS_REL: f64 = 0.15;
const SPEED_REL: f64 = 0.15;
const CRITICAL_TIME_REL: f64 = 0.25;

#[test]
fn the_fitted_default_sways_like_the_trials_it_was_fitted_to() {
    let (rec, sim) = both();
    let (rms, speed, tc) = ratios(&rec, &sim);
    println!("simulated / recorded: RMS {rms:.3}, mean speed {speed:.3}, critical time {tc:.3}");
    assert!((rms - 1.0).abs() <= RMS_REL, "RMS ratio {rms}");
    assert!((speed - 1.0).abs() <= SPEED_REL, "speed ratio {speed}");
    assert!(
        (tc - 1.0).abs() <= CRITICAL_TIME_REL,
        "critical time ratio {tc}"
    );
}
