//! The step loop: time, the integrator, event location and the sink. It owns nothing physical;
//! the model ([`super::model`]) and its subsystems say what happens at each state.

use super::frames::FrameSampler;
use super::guards::{
    COMMAND_GUARDS, DYNAMICS_GUARDS, Guard, GuardValues, MAX_SETTLE, MISS, PRECEDENCE,
    SPEED_GUARDS, STAGE_GUARDS, UPSHIFT,
};
use super::integrator::{self, Step, Stepper, locate_root_traced};
use super::model::{Ctx, Mode, Model, Noted, sign};
use super::rider::{Reading, RiderGuard};
use super::shifts::ShiftTracker;
use super::state::{self as st, State};
use super::{
    CycleSummary, Energy, Event, EventKind, FrameSink, LapSummary, LapTemperatures, RunSummary,
    SimError, SimOptions, SinkClosed, SolverRecord, StopReason, System, ThermalSummary, WearLife,
    WearSummary,
};
use crate::physics::Drive;
use crate::physics::thermal::{max_wear_depth, wear_depth};

impl Energy {
    /// The balance carried by the state: the work integrals and the kinetic energy (the run
    /// starts at rest, so the kinetic change is the kinetic energy now).
    pub(super) fn of_state(gearbox: &crate::physics::Gearbox, y: &State) -> Energy {
        let ke = gearbox.kinetic_energy(y[st::OMEGA1], y[st::OMEGA2]);
        let (input, load, brake, heat) = (
            y[st::INPUT_WORK],
            y[st::LOAD_WORK],
            y[st::BRAKE_WORK],
            y[st::CLUTCH_HEAT],
        );
        Energy {
            input,
            load,
            brake,
            kinetic_change: ke,
            clutch_heat: heat,
            residual: input - load - brake - ke - heat,
        }
    }
}

/// Runs one simulation and writes frames and events to `sink`.
pub fn simulate(
    sys: &System,
    opts: &SimOptions,
    sink: &mut dyn FrameSink,
) -> Result<RunSummary, SimError> {
    // First gear assumes the driven shaft turns slower than the input (Δω > 0 with the one-way
    // clutch locked): second gear must be the faster one.
    if sys
        .gearbox
        .second_ratio
        .partial_cmp(&sys.gearbox.first_ratio)
        != Some(std::cmp::Ordering::Less)
    {
        return Err(SimError::OutsideModel {
            t: 0.0,
            what: "the second-gear ratio n2 must be below the first-gear ratio n1",
        });
    }
    let model = Model::new(sys, opts.tolerances.max_step);
    let peaks = peaks_at(&model.initial_state());
    let mut run = Run {
        ctx: model.initial_ctx(),
        y: model.initial_state(),
        model,
        opts,
        frames: sink.wants_frames().then(|| FrameSampler::new(opts.frames)),
        t: 0.0,
        events: Vec::new(),
        full_engagement: None,
        steps: 0,
        rejected: 0,
        evaluations: 0,
        slip_time: 0.0,
        roll_back_time: 0.0,
        max_error: 0.0,
        peaks,
        interface_below_lining: 0.0,
        reversals_at_release: Vec::new(),
        shift_heat_from: None,
        shifts: ShiftTracker::default(),
        lap_ends: Vec::new(),
        lap: Lap {
            peaks,
            ..Lap::default()
        },
        laps: Vec::new(),
    };
    run.lap_ends = run.model.cycle().map_or_else(Vec::new, |c| c.lap_ends());
    match run.step_loop(sink) {
        Ok(stop) => Ok(run.summary(stop)),
        Err(Interrupt::SinkClosed) => Ok(run.summary(StopReason::Cancelled)),
        Err(Interrupt::Failed(e)) => Err(e),
    }
}

/// Why the step loop left early.
enum Interrupt {
    /// The sink stopped accepting frames.
    SinkClosed,
    /// The run failed.
    Failed(SimError),
}

impl From<SimError> for Interrupt {
    fn from(e: SimError) -> Self {
        Interrupt::Failed(e)
    }
}

impl From<SinkClosed> for Interrupt {
    fn from(_: SinkClosed) -> Self {
        Interrupt::SinkClosed
    }
}

/// Where a guard crosses in a step.
enum Crossing {
    /// Between ((s, g > 0), (s, g ≤ 0)), in units of the step.
    Within((f64, f64), (f64, f64)),
    /// At the step's start: the guard starts at or below zero and falls (a crossing missed at
    /// the instant before, when the guard looked like rising: a condition that turned within
    /// rounding of zero, like a one-way clutch releasing as the rider's command changes).
    AtStart,
}

/// Where a guard at or below zero at `s1` (a fraction of the step: its end, or a stage's node)
/// first crosses it: over the whole stretch when the guard starts above zero; otherwise (a
/// guard that started at zero after a transition, rising, and came down again) between the
/// last of 16 samples of the dense output above zero and the first after it at or below zero;
/// at the start when no sample is above zero and the guard falls.
fn crossing(g0: f64, (s1, g1): (f64, f64), g: impl Fn(f64) -> f64) -> Option<Crossing> {
    if g1 > 0.0 || g1.is_nan() {
        return None;
    }
    if g0 > 0.0 {
        return Some(Crossing::Within((0.0, g0), (s1, g1)));
    }
    if g0.is_nan() {
        return None;
    }
    let mut above = None;
    let mut first_sample = (s1, g1);
    for i in 1..=16 {
        let s = s1 * f64::from(i) / 16.0;
        let v = if i == 16 { g1 } else { g(s) };
        if i == 1 {
            first_sample = (s, v);
        }
        match above {
            _ if v > 0.0 => above = Some((s, v)),
            Some(a) => return Some(Crossing::Within(a, (s, v))),
            None => {}
        }
    }
    // No sample above zero: an excursion shorter than a sixteenth of the stretch, nearer the
    // start, where the guard grows at first order from zero. Halving towards the start finds
    // it if it is there.
    let mut below = first_sample;
    for _ in 0..40 {
        let s = 0.5 * below.0;
        let v = g(s);
        if v > 0.0 {
            return Some(Crossing::Within((s, v), below));
        }
        below = (s, v);
    }
    (g1 < g0).then_some(Crossing::AtStart)
}

/// The breakpoints before `duration` in time order, with points that differ only by rounding
/// (a knot minus the preview landing an ulp from a trace time, or on it) kept once: the second
/// would cost a settle of its own, and a step between them would be too small to take.
fn merge_breakpoints(mut b: Vec<f64>, duration: f64) -> Vec<f64> {
    b.retain(|&t| t < duration);
    b.sort_by(f64::total_cmp);
    b.dedup_by(|later, kept| *later - *kept <= 1e-9 * kept.abs().max(1.0));
    b
}

/// How close in time a located root is to the guard's true root: the root finder's tolerance.
const ROOT_TOLERANCE_S: f64 = 1e-12;

/// The root of `g` in the bracket (s0, g0 > 0), (s1, g1 ≤ 0), in units of a step of `h` s,
/// located to [`ROOT_TOLERANCE_S`]. With `iterations`, it is left holding the root finder's
/// samples (s, g).
fn root_in(
    g: impl Fn(f64) -> f64,
    ((s0, g0), (s1, g1)): ((f64, f64), (f64, f64)),
    h: f64,
    mut iterations: Option<&mut Vec<(f64, f64)>>,
) -> f64 {
    let width = s1 - s0;
    let u = locate_root_traced(
        |u| g(s0 + u * width),
        g0,
        g1,
        ROOT_TOLERANCE_S / (h * width).max(ROOT_TOLERANCE_S),
        iterations.as_deref_mut(),
    );
    if let Some(it) = iterations {
        for (s, _) in it.iter_mut() {
            *s = s0 + *s * width;
        }
    }
    s0 + width * u
}

/// Whether a crossing at `t` comes before the earliest found so far; at the same instant the
/// one found first (earlier in [`PRECEDENCE`]) stays.
fn earlier(first: Option<(f64, Guard)>, t: f64) -> bool {
    first.is_none_or(|(t_first, _)| t < t_first)
}

/// The laws every accepted stretch keeps, from the state `y0` at its start to its end: no speed
/// below zero unless the vehicle rolls back, and then none above (a stop is located either
/// way), and no slip heat below zero (the clutch's frozen slip direction is the slip's).
/// Rounding is allowed for.
fn check_invariants(y0: &State, step: &Step<{ st::N }>, backward: bool) -> Result<(), SimError> {
    let y1 = &step.y1;
    for (i, name) in [(st::OMEGA1, "input"), (st::OMEGA2, "driven")] {
        let (wrong, way) = if backward {
            (
                y1[i] > SPEED_FLOOR_RAD_S,
                "forwards while the vehicle rolls back",
            )
        } else {
            (y1[i] < -SPEED_FLOOR_RAD_S, "backwards")
        };
        if wrong {
            return Err(SimError::Invariant {
                t: step.t1(),
                what: format!(
                    "the {name} shaft turns {way} ({:.3e} rad/s) without a located stop",
                    y1[i]
                ),
            });
        }
    }
    // A run that melts its drum has left what the thermal model describes (and soon what f64
    // holds: the wear rate doubles every 30 K): it stops and says why, rather than failing on
    // a non-finite wear volume.
    if y1[st::DRUM_T].max(y1[st::LINING_T]) > MELT_K {
        return Err(SimError::OutsideModel {
            t: step.t1(),
            what: "the drum or the shoes pass 1500 °C, beyond the thermal model (steel melts near 1400 °C): the drive puts more heat into this clutch than it can take",
        });
    }
    let (q0, q1) = (y0[st::CLUTCH_HEAT], y1[st::CLUTCH_HEAT]);
    if heat_fell(q0, q1) {
        return Err(SimError::Invariant {
            t: step.t1(),
            what: format!(
                "the clutch's slip heat decreased by {:.3e} J: its slip direction is not the slip's",
                q0 - q1
            ),
        });
    }
    Ok(())
}

/// The box that a step's inside stages' speeds (ω1, ω2) span, rad/s.
#[derive(Debug, Clone, Copy, PartialEq)]
struct SpeedBox {
    lo: (f64, f64),
    hi: (f64, f64),
}

impl SpeedBox {
    /// The box of the stages' derivatives' θ̇ = ω.
    fn of<const N: usize>(stages: &[[f64; N]]) -> Self {
        let mut b = SpeedBox {
            lo: (f64::INFINITY, f64::INFINITY),
            hi: (f64::NEG_INFINITY, f64::NEG_INFINITY),
        };
        for k in stages {
            let (w1, w2) = (k[st::THETA1], k[st::THETA2]);
            b.lo = (b.lo.0.min(w1), b.lo.1.min(w2));
            b.hi = (b.hi.0.max(w1), b.hi.1.max(w2));
        }
        b
    }

    /// How far the box strays from the speeds `w`: the largest |Δω1| plus the largest |Δω2|.
    fn stray(&self, (w1, w2): (f64, f64)) -> f64 {
        let most = |lo: f64, hi: f64, w: f64| (lo - w).abs().max((hi - w).abs());
        most(self.lo.0, self.hi.0, w1) + most(self.lo.1, self.hi.1, w2)
    }

    /// How far a guard whose slope in the speeds is at most `slope` (per rad/s of |Δω1| +
    /// |Δω2|) can fall over the box from its value at the speeds `w`: one further above zero
    /// at `w` cannot reach zero inside.
    fn reach(&self, slope: f64, w: (f64, f64)) -> f64 {
        slope * self.stray(w)
    }

    fn corners(&self) -> [(f64, f64); 4] {
        let (lo, hi) = (self.lo, self.hi);
        [(lo.0, lo.1), (lo.0, hi.1), (hi.0, lo.1), (hi.0, hi.1)]
    }
}

/// The earliest node (stages are not in node order) whose stage's item (its derivative, or
/// the rider's reading at it) `at` reads at or below zero.
fn earliest_at_or_below_zero<T>(
    nodes: &[f64],
    items: &[T],
    mut at: impl FnMut(&T) -> f64,
) -> Option<f64> {
    (nodes.iter().zip(items))
        .filter(|(_, k)| at(k) <= 0.0)
        .map(|(&c, _)| c)
        .reduce(f64::min)
}

/// The earliest inside stage's node at which each of [`STAGE_GUARDS`] was seen at or below
/// zero (+∞ where none was): [`Run::stage_dips`].
type StageDips = [f64; STAGE_GUARDS.len()];

/// The stretches of a step, between two of its samples in time order (its ends and its inside
/// stages), where the trace miss may dip to zero and back unseen by any sample
/// ([`Run::miss_grazes`]), as fractions of the step; the dense output is searched there.
#[derive(Debug, Clone, Copy)]
struct Grazes {
    at: [(f64, f64); MAX_SAMPLES - 1],
    n: usize,
}

impl Grazes {
    fn iter(&self) -> impl Iterator<Item = &(f64, f64)> {
        self.at[..self.n].iter()
    }
}

