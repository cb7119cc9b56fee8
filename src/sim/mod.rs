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

pub mod dop853;
mod drivetrain;
mod frames;
mod guards;
pub mod integrator;
mod model;
mod motor;
mod rider;
mod run;
mod shifts;
mod sink;
pub mod state;
mod thermal;
pub mod vern9;

pub use run::simulate;
pub use shifts::{ShiftSummary, Stat};
pub use sink::{FrameSink, NullSink, SinkClosed, VecSink};

use crate::physics::{Clutch, Configuration, Drive, Gearbox, ShoeAction, Thermal};
use integrator::{Method, Tolerances};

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
    /// The clutch's heat and wear; `None` leaves the temperatures out of the run (benchmarks
    /// measure their cost so).
    pub thermal: Option<Thermal>,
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

/// The default step limit of a run: far beyond any run of the accepted ranges (a WMTC ride
/// takes 4500 steps, its 1e-12 reference 8000).
pub const MAX_STEPS: u64 = 20_000_000;

/// The default step limit inside the crate's own unit tests: 1.5 times the most attempts
/// (accepted and rejected steps) any of them makes (16 785, a stiff rider's 1e-12 reference
/// over 335 s), so that a broken coefficient or
/// force fails a test in seconds wherever it runs a simulation (the sweep's, the viewer's and
/// the wear study's tests too), instead of grinding towards [`MAX_STEPS`] past the mutation
/// measure's timeout.
pub const TEST_MAX_STEPS: u64 = 25_000;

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
    /// The Runge–Kutta pair.
    pub method: Method,
    /// More step attempts (accepted and rejected) than this is a runaway: the run stops
    /// with an error.
    pub max_steps: u64,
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
            method: Method::default(),
            max_steps: if cfg!(test) {
                TEST_MAX_STEPS
            } else {
                MAX_STEPS
            },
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
    /// Every mode, in the order of the state lane's colours.
    pub const ALL: [Gear; 4] = [Gear::Rest, Gear::First, Gear::Shift, Gear::Second];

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
    /// Every phase, in the order of the state lane's colours.
    pub const ALL: [ClutchPhase; 4] = [
        ClutchPhase::Open,
        ClutchPhase::Swinging,
        ClutchPhase::Slipping,
        ClutchPhase::Locked,
    ];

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
    /// A drive cycle's vehicle comes to rest.
    VehicleStop,
    /// A drive cycle's vehicle starts from rest.
    VehicleStart,
    /// A vehicle at rest starts rolling backwards: the grade overcomes its brake.
    RollBack,
    /// The speed leaves the trace by more than the tolerance.
    TraceMissStart,
    /// The speed is back within the tolerance.
    TraceMissEnd,
    /// The lining passes its rated temperature.
    LiningOverTemperature,
    /// The lining cools below its rated temperature.
    LiningCooled,
}

impl EventKind {
    /// Every kind, in the order of this enum.
    pub const ALL: [EventKind; 14] = [
        EventKind::ShoeContact,
        EventKind::UpshiftStart,
        EventKind::LockUp,
        EventKind::BreakAway,
        EventKind::Downshift,
        EventKind::ShoeRelease,
        EventKind::OperatingLimit,
        EventKind::VehicleStop,
        EventKind::VehicleStart,
        EventKind::RollBack,
        EventKind::TraceMissStart,
        EventKind::TraceMissEnd,
        EventKind::LiningOverTemperature,
        EventKind::LiningCooled,
    ];

