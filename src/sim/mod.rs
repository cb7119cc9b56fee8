//! The hybrid simulation of the gearbox (physics.md §3): modes, located events, frames.
//!
//! Between events the model is a smooth ODE in a frozen discrete context (gear mode, slip
//! direction, shoes on or off the drum, load phase, motor-table segment), integrated by an
//! adaptive Dormand–Prince stepper. Every change of context is a guard function crossing zero,
//! located on the stepper's dense output; the step is cut there and restarted in the new context.
//! Nothing evaluates `sign(Δω)` inside a stage, so lock-up fires exactly once.
//!
//! The simulator knows nothing of Rerun or threads: it writes [`Frame`]s and [`Event`]s to a
//! [`FrameSink`].

pub mod integrator;
mod sink;

pub use sink::{FrameSink, NullSink, SinkClosed, VecSink};

use crate::physics::{Clutch, Configuration, Drive, Friction, Gearbox, ShoeAction};
use crate::units::rad_s_to_rpm;
use integrator::{Dopri5, N, State, Step, Tolerances, locate_root};

/// Everything physical about one run.
#[derive(Debug, Clone, PartialEq)]
pub struct System {
    /// The centrifugal clutch.
    pub clutch: Clutch,
    /// Where the clutch sits.
    pub config: Configuration,
    /// Ratios and inertias.
    pub gearbox: Gearbox,
    /// Input and load torques.
    pub drive: Drive,
}

/// How frames are sampled for a recording. The simulator never drops an event frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FrameRate {
    /// Regular frame rate, frames per simulated second.
    pub rate_hz: f64,
    /// Half-width of the dense window logged around each event, s.
    pub event_window_s: f64,
    /// Frame rate inside event windows, frames per simulated second.
    pub event_rate_hz: f64,
}

impl Default for FrameRate {
    fn default() -> Self {
        FrameRate {
            rate_hz: 100.0,
            event_window_s: 0.05,
            event_rate_hz: 2000.0,
        }
    }
}

/// Numerical options of a run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SimOptions {
    /// Simulated time limit, s.
    pub duration: f64,
    /// Integrator tolerances and largest step.
    pub tolerances: Tolerances,
    /// Stop at the first lock-up (sweeps need nothing after it).
    pub stop_at_full_engagement: bool,
    /// Frame sampling, used only if the sink wants frames.
    pub frames: FrameRate,
}

impl Default for SimOptions {
    fn default() -> Self {
        SimOptions {
            duration: 16.0,
            tolerances: Tolerances {
                rtol: 1e-9,
                atol: 1e-9,
                max_step: 1.0,
            },
            stop_at_full_engagement: false,
            frames: FrameRate::default(),
        }
    }
}

/// The discrete mode of the gearbox.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Gear {
    /// Both shafts at rest, held by the load.
    Rest,
    /// First gear: the one-way clutch is locked, the centrifugal clutch open or slipping.
    First,
    /// The shift: the one-way clutch overruns, the centrifugal clutch slips.
    Shift,
    /// Second gear: the centrifugal clutch is stuck.
    Second,
}

impl Gear {
    /// Short label for displays.
    pub fn label(self) -> &'static str {
        match self {
            Gear::Rest => "rest",
            Gear::First => "1st gear",
            Gear::Shift => "shifting",
            Gear::Second => "2nd gear",
        }
    }
}

/// What the centrifugal clutch is doing.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum ClutchPhase {
    /// Shoes at rest on their stops.
    Open,
    /// Shoes swinging out, not yet on the drum.
    Swinging,
    /// Linings on the drum, slipping.
    Slipping,
    /// Linings on the drum, stuck (full engagement).
    Locked,
}

impl ClutchPhase {
    /// Short label for displays.
    pub fn label(self) -> &'static str {
        match self {
            ClutchPhase::Open => "open",
            ClutchPhase::Swinging => "shoes swinging",
            ClutchPhase::Slipping => "slipping",
            ClutchPhase::Locked => "locked",
        }
    }
}

/// One physical transition.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum EventKind {
    /// The linings touch the drum (carrier speed reaches ω_e).
    ShoeContact,
    /// The one-way clutch releases: the upshift begins.
    UpshiftStart,
    /// The slip closes and the clutch sticks: full engagement.
    LockUp,
    /// The required torque exceeds the static capacity: the clutch slips again.
    BreakAway,
    /// The one-way clutch locks again: back in first gear.
    Downshift,
    /// The linings leave the drum.
    ShoeRelease,
    /// The run ends: the input passes the top of the motor map, or the time limit.
    OperatingLimit,
}