/// The most samples a step has for [`Run::miss_grazes`]: its two ends and the inside stages
/// of the stepper with the most (Verner's 9(8) pair: 13).
const MAX_SAMPLES: usize = 16;

/// The golden-section iterations of a graze's search: the bracket to 4e-9 of the stretch.
const GRAZE_ITERATIONS: usize = 40;

const _: () = assert!(
    MAX_SAMPLES >= 2 + 13,
    "the ends and Verner's 13 inside stages"
);

/// The rate of a rider's speed error ė = dv_trace/dt − k·ω̇2 (m/s²) in magnitude, for the
/// trace's slope and k, the speed per driven-shaft rad/s (`(slope, k)`), at a driven-shaft
/// acceleration `a`, rad/s².
fn error_rate((slope, k): (f64, f64), a: f64) -> f64 {
    (slope - k * a).abs()
}

/// The least value of the trace miss over a step's samples and the fastest its speed error can
/// change there ([`error_rate`]): from the guard at both ends `g`, the driven shaft's
/// acceleration there `a_ends`, and each inside stage's (e², ω̇2). The guard is monotone in e²
/// (`miss` reads it), so its least value is at the stages' least or largest e²; |ė| is convex in
/// ω̇2, so it is largest at one of their extremes. Comparisons rather than `f64::min`, which
/// also orders NaN and costs twice as much here: a NaN only leaves the extremes as they were.
fn miss_extremes(
    miss: impl Fn(f64) -> f64,
    g: (f64, f64),
    a_ends: (f64, f64),
    stages: impl Iterator<Item = (f64, f64)>,
    rate_of: (f64, f64),
) -> (f64, f64) {
    let extend = |(lo, hi): &mut (f64, f64), x: f64| {
        if x < *lo {
            *lo = x;
        }
        if x > *hi {
            *hi = x;
        }
    };
    let (mut e2, mut a) = ((f64::INFINITY, 0.0), (a_ends.0, a_ends.0));
    extend(&mut a, a_ends.1);
    for (e2_i, a_i) in stages {
        extend(&mut e2, e2_i);
        extend(&mut a, a_i);
    }
    let least = g.0.min(g.1).min(miss(e2.0)).min(miss(e2.1));
    let fastest = error_rate(rate_of, a.0).max(error_rate(rate_of, a.1));
    (least, fastest)
}

/// Whether the trace miss can reach zero between two samples `(s, g, |ė|)` a fraction `ds`
/// of a step of `h` s apart (g the guard, ė the speed error's rate there, m/s²). The guard
/// is ±(|e| − tol), so it changes at |ė|; while ė is monotone between the two (a stretch
/// shorter than the rider's own transients), |ė| stays within its larger end value, and a
/// dip to zero from g_a and back to g_b takes g_a + g_b ≤ max|ė|·ds·h. The test allows twice
/// that, for an ė that is not quite monotone there.
fn may_graze((g_a, de_a): (f64, f64), (g_b, de_b): (f64, f64), ds: f64, h: f64) -> bool {
    g_a + g_b < 2.0 * de_a.max(de_b) * ds * h
}

/// The stretches between neighbouring samples `(s, g, |ė|)` of a step of `h` s that
/// [`may_graze`], in time order; `fill` writes the samples and says how many. Out of line: a
/// step rarely comes here ([`Run::miss_grazes`]).
#[cold]
#[inline(never)]
fn graze_stretches(
    fill: impl FnOnce(&mut [(f64, f64, f64); MAX_SAMPLES]) -> usize,
    h: f64,
) -> Option<Grazes> {
    let mut samples = [(0.0, 0.0, 0.0); MAX_SAMPLES];
    let n = fill(&mut samples);
    let samples = &mut samples[..n];
    samples.sort_unstable_by(|a, b| a.0.total_cmp(&b.0));
    let mut out = Grazes {
        at: [(0.0, 0.0); MAX_SAMPLES - 1],
        n: 0,
    };
    for w in samples.windows(2) {
        let ((s_a, g_a, de_a), (s_b, g_b, de_b)) = (w[0], w[1]);
        if may_graze((g_a, de_a), (g_b, de_b), s_b - s_a, h) {
            out.at[out.n] = (s_a, s_b);
            out.n += 1;
        }
    }
    (out.n > 0).then_some(out)
}

/// What the looks inside a step found for [`Run::first_crossing`]: the stages' dips
/// ([`Run::stage_dips`]), the trace miss's stretches that may graze zero ([`Run::miss_grazes`]),
/// a guard of the dynamics leaning towards zero ([`leaning_stretch`]), and the stepper's nodes.
#[derive(Clone, Copy)]
struct Inside<'a> {
    dips: Option<&'a StageDips>,
    grazes: Option<&'a Grazes>,
    lean: Option<Lean>,
    nodes: &'static [f64],
}

/// A guard of the dynamics (the break-away, the unhold) whose least sample over a step leans
/// towards zero ([`leaning_stretch`]): its place `k` in [`PRECEDENCE`] and the stretch, as
/// fractions of the step, that the dense output is searched over.
#[derive(Debug, Clone, Copy)]
struct Lean {
    k: usize,
    stretch: (f64, f64),
}

/// Where the least of a guard's samples `(s, g)` over a step (its ends and its inside stages)
/// is one inside the step, nearer zero than it is below the higher of its two neighbours in
/// time, a dip to zero and back may lie between those neighbours: that stretch. This is a
/// heuristic, not a bound (the guards of the dynamics have no rate at the samples to bound a
/// dip with, as the trace miss has): it takes the dips that the samples show as a low point,
/// the one between the 8(5,3) pair's nodes at 0.33 and 0.6 of a step included, and a stage's
/// own dip below zero that the dense output does not confirm at the nodes. A least sample at
/// an end is a guard that falls or rises through the step, not a low point inside it.
fn leaning_stretch(samples: &mut [(f64, f64)]) -> Option<(f64, f64)> {
    samples.sort_unstable_by(|a, b| a.0.total_cmp(&b.0));
    let least = (samples.iter().enumerate()).min_by(|a, b| a.1.1.total_cmp(&b.1.1));
    let (i, &(_, g)) = least?;
    if i == 0 || i + 1 == samples.len() || g.is_nan() {
        return None;
    }
    let rise = samples[i - 1].1.max(samples[i + 1].1) - g;
    (g < rise).then_some((samples[i - 1].0, samples[i + 1].0))
}

/// The first point of [a, b] that golden-section search for the least value of `g` finds at or
/// below zero, within `iterations` (each narrows the bracket by 0.618), with `g` there.
fn golden_dip(g: impl Fn(f64) -> f64, a: f64, b: f64, iterations: usize) -> Option<(f64, f64)> {
    let probes = golden(|s| -g(s), (a, b), iterations, |v| v >= 0.0);
    probes
        .into_iter()
        .find(|&(_, v)| v >= 0.0)
        .map(|(x, v)| (x, -v))
}

/// What the guards read of the rider's command and of the dynamics ([`Noted`]) at the latest
/// right-hand-side evaluations, by time: those of a step's inside stages are among them (its
/// last attempt's evaluations are the latest, in the stages' order), and [`Run::stage_dips`]
/// reads the rider's guards and those of the dynamics from them at no evaluation.
struct Notes {
    /// (t, what was noted); t is NaN where nothing is kept yet (NaN equals no time).
    at: [(f64, Noted); NOTES_KEPT],
    next: usize,
}

/// More than one attempt of the stepper with the most stages evaluates (Verner's 9(8) pair:
/// 16 with the next step's first).
const NOTES_KEPT: usize = 32;

impl Notes {
    fn new() -> Self {
        let empty = Noted {
            rider: Reading {
                unsaturated: f64::NAN,
                ff_force: f64::NAN,
                feedforward: f64::NAN,
                error: f64::NAN,
            },
            dynamics_guard: f64::NAN,
        };
        Notes {
            at: [(f64::NAN, empty); NOTES_KEPT],
            next: 0,
        }
    }

    fn note(&mut self, t: f64, noted: Noted) {
        self.at[self.next] = (t, noted);
        self.next = (self.next + 1) % NOTES_KEPT;
    }

    /// Where the latest reading at time `t` exactly is kept (a stage's time is the stepper's
    /// own t0 + c·h, the same rounding), if one is.
    fn position(&self, t: f64) -> Option<usize> {
        (1..=NOTES_KEPT)
            .map(|back| (self.next + NOTES_KEPT - back) % NOTES_KEPT)
            .find(|&p| self.at[p].0 == t)
    }

    /// The readings at the times `times`, in the order evaluated: each is looked for right
    /// after the one before it first, then among all.
    fn read(&self, times: impl Iterator<Item = f64>, out: &mut [Option<Noted>]) {
        let mut last: Option<usize> = None;
        for (o, t) in out.iter_mut().zip(times) {
            let next = last.map(|p| (p + 1) % NOTES_KEPT);
            let found = next
                .filter(|&p| self.at[p].0 == t)
                .or_else(|| self.position(t));
            *o = found.map(|p| self.at[p].1);
            last = found;
        }
    }
}

/// Whether the slip heat, which only grows, fell from `q0` to `q1` J by more than rounding:
/// 1e-9 of it, or 1e-9 J near zero.
fn heat_fell(q0: f64, q1: f64) -> bool {
    q1 < q0 - 1e-9 * q0.abs().max(1.0)
}

/// Whether a step with no guard crossing, over which the slip heat went from `q0` to `q1` J,
/// passed a slip reversal between its ends: the heat fell ([`heat_fell`]). Steps of 1e-9 s or
/// less are let through to the invariant check, so halving them cannot go on for ever.
pub(super) fn hides_a_reversal(q0: f64, q1: f64, h: f64) -> bool {
    heat_fell(q0, q1) && h > 1e-9
}

/// The peaks counted from a run's or a lap's start: the drum's and the shoes' temperatures
/// there, and the drum's for the interface (as at a lap's end), so a run that starts warm and
/// only cools peaks at its start.
fn peaks_at(y: &State) -> (f64, f64, f64) {
    (y[st::DRUM_T], y[st::LINING_T], y[st::DRUM_T])
}

/// Which peaks may lie inside a step, so that [`Run::track_peaks`] searches its dense output
/// for them: a node whose rate turns from positive to not, the interface where
/// [`interface_may_peak`] says so.
#[derive(Debug, Clone, Copy)]
struct Turns {
    drum: bool,
    shoes: bool,
    interface: bool,
}

impl Turns {
    fn any(self) -> bool {
        self.drum || self.shoes || self.interface
    }
}

/// The thermal nodes whose peaks are located inside steps: drum, shoes.
const PEAK_NODES: [usize; 2] = [st::DRUM_T, st::LINING_T];

/// The largest value of `g` on [a, b] where it rises and then falls: 60 golden-section
/// iterations, to 3e-13 of the interval whatever its size (`g` is a step's dense output, cheap
/// to evaluate).
pub(super) fn interior_max(g: impl Fn(f64) -> f64, a: f64, b: f64) -> f64 {
    golden_max(g, a, b, 60)
}

/// The friction interface's maximum in a step: 30 golden-section iterations, to 5.5e-7 of the
/// step, where a peak's curvature leaves less than 1e-9 K (each evaluation asks the model for
/// the clutch torque, so half the node search's count).
fn interface_max(g: impl Fn(f64) -> f64, a: f64, b: f64) -> f64 {
    golden_max(g, a, b, 30)
}

fn golden_max(g: impl Fn(f64) -> f64, a: f64, b: f64, iterations: usize) -> f64 {
    let [(_, g1), (_, g2)] = golden(g, (a, b), iterations, |_| false);
    g1.max(g2)
}

/// Golden-section search towards the largest value of `g` on [a, b]: `iterations` narrowings
/// of the bracket by 0.618, or fewer where `done` accepts a probe's value (read at the start of
/// each); its last two probes (x, g(x)).
fn golden(
    g: impl Fn(f64) -> f64,
    (a, b): (f64, f64),
    iterations: usize,
    done: impl Fn(f64) -> bool,
) -> [(f64, f64); 2] {
    const INV_PHI: f64 = 0.618_033_988_749_894_9;
    let (mut lo, mut hi) = (a, b);
    let mut x1 = hi - INV_PHI * (hi - lo);
    let mut x2 = lo + INV_PHI * (hi - lo);
    let (mut g1, mut g2) = (g(x1), g(x2));
    for _ in 0..iterations {
        if done(g1) || done(g2) {
            break;
        }
        if g1 < g2 {
            lo = x1;
            (x1, g1) = (x2, g2);
            x2 = lo + INV_PHI * (hi - lo);
            g2 = g(x2);
        } else {
            hi = x2;
            (x2, g2) = (x1, g1);
            x1 = hi - INV_PHI * (hi - lo);
            g1 = g(x1);
        }
    }
    [(x1, g1), (x2, g2)]
}

