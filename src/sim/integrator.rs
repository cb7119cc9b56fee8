//! An adaptive Dormand–Prince 5(4) Runge–Kutta stepper with 4th-order dense output
//! (Hairer, Nørsett & Wanner, *Solving ODEs I*, §II.5–6; the coefficients of their `dopri5`).
//!
//! Small and allocation-free: the state is a fixed-size array `[f64; N]` of any size, every
//! component stepped with fixed-size loops the compiler unrolls (a model's unused components
//! stay zero at no measurable cost; a runtime bound on them made the stepper 1.8 times as many
//! instructions). The caller owns the step loop, so it can clip steps at breakpoints and locate
//! events on the dense output.
//!
//! [`Step`] (an accepted step and its continuous extension) and [`Stepper`] (any pair behind
//! one interface) are shared with the 8(5,3) pair of [`super::dop853`], the drive cycles'
//! default, and Verner's 9(8) pair of [`super::vern9`], the tight references'.

/// The components of a state of size `N` that the step-size control measures, summed in the
/// order given (the others ride along).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Components<const N: usize> {
    controlled: [usize; N],
    count: usize,
}

impl<const N: usize> Components<N> {
    /// Controls `controlled`, in that order.
    pub fn new(controlled: impl IntoIterator<Item = usize>) -> Self {
        let mut c = Components {
            controlled: [0; N],
            count: 0,
        };
        for i in controlled {
            if c.count < N && i < N {
                c.controlled[c.count] = i;
                c.count += 1;
            }
        }
        c
    }

    /// Every component controlled.
    pub fn all() -> Self {
        Components::new(0..N)
    }

    /// The controlled components, in the error norm's order.
    pub fn controlled(&self) -> &[usize] {
        &self.controlled[..self.count]
    }
}

const C2: f64 = 1.0 / 5.0;
const C3: f64 = 3.0 / 10.0;
const C4: f64 = 4.0 / 5.0;
const C5: f64 = 8.0 / 9.0;
const A21: f64 = 1.0 / 5.0;
const A31: f64 = 3.0 / 40.0;
const A32: f64 = 9.0 / 40.0;
const A41: f64 = 44.0 / 45.0;
const A42: f64 = -56.0 / 15.0;
const A43: f64 = 32.0 / 9.0;
const A51: f64 = 19372.0 / 6561.0;
const A52: f64 = -25360.0 / 2187.0;
const A53: f64 = 64448.0 / 6561.0;
const A54: f64 = -212.0 / 729.0;
const A61: f64 = 9017.0 / 3168.0;
const A62: f64 = -355.0 / 33.0;
const A63: f64 = 46732.0 / 5247.0;
const A64: f64 = 49.0 / 176.0;
const A65: f64 = -5103.0 / 18656.0;
const A71: f64 = 35.0 / 384.0;
const A73: f64 = 500.0 / 1113.0;
const A74: f64 = 125.0 / 192.0;
const A75: f64 = -2187.0 / 6784.0;
const A76: f64 = 11.0 / 84.0;
const E1: f64 = 71.0 / 57600.0;
const E3: f64 = -71.0 / 16695.0;
const E4: f64 = 71.0 / 1920.0;
const E5: f64 = -17253.0 / 339200.0;
const E6: f64 = 22.0 / 525.0;
const E7: f64 = -1.0 / 40.0;
const D1: f64 = -12715105075.0 / 11282082432.0;
const D3: f64 = 87487479700.0 / 32700410799.0;
const D4: f64 = -10690763975.0 / 1880347072.0;
const D5: f64 = 701980252875.0 / 199316789632.0;
const D6: f64 = -1453857185.0 / 822651844.0;
const D7: f64 = 69997945.0 / 29380423.0;

/// An accepted step with its continuous extension.
#[derive(Debug, Clone, Copy)]
pub struct Step<const N: usize> {
    /// Start time, s.
    pub t0: f64,
    /// Length of the step the interpolant was built for, s.
    pub h: f64,
    /// End of the valid part of the step, s: t0 + h unless the step was cut at an event.
    end: f64,
    /// State at the end of the step.
    pub y1: [f64; N],
    /// Derivative at the end of the step (reused as the next step's first stage).
    pub f1: [f64; N],
    /// The continuous extension's coefficients (the 5th-order pair's use the first five, the
    /// 8(5,3) pair's eight, the 9(8) pair's all ten).
    rcont: [[f64; N]; 10],
    /// How `rcont` is read.
    form: Form,
    /// Whether `rcont` is built (the 8(5,3) and 9(8) pairs build it only when asked).
    dense: bool,
}

/// How a step's continuous extension is written.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Form {
    /// Hairer's nested form in s and 1 − s (the Dormand–Prince pairs).
    Nested,
    /// Powers of s: y0 + s·(p1 + s·(p2 + … + s·p9)) (Verner's 9(8) pair).
    Powers,
}