impl EventKind {
    /// The snake_case name used in JSON and recordings.
    pub fn name(self) -> &'static str {
        match self {
            EventKind::ShoeContact => "shoe_contact",
            EventKind::UpshiftStart => "upshift_start",
            EventKind::LockUp => "lock_up",
            EventKind::BreakAway => "break_away",
            EventKind::Downshift => "downshift",
            EventKind::ShoeRelease => "shoe_release",
            EventKind::OperatingLimit => "operating_limit",
        }
    }
}

/// A located event with the numbers a reviewer wants next to it. SI units.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Event {
    /// Sequence number, from 0.
    pub index: u32,
    /// What happened.
    pub kind: EventKind,
    /// When, s.
    pub t: f64,
    /// Input shaft speed ω1, rad/s.
    pub input_speed: f64,
    /// Driven shaft speed ω2, rad/s.
    pub driven_speed: f64,
    /// Clutch torque the shafts require to turn together (second-gear τ_req), N·m.
    pub required_torque: f64,
    /// Static capacity of the clutch at this instant, N·m.
    pub static_capacity: f64,
    /// A sentence on why.
    pub detail: String,
}

/// One shaft's kinematics.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Shaft {
    /// Angle, rad.
    pub angle: f64,
    /// Speed, rad/s.
    pub speed: f64,
    /// Acceleration, rad/s².
    pub acceleration: f64,
}

/// The state of the shoes (all n are identical by symmetry).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ShoeFrame {
    /// Swing angle about the pin from rest, rad (φ_c when on the drum).
    pub swing_angle: f64,
    /// Whether the linings touch the drum.
    pub on_drum: bool,
    /// Peak lining pressure p_a, Pa.
    pub peak_pressure: f64,
    /// Magnitude of the drum's normal force resultant on one shoe, N.
    pub normal_force: f64,
    /// Magnitude of the drum's friction force resultant on one shoe, N.
    pub friction_force: f64,
    /// Centrifugal force on one shoe, N.
    pub centrifugal_force: f64,
}

/// Energy bookkeeping, J.
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize)]
pub struct Energy {
    /// ∫ T_in·ω1 dt.
    pub input: f64,
    /// ∫ T_out·ω_out dt.
    pub load: f64,
    /// Kinetic energy now minus at the start.
    pub kinetic_change: f64,
    /// ∫ τ_c·Δω dt, heat dissipated in the clutch.
    pub clutch_heat: f64,
    /// input − load − kinetic_change − clutch_heat.
    pub residual: f64,
}

/// Everything the simulator knows at one instant: the payload of the logger's channel.
#[derive(Debug, Clone, PartialEq)]
pub struct Frame {
    /// Simulated time, s.
    pub t: f64,
    /// Frame number, from 0.
    pub index: u64,
    /// Set on the frame that shows the state right after an event.
    pub event: Option<u32>,
    /// Input shaft 1.
    pub input: Shaft,
    /// Driven shaft 2.
    pub driven: Shaft,
    /// Output speed ω2/n2, rad/s.
    pub output_speed: f64,
    /// Angle of the shoe carrier, rad.
    pub carrier_angle: f64,
    /// Angle of the drum, rad.
    pub drum_angle: f64,
    /// T_in, N·m.
    pub input_torque: f64,
    /// T_out at the output, N·m.
    pub load_torque: f64,
    /// τ_c, clutch torque on shaft 2, N·m.
    pub clutch_torque: f64,
    /// Static capacity T_s at this speed and shoe action, N·m.
    pub static_capacity: f64,
    /// λ, one-way clutch torque on shaft 2, N·m.
    pub owc_torque: f64,
    /// Δω = ω1 − ω2, rad/s.
    pub slip_speed: f64,
    /// τ_c·Δω, W.
    pub clutch_heat_power: f64,
    /// Gearbox mode.
    pub gear: Gear,
    /// Clutch phase.
    pub clutch: ClutchPhase,
    /// Whether the one-way clutch is locked.
    pub owc_locked: bool,
    /// How the shoes act now.
    pub shoe_action: ShoeAction,
    /// The shoes.
    pub shoe: ShoeFrame,
    /// Energy so far.
    pub energy: Energy,
}

/// A run's outcome.
#[derive(Debug, Clone, PartialEq)]
pub struct RunSummary {
    /// The configuration simulated.
    pub config: Configuration,
    /// First lock-up: (t in s, input speed in rad/s).
    pub full_engagement: Option<(f64, f64)>,
    /// All events in order.
    pub events: Vec<Event>,
    /// Energy balance at the end.
    pub energy: Energy,
    /// Accepted integrator steps.
    pub steps: u64,
    /// Rejected integrator steps.
    pub rejected_steps: u64,
    /// Right-hand-side evaluations.
    pub evaluations: u64,
    /// Frames written to the sink.
    pub frames: u64,
    /// Simulated time reached, s.
    pub end_time: f64,
}

