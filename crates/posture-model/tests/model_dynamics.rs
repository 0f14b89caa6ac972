//! Independent checks of the nonlinear dynamics (`dynamics`) and of the linearization
//! (`linear::LinearModel::linearize`) of issue #2:
//!
//! - energy conservation of the unforced model under a fine RK4, with RK4's 4th-order
//!   convergence of the drift, and the forced balance `E - u·q = const` for a constant torque;
//! - `dynamics::energy` against kinetic and potential energy written here from the segment
//!   kinematics;
//! - the equations of motion against a Newton-Euler inverse dynamics written here;
//! - the hip-locked limit: a single inverted pendulum with `m`, `h`, `I_ankle` built here by
//!   the parallel-axis theorem, nonlinear and linearized;
//! - `A, B, C, D` against central finite differences of `dynamics::derivative` and
//!   `cop::cop_foot_balance`.

use nalgebra::{Matrix4, Matrix4x2, RowVector2, RowVector4, Vector2, Vector4};
use posture_model::cop::cop_foot_balance;
use posture_model::dynamics::{accelerations, bias, derivative, energy, mass_matrix};
use posture_model::{Body, Input, LinearModel, NonlinearPlant, State};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn presets() -> [Body; 3] {
    [Body::li2012(), Body::winter(), Body::mihelj2003()]
}

/// Classical RK4, written here (not `dynamics::rk4_step`), torque held.
fn rk4(body: &Body, x: &State, u: &Input, dt: f64) -> State {
    let k1 = derivative(body, x, u);
    let k2 = derivative(body, &(x + k1 * (dt / 2.0)), u);
    let k3 = derivative(body, &(x + k2 * (dt / 2.0)), u);
    let k4 = derivative(body, &(x + k3 * dt), u);
    x + (k1 + k2 * 2.0 + k3 * 2.0 + k4) * (dt / 6.0)
}

// ---------------------------------------------------------------------------------------------
// Energy
// ---------------------------------------------------------------------------------------------

/// Initial lean of the energy tests: legs forward, trunk extended, with rates.
fn lean() -> State {
    Vector4::new(0.05, -0.1, 0.1, -0.2)
}

/// Simulated time, s. From this lean the unforced body falls: by 0.5 s the leg is at ~1 rad and
/// the trunk folds; over 3 s the chain tumbles through many turns with rates up to ~25 rad/s
/// (physically meaningless, since nothing stops the fall, but every nonlinear and Coriolis
/// term is exercised at full size, which is the point of the check).
const T_ENERGY: f64 = 3.0;

/// Energy scale of a trajectory: the largest kinetic energy reached (the energy exchanged
/// between potential and kinetic; the initial total energy is close to zero and is no scale).
/// Returns (max |E(t) - E(0)| / scale, scale).
fn energy_drift(body: &Body, x0: &State, u: &Input, dt: f64, t_end: f64, work: bool) -> (f64, f64) {
    let n = (t_end / dt).round() as usize;
    // With a constant torque the conserved quantity is E - u·q (the power is u·q̇).
    let conserved =
        |x: &State| energy(body, x) - if work { u[0] * x[0] + u[1] * x[1] } else { 0.0 };
    let e0 = conserved(x0);
    let mut x = *x0;
    let (mut drift, mut kmax) = (0.0f64, 0.0f64);
    for _ in 0..n {
        x = rk4(body, &x, u, dt);
        drift = drift.max((conserved(&x) - e0).abs());
        let qd = Vector2::new(x[2], x[3]);
        kmax = kmax.max(0.5 * (qd.transpose() * mass_matrix(body, x[1]) * qd)[0]);
    }
    (drift / kmax, kmax)
}