impl<const N: usize> Step<N> {
    /// A step over which the state does not change (a system at rest).
    pub fn constant(t0: f64, h: f64, y: [f64; N]) -> Self {
        Step {
            t0,
            h,
            end: t0 + h,
            y1: y,
            f1: [0.0; N],
            rcont: std::array::from_fn(|k| if k == 0 { y } else { [0.0; N] }),
            form: Form::Nested,
            dense: true,
        }
    }

    /// A step whose continuous extension is not built yet ([`Step::set_dense`]).
    pub(super) fn without_dense(t0: f64, h: f64, y1: [f64; N], f1: [f64; N]) -> Self {
        Step {
            t0,
            h,
            end: t0 + h,
            y1,
            f1,
            rcont: [[0.0; N]; 10],
            form: Form::Nested,
            dense: false,
        }
    }

    /// Whether the continuous extension is built ([`Step::at`] needs it).
    pub fn has_dense(&self) -> bool {
        self.dense
    }

    /// Sets the continuous extension's coefficients, in Hairer's nested form.
    pub(super) fn set_dense(&mut self, rcont: [[f64; N]; 8]) {
        self.rcont[..8].copy_from_slice(&rcont);
        self.form = Form::Nested;
        self.dense = true;
    }

    /// Sets the continuous extension as powers of the step's fraction s: `p[0]` is the state
    /// at the start, `p[m]` the coefficient of s^m.
    pub(super) fn set_dense_powers(&mut self, p: [[f64; N]; 10]) {
        self.rcont = p;
        self.form = Form::Powers;
        self.dense = true;
    }

    /// End time, s.
    pub fn t1(&self) -> f64 {
        self.end
    }

    /// Cuts the step at time t (an event): the interpolant stays, the step now ends at t.
    pub fn truncate(&mut self, t: f64) {
        self.y1 = self.at(t);
        self.end = t;
    }

    /// The dense-output state at time t inside the step: Hairer's nested form, of which the
    /// 5th-order pair's quartic is the first five terms.
    pub fn at(&self, t: f64) -> [f64; N] {
        let s = self.fraction(t);
        std::array::from_fn(|i| self.interpolate(i, s))
    }

    /// Component `i` of [`Step::at`] alone (the same value), for a search along one
    /// component such as a node's peak.
    pub fn component_at(&self, i: usize, t: f64) -> f64 {
        self.interpolate(i, self.fraction(t))
    }

    /// Where t lies in the step, 0 to 1.
    fn fraction(&self, t: f64) -> f64 {
        debug_assert!(self.dense, "the step's dense output is not built");
        ((t - self.t0) / self.h).clamp(0.0, 1.0)
    }

    /// The dense output of component `i` at fraction `s` of the step.
    fn interpolate(&self, i: usize, s: f64) -> f64 {
        if self.form == Form::Powers {
            return self.rcont.iter().rev().fold(0.0, |acc, p| acc * s + p[i]);
        }
        let s1 = 1.0 - s;
        let [r1, r2, r3, r4, r5, r6, r7, r8, ..] = &self.rcont;
        let tail = r5[i] + s * (r6[i] + s1 * (r7[i] + s * r8[i]));
        r1[i] + s * (r2[i] + s1 * (r3[i] + s * (r4[i] + s1 * tail)))
    }
}

/// Tolerances and limits of the stepper.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Tolerances {
    /// Relative tolerance per component.
    pub rtol: f64,
    /// Absolute tolerance per component.
    pub atol: f64,
    /// Largest step, s.
    pub max_step: f64,
}

/// What a stepper keeps between steps, any pair: the tolerances, the step size to try
/// next, its counters, the components it controls and the solver trace.
#[derive(Debug, Clone)]
pub struct Control<const N: usize> {
    /// Tolerances and limits.
    pub tol: Tolerances,
    /// The step size to try next, s.
    pub h: f64,
    /// Derivatives evaluated so far.
    pub evaluations: u64,
    /// Steps rejected so far.
    pub rejected: u64,
    /// The components the error estimate controls (the others ride along), so a model's
    /// steps depend on its own components, not on the array's size.
    pub components: Components<N>,
    /// When set, every attempt of a step is appended here (the solver trace).
    pub attempts: Option<Vec<Attempt>>,
}

impl<const N: usize> Control<N> {
    /// Starting with step `h0`, controlling every component.
    pub fn new(tol: Tolerances, h0: f64) -> Self {
        Control {
            tol,
            h: h0.min(tol.max_step),
            evaluations: 0,
            rejected: 0,
            components: Components::all(),
            attempts: None,
        }
    }

    /// The error norm's scale of component `i` between `y0` and `y1`.
    pub(super) fn scale(&self, y0: f64, y1: f64) -> f64 {
        self.tol.atol + self.tol.rtol * y0.abs().max(y1.abs())
    }

    /// Refuses the step just accepted (the caller found what the error estimate cannot see)
    /// and sets the next try to `h`: the refusal counts as a rejection, and the solver trace
    /// shows the attempt as rejected.
    pub fn refuse_last(&mut self, h: f64) {
        self.h = h;
        self.rejected += 1;
        if let Some(last) = self.attempts.as_mut().and_then(|log| log.last_mut()) {
            last.accepted = false;
        }
    }