/// Why a run failed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SimError {
    /// A state became NaN or infinite.
    #[error("non-finite {quantity} at t = {t:.6} s")]
    NonFinite {
        /// Time, s.
        t: f64,
        /// Which quantity.
        quantity: &'static str,
    },
    /// The integrator could not meet its tolerance.
    #[error("step size {h:.3e} s too small at t = {t:.6} s")]
    StepTooSmall {
        /// Time, s.
        t: f64,
        /// Step size, s.
        h: f64,
    },
    /// Too many steps: a runaway.
    #[error("more than {steps} steps by t = {t:.6} s")]
    StepLimit {
        /// Time, s.
        t: f64,
        /// Steps taken.
        steps: u64,
    },
    /// The model left its domain.
    #[error("at t = {t:.6} s: {what}")]
    OutsideModel {
        /// Time, s.
        t: f64,
        /// What happened.
        what: &'static str,
    },
    /// The sink stopped accepting frames (interrupted or its reader is gone).
    #[error("the frame sink closed at t = {t:.6} s")]
    SinkClosed {
        /// Time, s.
        t: f64,
    },
}

const STATE_NAMES: [&str; N] = [
    "input angle",
    "input speed",
    "driven angle",
    "driven speed",
    "input work",
    "load work",
    "clutch heat",
];
const RATE_NAMES: [&str; N] = [
    "input speed",
    "input acceleration",
    "driven speed",
    "driven acceleration",
    "input power",
    "load power",
    "clutch heat power",
];
const MAX_STEPS: u64 = 20_000_000;

/// Gearbox mode with its frozen slip direction.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Mode {
    Rest,
    First,
    /// Slip direction ±1 of Δω = ω1 − ω2.
    Shift(f64),
    /// The shift with the input shaft held at rest (speeds stay ≥ 0, as in the source): the
    /// driven shaft overruns it, so the slip is negative, until the torque on shaft 1 turns
    /// forward again or the driven shaft stops too.
    Held,
    Second,
}

/// The frozen discrete context of a smooth stretch.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Ctx {
    mode: Mode,
    on_drum: bool,
    phase: usize,
    motor_segment: usize,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Guard {
    Shoe,
    MotorUp,
    MotorDown,
    MotorTop,
    Upshift,
    LockUp,
    Downshift,
    BreakAway,
    Stop,
    Unhold,
}

const ALL_GUARDS: [Guard; 10] = [
    Guard::Shoe,
    Guard::MotorUp,
    Guard::MotorDown,
    Guard::MotorTop,
    Guard::Upshift,
    Guard::LockUp,
    Guard::Downshift,
    Guard::BreakAway,
    Guard::Stop,
    Guard::Unhold,
];

/// Torques and accelerations in a context.
#[derive(Debug, Clone, Copy)]
struct Dynamics {
    t_in: f64,
    t_out: f64,
    tau_c: f64,
    alpha1: f64,
    alpha2: f64,
    lambda: f64,
    tau_req: f64,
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
    Sim::new(sys, opts, sink.wants_frames()).run(sink)
}

struct Sim<'a> {
    sys: &'a System,
    opts: &'a SimOptions,
    record: bool,
    ctx: Ctx,
    t: f64,
    y: State,
    ke0: f64,
    events: Vec<Event>,
    full_engagement: Option<(f64, f64)>,
    steps: u64,
    frames: u64,
    pending: std::collections::VecDeque<(Step, Ctx)>,
    windows: Vec<(f64, f64)>,
    last_swing: f64,
    times: Vec<f64>,
}

impl<'a> Sim<'a> {
    fn new(sys: &'a System, opts: &'a SimOptions, record: bool) -> Self {
        let motor_segment = match &sys.drive {
            Drive::Scooter(s) => s.motor.segment(0.0),
            Drive::Phases(_) => 0,
        };
        Sim {
            sys,
            opts,
            record,
            ctx: Ctx {
                mode: Mode::Rest,
                on_drum: false,
                phase: 0,
                motor_segment,
            },
            t: 0.0,
            y: [0.0; N],
            ke0: 0.0,
            events: Vec::new(),
            full_engagement: None,
            steps: 0,
            frames: 0,
            pending: std::collections::VecDeque::new(),
            windows: Vec::new(),
            last_swing: 0.0,
            times: Vec::new(),
        }
    }

    fn carrier_speed(&self, y: &State) -> f64 {
        self.sys.config.carrier_speed(y[1], y[3])
    }

    fn torques(&self, ctx: &Ctx, y: &State) -> (f64, f64) {
        match &self.sys.drive {
            Drive::Phases(p) => (p[ctx.phase].input_torque, p[ctx.phase].load_torque),
            Drive::Scooter(s) => (
                s.motor.torque_on_segment(ctx.motor_segment, y[1]),
                s.load_torque(y[3] / self.sys.gearbox.second_ratio),
            ),
        }
    }

