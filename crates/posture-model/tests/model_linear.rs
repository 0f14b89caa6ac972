//! Independent checks of the units, poles and modes (`linear`) and of the exact ZOH
//! discretization (`discrete`), issue #2:
//!
//! - `Units` conversions invert each other and have the right direction;
//! - SI and dimensionless models: poles_nd = β poles_si, the blocks scale as derived here, a
//!   dimensionless simulation is the SI one in other units, and nondimensional -> dimensional
//!   round-trips to round-off;
//! - poles and modes against a closed-form eigen-decomposition of the 2x2 `K = M0⁻¹ G`;
//! - ZOH `Ā, B̄` for dt = 0.01 s and 0.1 s, SI and dimensionless, against (a) composite Simpson
//!   quadrature of `e^{As} B` with `e^{As}` from a Taylor series written here, (b) a fine RK4 of
//!   the linear ODE with the input held, (c) the cosh/sinh closed form of `e^{At}` for
//!   `A = [[0, I], [K, 0]]`, and (d) `B̄ = A⁻¹ (Ā - I) B` (the first paper's formula, corrected).

use nalgebra::{Matrix2, Matrix4, Matrix4x2, Vector2, Vector4};
use posture_model::{Body, DiscreteModel, LinearModel, ModelError, UnitSystem, Units};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn presets() -> [Body; 3] {
    [Body::li2012(), Body::winter(), Body::mihelj2003()]
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs().max(f64::MIN_POSITIVE)
}

// ---------------------------------------------------------------------------------------------
// Units and the dimensionless model
// ---------------------------------------------------------------------------------------------

/// One multiplication and one division by the same factor: at most 2 ulp.
const ROUND_TRIP_TOL: f64 = 4.0 * f64::EPSILON;

#[test]
fn units_are_the_papers_and_invert_each_other() {
    let mut rng = ChaCha8Rng::seed_from_u64(20);
    for body in presets() {
        let u = Units::of(&body);
        // β = sqrt(L / g), torque unit M g L, length unit L (written out here).
        let m = body.leg.mass + body.trunk.mass + body.foot.mass;
        assert!(rel(u.beta * u.beta, body.height / body.gravity) <= ROUND_TRIP_TOL);
        assert!(rel(u.torque, m * body.gravity * body.height) <= ROUND_TRIP_TOL);
        assert_eq!(u.length, body.height);
        for _ in 0..100 {
            let mut r = |a: f64| rng.random_range(-a..=a);
            let x = Vector4::new(r(0.3), r(0.3), r(2.0), r(2.0));
            let v = Vector2::new(r(100.0), r(100.0));
            let (t, cop) = (r(10.0), r(0.2));
            let close = |a: f64, b: f64| (a - b).abs() <= ROUND_TRIP_TOL * b.abs();
            for (a, b) in u.state_from_nd(&u.state_to_nd(&x)).iter().zip(x.iter()) {
                assert!(close(*a, *b));
            }
            for (a, b) in u.state_to_nd(&u.state_from_nd(&x)).iter().zip(x.iter()) {
                assert!(close(*a, *b));
            }
            for (a, b) in u.input_from_nd(&u.input_to_nd(&v)).iter().zip(v.iter()) {
                assert!(close(*a, *b));
            }
            assert!(close(u.time_from_nd(u.time_to_nd(t)), t));
            assert!(close(u.time_to_nd(u.time_from_nd(t)), t));
            assert!(close(u.cop_from_nd(u.cop_to_nd(cop)), cop));
            assert!(close(u.cop_to_nd(u.cop_from_nd(cop)), cop));
            // Direction: angles unchanged, rates per τ = β × rates per s, τ = t / β,
            // torques / (M g L), COP / L.
            let xn = u.state_to_nd(&x);
            assert_eq!((xn[0], xn[1]), (x[0], x[1]));
            assert!(close(xn[2], x[2] * u.beta) && close(xn[3], x[3] * u.beta));
            assert!(close(u.time_to_nd(t), t / u.beta));
            assert!(close(u.input_to_nd(&v)[0], v[0] / u.torque));
            assert!(close(u.cop_to_nd(cop), cop / body.height));
        }
    }
}

