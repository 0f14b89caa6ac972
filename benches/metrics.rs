//! Posturography metrics on long recordings: the stabilogram diffusion function of one hour
//! at 100 Hz (360 000 samples, lags to 10 s) and its two-region fit.
//!
//! `cargo bench --bench metrics`

// criterion_group! defines an undocumented `pub fn` (the workspace warns on missing docs).
#![allow(missing_docs)]

use criterion::{criterion_group, criterion_main, Criterion};
use posture::metrics::{fit_sdf, stabilogram_diffusion, SdfFitOptions};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};

fn bench(c: &mut Criterion) {
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    // A random walk with a weak restoring force: the SDF has two regions.
    let mut x = 0.0f64;
    let cop: Vec<f64> = (0..360_000)
        .map(|_| {
            let e: f64 = StandardNormal.sample(&mut rng);
            x = 0.995 * x + 1e-4 * e;
            x
        })
        .collect();
    let mut g = c.benchmark_group("metrics");
    g.sample_size(10);
    g.bench_function("sdf_1h_100hz_10s_lags", |b| {
        b.iter(|| stabilogram_diffusion(&cop, 0.01, 10.0).unwrap())
    });
    let curve = stabilogram_diffusion(&cop, 0.01, 10.0).unwrap();
    g.bench_function("sdf_two_region_fit_1000_lags", |b| {
        b.iter(|| fit_sdf(&curve, &SdfFitOptions::default()).unwrap())
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