    /// Clutch torque on shaft 2 while slipping in direction `s`.
    fn slip_torque(&self, ctx: &Ctx, y: &State, s: f64) -> f64 {
        if ctx.on_drum {
            let action = self.sys.config.shoe_action(s);
            s * self
                .sys
                .clutch
                .contact_torque(self.carrier_speed(y), Friction::Dynamic, action)
        } else {
            0.0
        }
    }

    fn static_capacity(&self, ctx: &Ctx, y: &State, direction: f64) -> f64 {
        if ctx.on_drum {
            let action = self.sys.config.shoe_action(direction);
            self.sys
                .clutch
                .contact_torque(self.carrier_speed(y), Friction::Static, action)
        } else {
            0.0
        }
    }

    fn dynamics(&self, ctx: &Ctx, y: &State) -> Dynamics {
        let g = &self.sys.gearbox;
        let (t_in, t_out) = self.torques(ctx, y);
        let (_, tau_req) = g.second_gear(t_in, t_out);
        let mut d = Dynamics {
            t_in,
            t_out,
            tau_c: 0.0,
            alpha1: 0.0,
            alpha2: 0.0,
            lambda: 0.0,
            tau_req,
        };
        match ctx.mode {
            Mode::Rest => {}
            Mode::First => {
                d.tau_c = self.slip_torque(ctx, y, 1.0);
                (d.alpha1, d.alpha2, d.lambda) = g.first_gear(t_in, t_out, d.tau_c);
            }
            Mode::Shift(s) => {
                d.tau_c = self.slip_torque(ctx, y, s);
                (d.alpha1, d.alpha2) = g.shift(t_in, t_out, d.tau_c);
            }
            Mode::Held => {
                d.tau_c = self.slip_torque(ctx, y, -1.0);
                (_, d.alpha2) = g.shift(t_in, t_out, d.tau_c);
            }
            Mode::Second => {
                let (alpha, _) = g.second_gear(t_in, t_out);
                d.tau_c = tau_req;
                d.alpha1 = alpha;
                d.alpha2 = alpha;
            }
        }
        d
    }

    fn rhs(&self, ctx: &Ctx, y: &State) -> State {
        let d = self.dynamics(ctx, y);
        let out_torque = d.t_out / self.sys.gearbox.second_ratio;
        [
            y[1],
            d.alpha1,
            y[3],
            d.alpha2,
            d.t_in * y[1],
            out_torque * y[3],
            d.tau_c * (y[1] - y[3]),
        ]
    }

    fn guard_active(&self, ctx: &Ctx, guard: Guard) -> bool {
        let scooter = matches!(self.sys.drive, Drive::Scooter(_));
        match guard {
            Guard::Shoe => true,
            Guard::MotorUp | Guard::MotorDown | Guard::MotorTop => scooter,
            Guard::Upshift => ctx.mode == Mode::First,
            Guard::LockUp | Guard::Downshift => matches!(ctx.mode, Mode::Shift(_)),
            Guard::BreakAway => ctx.mode == Mode::Second,
            Guard::Stop => ctx.mode != Mode::Rest,
            Guard::Unhold => ctx.mode == Mode::Held,
        }
    }

    /// A guard is positive while its context holds; its crossing to ≤ 0 is the transition.
    fn guard(&self, ctx: &Ctx, guard: Guard, y: &State) -> f64 {
        let clutch = &self.sys.clutch;
        let w_s = self.carrier_speed(y);
        match guard {
            Guard::Shoe => {
                if ctx.on_drum {
                    w_s - clutch.release_speed()
                } else {
                    clutch.contact_speed() - w_s
                }
            }
            Guard::MotorUp | Guard::MotorDown | Guard::MotorTop => {
                let Drive::Scooter(s) = &self.sys.drive else {
                    return f64::INFINITY;
                };
                let m = &s.motor;
                match guard {
                    Guard::MotorUp if ctx.motor_segment + 2 < m.torque.len() => {
                        (ctx.motor_segment + 1) as f64 * m.spacing - y[1]
                    }
                    Guard::MotorDown if ctx.motor_segment > 0 => {
                        y[1] - ctx.motor_segment as f64 * m.spacing
                    }
                    Guard::MotorTop => m.max_speed() - y[1],
                    _ => f64::INFINITY,
                }
            }
            Guard::Upshift => self.dynamics(ctx, y).lambda,
            Guard::LockUp => match ctx.mode {
                Mode::Shift(s) => s * (y[1] - y[3]),
                _ => f64::INFINITY,
            },
            Guard::Downshift => self.sys.gearbox.overrun(y[1], y[3]),
            Guard::BreakAway => {
                let d = self.dynamics(ctx, y);
                self.static_capacity(ctx, y, sign(d.tau_req)) - d.tau_req.abs()
            }
            Guard::Stop => match ctx.mode {
                Mode::Shift(_) => y[1].min(y[3]),
                Mode::Held => y[3],
                _ => y[1],
            },
            // Held while the net torque on shaft 1, T_in − τ_c, would turn it backwards.
            Guard::Unhold => {
                let d = self.dynamics(ctx, y);
                d.tau_c - d.t_in
            }
        }
    }

