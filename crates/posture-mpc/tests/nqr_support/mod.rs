//! Shared helpers of the `nqr_*` tests, written independently of `posture_mpc::nqr`:
//! the model, the finite- and infinite-horizon LQR of the `p = 2` problem, the cost, the
//! reduced gradient by an adjoint pass, and seeded predicted states.
#![allow(dead_code)]

#[path = "../common/mod.rs"]
mod common;

pub use common::model;
use nalgebra::{Matrix2, Matrix2x4, Matrix4, Vector2, Vector4};
use posture_model::{DelaySteps, DiscreteModel};
use posture_mpc::nqr::{NqrSettings, NqrSolution, NqrSolver, NqrWeights};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Gains `K_0 .. K_{N-1}` (`u_j = -K_j x_j`) of the finite-horizon LQR with stage cost
/// `q (c x + d u)² + r1 u1² + r2 u2²` and terminal cost `q (c x_N)²`, by the textbook
/// dynamic-programming recursion on the value `x'Px` with the state-input cross term
/// `N = q c'd` of the COP map.
pub fn finite_horizon_gains(
    m: &DiscreteModel,
    q: f64,
    r1: f64,
    r2: f64,
    n: usize,
) -> Vec<Matrix2x4<f64>> {
    let qm: Matrix4<f64> = q * m.c.transpose() * m.c;
    let nm = q * m.c.transpose() * m.d; // 4x2 cross weight
    let rm = Matrix2::new(r1, 0.0, 0.0, r2) + q * m.d.transpose() * m.d;
    let mut p = qm;
    let mut gains = vec![Matrix2x4::zeros(); n];
    for j in (0..n).rev() {
        let s = rm + m.b.transpose() * p * m.b;
        let rhs = m.b.transpose() * p * m.a + nm.transpose();
        let k = s.lu().solve(&rhs).unwrap();
        p = qm + m.a.transpose() * p * m.a - (m.a.transpose() * p * m.b + nm) * k;
        p = 0.5 * (p + p.transpose());
        gains[j] = k;
    }
    gains
}

/// The infinite-horizon LQR gain of the same problem, by iterating the recursion above to
/// a fixed point (relative change below 1e-14).
pub fn lqr_gain(m: &DiscreteModel, q: f64, r1: f64, r2: f64) -> Matrix2x4<f64> {
    let qm: Matrix4<f64> = q * m.c.transpose() * m.c;
    let nm = q * m.c.transpose() * m.d;
    let rm = Matrix2::new(r1, 0.0, 0.0, r2) + q * m.d.transpose() * m.d;
    let mut p = qm;
    let mut k = Matrix2x4::zeros();
    for _ in 0..200_000 {
        let s = rm + m.b.transpose() * p * m.b;
        let rhs = m.b.transpose() * p * m.a + nm.transpose();
        let knew = s.lu().solve(&rhs).unwrap();
        let pnew = qm + m.a.transpose() * p * m.a - (m.a.transpose() * p * m.b + nm) * knew;
        let pnew = 0.5 * (pnew + pnew.transpose());
        let done = (pnew - p).norm() <= 1e-14 * pnew.norm();
        p = pnew;
        k = knew;
        if done {
            break;
        }
    }
    k
}

/// A solver with the infinite-horizon LQR as cold-start gain.
pub fn solver(m: &DiscreteModel, w: NqrWeights, n: usize, settings: NqrSettings) -> NqrSolver {
    let k = lqr_gain(m, w.q, w.r1, w.r2);
    NqrSolver::new(m, w, n, k, settings).unwrap()
}

/// `c x + d u`.
pub fn cop(m: &DiscreteModel, x: &Vector4<f64>, u: &Vector2<f64>) -> f64 {
    (m.c * x)[0] + (m.d * u)[0]
}

/// The NQR cost of a trajectory, evaluated directly.
pub fn cost(m: &DiscreteModel, w: &NqrWeights, x: &[Vector4<f64>], u: &[Vector2<f64>]) -> f64 {
    let n = u.len();
    let mut s = 0.0;
    for j in 0..n {
        s += w.q * cop(m, &x[j], &u[j]).powi(w.p as i32)
            + w.r1 * u[j][0].powi(2)
            + w.r2 * u[j][1].powi(2);
    }
    s + w.q * cop(m, &x[n], &Vector2::zeros()).powi(w.p as i32)
}

/// Largest violation of `x_{j+1} = a x_j + b u_j`, relative to the largest state.
pub fn dynamics_defect(m: &DiscreteModel, x: &[Vector4<f64>], u: &[Vector2<f64>]) -> f64 {
    let scale = x
        .iter()
        .map(|v| v.amax())
        .fold(0.0, f64::max)
        .max(f64::MIN_POSITIVE);
    (0..u.len())
        .map(|j| (x[j + 1] - m.a * x[j] - m.b * u[j]).amax())
        .fold(0.0, f64::max)
        / scale
}

/// Reduced gradient `∂J/∂u_j` with `x` eliminated through the dynamics, by the adjoint
/// (costate) backward pass: `λ_N = h_N cᵀ`, `g_j = h_j dᵀ + 2 R u_j + bᵀ λ_{j+1}`,
/// `λ_j = h_j cᵀ + aᵀ λ_{j+1}`, with `h_j = q p c_j^{p-1}`.
pub fn reduced_gradient(
    m: &DiscreteModel,
    w: &NqrWeights,
    x: &[Vector4<f64>],
    u: &[Vector2<f64>],
) -> Vec<Vector2<f64>> {
    adjoint_gradient(m, w, None, x, u)
}