/// The second derivative at both ends of the cubic through (0, q0) and (h, q1) with slopes p0
/// and p1: of the clutch heat, the rates of the slip heat p = dq/dt at a step's ends.
fn end_rates((q0, q1): (f64, f64), (p0, p1): (f64, f64), h: f64) -> (f64, f64) {
    let dq = (q1 - q0) / h;
    (
        (6.0 * dq - 4.0 * p0 - 2.0 * p1) / h,
        (-6.0 * dq + 2.0 * p0 + 4.0 * p1) / h,
    )
}

/// Whether the friction interface may peak inside `step`, from state `y0` with derivative `f0`,
/// above `kept` (the lower of the run's and the lap's interface peaks, K). Its rate at both
/// ends ([`Model::interface_rate`], with the slip heat's rate from the cubic through the clutch
/// heat and its rate at the two ends) must turn from rising to falling, and the cubic of the
/// interface through its ends' values and rates must come within its own rise over the higher
/// end of `kept` (a margin as large as the estimate).
pub(super) fn interface_may_peak(
    m: &Model,
    (y0, f0): (&State, &State),
    step: &Step<{ st::N }>,
    kept: f64,
) -> bool {
    let (p0, p1) = (f0[st::CLUTCH_HEAT], step.f1[st::CLUTCH_HEAT]);
    if p0 <= 0.0 && p1 <= 0.0 {
        // No slip heat at either end: the interface is the drum there.
        return false;
    }
    let h = step.h;
    let q = (y0[st::CLUTCH_HEAT], step.y1[st::CLUTCH_HEAT]);
    let (p_rate0, p_rate1) = end_rates(q, (p0, p1), h);
    let (s0, s1) = (
        h * m.interface_rate(y0, f0, p0, p_rate0),
        h * m.interface_rate(&step.y1, &step.f1, p1, p_rate1),
    );
    if !(s0 > 0.0 && s1 < 0.0) {
        return false;
    }
    let (v0, v1) = (
        m.interface_temperature(y0, p0),
        m.interface_temperature(&step.y1, p1),
    );
    // The estimate's own rise above the higher end is its margin: top + (top − end).
    let top = hermite_max(v0, v1, s0, s1);
    2.0 * top - v0.max(v1) > kept
}

/// The largest value on s ∈ [0, 1] of the cubic with values `v0`, `v1` and slopes (per unit
/// s) `s0`, `s1` at its ends: where its derivative's quadratic has a root inside, or an end.
fn hermite_max(v0: f64, v1: f64, s0: f64, s1: f64) -> f64 {
    let at = |s: f64| {
        let (s2, s3) = (s * s, s * s * s);
        (2.0 * s3 - 3.0 * s2 + 1.0) * v0
            + (s3 - 2.0 * s2 + s) * s0
            + (-2.0 * s3 + 3.0 * s2) * v1
            + (s3 - s2) * s1
    };
    // H'(s) = a·s² + b·s + s0, its roots q/a and s0/q with q = −(b + sign(b)·√disc)/2: no
    // cancellation where a is small against b (a peak nearly symmetric about the middle).
    let a = 6.0 * (v0 - v1) + 3.0 * (s0 + s1);
    let b = 6.0 * (v1 - v0) - 4.0 * s0 - 2.0 * s1;
    let disc = b * b - 4.0 * a * s0;
    let mut best = v0.max(v1);
    let roots = if disc < 0.0 {
        [f64::NAN; 2]
    } else {
        let q = -0.5 * (b + b.signum() * disc.sqrt());
        [q / a, s0 / q]
    };
    for s in roots {
        if s > 0.0 && s < 1.0 {
            best = best.max(at(s));
        }
    }
    best
}

/// The temperature at which a run stops: 1500 °C, K.
const MELT_K: f64 = 1500.0 + 273.15;

/// How close below a breakpoint (relative to its time) a step's end counts as on it.
const BREAKPOINT_SNAP: f64 = 1e-12;

/// How far below zero a speed may round, rad/s.
const SPEED_FLOOR_RAD_S: f64 = 1e-6;

/// The step loop's state: time, state vector, context and what has been reported.
struct Run<'a> {
    model: Model<'a>,
    opts: &'a SimOptions,
    /// The frame sampler, when the sink wants frames.
    frames: Option<FrameSampler>,
    ctx: Ctx,
    t: f64,
    y: State,
    events: Vec<Event>,
    full_engagement: Option<(f64, f64)>,
    steps: u64,
    rejected: u64,
    evaluations: u64,
    /// Time slipping with the shoes on the drum, s.
    slip_time: f64,
    /// Time the vehicle rolled backwards, s.
    roll_back_time: f64,
    /// Largest |v − v_trace| seen, m/s.
    max_error: f64,
    /// Highest drum, lining and interface temperatures seen, K.
    peaks: (f64, f64, f64),
    /// The most the lining's node ran above the friction interface while slipping, K.
    interface_below_lining: f64,
    /// When the slip reversed unresolved at the shoes' release speed
    /// ([`Model::reverses_at_release`]), s.
    reversals_at_release: Vec<f64>,
    /// The clutch heat at the last upshift start, J.
    shift_heat_from: Option<f64>,
    /// The shifts' durations and acceleration steps so far.
    shifts: ShiftTracker,
    /// A cycle's lap ends, s; the lap under way; the laps done.
    lap_ends: Vec<f64>,
    lap: Lap,
    laps: Vec<LapSummary>,
}

/// The lap under way: where its figures started, and its peaks so far (K).
#[derive(Debug, Default, Clone, Copy)]
struct Lap {
    start: f64,
    heat: f64,
    slip_time: f64,
    theta2: f64,
    peaks: (f64, f64, f64),
}

/// A located crossing for the solver trace: its time, guard, the step it lies in and the root
/// finder's iterations (t, g).
type LocatedRoot<'s> = (f64, Guard, &'s Step<{ st::N }>, Vec<(f64, f64)>);

/// What the step loop carries from one step to the next besides the run's own state.
struct Loop {
    stepper: Stepper<{ st::N }>,
    breakpoints: Vec<f64>,
    next_break: usize,
    /// The guards at the current state, kept from the last step's end while nothing changed.
    g0: GuardValues,
    guards_valid: bool,
    /// The derivative at the current state (the stepper's first stage).
    f0: State,
    /// The step size the mechanics had when a warm rest began (see [`Run::take_step`]).
    rest_h: Option<f64>,
    tracing: bool,
    root_trace: Vec<(f64, f64)>,
    /// Guards that crossed at the start of a step at `spent_at` without changing anything.
    spent: Vec<Guard>,
    spent_at: Option<f64>,
    /// Crossings taken in a row at the start of their step (no time between them).
    at_instant: usize,
    /// The last crossing taken: its time and guard.
    taken: Option<(f64, Guard)>,
    /// What the latest evaluations noted for the guards read at the stages.
    notes: Notes,
}

