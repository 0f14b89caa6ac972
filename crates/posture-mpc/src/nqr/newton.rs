//! Damped Newton on the `(x, u)` trajectory with a Riccati-recursion KKT solve.
//!
//! # The Newton system
//!
//! The iterates are feasible (`x_{j+1} = a x_j + b u_j`, `x_0 = x0`), so the Newton direction
//! `(dx, du)` minimizes the second-order model of the cost subject to the linearized (here:
//! the same linear) dynamics with `dx_0 = 0`:
//!
//! ```text
//! min Σ_{j<N} [ ½ [dx;du]ᵀ H_j [dx;du] + g_jᵀ [dx;du] ] + ½ dx_Nᵀ H_N dx_N + g_Nᵀ dx_N
//! s.t. dx_{j+1} = a dx_j + b du_j,  dx_0 = 0,
//! ```
//!
//! with, for the stage COP `c_j = c x_j + d u_j` and `e = [cᵀ; dᵀ]` (6-vector),
//! `H_j = w_j e eᵀ + diag(0, 2 r1, 2 r2)`, `g_j = h_j e + [0; 2 R u_j]`,
//! `h_j = q p c_j^{p-1}`, `w_j = q p (p-1) c_j^{p-2} >= 0` (`p` even), and for the terminal
//! COP `c_N = c x_N`: `H_N = w_N cᵀc`, `g_N = h_N cᵀ`. The stage Hessian is rank one plus a
//! diagonal; the recursion uses the constant outer products `cᵀc`, `dᵀc`, `dᵀd` scaled by
//! `w_j` instead of forming it.
//!
//! # Backward Riccati recursion (O(N))
//!
//! From `V = H_N`, `v = g_N` and for `j = N-1 .. 0`:
//!
//! ```text
//! Q_xx = w cᵀc + aᵀVa,   Q_ux = w dᵀc + bᵀVa,   Q_uu = 2R + w dᵀd + bᵀVb,
//! q_x  = h cᵀ + aᵀv,     q_u  = h dᵀ + 2Ru_j + bᵀv,
//! K_j = -Q_uu⁻¹ Q_ux,    k_j = -Q_uu⁻¹ q_u,
//! V ← Q_xx + Q_uxᵀ K_j,   v ← q_x + Q_uxᵀ k_j.
//! ```
//!
//! `Q_uu >= 2 diag(r1, r2) > 0` whatever the COP (the quartic's curvature `w_j` vanishes at
//! `c_j = 0`, and nothing divides by it), so every step is well posed. The Newton decrement
//! is accumulated on the way: `λ² = -gᵀΔ = Σ_j k_jᵀ Q_uu k_j = Σ_j q_uᵀ Q_uu⁻¹ q_u >= 0`, a
//! sum of non-negative terms with no cancellation.
//!
//! Implementation (the recursion is a serial chain, so its latency, not its operation count,
//! sets the speed): `Q_uu⁻¹ = adj(Q_uu) / det` with one division per stage; everything not
//! scaled by `1/det` (`W = adj Q_ux`, `M = sym(Q_uxᵀ W)`) is computed while the division is in
//! flight, then `V ← Q_xx - M / det`, `K_j = -W / det`. `V` is kept exactly symmetric
//! (`(M + Mᵀ)/2` is bitwise symmetric; in modal coordinates `aᵀVa = V ∘ μμᵀ` is too): an
//! antisymmetric rounding part would grow by up to `ρ(a)²` per step with nothing to damp it
//! (25 per step for li2012 at dt = 0.1 s; without it the recursion breaks down within 25
//! steps). The recursion runs in the coordinates of a [`Transition`]: modal coordinates
//! `z = T⁻¹x` where `a = T diag(μ) T⁻¹` (the products with `a` become elementwise), or the
//! original ones (see `transition.rs`).
//!
//! # Forward pass
//!
//! `dx_0 = 0`, `du_j = K_j dx_j + k_j`, `dx_{j+1} = a dx_j + b du_j`: the feedback gains keep
//! the direction bounded on an unstable plant over a long horizon (an open-loop rollout of
//! the direction `du` through `a` would amplify rounding by `ρ(a)^N`, about `1e28` for
//! li2012 over 4 s at dt = 0.1 s).
//! Both `x` and `u` are updated along the direction, so the iterate stays feasible up to
//! rounding that is never re-amplified.
//!
//! # Line search
//!
//! Armijo backtracking on the true cost, `J(α) - J(0) <= -c1 α λ²`. The change
//! `J(α) - J(0)` is never the difference of two totals (so the test stays meaningful when
//! `λ²` is near the rounding level of `J`): for `p <= 4` it is the exact polynomial
//! `Σ_{k=1}^{p} C_k α^k` whose coefficients one pass over the stages collects
//! ([`Stage::line_polynomial`]), so a backtrack costs O(1); for `p >= 6` it is summed stage by
//! stage from the exact differences `q((c+αδc)^p - c^p)` and `r αδu (2u + αδu)`
//! ([`CopPower::diff`]) at each trial step.
//!
//! # Warm start
//!
//! The previous plan `(x^prev, u^prev)` is re-rolled from the new `x0` with feedback on the
//! deviation from it, `u_j = u^prev_o - K_cold (x_j - x^prev_o)`, with the cold-start (LQR)
//! gain, which keeps the re-roll bounded on the unstable plant. (The previous solve's own
//! Riccati gains are not used: near the quartic's dead zone, a plan close to zero, the COP
//! Hessian vanishes and those gains do not stabilize the plant.) The old stage `o` used at new stage `j` is the plain
//! shift `o = j + 1` up to the step `j*` at which the old plan is closest to rest
//! (`min_j ‖x^prev_j‖∞`, in the working coordinates), and `o = j` from there on: one step is
//! inserted at the rest point rather than at the end. The reason: with a COP-only cost the optimal plan ends by letting
//! the body fall along the COP-neutral direction (`c x ≈ 0`, the terminal cost does not
//! see it; the plan's last states reach ~10 rad for a 0.03 rad lean), and that end stays
//! attached to the horizon's end when the horizon moves. Shifting it by one step and
//! appending the LQR decision `-K_cold x_{N-1}` (the textbook shift) makes a start whose cost
//! is ~1e6 times the optimum and takes ~18 Newton iterations where a cold start takes 8; the
//! rest-point insertion starts within ~5e-3 relative of the optimum and takes ~5. When the
//! old plan is closest to rest at its end (`j* = N`) this is the textbook shift, with the
//! new last decision `-K_cold x_{N-1}`.
//!
//! # Allocation
//!
//! Every function here works on slices of buffers that [`super::NqrSolver::new`] allocates
//! once (the working-coordinate states in the solver, `commands` and `cops` in the solution;
//! `dx`, `du`, `dcop`, `gain`, `ff` in [`Workspace`]); the stage algebra uses nalgebra's
//! fixed-size (stack) types only; nothing is resized, collected or formatted; the cost trace
//! is a `Vec` reserved to `max_iterations + 1` when the settings are installed and only pushed
//! within that capacity. So nothing in the Newton solve loop allocates (and the test
//! `nqr_alloc` checks it: a counting global allocator sees no allocation during cold and warm
//! solves and controller calls).

