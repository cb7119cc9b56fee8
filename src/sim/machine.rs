//! The mode machine of physics.md §3: the frozen discrete context of a smooth stretch, the
//! right-hand side in that context, the guard functions whose zero crossings are the events, and
//! what each located crossing changes.
//!
//! Everything here is a pure function of (context, state): the step loop in [`super`] owns time,
//! the integrator and the sink.

use super::integrator::State;
use super::{EventKind, StopReason, System};
use crate::physics::{Drive, Friction};
use crate::units::rad_s_to_rpm;

/// Gearbox mode with its frozen slip direction.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) enum Mode {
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

impl Mode {
    /// The slip direction the clutch acts in: frozen in a shift, forward in first gear, the
    /// direction of the required torque when stuck or at rest.
    pub(super) fn slip_direction(self, tau_req: f64) -> f64 {
        match self {
            Mode::Shift(s) => s,
            Mode::Held => -1.0,
            Mode::First => 1.0,
            Mode::Rest | Mode::Second => sign(tau_req),
        }
    }
}

/// The frozen discrete context of a smooth stretch.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Ctx {
    pub mode: Mode,
    pub on_drum: bool,
    pub phase: usize,
    pub motor_segment: usize,
}

/// A condition of the context; positive while the context holds, its crossing to ≤ 0 is the
/// transition.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Guard {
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

pub(super) const ALL_GUARDS: [Guard; 10] = [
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
pub(super) struct Dynamics {
    pub t_in: f64,
    pub t_out: f64,
    pub tau_c: f64,
    pub alpha1: f64,
    pub alpha2: f64,
    pub lambda: f64,
    pub tau_req: f64,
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

/// The physical system seen by the mode machine.
pub(super) struct Model<'a> {
    pub sys: &'a System,
}

impl Model<'_> {
    pub fn initial_ctx(&self) -> Ctx {
        let motor_segment = match &self.sys.drive {
            Drive::Scooter(s) => s.motor.segment(0.0),
            Drive::Phases(_) => 0,
        };
        Ctx {
            mode: Mode::Rest,
            on_drum: false,
            phase: 0,
            motor_segment,
        }
    }

    pub fn carrier_speed(&self, y: &State) -> f64 {
        self.sys.config.carrier_speed(y[1], y[3])
    }

    pub fn torques(&self, ctx: &Ctx, y: &State) -> (f64, f64) {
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

    /// Static capacity T_s for a torque in `direction`, zero with the shoes off the drum.
    pub fn static_capacity(&self, ctx: &Ctx, y: &State, direction: f64) -> f64 {
        if ctx.on_drum {
            let action = self.sys.config.shoe_action(direction);
            self.sys
                .clutch
                .contact_torque(self.carrier_speed(y), Friction::Static, action)
        } else {
            0.0
        }
    }

    pub fn dynamics(&self, ctx: &Ctx, y: &State) -> Dynamics {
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

    pub fn rhs(&self, ctx: &Ctx, y: &State) -> State {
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

    pub fn guard_active(&self, ctx: &Ctx, guard: Guard) -> bool {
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
    pub fn guard(&self, ctx: &Ctx, guard: Guard, y: &State) -> f64 {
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

    /// What the located crossing of `guard` at state `y` in context `before` does.
    pub fn transition(&self, before: Ctx, y: State, guard: Guard) -> Transition {
        let g = self.sys.gearbox;
        let clutch = &self.sys.clutch;
        let mut out = Transition {
            ctx: before,
            y,
            event: None,
            stop: None,
        };
        match guard {
            Guard::MotorUp => out.ctx.motor_segment += 1,
            Guard::MotorDown => out.ctx.motor_segment -= 1,
            Guard::MotorTop => {
                out.event = Some((
                    EventKind::OperatingLimit,
                    "the input speed passes the top of the motor map".into(),
                ));
                out.stop = Some(StopReason::OperatingRange);
            }
            Guard::Shoe => {
                out.ctx.on_drum = !before.on_drum;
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
            Guard::Upshift => {
                out.ctx.mode = Mode::Shift(1.0);
                out.event = Some((
                    EventKind::UpshiftStart,
                    "one-way clutch torque λ reaches 0: it releases".into(),
                ));
            }
            Guard::LockUp => {
                let w = (g.input_inertia * y[1] + g.driven_inertia * y[3])
                    / (g.input_inertia + g.driven_inertia);
                out.y[1] = w;
                out.y[3] = w;
                let stuck = Ctx {
                    mode: Mode::Second,
                    ..before
                };
                let d = self.dynamics(&stuck, &out.y);
                let cap = self.static_capacity(&before, &out.y, sign(d.tau_req));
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
            Guard::Downshift => {
                let r21 = g.r21();
                let w1 = (g.input_inertia * y[1] + r21 * g.driven_inertia * y[3])
                    / (g.input_inertia + r21 * r21 * g.driven_inertia);
                let mut locked_y = y;
                locked_y[1] = w1;
                locked_y[3] = r21 * w1;
                let locked = Ctx {
                    mode: Mode::First,
                    ..before
                };
                if self.dynamics(&locked, &locked_y).lambda >= 0.0 {
                    out.y = locked_y;
                    out.ctx = locked;
                    out.event = Some((
                        EventKind::Downshift,
                        "overrun returns to 0: the one-way clutch locks".into(),
                    ));
                }
            }
            Guard::BreakAway => {
                let d = self.dynamics(&before, &y);
                let cap = self.static_capacity(&before, &y, sign(d.tau_req));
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
            Guard::Unhold => out.ctx.mode = Mode::Shift(-1.0),
            Guard::Stop => match before.mode {
                Mode::Shift(_) if y[3] > 0.0 => {
                    // The input stops while the driven shaft still turns: hold it at rest.
                    out.y[1] = 0.0;
                    out.ctx.mode = Mode::Held;
                }
                _ => {
                    out.y[1] = 0.0;
                    out.y[3] = 0.0;
                    out.ctx.mode = Mode::Rest;
                }
            },
        }
        out
    }

    /// After a change of context (start, load step, event): the silent start from rest, and the
    /// one torque-dependent condition of the new mode that is already violated, if any (its
    /// transition fires at once).
    pub fn settle(&self, ctx: &mut Ctx, y: &State) -> Option<Guard> {
        match ctx.mode {
            Mode::Rest => {
                let first = Ctx {
                    mode: Mode::First,
                    ..*ctx
                };
                if self.dynamics(&first, y).alpha1 > 0.0 {
                    *ctx = first;
                    return self.settle(ctx, y);
                }
                None
            }
            Mode::First => (self.dynamics(ctx, y).lambda < 0.0).then_some(Guard::Upshift),
            Mode::Second => {
                (self.guard(ctx, Guard::BreakAway, y) < 0.0).then_some(Guard::BreakAway)
            }
            Mode::Held => (self.guard(ctx, Guard::Unhold, y) < 0.0).then_some(Guard::Unhold),
            Mode::Shift(_) => None,
        }
    }
}

pub(super) fn sign(x: f64) -> f64 {
    if x < 0.0 { -1.0 } else { 1.0 }
}
