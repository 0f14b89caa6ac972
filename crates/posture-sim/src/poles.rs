//! Poles of a scenario's LQR or LQG design, tagged by block, with the design matrices
//! (`posture-cli poles`, Python `posture.lqg`).
//!
//! # Content (all poles in 1/s)
//!
//! - `open_loop`: the poles of the design model, tagged `pendulum`, `activation` or `delay`.
//! - `regulator`: `eig(A − B K)`; `estimator`: `eig(A − L C_meas)`; `closed_loop`: the
//!   eigenvalues of the observer-based loop `[[A, −BK], [L C_meas, A − BK − L C_meas]]`
//!   (by the separation principle the union of the two), each tagged by the matched pole.
//! - `design`: `A`, `B`, `Rxx`, `Rxu`, `Ruu`, `K` (`u = −K x`), `L` (observer, predictor
//!   form), `C_meas`, `Sw`, `Sv`, `time_unit_s`, `time_domain` and `dt`.
//!
//! ## LQG (`controller.kind = "lqg"`): continuous
//!
//! The continuous design of [`crate::lqg::design`] on the dimensionless extended plant
//! (14 states for Padé order 4): `time_domain = "continuous"`, `time_unit_s = β`, `dt` absent,
//! `L` the Kalman–Bucy gain, `Sw`, `Sv` the noise intensities. Then
//! `eig(A − B K) / time_unit_s` are the regulator poles and `eig(A − L C_meas) / time_unit_s`
//! the estimator poles, in 1/s.
//!
//! ## LQR (`lqr`, also used for `nqr`'s terminal gain): discrete
//!
//! The LQR of this project is a *discrete* design on the undelayed dimensionless ZOH model
//! (4 states, pendulum only; the delays are compensated by the predictor, not modelled):
//! `time_domain = "discrete"`, `A = Ā`, `B = B̄`, `dt` the sampling interval in the time unit
//! (`dt_s / β`), `Rxx, Rxu, Ruu` the per-step weights, `K` the DARE gain. The estimator is
//! the steady-state Kalman filter of the delayed state (white state noise; `C_meas = I`,
//! `Sw`, `Sv` the per-step process and measurement covariances), with `L = Ā M` (`M` the
//! filter's current-estimator gain), so its error evolves by `Ā − L C_meas`. Discrete
//! eigenvalues `z` are reported as `ln(z) / (dt · time_unit_s)` in 1/s (the continuous poles
//! with the same decay and frequency per step). Eigenvalues at `z = 0` (deadbeat: the filter
//! of an exact measurement, `noise.sensor_sigma = 0`, has `M = I` and all four at 0) have no
//! logarithm: they are omitted from the lists and counted in `deadbeat`. The predictor's
//! delay line adds `n_s + n_a` more deadbeat modes per input to the real loop; they are not
//! part of this design and not listed.

use nalgebra::{Complex, DMatrix};
use serde::Serialize;

use posture_model::StateBlock;
use posture_mpc::kalman::{KalmanNoise, KalmanPredictor};
use posture_mpc::lqg::LqgDesign;
use posture_mpc::lqr;

use crate::error::{Result, SimError};
use crate::scenario::{EstimatorKind, NoiseInput, Scenario};

/// Below this modulus a discrete eigenvalue counts as `z = 0` (deadbeat): far below any
/// decay a sampled continuous mode can have at the sampling intervals allowed (a pole at
/// `−1e4 / s` at `dt = 1 s` has `|z| = e^{−1e4}`, which is 0 in `f64` anyway).
pub const DEADBEAT_MODULUS: f64 = 1e-12;

/// One pole, 1/s.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Pole {
    /// Real part, 1/s.
    pub re: f64,
    /// Imaginary part, rad/s.
    pub im: f64,
    /// Block of the (matched) open-loop pole: `pendulum`, `activation` or `delay`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub block: Option<&'static str>,
    /// For closed-loop poles: `regulator` or `estimator`, the half it matches.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub part: Option<&'static str>,
}

/// The design matrices (see the module docs for their meaning per controller). Matrices are
/// row-major lists of rows.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[allow(non_snake_case)]
pub struct PoleDesign {
    /// State matrix (continuous, or `Ā`).
    pub A: Vec<Vec<f64>>,
    /// Input matrix (continuous, or `B̄`).
    pub B: Vec<Vec<f64>>,
    /// State weight.
    pub Rxx: Vec<Vec<f64>>,
    /// State-input cross weight.
    pub Rxu: Vec<Vec<f64>>,
    /// Input weight.
    pub Ruu: Vec<Vec<f64>>,
    /// Regulator gain, `u = −K x`.
    pub K: Vec<Vec<f64>>,
    /// Observer gain (predictor form).
    pub L: Vec<Vec<f64>>,
    /// Measurement matrix.
    pub C_meas: Vec<Vec<f64>>,
    /// Process noise intensity (continuous) or covariance per step (discrete).
    pub Sw: Vec<Vec<f64>>,
    /// Measurement noise intensity (continuous) or covariance per step (discrete).
    pub Sv: Vec<Vec<f64>>,
    /// Length of the matrices' time unit, s (`β`).
    pub time_unit_s: f64,
    /// `"continuous"` (LQG) or `"discrete"` (LQR).
    pub time_domain: &'static str,
    /// Sampling interval in the time unit (discrete designs only).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub dt: Option<f64>,
}

