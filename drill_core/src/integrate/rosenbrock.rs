use super::{OdeSystem, StepStats};
use nalgebra::{SMatrix, SVector};
use thiserror::Error;

/// A system that can also give its Jacobian, which a Rosenbrock method needs in every step.
pub trait StiffSystem<const N: usize>: OdeSystem<N> {
    /// `(f(t, x), ∂f/∂x, ∂f/∂t)` at one point. One call instead of three: the plant computes
    /// its contact torques once for all of them.
    fn linearize(
        &self,
        t: f64,
        x: &SVector<f64, N>,
    ) -> (SVector<f64, N>, SMatrix<f64, N, N>, SVector<f64, N>);

    /// `(d·I − J)⁻¹` for a Jacobian `jac` that `linearize` returned, where the system's
    /// structure gives it more cheaply than a dense LU with pivoting does; `None` (the default,
    /// and the answer wherever that shortcut would lose accuracy) leaves it to the LU.
    fn shifted_inverse(&self, _jac: &SMatrix<f64, N, N>, _d: f64) -> Option<SMatrix<f64, N, N>> {
        None
    }
}

/// The coefficients of a Rosenbrock method in the form of Hairer & Wanner, Solving ODEs II,
/// §IV.7 (eq. 7.25), which needs no matrix-vector product with J per stage:
///
/// ```text
/// (I/(hγ) − J) k_i = f(t + α_i h, x + Σ_j a_ij k_j) + Σ_j (c_ij/h) k_j + h γ_i ∂f/∂t
/// x_new = x + Σ m_i k_i,   error = Σ e_i k_i
/// ```
#[derive(Debug, PartialEq)]
pub struct Tableau {
    pub name: &'static str,
    pub stages: usize,
    /// γ, the diagonal: one LU of I/(hγ) − J serves every stage.
    pub gamma: f64,
    pub a: [[f64; MAX_STAGES]; MAX_STAGES],
    pub c: [[f64; MAX_STAGES]; MAX_STAGES],
    pub m: [f64; MAX_STAGES],
    pub e: [f64; MAX_STAGES],
    pub alpha: [f64; MAX_STAGES],
    /// γ_i = Σ_j γ_ij, the weights of ∂f/∂t.
    pub gamma_sum: [f64; MAX_STAGES],
    /// Stages whose argument equals the previous stage's reuse its f (RODAS3's second).
    pub new_f: [bool; MAX_STAGES],
    /// The order of the local error estimate, for the step-size controller.
    pub error_order: f64,
}

pub const MAX_STAGES: usize = 6;