    /// Notes an attempt in the solver trace, when it is on.
    pub(super) fn log(&mut self, h: f64, error_norm: f64) {
        if let Some(log) = &mut self.attempts {
            log.push(Attempt {
                h,
                error_norm,
                accepted: error_norm <= 1.0,
            });
        }
    }
}

/// The 5(4) pair: its memory between steps is all [`Control`]. The FSAL derivative is
/// returned in [`Step::f1`] and handed back by the caller as the next `f0`.
#[derive(Debug, Clone)]
pub struct Dopri5<const N: usize> {
    /// Tolerances, step size, counters.
    pub c: Control<N>,
    /// Stages 2 to 5 of the last accepted step, the ones inside it (c = 1/5, 3/10, 4/5, 8/9).
    inside: Box<[[f64; N]; 4]>,
}

/// One attempted step: its size, its error norm (≤ 1 passes) and whether it was accepted.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Attempt {
    /// Step size tried, s.
    pub h: f64,
    /// The scaled RMS error estimate (NaN when a stage was not finite).
    pub error_norm: f64,
    /// Whether the step was taken.
    pub accepted: bool,
}

/// The most attempts at one step. Each rejection cuts h by at least 3 (by 10 on a non-finite
/// error), so from the largest step the size reaches the floor of [`StepTooSmall`] within
/// about 30 attempts; more means a controller that does not shrink the step (a broken
/// coefficient), which would otherwise retry for ever without counting a step.
pub(super) const MAX_TRIES: u32 = 100;

/// The step size fell below what floating point can resolve, or no step size passed within
/// `MAX_TRIES` (100) attempts.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepTooSmall {
    /// Time at which it happened, s.
    pub t: f64,
    /// The step size, s.
    pub h: f64,
}

/// The first size to try: the proposal, or the caller's limit where that is shorter. A step
/// that would stop a hair short of the limit takes the limit instead, rather than leave a
/// remainder too small to step (1e-6 of a step past max_step at most).
pub(super) fn first_try(proposed: f64, h_limit: f64) -> f64 {
    let h = proposed.min(h_limit);
    if h < h_limit && h_limit - h <= 1e-6 * h {
        h_limit
    } else {
        h
    }
}

/// y + h·Σ c·k, each component's sum in the terms' order (term by term over whole arrays,
/// which the compiler vectorises; `array::from_fn` over the components, the same sums, was a
/// tenth of a drive cycle's instructions).
pub(super) fn axpy<const N: usize, const K: usize>(
    y: &[f64; N],
    h: f64,
    terms: [(f64, &[f64; N]); K],
) -> [f64; N] {
    let mut acc = [0.0; N];
    for (c, k) in &terms {
        for (a, k) in acc.iter_mut().zip(k.iter()) {
            *a += c * k;
        }
    }
    let mut out = *y;
    for (o, a) in out.iter_mut().zip(acc) {
        *o += h * a;
    }
    out
}

impl<const N: usize> Dopri5<N> {
    /// A stepper that starts with step `h0`, controlling every component.
    pub fn new(tol: Tolerances, h0: f64) -> Self {
        Dopri5 {
            c: Control::new(tol, h0),
            inside: Box::new([[0.0; N]; 4]),
        }
    }

