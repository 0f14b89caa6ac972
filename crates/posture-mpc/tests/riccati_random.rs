//! Riccati solvers on seeded random stabilizable systems of sizes 2 to 200.
//!
//! Each check is computed here from the returned `X` (not from the solver's own residual):
//! the relative residual `‖RHS − X‖_F / (sum of the Frobenius norms of the terms)`, exact
//! symmetry, positive semidefiniteness, closed-loop stability, and for small sizes agreement
//! with an independent method (the Riccati difference equation iterated to its limit).

use faer::linalg::solvers::Solve;
use faer::{Mat, MatRef, Side};
use posture_mpc::riccati::{solve_care, solve_dare, CareSolution, DareSolution, RiccatiSettings};
use posture_mpc::MpcError;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};

/// Residual bound `RESIDUAL_FACTOR · n · ε · κ`. Evaluating the residual terms costs
/// `O(n ε)`; the gain solve adds the 2-norm condition number of the matrix it is solved with,
/// `S = R + BᵀXB` (DARE) or `R` (CARE). For the DARE (Newton-polished to rounding level)
/// `κ = κ₂(S)`. For the CARE a forward error `E` in `X` is seen through the closed loop,
/// `AclᵀE + E Acl`, and the Lyapunov solves of the polishing lose accuracy with the
/// non-normality of `Acl = A − BK`, so `κ = κ₂(R) · (1 + ‖BK‖_F / ‖A‖_F)²` (the weakly
/// controllable random systems below reach `‖X‖ ~ 1e10`). The tests print the observed worst
/// ratio `residual / (n ε κ)` (about 3 for the DARE); `RESIDUAL_FACTOR = 100` is headroom
/// over it, orders of magnitude below the residual of a wrong solution.
const RESIDUAL_FACTOR: f64 = 100.0;

/// `X` must be PSD up to `PSD_FACTOR · n · ε · ‖X‖_F` (rounding of a PSD matrix).
const PSD_FACTOR: f64 = 100.0;

/// Agreement of SDA with the limit of the Riccati difference equation on small systems:
/// both are accurate to `O(ε κ)`; the recursion is stopped at relative change `1e-15`, so
/// `1e-9` leaves room for the conditioning of these random problems.
const AGREE_TOL: f64 = 1e-9;

fn randn(rng: &mut ChaCha8Rng, r: usize, c: usize, scale: f64) -> Mat<f64> {
    Mat::from_fn(r, c, |_, _| {
        let v: f64 = StandardNormal.sample(rng);
        v * scale
    })
}

struct Problem {
    a: Mat<f64>,
    b: Mat<f64>,
    q: Mat<f64>,
    r: Mat<f64>,
    n: Mat<f64>,
}

impl Problem {
    /// [`solve_dare`] of this problem (`cross`: with `N`, else `N = 0`), default settings.
    fn dare(&self, cross: bool) -> Result<DareSolution, MpcError> {
        let n = cross.then(|| self.n.as_ref());
        let (a, b, q, r) = (
            self.a.as_ref(),
            self.b.as_ref(),
            self.q.as_ref(),
            self.r.as_ref(),
        );
        solve_dare(a, b, q, r, n, &RiccatiSettings::default())
    }

    /// [`solve_care`] of this problem with `N`, default settings.
    fn care(&self) -> Result<CareSolution, MpcError> {
        let (a, b, q, r) = (
            self.a.as_ref(),
            self.b.as_ref(),
            self.q.as_ref(),
            self.r.as_ref(),
        );
        solve_care(
            a,
            b,
            q,
            r,
            Some(self.n.as_ref()),
            &RiccatiSettings::default(),
        )
    }
}

/// A random problem of the LQR's form: `Q = CᵀC`, `N = CᵀD`, `R = DᵀD + I`. `A` has
/// spectral radius about `radius` (so it is unstable for `radius > 1`); random `B` makes
/// `(A, B)` controllable with probability one.
fn random_problem(seed: u64, n: usize, radius: f64) -> Problem {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let m = 1 + n / 10;
    let p = 1 + n / 2;
    let a = randn(&mut rng, n, n, radius / (n as f64).sqrt());
    let b = randn(&mut rng, n, m, 1.0);
    let c = randn(&mut rng, p, n, 1.0);
    let d = randn(&mut rng, p, m, 0.3);
    let q = c.transpose() * &c;
    let nn = c.transpose() * &d;
    let r = d.transpose() * &d + Mat::<f64>::identity(m, m);
    Problem { a, b, q, r, n: nn }
}