/// Everything `posture-cli poles` reports.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PoleReport {
    /// `"lqr"` or `"lqg"`.
    pub controller: &'static str,
    /// Open-loop poles of the design model, tagged by block.
    pub open_loop: Vec<Pole>,
    /// Regulator poles.
    pub regulator: Vec<Pole>,
    /// Estimator (observer) poles.
    pub estimator: Vec<Pole>,
    /// Poles of the observer-based closed loop.
    pub closed_loop: Vec<Pole>,
    /// Number of `z = 0` eigenvalues left out of `regulator`, `estimator`, `closed_loop`
    /// (discrete designs; always 0 for the LQG).
    pub deadbeat: usize,
    /// LQG only: the separation error (relative, [`LqgDesign::separation_error`]).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub separation_error: Option<f64>,
    /// The design.
    pub design: PoleDesign,
}

/// The pole report of `s`'s controller: the LQG for `lqg`, the LQR for `lqr` and `nqr`
/// (the NQR's terminal gain is that LQR).
///
/// # Errors
/// Invalid scenario; design errors; for the LQR with `noise.input = "torque"` an error
/// naming `noise.input` (the report covers the white-state-noise Kalman filter only), and
/// with `controller.activation` one naming it (the report covers the plant without muscles).
pub fn pole_report(s: &Scenario) -> Result<PoleReport> {
    s.validate()?;
    if s.controller.kind.has_own_observer() {
        Ok(lqg_report(&crate::lqg::design(s)?))
    } else {
        lqr_report(s)
    }
}

/// The report of an LQG design (continuous).
pub fn lqg_report(d: &LqgDesign) -> PoleReport {
    let b = d.time_unit_s;
    let pole = |z: Complex<f64>, block: Option<StateBlock>, part: Option<&'static str>| Pole {
        re: z.re / b,
        im: z.im / b,
        block: block.map(|k| k.as_str()),
        part,
    };
    let plant = &d.plant;
    PoleReport {
        controller: "lqg",
        open_loop: d
            .open_loop_poles
            .iter()
            .map(|(k, z)| pole(*z, Some(*k), None))
            .collect(),
        regulator: d
            .regulator_poles
            .iter()
            .map(|p| pole(p.value, Some(p.block), None))
            .collect(),
        estimator: d
            .observer_poles
            .iter()
            .map(|p| pole(p.value, Some(p.block), None))
            .collect(),
        closed_loop: d
            .closed_loop_poles
            .iter()
            .map(|p| {
                let part = match p.part {
                    posture_mpc::lqg::LoopPart::Regulator => "regulator",
                    posture_mpc::lqg::LoopPart::Observer => "estimator",
                };
                pole(p.value, Some(p.block), Some(part))
            })
            .collect(),
        deadbeat: 0,
        separation_error: Some(d.separation_error()),
        design: PoleDesign {
            A: rows(&plant.a),
            B: rows(&plant.b),
            Rxx: rows(&d.rxx),
            Rxu: rows(&d.rxu),
            Ruu: rows(&d.ruu),
            K: rows(&d.gain),
            L: rows(&d.observer_gain),
            C_meas: rows(&plant.c_meas),
            Sw: rows(&d.noise.sw()),
            Sv: rows(&d.noise.sv()),
            time_unit_s: b,
            time_domain: "continuous",
            dt: None,
        },
    }
}