use nalgebra::{Matrix2x4, Matrix4, RowVector4, Vector2, Vector4};
use posture_core::Cancel;

use super::problem::CopPower;
use super::settings::NqrSettings;
use super::solution::{NewtonOutcome, NewtonReport};
use super::transition::Transition;

/// The constant data of every stage, in the coordinates of the transition `T`.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Stage<T: Transition> {
    pub t: T,
    /// `cᵀ` as a column.
    pub c: Vector4<f64>,
    /// `dᵀ` as a column.
    pub d: Vector2<f64>,
    /// `cᵀc`.
    pub cc: Matrix4<f64>,
    /// `dᵀc` (2x4).
    pub dc: Matrix2x4<f64>,
    /// `dᵀd` entries `(00, 01, 11)`.
    pub dd: [f64; 3],
    /// `(r1, r2)`.
    pub r: Vector2<f64>,
    pub power: CopPower,
}

impl<T: Transition> Stage<T> {
    pub fn new(t: T, c: Vector4<f64>, d: Vector2<f64>, q: f64, r1: f64, r2: f64, p: u32) -> Self {
        Self {
            t,
            c,
            d,
            cc: c * c.transpose(),
            dc: d * c.transpose(),
            dd: [d[0] * d[0], d[0] * d[1], d[1] * d[1]],
            r: Vector2::new(r1, r2),
            power: CopPower { q, p },
        }
    }

