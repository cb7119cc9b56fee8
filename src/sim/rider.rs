//! The rider of a drive cycle (`physics::cycle`) as a subsystem of the mode machine: the
//! command at an instant, the rider's part of the context, its guards (pedal, saturation,
//! feedforward sign, the anti-windup's branches, trace miss) and what their crossings change,
//! and the context at the trace's breakpoints.

use super::EventKind;
use super::guards::{Guard, Memo, Transition};
use super::model::{Ctx, Mode, Model};
use super::state::{self as st, State};
use crate::units::m_s_to_km_h;

/// The output speed below which the rider's reading of the current ratio fades to n1, rad/s
/// (0.1 rad/s at the output: 2.4 cm/s at the wheel).
pub(super) const RATIO_REGULARISATION_RAD_S: f64 = 0.1;

/// The rider's frozen sub-states: which pedal, whether the command saturates, which side of
/// zero the feedforward is on, whether the vehicle is off the trace, and the hold at a stop.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub(super) struct RiderCtx {
    /// The piece of the trace's continuous acceleration at t + t_preview.
    pub preview_segment: usize,
    /// Braking (u < 0) rather than on the throttle.
    pub braking: bool,
    /// +1 when u saturates at 1, −1 at −1, 0 when free.
    pub saturated: i8,
    /// The feedforward asks for a forward force (throttle side).
    pub ff_drive: bool,
    /// |v − v_trace| exceeds the tolerance.
    pub missing: bool,
    /// At a stop with the trace ahead at rest: the brake is held, the integral frozen.
    pub hold: bool,
    /// While saturated at side s: the feedforward alone is past the limit (s·u_ff > 1), and
    /// the anti-windup pulls back only the feedback's share (`Model::integral_rate`).
    pub ff_beyond: bool,
    /// While saturated with the feedforward past the limit: the feedback pushes further past
    /// it (s·(u_unsat − u_ff) > 0), so its share is pulled back.
    pub feedback_out: bool,
}

impl RiderCtx {
    /// Holds the brake at a stop (or lets go of it): full brake, no saturation to track.
    pub(super) fn set_hold(&mut self, hold: bool) {
        self.hold = hold;
        if hold {
            self.braking = true;
            self.saturated = 0;
            (self.ff_beyond, self.feedback_out) = (false, false);
        }
    }
}

/// What the rider does at an instant (see `physics::cycle`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct RiderOut {
    /// v_trace(t), m/s.
    pub trace_speed: f64,
    /// v, m/s.
    pub speed: f64,
    /// e = v_trace − v, m/s.
    pub error: f64,
    /// The feedforward force at the wheel, N.
    pub ff_force: f64,
    /// The feedforward's share of the command, u_ff (beyond ±1 where the motor or the brake
    /// cannot deliver the force).
    pub feedforward: f64,
    /// The command before saturation.
    pub unsaturated: f64,
    /// The command in [−1, 1].
    pub command: f64,
    /// The road load at the output shaft, N·m.
    pub road_torque: f64,
    /// Which way the road load acts against: the context's direction of motion.
    pub backward: bool,
    /// The motor's full-pedal torque, N·m, when the feedforward needed it.
    pub motor_torque: Option<f64>,
}

impl RiderOut {
    /// What the rider's guards read of it.
    pub fn reading(&self) -> Reading {
        Reading {
            unsaturated: self.unsaturated,
            ff_force: self.ff_force,
            feedforward: self.feedforward,
            error: self.error,
        }
    }
}

/// What the rider's guards read of its command at a state ([`RiderGuard::of`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Reading {
    /// The command before saturation.
    pub unsaturated: f64,
    /// The feedforward force at the wheel, N.
    pub ff_force: f64,
    /// The feedforward's share of the command, u_ff.
    pub feedforward: f64,
    /// e = v_trace − v, m/s.
    pub error: f64,
}