/// Fine step of the conservation test, s.
const DT_FINE: f64 = 5e-5;
/// Bound on the relative drift at `DT_FINE`. RK4's energy error scales as dt^4 (see the
/// convergence test). Measured over the 3 s tumble: li2012 (light trunk, I2 = 0.35 kg m²,
/// whipping at ~25 rad/s) 7.7e-8 at dt = 2.5e-4, so ~1.3e-10 at 5e-5 (2e-9 at 1e-4, which is
/// why the step is 5e-5); winter and mihelj2003 ~1e-13 (round-off: 60000 steps). 1e-9 leaves
/// a factor ~8 over the worst preset yet is six orders below what a wrong term in the
/// equations gives (`wrong_coriolis_term_breaks_conservation` drifts by > 1e-3 of M g L).
const ENERGY_REL_DRIFT: f64 = 1e-9;

#[test]
fn unforced_energy_is_conserved_under_fine_rk4() {
    for body in presets() {
        let (drift, kmax) =
            energy_drift(&body, &lean(), &Vector2::zeros(), DT_FINE, T_ENERGY, false);
        // The trajectory must really exchange energy (otherwise the test is vacuous): the
        // peak kinetic energy is a sizeable fraction of M g L.
        let mgl = body.total_mass() * body.gravity * body.height;
        assert!(
            kmax > 0.05 * mgl,
            "{}: trajectory too tame, K_max = {kmax} J",
            body.name
        );
        assert!(
            drift < ENERGY_REL_DRIFT,
            "{}: relative energy drift {drift:e}",
            body.name
        );
    }
}

/// Coarse steps for the convergence check: large enough that truncation (not round-off)
/// dominates the drift (>= 1e-11 for every preset), small enough to be in RK4's asymptotic
/// regime (li2012 at dt = 2e-3 is not yet: order 4.9 from 2e-3 to 1e-3).
const DT_COARSE: [f64; 3] = [1e-3, 5e-4, 2.5e-4];
/// Accepted range of the observed order log2(drift(dt) / drift(dt/2)) for a 4th-order method.
/// Measured 3.86..3.97; the energy error is the max over the path, not a smooth function of dt,
/// so allow ±0.5 around 4: a 2nd- or 3rd-order error (wrong RK4 weights, a non-smooth RHS)
/// falls out.
const ORDER_MIN: f64 = 3.5;
const ORDER_MAX: f64 = 4.5;

#[test]
fn energy_drift_converges_at_fourth_order() {
    for body in presets() {
        let d: Vec<f64> = DT_COARSE
            .iter()
            .map(|&dt| energy_drift(&body, &lean(), &Vector2::zeros(), dt, T_ENERGY, false).0)
            .collect();
        for w in d.windows(2) {
            let order = (w[0] / w[1]).log2();
            assert!(
                (ORDER_MIN..=ORDER_MAX).contains(&order),
                "{}: observed order {order} from drifts {d:?}",
                body.name
            );
        }
        // ... and the finest coarse drift extrapolates (dt^4) to below the fine bound, so the
        // bound is met by the method's accuracy and not by luck.
        let extrapolated = d[2] * (DT_FINE / DT_COARSE[2]).powi(4);
        assert!(
            extrapolated < ENERGY_REL_DRIFT,
            "{}: {extrapolated:e}",
            body.name
        );
    }
}

#[test]
fn constant_torque_does_work_u_dot_q() {
    // d/dt E = u·q̇ for the torque conjugate to q (virtual work u1 δθ1 + u2 δθ2), so with a
    // held torque E - u·q is conserved. This checks the input convention, which the unforced
    // test cannot see (a torque entering with the wrong sign or on the wrong joint breaks it).
    for body in presets() {
        let u = Vector2::new(-30.0, 15.0);
        let (drift, _) = energy_drift(&body, &lean(), &u, DT_FINE, T_ENERGY, true);
        assert!(drift < ENERGY_REL_DRIFT, "{}: {drift:e}", body.name);
        // Sanity: the work term is not negligible, i.e. E alone is *not* conserved.
        let (drift_e, _) = energy_drift(&body, &lean(), &u, DT_FINE, T_ENERGY, false);
        assert!(drift_e > 1e-3, "{}: {drift_e:e}", body.name);
    }
}