    #[inline(always)]
    pub fn cop(&self, x: &Vector4<f64>, u: &Vector2<f64>) -> f64 {
        self.c.dot(x) + self.d.dot(u)
    }

    #[inline(always)]
    fn effort(&self, u: &Vector2<f64>) -> f64 {
        self.r[0] * u[0] * u[0] + self.r[1] * u[1] * u[1]
    }

    /// Recompute `cops` from `states` and `commands`.
    pub fn cops(&self, x: &[Vector4<f64>], u: &[Vector2<f64>], cop: &mut [f64]) {
        let n = u.len();
        for j in 0..n {
            cop[j] = self.cop(&x[j], &u[j]);
        }
        cop[n] = self.c.dot(&x[n]);
    }

    /// `Σ_{j<N} (q c_j^p + r1 u1_j² + r2 u2_j²) + q c_N^p`.
    pub fn cost(&self, cop: &[f64], u: &[Vector2<f64>]) -> f64 {
        let n = u.len();
        let mut s = 0.0;
        for j in 0..n {
            s += self.power.value(cop[j]) + self.effort(&u[j]);
        }
        s + self.power.value(cop[n])
    }

    /// Closed-loop rollout `u_j = -K x_j` from `x0` (the cold start).
    pub fn rollout_cold(
        &self,
        gain: &Matrix2x4<f64>,
        x0: &Vector4<f64>,
        x: &mut [Vector4<f64>],
        u: &mut [Vector2<f64>],
        cop: &mut [f64],
    ) {
        let n = u.len();
        x[0] = *x0;
        for j in 0..n {
            let uj = -(gain * x[j]);
            u[j] = uj;
            cop[j] = self.cop(&x[j], &uj);
            x[j + 1] = self.t.step(&x[j], &uj);
        }
        cop[n] = self.c.dot(&x[n]);
    }

    /// The warm start from the previous plan, re-rolled from the new `x0` with the cold
    /// (LQR) gain as feedback on the deviation from the old plan, in place (see the module
    /// docs, "Warm start"). The previous plan's own Riccati gains are not used: near the
    /// quartic's dead zone (a plan close to zero) the COP Hessian vanishes, those gains do not
    /// stabilize the plant, and a rollout with them over the horizon blows up. The LQR gain
    /// always stabilizes.
    pub fn rollout_warm(
        &self,
        cold: &Matrix2x4<f64>,
        x0: &Vector4<f64>,
        x: &mut [Vector4<f64>],
        u: &mut [Vector2<f64>],
        cop: &mut [f64],
    ) {
        let n = u.len();
        // Where the old plan is closest to rest: one step is inserted there.
        let mut split = n;
        let mut best = f64::INFINITY;
        for (j, xj) in x.iter().enumerate().skip(1) {
            let v = xj.amax();
            if v < best {
                best = v;
                split = j;
            }
        }
        let mut xj = *x0;
        for j in 0..n {
            // Old stage used at new stage j: j + 1 before the split, j from it on.
            let o = if j < split { j + 1 } else { j };
            let uj = if o < n {
                // x[o] and u[o] still hold the previous plan here (o >= j).
                let dev = xj - x[o];
                u[o] - cold * dev
            } else {
                -(cold * xj)
            };
            x[j] = xj;
            u[j] = uj;
            cop[j] = self.cop(&xj, &uj);
            xj = self.t.step(&xj, &uj);
        }
        x[n] = xj;
        cop[n] = self.c.dot(&xj);
    }