    /// The words for people (the README's glossary): "lock-up", "break-away", ...
    pub fn label(self) -> &'static str {
        match self {
            EventKind::ShoeContact => "shoe contact",
            EventKind::UpshiftStart => "upshift start",
            EventKind::LockUp => "lock-up",
            EventKind::BreakAway => "break-away",
            EventKind::Downshift => "downshift",
            EventKind::ShoeRelease => "shoe release",
            EventKind::OperatingLimit => "end of the operating range",
            EventKind::VehicleStop => "vehicle stop",
            EventKind::VehicleStart => "vehicle start",
            EventKind::RollBack => "roll-back",
            EventKind::TraceMissStart => "off the trace",
            EventKind::TraceMissEnd => "back on the trace",
            EventKind::LiningOverTemperature => "lining over temperature",
            EventKind::LiningCooled => "lining cooled",
        }
    }

    /// The kind a person names: its JSON name (`lock_up`) or its label (`lock-up`,
    /// "end of the operating range"), in any case, with spaces, dashes or underscores.
    pub fn parse(text: &str) -> Option<EventKind> {
        let norm = |s: &str| s.trim().to_lowercase().replace(['-', ' '], "_");
        let want = norm(text);
        EventKind::ALL
            .into_iter()
            .find(|k| norm(k.name()) == want || norm(k.label()) == want)
    }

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
            EventKind::VehicleStop => "vehicle_stop",
            EventKind::VehicleStart => "vehicle_start",
            EventKind::RollBack => "roll_back",
            EventKind::TraceMissStart => "trace_miss_start",
            EventKind::TraceMissEnd => "trace_miss_end",
            EventKind::LiningOverTemperature => "lining_over_temperature",
            EventKind::LiningCooled => "lining_cooled",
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
    /// At a lock-up: the clutch heat of the shift since its upshift start, J.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub shift_heat: Option<f64>,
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
    /// ∫ T_road·ω_out dt: the load (road load on the scooter) at the output.
    pub load: f64,
    /// ∫ T_brake·ω_out dt: the wheel brake of a drive cycle.
    pub brake: f64,
    /// Kinetic energy now minus at the start.
    pub kinetic_change: f64,
    /// ∫ τ_c·Δω dt, heat dissipated in the clutch.
    pub clutch_heat: f64,
    /// input − load − brake − kinetic_change − clutch_heat.
    pub residual: f64,
}

impl Energy {
    /// The largest flow of the balance, J: the scale its residual is judged against (the
    /// input work, or on a downhill the grade's work in the load).
    pub fn scale(&self) -> f64 {
        [
            self.input,
            self.load,
            self.brake,
            self.kinetic_change,
            self.clutch_heat,
        ]
        .into_iter()
        .fold(0.0, |m, x| m.max(x.abs()))
    }

    /// Whether the balance closes: |residual| ≤ [`ENERGY_TOLERANCE`] of its largest flow.
    /// Runge–Kutta steps keep the balance to rounding; more is a transition that lost
    /// energy (an impact no one modelled, a missed event).
    pub fn closes(&self) -> bool {
        self.residual.abs() <= ENERGY_TOLERANCE * self.scale() + 1e-9
    }
}

/// The share of its largest flow to which a run's energy balance must close.
pub const ENERGY_TOLERANCE: f64 = 1e-6;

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
    /// T_out at the output, N·m: the road and the wheel brake, except at rest, where the brake
    /// holds what the road asks of it and only the rest (zero while it holds) is shown.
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
    /// The rider, on a drive cycle.
    pub rider: Option<RiderFrame>,
    /// The thermal nodes, when the run has them.
    pub thermal: Option<ThermalFrame>,
}

/// The clutch's temperatures and wear at a frame. SI units, temperatures in K.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ThermalFrame {
    /// Drum temperature, K.
    pub drum_temperature: f64,
    /// Lining (shoe node) temperature, K.
    pub lining_temperature: f64,
    /// The friction interface's temperature (drum surface plus flash), K.
    pub interface_temperature: f64,
}

/// What the rider of a drive cycle does at a frame. SI units.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RiderFrame {
    /// The trace's speed, m/s.
    pub trace_speed: f64,
    /// The vehicle's speed, m/s.
    pub speed: f64,
    /// v_trace − v, m/s.
    pub error: f64,
    /// Throttle, 0 to 1 of the motor map's torque.
    pub throttle: f64,
    /// Brake, 0 to 1 of the wheel brake's torque.
    pub brake: f64,
    /// What the rider is doing.
    pub state: RiderState,
}

/// The rider's state lane.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum RiderState {
    /// On the throttle with the trace rising.
    Accelerating,
    /// On the throttle with the trace level or falling gently.
    Cruising,
    /// On the brake.
    Braking,
    /// At rest.
    Stopped,
}

