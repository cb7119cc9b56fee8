//! The gearbox and the centrifugal clutch as a subsystem of the mode machine (physics.md §3):
//! the shoes on or off the drum, the gear mode and its frozen slip direction, and the guards
//! whose crossings are shoe contact and release, upshift, lock-up, break-away, downshift, and a
//! vehicle's stop and start.

use super::EventKind;
use super::guards::{Memo, Transition};
use super::model::{Ctx, Mode, Model, sign};
use super::state::{self as st, State};
use crate::units::{m_s_to_km_h, rad_s_to_rpm};

/// How far below the release speed the shoes leave the drum, as a share of it (0.2 mrpm at
/// the source's 2025 rpm). At the release speed itself the clutch carries no torque, so a
/// coasting input with the motor off approaches that speed for ever: an equilibrium on the
/// guard, which rounding (or the integrator's error) would otherwise cross at a time of its
/// choosing, seconds early. Below the release speed the shoes carry no torque either way.
pub const RELEASE_BAND: f64 = 1e-7;

/// How close above their release speed (a share of it) the shoes on the drum press with so
/// little that a slip reversing there, whose torque speeds up the carrier's shaft, leaves what
/// follows unresolved ([`Model::reverses_at_release`]).
pub const RELEASE_UNRESOLVED: f64 = 1e-4;

/// Speeds that differ by less than this share of the larger are the same (a located lock-up or
/// downshift equalises them; more would lose energy).
const SPEED_MATCH: f64 = 1e-9;

impl Model<'_> {
    /// Whether a slip that has just reversed into `ctx`'s direction at `y` does so unresolved.
    /// An input that coasts with the motor off, the shoes on the drum, nears their release
    /// speed exponentially and for ever (their torque vanishes there), and at a reversal
    /// whose torque speeds up the carrier's shaft (the drum overrunning the input in A, the
    /// input the driven shaft in B), the shoes' pressure grows back from what was left of that
    /// approach, exponentially again. At a gap of [`RELEASE_UNRESOLVED`] of the release speed
    /// the time it grows back in is resolved only to the events' 1e-6 s (a relative error of
    /// 5e-10 in the speed is 5e-6 of the gap; at 5 /s, 1e-6 s), and closer the gap falls to the
    /// integrator's error and to the speed's rounding: whether the shoes pull the carrier's
    /// shaft back up, and when, may then be set by rounding and the tolerance, not by the
    /// model, which has no drag on the shafts to decide it. WMTC part 1 in A on a 5.4° descent locks up at 93.3 s in its 1e-12 reference
    /// and never at the default tolerance, where the speed had come within the release band.
    pub(super) fn reverses_at_release(&self, ctx: &Ctx, y: &State) -> bool {
        let Mode::Shift(s) = ctx.mode else {
            return false;
        };
        let speeds_up_the_carrier = match self.sys.config {
            crate::physics::Configuration::A => s < 0.0,
            crate::physics::Configuration::B => s > 0.0,
        };
        let release = self.sys.clutch.release_speed();
        ctx.on_drum
            && speeds_up_the_carrier
            && self.carrier_speed(y) <= release * (1.0 + RELEASE_UNRESOLVED)
    }
}

/// The drivetrain's guards.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum DrivetrainGuard {
    /// The carrier speed crosses the contact speed (up) or the release speed (down).
    Shoe,
    /// The one-way clutch's torque λ reaches 0 in first gear.
    Upshift,
    /// The slip closes in a shift.
    LockUp,
    /// The one-way clutch's overrun returns to 0 in a shift.
    Downshift,
    /// The torque a stuck clutch must carry reaches its static capacity.
    BreakAway,
    /// A speed reaches 0.
    Stop,
    /// The torque on a held input shaft turns forward.
    Unhold,
    /// At rest: the first-gear acceleration turns forward (a vehicle's start is an event).
    Start,
    /// A vehicle at rest: the grade and the drive overcome its brake and rolling resistance
    /// backwards (their static capacity), and it rolls back.
    RollBack,
}