/// RODAS3: 4 stages, order 3 with an embedded order-2 estimate, stiffly accurate and L-stable
/// (Sandu, Verwer, Blom, Spee, Carmichael & Potra 1997, "Benchmarking stiff ODE solvers for
/// atmospheric chemistry problems II: Rosenbrock solvers", Atmos. Env. 31, Table 2). Three f
/// evaluations per step: the second stage sits where the first does.
pub const RODAS3: Tableau = Tableau {
    name: "rodas3",
    stages: 4,
    gamma: 0.5,
    a: [
        [0.0; 6],
        [0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
        [2.0, 0.0, 0.0, 0.0, 0.0, 0.0],
        [2.0, 0.0, 1.0, 0.0, 0.0, 0.0],
        [0.0; 6],
        [0.0; 6],
    ],
    c: [
        [0.0; 6],
        [4.0, 0.0, 0.0, 0.0, 0.0, 0.0],
        [1.0, -1.0, 0.0, 0.0, 0.0, 0.0],
        [1.0, -1.0, -8.0 / 3.0, 0.0, 0.0, 0.0],
        [0.0; 6],
        [0.0; 6],
    ],
    m: [2.0, 0.0, 1.0, 1.0, 0.0, 0.0],
    e: [0.0, 0.0, 0.0, 1.0, 0.0, 0.0],
    alpha: [0.0, 0.0, 1.0, 1.0, 0.0, 0.0],
    gamma_sum: [0.5, 1.5, 0.0, 0.0, 0.0, 0.0],
    new_f: [true, false, true, true, false, false],
    error_order: 3.0,
};

/// RODAS4: 6 stages, order 4 with an embedded order-3 estimate, stiffly accurate and L-stable
/// (Hairer & Wanner, Solving ODEs II, 2nd ed. 1996, §VI.4, the coefficients of their RODAS
/// code).
pub const RODAS4: Tableau = Tableau {
    name: "rodas4",
    stages: 6,
    gamma: 0.25,
    a: [
        [0.0; 6],
        [1.544, 0.0, 0.0, 0.0, 0.0, 0.0],
        [0.9466785280815826, 0.2557011698983284, 0.0, 0.0, 0.0, 0.0],
        [
            3.314825187068521,
            2.896124015972201,
            0.9986419139977817,
            0.0,
            0.0,
            0.0,
        ],
        [
            1.221224509226641,
            6.019134481288629,
            12.53708332932087,
            -0.687886036105895,
            0.0,
            0.0,
        ],
        [
            1.221224509226641,
            6.019134481288629,
            12.53708332932087,
            -0.687886036105895,
            1.0,
            0.0,
        ],
    ],
    c: [
        [0.0; 6],
        [-5.6688, 0.0, 0.0, 0.0, 0.0, 0.0],
        [-2.430093356833875, -0.2063599157091915, 0.0, 0.0, 0.0, 0.0],
        [
            -0.1073529058151375,
            -9.594562251023355,
            -20.47028614809616,
            0.0,
            0.0,
            0.0,
        ],
        [
            7.496443313967647,
            -10.24680431464352,
            -33.99990352819905,
            11.7089089320616,
            0.0,
            0.0,
        ],
        [
            8.083246795921522,
            -7.981132988064893,
            -31.52159432874371,
            16.31930543123136,
            -6.058818238834054,
            0.0,
        ],
    ],
    m: [
        1.221224509226641,
        6.019134481288629,
        12.53708332932087,
        -0.687886036105895,
        1.0,
        1.0,
    ],
    e: [0.0, 0.0, 0.0, 0.0, 0.0, 1.0],
    alpha: [0.0, 0.386, 0.21, 0.63, 1.0, 1.0],
    gamma_sum: [0.25, -0.1043, 0.1035, -0.0362, 0.0, 0.0],
    new_f: [true; 6],
    error_order: 4.0,
};

#[derive(Debug, Error, Clone, PartialEq)]
pub enum RosenbrockError {
    #[error("step size fell below {h_min} s at t = {t} s ({method})")]
    StepTooSmall {
        t: f64,
        h_min: f64,
        method: &'static str,
    },
    #[error("state became non-finite at t = {t} s ({method})")]
    NonFinite { t: f64, method: &'static str },
}

/// Adaptive Rosenbrock integration with error control, for the stiff phases of the plant (a
/// stuck bit: decay rates of hundreds per second; the rig's L/R of 0.26 ms) that limit an
/// explicit method's step. Linearly implicit: one LU of an N×N matrix per step, no Newton
/// iteration, no allocation.
///
/// Calls that continue the same system (held inputs unchanged since the previous call, which
/// ended where this one starts) do not restart: the integrator keeps its own steps, which may
/// pass the requested time, and answers there by cubic Hermite interpolation between the
/// step's ends, whose error is of the order of the step's own (O(h⁴)). A call on a changed
/// system restarts from the given state and lands exactly on its end time.
#[derive(Debug, Clone)]
pub struct Rosenbrock<const N: usize> {
    pub rel_tol: f64,
    pub abs_tol: f64,
    pub h_min: f64,
    pub h_max: f64,
    pub stats: StepStats,
    tableau: &'static Tableau,
    h: f64,
    /// Where the integrator stands, with f, J and ∂f/∂t there once computed.
    t: f64,
    x: SVector<f64, N>,
    lin: Option<Linearization<N>>,
    /// The start of the last accepted step, for interpolation inside it.
    prev: Option<(f64, SVector<f64, N>, SVector<f64, N>)>,
    /// The end time of the last call, which a continuing call must start from.
    answered: Option<f64>,
    rejected_last: bool,
    /// The last accepted step's size and err^(1/q) (err at least 1e-2), for the predictive
    /// step-size controller.
    last_accepted: Option<(f64, f64)>,
    known: Known,
}

/// The built-in tableaux, recognised at construction so that each gets a step compiled with
/// its coefficients as constants: the stage loops unroll and the zero coefficients vanish,
/// which halves the cost of a step beside reading the coefficients at run time.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Known {
    Rodas3,
    Rodas4,
    Other,
}

#[derive(Debug, Clone, Copy)]
struct Linearization<const N: usize> {
    f: SVector<f64, N>,
    jac: SMatrix<f64, N, N>,
    f_t: SVector<f64, N>,
}

impl<const N: usize> Rosenbrock<N> {
    pub fn new(tableau: &'static Tableau, rel_tol: f64, abs_tol: f64) -> Self {
        Self {
            rel_tol,
            abs_tol,
            h_min: 1e-14,
            h_max: f64::INFINITY,
            stats: StepStats::default(),
            tableau,
            h: 0.0,
            t: 0.0,
            x: SVector::zeros(),
            lin: None,
            prev: None,
            answered: None,
            rejected_last: false,
            last_accepted: None,
            known: if *tableau == RODAS4 {
                Known::Rodas4
            } else if *tableau == RODAS3 {
                Known::Rodas3
            } else {
                Known::Other
            },
        }
    }

    pub fn method(&self) -> &'static str {
        self.tableau.name
    }

    /// Sets the next step's size (with `h_max` = h and loose tolerances: fixed steps, for
    /// convergence studies).
    pub fn set_step(&mut self, h: f64) {
        self.h = h;
    }

    /// Integrates from `(t0, x0)` to `t1` from scratch, landing exactly on `t1`.
    pub fn integrate<S: StiffSystem<N> + ?Sized>(
        &mut self,
        sys: &S,
        t0: f64,
        x0: &SVector<f64, N>,
        t1: f64,
    ) -> Result<SVector<f64, N>, RosenbrockError> {
        self.advance(sys, t0, x0, t1, false)
    }

    /// The state at `t1`. With `same_system` and `t0` the end of the previous call, the
    /// integration continues (and `x0`, which that call returned, is not read); otherwise it
    /// restarts from `x0`.
    pub fn advance<S: StiffSystem<N> + ?Sized>(
        &mut self,
        sys: &S,
        t0: f64,
        x0: &SVector<f64, N>,
        t1: f64,
        same_system: bool,
    ) -> Result<SVector<f64, N>, RosenbrockError> {
        let continuing = same_system && self.answered == Some(t0);
        self.answered = None;
        if !continuing {
            self.t = t0;
            self.x = *x0;
            self.lin = None;
            self.prev = None;
            self.last_accepted = None;
        }
        if t1 <= t0 {
            self.answered = Some(t0);
            return Ok(if continuing {
                self.interpolate(t0)
            } else {
                *x0
            });
        }
        let span = t1 - t0;
        while self.t < t1 {
            self.step_once(sys, t1, !continuing, span)?;
        }
        let x = if self.t == t1 {
            self.x
        } else {
            // Past t1: f at the step's end, the next step's first stage, completes the Hermite
            // data.
            self.linearization(sys);
            self.interpolate(t1)
        };
        self.answered = Some(t1);
        Ok(x)
    }

    /// f, J and ∂f/∂t at the current point, computed once per point.
    fn linearization<S: StiffSystem<N> + ?Sized>(&mut self, sys: &S) -> &Linearization<N> {
        if self.lin.is_none() {
            let (f, jac, f_t) = sys.linearize(self.t, &self.x);
            self.stats.evaluations += 1;
            self.stats.jacobians += 1;
            self.lin = Some(Linearization { f, jac, f_t });
        }
        self.lin.as_ref().expect("set above")
    }

    fn interpolate(&self, t: f64) -> SVector<f64, N> {
        let (Some((ta, xa, fa)), Some(lin)) = (self.prev.as_ref(), self.lin.as_ref()) else {
            return self.x;
        };
        let h = self.t - ta;
        if h <= 0.0 {
            return self.x;
        }
        let s = (t - ta) / h;
        let (s2, s3) = (s * s, s * s * s);
        xa * (2.0 * s3 - 3.0 * s2 + 1.0)
            + fa * (h * (s3 - 2.0 * s2 + s))
            + self.x * (3.0 * s2 - 2.0 * s3)
            + lin.f * (h * (s3 - s2))
    }

    /// One attempted step from the current point; moves it on acceptance.
    fn step_once<S: StiffSystem<N> + ?Sized>(
        &mut self,
        sys: &S,
        t1: f64,
        land: bool,
        span: f64,
    ) -> Result<(), RosenbrockError> {
        match self.known {
            Known::Rodas4 => self.attempt(sys, &RODAS4, t1, land, span),
            Known::Rodas3 => self.attempt(sys, &RODAS3, t1, land, span),
            Known::Other => self.attempt(sys, self.tableau, t1, land, span),
        }
    }

    /// The step itself, inlined into each of `step_once`'s arms so that a constant tableau's
    /// coefficients fold.
    #[inline(always)]
    fn attempt<S: StiffSystem<N> + ?Sized>(
        &mut self,
        sys: &S,
        tab: &Tableau,
        t1: f64,
        land: bool,
        span: f64,
    ) -> Result<(), RosenbrockError> {
        self.linearization(sys);
        if self.h <= 0.0 {
            let f = self.lin.as_ref().expect("linearized").f;
            self.h = self.initial_step(&f, span);
        }
        // Borrowed, not copied: the field is disjoint from those the step updates.
        let lin = self.lin.as_ref().expect("linearized");
        let h = self.h.min(self.h_max);
        let remaining = t1 - self.t;
        let landing = land && h >= remaining * (1.0 - 1e-10);
        let step = if landing { remaining } else { h };
        let diag = 1.0 / (step * tab.gamma);
        // The stages' solves are sequential (each needs the last k), so a triangular solve's
        // chain of dependent operations would set their pace; the inverse, from N independent
        // solves that overlap in the CPU, turns each stage's solve into a product whose rows
        // are independent. G is well conditioned here (its diagonal carries 1/(hγ)).
        let inv = sys.shifted_inverse(&lin.jac, diag).or_else(|| {
            let mut g = -lin.jac;
            for i in 0..N {
                g[(i, i)] += diag;
            }
            SmallLu::factor(&g).map(|lu| lu.inverse())
        });
        let inv_step = 1.0 / step;
        let mut k = [SVector::<f64, N>::zeros(); MAX_STAGES];
        let mut f_stage = lin.f;
        let (t, x) = (self.t, self.x);
        let mut evaluations = 0;
        // One call per stage with the stage's index a literal: inlined into a step whose
        // tableau is a constant, each stage's loops over the earlier stages unroll and its zero
        // coefficients drop out. A loop over the stages stays a loop (its body is too big for
        // the compiler to unroll) and reads every coefficient at run time.
        macro_rules! stages {
            ($($i:literal)*) => {$(
                if $i < tab.stages {
                    evaluations += stage(
                        $i, tab, sys, t, &x, step, inv_step, lin, inv.as_ref(), &mut k,
                        &mut f_stage,
                    );
                }
            )*};
        }
        stages!(0 1 2 3 4 5);
        const _: () = assert!(MAX_STAGES == 6, "stages! lists every stage index");
        self.stats.evaluations += evaluations;
        let mut x_new = self.x;
        let mut err_vec = SVector::<f64, N>::zeros();
        for i in 0..tab.stages {
            if tab.m[i] != 0.0 {
                x_new += k[i] * tab.m[i];
            }
            if tab.e[i] != 0.0 {
                err_vec += k[i] * tab.e[i];
            }
        }
        let mut sum = 0.0;
        for i in 0..N {
            let sc = self.abs_tol + self.rel_tol * self.x[i].abs().max(x_new[i].abs());
            sum += (err_vec[i] / sc).powi(2);
        }
        let err = (sum / N as f64).sqrt();
        let h_floor = self.h_min.max(1e-12 * span);
        if !err.is_finite() {
            if !x_new.iter().all(|v| v.is_finite()) && step <= h_floor {
                return Err(RosenbrockError::NonFinite {
                    t: self.t,
                    method: tab.name,
                });
            }
            self.stats.rejected += 1;
            self.h = step * 0.2;
            return self.check_floor(h_floor);
        }
        // The step-size controller of Hairer & Wanner's RODAS code (Solving ODEs II, §IV.8):
        // the new step over this one, between 0.2 and 6, with safety factor 0.9.
        let q = tab.error_order;
        // err^(1/q), taken once (square roots for RODAS4: a chain of latencies the next step
        // waits on). The predictive controller's (err²/err_acc)^(1/q) is r²/r_acc, with r_acc
        // the root kept from the last accepted step.
        let r = root(err, q);
        let mut factor = if err == 0.0 {
            6.0
        } else {
            (0.9 / r).clamp(0.2, 6.0)
        };
        if err <= 1.0 {
            // Gustafsson's predictive controller (ibid.): from the last two accepted steps'
            // errors, a smaller step where the error is rising fast. It anticipates the
            // rejections at the bit's breakaway from a stick phase, which otherwise cost one
            // discarded step each. (r = 0 makes it +inf, clamped to 6.)
            if let Some((h_acc, r_acc)) = self.last_accepted {
                let predictive = (0.9 * step * r_acc / (h_acc * r * r)).clamp(0.2, 6.0);
                factor = factor.min(predictive);
            }
            let r_acc = if err >= 1e-2 { r } else { root(1e-2, q) };
            self.last_accepted = Some((step, r_acc));
            self.stats.accepted += 1;
            self.prev = Some((self.t, self.x, lin.f));
            self.t = if landing { t1 } else { self.t + step };
            self.x = x_new;
            self.lin = None;
            // After a rejection, do not grow at once (Hairer & Wanner's safeguard).
            let grow = if self.rejected_last {
                factor.min(1.0)
            } else {
                factor
            };
            self.h = (step.max(if landing { h } else { step }) * grow).min(self.h_max);
            self.rejected_last = false;
            Ok(())
        } else {
            self.stats.rejected += 1;
            self.rejected_last = true;
            self.h = step * factor;
            self.check_floor(h_floor)
        }
    }

    fn check_floor(&self, h_floor: f64) -> Result<(), RosenbrockError> {
        if self.h < h_floor {
            Err(RosenbrockError::StepTooSmall {
                t: self.t,
                h_min: h_floor,
                method: self.tableau.name,
            })
        } else {
            Ok(())
        }
    }

    /// A first step from the scales of x and x' (as in Hairer's codes), kept within the span.
    fn initial_step(&self, f0: &SVector<f64, N>, span: f64) -> f64 {
        let scale = |v: &SVector<f64, N>| {
            let mut s = 0.0;
            for i in 0..N {
                s += (v[i] / (self.abs_tol + self.rel_tol * self.x[i].abs())).powi(2);
            }
            (s / N as f64).sqrt()
        };
        let (d0, d1) = (scale(&self.x), scale(f0));
        let h0 = if d0 < 1e-5 || d1 < 1e-5 {
            1e-6
        } else {
            0.01 * d0 / d1
        };
        h0.min(span)
    }
}