    /// Backward Riccati recursion at the iterate `(cop, u)`; fills `gain` and `ff`, returns
    /// `λ²`, or the failure.
    #[inline(never)]
    pub fn backward(
        &self,
        cop: &[f64],
        u: &[Vector2<f64>],
        gain: &mut [Matrix2x4<f64>],
        ff: &mut [Vector2<f64>],
    ) -> Result<f64, NewtonOutcome> {
        let n = u.len();
        let (hn, wn) = self.power.derivs(cop[n]);
        let mut vm = self.cc * wn;
        let mut vv = self.c * hn;
        let mut lam2 = 0.0;
        let two_r = self.r * 2.0;
        for j in (0..n).rev() {
            let (h, w) = self.power.derivs(cop[j]);
            let (aa, ba, bb) = self.t.sandwich(&vm);
            let qxx = aa + self.cc * w;
            let qux = ba + self.dc * w;
            let q00 = bb[(0, 0)] + w * self.dd[0] + two_r[0];
            let q01 = 0.5 * (bb[(0, 1)] + bb[(1, 0)]) + w * self.dd[1];
            let q11 = bb[(1, 1)] + w * self.dd[2] + two_r[1];
            let (ax, bx) = self.t.adjoint(&vv);
            let qx = ax + self.c * h;
            let qu = bx + self.d * h + two_r.component_mul(&u[j]);
            // Q_uu⁻¹ = adj(Q_uu) / det by the adjugate: one division on the recursion's
            // critical path (a Cholesky factor would put two square roots and two divisions
            // there). Q_uu >= 2R > 0 in exact arithmetic.
            let det = q00 * q11 - q01 * q01;
            if !(q00 > 0.0 && det > 0.0) {
                return Err(classify(det));
            }
            let id = 1.0 / det;
            // Everything not scaled by 1/det is computed while the division is in flight:
            // W = adj Q_ux, w_u = adj q_u, M = sym(Q_uxᵀ W) (so Q_uxᵀ Q_uu⁻¹ Q_ux = M / det).
            // (M + Mᵀ)/2 is bitwise symmetric: an antisymmetric rounding part of V would grow
            // by up to ρ(a)² per step (25 for li2012 at dt = 0.1 s) with nothing to damp it.
            let y0: RowVector4<f64> = qux.row(0).into_owned();
            let y1: RowVector4<f64> = qux.row(1).into_owned();
            let mut wq = Matrix2x4::zeros();
            wq.set_row(0, &(y0 * q11 - y1 * q01));
            wq.set_row(1, &(y1 * q00 - y0 * q01));
            let wu = Vector2::new(q11 * qu[0] - q01 * qu[1], q00 * qu[1] - q01 * qu[0]);
            let mq = qux.tr_mul(&wq);
            let ms = (mq + mq.transpose()) * 0.5;
            let mv = qux.tr_mul(&wu);
            // λ² term q_uᵀ Q_uu⁻¹ q_u >= 0.
            lam2 += qu.dot(&wu) * id;
            vm = qxx - ms * id;
            vv = qx - mv * id;
            let g = wq * (-id);
            let (f0, f1) = (-wu[0] * id, -wu[1] * id);
            gain[j] = g;
            ff[j] = Vector2::new(f0, f1);
        }
        if lam2.is_finite() && vm.iter().all(|v| v.is_finite()) {
            Ok(lam2)
        } else {
            Err(NewtonOutcome::NonFinite)
        }
    }