    /// Takes one accepted step from (t, y) with derivative f0 = f(t, y), no longer than
    /// `h_limit`, retrying with smaller steps until the error estimate passes.
    pub fn step(
        &mut self,
        f: &mut impl FnMut(f64, &[f64; N]) -> [f64; N],
        t: f64,
        y: &[f64; N],
        f0: &[f64; N],
        h_limit: f64,
    ) -> Result<Step<N>, StepTooSmall> {
        let mut h = first_try(self.c.h.min(self.c.tol.max_step), h_limit);
        let mut tries = 0;
        loop {
            tries += 1;
            if h <= 1e-14 * t.abs().max(1.0) || tries > MAX_TRIES {
                return Err(StepTooSmall { t, h });
            }
            let k1 = f0;
            let k2 = f(t + C2 * h, &axpy(y, h, [(A21, k1)]));
            let k3 = f(t + C3 * h, &axpy(y, h, [(A31, k1), (A32, &k2)]));
            let k4 = f(t + C4 * h, &axpy(y, h, [(A41, k1), (A42, &k2), (A43, &k3)]));
            let k5 = f(
                t + C5 * h,
                &axpy(y, h, [(A51, k1), (A52, &k2), (A53, &k3), (A54, &k4)]),
            );
            let k6 = f(
                t + h,
                &axpy(
                    y,
                    h,
                    [(A61, k1), (A62, &k2), (A63, &k3), (A64, &k4), (A65, &k5)],
                ),
            );
            let y1 = axpy(
                y,
                h,
                [(A71, k1), (A73, &k3), (A74, &k4), (A75, &k5), (A76, &k6)],
            );
            let k7 = f(t + h, &y1);
            self.c.evaluations += 6;

            let mut err2 = 0.0;
            let controlled = self.c.components.controlled();
            for &i in controlled {
                let e = h
                    * (E1 * k1[i] + E3 * k3[i] + E4 * k4[i] + E5 * k5[i] + E6 * k6[i] + E7 * k7[i]);
                let sc = self.c.scale(y[i], y1[i]);
                err2 += (e / sc) * (e / sc);
            }
            let err = (err2 / controlled.len().max(1) as f64).sqrt();
            self.c.log(h, err);
            if !err.is_finite() {
                self.c.rejected += 1;
                h *= 0.1;
                continue;
            }
            let factor = if err == 0.0 {
                5.0
            } else {
                (0.9 * err.powf(-0.2)).clamp(0.2, 5.0)
            };
            if err <= 1.0 {
                self.c.h = (h * factor).min(self.c.tol.max_step);
                *self.inside = [k2, k3, k4, k5];
                let mut rcont = [[0.0; N]; 10];
                for i in 0..N {
                    let ydiff = y1[i] - y[i];
                    let bspl = h * k1[i] - ydiff;
                    rcont[0][i] = y[i];
                    rcont[1][i] = ydiff;
                    rcont[2][i] = bspl;
                    rcont[3][i] = ydiff - h * k7[i] - bspl;
                    rcont[4][i] = h
                        * (D1 * k1[i]
                            + D3 * k3[i]
                            + D4 * k4[i]
                            + D5 * k5[i]
                            + D6 * k6[i]
                            + D7 * k7[i]);
                }
                return Ok(Step {
                    t0: t,
                    h,
                    end: t + h,
                    y1,
                    f1: k7,
                    rcont,
                    form: Form::Nested,
                    dense: true,
                });
            }
            self.c.rejected += 1;
            h *= factor.min(1.0);
        }
    }
}

/// Which Runge–Kutta pair a run integrates with. Scenes choose by their drive
/// ([`Method::for_drive`]) unless `[sim] method` says otherwise.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Method {
    /// Dormand–Prince 5(4) ([`Dopri5`]), 6 evaluations a step.
    #[default]
    Dopri5,
    /// Dormand–Prince 8(5,3) ([`super::dop853::Dop853`]), 12 a step and 3 more for a dense
    /// output.
    Dop853,
    /// Verner's 9(8) pair ([`super::vern9::Vern9`]), 16 a step and 10 more for a dense
    /// output.
    Vern9,
}

impl Method {
    /// The default pair for a drive: the 8(5,3) pair for a drive cycle (a 600 s ride at rtol
    /// 5e-10: a third of the 5(4) pair's steps, 30 % fewer instructions, events 10 times
    /// closer to a tight reference), the 5(4) pair for a launch or the source's phases (short
    /// runs whose many located events each cost the 8(5,3) pair a dense output: 30 % more
    /// instructions on the scooter's launch).
    pub fn for_drive(cycle: bool) -> Self {
        if cycle {
            Method::Dop853
        } else {
            Method::Dopri5
        }
    }

    /// Its name in scene files (`[sim] method`).
    pub fn name(self) -> &'static str {
        match self {
            Method::Dopri5 => "dopri5",
            Method::Dop853 => "dop853",
            Method::Vern9 => "vern9",
        }
    }
}

/// Any of the pairs, behind one interface.
#[derive(Debug, Clone)]
pub enum Stepper<const N: usize> {
    /// The 5(4) pair.
    Dopri5(Dopri5<N>),
    /// The 8(5,3) pair.
    Dop853(super::dop853::Dop853<N>),
    /// The 9(8) pair.
    Vern9(super::vern9::Vern9<N>),
}

impl<const N: usize> Stepper<N> {
    /// A stepper of `method` that starts with step `h0`.
    pub fn new(method: Method, tol: Tolerances, h0: f64) -> Self {
        match method {
            Method::Dopri5 => Stepper::Dopri5(Dopri5::new(tol, h0)),
            Method::Dop853 => Stepper::Dop853(super::dop853::Dop853::new(tol, h0)),
            Method::Vern9 => Stepper::Vern9(super::vern9::Vern9::new(tol, h0)),
        }
    }

    /// One accepted step ([`Dopri5::step`]); its dense output may still be missing
    /// ([`Stepper::dense`]).
    pub fn step(
        &mut self,
        f: &mut impl FnMut(f64, &[f64; N]) -> [f64; N],
        t: f64,
        y: &[f64; N],
        f0: &[f64; N],
        h_limit: f64,
    ) -> Result<Step<N>, StepTooSmall> {
        match self {
            Stepper::Dopri5(s) => s.step(f, t, y, f0, h_limit),
            Stepper::Dop853(s) => s.step(f, t, y, f0, h_limit),
            Stepper::Vern9(s) => s.step(f, t, y, f0, h_limit),
        }
    }

