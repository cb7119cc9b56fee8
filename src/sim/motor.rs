//! The scooter's motor map as a subsystem of the mode machine: its table segment is part of
//! the context (the torque is linear within a segment), and its guards are the segment
//! boundaries and the map's top, which ends the operating range.

use super::guards::Transition;
use super::model::{Ctx, Model};
use super::state::{self as st, State};
use super::{EventKind, StopReason};

/// The motor map's guards.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum MotorGuard {
    /// The input speed reaches the next segment of the table.
    Up,
    /// The input speed falls to the segment below.
    Down,
    /// The input speed passes the top of the map, either way round (a vehicle rolling back
    /// turns the motor backwards): the end of the operating range.
    Top,
}

impl MotorGuard {
    pub fn name(self) -> &'static str {
        match self {
            MotorGuard::Up => "motor_up",
            MotorGuard::Down => "motor_down",
            MotorGuard::Top => "motor_top",
        }
    }

    pub fn active(self, m: &Model) -> bool {
        m.scooter().is_some()
    }

    pub fn value(self, m: &Model, ctx: &Ctx, y: &State) -> f64 {
        let Some(s) = m.scooter() else {
            return f64::INFINITY;
        };
        let map = &s.motor;
        let w1 = y[st::OMEGA1];
        match self {
            MotorGuard::Up if ctx.motor_segment + 2 < map.torque.len() => {
                (ctx.motor_segment + 1) as f64 * map.spacing - w1
            }
            MotorGuard::Down if ctx.motor_segment > 0 => {
                w1 - ctx.motor_segment as f64 * map.spacing
            }
            // |ω1|: the map's top bounds a motor turned backwards too (the kink at ω1 = 0 lies
            // a whole top speed from the guard's zero).
            MotorGuard::Top => map.max_speed() - w1.abs(),
            _ => f64::INFINITY,
        }
    }

    pub fn fire(self, out: &mut Transition) {
        match self {
            MotorGuard::Up => out.ctx.motor_segment += 1,
            MotorGuard::Down => out.ctx.motor_segment -= 1,
            MotorGuard::Top => {
                let what = if out.y[st::OMEGA1] < 0.0 {
                    "the input shaft, turned backwards, passes the top speed of the motor map"
                } else {
                    "the input speed passes the top of the motor map"
                };
                out.event = Some((EventKind::OperatingLimit, what.into()));
                out.stop = Some(StopReason::OperatingRange);
            }
        }
    }
}