    fn run(mut self, sink: &mut dyn FrameSink) -> Result<RunSummary, SimError> {
        let tol = self.opts.tolerances;
        let duration = self.opts.duration;
        let breakpoints: Vec<f64> = match &self.sys.drive {
            Drive::Phases(p) => p
                .iter()
                .skip(1)
                .map(|ph| ph.start)
                .filter(|&t| t < duration)
                .collect(),
            Drive::Scooter(_) => Vec::new(),
        };
        let mut next_break = 0;
        let mut stepper = Dopri5::new(tol, 1e-4);

        if self.record {
            let f = self.observe(&self.ctx.clone(), 0.0, &self.y.clone(), None);
            self.emit(sink, f)?;
        }
        let mut stop = self.settle(sink)?;
        let mut f0 = self.derivative()?;

        while !stop {
            let t_end = breakpoints.get(next_break).copied().unwrap_or(duration);
            if self.t >= t_end {
                if next_break < breakpoints.len() {
                    next_break += 1;
                    self.ctx.phase += 1;
                    stop = self.settle(sink)?;
                    f0 = self.derivative()?;
                    continue;
                }
                self.push_event(
                    sink,
                    EventKind::OperatingLimit,
                    &self.ctx.clone(),
                    "time limit of the scene".into(),
                )?;
                break;
            }
            if self.ctx.mode == Mode::Rest {
                // Nothing moves until the torques change.
                if self.record {
                    let hold = Step::constant(self.t, t_end - self.t, self.y);
                    self.pending.push_back((hold, self.ctx));
                    self.flush_pending(sink)?;
                }
                self.t = t_end;
                continue;
            }
            let ctx = self.ctx;
            let step = {
                let this = &self;
                let mut f = |_t: f64, y: &State| this.rhs(&ctx, y);
                stepper
                    .step(&mut f, self.t, &self.y, &f0, t_end - self.t)
                    .map_err(|e| SimError::StepTooSmall { t: e.t, h: e.h })?
            };
            self.steps += 1;
            if self.steps > MAX_STEPS {
                return Err(SimError::StepLimit {
                    t: self.t,
                    steps: self.steps,
                });
            }
            if let Some(i) = step.y1.iter().position(|v| !v.is_finite()) {
                return Err(SimError::NonFinite {
                    t: step.t1(),
                    quantity: STATE_NAMES[i],
                });
            }

            // Which armed guards crossed, and which first?
            let mut first: Option<(f64, Guard)> = None;
            for guard in ALL_GUARDS {
                if !self.guard_active(&ctx, guard) {
                    continue;
                }
                let g0 = self.guard(&ctx, guard, &self.y);
                let g1 = self.guard(&ctx, guard, &step.y1);
                if g0 > 0.0 && g1 <= 0.0 {
                    let s = locate_root(
                        |s| self.guard(&ctx, guard, &step.at(step.t0 + s * step.h)),
                        g0,
                        g1,
                        1e-12 / step.h.max(1e-12),
                    );
                    let t_root = step.t0 + s * step.h;
                    if first.is_none_or(|(t, _)| t_root < t) {
                        first = Some((t_root, guard));
                    }
                }
            }

            match first {
                None => {
                    self.t = step.t1();
                    self.y = step.y1;
                    f0 = step.f1;
                    if self.record {
                        self.pending.push_back((step, ctx));
                        self.flush_older_than(sink, self.t - self.opts.frames.event_window_s)?;
                    }
                }
                Some((t_root, guard)) => {
                    let mut cut = step;
                    cut.truncate(t_root);
                    let y_root = cut.y1;
                    if self.record && t_root > step.t0 {
                        self.pending.push_back((cut, ctx));
                    }
                    self.t = t_root;
                    self.y = y_root;
                    stop = self.transition(sink, guard)?;
                    if !stop {
                        stop = self.settle(sink)?;
                    }
                    f0 = self.derivative()?;
                }
            }
        }
        self.flush_pending(sink)?;
        let energy = self.energy(&self.y);
        Ok(RunSummary {
            config: self.sys.config,
            full_engagement: self.full_engagement,
            events: self.events,
            energy,
            steps: self.steps,
            rejected_steps: stepper.rejected,
            evaluations: stepper.evaluations,
            frames: self.frames,
            end_time: self.t,
        })
    }