/// A random 4-state unstable plant with `n_s` sensory and `n_a` motor delay steps, augmented
/// as in the posture problem (dimension `4(n_s + 1) + 2 n_a`), cost on the current state
/// and the oldest command (so `Q` has rank 4..6 and `A` many zero eigenvalues).
fn random_delay_problem(seed: u64, n_s: usize, n_a: usize) -> Problem {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let a4 = &Mat::<f64>::identity(4, 4) + randn(&mut rng, 4, 4, 0.05);
    let b4 = randn(&mut rng, 4, 2, 0.05);
    let nz = 4 * (n_s + 1) + 2 * n_a;
    let xk = 4 * n_s; // offset of x(k)
    let uo = 4 * (n_s + 1); // offset of the oldest command
    let mut a = Mat::<f64>::zeros(nz, nz);
    let mut b = Mat::<f64>::zeros(nz, 2);
    for i in 0..4 * n_s {
        a[(i, i + 4)] = 1.0;
    }
    for i in 0..4 {
        for j in 0..4 {
            a[(xk + i, xk + j)] = a4[(i, j)];
        }
    }
    if n_a == 0 {
        for i in 0..4 {
            for j in 0..2 {
                b[(xk + i, j)] = b4[(i, j)];
            }
        }
    } else {
        for i in 0..4 {
            for j in 0..2 {
                a[(xk + i, uo + j)] = b4[(i, j)];
            }
        }
        for i in 0..2 * (n_a - 1) {
            a[(uo + i, uo + i + 2)] = 1.0;
        }
        b[(nz - 2, 0)] = 1.0;
        b[(nz - 1, 1)] = 1.0;
    }
    let c4 = randn(&mut rng, 1, 4, 1.0);
    let d4 = randn(&mut rng, 1, 2, 0.1);
    let mut c = Mat::<f64>::zeros(1, nz);
    let mut d = Mat::<f64>::zeros(1, 2);
    for j in 0..4 {
        c[(0, xk + j)] = c4[(0, j)];
    }
    for j in 0..2 {
        if n_a == 0 {
            d[(0, j)] = d4[(0, j)];
        } else {
            c[(0, uo + j)] = d4[(0, j)];
        }
    }
    let w = 10.0;
    let q = faer::Scale(w) * (c.transpose() * &c);
    let nn = faer::Scale(w) * (c.transpose() * &d);
    let r = faer::Scale(w) * (d.transpose() * &d) + Mat::<f64>::identity(2, 2);
    Problem { a, b, q, r, n: nn }
}

fn cond2(m: MatRef<'_, f64>) -> f64 {
    let s = m.singular_values().unwrap();
    s[0] / s[s.len() - 1]
}

fn min_eig(m: MatRef<'_, f64>) -> f64 {
    m.self_adjoint_eigenvalues(Side::Lower)
        .unwrap()
        .into_iter()
        .fold(f64::INFINITY, f64::min)
}

/// Independent DARE residual, relative to the size of the terms, and `κ₂(R + BᵀXB)`.
fn dare_residual(p: &Problem, x: &Mat<f64>) -> (f64, f64) {
    let s = &p.r + p.b.transpose() * (x * &p.b);
    let l = p.b.transpose() * (x * &p.a) + p.n.transpose();
    let k = s.partial_piv_lu().solve(&l);
    let axa = p.a.transpose() * (x * &p.a);
    let lk = l.transpose() * &k;
    let res = (&axa - &lk + &p.q - x).norm_l2();
    (
        res / (p.q.norm_l2() + axa.norm_l2() + lk.norm_l2()),
        cond2(s.as_ref()),
    )
}

/// Independent CARE residual, relative to the size of the terms, and the `κ` of
/// [`RESIDUAL_FACTOR`].
fn care_residual(p: &Problem, x: &Mat<f64>) -> (f64, f64) {
    let xbn = x * &p.b + &p.n;
    let k = p.r.partial_piv_lu().solve(xbn.transpose());
    let xa = x * &p.a;
    let lk = &xbn * &k;
    let res = (xa.transpose() + &xa - &lk + &p.q).norm_l2();
    let nonnormal = 1.0 + (&p.b * &k).norm_l2() / p.a.norm_l2();
    (
        res / (p.q.norm_l2() + 2.0 * xa.norm_l2() + lk.norm_l2()),
        cond2(p.r.as_ref()) * nonnormal * nonnormal,
    )
}

fn asymmetry(x: &Mat<f64>) -> f64 {
    (x - x.transpose()).norm_l2() / x.norm_l2()
}

/// The Riccati difference equation from `P = 0`, iterated to its limit (linear convergence
/// at rate `ρ²`); used only for small, well-damped problems.
fn riccati_recursion(p: &Problem) -> Mat<f64> {
    let n = p.a.nrows();
    let mut x = Mat::<f64>::zeros(n, n);
    for _ in 0..200_000 {
        let s = &p.r + p.b.transpose() * (&x * &p.b);
        let l = p.b.transpose() * (&x * &p.a) + p.n.transpose();
        let k = s.partial_piv_lu().solve(&l);
        let mut xn = p.a.transpose() * (&x * &p.a) - l.transpose() * &k + &p.q;
        xn = faer::Scale(0.5) * (&xn + xn.transpose());
        let change = (&xn - &x).norm_l2() / xn.norm_l2();
        x = xn;
        if change < 1e-15 {
            break;
        }
    }
    x
}