/// e^(1/q): square roots for q = 4 and cube roots for q = 3, which cost less than `powf`.
#[inline(always)]
fn root(e: f64, q: f64) -> f64 {
    if q == 4.0 {
        e.sqrt().sqrt()
    } else if q == 3.0 {
        e.cbrt()
    } else {
        e.powf(1.0 / q)
    }
}

/// Stage `i` of a step: its argument and f (where the tableau asks for a new one), its
/// right-hand side, and `k[i]` from the inverse of I/(hγ) − J (NaN where that was singular,
/// which the error control meets with a smaller step). Returns the evaluations made.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn stage<S: StiffSystem<N> + ?Sized, const N: usize>(
    i: usize,
    tab: &Tableau,
    sys: &S,
    t: f64,
    x: &SVector<f64, N>,
    step: f64,
    inv_step: f64,
    lin: &Linearization<N>,
    inv: Option<&SMatrix<f64, N, N>>,
    k: &mut [SVector<f64, N>; MAX_STAGES],
    f_stage: &mut SVector<f64, N>,
) -> u64 {
    let mut evaluations = 0;
    if i > 0 && tab.new_f[i] {
        let mut arg = *x;
        for (j, kj) in k.iter().enumerate().take(i) {
            if tab.a[i][j] != 0.0 {
                arg += kj * tab.a[i][j];
            }
        }
        *f_stage = sys.rhs(t + tab.alpha[i] * step, &arg);
        evaluations = 1;
    }
    let mut rhs = *f_stage;
    for (j, kj) in k.iter().enumerate().take(i) {
        if tab.c[i][j] != 0.0 {
            rhs += kj * (tab.c[i][j] * inv_step);
        }
    }
    if tab.gamma_sum[i] != 0.0 {
        rhs += lin.f_t * (step * tab.gamma_sum[i]);
    }
    k[i] = match inv {
        Some(inv) => mat_vec(inv, &rhs),
        None => SVector::from_element(f64::NAN),
    };
    evaluations
}