/// Matrices after one scaling each way: a few ulp relative to each entry's size.
const SCALE_TOL: f64 = 1e-14;

fn assert_close_mat<const R: usize, const C: usize>(
    a: &nalgebra::SMatrix<f64, R, C>,
    b: &nalgebra::SMatrix<f64, R, C>,
    tol: f64,
    what: &str,
) {
    let scale = b.amax().max(f64::MIN_POSITIVE);
    assert!(
        (a - b).amax() <= tol * scale,
        "{what}: |diff| = {:e}\n{a}\nvs\n{b}",
        (a - b).amax() / scale
    );
}

#[test]
fn dimensionless_blocks_scale_as_derived() {
    // x_nd = T x with T = diag(1, 1, β, β), u_nd = u / (M g L), τ = t / β: then
    // dx_nd/dτ = β T ẋ, so the lower blocks become β² K and β² (M g L) M0⁻¹, and
    // COP / L = (C x + D u) / L gives C_nd = [C_θ / L, 0] and D_nd = D (M g L) / L = M g D.
    for body in presets() {
        let si = LinearModel::linearize(&body).unwrap();
        let u = Units::of(&body);
        let nd = si.nondimensional(&u).unwrap();
        assert_eq!(nd.units, UnitSystem::Dimensionless);
        let b2 = u.beta * u.beta;
        let mut a_want = Matrix4::zeros();
        a_want
            .fixed_view_mut::<2, 2>(0, 2)
            .copy_from(&Matrix2::identity());
        a_want
            .fixed_view_mut::<2, 2>(2, 0)
            .copy_from(&(si.a.fixed_view::<2, 2>(2, 0) * b2));
        assert_close_mat(&nd.a, &a_want, SCALE_TOL, "A_nd");
        let b_want = si.b * (b2 * body.total_mass() * body.gravity * body.height);
        assert_close_mat(&nd.b, &b_want, SCALE_TOL, "B_nd");
        for j in 0..2 {
            assert!(rel(nd.c[j], si.c[j] / body.height) <= SCALE_TOL);
            assert!(rel(nd.d[j], si.d[j] * body.total_mass() * body.gravity) <= SCALE_TOL);
        }
        assert_eq!((nd.c[2], nd.c[3]), (0.0, 0.0));
        assert!(rel(nd.cop_equilibrium, si.cop_equilibrium / body.height) <= SCALE_TOL);
        // The dimensionless matrices depend only on the fractions: B_nd = (M0 / M L²)⁻¹.
        let m0 = posture_model::dynamics::mass_matrix(&body, 0.0)
            / (body.total_mass() * body.height * body.height);
        let bl = nd.b.fixed_view::<2, 2>(2, 0).into_owned() * m0;
        assert_close_mat(&bl, &Matrix2::identity(), 1e-13, "B_nd M0/(M L²)");
    }
}

#[test]
fn poles_scale_by_beta_and_round_trip() {
    /// Eigenvalues of a 4x4 from nalgebra's Schur: backward stable, ~1e-14 relative to ‖A‖.
    const POLE_TOL: f64 = 1e-12;
    for body in presets() {
        let si = LinearModel::linearize(&body).unwrap();
        let u = Units::of(&body);
        let nd = si.nondimensional(&u).unwrap();
        let (ps, pn) = (si.poles(), nd.poles());
        assert_eq!(ps.len(), 4);
        for (s, n) in ps.iter().zip(pn.iter()) {
            assert!(
                (n - s * u.beta).norm() <= POLE_TOL * ps[0].norm() * u.beta,
                "{}: {n} vs β {s}",
                body.name
            );
        }
        let back = nd.dimensional(&u).unwrap();
        assert_eq!(back.units, UnitSystem::Si);
        assert_close_mat(&back.a, &si.a, SCALE_TOL, "A round trip");
        assert_close_mat(&back.b, &si.b, SCALE_TOL, "B round trip");
        assert_close_mat(&back.c, &si.c, SCALE_TOL, "C round trip");
        assert_close_mat(&back.d, &si.d, SCALE_TOL, "D round trip");
        assert!(rel(back.cop_equilibrium, si.cop_equilibrium) <= SCALE_TOL);
        // Converting twice in the same direction is refused.
        assert!(matches!(
            nd.nondimensional(&u),
            Err(ModelError::InvalidParameter(
                posture_model::InvalidParameter { .. }
            ))
        ));
        assert!(matches!(
            si.dimensional(&u),
            Err(ModelError::InvalidParameter(
                posture_model::InvalidParameter { .. }
            ))
        ));
    }
}