    /// Builds the dense output of the last step taken, if it lacks one.
    pub fn dense(&mut self, f: &mut impl FnMut(f64, &[f64; N]) -> [f64; N], step: &mut Step<N>) {
        match self {
            Stepper::Dopri5(_) => {}
            Stepper::Dop853(s) => s.dense(f, step),
            Stepper::Vern9(s) => s.dense(f, step),
        }
    }

    /// The stages strictly inside the last accepted step: their nodes c (the fractions of
    /// the step they are evaluated at) and their derivatives, in stage order. A stage's state
    /// is of lower order than the step's, but each component whose derivative is another
    /// component (θ̇ = ω) gives that component's value at the stage exactly.
    pub fn inside_stages(&self) -> (&'static [f64], &[[f64; N]]) {
        match self {
            Stepper::Dopri5(s) => (&[C2, C3, C4, C5], &s.inside[..]),
            Stepper::Dop853(s) => s.inside_stages(),
            Stepper::Vern9(s) => s.inside_stages(),
        }
    }

    /// What the stepper keeps between steps.
    pub fn control(&mut self) -> &mut Control<N> {
        match self {
            Stepper::Dopri5(s) => &mut s.c,
            Stepper::Dop853(s) => &mut s.c,
            Stepper::Vern9(s) => &mut s.c,
        }
    }
}

/// Finds s in [0, 1] where `g` changes sign, g(0) > 0 ≥ g(1), by the Illinois variant of regula
/// falsi, to a bracket no wider than `tol` (in units of s).
pub fn locate_root(g: impl FnMut(f64) -> f64, g0: f64, g1: f64, tol: f64) -> f64 {
    locate_root_traced(g, g0, g1, tol, None)
}

/// [`locate_root`], appending each iteration's (s, g(s)) to `trace` when given.
pub fn locate_root_traced(
    mut g: impl FnMut(f64) -> f64,
    g0: f64,
    g1: f64,
    tol: f64,
    mut trace: Option<&mut Vec<(f64, f64)>>,
) -> f64 {
    // Without a bracket the iterations run to their limit and return a time that is no
    // root: a caller's bug, caught where it happens (in debug builds: it costs nothing here).
    debug_assert!(
        g0 > 0.0 && (g1 <= 0.0 || g1.is_nan()),
        "no bracket: g(0) = {g0}, g(1) = {g1}"
    );
    let (mut a, mut b, mut ga, mut gb) = (0.0, 1.0, g0, g1);
    let mut side = 0i8;
    for _ in 0..200 {
        if b - a <= tol {
            break;
        }
        let mut s = (a * gb - b * ga) / (gb - ga);
        if !(s > a && s < b) {
            s = 0.5 * (a + b);
        }
        let gs = g(s);
        if let Some(t) = trace.as_deref_mut() {
            t.push((s, gs));
        }
        if gs > 0.0 {
            a = s;
            ga = gs;
            if side == 1 {
                gb *= 0.5;
            }
            side = 1;
        } else {
            b = s;
            gb = gs;
            if side == -1 {
                ga *= 0.5;
            }
            side = -1;
        }
    }
    b
}

#[cfg(test)]
pub(super) mod tests {
    use super::*;

    /// The first size to try: the proposal where it is shorter than the limit; the limit where
    /// the proposal would stop within 1e-6 of a step short of it (no sliver left to step); the
    /// limit where that is shorter.
    #[test]
    fn the_first_try_takes_the_limit_rather_than_leave_a_sliver() {
        assert_eq!(first_try(0.5, 1.0), 0.5);
        assert_eq!(first_try(1.0 - 1e-7, 1.0), 1.0);
        assert_eq!(first_try(1.0 - 1e-5, 1.0), 1.0 - 1e-5);
        // The hair is relative to the step: 1e-6 of 0.1 s is 1e-7 s.
        assert_eq!(first_try(0.1, 0.1 + 5e-8), 0.1 + 5e-8);
        assert_eq!(first_try(0.1, 0.1 + 5e-6), 0.1);
        assert_eq!(first_try(2.0, 1.0), 1.0);
    }

    /// A step refused by the caller after the stepper accepted it counts as one rejection,
    /// sets the next try, and shows in the solver trace as rejected (the attempts before it
    /// untouched).
    #[test]
    fn a_refused_step_is_a_rejection_and_the_next_try_is_given() {
        let tol = Tolerances {
            rtol: 1e-6,
            atol: 1e-6,
            max_step: 1.0,
        };
        let mut c = Control::<1>::new(tol, 0.2);
        c.rejected = 3;
        c.attempts = Some(vec![]);
        c.log(0.4, 2.0);
        c.log(0.2, 0.5);
        c.refuse_last(0.1);
        assert_eq!((c.h, c.rejected), (0.1, 4));
        let accepted: Vec<bool> = c.attempts.iter().flatten().map(|a| a.accepted).collect();
        assert_eq!(accepted, [false, false]);
        c.log(0.1, 0.5);
        let accepted: Vec<bool> = c.attempts.iter().flatten().map(|a| a.accepted).collect();
        assert_eq!(accepted, [false, false, true]);
        c.refuse_last(0.05);
        let accepted: Vec<bool> = c.attempts.iter().flatten().map(|a| a.accepted).collect();
        assert_eq!(accepted, [false, false, false]);
        assert_eq!((c.h, c.rejected), (0.05, 5));
    }