/// `m v`, accumulated column by column: N independent multiply-adds per column, which the
/// compiler vectorises.
#[inline(always)]
fn mat_vec<const N: usize>(m: &SMatrix<f64, N, N>, v: &SVector<f64, N>) -> SVector<f64, N> {
    let mut out = SVector::<f64, N>::zeros();
    for c in 0..N {
        let vc = v[c];
        for r in 0..N {
            out[r] += m[(r, c)] * vc;
        }
    }
    out
}

/// LU with partial pivoting of a small dense matrix, on the stack: nalgebra's needs the size
/// as a type-level number, which a const-generic N is not.
struct SmallLu<const N: usize> {
    lu: SMatrix<f64, N, N>,
    perm: [usize; N],
    /// 1/U[i][i]: each solve multiplies instead of dividing.
    inv_diag: [f64; N],
}

impl<const N: usize> SmallLu<N> {
    // Inlined: returning the factors by value out of line cost a 280-byte copy per step.
    #[inline(always)]
    fn factor(m: &SMatrix<f64, N, N>) -> Option<Self> {
        let mut lu = *m;
        let mut perm = [0usize; N];
        for (i, p) in perm.iter_mut().enumerate() {
            *p = i;
        }
        for col in 0..N {
            let mut best = col;
            for r in col + 1..N {
                if lu[(r, col)].abs() > lu[(best, col)].abs() {
                    best = r;
                }
            }
            let pivot = lu[(best, col)];
            if pivot == 0.0 || !pivot.is_finite() {
                return None;
            }
            if best != col {
                lu.swap_rows(best, col);
                perm.swap(best, col);
            }
            let inv = 1.0 / pivot;
            for r in col + 1..N {
                let factor = lu[(r, col)] * inv;
                if factor != 0.0 {
                    lu[(r, col)] = factor;
                    for c in col + 1..N {
                        lu[(r, c)] -= factor * lu[(col, c)];
                    }
                } else {
                    lu[(r, col)] = 0.0;
                }
            }
        }
        let mut inv_diag = [0.0; N];
        for (i, d) in inv_diag.iter_mut().enumerate() {
            *d = 1.0 / lu[(i, i)];
        }
        Some(Self { lu, perm, inv_diag })
    }