#[test]
fn wrong_coriolis_term_breaks_conservation() {
    // A hip torque 2 m2 L1 k2 sin θ2 θ̇1² is exactly what flipping the sign of h2's
    // centrifugal term would do. Integrated with it, the energy balance E - ∫u·q̇ no longer
    // holds; we check that plain E drifts by far more than the bound (so the conservation test
    // has the power to detect such a sign error).
    for body in presets() {
        let c = body.trunk.mass * body.leg.length * body.trunk.com;
        let n = (T_ENERGY / DT_FINE).round() as usize;
        let mut x = lean();
        let e0 = energy(&body, &x);
        let mut drift = 0.0f64;
        for _ in 0..n {
            let f = |y: &State| {
                derivative(
                    &body,
                    y,
                    &Vector2::new(0.0, 2.0 * c * y[1].sin() * y[2] * y[2]),
                )
            };
            let k1 = f(&x);
            let k2 = f(&(x + k1 * (DT_FINE / 2.0)));
            let k3 = f(&(x + k2 * (DT_FINE / 2.0)));
            let k4 = f(&(x + k3 * DT_FINE));
            x += (k1 + k2 * 2.0 + k3 * 2.0 + k4) * (DT_FINE / 6.0);
            drift = drift.max((energy(&body, &x) - e0).abs());
        }
        let mgl = body.total_mass() * body.gravity * body.height;
        assert!(drift / mgl > 1e-3, "{}: {drift:e} J", body.name);
    }
}

#[test]
fn nonlinear_plant_is_rk4_with_held_torque() {
    // NonlinearPlant::step = `substeps` RK4 steps with the torque held (our own RK4 above).
    /// Same arithmetic up to operation order: a few ulps per step over 10 substeps.
    const TOL: f64 = 1e-13;
    for body in presets() {
        let plant = NonlinearPlant::new(body.clone(), 0.01, 10);
        let u = Vector2::new(-20.0, 5.0);
        let mut x = lean();
        for _ in 0..10 {
            x = rk4(&body, &x, &u, 0.001);
        }
        let y = plant.step(&lean(), &u);
        assert!(
            (x - y).norm() <= TOL * x.norm(),
            "{}: {x} vs {y}",
            body.name
        );
    }
}

// ---------------------------------------------------------------------------------------------
// Independent kinematics: energy and Newton-Euler inverse dynamics
// ---------------------------------------------------------------------------------------------

/// Positions, velocities and accelerations of the points of the chain, written here.
struct Kin {
    p1: [f64; 2],
    p2: [f64; 2],
    hip: [f64; 2],
    v1: [f64; 2],
    v2: [f64; 2],
    a1: [f64; 2],
    a2: [f64; 2],
}

/// A point at distance `r` along the unit vector `e(φ) = (sin φ, cos φ)` from a base point
/// moving with (`b`, `bd`, `bdd`): returns position, velocity, acceleration.
#[allow(clippy::type_complexity)]
fn along(
    base: ([f64; 2], [f64; 2], [f64; 2]),
    r: f64,
    phi: f64,
    phid: f64,
    phidd: f64,
) -> ([f64; 2], [f64; 2], [f64; 2]) {
    let e = [phi.sin(), phi.cos()];
    let n = [phi.cos(), -phi.sin()]; // de/dφ
    let (b, bd, bdd) = base;
    (
        [b[0] + r * e[0], b[1] + r * e[1]],
        [bd[0] + r * phid * n[0], bd[1] + r * phid * n[1]],
        [
            bdd[0] + r * phidd * n[0] - r * phid * phid * e[0],
            bdd[1] + r * phidd * n[1] - r * phid * phid * e[1],
        ],
    )
}