impl DrivetrainGuard {
    pub fn name(self) -> &'static str {
        match self {
            DrivetrainGuard::Shoe => "shoe",
            DrivetrainGuard::Upshift => "upshift",
            DrivetrainGuard::LockUp => "lock_up",
            DrivetrainGuard::Downshift => "downshift",
            DrivetrainGuard::BreakAway => "break_away",
            DrivetrainGuard::Stop => "stop",
            DrivetrainGuard::Unhold => "unhold",
            DrivetrainGuard::Start => "start",
            DrivetrainGuard::RollBack => "roll_back",
        }
    }

    pub fn active(self, m: &Model, ctx: &Ctx) -> bool {
        match self {
            DrivetrainGuard::Shoe => true,
            // Rolling back, the vehicle stays in first gear.
            DrivetrainGuard::Upshift => ctx.mode == Mode::First && !ctx.backward,
            DrivetrainGuard::LockUp | DrivetrainGuard::Downshift => {
                matches!(ctx.mode, Mode::Shift(_))
            }
            DrivetrainGuard::BreakAway => ctx.mode == Mode::Second,
            DrivetrainGuard::Stop => ctx.mode != Mode::Rest,
            DrivetrainGuard::Unhold => ctx.mode == Mode::Held,
            DrivetrainGuard::Start => ctx.mode == Mode::Rest,
            DrivetrainGuard::RollBack => ctx.mode == Mode::Rest && m.scooter().is_some(),
        }
    }

    pub fn value(self, m: &Model, ctx: &Ctx, t: f64, y: &State, memo: &mut Memo) -> f64 {
        let (w1, w2) = (y[st::OMEGA1], y[st::OMEGA2]);
        match self {
            DrivetrainGuard::Shoe => {
                let clutch = &m.sys.clutch;
                let w_s = m.carrier_speed(y);
                if ctx.on_drum {
                    w_s - clutch.release_speed() * (1.0 - RELEASE_BAND)
                } else {
                    clutch.contact_speed() - w_s
                }
            }
            DrivetrainGuard::Upshift => memo.dynamics(m, ctx, t, y).lambda,
            DrivetrainGuard::LockUp => match ctx.mode {
                Mode::Shift(s) => s * (w1 - w2),
                _ => f64::INFINITY,
            },
            DrivetrainGuard::Downshift => m.sys.gearbox.overrun(w1, w2),
            // Read in second gear: the clutch holds while T_s − |τ_req| is positive.
            DrivetrainGuard::BreakAway => m.dynamics_guard(ctx, y, &memo.dynamics(m, ctx, t, y)),
            DrivetrainGuard::Stop => match ctx.mode {
                Mode::Shift(_) => w1.min(w2),
                Mode::Held => w2,
                _ if ctx.backward => -w1,
                _ => w1,
            },
            // Held while the net torque on shaft 1, T_in − τ_c, would turn it backwards.
            DrivetrainGuard::Unhold => m.dynamics_guard(ctx, y, &memo.dynamics(m, ctx, t, y)),
            // At rest while the first-gear acceleration would be backwards, with the road load
            // and the brake against a forward start.
            DrivetrainGuard::Start => {
                let first = Ctx {
                    mode: Mode::First,
                    backward: false,
                    ..*ctx
                };
                -m.dynamics(&first, t, y).alpha1
            }
            // Held while the first-gear acceleration, with the rolling resistance and the brake
            // at their full static capacity against a backward start, is not backwards. The
            // rider's command is the one the rider gives rolling back: its feedforward's road
            // load turns round with the rolling resistance, which can flip the pedal or the
            // saturation. Read with the command from before, a roll-back that this command
            // would not sustain was started and stopped again at once, closer and closer to
            // one instant (a 35° grade under a 11 kg·m² motor, WMTC part 1: random overrides).
            DrivetrainGuard::RollBack => {
                let mut back = Ctx {
                    mode: Mode::First,
                    backward: true,
                    ..*ctx
                };
                m.derive_rider(&mut back, t, y, None);
                m.dynamics(&back, t, y).alpha1
            }
        }
    }

    pub fn fire(self, m: &Model, out: &mut Transition, t: f64) {
        let (w1, w2) = (out.y[st::OMEGA1], out.y[st::OMEGA2]);
        match self {
            DrivetrainGuard::Shoe => shoe(m, out),
            DrivetrainGuard::Upshift => upshift(m, out, t),
            DrivetrainGuard::LockUp if (w1 - w2).abs() > SPEED_MATCH * w1.abs().max(w2.abs()) => {
                // A lock-up due with the shafts apart: the slip turned round unseen (from rest,
                // say). It slips the other way, without an event and without throwing away
                // the shafts' energy by equalising speeds that differ.
                out.ctx.mode = Mode::Shift(sign(w1 - w2));
            }
            DrivetrainGuard::LockUp => lock_up(m, out, t),
            DrivetrainGuard::Downshift => downshift(m, out, t),
            DrivetrainGuard::BreakAway => break_away(m, out, t),
            DrivetrainGuard::Unhold => out.ctx.mode = Mode::Shift(-1.0),
            DrivetrainGuard::Stop => stop(m, out, t),
            DrivetrainGuard::RollBack => {
                out.ctx.mode = Mode::First;
                out.ctx.backward = true;
                out.event = Some((
                    EventKind::RollBack,
                    "the grade overcomes the brake and the rolling resistance: the vehicle rolls back"
                        .into(),
                ));
            }
            DrivetrainGuard::Start => {
                out.ctx.mode = Mode::First;
                out.ctx.backward = false;
                if m.cycle().is_some() {
                    out.event = Some((
                        EventKind::VehicleStart,
                        "the drive overcomes the road load: the vehicle starts".into(),
                    ));
                }
            }
        }
    }
}

/// The shoes touch the drum or leave it.
fn shoe(m: &Model, out: &mut Transition) {
    let clutch = &m.sys.clutch;
    out.ctx.on_drum = !out.ctx.on_drum;
    out.event = Some(if out.ctx.on_drum {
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
    });
}