fn lqr_report(s: &Scenario) -> Result<PoleReport> {
    if s.controller.activation {
        return Err(SimError::invalid(
            "controller.activation",
            true,
            "false for `poles` with the LQR (the report covers the LQR of the plant without \
             muscles: `--activation off`)",
        ));
    }
    if s.noise.input == NoiseInput::Torque {
        return Err(SimError::invalid(
            "noise.input",
            "torque",
            "state for `poles` with the LQR (the report covers the white-state-noise Kalman \
             filter; the band-limited torque noise's filter has six states)",
        ));
    }
    let (model, units) = crate::closed_loop::discrete_model(s)?;
    let c = &s.controller;
    let design = lqr::design_with(&model, &c.lqr_weights(), &c.riccati)?;
    let a = DMatrix::from_fn(4, 4, |i, j| model.a[(i, j)]);
    let bm = DMatrix::from_fn(4, 2, |i, j| model.b[(i, j)]);
    let k = DMatrix::from_fn(2, 4, |i, j| design.gain[(i, j)]);
    let cr = DMatrix::from_fn(1, 4, |_, j| model.c[j]);
    let dr = DMatrix::from_fn(1, 2, |_, j| model.d[j]);
    let rxx = cr.transpose() * &cr * c.q;
    let rxu = cr.transpose() * &dr * c.q;
    let mut ruu = dr.transpose() * &dr * c.q;
    ruu[(0, 0)] += c.r1;
    ruu[(1, 1)] += c.r2;
    let noise = KalmanNoise {
        process_covariance: crate::noise::state_covariance(s.noise.sigma, s.timing.dt_s),
        riccati: c.riccati,
        ..KalmanNoise::state(0.0, s.noise.sensor_sigma)
    };
    let eye = DMatrix::<f64>::identity(4, 4);
    let (l, sw) = match s.estimator {
        EstimatorKind::Kalman => {
            let kf = KalmanPredictor::new(&model, s.delays()?, &noise)?;
            let m = kf.steady_state_gain();
            let m = DMatrix::from_fn(4, 4, |i, j| m[(i, j)]);
            (&a * m, &noise.process_covariance)
        }
        // The delayed measurement taken as exact: M = I.
        EstimatorKind::Exact => (a.clone(), &noise.process_covariance),
    };
    let sw = DMatrix::from_fn(4, 4, |i, j| sw[(i, j)]);
    let sv = &eye * (s.noise.sensor_sigma * s.noise.sensor_sigma);
    let dt = s.timing.dt_s / units.beta;
    let per_s = 1.0 / s.timing.dt_s;
    let mut deadbeat = 0;
    let mut map = |zs: Vec<Complex<f64>>| -> Vec<Complex<f64>> {
        zs.into_iter()
            .filter_map(|z| {
                if z.norm() <= DEADBEAT_MODULUS {
                    deadbeat += 1;
                    None
                } else {
                    Some(z.ln() * per_s)
                }
            })
            .collect()
    };
    let reg = map(eigs(&(&a - &bm * &k)));
    let est = map(eigs(&(&a - &l)));
    let mut full = DMatrix::zeros(8, 8);
    let bk = &bm * &k;
    full.view_mut((0, 0), (4, 4)).copy_from(&a);
    full.view_mut((0, 4), (4, 4)).copy_from(&(-&bk));
    full.view_mut((4, 0), (4, 4)).copy_from(&l);
    full.view_mut((4, 4), (4, 4)).copy_from(&(&a - &bk - &l));
    let cl = map(eigs(&full));
    let open: Vec<Complex<f64>> = posture_model::LinearModel::linearize(&s.body)?.poles();
    let tag = |p: Complex<f64>, part: Option<&'static str>| Pole {
        re: p.re,
        im: p.im,
        block: Some(StateBlock::Pendulum.as_str()),
        part,
    };
    // Closed-loop poles: matched to the nearest regulator or estimator pole for the part.
    let closed_loop = cl
        .iter()
        .map(|&p| {
            let dr = reg
                .iter()
                .map(|r| (p - r).norm())
                .fold(f64::INFINITY, f64::min);
            let de = est
                .iter()
                .map(|r| (p - r).norm())
                .fold(f64::INFINITY, f64::min);
            tag(p, Some(if dr <= de { "regulator" } else { "estimator" }))
        })
        .collect();
    Ok(PoleReport {
        controller: "lqr",
        open_loop: open.iter().map(|&p| tag(p, None)).collect(),
        regulator: reg.iter().map(|&p| tag(p, None)).collect(),
        estimator: est.iter().map(|&p| tag(p, None)).collect(),
        closed_loop,
        deadbeat,
        separation_error: None,
        design: PoleDesign {
            A: rows(&a),
            B: rows(&bm),
            Rxx: rows(&rxx),
            Rxu: rows(&rxu),
            Ruu: rows(&ruu),
            K: rows(&k),
            L: rows(&l),
            C_meas: rows(&eye),
            Sw: rows(&sw),
            Sv: rows(&sv),
            time_unit_s: units.beta,
            time_domain: "discrete",
            dt: Some(dt),
        },
    })
}

fn rows(m: &DMatrix<f64>) -> Vec<Vec<f64>> {
    (0..m.nrows())
        .map(|i| (0..m.ncols()).map(|j| m[(i, j)]).collect())
        .collect()
}

/// Eigenvalues sorted by decreasing real part, then imaginary part.
fn eigs(a: &DMatrix<f64>) -> Vec<Complex<f64>> {
    let mut p: Vec<Complex<f64>> = a.complex_eigenvalues().iter().copied().collect();
    p.sort_by(|x, y| y.re.total_cmp(&x.re).then(y.im.total_cmp(&x.im)));
    p
}