fn kin(body: &Body, x: &State, qdd: &Vector2<f64>) -> Kin {
    let ankle = ([0.0, body.foot.ankle_height], [0.0; 2], [0.0; 2]);
    let (th1, w1, al1) = (x[0], x[2], qdd[0]);
    let (ph, wp, alp) = (x[0] + x[1], x[2] + x[3], qdd[0] + qdd[1]);
    let leg_com = along(ankle, body.leg.com, th1, w1, al1);
    let hip = along(ankle, body.leg.length, th1, w1, al1);
    let trunk_com = along(hip, body.trunk.com, ph, wp, alp);
    Kin {
        p1: leg_com.0,
        p2: trunk_com.0,
        hip: hip.0,
        v1: leg_com.1,
        v2: trunk_com.1,
        a1: leg_com.2,
        a2: trunk_com.2,
    }
}

/// Moment of force `f` applied at `r` about `o`, positive in the sense of increasing angle
/// (rotation from +z towards +x): `(r - o) × f = f_x (r_z - o_z) - f_z (r_x - o_x)`.
fn moment(o: [f64; 2], r: [f64; 2], f: [f64; 2]) -> f64 {
    f[0] * (r[1] - o[1]) - f[1] * (r[0] - o[0])
}

/// Joint torques that produce the accelerations `qdd` in state `x`, by Newton-Euler on each
/// segment (trunk first, then leg), with the ankle torque acting between foot and leg and the
/// hip torque between leg and trunk.
fn inverse_dynamics(body: &Body, x: &State, qdd: &Vector2<f64>) -> Input {
    let g = body.gravity;
    let k = kin(body, x, qdd);
    let ankle = [0.0, body.foot.ankle_height];
    // Trunk: F_hip (leg on trunk) - m2 g e_z = m2 a2; I2 φ̈ = u2 + moment of F_hip about p2.
    let (m1, m2) = (body.leg.mass, body.trunk.mass);
    let f_hip = [m2 * k.a2[0], m2 * (k.a2[1] + g)];
    let u2 = body.trunk.inertia * (qdd[0] + qdd[1]) - moment(k.p2, k.hip, f_hip);
    // Leg: F_ankle - F_hip - m1 g e_z = m1 a1;
    // I1 θ̈1 = u1 - u2 + moment(F_ankle at ankle) + moment(-F_hip at hip), about p1.
    let f_ankle = [m1 * k.a1[0] + f_hip[0], m1 * (k.a1[1] + g) + f_hip[1]];
    let u1 =
        body.leg.inertia * qdd[0] + u2 - moment(k.p1, ankle, f_ankle) + moment(k.p1, k.hip, f_hip);
    Vector2::new(u1, u2)
}

fn random_state(rng: &mut ChaCha8Rng, angle: f64, rate: f64) -> State {
    Vector4::new(
        rng.random_range(-angle..=angle),
        rng.random_range(-angle..=angle),
        rng.random_range(-rate..=rate),
        rng.random_range(-rate..=rate),
    )
}

#[test]
fn energy_matches_independent_kinematics() {
    /// T + V are sums of a few terms of size <= M g L ~ 1e3 J; relative round-off 1e-13.
    const TOL_REL: f64 = 1e-13;
    let mut rng = ChaCha8Rng::seed_from_u64(2);
    for body in presets() {
        let mgl = body.total_mass() * body.gravity * body.height;
        for _ in 0..200 {
            let x = random_state(&mut rng, 1.0, 3.0);
            let k = kin(&body, &x, &Vector2::zeros());
            let sq = |v: [f64; 2]| v[0] * v[0] + v[1] * v[1];
            let kinetic = 0.5 * body.leg.mass * sq(k.v1)
                + 0.5 * body.trunk.mass * sq(k.v2)
                + 0.5 * body.leg.inertia * x[2] * x[2]
                + 0.5 * body.trunk.inertia * (x[2] + x[3]) * (x[2] + x[3]);
            // Potential energy relative to upright (the foot's is constant).
            let z1_up = body.foot.ankle_height + body.leg.com;
            let z2_up = body.foot.ankle_height + body.leg.length + body.trunk.com;
            let potential = body.gravity
                * (body.leg.mass * (k.p1[1] - z1_up) + body.trunk.mass * (k.p2[1] - z2_up));
            let e = energy(&body, &x);
            assert!(
                (e - (kinetic + potential)).abs() <= TOL_REL * mgl,
                "{}: {e} vs {}",
                body.name,
                kinetic + potential
            );
        }
    }
}

