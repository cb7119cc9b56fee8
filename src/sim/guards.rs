//! The mode machine's dispatcher: every guard, by subsystem, and the one place where guards
//! that cross at the same instant are put in order.
//!
//! A guard is a function of (context, time, state) that is positive while its context holds;
//! its crossing to ≤ 0, located on the integrator's dense output, is a transition. Each
//! subsystem ([`super::drivetrain`], [`super::motor`], [`super::rider`], [`super::thermal`])
//! owns its guards, their values and what their transitions change; this module asks each for
//! its guards and applies the transitions.
//!
//! **Order at one instant.** When several guards cross within a step, the earliest root wins;
//! roots at the same instant are taken in [`PRECEDENCE`] order.

use super::drivetrain::DrivetrainGuard;
use super::model::{Ctx, Dynamics, Model};
use super::motor::MotorGuard;
use super::rider::{RiderGuard, RiderOut};
use super::state::{self as st, State};
use super::{EventKind, StopReason};

/// A guard, by the subsystem that owns it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Guard {
    /// The gearbox and the centrifugal clutch.
    Drivetrain(DrivetrainGuard),
    /// The motor map.
    Motor(MotorGuard),
    /// A drive cycle's rider.
    Rider(RiderGuard),
    /// The lining's temperature crosses its rated maximum.
    Lining,
}

/// Every guard, in the order in which roots at the same instant are taken: the shoes first
/// (their contact changes the torque every other guard sees), then the motor's segments and
/// the operating range, the gear changes, the vehicle's stop and start, the rider, and the
/// lining's rating.
pub(super) const PRECEDENCE: [Guard; 21] = {
    use DrivetrainGuard as D;
    use Guard::{Drivetrain, Lining, Motor, Rider};
    use RiderGuard as R;
    [
        Drivetrain(D::Shoe),
        Motor(MotorGuard::Up),
        Motor(MotorGuard::Down),
        Motor(MotorGuard::Top),
        Drivetrain(D::Upshift),
        Drivetrain(D::LockUp),
        Drivetrain(D::Downshift),
        Drivetrain(D::BreakAway),
        Drivetrain(D::Stop),
        Drivetrain(D::Unhold),
        Drivetrain(D::Start),
        Drivetrain(D::RollBack),
        Rider(R::Pedal),
        Rider(R::SaturateHigh),
        Rider(R::SaturateLow),
        Rider(R::Unsaturate),
        Rider(R::Feedforward),
        Rider(R::WindupFeedforward),
        Rider(R::WindupFeedback),
        Rider(R::Miss),
        Lining,
    ]
};

/// The places in [`PRECEDENCE`] of the guards that read only the shaft speeds
/// ([`Guard::reads_speeds_only`]).
pub(super) const SPEED_GUARDS: [usize; 7] = {
    let mut out = [0; 7];
    let (mut k, mut n) = (0, 0);
    while k < PRECEDENCE.len() {
        if PRECEDENCE[k].reads_speeds_only() {
            out[n] = k;
            n += 1;
        }
        k += 1;
    }
    assert!(n == out.len(), "SPEED_GUARDS lists every speed guard");
    out
};

/// The place in [`PRECEDENCE`] of the trace miss, which reads |e| alone: each stage's
/// derivative carries e² (the squared error's rate), so it too is read at a step's stages.
pub(super) const MISS: usize = {
    let mut k = 0;
    while !matches!(PRECEDENCE[k], Guard::Rider(RiderGuard::Miss)) {
        k += 1;
    }
    k
};

/// The place in [`PRECEDENCE`] of the upshift, which reads the one-way clutch's torque λ from
/// the dynamics: each stage's derivative gives it back (`Run::stage_dips`).
pub(super) const UPSHIFT: usize = {
    let mut k = 0;
    while !matches!(PRECEDENCE[k], Guard::Drivetrain(DrivetrainGuard::Upshift)) {
        k += 1;
    }
    k
};

/// The places in [`PRECEDENCE`] of the guards that read the dynamics of their mode, the
/// break-away (second gear) and the unhold (held): each stage's evaluation computed them
/// ([`Model::dynamics_guard`]), and `Run::stage_dips` reads them from it.
pub(super) const DYNAMICS_GUARDS: [usize; 2] = {
    let (mut k, mut out, mut found) = (0, [0; 2], 0);
    while k < PRECEDENCE.len() {
        match PRECEDENCE[k] {
            Guard::Drivetrain(DrivetrainGuard::BreakAway) => (out[0], found) = (k, found + 1),
            Guard::Drivetrain(DrivetrainGuard::Unhold) => (out[1], found) = (k, found + 1),
            _ => {}
        }
        k += 1;
    }
    assert!(
        found == 2,
        "DYNAMICS_GUARDS lists the break-away and the unhold"
    );
    out
};