/// Reduced gradient after eliminating `x`, in the pre-stabilized parametrization
/// `u_j = -K x_j + v_j` (`K` any stabilizing gain): `∂J/∂v_j`, by the adjoint pass
/// `μ_N = h_N cᵀ`, `g_j = h_j dᵀ + 2 R u_j + bᵀ μ_{j+1}`, `μ_j = h_j cᵀ + aᵀ μ_{j+1} - Kᵀ g_j`
/// (the costate of `x_{j+1} = (a - bK) x_j + b v_j`). The map `u ↔ v` is a bijection with
/// a unit block-triangular Jacobian, so `∂J/∂v = 0` exactly when `∂J/∂u = 0`: this is the
/// KKT residual. Unlike the open-loop adjoint ([`reduced_gradient`]) it is computable: the
/// open-loop costate recursion runs through `aᵀ` and amplifies rounding by `ρ(a)^N`
/// (about 1e28 for li2012 over 4 s), the closed-loop one through `(a - bK)ᵀ` (`ρ < 1`).
pub fn reduced_gradient_prestabilized(
    m: &DiscreteModel,
    w: &NqrWeights,
    k: &Matrix2x4<f64>,
    x: &[Vector4<f64>],
    u: &[Vector2<f64>],
) -> Vec<Vector2<f64>> {
    adjoint_gradient(m, w, Some(k), x, u)
}

/// The adjoint pass of [`reduced_gradient`] (`k = None`) and of
/// [`reduced_gradient_prestabilized`] (`k = Some(K)`, the costate then also subtracts
/// `Kᵀ g_j`).
fn adjoint_gradient(
    m: &DiscreteModel,
    w: &NqrWeights,
    k: Option<&Matrix2x4<f64>>,
    x: &[Vector4<f64>],
    u: &[Vector2<f64>],
) -> Vec<Vector2<f64>> {
    let n = u.len();
    let pf = w.p as f64;
    let h = |c: f64| w.q * pf * c.powi(w.p as i32 - 1);
    let mut lam: Vector4<f64> = m.c.transpose() * h(cop(m, &x[n], &Vector2::zeros()));
    let mut g = vec![Vector2::zeros(); n];
    for j in (0..n).rev() {
        let hj = h(cop(m, &x[j], &u[j]));
        g[j] = m.d.transpose() * hj
            + Vector2::new(2.0 * w.r1 * u[j][0], 2.0 * w.r2 * u[j][1])
            + m.b.transpose() * lam;
        lam = match k {
            None => m.c.transpose() * hj + m.a.transpose() * lam,
            Some(k) => m.c.transpose() * hj + m.a.transpose() * lam - k.transpose() * g[j],
        };
    }
    g
}

/// `max_j |∇_u ℓ_j| = max_j |h_j dᵀ + 2 R u_j|`: the size of the terms the stationarity
/// condition balances (the scale of the KKT residual).
pub fn stage_gradient_scale(
    m: &DiscreteModel,
    w: &NqrWeights,
    x: &[Vector4<f64>],
    u: &[Vector2<f64>],
) -> f64 {
    let pf = w.p as f64;
    (0..u.len())
        .map(|j| {
            let hj = w.q * pf * cop(m, &x[j], &u[j]).powi(w.p as i32 - 1);
            (m.d.transpose() * hj + Vector2::new(2.0 * w.r1 * u[j][0], 2.0 * w.r2 * u[j][1])).amax()
        })
        .fold(0.0, f64::max)
}

/// A predicted state `x̂(k + n_a | k)` for delays `delay_s` (sensory = motor) at `dt_s`, from a
/// seeded history: a delayed state with angles and rates uniform in `[-amp, amp]`, propagated
/// through the `n_s + n_a` torques an LQR would have commanded along the way (plus 10 %
/// seeded torque noise). With `delay_s = 0` it is the random state itself.
pub fn predicted_state(
    m: &DiscreteModel,
    k: &Matrix2x4<f64>,
    delay_s: f64,
    dt_s: f64,
    amp: f64,
    seed: u64,
) -> Vector4<f64> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let xd = Vector4::from_fn(|_, _| amp * rng.random_range(-1.0..1.0));
    let delays = DelaySteps::from_seconds(delay_s, delay_s, dt_s).unwrap();
    let mut torques = Vec::new();
    let mut x = xd;
    for _ in 0..delays.n_s + delays.n_a {
        let u0 = -(k * x);
        let u = u0 + Vector2::from_fn(|_, _| 0.1 * u0.amax() * rng.random_range(-1.0..1.0));
        torques.push(u);
        x = m.a * x + m.b * u;
    }
    delays.predict(m, &xd, &torques).unwrap()
}

/// Largest absolute entry over a command trajectory.
pub fn max_abs(u: &[Vector2<f64>]) -> f64 {
    u.iter().map(|v| v.amax()).fold(0.0, f64::max)
}

/// Largest absolute difference between two command trajectories.
pub fn max_diff(a: &[Vector2<f64>], b: &[Vector2<f64>]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).amax())
        .fold(0.0, f64::max)
}

/// How far the plan `a` is from the reference plan `b`: the largest command difference
/// relative to the largest reference command, and the cost difference relative to the
/// reference cost.
pub fn plan_difference(a: &NqrSolution, b: &NqrSolution) -> (f64, f64) {
    let du = max_diff(&a.commands, &b.commands) / max_abs(&b.commands);
    let dc = (a.cost - b.cost).abs() / b.cost;
    (du, dc)
}