#[test]
fn dimensionless_simulation_is_the_si_one_in_other_units() {
    // The same physical run (dt = 0.01 s, 300 steps, random held torques) in both unit
    // systems: x_nd(k) = T x_si(k), COP_nd = COP_si / L. This catches a scale error in B_nd or
    // D_nd that the poles cannot see. The open loop grows by up to e^{16 * 3} (li2012), so
    // compare relative to the running state norm; tolerance: 300 steps of ~1e-15 relative
    // error amplified by the non-normality of Ā (~10): 1e-11.
    const SIM_TOL: f64 = 1e-11;
    let mut rng = ChaCha8Rng::seed_from_u64(21);
    for body in presets() {
        let u = Units::of(&body);
        let si = LinearModel::linearize(&body).unwrap();
        let nd = si.nondimensional(&u).unwrap();
        let dt = 0.01;
        let ds = si.discretize(dt).unwrap();
        let dn = nd.discretize(u.time_to_nd(dt)).unwrap();
        let mut xs = Vector4::new(0.01, -0.02, 0.0, 0.05);
        let mut xn = u.state_to_nd(&xs);
        for _ in 0..300 {
            let v = Vector2::new(
                rng.random_range(-50.0..=50.0),
                rng.random_range(-50.0..=50.0),
            );
            let (cs, cn) = (
                ds.cop_deviation(&xs, &v),
                dn.cop_deviation(&xn, &u.input_to_nd(&v)),
            );
            let cop_scale = (ds.c.abs() * xs.abs())[0] + (ds.d.abs() * v.abs())[0];
            assert!(
                (u.cop_from_nd(cn) - cs).abs() <= SIM_TOL * cop_scale,
                "{}",
                body.name
            );
            xs = ds.step(&xs, &v);
            xn = dn.step(&xn, &u.input_to_nd(&v));
            let d = u.state_from_nd(&xn) - xs;
            assert!(
                d.amax() <= SIM_TOL * xs.amax(),
                "{}: {xs} vs {}",
                body.name,
                u.state_from_nd(&xn)
            );
        }
    }
}

// ---------------------------------------------------------------------------------------------
// Closed-form eigen-decomposition of K
// ---------------------------------------------------------------------------------------------

/// Eigen-decomposition of the 2x2 `K` written here: eigenvalues μ by the quadratic formula
/// (the smaller as det/μ1, free of cancellation), eigenvectors `(K12, μ - K11)` (valid since
/// K12 ≠ 0: the trunk couples to the ankle). Returns (μ, V) with V's columns the eigenvectors.
fn eig_k(k: &Matrix2<f64>) -> ([f64; 2], Matrix2<f64>) {
    let tr = k[(0, 0)] + k[(1, 1)];
    let det = k[(0, 0)] * k[(1, 1)] - k[(0, 1)] * k[(1, 0)];
    let mu1 = 0.5 * tr + (0.25 * tr * tr - det).sqrt();
    let mu2 = det / mu1;
    assert!(
        k[(0, 1)].abs() > 1e-3 * k.amax(),
        "K12 too small for this eigenvector formula"
    );
    let v = Matrix2::new(k[(0, 1)], k[(0, 1)], mu1 - k[(0, 0)], mu2 - k[(0, 0)]);
    ([mu1, mu2], v)
}