/// The places in [`PRECEDENCE`] of the rider's guards on its command and its feedforward
/// (every rider guard but the trace miss): each stage's evaluation computed the command, and
/// `Run::stage_dips` reads them from it.
pub(super) const COMMAND_GUARDS: [usize; 7] = {
    let mut out = [0; 7];
    let (mut k, mut n) = (0, 0);
    while k < PRECEDENCE.len() {
        if matches!(PRECEDENCE[k], Guard::Rider(g) if !matches!(g, RiderGuard::Miss)) {
            out[n] = k;
            n += 1;
        }
        k += 1;
    }
    assert!(
        n == out.len(),
        "COMMAND_GUARDS lists every rider guard but the miss"
    );
    out
};

/// The guards read at a step's inside stages: [`SPEED_GUARDS`], then [`MISS`], [`UPSHIFT`],
/// [`COMMAND_GUARDS`] and [`DYNAMICS_GUARDS`].
pub(super) const STAGE_GUARDS: [usize; SPEED_GUARDS.len() + 2 + COMMAND_GUARDS.len() + 2] = {
    let mut out = [0; SPEED_GUARDS.len() + 2 + COMMAND_GUARDS.len() + 2];
    let mut k = 0;
    while k < SPEED_GUARDS.len() {
        out[k] = SPEED_GUARDS[k];
        k += 1;
    }
    out[k] = MISS;
    out[k + 1] = UPSHIFT;
    let mut n = 0;
    while n < COMMAND_GUARDS.len() {
        out[k + 2 + n] = COMMAND_GUARDS[n];
        n += 1;
    }
    out[k + 2 + n] = DYNAMICS_GUARDS[0];
    out[k + 3 + n] = DYNAMICS_GUARDS[1];
    out
};

/// The value of every guard at one state, in [`PRECEDENCE`] order.
pub(super) type GuardValues = [f64; PRECEDENCE.len()];

impl Guard {
    /// The guard's name in the solver trace.
    pub fn name(self) -> &'static str {
        match self {
            Guard::Drivetrain(g) => g.name(),
            Guard::Motor(g) => g.name(),
            Guard::Rider(g) => g.name(),
            Guard::Lining => "lining_temperature",
        }
    }

    /// The guard whose crossing undoes this one's: the other side of the same physical
    /// condition (a one-way clutch that releases and locks, a clutch that sticks and breaks
    /// away, a vehicle that stops and starts). Right after a guard fires, its mirror sits at
    /// zero by construction and is not due at that instant: each transition checks for itself
    /// that its new context holds.
    pub fn mirror(self) -> Guard {
        use DrivetrainGuard as D;
        match self {
            Guard::Drivetrain(D::Upshift) => Guard::Drivetrain(D::Downshift),
            Guard::Drivetrain(D::Downshift) => Guard::Drivetrain(D::Upshift),
            Guard::Drivetrain(D::LockUp) => Guard::Drivetrain(D::BreakAway),
            Guard::Drivetrain(D::BreakAway) => Guard::Drivetrain(D::LockUp),
            Guard::Drivetrain(D::Stop) => Guard::Drivetrain(D::Start),
            Guard::Drivetrain(D::Start | D::RollBack) => Guard::Drivetrain(D::Stop),
            Guard::Motor(MotorGuard::Up) => Guard::Motor(MotorGuard::Down),
            Guard::Motor(MotorGuard::Down) => Guard::Motor(MotorGuard::Up),
            Guard::Rider(RiderGuard::SaturateHigh | RiderGuard::SaturateLow) => {
                Guard::Rider(RiderGuard::Unsaturate)
            }
            // The shoes, the pedal, the feedforward's side, the trace miss and the lining's
            // rating each flip one flag, which the same guard then watches the other way.
            other => other,
        }
    }

    /// Whether the guard reads nothing of the state but the two shaft speeds ω1 and ω2 (with
    /// the context and the model's constants), so that its value at a step's inside stages
    /// can be read from their derivatives ([`super::integrator::Stepper::inside_stages`]).
    pub const fn reads_speeds_only(self) -> bool {
        use DrivetrainGuard as D;
        match self {
            Guard::Drivetrain(D::Shoe | D::LockUp | D::Downshift | D::Stop) | Guard::Motor(_) => {
                true
            }
            Guard::Drivetrain(D::Upshift | D::BreakAway | D::Unhold | D::Start | D::RollBack)
            | Guard::Rider(_)
            | Guard::Lining => false,
        }
    }

    fn active(self, m: &Model, ctx: &Ctx) -> bool {
        match self {
            Guard::Drivetrain(g) => g.active(m, ctx),
            Guard::Motor(g) => g.active(m),
            Guard::Rider(g) => g.active(m, ctx),
            Guard::Lining => m.heat.is_some(),
        }
    }

    fn value(self, m: &Model, ctx: &Ctx, t: f64, y: &State, memo: &mut Memo) -> f64 {
        match self {
            Guard::Drivetrain(g) => g.value(m, ctx, t, y, memo),
            Guard::Motor(g) => g.value(m, ctx, y),
            Guard::Rider(g) => g.value(m, ctx, t, y, memo),
            Guard::Lining => super::thermal::lining_guard(m, ctx, t, y, memo),
        }
    }
}