#[test]
fn equations_of_motion_match_newton_euler() {
    /// Torques are sums of terms up to ~M g L ~ 1e3 N m; the 2x2 solve adds the conditioning
    /// of M (cond <= ~1e2 here): relative 1e-11 on accelerations of size ~10 rad/s².
    const TOL_REL: f64 = 1e-11;
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    for body in presets() {
        for _ in 0..500 {
            let x = random_state(&mut rng, 1.0, 3.0);
            let qdd = Vector2::new(
                rng.random_range(-20.0..=20.0),
                rng.random_range(-20.0..=20.0),
            );
            let u = inverse_dynamics(&body, &x, &qdd);
            let got = accelerations(&body, &x, &u);
            assert!(
                (got - qdd).norm() <= TOL_REL * (qdd.norm() + 1.0),
                "{}: x = {x}, wanted {qdd}, got {got}",
                body.name
            );
            // Same thing on M q̈ + h = u directly.
            let r = mass_matrix(&body, x[1]) * qdd + bias(&body, &x) - u;
            let mgl = body.total_mass() * body.gravity * body.height;
            assert!(r.norm() <= 1e-12 * mgl, "{}: residual {r}", body.name);
        }
    }
}

// ---------------------------------------------------------------------------------------------
// Hip locked: a single inverted pendulum
// ---------------------------------------------------------------------------------------------

/// Whole body above the ankle as one rigid body (hip locked upright), built here:
/// returns (m, h, I_ankle) with `h` the centre-of-mass distance from the ankle and `I_ankle`
/// the moment of inertia about the ankle by the parallel-axis theorem.
fn locked_pendulum(body: &Body) -> (f64, f64, f64) {
    let (l, t) = (&body.leg, &body.trunk);
    let m = l.mass + t.mass;
    let d2 = l.length + t.com; // trunk centre of mass above the ankle
    let h = (l.mass * l.com + t.mass * d2) / m;
    let i_ankle = l.inertia + l.mass * l.com * l.com + t.inertia + t.mass * d2 * d2;
    (m, h, i_ankle)
}

/// Accelerations, sums of ~1e3 N m terms over I ~ 1e2 kg m²: relative round-off 1e-12.
const LOCK_TOL_REL: f64 = 1e-12;

#[test]
fn hip_locked_nonlinear_model_is_a_single_pendulum() {
    // With θ2 = θ̇2 = 0 and the hip torque u2* that makes θ̈2 = 0 (found here from the
    // model's response, which is affine in u2), the leg obeys the rigid pendulum
    // I_ankle θ̈1 = m g h sin θ1 + u1 at any lean angle.
    let mut rng = ChaCha8Rng::seed_from_u64(4);
    for body in presets() {
        let (m, h, i_ankle) = locked_pendulum(&body);
        for _ in 0..100 {
            let th1 = rng.random_range(-0.5..=0.5);
            let w1 = rng.random_range(-2.0..=2.0);
            let u1 = rng.random_range(-100.0..=100.0);
            let x = Vector4::new(th1, 0.0, w1, 0.0);
            let a0 = accelerations(&body, &x, &Vector2::new(u1, 0.0));
            let a1 = accelerations(&body, &x, &Vector2::new(u1, 1.0));
            let u2 = -a0[1] / (a1[1] - a0[1]);
            let a = accelerations(&body, &x, &Vector2::new(u1, u2));
            assert!(
                a[1].abs() <= 1e-10,
                "{}: hip not held, θ̈2 = {}",
                body.name,
                a[1]
            );
            let want = (m * body.gravity * h * th1.sin() + u1) / i_ankle;
            assert!(
                (a[0] - want).abs() <= LOCK_TOL_REL * (want.abs() + 1.0),
                "{}: θ̈1 = {} vs pendulum {want}",
                body.name,
                a[0]
            );
        }
    }
}

