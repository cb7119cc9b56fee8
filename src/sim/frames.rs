//! Frame sampling: which instants of a run become [`Frame`]s, and what a frame holds.
//!
//! Accepted steps wait in a queue until no event window can still open over them; then their
//! dense output is sampled on the regular grid plus the dense grid of every event window that
//! overlaps them. Sampling never changes the integration.

use std::collections::VecDeque;

use super::integrator::Step;
use super::model::{Ctx, Mode, Model};
use super::state::{self as st, N, State};
use super::{
    ClutchPhase, Energy, Frame, FrameRate, Gear, RiderFrame, RiderState, Shaft, ShoeFrame,
    ThermalFrame,
};

/// A trace slope above this (m/s²) shows the rider as accelerating rather than cruising.
const ACCELERATING_M_S2: f64 = 0.1;
use crate::physics::Configuration;

/// The sampler's memory: queued steps, open event windows and the shoes' last swing angle.
pub(super) struct FrameSampler {
    rate: FrameRate,
    pending: VecDeque<(Step<N>, Ctx)>,
    windows: Vec<(f64, f64)>,
    times: Vec<f64>,
    last_swing: f64,
    /// Frames produced so far (the next frame's index).
    pub frames: u64,
}

impl FrameSampler {
    pub fn new(rate: FrameRate) -> Self {
        FrameSampler {
            rate,
            pending: VecDeque::new(),
            windows: Vec::new(),
            times: Vec::new(),
            last_swing: 0.0,
            frames: 0,
        }
    }

    /// Queues an accepted (possibly cut) step for sampling.
    pub fn push(&mut self, step: Step<N>, ctx: Ctx) {
        self.pending.push_back((step, ctx));
    }

    /// Opens the dense window around an event at `t`. Events come in time order, so a window
    /// that overlaps the last one extends it: the windows stay disjoint and few however close
    /// the events (the same frame times as one window each, and a cascade of events costs
    /// each step one window, not all of them).
    pub fn open_window(&mut self, t: f64) {
        let w = self.rate.event_window_s;
        match self.windows.last_mut() {
            Some(last) if last.1 >= t - w => last.1 = last.1.max(t + w),
            _ => self.windows.push((t - w, t + w)),
        }
    }

    /// Half-width of the event windows, s: steps older than this before the newest are final.
    pub fn window(&self) -> f64 {
        self.rate.event_window_s
    }

    /// Samples the queued steps that end before `t_limit`, handing each frame to `emit`.
    pub fn flush_older_than<E>(
        &mut self,
        model: &Model,
        t_limit: f64,
        mut emit: impl FnMut(Frame) -> Result<(), E>,
    ) -> Result<(), E> {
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
                let f = self.observe(model, &ctx, t, &y, None);
                emit(f)?;
            }
            self.times = times;
        }
        Ok(())
    }

    /// Frame times in (a, b]: the regular grid plus the dense grid inside event windows.
    fn sample_times(&mut self, a: f64, b: f64) {
        let fr = self.rate;
        self.times.clear();
        let grid = |times: &mut Vec<f64>, lo: f64, hi: f64, rate: f64| {
            let mut k = (lo * rate).floor() + 1.0;
            // At most (hi − lo)·rate + 1 points (2 for rounding): a bounded loop, so a wrong
            // comparison gives wrong frames, not a run that never ends.
            let most = ((hi - lo) * rate).max(0.0) as usize + 2;
            for _ in 0..most {
                if k / rate > hi {
                    break;
                }
                times.push(k / rate);
                k += 1.0;
            }
        };
        grid(&mut self.times, a, b, fr.rate_hz);
        // Only the windows that end after a stay open.
        self.windows.retain(|&(_, hi)| hi > a);
        for &(lo, hi) in &self.windows {
            if lo < b {
                grid(&mut self.times, a.max(lo), b.min(hi), fr.event_rate_hz);
            }
        }
        self.times.sort_by(f64::total_cmp);
        self.times.dedup_by(|x, y| (*x - *y).abs() < 1e-9);
    }

    /// The shoes' swing about their pins, rad: the contact rotation on the drum, else a play
    /// operator between the outward and inward equilibria (they coincide, and one solve
    /// suffices, unless disengagement hysteresis is on).
    fn swing(&mut self, model: &Model, ctx: &Ctx, w_s: f64) -> f64 {
        let clutch = &model.sys.clutch;
        let swing = if ctx.on_drum {
            clutch.contact_rotation()
        } else {
            let out = clutch.swing_angle(w_s, true);
            if clutch.params().corrections.disengagement_hysteresis {
                let inw = clutch.swing_angle(w_s, false);
                self.last_swing.clamp(out, inw.max(out))
            } else {
                out
            }
        };
        self.last_swing = swing;
        swing
    }

    /// The frame at (t, y) in context `ctx`; counts it.
    pub fn observe(
        &mut self,
        model: &Model,
        ctx: &Ctx,
        t: f64,
        y: &State,
        event: Option<u32>,
    ) -> Frame {
        let sys = model.sys;
        let clutch = &sys.clutch;
        let d = model.dynamics(ctx, t, y);
        let w_s = model.carrier_speed(y);
        let slip = y[st::OMEGA1] - y[st::OMEGA2];
        let direction = ctx.mode.slip_direction(d.tau_req);
        let action = sys.config.shoe_action(direction);
        let capacity = model.static_capacity(ctx, y, direction);
        let swing = self.swing(model, ctx, w_s);
        let loads = clutch.shoe_loads(w_s, d.tau_c.abs(), action, ctx.on_drum);
        let (carrier_angle, drum_angle) = match sys.config {
            Configuration::A => (y[st::THETA1], y[st::THETA2]),
            Configuration::B => (y[st::THETA2], y[st::THETA1]),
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
        let index = self.frames;
        self.frames += 1;
        Frame {
            t,
            index,
            event,
            input: Shaft {
                angle: y[st::THETA1],
                speed: y[st::OMEGA1],
                acceleration: d.alpha1,
            },
            driven: Shaft {
                angle: y[st::THETA2],
                speed: y[st::OMEGA2],
                acceleration: d.alpha2,
            },
            output_speed: y[st::OMEGA2] / sys.gearbox.second_ratio,
            carrier_angle,
            drum_angle,
            input_torque: d.t_in,
            load_torque: held_load(ctx, &d),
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
                peak_pressure: loads.peak_pressure,
                normal_force: loads.normal_force,
                friction_force: loads.friction_force,
                centrifugal_force: loads.centrifugal_force,
            },
            energy: Energy::of_state(&sys.gearbox, y),
            rider: rider_frame(model, ctx, t, y),
            thermal: model.heat.map(|_| ThermalFrame {
                drum_temperature: y[st::DRUM_T],
                lining_temperature: y[st::LINING_T],
                interface_temperature: model
                    .interface_temperature(y, d.tau_c * (y[st::OMEGA1] - y[st::OMEGA2])),
            }),
        }
    }
}