fn check_dare(label: &str, p: &Problem) -> f64 {
    let n = p.a.nrows();
    let s = p.dare(true).unwrap_or_else(|e| panic!("{label}: {e}"));
    let (res, kappa) = dare_residual(p, &s.x);
    let bound = RESIDUAL_FACTOR * n as f64 * f64::EPSILON * kappa;
    assert!(
        res <= bound,
        "{label}: residual {res:e} > {bound:e} (κ = {kappa:e})"
    );
    assert!(asymmetry(&s.x) <= f64::EPSILON, "{label}: asymmetric X");
    let me = min_eig(s.x.as_ref());
    assert!(
        me >= -PSD_FACTOR * n as f64 * f64::EPSILON * s.x.norm_l2(),
        "{label}: X not PSD ({me:e})"
    );
    assert!(
        s.spectral_radius() < 1.0,
        "{label}: ρ = {}",
        s.spectral_radius()
    );
    assert_eq!(s.closed_loop_eigenvalues.len(), n);
    res / (n as f64 * f64::EPSILON * kappa)
}

#[test]
fn dare_random_dense_sizes_2_to_200() {
    let mut worst: f64 = 0.0;
    for (i, &n) in [2usize, 3, 5, 8, 13, 21, 34, 55, 89, 144, 200]
        .iter()
        .enumerate()
    {
        for (j, &radius) in [0.8, 1.3].iter().enumerate() {
            let p = random_problem(1000 + 10 * i as u64 + j as u64, n, radius);
            worst = worst.max(check_dare(&format!("n={n} radius={radius}"), &p));
        }
    }
    eprintln!("worst residual / (n ε κ) = {worst:.3}");
}

#[test]
fn dare_random_delay_augmented() {
    let mut worst: f64 = 0.0;
    for (i, &(n_s, n_a)) in [
        (0, 0),
        (0, 1),
        (1, 0),
        (1, 1),
        (3, 2),
        (10, 10),
        (30, 30),
        (5, 60),
    ]
    .iter()
    .enumerate()
    {
        let p = random_delay_problem(2000 + i as u64, n_s, n_a);
        worst = worst.max(check_dare(&format!("n_s={n_s} n_a={n_a}"), &p));
    }
    eprintln!("worst residual / (n ε κ) = {worst:.3}");
}

#[test]
fn dare_agrees_with_riccati_recursion() {
    for (i, &n) in [2usize, 3, 4, 6, 10].iter().enumerate() {
        let p = random_problem(3000 + i as u64, n, 1.2);
        let s = p.dare(true).unwrap();
        let x = riccati_recursion(&p);
        let d = (&s.x - &x).norm_l2() / x.norm_l2();
        assert!(d < AGREE_TOL, "n={n}: SDA vs recursion {d:e}");
    }
}

#[test]
fn dare_zero_state_weight_unstable_plant() {
    // Q = 0, N = 0: every unstable mode is unobservable; the answer is the minimum-energy
    // stabilizing controller (restart + Newton path). It must stabilize and satisfy the DARE.
    for (i, &n) in [2usize, 5, 20].iter().enumerate() {
        let mut p = random_problem(4000 + i as u64, n, 1.4);
        p.q = Mat::zeros(n, n);
        p.n = Mat::zeros(n, p.b.ncols());
        let s = p.dare(false).unwrap_or_else(|e| panic!("n={n}: {e}"));
        assert!(s.spectral_radius() < 1.0);
        let (res, kappa) = dare_residual(&p, &s.x);
        assert!(
            res <= RESIDUAL_FACTOR * n as f64 * f64::EPSILON * kappa,
            "n={n}: {res:e}"
        );
    }
}

#[test]
fn care_random_sizes_2_to_200() {
    let mut worst: f64 = 0.0;
    for (i, &n) in [2usize, 3, 5, 8, 13, 34, 89, 200].iter().enumerate() {
        for (j, &shift) in [-1.0, 0.5].iter().enumerate() {
            let mut p = random_problem(5000 + 10 * i as u64 + j as u64, n, 1.0);
            for k in 0..n {
                p.a[(k, k)] += shift;
            }
            let s = p.care().unwrap_or_else(|e| panic!("n={n}: {e}"));
            let (res, kappa) = care_residual(&p, &s.x);
            let ratio = res / (n as f64 * f64::EPSILON * kappa);
            worst = worst.max(ratio);
            assert!(
                ratio <= RESIDUAL_FACTOR,
                "n={n} shift={shift}: residual {res:e}"
            );
            assert!(asymmetry(&s.x) <= f64::EPSILON);
            assert!(min_eig(s.x.as_ref()) >= -PSD_FACTOR * n as f64 * f64::EPSILON * s.x.norm_l2());
            assert!(s.spectral_abscissa() < 0.0);
        }
    }
    eprintln!("worst residual / (n ε κ) = {worst:.3}");
}