#[test]
fn hip_locked_linearization_growth_rate() {
    // Locked subsystem of the linearization. With Bl = M0⁻¹ (lower block of B) and
    // K = M0⁻¹ G (lower-left block of A), q̈ = K q + Bl u. Holding θ2 = 0 needs
    //   0 = θ̈2 = K21 θ1 + Bl21 u1 + Bl22 u2   =>   u2 = -(K21 θ1 + Bl21 u1) / Bl22,
    // and then
    //   θ̈1 = (K11 - Bl12 K21 / Bl22) θ1 + (Bl11 - Bl12 Bl21 / Bl22) u1.
    // Since Bl = M0⁻¹ and K = Bl G: Bl11 - Bl12 Bl21/Bl22 = 1/M0_11 (Schur complement of the
    // inverse) and K11 - Bl12 K21/Bl22 = G11 (Bl11 - Bl12 Bl21/Bl22) = G11 / M0_11, with
    // G11 = g (m1 k1 + m2 (L1 + k2)) = m g h and M0_11 = I_ankle. So the growth rate must be
    // sqrt(m g h / I_ankle) and the input gain 1 / I_ankle.
    for body in presets() {
        let lin = LinearModel::linearize(&body).unwrap();
        let (m, h, i_ankle) = locked_pendulum(&body);
        let k = |i: usize, j: usize| lin.a[(2 + i, j)];
        let bl = |i: usize, j: usize| lin.b[(2 + i, j)];
        let rate2 = k(0, 0) - bl(0, 1) * k(1, 0) / bl(1, 1);
        let gain = bl(0, 0) - bl(0, 1) * bl(1, 0) / bl(1, 1);
        let want = m * body.gravity * h / i_ankle;
        assert!(
            (rate2 - want).abs() <= LOCK_TOL_REL * want,
            "{}: {rate2} vs {want}",
            body.name
        );
        assert!(
            (gain * i_ankle - 1.0).abs() <= LOCK_TOL_REL,
            "{}: gain {gain}",
            body.name
        );
        // The locked rate² is a Rayleigh quotient of G v = λ² M0 v (both symmetric, M0 SPD),
        // so it lies between the two eigenvalues λ² of K: strictly, since e1 is no eigenvector.
        let modes = lin.modes();
        assert!(
            modes[1].lambda_squared < want && want < modes[0].lambda_squared,
            "{}: {want} not inside {modes:?}",
            body.name
        );
    }
}

// ---------------------------------------------------------------------------------------------
// Linearization against central finite differences
// ---------------------------------------------------------------------------------------------

/// Step for angles (rad) and rates (rad/s).
const H_STATE: f64 = 1e-6;
/// Step for torques, N m: relative to the torque scale M g L ~ 1e3 N m it is 1e-6 like the
/// state step.
const H_TORQUE: f64 = 1e-3;
/// Central differences err by h²/6 |f'''| (truncation) + ~eps |f| / h (round-off). About
/// upright |f(±h e_j)| ~ |J| h, so the round-off is ~eps |J|, and the third derivatives are
/// those of sin/cos terms, |f'''| ~ |J|: total ~1e-12 |J|. Relative to the largest entry of
/// each matrix we allow 1e-8; any wrong coefficient (e.g. dropping I2 from M12, a 1 %
/// change) is 6 orders above that.
const FD_TOL_REL: f64 = 1e-8;

fn max_abs<I: IntoIterator<Item = f64>>(it: I) -> f64 {
    it.into_iter().fold(0.0, |m, v| m.max(v.abs()))
}