impl Reading {
    /// Four corners of the box of `readings`' commands u, feedforward forces F and
    /// feedforward shares u_ff (the error at NaN: the guards on the command do not read it),
    /// chosen so that each guard's least value over the box is at one of them: every guard
    /// reads u, F or u_ff alone, monotone in it, or u − u_ff (the windup's feedback), whose
    /// extremes are at (u_lo, u_ff hi) and (u_hi, u_ff lo). Among the four, each of u, F and
    /// u_ff takes both its extremes, and those two pairs are there. Nothing but NaN where
    /// there are no readings.
    pub fn corners<'a>(readings: impl Iterator<Item = &'a Reading>) -> [Reading; 4] {
        let nan = (f64::NAN, f64::NAN);
        let (mut u, mut ff, mut uff) = (nan, nan, nan);
        for r in readings {
            u = (r.unsaturated.min(u.0), r.unsaturated.max(u.1));
            ff = (r.ff_force.min(ff.0), r.ff_force.max(ff.1));
            uff = (r.feedforward.min(uff.0), r.feedforward.max(uff.1));
        }
        [
            (u.0, ff.0, uff.1),
            (u.0, ff.1, uff.0),
            (u.1, ff.0, uff.0),
            (u.1, ff.1, uff.1),
        ]
        .map(|(unsaturated, ff_force, feedforward)| Reading {
            unsaturated,
            ff_force,
            feedforward,
            error: f64::NAN,
        })
    }
}

/// The rider's guards.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum RiderGuard {
    /// The rider's command crosses zero (throttle ↔ brake).
    Pedal,
    /// The command reaches +1 (free → saturated).
    SaturateHigh,
    /// The command reaches −1.
    SaturateLow,
    /// The command returns inside (−1, 1).
    Unsaturate,
    /// The feedforward force crosses zero.
    Feedforward,
    /// Saturated at side s: the feedforward's share crosses the limit (s·u_ff = 1), where the
    /// anti-windup's rate changes branch (`Model::integral_rate`).
    WindupFeedforward,
    /// Saturated with the feedforward past the limit: the feedback's share crosses zero
    /// (s·(u_unsat − u_ff) = 0), where the anti-windup starts or stops pulling it back.
    WindupFeedback,
    /// |v − v_trace| crosses the tolerance.
    Miss,
}

impl RiderGuard {
    pub fn name(self) -> &'static str {
        match self {
            RiderGuard::Pedal => "pedal",
            RiderGuard::SaturateHigh => "saturate_high",
            RiderGuard::SaturateLow => "saturate_low",
            RiderGuard::Unsaturate => "unsaturate",
            RiderGuard::Feedforward => "feedforward",
            RiderGuard::WindupFeedforward => "windup_feedforward",
            RiderGuard::WindupFeedback => "windup_feedback",
            RiderGuard::Miss => "trace_miss",
        }
    }

    pub fn active(self, m: &Model, ctx: &Ctx) -> bool {
        let cycle = m.cycle().is_some();
        let riding = cycle && !ctx.rider.hold;
        match self {
            RiderGuard::Pedal | RiderGuard::Feedforward => riding,
            RiderGuard::SaturateHigh | RiderGuard::SaturateLow => {
                riding && ctx.rider.saturated == 0
            }
            RiderGuard::Unsaturate => riding && ctx.rider.saturated != 0,
            RiderGuard::WindupFeedforward => riding && ctx.rider.saturated != 0 && m.winds_up(),
            RiderGuard::WindupFeedback => {
                riding && ctx.rider.saturated != 0 && ctx.rider.ff_beyond && m.winds_up()
            }
            RiderGuard::Miss => cycle,
        }
    }

    pub fn value(self, m: &Model, ctx: &Ctx, t: f64, y: &State, memo: &mut Memo) -> f64 {
        match memo.rider(m, ctx, t, y) {
            Some(r) => self.of(m, ctx, &r.reading()),
            None => f64::INFINITY,
        }
    }

    /// The guard's value from what the rider's guards read at a state (`r`): a step's inside
    /// stages are read for it from the readings their evaluations computed
    /// (`Run::stage_dips`).
    #[inline]
    pub fn of(self, m: &Model, ctx: &Ctx, r: &Reading) -> f64 {
        let u = r.unsaturated;
        match self {
            RiderGuard::Pedal if ctx.rider.braking => -u,
            RiderGuard::Pedal => u,
            RiderGuard::SaturateHigh => 1.0 - u,
            RiderGuard::SaturateLow => u + 1.0,
            RiderGuard::Unsaturate => f64::from(ctx.rider.saturated) * u - 1.0,
            RiderGuard::Feedforward if ctx.rider.ff_drive => r.ff_force,
            RiderGuard::Feedforward => -r.ff_force,
            RiderGuard::WindupFeedforward => {
                let past = f64::from(ctx.rider.saturated) * r.feedforward - 1.0;
                if ctx.rider.ff_beyond { past } else { -past }
            }
            RiderGuard::WindupFeedback => {
                let out = f64::from(ctx.rider.saturated) * (u - r.feedforward);
                if ctx.rider.feedback_out { out } else { -out }
            }
            RiderGuard::Miss => Self::miss(m, ctx, r.error.abs()),
        }
    }

    /// The trace miss's value at a speed error of magnitude `e`, m/s: it reads nothing else,
    /// so a step's stages, whose derivatives carry e², are read for it (`Run::stage_dips`).
    pub fn miss(m: &Model, ctx: &Ctx, e: f64) -> f64 {
        let tol = m.cycle().map_or(f64::INFINITY, |c| c.trace_tolerance);
        if ctx.rider.missing { e - tol } else { tol - e }
    }

    pub fn fire(self, m: &Model, out: &mut Transition) {
        let before = out.ctx.rider;
        let rider = &mut out.ctx.rider;
        match self {
            RiderGuard::Pedal => rider.braking = !before.braking,
            RiderGuard::SaturateHigh => rider.saturated = 1,
            RiderGuard::SaturateLow => rider.saturated = -1,
            RiderGuard::Unsaturate => rider.saturated = 0,
            RiderGuard::Feedforward => rider.ff_drive = !before.ff_drive,
            RiderGuard::WindupFeedforward => rider.ff_beyond = !before.ff_beyond,
            RiderGuard::WindupFeedback => rider.feedback_out = !before.feedback_out,
            RiderGuard::Miss => {
                rider.missing = !before.missing;
                let tol = m.cycle().map_or(0.0, |c| m_s_to_km_h(c.trace_tolerance));
                out.event = Some(if rider.missing {
                    (
                        EventKind::TraceMissStart,
                        format!("the speed leaves the trace by more than {tol:.1} km/h"),
                    )
                } else {
                    (
                        EventKind::TraceMissEnd,
                        format!("the speed is back within {tol:.1} km/h of the trace"),
                    )
                });
            }
        }
    }
}