/// The quantities several guards at one state share, computed on first use.
#[derive(Default)]
pub(super) struct Memo {
    rider: Option<Option<RiderOut>>,
    dynamics: Option<Dynamics>,
}

impl Memo {
    pub fn rider(&mut self, m: &Model, ctx: &Ctx, t: f64, y: &State) -> Option<RiderOut> {
        *self.rider.get_or_insert_with(|| m.rider(ctx, t, y))
    }

    pub fn dynamics(&mut self, m: &Model, ctx: &Ctx, t: f64, y: &State) -> Dynamics {
        if let Some(d) = self.dynamics {
            return d;
        }
        let r = self.rider(m, ctx, t, y);
        let d = m.dynamics_with(ctx, t, y, r.as_ref());
        self.dynamics = Some(d);
        d
    }
}

/// What a located guard crossing (or a violated condition after a change of context) does.
#[derive(Debug, Clone, PartialEq)]
pub(super) struct Transition {
    /// The context after it.
    pub ctx: Ctx,
    /// The state after it (speeds equalised at lock-up, say).
    pub y: State,
    /// The event to report, with its sentence.
    pub event: Option<(EventKind, String)>,
    /// Whether the run ends here.
    pub stop: Option<StopReason>,
}

/// Longest chain of transitions settled at one instant; more is a model that cannot decide.
pub(super) const MAX_SETTLE: usize = 16;