/// The load at the output that a frame shows: T_out, except at rest with the brake on. There
/// the wheel brake is a reaction, not a load: it holds the vehicle with what the road asks of
/// it, up to its capacity (beyond it the vehicle rolls back: `DrivetrainGuard::RollBack`), so
/// the output carries the road's load less what the brake holds, zero while it holds. The
/// model's T_out at rest is the road plus the brake's whole capacity, which is what decides a
/// roll-back, not a torque on the shaft.
fn held_load(ctx: &Ctx, d: &super::model::Dynamics) -> f64 {
    if ctx.mode != Mode::Rest || !ctx.rider.braking {
        return d.t_out;
    }
    let road = d.t_out - d.t_brake;
    let capacity = d.t_brake.abs();
    road - road.clamp(-capacity, capacity)
}

/// What the rider does at (t, y): trace, speed, error, throttle and brake, and the rider's
/// state lane (stopped, braking, accelerating with the trace, cruising).
fn rider_frame(model: &Model, ctx: &Ctx, t: f64, y: &State) -> Option<RiderFrame> {
    model.rider(ctx, t, y).map(|r| RiderFrame {
        trace_speed: r.trace_speed,
        speed: r.speed,
        error: r.error,
        throttle: if ctx.rider.braking {
            0.0
        } else {
            r.command.max(0.0)
        },
        brake: if ctx.rider.braking {
            (-r.command).max(0.0)
        } else {
            0.0
        },
        state: if ctx.mode == Mode::Rest {
            RiderState::Stopped
        } else if ctx.rider.braking {
            RiderState::Braking
        } else if model
            .cycle()
            .is_some_and(|c| c.trace.slope(ctx.phase, t) > ACCELERATING_M_S2)
        {
            RiderState::Accelerating
        } else {
            RiderState::Cruising
        },
    })
}

#[cfg(test)]
mod tests {
    use super::super::model::Dynamics;
    use super::super::rider::RiderCtx;
    use super::*;

    /// A frame's load at a held stop, by hand: the model's T_out there is the road's load plus
    /// the brake's whole capacity, and the output carries what the brake cannot hold. With a
    /// capacity of 40 N·m: a road of 50 N·m (T_out = 90) leaves 10, one of −50 pulling forward
    /// (T_out = −10) leaves −10, one of 20 (T_out = 60) leaves nothing. Off the brake, or
    /// moving, a frame shows T_out itself.
    #[test]
    fn a_held_stop_shows_what_the_brake_cannot_hold() {
        let at = |mode, braking, t_out| {
            let mut ctx = Ctx {
                mode,
                on_drum: false,
                phase: 0,
                motor_segment: 0,
                rider: RiderCtx::default(),
                lining_hot: false,
                backward: false,
            };
            ctx.rider.braking = braking;
            let d = Dynamics {
                t_in: 0.0,
                t_out,
                t_brake: 40.0,
                tau_c: 0.0,
                alpha1: 0.0,
                alpha2: 0.0,
                lambda: 0.0,
                tau_req: 0.0,
            };
            held_load(&ctx, &d)
        };
        assert_eq!(at(Mode::Rest, true, 90.0), 10.0);
        assert_eq!(at(Mode::Rest, true, -10.0), -10.0);
        assert_eq!(at(Mode::Rest, true, 60.0), 0.0);
        assert_eq!(at(Mode::Rest, false, 60.0), 60.0);
        assert_eq!(at(Mode::First, true, 60.0), 60.0);
    }
}