impl RiderState {
    /// Every state, in the order of the lane's colours.
    pub const ALL: [RiderState; 4] = [
        RiderState::Accelerating,
        RiderState::Cruising,
        RiderState::Braking,
        RiderState::Stopped,
    ];

    /// Short label for displays.
    pub fn label(self) -> &'static str {
        match self {
            RiderState::Accelerating => "accelerating",
            RiderState::Cruising => "cruising",
            RiderState::Braking => "braking",
            RiderState::Stopped => "stopped",
        }
    }
}

/// What a drive cycle's run says about following the trace. SI units.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct CycleSummary {
    /// The trace's name.
    pub trace: String,
    /// Simulated time, s.
    pub duration: f64,
    /// Distance ridden, m.
    pub distance: f64,
    /// Distance of the trace over the same time, m.
    pub trace_distance: f64,
    /// RMS of v − v_trace over the run, m/s.
    pub speed_error_rms: f64,
    /// Largest |v − v_trace|, m/s (sampled at every step's end and every event).
    pub speed_error_max: f64,
    /// Time spent more than the tolerance off the trace, s.
    pub time_missed: f64,
    /// Time the clutch slipped with its shoes on the drum, s.
    pub slip_time: f64,
    /// Time the vehicle rolled backwards, s (0 when it never did).
    pub roll_back_time: f64,
    /// Work of the wheel brake, J.
    pub brake_work: f64,
    /// The largest acceleration the trace asks for, m/s².
    pub trace_max_acceleration: f64,
    /// The trace tolerance, m/s.
    pub trace_tolerance: f64,
    /// Each lap of the trace (one for a trace ridden once); a run that ends early ends on a
    /// partial lap.
    pub laps: Vec<LapSummary>,
}

/// One lap of a drive cycle. SI units, temperatures in K.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct LapSummary {
    /// When the lap starts, s.
    pub start: f64,
    /// When it ends, s.
    pub end: f64,
    /// Distance ridden in the lap, m.
    pub distance: f64,
    /// Slip heat in the lap, J.
    pub clutch_heat: f64,
    /// Time slipping with the shoes on the drum in the lap, s.
    pub slip_time: f64,
    /// The lap's temperatures, when the run has thermal nodes.
    pub temperatures: Option<LapTemperatures>,
}

/// The highest temperatures of one lap and the nodes' at its end, K.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct LapTemperatures {
    /// Highest drum temperature in the lap.
    pub drum_peak: f64,
    /// Highest shoe temperature in the lap.
    pub shoe_peak: f64,
    /// Highest friction-interface temperature in the lap.
    pub interface_peak: f64,
    /// The drum's temperature at the lap's end.
    pub drum_end: f64,
    /// The shoes' temperature at the lap's end.
    pub shoe_end: f64,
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
    /// Why the run ended.
    pub stop: StopReason,
    /// How the rider followed the trace, on a drive cycle.
    pub cycle: Option<CycleSummary>,
    /// Where the slip heat went, when the run has thermal nodes.
    pub thermal: Option<ThermalSummary>,
    /// How much lining wore away, when the run has thermal nodes.
    pub wear: Option<WearSummary>,
    /// How the run shifted: durations and the driven shaft's acceleration steps.
    pub shifts: ShiftSummary,
    /// The times at which the slip reversed with the shoes on the drum at their release speed,
    /// pressing with next to nothing, and the new slip's torque speeding up the carrier's
    /// shaft, s: what follows each is set by rounding, not by the model (docs/physics.md, The
    /// shoes' release band). Empty in a run that can be trusted on this count.
    pub reversals_at_release: Vec<f64>,
}