    /// The derivative at the current state, checked: a non-finite torque or acceleration is a
    /// typed error here, before it can poison the integration.
    fn derivative(&self) -> Result<State, SimError> {
        let (t_in, t_out) = self.torques(&self.ctx, &self.y);
        for (v, quantity) in [(t_in, "input torque"), (t_out, "load torque")] {
            if !v.is_finite() {
                return Err(SimError::NonFinite {
                    t: self.t,
                    quantity,
                });
            }
        }
        let f = self.rhs(&self.ctx, &self.y);
        match f.iter().position(|v| !v.is_finite()) {
            Some(i) => Err(SimError::NonFinite {
                t: self.t,
                quantity: RATE_NAMES[i],
            }),
            None => Ok(f),
        }
    }

    /// Applies the transition of a located guard crossing. Returns true when the run ends.
    fn transition(&mut self, sink: &mut dyn FrameSink, guard: Guard) -> Result<bool, SimError> {
        let before = self.ctx;
        let sys = self.sys;
        let g = sys.gearbox;
        let clutch = &sys.clutch;
        match guard {
            Guard::MotorUp => self.ctx.motor_segment += 1,
            Guard::MotorDown => self.ctx.motor_segment -= 1,
            Guard::MotorTop => {
                self.push_event(
                    sink,
                    EventKind::OperatingLimit,
                    &before,
                    "the input speed passes the top of the motor map".into(),
                )?;
                return Ok(true);
            }
            Guard::Shoe => {
                self.ctx.on_drum = !before.on_drum;
                let (kind, detail) = if self.ctx.on_drum {
                    (
                        EventKind::ShoeContact,
                        format!(
                            "carrier speed reaches ω_e = {:.1} rpm",
                            rad_s_to_rpm(clutch.contact_speed())
                        ),
                    )
                } else {
                    (
                        EventKind::ShoeRelease,
                        format!(
                            "carrier speed falls to {:.1} rpm",
                            rad_s_to_rpm(clutch.release_speed())
                        ),
                    )
                };
                self.push_event(sink, kind, &before, detail)?;
            }
            Guard::Upshift => {
                self.ctx.mode = Mode::Shift(1.0);
                self.push_event(
                    sink,
                    EventKind::UpshiftStart,
                    &before,
                    "one-way clutch torque λ reaches 0: it releases".into(),
                )?;
            }
            Guard::LockUp => {
                let w = (g.input_inertia * self.y[1] + g.driven_inertia * self.y[3])
                    / (g.input_inertia + g.driven_inertia);
                self.y[1] = w;
                self.y[3] = w;
                let d = self.dynamics(
                    &Ctx {
                        mode: Mode::Second,
                        ..before
                    },
                    &self.y,
                );
                let cap = self.static_capacity(&before, &self.y, sign(d.tau_req));
                if d.tau_req.abs() < cap {
                    self.ctx.mode = Mode::Second;
                    let detail = format!(
                        "slip closes; |τ_req| = {:.2} N·m < T_s = {:.2} N·m",
                        d.tau_req.abs(),
                        cap
                    );
                    self.push_event(sink, EventKind::LockUp, &before, detail)?;
                    if self.full_engagement.is_none() {
                        self.full_engagement = Some((self.t, w));
                        if self.opts.stop_at_full_engagement {
                            return Ok(true);
                        }
                    }
                } else {
                    // The clutch cannot hold: the slip reverses without sticking.
                    self.ctx.mode = Mode::Shift(sign(d.tau_req));
                }
            }
            Guard::Downshift => {
                let r21 = g.r21();
                let w1 = (g.input_inertia * self.y[1] + r21 * g.driven_inertia * self.y[3])
                    / (g.input_inertia + r21 * r21 * g.driven_inertia);
                let mut y = self.y;
                y[1] = w1;
                y[3] = r21 * w1;
                let locked = Ctx {
                    mode: Mode::First,
                    ..before
                };
                if self.dynamics(&locked, &y).lambda >= 0.0 {
                    self.y = y;
                    self.ctx = locked;
                    self.push_event(
                        sink,
                        EventKind::Downshift,
                        &before,
                        "overrun returns to 0: the one-way clutch locks".into(),
                    )?;
                }
            }
            Guard::BreakAway => {
                let d = self.dynamics(&before, &self.y);
                let cap = self.static_capacity(&before, &self.y, sign(d.tau_req));
                self.ctx.mode = Mode::Shift(sign(d.tau_req));
                let detail = if cap < d.tau_req.abs() {
                    format!(
                        "|τ_req| = {:.2} N·m exceeds T_s = {cap:.2} N·m",
                        d.tau_req.abs()
                    )
                } else {
                    format!(
                        "|τ_req| = {:.2} N·m reaches the static capacity T_s",
                        d.tau_req.abs()
                    )
                };
                self.push_event(sink, EventKind::BreakAway, &before, detail)?;
            }
            Guard::Unhold => self.ctx.mode = Mode::Shift(-1.0),
            Guard::Stop => match before.mode {
                Mode::Shift(_) if self.y[3] > 0.0 => {
                    // The input stops while the driven shaft still turns: hold it at rest.
                    self.y[1] = 0.0;
                    self.ctx.mode = Mode::Held;
                }
                _ => {
                    self.y[1] = 0.0;
                    self.y[3] = 0.0;
                    self.ctx.mode = Mode::Rest;
                }
            },
        }
        Ok(false)
    }