    /// The inverse: one solve per unit vector.
    #[inline(always)]
    fn inverse(&self) -> SMatrix<f64, N, N> {
        let mut inv = SMatrix::<f64, N, N>::zeros();
        for c in 0..N {
            let mut unit = SVector::<f64, N>::zeros();
            unit[c] = 1.0;
            let col = self.solve(&unit);
            inv.set_column(c, &col);
        }
        inv
    }

    #[inline(always)]
    fn solve(&self, b: &SVector<f64, N>) -> SVector<f64, N> {
        let mut y = SVector::<f64, N>::zeros();
        for r in 0..N {
            let mut acc = b[self.perm[r]];
            for c in 0..r {
                acc -= self.lu[(r, c)] * y[c];
            }
            y[r] = acc;
        }
        for r in (0..N).rev() {
            let mut acc = y[r];
            for c in r + 1..N {
                acc -= self.lu[(r, c)] * y[c];
            }
            y[r] = acc * self.inv_diag[r];
        }
        y
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Matrix2, Vector2};

    /// x' = A x with a fast (−1000) and a slow (−1) mode: stiff for an explicit method at
    /// any step above 2.8 ms, exactly solvable.
    struct StiffLinear;
    const A: [[f64; 2]; 2] = [[-1.0, 0.0], [999.0, -1000.0]];