impl Model<'_> {
    /// The rider's command in context `ctx` at (t, y); `None` unless this is a cycle.
    pub fn rider(&self, ctx: &Ctx, t: f64, y: &State) -> Option<RiderOut> {
        let c = self.cycle()?;
        let g = &self.sys.gearbox;
        let s = &c.scooter;
        let r_r = s.rear_wheel_radius;
        let w_out = y[st::OMEGA2] / g.second_ratio;
        let speed = r_r * w_out;
        let trace_speed = c.trace.speed_on(ctx.phase, t);
        let error = trace_speed - speed;
        // The current ratio, read from the shafts, and the model's inertia referred to the
        // wheel at that ratio, (I1·n_eff² + I2·n2²)/r_r²: n1 in first gear, n2 in second,
        // between while shifting. It is (ω1 + n1·w0)/(ω_out + w0) clamped to [n2, n1], with
        // w0 = RATIO_REGULARISATION_RAD_S: exactly n1 at rest and in first gear, within 0.3 %
        // of ω1/ω_out above 1 km/h, and continuous where ω1/ω_out is not defined (a shift
        // that starts from rest, downhill), so the command does not jump there. While
        // shifting it is not clamped at n1: it reaches n1 exactly where the one-way clutch's
        // overrun returns to 0, the downshift guard cuts the step there, and a clamp would put
        // a kink in the right-hand side at the guard's root, which the stages past it would
        // read into the dense output before it (WMTC part 1 in B with no spring rate had a
        // downshift 0.1 ms early, with ω1 off by 8e-3 rpm inside its 0.64 s step). Nor, with
        // the clutch slipping forwards, at n2: it would reach n2 (n1 − n2)·w0 past the
        // lock-up's root, and the stages past the root would read that kink too; half of n2
        // keeps the feedforward's division away from zero there. Past those roots the
        // unclamped ratio is read only at the stages (and, by the overrun's rounding, where a
        // downshift declines to lock). Slipping backwards, the ratio sits at its clamp n2 for
        // most of the shift and leaves it (n1 − n2)·w0 of slip before the lock-up: a kink
        // inside the shift, at no guard, that is left.
        let w0 = RATIO_REGULARISATION_RAD_S;
        let (bottom, top) = match ctx.mode {
            Mode::Shift(s) if s > 0.0 => (0.5 * g.second_ratio, f64::INFINITY),
            Mode::Shift(_) => (g.second_ratio, f64::INFINITY),
            _ => (g.second_ratio, g.first_ratio),
        };
        let ratio = ((y[st::OMEGA1] + g.first_ratio * w0) / (w_out.max(0.0) + w0))
            .max(bottom)
            .min(top);
        let inertia = g.input_inertia * ratio * ratio + g.driven_inertia * g.second_ratio.powi(2);
        let slope = c
            .trace
            .acceleration_on(ctx.rider.preview_segment, t + c.rider.preview);
        let road_torque = c.load_torque(ctx.phase, t, w_out, ctx.backward);
        let ff_force = road_torque / r_r + inertia / (r_r * r_r) * slope;
        let ff_torque = ff_force * r_r;
        let mut motor_torque = None;
        let ff = if ctx.rider.ff_drive {
            let motor = s.motor.torque_on_segment(ctx.motor_segment, y[st::OMEGA1]);
            motor_torque = Some(motor);
            // A motor map that reaches zero torque cannot deliver the feedforward: the command
            // saturates instead of dividing by zero.
            ff_torque / (ratio * motor.max(1e-9))
        } else {
            ff_torque / c.rider.brake_max_torque
        };
        let unsaturated = ff + c.rider.kp * error + c.rider.ki * y[st::ERROR_INTEGRAL];
        let command = if ctx.rider.hold {
            -1.0
        } else {
            match ctx.rider.saturated {
                1 => 1.0,
                -1 => -1.0,
                _ => unsaturated,
            }
        };
        Some(RiderOut {
            trace_speed,
            speed,
            error,
            ff_force,
            feedforward: ff,
            unsaturated,
            command,
            road_torque,
            backward: ctx.backward,
            motor_torque,
        })
    }

    /// A context at a breakpoint: the next torque phase, or on a cycle the trace segments at
    /// t and t + t_preview, and the hold at a stop.
    pub fn at_breakpoint(&self, ctx: &mut Ctx, t: f64) {
        match self.cycle() {
            Some(c) => {
                // Look up just past the breakpoint, so that rounding (a knot minus the preview
                // plus the preview landing an ulp short of the knot) never picks the piece that
                // ends here.
                let at = t + 1e-9 * t.abs().max(1.0);
                ctx.phase = c.trace.segment(at);
                ctx.rider.preview_segment = c.trace.acceleration_piece(at + c.rider.preview);
                ctx.rider.set_hold(c.stopped(at));
            }
            None => ctx.phase += 1,
        }
    }

    /// Re-derives the rider's sub-states from the values after a change of context, except the
    /// one whose own guard just fired (its value sits at zero and must not flip back).
    pub(super) fn derive_rider(&self, ctx: &mut Ctx, t: f64, y: &State, fired: Option<Guard>) {
        if self.cycle().is_none() || ctx.rider.hold {
            return;
        }
        let fired = match fired {
            Some(Guard::Rider(g)) => Some(g),
            _ => None,
        };
        let Some(mut r) = self.rider(ctx, t, y) else {
            return;
        };
        // The feedforward's side first: the command depends on it (the force does not depend
        // on the side it was on), so the command is read again only where the side changes.
        let drive = r.ff_force >= 0.0;
        if fired != Some(RiderGuard::Feedforward) && drive != ctx.rider.ff_drive {
            ctx.rider.ff_drive = drive;
            if let Some(again) = self.rider(ctx, t, y) {
                r = again;
            }
        }
        let u = r.unsaturated;
        if !matches!(
            fired,
            Some(RiderGuard::SaturateHigh | RiderGuard::SaturateLow | RiderGuard::Unsaturate)
        ) {
            ctx.rider.saturated = if u >= 1.0 {
                1
            } else if u <= -1.0 {
                -1
            } else {
                0
            };
        }
        if fired != Some(RiderGuard::Pedal) {
            ctx.rider.braking = u < 0.0;
        }
        // The anti-windup's branch, from the side it saturates at (none while free).
        let side = f64::from(ctx.rider.saturated);
        if fired != Some(RiderGuard::WindupFeedforward) {
            ctx.rider.ff_beyond = side * r.feedforward > 1.0;
        }
        if fired != Some(RiderGuard::WindupFeedback) {
            ctx.rider.feedback_out = ctx.rider.ff_beyond && side * (u - r.feedforward) > 0.0;
        }
    }
}