    /// Checks the torque-dependent conditions of the current mode after a change of context
    /// (start, load step, event) and switches once if one is violated.
    fn settle(&mut self, sink: &mut dyn FrameSink) -> Result<bool, SimError> {
        let ctx = self.ctx;
        match ctx.mode {
            Mode::Rest => {
                let first = Ctx {
                    mode: Mode::First,
                    ..ctx
                };
                if self.dynamics(&first, &self.y).alpha1 > 0.0 {
                    self.ctx = first;
                    return self.settle(sink);
                }
            }
            Mode::First => {
                if self.dynamics(&ctx, &self.y).lambda < 0.0 {
                    return self.transition(sink, Guard::Upshift);
                }
            }
            Mode::Second => {
                if self.guard(&ctx, Guard::BreakAway, &self.y) < 0.0 {
                    return self.transition(sink, Guard::BreakAway);
                }
            }
            Mode::Held => {
                if self.guard(&ctx, Guard::Unhold, &self.y) < 0.0 {
                    return self.transition(sink, Guard::Unhold);
                }
            }
            Mode::Shift(_) => {}
        }
        Ok(false)
    }

    fn push_event(
        &mut self,
        sink: &mut dyn FrameSink,
        kind: EventKind,
        before: &Ctx,
        detail: String,
    ) -> Result<(), SimError> {
        let index = self.events.len() as u32;
        let d = self.dynamics(&self.ctx, &self.y);
        let event = Event {
            index,
            kind,
            t: self.t,
            input_speed: self.y[1],
            driven_speed: self.y[3],
            required_torque: d.tau_req,
            static_capacity: self.static_capacity(&self.ctx, &self.y, sign(d.tau_req)),
            detail,
        };
        if self.record {
            let w = self.opts.frames.event_window_s;
            self.windows.push((self.t - w, self.t + w));
            self.flush_pending(sink)?;
            let (t, y) = (self.t, self.y);
            let pre = self.observe(before, t, &y, None);
            self.emit(sink, pre)?;
            sink.event(&event).map_err(|_| SimError::SinkClosed { t })?;
            let post = self.observe(&self.ctx.clone(), t, &y, Some(index));
            self.emit(sink, post)?;
        }
        self.events.push(event);
        Ok(())
    }

    fn emit(&mut self, sink: &mut dyn FrameSink, frame: Frame) -> Result<(), SimError> {
        self.frames += 1;
        sink.frame(&frame)
            .map_err(|_| SimError::SinkClosed { t: frame.t })
    }

    fn flush_pending(&mut self, sink: &mut dyn FrameSink) -> Result<(), SimError> {
        self.flush_older_than(sink, f64::INFINITY)
    }

    /// Emits the frames of pending steps that end before `t_limit`.
    fn flush_older_than(&mut self, sink: &mut dyn FrameSink, t_limit: f64) -> Result<(), SimError> {
        while let Some((step, _)) = self.pending.front() {
            if step.t1() > t_limit {
                break;
            }
            let Some((step, ctx)) = self.pending.pop_front() else {
                break;
            };
            self.sample_times(step.t0, step.t1());
            let times = std::mem::take(&mut self.times);
            for &t in &times {
                let y = step.at(t);
                let f = self.observe(&ctx, t, &y, None);
                self.emit(sink, f)?;
            }
            self.times = times;
        }
        Ok(())
    }

    /// Frame times in (a, b]: the regular grid plus the dense grid inside event windows.
    fn sample_times(&mut self, a: f64, b: f64) {
        let fr = self.opts.frames;
        self.times.clear();
        let grid = |times: &mut Vec<f64>, lo: f64, hi: f64, rate: f64| {
            let mut k = (lo * rate).floor() + 1.0;
            while k / rate <= hi {
                times.push(k / rate);
                k += 1.0;
            }
        };
        grid(&mut self.times, a, b, fr.rate_hz);
        self.windows.retain(|&(_, hi)| hi > a);
        for &(lo, hi) in &self.windows {
            if hi > a && lo < b {
                grid(&mut self.times, a.max(lo), b.min(hi), fr.event_rate_hz);
            }
        }
        self.times.sort_by(f64::total_cmp);
        self.times.dedup_by(|x, y| (*x - *y).abs() < 1e-9);
    }

    fn energy(&self, y: &State) -> Energy {
        let ke = self.sys.gearbox.kinetic_energy(y[1], y[3]) - self.ke0;
        Energy {
            input: y[4],
            load: y[5],
            kinetic_change: ke,
            clutch_heat: y[6],
            residual: y[4] - y[5] - ke - y[6],
        }
    }