    /// The inside stages of each pair, on θ' = ω, ω' = a (ω linear in t): every stage's state
    /// has ω = ω0 + a·c·h exactly (the stage's couplings sum to its node c), so its θ-rate
    /// read back at node c is that, to rounding; the nodes lie strictly inside the step, and
    /// there are 4, 10 and 13 of them (stages 2 to 5, 2 to 11, 2 to 14). A stage paired with
    /// another's node is off by a·h·Δc, at least 0.0067·a·h.
    #[test]
    fn the_inside_stages_carry_their_nodes_speeds() {
        let (w0, a, h) = (3.0, 40.0, 0.25);
        for (method, count) in [
            (Method::Dopri5, 4),
            (Method::Dop853, 10),
            (Method::Vern9, 13),
        ] {
            let tol = Tolerances {
                rtol: 1.0,
                atol: 1.0,
                max_step: h,
            };
            let mut stepper = Stepper::<2>::new(method, tol, h);
            let mut f = |_: f64, y: &[f64; 2]| [y[1], a];
            let y0 = [0.0, w0];
            let f0 = f(0.0, &y0);
            let step = stepper.step(&mut f, 0.0, &y0, &f0, 1.0).expect("a step");
            assert_eq!(step.h, h, "{method:?}");
            let (nodes, stages) = stepper.inside_stages();
            assert_eq!((nodes.len(), stages.len()), (count, count), "{method:?}");
            for (&c, k) in nodes.iter().zip(stages) {
                assert!(0.0 < c && c < 1.0, "{method:?}: node {c}");
                let exact = w0 + a * c * h;
                assert!(
                    (k[0] - exact).abs() < 1e-12,
                    "{method:?} at c = {c}: {} vs {exact}",
                    k[0]
                );
            }
        }
    }

    /// y' = −y on one component, y'' = −y on two more: exact solutions known.
    const N: usize = 3;
    type State = [f64; N];

    /// Fixed steps of size h from (0, y0) to `t_end` with `method` (max_step h, tolerances so
    /// loose nothing is rejected): the state at the end.
    pub(in crate::sim) fn fixed_steps(
        method: Method,
        mut rhs: impl FnMut(f64, &State) -> State,
        y0: State,
        t_end: f64,
        h: f64,
    ) -> State {
        let tol = Tolerances {
            rtol: 1.0,
            atol: 1.0,
            max_step: h,
        };
        let mut st = Stepper::new(method, tol, h);
        let (mut t, mut y) = (0.0, y0);
        let mut f0 = rhs(t, &y);
        let mut steps = 0;
        while t < t_end - 1e-12 {
            // Fixed steps: t_end/h of them; more is a controller that rejects (a runaway).
            steps += 1;
            assert!(steps as f64 <= t_end / h + 2.0, "{steps} steps for h = {h}");
            let s = st.step(&mut rhs, t, &y, &f0, t_end - t).expect("step");
            (t, y, f0) = (s.t1(), s.y1, s.f1);
        }
        y
    }

    /// A right-hand side that depends on t: y0' = cos t (y0 = sin t), y1' = −2t·y1
    /// (y1 = exp(−t²)). The nodes c_i, where each stage reads the time, matter only here: the
    /// problems above are autonomous and pass with any c_i.
    fn rhs_t(t: f64, y: &State) -> State {
        [t.cos(), -2.0 * t * y[1], 0.0]
    }

    /// Fixed steps of h with `method` from t = 0 to 2 on [`rhs_t`]: the largest error against
    /// sin 2 and exp(−4).
    pub(in crate::sim) fn fixed_t(method: Method, h: f64) -> f64 {
        let y = fixed_steps(method, rhs_t, [0.0, 1.0, 0.0], 2.0, h);
        (y[0] - 2f64.sin()).abs().max((y[1] - (-4f64).exp()).abs())
    }

    fn rhs(_t: f64, y: &State) -> State {
        let mut d = [0.0; N];
        d[0] = -y[0];
        d[1] = y[2];
        d[2] = -y[1];
        d
    }

    fn integrate(rtol: f64) -> (State, u64) {
        let tol = Tolerances {
            rtol,
            atol: rtol,
            max_step: 1.0,
        };
        let mut st = Dopri5::new(tol, 1e-3);
        let mut f = rhs;
        let (mut t, mut y) = (0.0, [0.0; N]);
        y[0] = 1.0;
        y[1] = 0.0;
        y[2] = 1.0;
        let mut f0 = rhs(t, &y);
        let mut steps = 0;
        while t < 5.0 {
            let s = st.step(&mut f, t, &y, &f0, 5.0 - t).expect("step");
            t = s.t1();
            y = s.y1;
            f0 = s.f1;
            steps += 1;
            // A broken error estimate shrinks the steps without end: fail, not hang.
            assert!(steps < 10_000, "runaway: {steps} steps by t = {t}");
        }
        (y, steps)
    }