/// Where the clutch's slip heat went. SI units, temperatures in K.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ThermalSummary {
    /// The slip heat, ∫ τ_c·Δω dt (the energy balance's clutch heat), J.
    pub heat_in: f64,
    /// Heat stored in drum and shoes at the end since the start (above ambient from a cold
    /// start), J.
    pub stored: f64,
    /// Heat cooled to ambient, J.
    pub cooled: f64,
    /// heat_in − stored − cooled, J.
    pub residual: f64,
    /// Highest drum temperature (sampled at every step's end and every event), K.
    pub drum_peak: f64,
    /// Highest lining temperature, K.
    pub shoe_peak: f64,
    /// Highest friction-interface temperature, K: where the rating, the fade table and the
    /// wear law are read.
    pub interface_peak: f64,
    /// Drum temperature at the end, K.
    pub drum_final: f64,
    /// Lining temperature at the end, K.
    pub shoe_final: f64,
    /// Time the friction interface spent above the lining's rated temperature, s.
    pub time_over_limit: f64,
    /// The most the lining's node ran above the friction interface while slipping (at step
    /// ends), K; 0 when it never did. The heat is made at the interface, so a lining above it
    /// means the interface model, which follows the drum's side of the heat, does not hold
    /// (a `heat_to_drum_fraction` far below the effusivity split).
    pub interface_below_lining: f64,
}

/// How much lining the run wore away. SI units.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WearSummary {
    /// Wear volume of all n linings, m³.
    pub volume: f64,
    /// Deepest wear on a lining, m.
    pub max_depth: f64,
    /// Where it is: angle at the drum centre from the line O→pin, rad.
    pub max_depth_angle: f64,
    /// Wear at the lining's toe, which widens the gap, m.
    pub toe_depth: f64,
    /// How long the lining lasts at this run's wear.
    pub life: Option<WearLife>,
}

/// A lining's life to its wear limit, at one run's rate of wear.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum WearLife {
    /// Launches like this run's (scenes without a speed trace ride one launch).
    Launches(f64),
    /// Distance on a drive cycle, m.
    Distance(f64),
}

impl RunSummary {
    /// How many events of `kind` the run had.
    pub fn count(&self, kind: EventKind) -> usize {
        self.events.iter().filter(|e| e.kind == kind).count()
    }
}

/// Why a run ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum StopReason {
    /// The scene's time limit.
    TimeLimit,
    /// The end of the operating range: the input passed the top of the motor map.
    OperatingRange,
    /// The first lock-up, when [`SimOptions::stop_at_full_engagement`] asks for it.
    FullEngagement,
    /// The sink stopped accepting frames (Ctrl-C, or its reader is gone): the summary covers
    /// the run up to there.
    Cancelled,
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
    #[error("more than {steps} step attempts by t = {t:.6} s")]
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
    /// A quantity broke a law the model must keep (a speed below zero without a roll-back,
    /// slip heat below zero): a transition was missed, and the run's numbers would be wrong.
    #[error("at t = {t:.6} s: {what}; the run stops rather than give wrong numbers")]
    Invariant {
        /// Time, s.
        t: f64,
        /// What broke, with its value.
        what: String,
    },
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
    /// An entry of the solver trace.
    Solver(Box<SolverRecord>),
}

/// One entry of the solver's own trace (`run --solver-trace`). SI units.
#[derive(Debug, Clone, PartialEq)]
pub enum SolverRecord {
    /// An integrator step, accepted or rejected.
    Step {
        /// Start of the step, s.
        t: f64,
        /// Step size tried, s.
        h: f64,
        /// The scaled RMS error estimate (≤ 1 passes).
        error_norm: f64,
        /// Whether it was taken.
        accepted: bool,
        /// The mode it was taken in ("1st gear", "shift (+)", ...).
        mode: &'static str,
        /// Each active guard: name, value at the step's start and, for an accepted step, at its
        /// end (before any cut at an event).
        guards: Vec<(&'static str, f64, Option<f64>)>,
    },
    /// The location of a guard crossing inside the last accepted step.
    Root {
        /// The guard whose crossing came first.
        guard: &'static str,
        /// The bracket: the step's start and end, s.
        bracket: (f64, f64),
        /// Each iteration of the root finder: (t in s, g(t)).
        iterations: Vec<(f64, f64)>,
        /// The located time, s.
        t: f64,
        /// |g| there.
        residual: f64,
    },
}