    impl OdeSystem<2> for StiffLinear {
        fn rhs(&self, _t: f64, x: &Vector2<f64>) -> Vector2<f64> {
            Vector2::new(A[0][0] * x[0], A[1][0] * x[0] + A[1][1] * x[1])
        }
    }
    impl StiffSystem<2> for StiffLinear {
        fn linearize(
            &self,
            t: f64,
            x: &Vector2<f64>,
        ) -> (Vector2<f64>, Matrix2<f64>, Vector2<f64>) {
            let jac = Matrix2::new(A[0][0], A[0][1], A[1][0], A[1][1]);
            (self.rhs(t, x), jac, Vector2::zeros())
        }
    }

    /// x(0) = (1, 2): x1 = e^−t, x2 = e^−t + e^−1000t.
    fn stiff_exact(t: f64) -> Vector2<f64> {
        Vector2::new((-t).exp(), (-t).exp() + (-1000.0 * t).exp())
    }

    /// The forced scalar x' = −λ (x − cos t) − sin t, whose solution from x(0) = 1 is cos t for
    /// every λ: a non-autonomous test of the ∂f/∂t term.
    struct Forced(f64);
    impl OdeSystem<1> for Forced {
        fn rhs(&self, t: f64, x: &SVector<f64, 1>) -> SVector<f64, 1> {
            SVector::<f64, 1>::new(-self.0 * (x[0] - t.cos()) - t.sin())
        }
    }
    impl StiffSystem<1> for Forced {
        fn linearize(
            &self,
            t: f64,
            x: &SVector<f64, 1>,
        ) -> (SVector<f64, 1>, SMatrix<f64, 1, 1>, SVector<f64, 1>) {
            let f_t = -self.0 * t.sin() - t.cos();
            (
                self.rhs(t, x),
                SMatrix::<f64, 1, 1>::new(-self.0),
                SVector::<f64, 1>::new(f_t),
            )
        }
    }