    #[test]
    fn fifth_order_accuracy_and_tolerance_proportionality() {
        let exact = [(-5.0f64).exp(), 5.0f64.sin(), 5.0f64.cos()];
        let (coarse, n_coarse) = integrate(1e-6);
        let (fine, n_fine) = integrate(1e-10);
        let err = |y: &State| (0..3).map(|i| (y[i] - exact[i]).abs()).fold(0.0, f64::max);
        assert!(err(&coarse) < 1e-5, "{}", err(&coarse));
        assert!(err(&fine) < 1e-9, "{}", err(&fine));
        assert!(err(&fine) < err(&coarse) / 100.0);
        // 10⁴ tighter tolerance costs about 10^(4/5) ≈ 6× more steps for a 5th-order method.
        let ratio = n_fine as f64 / n_coarse as f64;
        assert!(ratio > 3.0 && ratio < 12.0, "ratio {ratio}");
    }

    /// The tableau's row sums: each stage reads the time its coefficients imply,
    /// c_i = Σ_j a_ij.
    #[test]
    fn the_tableau_rows_sum_to_their_nodes() {
        let rows = [
            (C2, A21),
            (C3, A31 + A32),
            (C4, A41 + A42 + A43),
            (C5, A51 + A52 + A53 + A54),
            (1.0, A61 + A62 + A63 + A64 + A65),
            (1.0, A71 + A73 + A74 + A75 + A76),
        ];
        for (k, (c, sum)) in rows.into_iter().enumerate() {
            assert!(
                (c - sum).abs() < 1e-15,
                "stage {}: c = {c}, Σa = {sum}",
                k + 2
            );
        }
    }

    /// Halving the step divides the error by about 2⁵ = 32 on a time-dependent problem too.
    #[test]
    fn fifth_order_where_the_right_hand_side_depends_on_time() {
        // Observed: 1.0e-7 at h = 0.1, 2.4e-9 at 0.05 (order 5.4). A wrong node c2 = 5 (for
        // 1/5) gives 1.7e-5 and 8.3e-7: order 4.4.
        let (e1, e2) = (fixed_t(Method::Dopri5, 0.1), fixed_t(Method::Dopri5, 0.05));
        let order = (e1 / e2).log2();
        assert!(e1 < 2e-7, "{e1:e} at h = 0.1");
        assert!(order > 5.0 && order < 6.0, "order {order}: {e1:e} → {e2:e}");
    }

    /// One large step of the oscillator y'' = −y from y(0) = 0, y'(0) = 1 (solution sin t).
    fn sine_step() -> Step<N> {
        let tol = Tolerances {
            rtol: 1e-8,
            atol: 1e-8,
            max_step: 0.5,
        };
        let mut st = Dopri5::new(tol, 0.5);
        let mut y = [0.0; N];
        y[2] = 1.0;
        let f0 = rhs(0.0, &y);
        st.step(&mut rhs, 0.0, &y, &f0, 0.5).expect("step")
    }

    #[test]
    fn dense_output_is_accurate_inside_a_step() {
        let s = sine_step();
        for k in 1..10 {
            let t = s.h * k as f64 / 10.0;
            assert!((s.at(t)[1] - t.sin()).abs() < 1e-7);
        }
    }

    /// One component of the dense output is that component of the whole state, bit for bit,
    /// inside the step and clamped to its ends outside it.
    #[test]
    fn one_component_of_the_dense_output_is_the_states() {
        let s = sine_step();
        for k in -2..=12 {
            let t = s.h * f64::from(k) / 10.0;
            let y = s.at(t);
            for (i, yi) in y.iter().enumerate() {
                assert_eq!(s.component_at(i, t), *yi, "component {i} at {t} s");
            }
        }
        assert_eq!(s.component_at(1, -1.0), s.component_at(1, 0.0));
        assert!((s.component_at(1, s.h) - s.h.sin()).abs() < 1e-7);
    }

    /// Regression: cutting a step at an event once shortened `h`, which rescaled the dense
    /// output, so frames sampled before an event inside the cut step were wrong (a braking
    /// phase decelerated visibly faster than the closed form). A cut step must keep its
    /// interpolant.
    #[test]
    fn truncating_a_step_keeps_its_interpolant() {
        let full = sine_step();
        let mut cut = full;
        cut.truncate(0.3);
        assert_eq!(cut.t1(), 0.3);
        assert_eq!(cut.y1, full.at(0.3));
        for k in 0..=6 {
            let t = 0.05 * k as f64;
            assert_eq!(cut.at(t), full.at(t));
        }
    }

    #[test]
    fn root_location_is_tight() {
        let root = locate_root(|s| 0.3 - s * s, 0.3, -0.7, 1e-14);
        assert!((root - 0.3f64.sqrt()).abs() < 1e-13);
    }