fn lower_left(a: &Matrix4<f64>) -> Matrix2<f64> {
    a.fixed_view::<2, 2>(2, 0).into_owned()
}

#[test]
fn poles_and_modes_match_closed_form() {
    /// 2x2 closed forms and 4x4 Schur: ~1e-14 relative; 1e-12 margin.
    const EIG_TOL: f64 = 1e-12;
    for body in presets() {
        for lin in [
            LinearModel::linearize(&body).unwrap(),
            LinearModel::linearize(&body)
                .unwrap()
                .nondimensional(&Units::of(&body))
                .unwrap(),
        ] {
            let k = lower_left(&lin.a);
            let (mu, v) = eig_k(&k);
            // Both eigenvalues positive: M0 and G are SPD (G: g [[p1, p2], [p2, p2]], p1 > p2 > 0),
            // so the upright is a saddle with two real unstable poles +sqrt(μ) and their mirrors.
            assert!(mu[0] > mu[1] && mu[1] > 0.0, "{}: μ = {mu:?}", body.name);
            let want = [mu[0].sqrt(), mu[1].sqrt(), -mu[1].sqrt(), -mu[0].sqrt()];
            let p = lin.poles();
            for (pi, wi) in p.iter().zip(want) {
                assert!(pi.im.abs() <= EIG_TOL * want[0], "{}: {p:?}", body.name);
                assert!(
                    (pi.re - wi).abs() <= EIG_TOL * want[0],
                    "{}: {p:?} vs {want:?}",
                    body.name
                );
            }
            let modes = lin.modes();
            for (i, m) in modes.iter().enumerate() {
                assert!(
                    rel(m.lambda_squared, mu[i]) <= EIG_TOL,
                    "{}: {m:?} vs {mu:?}",
                    body.name
                );
                let vi = v.column(i).normalize();
                let vi = if vi[0] < 0.0 { -vi } else { vi };
                let s = Vector2::new(m.shape[0], m.shape[1]);
                assert!((s.norm() - 1.0).abs() <= EIG_TOL);
                assert!(
                    (s - vi).amax() <= EIG_TOL,
                    "{}: shape {s} vs {vi}",
                    body.name
                );
                // And it is an eigenvector of K.
                assert!(
                    (k * s - s * mu[i]).amax() <= EIG_TOL * mu[0],
                    "{}",
                    body.name
                );
                // [v; ±λ v] is an eigenvector of A for ±λ.
                for sign in [1.0, -1.0] {
                    let lam = sign * mu[i].sqrt();
                    let e = Vector4::new(s[0], s[1], lam * s[0], lam * s[1]);
                    assert!(
                        (lin.a * e - e * lam).amax() <= EIG_TOL * mu[0],
                        "{}",
                        body.name
                    );
                }
            }
            // Ankle mode (slow) in phase, hip mode (fast) in anti-phase: the classic pair.
            assert!(
                modes[1].shape[1] > 0.0 && modes[0].shape[1] < 0.0,
                "{}: {modes:?}",
                body.name
            );
        }
    }
}

// ---------------------------------------------------------------------------------------------
// ZOH against independent routes
// ---------------------------------------------------------------------------------------------

/// e^{X} by its Taylor series, summed until the terms stop mattering. Used only for
/// ‖X‖ <= ~30 with the structure [[0, I s], [K s, 0]], whose powers grow like (sqrt(μ1) s)^n
/// (<= 1.7^n here), so the terms peak below ~3 and the cancellation error stays ~1e-15.
fn expm_taylor(x: &Matrix4<f64>) -> Matrix4<f64> {
    let mut sum = Matrix4::identity();
    let mut term = Matrix4::identity();
    for n in 1..200 {
        term = term * x / n as f64;
        sum += term;
        if term.amax() <= 1e-18 * sum.amax() {
            return sum;
        }
    }
    panic!("Taylor series did not converge");
}