    fn observe(&mut self, ctx: &Ctx, t: f64, y: &State, event: Option<u32>) -> Frame {
        let sys = self.sys;
        let clutch = &sys.clutch;
        let d = self.dynamics(ctx, y);
        let w_s = self.carrier_speed(y);
        let slip = y[1] - y[3];
        let direction = match ctx.mode {
            Mode::Shift(s) => s,
            Mode::Held => -1.0,
            Mode::First => 1.0,
            _ => sign(d.tau_req),
        };
        let action = sys.config.shoe_action(direction);
        let capacity = self.static_capacity(ctx, y, direction);
        let swing = if ctx.on_drum {
            clutch.contact_rotation()
        } else {
            // A play operator between the outward and inward equilibria (they coincide, and
            // one solve suffices, unless disengagement hysteresis is on).
            let out = clutch.swing_angle(w_s, true);
            if clutch.params().corrections.disengagement_hysteresis {
                let inw = clutch.swing_angle(w_s, false);
                self.last_swing.clamp(out, inw.max(out))
            } else {
                out
            }
        };
        self.last_swing = swing;
        // Pressure from the friction actually carried: μ_eff from T = n·μ·r·K·ΔM/(a·I_N − ε·μ·I_F).
        let torque = d.tau_c.abs();
        let dm = clutch.applied_moment(w_s).max(0.0);
        let (n, r) = (clutch.shoes() as f64, clutch.drum_radius());
        let (a, i_n, i_f, k) = (
            clutch.pin_radius(),
            clutch.normal_integral(),
            clutch.friction_integral(),
            clutch.torque_integral(),
        );
        let mu_eff = if ctx.on_drum && dm > 0.0 {
            torque * a * i_n / (n * r * k * dm + action.epsilon() * torque * i_f)
        } else {
            0.0
        };
        let lever = a * i_n - action.epsilon() * mu_eff * i_f;
        let peak_pressure = if ctx.on_drum {
            clutch.max_pressure_angle().sin() * dm / (clutch.lining_width() * r * lever)
        } else {
            0.0
        };
        let (t1, t2) = (clutch.params().lining_start, clutch.params().lining_end);
        let s_int = 0.5 * (t2.sin().powi(2) - t1.sin().powi(2));
        let normal_force = peak_pressure * clutch.lining_width() * r
            / clutch.max_pressure_angle().sin()
            * i_n.hypot(s_int);
        let (carrier_angle, drum_angle) = match sys.config {
            Configuration::A => (y[0], y[2]),
            Configuration::B => (y[2], y[0]),
        };
        let gear = match ctx.mode {
            Mode::Rest => Gear::Rest,
            Mode::First => Gear::First,
            Mode::Shift(_) | Mode::Held => Gear::Shift,
            Mode::Second => Gear::Second,
        };
        let phase = match ctx.mode {
            Mode::Second if ctx.on_drum => ClutchPhase::Locked,
            _ if ctx.on_drum => ClutchPhase::Slipping,
            _ if swing > 0.0 => ClutchPhase::Swinging,
            _ => ClutchPhase::Open,
        };
        let frame_index = self.frames;
        Frame {
            t,
            index: frame_index,
            event,
            input: Shaft {
                angle: y[0],
                speed: y[1],
                acceleration: d.alpha1,
            },
            driven: Shaft {
                angle: y[2],
                speed: y[3],
                acceleration: d.alpha2,
            },
            output_speed: y[3] / sys.gearbox.second_ratio,
            carrier_angle,
            drum_angle,
            input_torque: d.t_in,
            load_torque: d.t_out,
            clutch_torque: d.tau_c,
            static_capacity: capacity,
            owc_torque: if ctx.mode == Mode::First {
                d.lambda
            } else {
                0.0
            },
            slip_speed: slip,
            clutch_heat_power: d.tau_c * slip,
            gear,
            clutch: phase,
            owc_locked: matches!(ctx.mode, Mode::First | Mode::Rest),
            shoe_action: action,
            shoe: ShoeFrame {
                swing_angle: swing,
                on_drum: ctx.on_drum,
                peak_pressure,
                normal_force,
                friction_force: mu_eff * normal_force,
                centrifugal_force: clutch.centrifugal_force(w_s),
            },
            energy: self.energy(y),
        }
    }
}

fn sign(x: f64) -> f64 {
    if x < 0.0 { -1.0 } else { 1.0 }
}

#[cfg(test)]
mod tests;

/// What the simulation thread sends to the logger thread over the bounded channel.
#[derive(Debug, Clone, PartialEq)]
pub enum SimMessage {
    /// A frame to log.
    Frame(Box<Frame>),
    /// An event to log.
    Event(Event),
}