impl Run<'_> {
    /// Ends the lap under way at the current time.
    fn close_lap(&mut self) {
        let y = &self.y;
        let lap = self.lap;
        let to_m = self.model.metres_per_driven_rad();
        self.laps.push(LapSummary {
            start: lap.start,
            end: self.t,
            distance: (y[st::THETA2] - lap.theta2) * to_m,
            clutch_heat: y[st::CLUTCH_HEAT] - lap.heat,
            slip_time: self.slip_time - lap.slip_time,
            temperatures: self.model.heat.map(|_| LapTemperatures {
                drum_peak: lap.peaks.0.max(y[st::DRUM_T]),
                shoe_peak: lap.peaks.1.max(y[st::LINING_T]),
                interface_peak: lap.peaks.2.max(y[st::DRUM_T]),
                drum_end: y[st::DRUM_T],
                shoe_end: y[st::LINING_T],
            }),
        });
        self.lap = Lap {
            start: self.t,
            heat: y[st::CLUTCH_HEAT],
            slip_time: self.slip_time,
            theta2: y[st::THETA2],
            peaks: peaks_at(y),
        };
    }

    fn summary(mut self, stop: StopReason) -> RunSummary {
        if self.laps.len() < self.lap_ends.len() && self.t > self.lap.start {
            self.close_lap();
        }
        let y = &self.y;
        let cycle = self.model.cycle().map(|c| {
            let g = &self.model.sys.gearbox;
            let distance = c.scooter.rear_wheel_radius * y[st::THETA2] / g.second_ratio;
            let (t0, _) = c.trace.span();
            let trace_distance = c.trace.distance_between(t0.max(0.0), self.t);
            let missed = self.time_between(EventKind::TraceMissStart, EventKind::TraceMissEnd);
            CycleSummary {
                trace: c.trace.name().to_string(),
                duration: self.t,
                distance,
                trace_distance,
                speed_error_rms: if self.t > 0.0 {
                    (y[st::SQUARED_ERROR] / self.t).sqrt()
                } else {
                    0.0
                },
                speed_error_max: self.max_error,
                time_missed: missed,
                slip_time: self.slip_time,
                roll_back_time: self.roll_back_time,
                brake_work: y[st::BRAKE_WORK],
                trace_max_acceleration: c.trace.max_slope(),
                trace_tolerance: c.trace_tolerance,
                laps: self.laps.clone(),
            }
        });
        let heat_in = y[st::CLUTCH_HEAT];
        let thermal = self.model.heat.map(|h| {
            let (td, ts) = (y[st::DRUM_T], y[st::LINING_T]);
            let stored = h.stored(td, ts);
            ThermalSummary {
                heat_in,
                stored,
                cooled: y[st::COOLED],
                residual: heat_in - stored - y[st::COOLED],
                drum_peak: self.peaks.0.max(td),
                shoe_peak: self.peaks.1.max(ts),
                interface_peak: self.peaks.2.max(td),
                drum_final: td,
                shoe_final: ts,
                time_over_limit: self
                    .time_between(EventKind::LiningOverTemperature, EventKind::LiningCooled),
                interface_below_lining: self.interface_below_lining,
            }
        });
        let wear = self.model.sys.thermal.as_ref().map(|t| {
            let clutch = &self.model.sys.clutch;
            let volume = y[st::WEAR];
            let (max_depth, max_depth_angle) = max_wear_depth(clutch, volume);
            let runs_to_limit = t.wear.wear_limit / max_depth;
            // A life in distance needs a ride that goes forward: one that ends behind its
            // start (rolled back down a hill) has no distance to count the wear against.
            let life = match &cycle {
                _ if max_depth <= 0.0 => None,
                Some(c) if c.distance > 0.0 => Some(WearLife::Distance(c.distance * runs_to_limit)),
                Some(_) => None,
                None => Some(WearLife::Launches(runs_to_limit)),
            };
            WearSummary {
                volume,
                max_depth,
                max_depth_angle,
                toe_depth: wear_depth(clutch, volume, clutch.params().lining_end),
                life,
            }
        });
        RunSummary {
            config: self.model.sys.config,
            full_engagement: self.full_engagement,
            energy: Energy::of_state(&self.model.sys.gearbox, y),
            events: self.events,
            steps: self.steps,
            rejected_steps: self.rejected,
            evaluations: self.evaluations,
            frames: self.frames.as_ref().map_or(0, |f| f.frames),
            end_time: self.t,
            stop,
            cycle,
            thermal,
            wear,
            shifts: self.shifts.finish(),
            reversals_at_release: self.reversals_at_release,
        }
    }

    /// Time spent between events of kind `start` and the next of kind `end` (or the run's
    /// end), s.
    fn time_between(&self, start: EventKind, end: EventKind) -> f64 {
        let mut total = 0.0;
        let mut since = None;
        for e in &self.events {
            if e.kind == start {
                since = Some(e.t);
            } else if e.kind == end {
                total += e.t - since.take().unwrap_or(e.t);
            }
        }
        if let Some(t) = since {
            total += self.t - t;
        }
        total
    }

    /// The times at which the right-hand side changes form: torque phases, or a cycle's trace
    /// points and its acceleration's knots `preview` earlier.
    fn breakpoints(&self) -> Vec<f64> {
        let duration = self.opts.duration;
        let b: Vec<f64> = match &self.model.sys.drive {
            Drive::Phases(p) => p.iter().skip(1).map(|ph| ph.start).collect(),
            Drive::Scooter(_) => Vec::new(),
            Drive::Cycle(c) => c
                .trace
                .times()
                .iter()
                .copied()
                .chain(
                    c.trace
                        .acceleration_knots()
                        .iter()
                        .map(|&t| t - c.rider.preview),
                )
                .filter(|&t| t > 0.0)
                .collect(),
        };
        merge_breakpoints(b, duration)
    }

    fn step_loop(&mut self, sink: &mut dyn FrameSink) -> Result<StopReason, Interrupt> {
        let mut stepper = Stepper::new(self.opts.method, self.opts.tolerances, 1e-4);
        stepper.control().components = self.model.layout();
        let tracing = sink.wants_solver_trace();
        if tracing {
            stepper.control().attempts = Some(Vec::new());
        }
        let mut lp = Loop {
            stepper,
            breakpoints: self.breakpoints(),
            next_break: 0,
            g0: [0.0; PRECEDENCE.len()],
            guards_valid: false,
            f0: [0.0; st::N],
            rest_h: None,
            tracing,
            root_trace: Vec::new(),
            spent: Vec::new(),
            spent_at: None,
            taken: None,
            at_instant: 0,
            notes: Notes::new(),
        };
        let result = self.steps_until_stop(sink, &mut lp);
        let c = lp.stepper.control();
        (self.evaluations, self.rejected) = (c.evaluations, c.rejected);
        let stop = result?;
        self.flush_all(sink)?;
        Ok(stop)
    }

    fn steps_until_stop(
        &mut self,
        sink: &mut dyn FrameSink,
        lp: &mut Loop,
    ) -> Result<StopReason, Interrupt> {
        if let Some(fs) = &mut self.frames {
            let f = fs.observe(&self.model, &self.ctx, 0.0, &self.y, None);
            sink.frame(&f)?;
        }
        let mut stop = self.settle(sink, None)?;
        lp.f0 = self.derivative()?;
        while stop.is_none() {
            let t_end = lp
                .breakpoints
                .get(lp.next_break)
                .copied()
                .unwrap_or(self.opts.duration);
            // A step that ends within rounding of the next breakpoint (steps of a max_step that
            // divides the breakpoints' spacing add up an ulp short of it) has arrived there: the
            // remaining 1e-12 s is no step an integrator can take.
            if t_end - self.t <= BREAKPOINT_SNAP * t_end.abs().max(1.0) && self.t < t_end {
                self.t = t_end;
            }
            if self.t >= t_end {
                if lp.next_break < lp.breakpoints.len() {
                    lp.next_break += 1;
                    // Breakpoints are merged apart, so the next lies ahead: passing one never
                    // leaves the loop at the same instant for ever.
                    debug_assert!(
                        lp.breakpoints
                            .get(lp.next_break)
                            .is_none_or(|&b| b > self.t),
                        "breakpoint {} at {:?} s is not after t = {} s",
                        lp.next_break,
                        lp.breakpoints.get(lp.next_break),
                        self.t
                    );
                    lp.guards_valid = false;
                    self.model.at_breakpoint(&mut self.ctx, self.t);
                    stop = self.settle(sink, None)?;
                    lp.f0 = self.derivative()?;
                    continue;
                }
                let before = self.ctx;
                self.push_event(
                    sink,
                    EventKind::OperatingLimit,
                    &before,
                    "time limit of the scene".into(),
                )?;
                return Ok(StopReason::TimeLimit);
            }
            let before = (self.t, lp.stepper.control().rejected, lp.at_instant);
            stop = self.take_step(sink, lp, t_end)?;
            // Every pass either moves time on, or retries (a rejection counted), or takes a
            // crossing at its instant (counted against MAX_SETTLE): a pass that does none of
            // these would loop for ever.
            debug_assert!(
                self.t > before.0
                    || lp.stepper.control().rejected > before.1
                    || lp.at_instant > before.2
                    || stop.is_some(),
                "a pass of the step loop at t = {} s changed nothing",
                before.0
            );
        }
        Ok(stop.unwrap_or(StopReason::TimeLimit))
    }

    /// The step limit: attempts, not only accepted steps (as Hairer's nmax), past
    /// `max_steps` are a runaway: a broken error estimate that rejects nearly every try, or
    /// a step refused again and again for a reversal it hides (a retry that does not shrink).
    fn within_step_limit(&self, lp: &mut Loop) -> Result<(), SimError> {
        let attempts = self.steps + lp.stepper.control().rejected;
        if attempts > self.opts.max_steps {
            return Err(SimError::StepLimit {
                t: self.t,
                steps: attempts,
            });
        }
        Ok(())
    }

    /// One accepted step towards `t_end`, cut at the first guard crossing in it (whose
    /// transition then fires); a rest at ambient is skipped to `t_end` at once.
    fn take_step(
        &mut self,
        sink: &mut dyn FrameSink,
        lp: &mut Loop,
        t_end: f64,
    ) -> Result<Option<StopReason>, Interrupt> {
        let resting = self.ctx.mode == Mode::Rest && self.model.cycle().is_none();
        if resting && self.model.at_ambient(&self.y) {
            // Nothing moves or cools until the torques change.
            if let Some(fs) = &mut self.frames {
                fs.push(Step::constant(self.t, t_end - self.t, self.y), self.ctx);
                fs.flush_older_than(&self.model, f64::INFINITY, |f| sink.frame(&f))?;
            }
            self.t = t_end;
            return Ok(None);
        }
        // A rest with the clutch still warm is stepped for its cooling alone; the step size it
        // grows to is not the one the mechanics resumes with, so the steps and events after it
        // are those of a rest skipped.
        match (resting, lp.rest_h) {
            (true, None) => lp.rest_h = Some(lp.stepper.control().h),
            (false, Some(h)) => {
                lp.stepper.control().h = h;
                lp.rest_h = None;
            }
            _ => {}
        }
        let ctx = self.ctx;
        let model = &self.model;
        let notes = &mut lp.notes;
        let mut noting = |t: f64, y: &State| model.rhs_noting(&ctx, t, y, |n| notes.note(t, n));
        let mut step = lp
            .stepper
            .step(&mut noting, self.t, &self.y, &lp.f0, t_end - self.t)
            .map_err(|e| SimError::StepTooSmall { t: e.t, h: e.h })?;
        let mut f = |t: f64, y: &State| model.rhs(&ctx, t, y);
        if let Some(i) = step.y1.iter().position(|v| !v.is_finite()) {
            return Err(SimError::NonFinite {
                t: step.t1(),
                quantity: st::NAMES[i],
            }
            .into());
        }
        if !lp.guards_valid {
            self.model.guards(&ctx, self.t, &self.y, &mut lp.g0);
        }
        let mut g1s = [0.0; PRECEDENCE.len()];
        self.model.guards(&ctx, step.t1(), &step.y1, &mut g1s);
        // A step over which the slip heat falls and no guard crosses has passed a slip
        // reversal that its ends do not show (the slip went through zero and back): it is
        // retried at half its length until the reversal shows at an end, where the lock-up
        // guard locates it.
        let (q0, q1) = (self.y[st::CLUTCH_HEAT], step.y1[st::CLUTCH_HEAT]);
        let crosses = g1s.iter().any(|g| *g <= 0.0);
        if !crosses && hides_a_reversal(q0, q1, step.h) {
            lp.stepper.control().refuse_last(0.5 * step.h);
            self.within_step_limit(lp)?;
            return Ok(None);
        }
        let (dips, lean) = self.stage_dips(&ctx, lp, (&g1s, &step));
        // Also where a stage saw the miss at or below zero: the dense output may not confirm
        // it at the nodes, and the dip is then sought between the samples.
        // The guard whose crossing was taken at this step's start, if one was.
        let taken = lp.taken.filter(|&(t, _)| t == step.t0).map(|(_, g)| g);
        let grazes = self.miss_grazes(&ctx, lp, (&g1s, &step), taken);
        self.steps += 1;
        self.within_step_limit(lp)?;
        // A thermal node that turns from warming to cooling within the step peaks inside it;
        // so may the friction interface, above the peaks so far.
        let heat = self.model.heat.is_some();
        let [drum, shoes] = PEAK_NODES.map(|i| heat && lp.f0[i] > 0.0 && step.f1[i] <= 0.0);
        let turns = Turns {
            drum,
            shoes,
            interface: heat
                && interface_may_peak(
                    &self.model,
                    (&self.y, &lp.f0),
                    &step,
                    self.peaks.2.min(self.lap.peaks.2),
                ),
        };
        // The dense output only where something reads inside the step: a guard at or below
        // zero at its end (a crossing to locate), a peak, the frames, the solver trace.
        if self.frames.is_some()
            || lp.tracing
            || crosses
            || dips.is_some()
            || grazes.is_some()
            || lean.is_some()
            || turns.any()
        {
            lp.stepper.dense(&mut f, &mut step);
        }
        let g_start = lp.g0;
        if lp.spent_at.is_some_and(|t| t != self.t) {
            lp.spent_at = None;
            lp.spent.clear();
        }
        let crossing = self.first_crossing(
            &ctx,
            &step,
            (&mut lp.g0, &g1s),
            &Inside {
                dips: dips.as_ref(),
                grazes: grazes.as_ref(),
                lean,
                nodes: lp.stepper.inside_stages().0,
            },
            (&lp.spent, taken),
            lp.tracing.then_some(&mut lp.root_trace),
        );
        // The step cut at the crossing, a copy made only where there is one (a step is ten
        // arrays of the state).
        let cut = match crossing {
            Some((t_root, _)) => {
                let mut cut = step;
                cut.truncate(t_root);
                // The same for the step cut at a crossing: a reversal hidden before the first
                // guard that crosses (a rider's or the motor's, with the slip through zero and
                // back before it) leaves the cut step with less heat than it started with. It
                // is retried at half the cut's length, from the guards as they were.
                if hides_a_reversal(q0, cut.y1[st::CLUTCH_HEAT], t_root - step.t0) {
                    lp.g0 = g_start;
                    lp.root_trace.clear();
                    self.steps -= 1;
                    lp.stepper.control().refuse_last(0.5 * (t_root - step.t0));
                    self.within_step_limit(lp)?;
                    return Ok(None);
                }
                Some(cut)
            }
            None => None,
        };
        if lp.tracing {
            let attempts = lp.stepper.control().attempts.as_mut().map(std::mem::take);
            self.trace_step(
                sink,
                &ctx,
                attempts.unwrap_or_default(),
                (&g_start, &lp.g0),
                crossing.map(|(t, g)| (t, g, &step, std::mem::take(&mut lp.root_trace))),
            )?;
        }
        lp.guards_valid = crossing.is_none();
        self.account(&ctx, cut.as_ref().unwrap_or(&step), &turns)?;
        let Some(((t_root, guard), taken)) = crossing.zip(cut) else {
            self.t = step.t1();
            self.y = step.y1;
            lp.f0 = step.f1;
            if let Some(fs) = &mut self.frames {
                fs.push(step, ctx);
                let older = self.t - fs.window();
                fs.flush_older_than(&self.model, older, |f| sink.frame(&f))?;
            }
            return Ok(None);
        };
        self.take_crossing(sink, lp, (&step, taken), (ctx, t_root, guard))
    }

    /// The step cut at a guard crossing (`taken`, ending at `t_root`): its frames, the
    /// transition, and what settles after it at the same instant. Crossings at one instant
    /// that keep changing the context are counted and refused past [`MAX_SETTLE`].
    fn take_crossing(
        &mut self,
        sink: &mut dyn FrameSink,
        lp: &mut Loop,
        (step, taken): (&Step<{ st::N }>, Step<{ st::N }>),
        (ctx, t_root, guard): (Ctx, f64, Guard),
    ) -> Result<Option<StopReason>, Interrupt> {
        if let Some(fs) = &mut self.frames
            && t_root > step.t0
        {
            fs.push(taken, ctx);
        }
        // Crossings at the step's start that keep changing the context without time moving
        // on (two guards that undo each other) would loop for ever: after MAX_SETTLE of them
        // the run stops and says so.
        if t_root == step.t0 {
            lp.at_instant += 1;
            if lp.at_instant > MAX_SETTLE {
                return Err(SimError::OutsideModel {
                    t: t_root,
                    what: "the mode machine cannot settle: two transitions keep undoing each other at one instant",
                }
                .into());
            }
        } else {
            lp.at_instant = 0;
        }
        self.t = t_root;
        self.y = taken.y1;
        let before = (self.ctx, self.y);
        let mut stop = self.fire(sink, guard)?;
        lp.taken = Some((self.t, guard));
        if t_root == step.t0 && (self.ctx, self.y) == before {
            // A crossing at the step's start that changes nothing is not taken again there.
            lp.spent_at = Some(self.t);
            lp.spent.push(guard);
        }
        if stop.is_none() {
            stop = self.settle(sink, Some(guard))?;
        }
        lp.f0 = self.derivative()?;
        Ok(stop)
    }

    /// Bookkeeping over an accepted stretch: slip time, and the largest trace error (sampled
    /// at every step's end and every event).
    fn account(
        &mut self,
        ctx: &Ctx,
        step: &Step<{ st::N }>,
        turns: &Turns,
    ) -> Result<(), SimError> {
        check_invariants(&self.y, step, ctx.backward)?;
        let dt = step.t1() - step.t0;
        if ctx.backward {
            self.roll_back_time += dt;
        }
        if ctx.on_drum && matches!(ctx.mode, Mode::First | Mode::Shift(_) | Mode::Held) {
            self.slip_time += dt;
        }
        if let Some(r) = self.model.rider(ctx, step.t1(), &step.y1) {
            self.max_error = self.max_error.max(r.error.abs());
        }
        self.track_peaks(ctx, step, turns);
        // The friction interface runs hotter than the drum: where it passes 1500 °C the wear
        // law (doubling every 30 K) has long stopped meaning anything.
        if self.peaks.2 > MELT_K {
            return Err(SimError::OutsideModel {
                t: step.t1(),
                what: "the friction interface passes 1500 °C, beyond the thermal model (steel melts near 1400 °C): the drive puts more heat into this clutch than it can take",
            });
        }
        if self.shifts.in_upshift() {
            let a = if step.t1() == step.t0 + step.h {
                step.f1[st::OMEGA2]
            } else {
                self.model.rhs(ctx, step.t1(), &step.y1)[st::OMEGA2]
            };
            self.shifts.on_step(a);
        }
        // Steps end on the trace's points, so on every lap's end.
        while self
            .lap_ends
            .get(self.laps.len())
            .is_some_and(|&end| self.t >= end)
        {
            let done = self.laps.len();
            self.close_lap();
            debug_assert!(self.laps.len() > done, "a lap's end closes a lap");
        }
        Ok(())
    }

    /// The peaks at a step's end. The interface needs the slip heat there: a whole step's
    /// end derivative has it; a step cut at an event asks the model. Where a node or the
    /// interface turns within the step (`turns`), its maximum on the
    /// dense output; the drum's bounds the interface's too (the interface is never cooler).
    fn track_peaks(&mut self, ctx: &Ctx, step: &Step<{ st::N }>, turns: &Turns) {
        if self.model.heat.is_some() {
            let m = &self.model;
            let slip_heat =
                |t: f64, y: &State| m.dynamics(ctx, t, y).tau_c * (y[st::OMEGA1] - y[st::OMEGA2]);
            let y = &step.y1;
            let p = if step.t1() == step.t0 + step.h {
                step.f1[st::CLUTCH_HEAT]
            } else {
                slip_heat(step.t1(), y)
            };
            let ti = m.interface_temperature(y, p);
            // The heat is made at the interface and flows into the lining: a lining's node
            // above it means the interface model (the drum's side of the heat) does not hold.
            if p > 0.0 {
                self.interface_below_lining = self.interface_below_lining.max(y[st::LINING_T] - ti);
            }
            let node_max = |turned: bool, i: usize| {
                if turned {
                    interior_max(|t| step.component_at(i, t), step.t0, step.t1())
                } else {
                    f64::NEG_INFINITY
                }
            };
            let drum = node_max(turns.drum, st::DRUM_T);
            let shoe = node_max(turns.shoes, st::LINING_T);
            let interface = if turns.interface {
                let at = |t: f64| {
                    let y = step.at(t);
                    m.interface_temperature(&y, slip_heat(t, &y))
                };
                interface_max(at, step.t0, step.t1())
            } else {
                f64::NEG_INFINITY
            };
            for peaks in [&mut self.peaks, &mut self.lap.peaks] {
                peaks.0 = peaks.0.max(y[st::DRUM_T]).max(drum);
                peaks.1 = peaks.1.max(y[st::LINING_T]).max(shoe);
                peaks.2 = peaks.2.max(ti).max(drum).max(interface);
            }
        }
    }

    /// Where a guard of [`STAGE_GUARDS`] (one that reads only the shaft speeds, the trace miss,
    /// the upshift, the rider's command and feedforward, on a drive cycle the break-away and
    /// the unhold), above zero at both ends of the step
    /// just taken (`lp.g0`, `g1`), is at or below zero at one of its inside stages: the
    /// earliest such stage's node, by guard in [`STAGE_GUARDS`] order (+∞ for the others). A
    /// guard can dip through zero and back within one step, which its ends do not show: a
    /// slip that touches zero between two slipping ends (a rider with 23 times the default
    /// gain locked up 10 s late, WMTC part 1 in A, random overrides), the motor's speed below
    /// a table point and back, a brake let go for 70 ms. The stages' derivatives carry the
    /// speeds there (θ̇ = ω), and their evaluations computed the rider's command and the
    /// dynamics ([`Notes`]), so the look costs no evaluation; a stage's state is only an
    /// approximation, and [`Run::first_crossing`] reads the dense output at the node before
    /// it takes the dip.
    fn stage_dips(
        &self,
        ctx: &Ctx,
        lp: &Loop,
        (g1, step): (&GuardValues, &Step<{ st::N }>),
    ) -> (Option<StageDips>, Option<Lean>) {
        let (g0, y1) = (&lp.g0, &step.y1);
        // The box of the stages' speeds. Each guard is concave in the speeds, so its least
        // value over the box, at a corner, bounds its values at the stages from below.
        let (nodes, stages) = lp.stepper.inside_stages();
        let speeds = SpeedBox::of(stages);
        // A guard further above zero at either end than its slope times the box's stray from
        // that end's speeds cannot reach zero in it.
        let slope = self.model.speed_guard_slope();
        let reach = |y: &State| speeds.reach(slope, (y[st::OMEGA1], y[st::OMEGA2]));
        let reach = (reach(&self.y), reach(y1));
        // The speed guards read the speeds alone (not the time, nor the other components: a
        // unit test holds them to it), so the step's start stands in for the rest.
        let mut y = self.y;
        let mut guard_at = |j: usize, (w1, w2): (f64, f64)| {
            y[st::OMEGA1] = w1;
            y[st::OMEGA2] = w2;
            self.model.guard(ctx, PRECEDENCE[j], self.t, &y)
        };
        // A dip of the guard at `k` in PRECEDENCE, seen first at the node `c`, in its place
        // among STAGE_GUARDS.
        let mut dips: Option<StageDips> = None;
        let mut mark = |k: usize, c: Option<f64>| {
            if let (Some(c), Some(n)) = (c, STAGE_GUARDS.iter().position(|&j| j == k)) {
                dips.get_or_insert([f64::INFINITY; STAGE_GUARDS.len()])[n] = c;
            }
        };
        let armed = |k: usize| g0[k].is_finite() && g0[k] > 0.0 && g1[k] > 0.0;
        let mut lean = None;
        for j in SPEED_GUARDS {
            if !(g0[j] > 0.0 && g0[j] <= reach.0 && g1[j] > 0.0 && g1[j] <= reach.1) {
                continue;
            }
            // Four corners are cheaper than ten or thirteen stages, not than four.
            let corners = speeds.corners();
            if stages.len() > corners.len() && corners.into_iter().all(|w| guard_at(j, w) > 0.0) {
                continue;
            }
            let at = |k: &State| guard_at(j, (k[st::THETA1], k[st::THETA2]));
            mark(j, earliest_at_or_below_zero(nodes, stages, at));
        }
        // The trace miss reads |e| alone, and each stage's derivative carries e² (the squared
        // error's rate). It is armed (finite) only on a drive cycle.
        if armed(MISS) {
            let at = |k: &State| RiderGuard::miss(&self.model, ctx, k[st::SQUARED_ERROR].sqrt());
            mark(MISS, earliest_at_or_below_zero(nodes, stages, at));
        }
        // The upshift reads the one-way clutch's torque from the dynamics, and each stage's
        // derivative gives it back (`Model::upshift_from_rates`).
        if armed(UPSHIFT) {
            let at = |k: &State| self.model.upshift_from_rates(k);
            mark(UPSHIFT, earliest_at_or_below_zero(nodes, stages, at));
        }
        // The rider's guards on its command and its feedforward, and the guards of the
        // dynamics, read what the stages' evaluations computed, each found by its stage's time.
        // The dynamics are noted only with the rider's command, on a drive cycle.
        let dynamics_armed = |k: usize| self.model.cycle().is_some() && armed(k);
        if COMMAND_GUARDS.into_iter().any(armed) || DYNAMICS_GUARDS.into_iter().any(dynamics_armed)
        {
            let mut noted = [None; NOTES_KEPT];
            let times = nodes.iter().map(|&c| step.t0 + c * step.h);
            lp.notes.read(times, &mut noted);
            // Every evaluation of a ride notes its reading, the stages' last: none is missing.
            debug_assert!(
                noted[..nodes.len()].iter().all(Option::is_some),
                "a stage's reading is not kept at t = {}",
                step.t0
            );
            // Each of the rider's guards is monotone in the command or in the feedforward
            // force, so its least value over the box of the stages' readings, at a corner,
            // bounds its values at the stages from below (a unit test holds them to it).
            let corners = Reading::corners(noted.iter().flatten().map(|n| &n.rider));
            for k in COMMAND_GUARDS {
                let Guard::Rider(guard) = PRECEDENCE[k] else {
                    continue;
                };
                if !armed(k) || corners.iter().all(|r| guard.of(&self.model, ctx, r) > 0.0) {
                    continue;
                }
                let at = |n: &Option<Noted>| {
                    n.map_or(f64::INFINITY, |n| guard.of(&self.model, ctx, &n.rider))
                };
                mark(k, earliest_at_or_below_zero(nodes, &noted, at));
            }
            // The guard of the dynamics armed in this mode (one at most) is the value noted.
            // Where its least sample leans towards zero, the stretch around that sample is
            // searched on the dense output too ([`leaning_stretch`]): a dip no stage shows, or
            // one a stage shows that the dense output does not confirm at the nodes.
            for k in DYNAMICS_GUARDS.into_iter().filter(|&k| dynamics_armed(k)) {
                let at = |n: &Option<Noted>| n.map_or(f64::INFINITY, |n| n.dynamics_guard);
                mark(k, earliest_at_or_below_zero(nodes, &noted, at));
                let mut samples = [(0.0, 0.0); MAX_SAMPLES];
                (samples[0], samples[1]) = ((0.0, g0[k]), (1.0, g1[k]));
                let inside = nodes.iter().zip(&noted).map(|(&c, n)| (c, at(n)));
                for (sample, x) in samples[2..].iter_mut().zip(inside) {
                    *sample = x;
                }
                let leaning = leaning_stretch(&mut samples[..nodes.len() + 2]);
                lean = lean.or(leaning.map(|stretch| Lean { k, stretch }));
            }
        }
        (dips, lean)
    }

    /// The stretches of a step where the trace miss may dip to zero and back between two of
    /// its samples, none of which reads it at or below zero (ends and inside stages, the
    /// stages' |e| from their squared error's rate); `None` where there is none, or the miss is
    /// not armed. A sample cannot see a dip shorter than the gaps between them: a 0.014 km/h
    /// tolerance left for 18 ms at 61.04 s of WMTC part 1 in A (a 1 N·m brake) inside a
    /// 0.1 s step, which the ride saw at a stage and its 1e-12 reference did not. So each
    /// sample also gives the error's rate ė = dv_trace/dt − v̇ (the stage's ω̇2), and where two
    /// neighbours are near enough zero for that rate to reach it between them
    /// ([`may_graze`]), the dense output is searched there ([`golden_dip`]). The first test,
    /// the least sample against the fastest rate over the whole step, keeps the common step
    /// (a 2 km/h tolerance far off) to one pass over the samples.
    fn miss_grazes(
        &self,
        ctx: &Ctx,
        lp: &Loop,
        (g1, step): (&GuardValues, &Step<{ st::N }>),
        taken: Option<Guard>,
    ) -> Option<Grazes> {
        let c = self.model.cycle()?;
        let (g0, g1) = (lp.g0[MISS], g1[MISS]);
        if !(g0.is_finite() && g0 > 0.0 && g1 > 0.0) {
            return None;
        }
        // Just after its own crossing the guard starts at its root, and its dense output near
        // the start is rounding: the first stretch is then not searched (its root had been
        // found again 5e-13 s on, and a third 1.3e-12 s after that, in a 1e-12 reference of
        // WMTC part 1 in A with a 0.01 km/h tolerance).
        let g0 = if taken == Some(PRECEDENCE[MISS]) {
            f64::INFINITY
        } else {
            g0
        };
        // ė = dv_trace/dt − k·ω̇2, with k the speed per driven-shaft rad/s; the trace's slope
        // is one over the step (its points, and its span's ends, are breakpoints).
        let rate_of = (
            c.trace.slope(ctx.phase, step.t0),
            self.model.metres_per_driven_rad(),
        );
        let rate = |f: &State| error_rate(rate_of, f[st::OMEGA2]);
        let (nodes, stages) = lp.stepper.inside_stages();
        let miss = |e2: f64| RiderGuard::miss(&self.model, ctx, e2.sqrt());
        let (least, fastest) = miss_extremes(
            miss,
            (g0, g1),
            (lp.f0[st::OMEGA2], step.f1[st::OMEGA2]),
            stages.iter().map(|k| (k[st::SQUARED_ERROR], k[st::OMEGA2])),
            rate_of,
        );
        // Two neighbours sum to at least twice the least sample, and their rates are at most
        // the fastest, a whole step apart at most (NaN: not).
        let reachable = least < fastest * step.h;
        if !reachable {
            return None;
        }
        let samples = |samples: &mut [(f64, f64, f64); MAX_SAMPLES]| {
            samples[0] = (0.0, g0, rate(&lp.f0));
            samples[1] = (1.0, g1, rate(&step.f1));
            for (sample, (&c_i, k)) in samples[2..].iter_mut().zip(nodes.iter().zip(stages)) {
                *sample = (c_i, miss(k[st::SQUARED_ERROR]), rate(k));
            }
            nodes.len() + 2
        };
        graze_stretches(samples, step.h)
    }

    /// The earliest located crossing of an armed guard within `step`, if any; roots at the
    /// same instant are taken in [`PRECEDENCE`] order. `g0` holds the guards at the step's
    /// start and is left holding them at its end; `dips` are the nodes where a stage saw a
    /// guard at or below zero that both ends have above it ([`Run::stage_dips`]); `skip` are
    /// guards that crossed at this step's start already without changing anything, and
    /// `taken` the guard whose crossing was taken at the step's start, if one was.
    ///
    /// The guard just taken sits at its root, within rounding of zero: where it grazes zero
    /// (its slope there near nil) its dense output at the first fractions of the step is
    /// rounding, and a root search over the whole step can return that root again instead of
    /// the next; so can its mirror ([`Guard::mirror`]), which sits at zero there too. Where
    /// either does (a root within [`ROOT_TOLERANCE_S`] of the start), the next root
    /// is sought as for a guard that starts at zero (16 samples, then halvings), past the one
    /// taken. (A trace miss's start at a 1.1 N·m wheel brake had its
    /// end put 3e-14 s after it, 0.105 s early, where the reference has it.)
    ///
    /// With `trace`, it is left holding the root finder's iterations (t, g) for the crossing
    /// returned.
    fn first_crossing(
        &self,
        ctx: &Ctx,
        step: &Step<{ st::N }>,
        (g0, g1s): (&mut GuardValues, &GuardValues),
        inside: &Inside,
        (skip, taken): (&[Guard], Option<Guard>),
        mut trace: Option<&mut Vec<(f64, f64)>>,
    ) -> Option<(f64, Guard)> {
        let m = &self.model;
        let Inside {
            dips,
            grazes,
            lean,
            nodes,
        } = *inside;
        let mut first: Option<(f64, Guard)> = None;
        let mut iterations = Vec::new();
        // A guard's value at the fraction s of the step, from its dense output.
        let guard_at = |guard: Guard, s: f64| {
            let t = step.t0 + s * step.h;
            m.guard(ctx, guard, t, &step.at(t))
        };
        // Locates `guard`'s root between two points of the step (fractions of it, with the
        // guard's values there) and keeps it where it comes before the earliest so far, with
        // the root finder's iterations in `trace`. The guard taken at the step's start, found
        // again within the root finder's tolerance of it, is sought again past it (see above).
        let mut locate = |first: &mut Option<(f64, Guard)>,
                          trace: &mut Option<&mut Vec<(f64, f64)>>,
                          guard: Guard,
                          bracket: ((f64, f64), (f64, f64))| {
            let mut root = |bracket| {
                iterations.clear();
                let at = trace.is_some().then_some(&mut iterations);
                root_in(|s| guard_at(guard, s), bracket, step.h, at)
            };
            let mut t_root = step.t0 + root(bracket) * step.h;
            if taken.is_some_and(|g| g == guard || g.mirror() == guard)
                && t_root - step.t0 <= ROOT_TOLERANCE_S
                && let Some(Crossing::Within(a, b)) =
                    crossing(0.0, bracket.1, |s| guard_at(guard, s))
            {
                t_root = step.t0 + root((a, b)) * step.h;
            }
            if earlier(*first, t_root) {
                *first = Some((t_root, guard));
                if let Some(t) = trace.as_deref_mut() {
                    t.clear();
                    t.extend(iterations.iter().map(|&(s, g)| (step.t0 + s * step.h, g)));
                }
            }
        };
        for (k, guard) in PRECEDENCE.into_iter().enumerate() {
            if skip.contains(&guard) {
                continue;
            }
            let bracket = match crossing(g0[k], (1.0, g1s[k]), |s| guard_at(guard, s)) {
                None => continue,
                Some(Crossing::Within(a, b)) => (a, b),
                Some(Crossing::AtStart) => {
                    if earlier(first, step.t0) {
                        first = Some((step.t0, guard));
                    }
                    continue;
                }
            };
            locate(&mut first, &mut trace, guard, bracket);
        }
        // A dip a stage saw, where the dense output confirms it at the stage's node: the
        // guard crossed between the step's start and that node. A stage's state is of lower
        // order than the dense output, so the first node to see a shallow dip may be one
        // that the dense output puts just above zero while later nodes are well below it: the
        // later nodes are then read on the dense output too, and the earliest at or below
        // zero is the dip's (WMTC part 1 in A with 83 times the default integral gain let go
        // of the throttle for 40 ms from 314.516 s inside one 0.14 s step: its first stage
        // read u = −2.9e-5 where the dense output has +2.3e-5, and the brake was lost).
        for (&s_dip, k) in dips.into_iter().flatten().zip(STAGE_GUARDS) {
            let guard = PRECEDENCE[k];
            if !s_dip.is_finite() || skip.contains(&guard) {
                continue;
            }
            let mut dip = (s_dip, guard_at(guard, s_dip));
            if dip.1 > 0.0 {
                let later = nodes.iter().filter(|&&c| c > s_dip);
                let below = later
                    .map(|&c| (c, guard_at(guard, c)))
                    .filter(|d| d.1 <= 0.0);
                match below.min_by(|a, b| a.0.total_cmp(&b.0)) {
                    Some(d) => dip = d,
                    None => continue,
                }
            }
            let bracket = ((0.0, g0[k]), dip);
            locate(&mut first, &mut trace, guard, bracket);
        }
        // A dip between two samples, found on the dense output: of the trace miss in the
        // earliest stretch that may graze zero ([`Run::miss_grazes`]), of a guard of the
        // dynamics around its least sample ([`leaning_stretch`]); each is located as a
        // stage's would be.
        let dip_in = |k: usize, (a, b): (f64, f64)| {
            let dip = golden_dip(|s| guard_at(PRECEDENCE[k], s), a, b, GRAZE_ITERATIONS);
            dip.map(|d| (k, d))
        };
        let searched = |k: usize| !skip.contains(&PRECEDENCE[k]);
        let graze = (grazes.filter(|_| searched(MISS)))
            .and_then(|g| g.iter().find_map(|&stretch| dip_in(MISS, stretch)));
        let leaning = lean
            .filter(|l| searched(l.k))
            .and_then(|l| dip_in(l.k, l.stretch));
        for (k, dip) in graze.into_iter().chain(leaning) {
            locate(&mut first, &mut trace, PRECEDENCE[k], ((0.0, g0[k]), dip));
        }
        // A guard above zero at both ends may still dip below it inside the step (the rider's
        // command off its limit and back within one step). Where another guard cuts the step
        // inside such a dip, the state at the cut carries the dipped guard on its wrong side
        // unseen; the rider's sub-states would then be re-derived from the command there,
        // without their transition (WMTC part 2 in B lost a command's coming off full throttle
        // for 48 ms this way, and every later event moved by up to 2e-4 s). So the rider's
        // guards and those read from the dynamics (the upshift, the break-away, the unhold) are
        // read again at the cut (one rider and one dynamics
        // evaluation; an upshift found there would otherwise fire at the cut, late: WMTC part 2
        // in B with k_i = 9.4 per m had its 52 ms shift from 337.640 s begin 21 ms late, at a
        // motor segment's crossing; every guard, a full right-hand side at each cut, was
        // measured at 2.7 % of a ride before the upshift was read here, and one of the others
        // found late fires at the cut with its event): one at or below zero there that started
        // above it crossed before the cut, and its root is located between the two.
        if let Some((t_cut, found)) = first
            && t_cut > step.t0
        {
            let s_cut = (t_cut - step.t0) / step.h;
            let mut at_cut = [f64::INFINITY; PRECEDENCE.len()];
            m.cut_guards(ctx, t_cut, &step.at(t_cut), &mut at_cut);
            for (k, guard) in PRECEDENCE.into_iter().enumerate() {
                let (start, cut) = (g0[k], at_cut[k]);
                if guard == found || skip.contains(&guard) || !(start > 0.0 && cut <= 0.0) {
                    continue;
                }
                let bracket = ((0.0, start), (s_cut, cut));
                locate(&mut first, &mut trace, guard, bracket);
            }
        }
        *g0 = *g1s;
        first
    }

    /// Sends the attempts of one step (the rejected ones, then the accepted one with its
    /// guards at both ends) and, if it crossed a guard, the root finding, to the sink.
    fn trace_step(
        &self,
        sink: &mut dyn FrameSink,
        ctx: &Ctx,
        attempts: Vec<integrator::Attempt>,
        (g_start, g_end): (&GuardValues, &GuardValues),
        root: Option<LocatedRoot<'_>>,
    ) -> Result<(), SinkClosed> {
        for a in attempts {
            let guards = PRECEDENCE
                .iter()
                .enumerate()
                .filter(|&(k, _)| g_start[k].is_finite())
                .map(|(k, g)| (g.name(), g_start[k], a.accepted.then_some(g_end[k])))
                .collect();
            sink.solver(&SolverRecord::Step {
                t: self.t,
                h: a.h,
                error_norm: a.error_norm,
                accepted: a.accepted,
                mode: ctx.mode.label(),
                guards,
            })?;
        }
        if let Some((t, guard, step, iterations)) = root {
            let residual = self.model.guard(ctx, guard, t, &step.at(t)).abs();
            sink.solver(&SolverRecord::Root {
                guard: guard.name(),
                bracket: (step.t0, step.t0 + step.h),
                iterations,
                t,
                residual,
            })?;
        }
        Ok(())
    }

    /// The derivative at the current state, checked: a non-finite torque or acceleration is a
    /// typed error here, before it can poison the integration.
    fn derivative(&self) -> Result<State, SimError> {
        let (t_in, t_out, _) = self.model.torques(&self.ctx, self.t, &self.y);
        for (v, quantity) in [(t_in, "input torque"), (t_out, "load torque")] {
            if !v.is_finite() {
                return Err(SimError::NonFinite {
                    t: self.t,
                    quantity,
                });
            }
        }
        let f = self.model.rhs(&self.ctx, self.t, &self.y);
        match f.iter().position(|v| !v.is_finite()) {
            Some(i) => Err(SimError::NonFinite {
                t: self.t,
                quantity: st::RATE_NAMES[i],
            }),
            None => Ok(f),
        }
    }

    /// Applies the transition of `guard` at the current instant and reports its event.
    fn fire(
        &mut self,
        sink: &mut dyn FrameSink,
        guard: Guard,
    ) -> Result<Option<StopReason>, Interrupt> {
        let before = self.ctx;
        let y_before = self.y;
        let tr = self.model.transition(before, self.t, self.y, guard);
        self.ctx = tr.ctx;
        self.y = tr.y;
        let reversed =
            matches!((before.mode, self.ctx.mode), (Mode::Shift(a), Mode::Shift(b)) if a != b);
        if reversed && self.model.reverses_at_release(&self.ctx, &self.y) {
            self.reversals_at_release.push(self.t);
        }
        let mut stop = tr.stop;
        if let Some((kind, detail)) = tr.event {
            if ShiftTracker::wants(kind) {
                // α2 in the mode before and in the mode after, at the event's state.
                let a0 = self.model.rhs(&before, self.t, &y_before)[st::OMEGA2];
                let a1 = self.model.rhs(&self.ctx, self.t, &self.y)[st::OMEGA2];
                self.shifts.on_event(kind, self.t, a0, a1);
            }
            self.push_event(sink, kind, &before, detail)?;
            if kind == EventKind::LockUp && self.full_engagement.is_none() {
                self.full_engagement = Some((self.t, self.y[st::OMEGA1]));
                if self.opts.stop_at_full_engagement {
                    stop = Some(StopReason::FullEngagement);
                }
            }
        }
        Ok(stop)
    }

    /// Checks the guards of the current context after a change (start, breakpoint, event) and
    /// fires the transitions that are already due, one after another ([`Model::settle`]).
    fn settle(
        &mut self,
        sink: &mut dyn FrameSink,
        mut fired: Option<Guard>,
    ) -> Result<Option<StopReason>, Interrupt> {
        let mut spent: Vec<Guard> = fired.map(Guard::mirror).into_iter().collect();
        for _ in 0..MAX_SETTLE {
            let Some(guard) = self
                .model
                .settle(&mut self.ctx, self.t, &self.y, fired, &spent)
            else {
                return Ok(None);
            };
            let before = (self.ctx, self.y);
            if let Some(stop) = self.fire(sink, guard)? {
                return Ok(Some(stop));
            }
            if (self.ctx, self.y) == before {
                // A transition that changes nothing (a one-way clutch that would lock with
                // negative torque, say) is not asked again at this instant.
                spent.push(guard);
            } else {
                spent.push(guard.mirror());
            }
            fired = Some(guard);
        }
        Err(SimError::OutsideModel {
            t: self.t,
            what: "the mode machine cannot settle: transitions keep firing at one instant",
        }
        .into())
    }

    fn push_event(
        &mut self,
        sink: &mut dyn FrameSink,
        kind: EventKind,
        before: &Ctx,
        detail: String,
    ) -> Result<(), Interrupt> {
        let index = self.events.len() as u32;
        let m = &self.model;
        let d = m.dynamics(&self.ctx, self.t, &self.y);
        if let Some(r) = m.rider(&self.ctx, self.t, &self.y) {
            self.max_error = self.max_error.max(r.error.abs());
        }
        let heat = self.y[st::CLUTCH_HEAT];
        let shift_heat = match kind {
            // A shift's slip starts at the upshift, or at a break-away from second gear.
            EventKind::UpshiftStart | EventKind::BreakAway => {
                self.shift_heat_from = Some(heat);
                None
            }
            EventKind::LockUp => self.shift_heat_from.take().map(|h0| heat - h0),
            _ => None,
        };
        let detail = match shift_heat {
            Some(q) => format!("{detail}; shift heat {:.2} kJ", q * 1e-3),
            None => detail,
        };
        let event = Event {
            index,
            kind,
            t: self.t,
            input_speed: self.y[st::OMEGA1],
            driven_speed: self.y[st::OMEGA2],
            required_torque: d.tau_req,
            static_capacity: m.static_capacity(&self.ctx, &self.y, sign(d.tau_req)),
            shift_heat,
            detail,
        };
        if let Some(fs) = &mut self.frames {
            let (t, y) = (self.t, self.y);
            fs.open_window(t);
            fs.flush_older_than(m, f64::INFINITY, |f| sink.frame(&f))?;
            let pre = fs.observe(m, before, t, &y, None);
            sink.frame(&pre)?;
            sink.event(&event)?;
            let post = fs.observe(m, &self.ctx, t, &y, Some(index));
            sink.frame(&post)?;
        }
        self.events.push(event);
        Ok(())
    }

    fn flush_all(&mut self, sink: &mut dyn FrameSink) -> Result<(), Interrupt> {
        if let Some(fs) = &mut self.frames {
            fs.flush_older_than(&self.model, f64::INFINITY, |f| sink.frame(&f))?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A crossing as plain numbers: the bracket's ends (s, g), or `None` for one at the start.
    fn bracket(c: Crossing) -> Option<((f64, f64), (f64, f64))> {
        match c {
            Crossing::Within(a, b) => Some((a, b)),
            Crossing::AtStart => None,
        }
    }

    /// A half-second step from t = 1 s that ends in `y0` with component `i` set to `v`.
    fn step_to(y0: &State, i: usize, v: f64) -> Step<{ st::N }> {
        let mut y = *y0;
        y[i] = v;
        Step::constant(1.0, 0.5, y)
    }

    /// The box of three stages' speeds, its corners, and its stray from an end's speeds, by
    /// hand: stages at ω = (12, 5), (10, 8), (15, 3) span ω1 in [10, 15] and ω2 in [3, 8]. From
    /// (14, 7) the box strays |10 − 14| + |3 − 7| = 8 (its low sides the further); from (11, 4),
    /// |15 − 11| + |8 − 4| = 8 (its high sides); from (10, 3), its own corner, 5 + 5 = 10.
    #[test]
    fn the_stages_speed_box_strays_by_its_furthest_sides() {
        let stage = |w1: f64, w2: f64| {
            let mut k = [0.0; st::N];
            (k[st::THETA1], k[st::THETA2], k[st::OMEGA1]) = (w1, w2, -1e9);
            k
        };
        let b = SpeedBox::of(&[stage(12.0, 5.0), stage(10.0, 8.0), stage(15.0, 3.0)]);
        assert_eq!((b.lo, b.hi), ((10.0, 3.0), (15.0, 8.0)));
        assert_eq!(
            b.corners(),
            [(10.0, 3.0), (10.0, 8.0), (15.0, 3.0), (15.0, 8.0)]
        );
        assert_eq!(b.stray((14.0, 7.0)), 8.0);
        assert_eq!(b.stray((11.0, 4.0)), 8.0);
        assert_eq!(b.stray((10.0, 3.0)), 10.0);
        // A guard of slope 9 (the first gear's ratio, say) at 40 from (14, 7) can fall 9 × 8 = 72
        // over the box: the corner (10, 3) is |Δω1| + |Δω2| = 8 away (a reach of 9 + 8 = 17
        // would let such a guard's dip go unread).
        assert_eq!(b.reach(9.0, (14.0, 7.0)), 72.0);
        assert_eq!(b.reach(0.5, (10.0, 3.0)), 5.0);
    }

    /// A guard above zero at the start and at or below it at the end crosses over the whole
    /// step; one that ends above zero, or NaN at either end, does not cross.
    #[test]
    fn a_guard_from_above_crosses_over_the_whole_step() {
        let never = |_: f64| panic!("no sample needed");
        let c = crossing(2.0, (1.0, -1.0), never).map(bracket);
        assert_eq!(c, Some(Some(((0.0, 2.0), (1.0, -1.0)))));
        assert_eq!(
            crossing(2.0, (1.0, 0.0), never).map(bracket),
            Some(Some(((0.0, 2.0), (1.0, 0.0))))
        );
        assert!(crossing(-1.0, (1.0, 0.5), never).is_none());
        assert!(crossing(1.0, (1.0, f64::NAN), never).is_none());
        assert!(crossing(f64::NAN, (1.0, -1.0), never).is_none());
    }

    /// From zero, the guard g(s) = s·(1/2 − s) rises, peaks at s = 1/4 and is back at zero at
    /// s = 1/2: the crossing lies between the last sixteenth above zero, s = 7/16 (g = 7/256),
    /// and the first at or below it, s = 8/16 (g = 0).
    #[test]
    fn an_excursion_from_zero_is_bracketed_by_the_samples() {
        let g = |s: f64| s * (0.5 - s);
        let c = crossing(0.0, (1.0, g(1.0)), g).map(bracket);
        assert_eq!(c, Some(Some(((7.0 / 16.0, 7.0 / 256.0), (0.5, 0.0)))));
    }

    /// An excursion shorter than a sixteenth, g(s) = s·(1/100 − s), is found by halving towards
    /// the start: 1/32 and 1/64 are below zero, 1/128 is above (g = 1/128·(1/100 − 1/128)).
    #[test]
    fn a_short_excursion_is_found_by_halving() {
        let g = |s: f64| s * (0.01 - s);
        let c = crossing(0.0, (1.0, g(1.0)), g).map(bracket);
        let (s_a, s_b) = (1.0 / 128.0, 1.0 / 64.0);
        assert_eq!(c, Some(Some(((s_a, g(s_a)), (s_b, g(s_b))))));
    }

    /// The halving reaches 2^-44 of the step (40 halvings from the first sample, 1/16): an
    /// excursion g(s) = s·(2^-43 − s) is found between 2^-44 and 2^-43.
    #[test]
    fn the_halving_reaches_an_excursion_of_two_to_the_minus_43() {
        let w = 2f64.powi(-43);
        let g = |s: f64| s * (w - s);
        let c = crossing(0.0, (1.0, g(1.0)), g).map(bracket);
        assert_eq!(c, Some(Some(((0.5 * w, g(0.5 * w)), (w, g(w))))));
    }

    /// With no sample above zero, a guard that falls from zero crossed at the step's start; one
    /// that stays at zero does not cross.
    #[test]
    fn a_guard_falling_from_zero_crossed_at_the_start() {
        assert_eq!(crossing(0.0, (1.0, -1.0), |s| -s).map(bracket), Some(None));
        assert!(crossing(0.0, (1.0, 0.0), |_| 0.0).is_none());
    }

    /// A speed below −1e-6 rad/s at a step's end, without a located stop, breaks the run's
    /// laws; rounding within the floor does not. Rolling back the sign turns round.
    #[test]
    fn a_shaft_turning_the_wrong_way_is_an_invariant_error() {
        let y0 = [0.0; st::N];
        let at = |i: usize, w: f64| step_to(&y0, i, w);
        for i in [st::OMEGA1, st::OMEGA2] {
            for (w, backward) in [(-1e-3, false), (1e-3, true)] {
                let e = check_invariants(&y0, &at(i, w), backward).expect_err("wrong way");
                assert!(matches!(e, SimError::Invariant { t: 1.5, .. }), "{e:?}");
            }
            // The floor itself is rounding still.
            let floor = SPEED_FLOOR_RAD_S;
            for (w, backward) in [
                (-5e-7, false),
                (5e-7, true),
                (-floor, false),
                (floor, true),
                (1e-3, false),
                (-1e-3, true),
            ] {
                check_invariants(&y0, &at(i, w), backward)
                    .expect("within the floor, or the right way");
            }
        }
    }

    /// A step hides a slip reversal when the heat fell by more than 1e-9 of itself (1e-9 J
    /// below 1 J): from 1000 J, 999.999 J (a fall of 1e-3 J, past the 1e-6 J allowed) does,
    /// 999.999_999_5 J (5e-7 J) does not; from 0 J, −2e-9 J does, −1e-9 J and −5e-10 J do not. A
    /// rise never does, and a step of 1e-9 s or less is left to the invariant check.
    #[test]
    fn a_step_whose_heat_falls_hides_a_reversal() {
        assert!(hides_a_reversal(1000.0, 999.999, 0.1));
        assert!(!hides_a_reversal(1000.0, 999.999_999_5, 0.1));
        assert!(hides_a_reversal(0.0, -2e-9, 0.1));
        assert!(!hides_a_reversal(0.0, -5e-10, 0.1));
        assert!(
            !hides_a_reversal(0.0, -1e-9, 0.1),
            "a fall of exactly the allowance"
        );
        assert!(!hides_a_reversal(1000.0, 1001.0, 0.1));
        assert!(hides_a_reversal(1000.0, 999.0, 2e-9));
        assert!(!hides_a_reversal(1000.0, 999.0, 1e-9));
    }

    /// A step over which the slip heat fell past rounding breaks the run's laws (its slip
    /// direction is not the slip's): from 1000 J to 999.999 J is an invariant error, to
    /// 999.999_999_5 J (5e-7 J, within 1e-9 of it) is not.
    #[test]
    fn slip_heat_that_falls_is_an_invariant_error() {
        let y0 = {
            let mut y = [0.0; st::N];
            y[st::CLUTCH_HEAT] = 1000.0;
            y
        };
        let at = |q: f64| step_to(&y0, st::CLUTCH_HEAT, q);
        let e = check_invariants(&y0, &at(999.999), false).expect_err("the heat fell");
        assert!(
            matches!(&e, SimError::Invariant { what, .. } if what.contains("slip heat decreased")),
            "{e:?}"
        );
        check_invariants(&y0, &at(999.999_999_5), false).expect("rounding");
        check_invariants(&y0, &at(1000.5), false).expect("a rise");
    }

    /// A node past 1500 °C (1773.15 K) leaves the thermal model: the drum or the shoes at
    /// 1800 K, or one ulp above 1773.15 K, stop the run with its reason; at 1700 K, or at
    /// 1773.15 K itself, the run goes on. (The interface, hotter than the drum, usually says
    /// so first; the shoes are a node of their own.)
    #[test]
    fn a_node_past_1500_c_leaves_the_model() {
        let y0 = [0.0; st::N];
        for i in [st::DRUM_T, st::LINING_T] {
            let at = |k: f64| step_to(&y0, i, k);
            for k in [1800.0, 1773.15f64.next_up()] {
                let e = check_invariants(&y0, &at(k), false).expect_err("melts");
                assert!(
                    matches!(&e, SimError::OutsideModel { what, .. } if what.contains("1500 °C")),
                    "{e:?}"
                );
            }
            check_invariants(&y0, &at(1700.0), false).expect("below 1500 °C");
            check_invariants(&y0, &at(1773.15), false).expect("at 1500 °C");
        }
    }

    /// The cubic's end rates are exact for a cubic: q = t³ − 2t² from t = 1 to 1.5 has
    /// p = 3t² − 4t and p' = 6t − 4, 2 at the start and 5 at the end.
    #[test]
    fn the_end_rates_of_a_cubic_are_exact() {
        let q = |t: f64| t * t * t - 2.0 * t * t;
        let p = |t: f64| 3.0 * t * t - 4.0 * t;
        let (r0, r1) = end_rates((q(1.0), q(1.5)), (p(1.0), p(1.5)), 0.5);
        assert!(
            (r0 - 2.0).abs() < 1e-12 && (r1 - 5.0).abs() < 1e-12,
            "{r0} {r1}"
        );
    }

    /// A quadratic dip of the error between two samples 1/32 s apart (an eighth of a quarter
    /// second's step), its rate ė running from +0.5 to −0.5 m/s², rises 0.5·(1/64)/2 = 1/256
    /// m/s from either sample to its vertex: a guard 1/256 above zero at both samples reaches
    /// zero, and the test (g_a + g_b below twice max|ė|·Δt = 1/32 m/s, all exact in binary)
    /// holds it as possible, whichever end has the larger rate; at 1/64 on both sides (a sum of
    /// 1/32) or with the rate nil it does not.
    #[test]
    fn a_graze_is_possible_where_the_rate_reaches_zero_between_two_samples() {
        let (ds, h) = (0.125, 0.25);
        assert!(may_graze((1.0 / 256.0, 0.5), (1.0 / 256.0, 0.5), ds, h));
        assert!(may_graze((0.0155, 0.2), (1.0 / 64.0, 0.5), ds, h));
        assert!(may_graze((1.0 / 64.0, 0.5), (0.0155, 0.2), ds, h));
        assert!(!may_graze((1.0 / 64.0, 0.5), (1.0 / 64.0, 0.5), ds, h));
        assert!(!may_graze((1.0 / 256.0, 0.0), (1.0 / 256.0, 0.0), ds, h));
    }

    /// The stretch around the least sample where it is nearer zero than below its higher
    /// neighbour, whatever order the samples come in (stages are not in time order): the
    /// break-away of a WMTC ride that dipped 7.9e-3 N·m below zero between stages at 0.333 and
    /// 0.6 of its step sampled 0.0106 and 0.0086 there and 0.024 at 0.651, so the stretch is
    /// (0.333, 0.651); a guard that stays near 1 has none; a stage's own sample at or below
    /// zero leans (the dense output may not confirm it at the node); a least sample at the
    /// step's start or end does not (the guard falls or rises through the step).
    #[test]
    fn a_guard_leaning_towards_zero_is_searched_around_its_least_sample() {
        let mut ride = [
            (1.0, 0.2),
            (0.6, 0.0086),
            (0.0, 1.0),
            (0.6513, 0.024),
            (0.3333, 0.0106),
        ];
        assert_eq!(leaning_stretch(&mut ride), Some((0.3333, 0.6513)));
        assert_eq!(
            leaning_stretch(&mut [(0.0, 1.0), (0.5, 0.9), (1.0, 1.0)]),
            None
        );
        let seen = leaning_stretch(&mut [(0.0, 1.0), (0.5, -1e-5), (1.0, 1.0)]);
        assert_eq!(seen, Some((0.0, 1.0)));
        assert_eq!(
            leaning_stretch(&mut [(0.5, 0.5), (0.0, 0.01), (1.0, 1.0)]),
            None
        );
        assert_eq!(
            leaning_stretch(&mut [(0.5, 0.5), (1.0, 0.01), (0.0, 1.0)]),
            None
        );
    }

    /// The stretches between neighbouring samples (s, g, |ė|) that may graze zero, taken in
    /// time order whatever order they come in, by hand with |ė| = 1 m/s² over a 1 s step:
    /// (0, 0.5) has g_a + g_b = 1.01 against 2·1·0.5 = 1.0, no; (0.5, 0.6) 0.02 against 0.2,
    /// yes; (0.6, 1) 1.01 against 0.8, no. None at all where every sample is far off.
    #[test]
    fn the_stretches_that_may_graze_are_those_the_bound_allows() {
        let samples = [
            (0.6, 0.01, 1.0),
            (0.0, 1.0, 1.0),
            (1.0, 1.0, 1.0),
            (0.5, 0.01, 1.0),
        ];
        let fill = |out: &mut [(f64, f64, f64); MAX_SAMPLES]| {
            out[..4].copy_from_slice(&samples);
            4
        };
        let found = graze_stretches(fill, 1.0).map(|g| g.iter().copied().collect::<Vec<_>>());
        assert_eq!(found, Some(vec![(0.5, 0.6)]));
        let far = |out: &mut [(f64, f64, f64); MAX_SAMPLES]| {
            out[..3].copy_from_slice(&[(0.0, 1.0, 1.0), (0.5, 1.0, 1.0), (1.0, 1.0, 1.0)]);
            3
        };
        assert!(graze_stretches(far, 1.0).is_none());
    }

    /// The trace miss's least sample and its error's fastest rate over a step, by hand: a
    /// guard 0.5 − |e| (a 0.5 m/s tolerance, not missing) at 0.45 and 0.42 at the ends, stages
    /// with e² = 0.04, 0.09 and 0.01 (|e| = 0.2, 0.3, 0.1), so the least is 0.5 − 0.3 = 0.2;
    /// ω̇2 of 0 and 3 at the ends and 1, −2 and 0.5 at the stages, with a trace slope of
    /// 0.2 m/s² and 0.1 m per rad: |0.2 − 0.1·(−2)| = 0.4 and |0.2 − 0.1·3| = 0.1, so the
    /// fastest is 0.4, from the least ω̇2; and with the ends' 3 as the stages' least instead
    /// (all stages at 4), |0.2 − 0.1·4| = 0.2 beats |0.2 − 0.3| = 0.1.
    #[test]
    fn the_miss_bound_reads_the_least_sample_and_the_fastest_rate() {
        assert_eq!(error_rate((0.2, 0.1), -2.0), 0.4);
        let miss = |e2: f64| 0.5 - e2.sqrt();
        let stages = [(0.04, 1.0), (0.09, -2.0), (0.01, 0.5)];
        let (least, fastest) = miss_extremes(
            miss,
            (0.45, 0.42),
            (0.0, 3.0),
            stages.into_iter(),
            (0.2, 0.1),
        );
        assert!(
            (least - 0.2).abs() < 1e-15 && (fastest - 0.4).abs() < 1e-15,
            "{least} {fastest}"
        );
        let high = [(0.04, 4.0), (0.04, 4.0)];
        let (least, fastest) =
            miss_extremes(miss, (0.45, 0.42), (3.0, 3.0), high.into_iter(), (0.2, 0.1));
        assert!(
            (least - 0.3).abs() < 1e-15 && (fastest - 0.2).abs() < 1e-15,
            "{least} {fastest}"
        );
        let (least, _) =
            miss_extremes(miss, (0.05, 0.42), (0.0, 0.0), high.into_iter(), (0.2, 0.1));
        assert_eq!(least, 0.05, "an end's guard below every stage's");
    }

    /// Golden-section search finds a dip of (s − 0.3)² − w² below zero on [0, 1] for a half
    /// width w of 1e-3 and of 1e-7 (its 40 iterations narrow the bracket to 4e-9), at a point
    /// within it, and nothing where the parabola stays above zero or the dip is outside.
    #[test]
    fn golden_search_finds_a_narrow_dip() {
        for w in [1e-3, 1e-7] {
            let g = |s: f64| (s - 0.3) * (s - 0.3) - w * w;
            let found = golden_dip(g, 0.0, 1.0, GRAZE_ITERATIONS).map(|(s, _)| s);
            assert!(
                found.is_some_and(|s| g(s) <= 0.0 && (s - 0.3).abs() <= w),
                "{found:?}"
            );
        }
        let above = |s: f64| (s - 0.3) * (s - 0.3) + 1e-12;
        assert_eq!(golden_dip(above, 0.0, 1.0, GRAZE_ITERATIONS), None);
        let outside = |s: f64| (s - 1.5) * (s - 1.5) - 0.01;
        assert_eq!(golden_dip(outside, 0.0, 1.0, GRAZE_ITERATIONS), None);
    }

    /// The cubic's maximum by hand: 1 + 4s − 4s² (values 1 and 1, slopes 4 and −4; no cubic
    /// term) peaks at s = ½ with 2; −2s³ + s² + s (values 0 and 0, slopes 1 and −3) where
    /// −6s² + 2s + 1 = 0, s = (1 + √7)/6; a cubic that only rises has its end; s³ − 3s²/2 + s
    /// (slopes 1 and 1, H' = 3s² − 3s + 1 > 0) has no turning point; 4s³ − 6s² + 1 turns at
    /// s = 0 and 1 only (its end values). Near a symmetric peak (slopes ±1 to an ulp, where
    /// H' = a·s² + b·s + 1 has a at rounding size) the rise is still ¼ of the slope.
    #[test]
    fn the_cubics_maximum_is_its_derivatives_root_or_an_end() {
        assert!((hermite_max(1.0, 1.0, 4.0, -4.0) - 2.0).abs() < 1e-15);
        let s = (1.0 + 7f64.sqrt()) / 6.0;
        let want = -2.0 * s * s * s + s * s + s;
        assert!((hermite_max(0.0, 0.0, 1.0, -3.0) - want).abs() < 1e-15);
        assert_eq!(hermite_max(0.0, 1.0, 1.0, 1.0), 1.0);
        assert_eq!(hermite_max(2.0, 1.0, -1.0, -1.0), 2.0);
        assert_eq!(hermite_max(0.0, 0.5, 1.0, 1.0), 0.5);
        assert_eq!(hermite_max(1.0, -1.0, 0.0, 0.0), 1.0);
        let near = hermite_max(400.0, 400.0, 1.0, -(1.0 + f64::EPSILON));
        assert!((near - 400.25).abs() < 1e-12, "{near}");
    }

    /// Breakpoints sorted, cut at the run's end, and those within 1e-9 (relative, at least
    /// 1e-9 s) of the one before kept once: 2 and 2 + 1e-13 are one, 500 and 500 + 2e-7 are one
    /// (4e-10 relative), 3 and 3 + 1e-8 are two.
    #[test]
    fn breakpoints_within_rounding_are_one() {
        let b = vec![
            500.0 + 2e-7,
            3.0 + 1e-8,
            2.0,
            7.0,
            2.0 + 1e-13,
            3.0,
            500.0,
            2.0,
        ];
        assert_eq!(
            merge_breakpoints(b, 600.0),
            [2.0, 3.0, 3.0 + 1e-8, 7.0, 500.0]
        );
        assert_eq!(merge_breakpoints(vec![1.0, 600.0, 700.0], 600.0), [1.0]);
    }

    /// A root is sought inside its bracket only: g(s) = (0.6 − s)(1 − s) falls through zero at
    /// s = 0.6 inside (0.25, 0.75) and rises again to cross at s = 1 beyond it; the root is 0.6
    /// to 1e-12 (a step of 1 s), and every sample lies within the bracket.
    #[test]
    fn a_root_is_sought_inside_its_bracket() {
        let g = |s: f64| (0.6 - s) * (1.0 - s);
        let mut it = Vec::new();
        let s = root_in(g, ((0.25, g(0.25)), (0.75, g(0.75))), 1.0, Some(&mut it));
        assert!((s - 0.6).abs() < 1e-12, "{s}");
        assert!(!it.is_empty());
        for &(si, gi) in &it {
            assert!((0.25..=0.75).contains(&si), "sample at {si}");
            assert_eq!(gi, g(si), "the sample's value at its s");
        }
    }

    /// The earlier of two crossings wins; at the same instant the first found stays.
    #[test]
    fn the_earlier_crossing_wins() {
        let shoe = Guard::Drivetrain(super::super::drivetrain::DrivetrainGuard::Shoe);
        assert!(earlier(None, 5.0));
        assert!(earlier(Some((5.0, shoe)), 4.0));
        assert!(!earlier(Some((5.0, shoe)), 5.0));
        assert!(!earlier(Some((5.0, shoe)), 6.0));
    }

    /// The readings kept by time: the latest at a time is found, an older one at the same
    /// time is not, a run of times is read in order (and out of order), and the oldest falls
    /// out once the ring has come round.
    #[test]
    fn the_readings_kept_are_found_by_their_time() {
        let r = |u: f64| Noted {
            rider: Reading {
                unsaturated: u,
                ff_force: 0.0,
                feedforward: 0.0,
                error: 0.0,
            },
            dynamics_guard: -u,
        };
        let u = |kept: &Notes, times: &[f64]| {
            let mut out = [None; 4];
            kept.read(times.iter().copied(), &mut out);
            out.map(|r| r.map(|r| r.rider.unsaturated))
        };
        let mut kept = Notes::new();
        assert_eq!(u(&kept, &[0.0]), [None; 4]);
        kept.note(1.0, r(0.1));
        kept.note(2.0, r(0.2));
        kept.note(1.0, r(0.3));
        kept.note(3.0, r(0.4));
        assert_eq!(u(&kept, &[1.0]), [Some(0.3), None, None, None]);
        assert_eq!(u(&kept, &[1.0, 3.0]), [Some(0.3), Some(0.4), None, None]);
        assert_eq!(
            u(&kept, &[3.0, 2.0, 1.5, 1.0]),
            [Some(0.4), Some(0.2), None, Some(0.3)]
        );
        for k in 0..NOTES_KEPT - 2 {
            kept.note(10.0 + k as f64, r(0.0));
        }
        // 2.0 was the second of NOTES_KEPT + 2 notes: gone; the third (1.0, 0.3) is the
        // oldest.
        assert_eq!(u(&kept, &[2.0, 1.0]), [None, Some(0.3), None, None]);
    }
}