/// Composite Simpson rule of ∫_0^dt e^{As} B ds with `n` (even) intervals.
fn bbar_simpson(a: &Matrix4<f64>, b: &Matrix4x2<f64>, dt: f64, n: usize) -> Matrix4x2<f64> {
    assert!(n.is_multiple_of(2));
    let h = dt / n as f64;
    let mut acc = Matrix4x2::zeros();
    for i in 0..=n {
        let w = if i == 0 || i == n {
            1.0
        } else if i % 2 == 1 {
            4.0
        } else {
            2.0
        };
        acc += expm_taylor(&(a * (i as f64 * h))) * b * w;
    }
    acc * (h / 3.0)
}

/// Fine RK4 of ẋ = A x + B u over dt from x0 with u held (n substeps).
fn rk4_linear(
    a: &Matrix4<f64>,
    b: &Matrix4x2<f64>,
    x0: &Vector4<f64>,
    u: &Vector2<f64>,
    dt: f64,
    n: usize,
) -> Vector4<f64> {
    let h = dt / n as f64;
    let f = |x: &Vector4<f64>| a * x + b * u;
    let mut x = *x0;
    for _ in 0..n {
        let k1 = f(&x);
        let k2 = f(&(x + k1 * (h / 2.0)));
        let k3 = f(&(x + k2 * (h / 2.0)));
        let k4 = f(&(x + k3 * h));
        x += (k1 + k2 * 2.0 + k3 * 2.0 + k4) * (h / 6.0);
    }
    x
}

/// e^{At} and ∫_0^t e^{As} ds B for A = [[0, I], [K, 0]], B = [[0], [Bl]], from K = V Λ V⁻¹
/// (Λ = diag μ, λ = sqrt μ):
///   e^{At} = [[cosh(√K t), √K⁻¹ sinh(√K t)], [√K sinh(√K t), cosh(√K t)]],
///   ∫_0^t e^{As} ds B = [[K⁻¹ (cosh(√K t) - I) Bl], [√K⁻¹ sinh(√K t) Bl]],
/// each function f(√K) = V f(√Λ) V⁻¹.
fn zoh_closed_form(a: &Matrix4<f64>, b: &Matrix4x2<f64>, t: f64) -> (Matrix4<f64>, Matrix4x2<f64>) {
    let (mu, v) = eig_k(&lower_left(a));
    let vinv = v.try_inverse().unwrap();
    let f = |g: &dyn Fn(f64) -> f64| v * Matrix2::new(g(mu[0]), 0.0, 0.0, g(mu[1])) * vinv;
    let ch = f(&|m: f64| (m.sqrt() * t).cosh());
    let sh_over = f(&|m: f64| (m.sqrt() * t).sinh() / m.sqrt());
    let sh_times = f(&|m: f64| (m.sqrt() * t).sinh() * m.sqrt());
    // (cosh - 1)/μ = 2 sinh²(λt/2)/μ, written without cancellation for small λt.
    let ch1_over = f(&|m: f64| 2.0 * (0.5 * m.sqrt() * t).sinh().powi(2) / m);
    let mut e = Matrix4::zeros();
    e.fixed_view_mut::<2, 2>(0, 0).copy_from(&ch);
    e.fixed_view_mut::<2, 2>(0, 2).copy_from(&sh_over);
    e.fixed_view_mut::<2, 2>(2, 0).copy_from(&sh_times);
    e.fixed_view_mut::<2, 2>(2, 2).copy_from(&ch);
    let bl = b.fixed_view::<2, 2>(2, 0).into_owned();
    let mut bb = Matrix4x2::zeros();
    bb.fixed_view_mut::<2, 2>(0, 0).copy_from(&(ch1_over * bl));
    bb.fixed_view_mut::<2, 2>(2, 0).copy_from(&(sh_over * bl));
    (e, bb)
}