/// The one-way clutch releases: the centrifugal clutch slips.
fn upshift(m: &Model, out: &mut Transition, t: f64) {
    let (before, y) = (out.ctx, out.y);
    // The slip is forward in first gear (ω2 = r21·ω1 < ω1), except from rest, where it takes
    // the sign the free shafts' accelerations give it (a vehicle that gravity pulls downhill
    // faster than its motor turns slips backwards).
    let slip = y[st::OMEGA1] - y[st::OMEGA2];
    let s = if slip != 0.0 {
        sign(slip)
    } else {
        let free = Ctx {
            mode: Mode::Shift(1.0),
            ..before
        };
        let d = m.dynamics(&free, t, &y);
        sign(d.alpha1 - d.alpha2)
    };
    out.ctx.mode = Mode::Shift(s);
    out.event = Some((
        EventKind::UpshiftStart,
        "one-way clutch torque λ reaches 0: it releases".into(),
    ));
}

/// The slip closes: the shafts share their momentum, and the clutch sticks if it can hold.
fn lock_up(m: &Model, out: &mut Transition, t: f64) {
    let (before, g) = (out.ctx, m.sys.gearbox);
    let (w1, w2) = (out.y[st::OMEGA1], out.y[st::OMEGA2]);
    let w = (g.input_inertia * w1 + g.driven_inertia * w2) / (g.input_inertia + g.driven_inertia);
    out.y[st::OMEGA1] = w;
    out.y[st::OMEGA2] = w;
    let stuck = Ctx {
        mode: Mode::Second,
        ..before
    };
    let d = m.dynamics(&stuck, t, &out.y);
    let cap = m.static_capacity(&before, &out.y, sign(d.tau_req));
    if d.tau_req.abs() < cap {
        out.ctx = stuck;
        out.event = Some((
            EventKind::LockUp,
            format!(
                "slip closes; |τ_req| = {:.2} N·m < T_s = {:.2} N·m",
                d.tau_req.abs(),
                cap
            ),
        ));
    } else {
        // The clutch cannot hold: the slip reverses without sticking.
        out.ctx.mode = Mode::Shift(sign(d.tau_req));
    }
}

/// The overrun closes: the one-way clutch locks if its torque is not negative.
fn downshift(m: &Model, out: &mut Transition, t: f64) {
    let (before, y, g) = (out.ctx, out.y, m.sys.gearbox);
    let (w1, w2) = (y[st::OMEGA1], y[st::OMEGA2]);
    let r21 = g.r21();
    let w = (g.input_inertia * w1 + r21 * g.driven_inertia * w2)
        / (g.input_inertia + r21 * r21 * g.driven_inertia);
    let mut locked_y = y;
    locked_y[st::OMEGA1] = w;
    locked_y[st::OMEGA2] = r21 * w;
    let locked = Ctx {
        mode: Mode::First,
        ..before
    };
    if m.dynamics(&locked, t, &locked_y).lambda >= 0.0 {
        out.y = locked_y;
        out.ctx = locked;
        out.event = Some((
            EventKind::Downshift,
            "overrun returns to 0: the one-way clutch locks".into(),
        ));
    }
}

/// The torque asked of the locked clutch reaches its static capacity: it slips.
fn break_away(m: &Model, out: &mut Transition, t: f64) {
    let (before, y) = (out.ctx, out.y);
    let d = m.dynamics(&before, t, &y);
    let cap = m.static_capacity(&before, &y, sign(d.tau_req));
    out.ctx.mode = Mode::Shift(sign(d.tau_req));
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
    out.event = Some((EventKind::BreakAway, detail));
}

/// A shaft reaches zero speed: the input is held, or the vehicle stops.
fn stop(m: &Model, out: &mut Transition, t: f64) {
    let before = out.ctx;
    if let Mode::Shift(_) = before.mode
        && out.y[st::OMEGA2] > 0.0
    {
        // The input stops while the driven shaft still turns: hold it at rest.
        out.y[st::OMEGA1] = 0.0;
        out.ctx.mode = Mode::Held;
        return;
    }
    out.y[st::OMEGA1] = 0.0;
    out.y[st::OMEGA2] = 0.0;
    out.ctx.mode = Mode::Rest;
    out.ctx.backward = false;
    let how = if before.backward {
        "stops rolling back"
    } else {
        "stops"
    };
    if let Some(c) = m.cycle() {
        // The rider's integral starts afresh at every stop.
        out.y[st::ERROR_INTEGRAL] = 0.0;
        out.ctx.rider.set_hold(c.stopped(t));
        out.event = Some((
            EventKind::VehicleStop,
            format!(
                "the vehicle {how} (trace {:.1} km/h)",
                m_s_to_km_h(c.trace.speed(t))
            ),
        ));
    } else if before.backward {
        out.event = Some((EventKind::VehicleStop, format!("the vehicle {how}")));
    }
}