    /// Both pairs, for the tests of their step control's limits.
    fn every_pair(tol: Tolerances, h0: f64) -> [(Method, Stepper<N>); 3] {
        [Method::Dopri5, Method::Dop853, Method::Vern9].map(|m| (m, Stepper::new(m, tol, h0)))
    }

    /// Approaching a singularity, y' = 1/(1000 − t), the steps shrink until they reach the
    /// floor 1e-14·|t| (1e-11 s here), which is an error, not a step: below it t + h would
    /// round back to t (the spacing of doubles at 1000 is 1.1e-13). The step gives up there,
    /// within one cut of the floor (a cut is at most ×1/10), not after shrinking on to the
    /// try limit, and not before the singularity's last 0.01 s.
    #[test]
    fn a_step_below_the_floor_is_an_error() {
        let tol = Tolerances {
            rtol: 1e-9,
            atol: 1e-9,
            max_step: 1.0,
        };
        let mut sing = |t: f64, _y: &State| [1.0 / (1000.0 - t), 0.0, 0.0];
        'pairs: for (method, mut st) in every_pair(tol, 1e-3) {
            let (mut t, mut y) = (999.0, [0.0; N]);
            let mut f0 = sing(t, &y);
            for _ in 0..100_000 {
                match st.step(&mut sing, t, &y, &f0, 2.0) {
                    Ok(s) => (t, y, f0) = (s.t1(), s.y1, s.f1),
                    Err(e) => {
                        assert!(e.t > 999.99 && e.t < 1000.0, "{method:?} at {}", e.t);
                        assert!(e.h <= 1e-11 && e.h > 1e-12, "{method:?}: h = {:e}", e.h);
                        continue 'pairs;
                    }
                }
            }
            panic!("{method:?}: no error by t = {t}");
        }
    }

    /// A step whose stages leave where the right-hand side is defined (NaN past t = 0.5) is
    /// rejected and retried at a tenth of its size, counted as one rejection: from t = 0 the
    /// step of 1 s fails and 0.1 s is taken.
    #[test]
    fn a_non_finite_stage_retries_at_a_tenth() {
        let tol = Tolerances {
            rtol: 1e-3,
            atol: 1e-3,
            max_step: 1.0,
        };
        let mut f = |t: f64, y: &State| {
            if t > 0.5 {
                [f64::NAN; 3]
            } else {
                [-y[0], 0.0, 0.0]
            }
        };
        for (method, mut st) in every_pair(tol, 1.0) {
            let y = [1.0, 0.0, 0.0];
            let f0 = f(0.0, &y);
            let s = st.step(&mut f, 0.0, &y, &f0, 1.0).expect("step");
            assert_eq!((s.h, st.control().rejected), (0.1, 1), "{method:?}");
            assert!(
                (s.y1[0] - (-0.1f64).exp()).abs() < 1e-6,
                "{method:?}: {}",
                s.y1[0]
            );
        }
    }

    /// Far from the floor the try limit holds: from 1e120 s, a right-hand side that is never
    /// finite cuts each try by 10, and the step gives up after its 100 tries at
    /// 1e120·10⁻¹⁰⁰ = 1e20 s (the floor, 1e-14 s, is 134 cuts away).
    #[test]
    fn a_step_gives_up_after_its_tries() {
        let tol = Tolerances {
            rtol: 1e-6,
            atol: 1e-6,
            max_step: 1e120,
        };
        let mut f = |_: f64, _: &State| [f64::NAN; 3];
        for (method, mut st) in every_pair(tol, 1e120) {
            let e = st
                .step(&mut f, 0.0, &[1.0, 0.0, 0.0], &[0.0; 3], 1e120)
                .expect_err("never finite");
            assert!(
                (e.h / 1e20 - 1.0).abs() < 1e-12,
                "{method:?} gave up at h = {:e}",
                e.h
            );
            assert_eq!(st.control().rejected, 100, "{method:?}");
        }
    }

    /// What a step costs, counted as the bench counts it: the 5(4) pair 6 evaluations (its
    /// first stage is the last step's end), the 8(5,3) pair 12, and its dense output 3 more,
    /// the 9(8) pair 16 and its interpolant 9 more.
    #[test]
    fn a_step_counts_its_evaluations() {
        let tol = Tolerances {
            rtol: 1.0,
            atol: 1.0,
            max_step: 0.1,
        };
        let mut f = |_: f64, y: &State| [-y[0], 0.0, 0.0];
        let y = [1.0, 0.0, 0.0];
        let f0 = f(0.0, &y);
        for (method, mut st) in every_pair(tol, 0.1) {
            let mut s = st.step(&mut f, 0.0, &y, &f0, 0.1).expect("step");
            let (per_step, dense) = match method {
                Method::Dopri5 => (6, 0),
                Method::Dop853 => (12, 3),
                Method::Vern9 => (16, 9),
            };
            assert_eq!(st.control().evaluations, per_step, "{method:?}");
            st.dense(&mut f, &mut s);
            assert_eq!(
                st.control().evaluations,
                per_step + dense,
                "{method:?} dense"
            );
        }
    }
}