/// Sampling intervals of issue #2, s.
const DTS: [f64; 2] = [0.01, 0.1];
/// Simpson intervals: error (dt/180) h⁴ |f⁗| with f⁗ ~ μ1² f: (λ1 h)⁴/180 < 1e-16 for
/// λ1 = 16 /s, h = 0.1 s / 2000. Round-off of the sum ~1e-15.
const SIMPSON_N: usize = 2000;
/// RK4 substeps: global error ~ (λ1 h)⁴ λ1 dt / 120 ~ 1e-13 at λ1 = 16 /s, h = 1e-4 s.
const RK4_N: usize = 1000;
/// Ā, B̄ against an independent route, relative to the matrix's largest entry. Observed:
/// Taylor, Simpson and the closed form agree with `discretize` to 1e-16..2e-15, the RK4 route
/// to <= 1e-13 (li2012 at dt = 0.1 s, its truncation error as estimated above). 1e-12 keeps a
/// factor 10 over the worst, while a wrong B̄ (the printed A⁻¹ (Ā - I)⁻¹ B, or B dt instead of
/// the integral: ~10 % off at dt = 0.1 s) or a wrong time scale fails by many orders.
const ZOH_TOL: f64 = 1e-12;

fn models(body: &Body) -> Vec<(LinearModel, f64, &'static str)> {
    // (model, time scale: 1 for SI, 1/β for dimensionless, label)
    let si = LinearModel::linearize(body).unwrap();
    let u = Units::of(body);
    let nd = si.nondimensional(&u).unwrap();
    vec![(si, 1.0, "SI"), (nd, 1.0 / u.beta, "dimensionless")]
}

fn discrete(lin: &LinearModel, dt: f64) -> DiscreteModel {
    let d = lin.discretize(dt).unwrap();
    assert_eq!(d.dt, dt);
    assert_eq!(d.units, lin.units);
    assert_eq!(
        (d.c, d.d, d.cop_equilibrium),
        (lin.c, lin.d, lin.cop_equilibrium)
    );
    d
}

#[test]
fn zoh_matches_quadrature_of_matrix_exponential() {
    for body in presets() {
        for (lin, scale, label) in models(&body) {
            for dt_s in DTS {
                let dt = dt_s * scale;
                let d = discrete(&lin, dt);
                let abar = expm_taylor(&(lin.a * dt));
                let bbar = bbar_simpson(&lin.a, &lin.b, dt, SIMPSON_N);
                let what = format!("{} {label} dt = {dt_s} s", body.name);
                assert_close_mat(&d.a, &abar, ZOH_TOL, &format!("Ā Taylor, {what}"));
                assert_close_mat(&d.b, &bbar, ZOH_TOL, &format!("B̄ Simpson, {what}"));
                // Not vacuous: B dt (rectangle rule) is clearly different at these steps.
                assert!((d.b - lin.b * dt).amax() > 1e-4 * d.b.amax(), "{what}");
            }
        }
    }
}