impl Model<'_> {
    /// A guard is positive while its context holds; its crossing to ≤ 0 is the transition.
    pub fn guard(&self, ctx: &Ctx, guard: Guard, t: f64, y: &State) -> f64 {
        guard.value(self, ctx, t, y, &mut Memo::default())
    }

    /// Every guard's value at one state, the shared quantities computed once (inactive guards
    /// are left at +∞).
    pub fn guards(&self, ctx: &Ctx, t: f64, y: &State, out: &mut GuardValues) {
        let mut memo = Memo::default();
        for (v, guard) in out.iter_mut().zip(PRECEDENCE) {
            *v = if guard.active(self, ctx) {
                guard.value(self, ctx, t, y, &mut memo)
            } else {
                f64::INFINITY
            };
        }
    }

    /// A bound on how fast the guards that read only the shaft speeds change with them
    /// ([`Guard::reads_speeds_only`]): each changes by at most this times |Δω1| + |Δω2|. The
    /// shoes' guard reads the carrier's speed, the lock-up guard the slip, the stop guard the
    /// lower speed, the motor's the input speed (slopes of 1), and the downshift guard the
    /// one-way clutch's overrun ω2/n2 − ω1/n1.
    pub fn speed_guard_slope(&self) -> f64 {
        let g = &self.sys.gearbox;
        1.0_f64.max(1.0 / g.first_ratio).max(1.0 / g.second_ratio)
    }

    /// The upshift guard's value, the one-way clutch's torque λ = I2·α2 − τ_c + T_out/n2 in
    /// first gear ([`crate::physics::Gearbox::first_gear`]), from the right-hand side `f` at the
    /// state alone: α2 itself, τ_c as the slip heat's rate over the slip (θ̇ = ω gives the
    /// speeds), T_out/n2 as the load's and the brake's work rates over ω2. So a step's inside
    /// stages, whose derivatives are kept, are read for it at no evaluation. Not finite where
    /// the slip or ω2 is nil.
    pub fn upshift_from_rates(&self, f: &State) -> f64 {
        let (w1, w2) = (f[st::THETA1], f[st::THETA2]);
        let tau_c = f[st::CLUTCH_HEAT] / (w1 - w2);
        let load = (f[st::LOAD_WORK] + f[st::BRAKE_WORK]) / w2;
        self.sys.gearbox.driven_inertia * f[st::OMEGA2] - tau_c + load
    }

    /// The values at a step's cut of the guards read there again (the others left at +∞),
    /// the rider and the dynamics evaluated once: the rider's, whose sub-states every
    /// transition re-derives from the command's value ([`Model::derive_rider`]), so a crossing
    /// of one missed inside a step would be taken there without its event, the trace miss,
    /// and the guards that read the dynamics (the upshift, the break-away, the unhold), which
    /// would fire at the cut, late.
    pub fn cut_guards(&self, ctx: &Ctx, t: f64, y: &State, out: &mut GuardValues) {
        let mut memo = Memo::default();
        for (v, guard) in out.iter_mut().zip(PRECEDENCE) {
            let read = matches!(
                guard,
                Guard::Rider(_)
                    | Guard::Drivetrain(
                        DrivetrainGuard::Upshift
                            | DrivetrainGuard::BreakAway
                            | DrivetrainGuard::Unhold
                    )
            );
            *v = if read && guard.active(self, ctx) {
                guard.value(self, ctx, t, y, &mut memo)
            } else {
                f64::INFINITY
            };
        }
    }

    /// What the located crossing of `guard` at state `y` in context `before` does.
    pub fn transition(&self, before: Ctx, t: f64, y: State, guard: Guard) -> Transition {
        let mut out = Transition {
            ctx: before,
            y,
            event: None,
            stop: None,
        };
        match guard {
            Guard::Drivetrain(g) => g.fire(self, &mut out, t),
            Guard::Motor(g) => g.fire(&mut out),
            Guard::Rider(g) => g.fire(self, &mut out),
            Guard::Lining => super::thermal::fire_lining(self, &mut out),
        }
        out
    }

    /// After a change of context (start, breakpoint, event): the rider's sub-states from the
    /// new values, then the first guard, in [`PRECEDENCE`] order, that is already due: at or
    /// past zero and below zero an instant later along the flow ([`DUE_HORIZON_S`]). A guard at
    /// zero that rises or stays (the one that just fired, typically) is not due; one pushed
    /// below zero by a jump (a torque step at a breakpoint, speeds equalised at lock-up) or
    /// sitting at zero and falling (a second guard crossing at the same instant as the one
    /// that fired) is.
    ///
    /// `fired` is the guard whose transition just happened, if any; `spent` are guards not
    /// asked again at this instant: the mirrors of those that fired ([`Guard::mirror`]) and
    /// those that fired without changing anything.
    pub fn settle(
        &self,
        ctx: &mut Ctx,
        t: f64,
        y: &State,
        fired: Option<Guard>,
        spent: &[Guard],
    ) -> Option<Guard> {
        self.derive_rider(ctx, t, y, fired);
        let mut now = Memo::default();
        let mut ahead = None;
        for guard in PRECEDENCE {
            if spent.contains(&guard) || !guard.active(self, ctx) {
                continue;
            }
            if guard.value(self, ctx, t, y, &mut now) > 0.0 {
                continue;
            }
            let (ta, ya, memo) = ahead.get_or_insert_with(|| {
                let f = self.rhs(ctx, t, y);
                let ya: State = std::array::from_fn(|i| y[i] + DUE_HORIZON_S * f[i]);
                (t + DUE_HORIZON_S, ya, Memo::default())
            });
            if guard.value(self, ctx, *ta, ya, memo) < 0.0 {
                return Some(guard);
            }
        }
        None
    }
}

/// How far ahead a guard at or past zero is looked at to tell whether it is due, s: far enough
/// that its change outweighs rounding, near enough to be the same instant for every event
/// (events are located to 1e-12 s; the fastest the scenes have take milliseconds).
pub(super) const DUE_HORIZON_S: f64 = 1e-7;