    /// Forward pass with the recursion's feedback: `dx_0 = 0`, `du_j = K_j dx_j + k_j`,
    /// `dx_{j+1} = a dx_j + b du_j`.
    #[inline(never)]
    pub fn forward(
        &self,
        gain: &[Matrix2x4<f64>],
        ff: &[Vector2<f64>],
        dx: &mut [Vector4<f64>],
        du: &mut [Vector2<f64>],
        dcop: &mut [f64],
    ) -> bool {
        let n = du.len();
        let mut x = Vector4::zeros();
        for j in 0..n {
            let uj = gain[j] * x + ff[j];
            dx[j] = x;
            du[j] = uj;
            dcop[j] = self.cop(&x, &uj);
            x = self.t.step(&x, &uj);
        }
        dx[n] = x;
        dcop[n] = self.c.dot(&x);
        x.iter().all(|v| v.is_finite())
    }

    /// Move the iterate to `(x + α dx, u + α du)`, recompute its COPs from the new point and
    /// return its cost, in one pass.
    #[inline(never)]
    pub fn step_along(
        &self,
        alpha: f64,
        x: &mut [Vector4<f64>],
        u: &mut [Vector2<f64>],
        cop: &mut [f64],
        dx: &[Vector4<f64>],
        du: &[Vector2<f64>],
    ) -> f64 {
        let n = u.len();
        let mut s = 0.0;
        for j in 0..n {
            let xj = x[j] + dx[j] * alpha;
            let uj = u[j] + du[j] * alpha;
            let cj = self.cop(&xj, &uj);
            x[j] = xj;
            u[j] = uj;
            cop[j] = cj;
            s += self.power.value(cj) + self.effort(&uj);
        }
        let xn = x[n] + dx[n] * alpha;
        x[n] = xn;
        cop[n] = self.c.dot(&xn);
        s + self.power.value(cop[n])
    }

    /// For `p <= 4`, the coefficients `C_1 .. C_4` of the polynomial
    /// `J(iterate + α direction) - J(iterate) = Σ_k C_k α^k` (exact: the cost is a polynomial
    /// of degree `p` along a line), in one pass; each backtrack then costs O(1) instead of
    /// O(N). `None` for `p >= 6` (see [`Stage::cost_change`]).
    #[inline(never)]
    pub fn line_polynomial(
        &self,
        cop: &[f64],
        dcop: &[f64],
        u: &[Vector2<f64>],
        du: &[Vector2<f64>],
    ) -> Option<[f64; 4]> {
        let n = u.len();
        let q = self.power.q;
        let (mut c1, mut c2, mut c3, mut c4) = (0.0, 0.0, 0.0, 0.0);
        let effort = |u: &Vector2<f64>, du: &Vector2<f64>, c1: &mut f64, c2: &mut f64| {
            *c1 += 2.0 * (self.r[0] * u[0] * du[0] + self.r[1] * u[1] * du[1]);
            *c2 += self.r[0] * du[0] * du[0] + self.r[1] * du[1] * du[1];
        };
        match self.power.p {
            2 => {
                for j in 0..=n {
                    let (c, d) = (cop[j], dcop[j]);
                    c1 += 2.0 * q * c * d;
                    c2 += q * d * d;
                    if j < n {
                        effort(&u[j], &du[j], &mut c1, &mut c2);
                    }
                }
            }
            4 => {
                for j in 0..=n {
                    let (c, d) = (cop[j], dcop[j]);
                    let (cd, d2) = (c * d, d * d);
                    c1 += 4.0 * q * c * c * cd;
                    c2 += 6.0 * q * cd * cd;
                    c3 += 4.0 * q * cd * d2;
                    c4 += q * d2 * d2;
                    if j < n {
                        effort(&u[j], &du[j], &mut c1, &mut c2);
                    }
                }
            }
            _ => return None,
        }
        Some([c1, c2, c3, c4])
    }