    /// Fixed steps (h_max = h and a tolerance no step can fail) of the Forced problem with a
    /// mild λ, so that the classical order shows.
    fn fixed_step_error(tab: &'static Tableau, n: usize) -> f64 {
        let h = 1.0 / n as f64;
        let mut r = Rosenbrock::<1>::new(tab, 1e30, 1e30);
        r.h_max = h;
        r.h = h;
        let x = r
            .integrate(&Forced(2.0), 0.0, &SVector::<f64, 1>::new(1.0), 1.0)
            .unwrap();
        (x[0] - 1f64.cos()).abs()
    }

    #[test]
    fn small_lu_solves_with_pivoting() {
        // A zero leading entry needs a row exchange.
        let m = SMatrix::<f64, 3, 3>::new(0.0, 2.0, 1.0, 1.0, 1.0, 0.0, 3.0, 0.0, 1.0);
        let x = SVector::<f64, 3>::new(1.0, -2.0, 0.5);
        let lu = SmallLu::factor(&m).unwrap();
        assert!((lu.solve(&(m * x)) - x).norm() < 1e-14);
        assert!((mat_vec(&lu.inverse(), &(m * x)) - x).norm() < 1e-14);
        assert!((lu.inverse() * m - SMatrix::<f64, 3, 3>::identity()).norm() < 1e-14);
        assert!(SmallLu::factor(&SMatrix::<f64, 2, 2>::new(1.0, 2.0, 2.0, 4.0)).is_none());
    }

    #[test]
    fn converges_at_the_published_order() {
        for (tab, order) in [(&RODAS3, 3.0), (&RODAS4, 4.0)] {
            let e1 = fixed_step_error(tab, 20);
            let e2 = fixed_step_error(tab, 40);
            let observed = (e1 / e2).log2();
            assert!(
                (observed - order).abs() < 0.35,
                "{}: observed order {observed} ({e1:e} -> {e2:e})",
                tab.name
            );
        }
    }

    #[test]
    fn stiff_linear_problem_meets_its_tolerance_in_few_steps() {
        for tab in [&RODAS3, &RODAS4] {
            for tol in [1e-5, 1e-8] {
                let mut r = Rosenbrock::<2>::new(tab, tol, tol);
                let x = r
                    .integrate(&StiffLinear, 0.0, &Vector2::new(1.0, 2.0), 10.0)
                    .unwrap();
                let err = (x - stiff_exact(10.0)).norm();
                assert!(err < 100.0 * tol, "{} tol {tol}: error {err:e}", tab.name);
                // An explicit method needs over 3500 steps (h < 2.8 ms) for stability alone.
                assert!(
                    r.stats.accepted < 1500,
                    "{} tol {tol}: {:?}",
                    tab.name,
                    r.stats
                );
            }
        }
    }

    #[test]
    fn l_stable_one_huge_step_damps_the_fast_mode() {
        // One step of 1 s, 1000 times the fast time constant: the fast mode must be gone, not
        // amplified (an A-stable but not L-stable method would leave a fraction of it).
        for tab in [&RODAS3, &RODAS4] {
            let mut r = Rosenbrock::<2>::new(tab, 1e30, 1e30);
            r.h_max = 1.0;
            r.h = 1.0;
            let x = r
                .integrate(&StiffLinear, 0.0, &Vector2::new(0.0, 1.0), 1.0)
                .unwrap();
            assert!(x[1].abs() < 1e-2, "{}: fast mode left {}", tab.name, x[1]);
        }
    }

    #[test]
    fn continuing_calls_interpolate_and_match_a_restarted_run() {
        for tab in [&RODAS3, &RODAS4] {
            let tol = 1e-7;
            let mut cont = Rosenbrock::<1>::new(tab, tol, tol);
            let mut x = SVector::<f64, 1>::new(1.0);
            let sys = Forced(50.0);
            // Outputs every millisecond, far finer than the steps the accuracy needs.
            for i in 0..10_000 {
                let (a, b) = (i as f64 * 0.001, (i + 1) as f64 * 0.001);
                x = cont.advance(&sys, a, &x, b, i > 0).unwrap();
                assert!(
                    (x[0] - b.cos()).abs() < 1e-5,
                    "{} at {b}: {}",
                    tab.name,
                    x[0]
                );
            }
            let mut restart = Rosenbrock::<1>::new(tab, tol, tol);
            let mut y = SVector::<f64, 1>::new(1.0);
            for i in 0..10_000 {
                let (a, b) = (i as f64 * 0.001, (i + 1) as f64 * 0.001);
                y = restart.integrate(&sys, a, &y, b).unwrap();
            }
            assert!((y[0] - 10f64.cos()).abs() < 1e-5);
            // Continuing takes the steps the solution needs, not one or more per call.
            assert!(
                cont.stats.accepted * 3 < restart.stats.accepted,
                "{}: {:?} vs {:?}",
                tab.name,
                cont.stats,
                restart.stats
            );
        }
    }