#[test]
fn zoh_matches_fine_rk4_with_held_input() {
    // Column by column: Ā e_j = x(dt) from x0 = e_j, u = 0; B̄ e_j = x(dt) from 0 with u = e_j;
    // and one random combination, for which the discrete step must give A x0 + B u.
    let mut rng = ChaCha8Rng::seed_from_u64(22);
    for body in presets() {
        for (lin, scale, label) in models(&body) {
            for dt_s in DTS {
                let dt = dt_s * scale;
                let d = discrete(&lin, dt);
                let mut abar = Matrix4::zeros();
                let mut bbar = Matrix4x2::zeros();
                for j in 0..4 {
                    let x0 = Vector4::ith(j, 1.0);
                    abar.set_column(
                        j,
                        &rk4_linear(&lin.a, &lin.b, &x0, &Vector2::zeros(), dt, RK4_N),
                    );
                }
                for j in 0..2 {
                    let u = Vector2::ith(j, 1.0);
                    bbar.set_column(
                        j,
                        &rk4_linear(&lin.a, &lin.b, &Vector4::zeros(), &u, dt, RK4_N),
                    );
                }
                let what = format!("{} {label} dt = {dt_s} s", body.name);
                assert_close_mat(&d.a, &abar, ZOH_TOL, &format!("Ā RK4, {what}"));
                assert_close_mat(&d.b, &bbar, ZOH_TOL, &format!("B̄ RK4, {what}"));
                let x0 = Vector4::from_fn(|_, _| rng.random_range(-0.1..=0.1));
                let u = Vector2::from_fn(|_, _| rng.random_range(-1.0..=1.0))
                    * d.b.amax().recip()
                    * 1e-2;
                let want = rk4_linear(&lin.a, &lin.b, &x0, &u, dt, RK4_N);
                let got = d.step(&x0, &u);
                assert!(
                    (got - want).amax() <= ZOH_TOL * want.amax(),
                    "{what}: {got} vs {want}"
                );
            }
        }
    }
}

#[test]
fn zoh_matches_cosh_sinh_closed_form() {
    for body in presets() {
        for (lin, scale, label) in models(&body) {
            for dt_s in DTS.iter().chain(&[1.0]) {
                let dt = dt_s * scale;
                let d = discrete(&lin, dt);
                let (e, bb) = zoh_closed_form(&lin.a, &lin.b, dt);
                let what = format!("{} {label} dt = {dt_s} s", body.name);
                assert_close_mat(&d.a, &e, ZOH_TOL, &format!("Ā closed form, {what}"));
                assert_close_mat(&d.b, &bb, ZOH_TOL, &format!("B̄ closed form, {what}"));
                // B̄ = A⁻¹ (Ā - I) B (A is invertible: K is).
                let ainv = lin.a.try_inverse().unwrap();
                let b2 = ainv * (d.a - Matrix4::identity()) * lin.b;
                assert_close_mat(&d.b, &b2, ZOH_TOL, &format!("A⁻¹(Ā - I)B, {what}"));
                // Spectral radius e^{λ1 dt}.
                let lam1 = lin.modes()[0].lambda_squared.sqrt();
                assert!(
                    rel(d.spectral_radius(), (lam1 * dt).exp()) <= ZOH_TOL,
                    "{what}"
                );
            }
        }
    }
}

#[test]
fn discretize_rejects_bad_dt() {
    let lin = LinearModel::linearize(&Body::default()).unwrap();
    for dt in [0.0, -0.01, f64::NAN, f64::INFINITY] {
        match lin.discretize(dt) {
            Err(ModelError::InvalidParameter(posture_model::InvalidParameter { name, .. })) => {
                assert_eq!(name, "dt")
            }
            other => panic!("dt = {dt}: {other:?}"),
        }
    }
}

/// `DiscreteModel::dimensionless` is exactly linearize -> nondimensional -> discretize(dt / β),
/// and a bad SI interval is an error that names `dt`.
#[test]
fn dimensionless_discrete_model_is_the_documented_chain() {
    for body in [Body::li2012(), Body::winter(), Body::mihelj2003()] {
        let units = Units::of(&body);
        let chain = LinearModel::linearize(&body)
            .unwrap()
            .nondimensional(&units)
            .unwrap()
            .discretize(units.time_to_nd(0.01))
            .unwrap();
        let (m, u) = posture_model::DiscreteModel::dimensionless(&body, 0.01).unwrap();
        assert_eq!(m, chain);
        assert_eq!(u, units);
    }
    for bad in [0.0, -0.01, f64::NAN] {
        match posture_model::DiscreteModel::dimensionless(&Body::default(), bad) {
            Err(posture_model::ModelError::InvalidParameter(posture_model::InvalidParameter {
                name,
                ..
            })) => assert_eq!(name, "dt"),
            other => panic!("dt = {bad}: {other:?}"),
        }
    }
}