    /// `J(iterate + α direction) - J(iterate)`, stage by stage without cancellation.
    #[inline(never)]
    pub fn cost_change(
        &self,
        alpha: f64,
        cop: &[f64],
        dcop: &[f64],
        u: &[Vector2<f64>],
        du: &[Vector2<f64>],
    ) -> f64 {
        let n = u.len();
        let mut s = 0.0;
        for j in 0..n {
            let e = du[j] * alpha;
            s += self.power.diff(cop[j], alpha * dcop[j])
                + self.r[0] * e[0] * (2.0 * u[j][0] + e[0])
                + self.r[1] * e[1] * (2.0 * u[j][1] + e[1]);
        }
        s + self.power.diff(cop[n], alpha * dcop[n])
    }
}

fn classify(v: f64) -> NewtonOutcome {
    if v.is_finite() {
        NewtonOutcome::IndefiniteHessian
    } else {
        NewtonOutcome::NonFinite
    }
}

/// Buffers of the Newton direction and the Riccati gains (allocated once).
#[derive(Debug, Clone)]
pub(crate) struct Workspace {
    pub dx: Vec<Vector4<f64>>,
    pub du: Vec<Vector2<f64>>,
    pub dcop: Vec<f64>,
    pub gain: Vec<Matrix2x4<f64>>,
    pub ff: Vec<Vector2<f64>>,
}

impl Workspace {
    pub fn new(n: usize) -> Self {
        Self {
            dx: vec![Vector4::zeros(); n + 1],
            du: vec![Vector2::zeros(); n],
            dcop: vec![0.0; n + 1],
            gain: vec![Matrix2x4::zeros(); n],
            ff: vec![Vector2::zeros(); n],
        }
    }
}

/// The trajectory being iterated on (the solution's buffers).
pub(crate) struct Iterate<'a> {
    pub x: &'a mut [Vector4<f64>],
    pub u: &'a mut [Vector2<f64>],
    pub cop: &'a mut [f64],
    pub cost: &'a mut f64,
    pub trace: &'a mut Vec<f64>,
}

/// Run damped Newton from the iterate already in `it` (which must be feasible).
pub(crate) fn newton<T: Transition>(
    stage: &Stage<T>,
    settings: &NqrSettings,
    ws: &mut Workspace,
    it: Iterate<'_>,
    warm_started: bool,
    cancel: Cancel<'_>,
) -> NewtonReport {
    let ns = &settings.newton;
    let ls = &settings.line_search;
    let mut report = NewtonReport {
        outcome: NewtonOutcome::MaxIterations,
        iterations: 0,
        decrement: f64::NAN,
        backtracks: 0,
        warm_started,
    };
    let trace = ns.trace;
    it.trace.clear();
    let mut cost = stage.cost(it.cop, it.u);
    *it.cost = cost;
    if trace && it.trace.len() < it.trace.capacity() {
        it.trace.push(cost);
    }
    if !cost.is_finite() {
        report.outcome = NewtonOutcome::NonFinite;
        return report;
    }
    while report.iterations < ns.max_iterations {
        // One iteration is O(N); a stopped solve ends here and its caller reports it.
        if cancel.is_cancelled() {
            return report;
        }
        let lam2 = match stage.backward(it.cop, it.u, &mut ws.gain, &mut ws.ff) {
            Ok(l) => l,
            Err(o) => {
                report.outcome = o;
                return report;
            }
        };
        report.iterations += 1;
        report.decrement = 0.5 * lam2;
        if !stage.forward(&ws.gain, &ws.ff, &mut ws.dx, &mut ws.du, &mut ws.dcop) {
            report.outcome = NewtonOutcome::NonFinite;
            return report;
        }
        let converged = 0.5 * lam2 <= ns.tolerance * cost;
        // Step length: the full step at convergence if it does not increase the cost,
        // otherwise Armijo backtracking.
        let poly = stage.line_polynomial(it.cop, &ws.dcop, it.u, &ws.du);
        let change_at = |alpha: f64| match poly {
            Some([c1, c2, c3, c4]) => alpha * (c1 + alpha * (c2 + alpha * (c3 + alpha * c4))),
            None => stage.cost_change(alpha, it.cop, &ws.dcop, it.u, &ws.du),
        };
        let mut alpha = 1.0;
        let mut change = change_at(alpha);
        if converged {
            // A NaN change counts as no decrease, here and in the backtracking below.
            if change.is_nan() || change > 0.0 {
                alpha = 0.0;
            }
        } else {
            let mut backtracks = 0;
            while change.is_nan() || change > -ls.armijo * alpha * lam2 {
                if backtracks == ls.max_backtracks {
                    report.outcome = if change.is_finite() {
                        NewtonOutcome::LineSearchFailed
                    } else {
                        NewtonOutcome::NonFinite
                    };
                    report.backtracks += backtracks;
                    return report;
                }
                alpha *= ls.backtrack;
                backtracks += 1;
                change = change_at(alpha);
            }
            report.backtracks += backtracks;
        }
        if alpha > 0.0 {
            cost = stage.step_along(alpha, it.x, it.u, it.cop, &ws.dx, &ws.du);
            *it.cost = cost;
            if trace && it.trace.len() < it.trace.capacity() {
                it.trace.push(cost);
            }
        }
        if converged {
            report.outcome = NewtonOutcome::Converged;
            return report;
        }
    }
    report
}