    /// The built-in tableaux run a step compiled with their coefficients as constants; the
    /// same coefficients read at run time (a tableau under another name) must give the very
    /// same numbers: the specialisation changes the speed, never the result.
    #[test]
    fn specialised_steps_match_the_generic_step_bit_for_bit() {
        static COPY4: Tableau = Tableau {
            name: "rodas4 read at run time",
            ..RODAS4
        };
        static COPY3: Tableau = Tableau {
            name: "rodas3 read at run time",
            ..RODAS3
        };
        for (known, copy) in [(&RODAS4, &COPY4), (&RODAS3, &COPY3)] {
            let mut a = Rosenbrock::<2>::new(known, 1e-8, 1e-8);
            let mut b = Rosenbrock::<2>::new(copy, 1e-8, 1e-8);
            assert_eq!(
                a.known,
                if known.stages == 6 {
                    Known::Rodas4
                } else {
                    Known::Rodas3
                }
            );
            assert_eq!(b.known, Known::Other);
            let (mut xa, mut xb) = (Vector2::new(1.0, 2.0), Vector2::new(1.0, 2.0));
            for i in 0..200 {
                let (t0, t1) = (i as f64 * 0.01, (i + 1) as f64 * 0.01);
                xa = a.advance(&StiffLinear, t0, &xa, t1, i > 0).unwrap();
                xb = b.advance(&StiffLinear, t0, &xb, t1, i > 0).unwrap();
                assert_eq!(xa, xb, "{} at {t1}", known.name);
            }
            assert_eq!(a.stats, b.stats);
        }
    }

    /// Gustafsson's predictive controller cuts the steps thrown away where the error rises
    /// fast: in the field string's stick-slip (Fig. 3.13's run, 30 s), at each breakaway and
    /// each return to sticking. With the prediction off (the same integrator, its memory of
    /// the last accepted step wiped before every step) at least twice as many are rejected.
    #[test]
    fn the_predictive_controller_rejects_fewer_steps_in_stick_slip() {
        use crate::model::{DrillString, ForceProfile, HeldInputs, Inputs, PlantParams, State};
        let plant = DrillString::new(&PlantParams::default());
        let sys = HeldInputs {
            plant: &plant,
            inputs: Inputs {
                drive_command: plant.steady_voltage_unloaded(6.0),
                weight_on_bit: 97347.0,
                friction_coefficient: 0.4,
                brake: ForceProfile::ZERO,
            },
        };
        let run = |predict: bool| {
            let mut r = Rosenbrock::<5>::new(&RODAS4, 5e-7, 5e-7);
            r.t = 0.0;
            r.x = State::zeros();
            while r.t < 30.0 {
                if !predict {
                    r.last_accepted = None;
                }
                r.step_once(&sys, 30.0, true, 30.0).unwrap();
            }
            assert!(r.x[2].is_finite());
            r.stats
        };
        let (with, without) = (run(true), run(false));
        assert!(
            with.rejected * 2 < without.rejected,
            "with prediction {with:?}, without {without:?}"
        );
    }

    #[test]
    fn a_changed_system_restarts_from_the_given_state() {
        let mut r = Rosenbrock::<1>::new(&RODAS4, 1e-10, 1e-10);
        let sys = Forced(5.0);
        let x = r
            .advance(&sys, 0.0, &SVector::<f64, 1>::new(1.0), 0.5, false)
            .unwrap();
        // Not continuing: the given state, not the integrator's own, is where it starts.
        let y = r.advance(&sys, 0.5, &(x * 2.0), 1.0, false).unwrap();
        let exact = 1f64.cos() + (2.0 * x[0] - 0.5f64.cos()) * (-5.0f64 * 0.5).exp();
        assert!((y[0] - exact).abs() < 1e-7, "{} vs {exact}", y[0]);
    }
}