/// Central differences of `f` at `(x0, u0)` along each state (step [`H_STATE`]) and each
/// torque (step [`H_TORQUE`]): `(f(x0 + h e_j) − f(x0 − h e_j)) / 2h`.
fn central_differences<T>(
    f: impl Fn(&State, &Input) -> T,
    x0: &State,
    u0: &Input,
) -> ([T; 4], [T; 2])
where
    T: std::ops::Sub<Output = T> + std::ops::Div<f64, Output = T>,
{
    let dx = std::array::from_fn(|j| {
        let mut e = State::zeros();
        e[j] = H_STATE;
        (f(&(x0 + e), u0) - f(&(x0 - e), u0)) / (2.0 * H_STATE)
    });
    let du = std::array::from_fn(|j| {
        let mut e = Input::zeros();
        e[j] = H_TORQUE;
        (f(x0, &(u0 + e)) - f(x0, &(u0 - e))) / (2.0 * H_TORQUE)
    });
    (dx, du)
}

#[test]
fn state_space_matrices_match_finite_differences() {
    for body in presets() {
        let lin = LinearModel::linearize(&body).unwrap();
        let x0 = State::zeros();
        let u0 = Input::zeros();
        let (dx, du) = central_differences(|x, u| derivative(&body, x, u), &x0, &u0);
        let a_fd = Matrix4::from_columns(&dx);
        let b_fd = Matrix4x2::from_columns(&du);
        let sa = max_abs(lin.a.iter().copied());
        let sb = max_abs(lin.b.iter().copied());
        assert!(
            (a_fd - lin.a).amax() <= FD_TOL_REL * sa,
            "{}:\nA = {}\nFD = {}",
            body.name,
            lin.a,
            a_fd
        );
        assert!(
            (b_fd - lin.b).amax() <= FD_TOL_REL * sb,
            "{}:\nB = {}\nFD = {}",
            body.name,
            lin.b,
            b_fd
        );
        // The structure is exact: upper blocks [0, I] and [0].
        for i in 0..2 {
            for j in 0..4 {
                assert_eq!(lin.a[(i, j)], if j == i + 2 { 1.0 } else { 0.0 });
            }
            assert_eq!(lin.b[(i, 0)], 0.0);
            assert_eq!(lin.b[(i, 1)], 0.0);
        }
    }
}

#[test]
fn cop_rows_match_finite_differences() {
    for body in presets() {
        let lin = LinearModel::linearize(&body).unwrap();
        let x0 = State::zeros();
        let u0 = Input::zeros();
        // Equilibrium COP: the nonlinear COP at rest upright, and m0 x_f / M.
        let cop0 = cop_foot_balance(&body, &x0, &u0);
        let want0 = body.foot.mass * body.foot.com_x / body.total_mass();
        assert!((cop0 - lin.cop_equilibrium).abs() <= 1e-15, "{}", body.name);
        assert!((cop0 - want0).abs() <= 1e-15, "{}", body.name);
        let (dx, du) = central_differences(|x, u| cop_foot_balance(&body, x, u), &x0, &u0);
        let c_fd = RowVector4::from(dx);
        let d_fd = RowVector2::from(du);
        // COP ~ 1e-2 m, so the round-off eps |COP| / h ~ 2e-12 m/rad, well inside.
        let sc = max_abs(lin.c.iter().copied());
        let sd = max_abs(lin.d.iter().copied());
        assert!(
            (c_fd - lin.c).amax() <= FD_TOL_REL * sc,
            "{}: C = {} FD = {}",
            body.name,
            lin.c,
            c_fd
        );
        assert!(
            (d_fd - lin.d).amax() <= FD_TOL_REL * sd,
            "{}: D = {} FD = {}",
            body.name,
            lin.d,
            d_fd
        );
        // The COP does not depend on the rates to first order (centripetal terms are quadratic).
        assert_eq!(lin.c[2], 0.0);
        assert_eq!(lin.c[3], 0.0);
        // Sign: a positive (dorsiflexing, forward-pushing) ankle torque moves the COP back.
        assert!(lin.d[0] < 0.0, "{}: D = {}", body.name, lin.d);
    }
}