#[cfg(test)]
mod tests {
    use super::super::transition::Dense;
    use super::*;

    /// The line polynomial (`p <= 4`) and the stage-by-stage differences agree.
    #[test]
    fn line_polynomial_matches_cost_change() {
        let a = Matrix4::new(
            1.1, -0.7, 0.2, 0.0, -0.1, 2.5, 0.0, 0.3, 0.9, -7.4, 1.1, -0.7, -1.4, 15.9, -0.1, 2.5,
        );
        let b = nalgebra::Matrix4x2::new(2.0, -4.2, -4.2, 8.8, 20.6, -42.6, -42.6, 89.9);
        let n = 7;
        let cop: Vec<f64> = (0..=n).map(|j| 0.3 * ((j as f64) * 0.7).sin()).collect();
        let dcop: Vec<f64> = (0..=n).map(|j| 0.2 * ((j as f64) * 1.3).cos()).collect();
        let u: Vec<Vector2<f64>> = (0..n)
            .map(|j| Vector2::new((j as f64).sin(), (j as f64).cos()))
            .collect();
        let du: Vec<Vector2<f64>> = (0..n)
            .map(|j| Vector2::new(0.5 * (2.0 * j as f64).cos(), -0.3))
            .collect();
        for p in [2, 4] {
            let st = Stage::new(
                Dense { a, b },
                Vector4::new(-0.04, 0.01, 0.0, 0.0),
                Vector2::new(-1.1, 0.15),
                10.0,
                1.0,
                2.0,
                p,
            );
            let c = st.line_polynomial(&cop, &dcop, &u, &du).unwrap();
            for alpha in [1.0, 0.5, 0.125, 1e-3] {
                let poly = alpha * (c[0] + alpha * (c[1] + alpha * (c[2] + alpha * c[3])));
                let direct = st.cost_change(alpha, &cop, &dcop, &u, &du);
                assert!(
                    (poly - direct).abs() <= 1e-13 * direct.abs().max(1e-3),
                    "p {p} α {alpha}"
                );
            }
        }
        let st6 = Stage::new(
            Dense { a, b },
            Vector4::zeros(),
            Vector2::zeros(),
            1.0,
            1.0,
            1.0,
            6,
        );
        assert!(st6.line_polynomial(&cop, &dcop, &u, &du).is_none());
    }
}
