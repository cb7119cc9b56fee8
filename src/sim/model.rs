//! The model the step loop integrates: the frozen discrete context of a smooth stretch
//! ([`Ctx`]), the torques and accelerations in that context, and the right-hand side.
//!
//! Everything here is a pure function of (context, time, state). What each subsystem adds to
//! the context and which guards it owns live in its own module ([`super::drivetrain`],
//! [`super::motor`], [`super::rider`], [`super::thermal`]); [`super::guards`] dispatches
//! between them.

use super::System;
use super::rider::RiderCtx;
use super::state::{self as st, Layout, State};
use crate::physics::thermal::Nodes;
use crate::physics::{Configuration, Cycle, Drive, Friction, Scooter};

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

/// What one evaluation of the right-hand side hands to its `note` ([`Model::rhs_noting`]), for
/// the guards read at a step's inside stages (`Run::stage_dips`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Noted {
    /// What the rider's guards read of its command.
    pub rider: super::rider::Reading,
    /// The value of the guard of the mode that reads the dynamics ([`Model::dynamics_guard`]).
    pub dynamics_guard: f64,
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

    /// The mode's name in the solver trace.
    pub fn label(self) -> &'static str {
        match self {
            Mode::Rest => "rest",
            Mode::First => "1st gear",
            Mode::Shift(s) if s > 0.0 => "shift (slip +)",
            Mode::Shift(_) => "shift (slip −)",
            Mode::Held => "shift, input held",
            Mode::Second => "2nd gear",
        }
    }
}

/// The frozen discrete context of a smooth stretch.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Ctx {
    pub mode: Mode,
    pub on_drum: bool,
    /// The torque phase, or the trace segment at t on a cycle.
    pub phase: usize,
    pub motor_segment: usize,
    /// The rider's state on a cycle (unused otherwise).
    pub rider: RiderCtx,
    /// The lining is above its rated temperature.
    pub lining_hot: bool,
    /// A vehicle rolls backwards (first gear only): its drag, rolling resistance and brake
    /// push forward.
    pub backward: bool,
}

/// Torques and accelerations in a context.
#[derive(Debug, Clone, Copy)]
pub(super) struct Dynamics {
    pub t_in: f64,
    /// The load at the output: road load plus the wheel brake, N·m.
    pub t_out: f64,
    /// The wheel brake's part of t_out, N·m.
    pub t_brake: f64,
    pub tau_c: f64,
    pub alpha1: f64,
    pub alpha2: f64,
    pub lambda: f64,
    pub tau_req: f64,
}

/// The physical system seen by the mode machine.
pub(super) struct Model<'a> {
    pub sys: &'a System,
    /// The thermal nodes' coefficients, when the run has them.
    pub heat: Option<Nodes>,
    /// In first gear, the drum's rim-speed factor over the shoes': (ω_drum/ω_carrier)^0.8.
    pub first_gear_drum_factor: f64,
    /// The integrator's largest step, s.
    pub max_step: f64,
}

impl<'a> Model<'a> {
    pub fn new(sys: &'a System, max_step: f64) -> Self {
        Model {
            sys,
            heat: sys
                .thermal
                .as_ref()
                .map(|t| Nodes::new(&t.heat, &sys.clutch)),
            max_step,
            first_gear_drum_factor: {
                let r21 = sys.gearbox.r21();
                let ratio = match sys.config {
                    Configuration::A => r21,
                    Configuration::B => 1.0 / r21,
                };
                ratio.powf(crate::physics::thermal::COOLING_EXPONENT)
            },
        }
    }

    /// The state at the start: at rest, the thermal nodes at their start temperatures.
    pub fn initial_state(&self) -> State {
        let mut y = [0.0; st::N];
        if let Some(h) = &self.heat {
            (y[st::DRUM_T], y[st::LINING_T]) = h.initial;
        }
        y
    }

    pub fn initial_ctx(&self) -> Ctx {
        let motor_segment = self.scooter().map_or(0, |s| s.motor.segment(0.0));
        let mut ctx = Ctx {
            mode: Mode::Rest,
            on_drum: false,
            phase: 0,
            motor_segment,
            rider: RiderCtx::default(),
            lining_hot: false,
            backward: false,
        };
        if let Some(c) = self.cycle() {
            ctx.phase = c.trace.segment(0.0);
            ctx.rider.preview_segment = c.trace.acceleration_piece(c.rider.preview);
            ctx.rider.set_hold(c.stopped(0.0));
        }
        ctx
    }

    /// The drive cycle, if this is one.
    pub fn cycle(&self) -> Option<&Cycle> {
        match &self.sys.drive {
            Drive::Cycle(c) => Some(c),
            _ => None,
        }
    }

    /// The scooter (of the scooter drive or a cycle), if there is one.
    pub fn scooter(&self) -> Option<&Scooter> {
        match &self.sys.drive {
            Drive::Scooter(s) => Some(s),
            Drive::Cycle(c) => Some(&c.scooter),
            Drive::Phases(_) => None,
        }
    }

    /// The components the step-size control measures: the mechanics always; a cycle's rider
    /// adds its integral, the brake work and the squared error. The thermal states follow the
    /// steps the mechanics takes: they change no step and no event unless μ depends on
    /// temperature, and then the mechanics' own error estimate carries that coupling (the
    /// nodes' time constants, C/G ≥ 30 s, are far longer than any step the speeds allow).
    /// Thermal settings too fast for that join the control ([`Model::stiff_heat`]).
    pub fn layout(&self) -> Layout {
        let rider = self.cycle().is_some();
        let riders = [st::ERROR_INTEGRAL, st::BRAKE_WORK, st::SQUARED_ERROR];
        let nodes = [st::DRUM_T, st::LINING_T];
        Layout::new(
            (0..st::MECHANICS_END)
                .chain(riders.into_iter().filter(|_| rider))
                .chain(nodes.into_iter().filter(|_| self.stiff_heat())),
        )
    }

    /// Whether the thermal nodes are too fast to ride on the mechanics' steps: their largest
    /// rate, bounded by (2·G_c + G at 50 m/s)/C per node, times the largest step exceeds 1
    /// (an explicit stepper is stable to about 3.3). The defaults are 40 times below that.
    fn stiff_heat(&self) -> bool {
        let Some(h) = &self.heat else {
            return false;
        };
        let fast = crate::physics::thermal::speed_factor(50.0);
        let rate = |c: f64, cool: &crate::physics::Cooling| {
            (2.0 * h.contact + cool.still + (cool.at_10_m_s - cool.still).max(0.0) * fast) / c
        };
        let lambda =
            rate(h.drum_capacity, &h.drum_cooling).max(rate(h.shoe_capacity, &h.shoe_cooling));
        lambda * self.max_step > 1.0
    }

    /// The drum's speed, rad/s: the shaft that does not carry the shoes.
    pub fn drum_speed(&self, y: &State) -> f64 {
        match self.sys.config {
            Configuration::A => y[st::OMEGA2],
            Configuration::B => y[st::OMEGA1],
        }
    }

    /// The shoe carrier's speed, rad/s.
    pub fn carrier_speed(&self, y: &State) -> f64 {
        self.sys.config.carrier_speed(y[st::OMEGA1], y[st::OMEGA2])
    }

    fn fade(&self) -> Option<&crate::physics::FrictionTable> {
        self.sys.thermal.as_ref()?.heat.friction.as_ref()
    }

    /// (T_in, T_out, T_brake): input torque, load at the output (road load plus brake) and
    /// the brake's part of it, N·m.
    pub fn torques(&self, ctx: &Ctx, t: f64, y: &State) -> (f64, f64, f64) {
        let r = self.rider(ctx, t, y);
        self.torques_with(ctx, t, y, r.as_ref())
    }

    /// [`Model::torques`] with the rider's command already known.
    fn torques_with(
        &self,
        ctx: &Ctx,
        t: f64,
        y: &State,
        rider: Option<&super::rider::RiderOut>,
    ) -> (f64, f64, f64) {
        let w_out = y[st::OMEGA2] / self.sys.gearbox.second_ratio;
        match &self.sys.drive {
            Drive::Phases(p) => (p[ctx.phase].input_torque, p[ctx.phase].load_torque, 0.0),
            Drive::Scooter(s) => (
                s.motor.torque_on_segment(ctx.motor_segment, y[st::OMEGA1]),
                s.load_torque(w_out, ctx.backward),
                0.0,
            ),
            Drive::Cycle(c) => {
                // The rider has already evaluated the road load and, when driving, the motor
                // at this state; they are reused rather than looked up again.
                let u = rider.map_or(0.0, |r| r.command);
                let road = match rider {
                    Some(r) if r.backward == ctx.backward => r.road_torque,
                    _ => c.load_torque(ctx.phase, t, w_out, ctx.backward),
                };
                // Each pedal's torque is extended smoothly past u = 0; the Pedal guard cuts
                // the step there. The brake is a friction element: it acts against the motion
                // (and at rest holds up to its capacity, `DrivetrainGuard::RollBack`).
                if ctx.rider.braking {
                    let against = if ctx.backward { -1.0 } else { 1.0 };
                    let brake = -u * c.rider.brake_max_torque * against;
                    (0.0, road + brake, brake)
                } else {
                    let motor = rider.and_then(|r| r.motor_torque).unwrap_or_else(|| {
                        c.scooter
                            .motor
                            .torque_on_segment(ctx.motor_segment, y[st::OMEGA1])
                    });
                    (u * motor, road, 0.0)
                }
            }
        }
    }

    /// Clutch torque on shaft 2 while slipping in direction `s`. With a friction table μ_d is
    /// read at the friction interface (docs/thermal.md §3), whose temperature depends on the
    /// slip heat and so on μ_d itself ([`Nodes::interface_mu`]).
    fn slip_torque(&self, ctx: &Ctx, y: &State, s: f64) -> f64 {
        if !ctx.on_drum {
            return 0.0;
        }
        let action = self.sys.config.shoe_action(s);
        let clutch = &self.sys.clutch;
        let omega = self.carrier_speed(y);
        let mu = match (self.fade(), &self.heat) {
            (Some(table), Some(h)) => {
                let slip = y[st::OMEGA1] - y[st::OMEGA2];
                h.interface_mu(table, y[st::DRUM_T], slip, |mu| {
                    clutch.contact_torque_mu(omega, mu, action)
                })
            }
            _ => clutch.friction_coefficient(Friction::Dynamic),
        };
        s * clutch.contact_torque_mu(omega, mu, action)
    }

    /// Static capacity T_s for a torque in `direction`, zero with the shoes off the drum. With
    /// a friction table μ_s is read at the drum's temperature: without slip there is no flash
    /// and the interface sits at the drum's surface.
    pub fn static_capacity(&self, ctx: &Ctx, y: &State, direction: f64) -> f64 {
        if !ctx.on_drum {
            return 0.0;
        }
        let action = self.sys.config.shoe_action(direction);
        let mu = match self.fade() {
            Some(table) => table.mu(Friction::Static, y[st::DRUM_T]),
            None => self.sys.clutch.friction_coefficient(Friction::Static),
        };
        self.sys
            .clutch
            .contact_torque_mu(self.carrier_speed(y), mu, action)
    }

    /// The friction interface's temperature at state `y` with slip heat `p` (W), K: the
    /// drum's plus the rise of [`Nodes::interface_temperature`]. Without thermal nodes, NaN.
    pub fn interface_temperature(&self, y: &State, p: f64) -> f64 {
        self.heat.as_ref().map_or(f64::NAN, |h| {
            h.interface_temperature(y[st::DRUM_T], p, y[st::OMEGA1] - y[st::OMEGA2])
        })
    }

    /// d/dt of [`Model::interface_temperature`], K/s, at state `y` with derivative `f`, slip
    /// heat `p` (W) and its rate `p_rate` (W/s). Without thermal nodes, NaN.
    pub fn interface_rate(&self, y: &State, f: &State, p: f64, p_rate: f64) -> f64 {
        self.heat.as_ref().map_or(f64::NAN, |h| {
            let slip = (y[st::OMEGA1] - y[st::OMEGA2], f[st::OMEGA1] - f[st::OMEGA2]);
            h.interface_rate(f[st::DRUM_T], (p, p_rate), slip)
        })
    }

    /// The value of the guard of `ctx`'s mode that reads the dynamics `d` at `y`: in second
    /// gear the break-away's, T_s − |τ_req| (the clutch holds while it is positive); held, the
    /// unhold's, τ_c − T_in (held while the net torque on shaft 1 would turn it backwards);
    /// +∞ in the other modes.
    pub(super) fn dynamics_guard(&self, ctx: &Ctx, y: &State, d: &Dynamics) -> f64 {
        match ctx.mode {
            Mode::Second => self.static_capacity(ctx, y, sign(d.tau_req)) - d.tau_req.abs(),
            Mode::Held => d.tau_c - d.t_in,
            _ => f64::INFINITY,
        }
    }

    pub fn dynamics(&self, ctx: &Ctx, t: f64, y: &State) -> Dynamics {
        let r = self.rider(ctx, t, y);
        self.dynamics_with(ctx, t, y, r.as_ref())
    }

    /// [`Model::dynamics`] with the rider's command already known.
    pub(super) fn dynamics_with(
        &self,
        ctx: &Ctx,
        t: f64,
        y: &State,
        rider: Option<&super::rider::RiderOut>,
    ) -> Dynamics {
        let g = &self.sys.gearbox;
        let (t_in, t_out, t_brake) = self.torques_with(ctx, t, y, rider);
        let (_, tau_req) = g.second_gear(t_in, t_out);
        let mut d = Dynamics {
            t_in,
            t_out,
            t_brake,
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

    /// The right-hand side: every component's rate in context `ctx` at (t, y).
    pub fn rhs(&self, ctx: &Ctx, t: f64, y: &State) -> State {
        self.rhs_noting(ctx, t, y, |_| {})
    }

    /// [`Model::rhs`], handing what the guards read of the rider's command and of the
    /// dynamics it computed on the way (a drive cycle's only) to `note`: what a step's inside
    /// stages are read for.
    pub fn rhs_noting(&self, ctx: &Ctx, t: f64, y: &State, note: impl FnOnce(Noted)) -> State {
        let rider = self.rider(ctx, t, y);
        let d = self.dynamics_with(ctx, t, y, rider.as_ref());
        if let Some(r) = &rider {
            note(Noted {
                rider: r.reading(),
                dynamics_guard: self.dynamics_guard(ctx, y, &d),
            });
        }
        let n2 = self.sys.gearbox.second_ratio;
        let (w1, w2) = (y[st::OMEGA1], y[st::OMEGA2]);
        let heat = d.tau_c * (w1 - w2);
        let mut f = [0.0; st::N];
        f[st::THETA1] = w1;
        f[st::OMEGA1] = d.alpha1;
        f[st::THETA2] = w2;
        f[st::OMEGA2] = d.alpha2;
        f[st::INPUT_WORK] = d.t_in * w1;
        f[st::LOAD_WORK] = (d.t_out - d.t_brake) / n2 * w2;
        f[st::CLUTCH_HEAT] = heat;
        self.thermal_rates(ctx, y, heat, &mut f);
        if let Some(r) = rider {
            f[st::ERROR_INTEGRAL] = self.integral_rate(ctx, &r);
            f[st::BRAKE_WORK] = d.t_brake / n2 * w2;
            f[st::SQUARED_ERROR] = r.error * r.error;
        }
        f
    }
}

impl Model<'_> {
    /// The rate of the rider's integral ∫e dt: frozen while the brake is held at a stop;
    /// while the command saturates, e plus the back-calculation (u − u_unsat)/(k_i·T_t) that
    /// pulls the integral back at the tracking time T_t = [`RIDER_TRACKING_S`] (Åström &
    /// Hägglund, *PID Controllers*, §3.5). The integral's rate is continuous where the command
    /// meets its limit, so the limit is met once, not chattered on.
    ///
    /// Where the feedforward alone is beyond the limit the command sits at (a brake or motor
    /// too weak for the trace), the plain back-calculation would pull the integral until it
    /// cancelled the feedforward's excess: it wound up the other way and opened the throttle
    /// when the feedforward came back (a 1 N·m brake rode at full throttle to 81 km/h, 45 km/h
    /// ahead of the trace). There it pulls back only the feedback's share of the excess,
    /// s·(u_unsat − u_ff) with s the saturated side, where that share pushes past the limit,
    /// and nothing where it pulls off it. That share is the whole excess where s·u_ff = 1, so
    /// the rate is continuous across that boundary, and zero where the share changes sign; each
    /// boundary is a kink of the rate, and the rider's sub-states hold the branch
    /// ([`RiderCtx::ff_beyond`](super::rider::RiderCtx::ff_beyond),
    /// [`RiderCtx::feedback_out`](super::rider::RiderCtx::feedback_out)) until its guard's
    /// located crossing, each branch continued smoothly past it. Where s·u_ff ≤ 1 (every
    /// shipped ride) the rate is the plain one, bit for bit.
    pub(super) fn integral_rate(&self, ctx: &Ctx, r: &super::rider::RiderOut) -> f64 {
        if ctx.rider.hold {
            return 0.0;
        }
        let ki = self.cycle().map_or(0.0, |c| c.rider.ki);
        if ctx.rider.saturated == 0 || ki <= 0.0 {
            return r.error;
        }
        if !ctx.rider.ff_beyond {
            return r.error + (r.command - r.unsaturated) / (ki * RIDER_TRACKING_S);
        }
        if !ctx.rider.feedback_out {
            return r.error;
        }
        let side = f64::from(ctx.rider.saturated);
        let feedback = side * (r.unsaturated - r.feedforward);
        r.error - side * feedback / (ki * RIDER_TRACKING_S)
    }

    /// The road distance per radian of the driven shaft on a drive cycle, r_r/n2, m/rad (so
    /// also the vehicle's speed per rad/s of ω2); 0 without one.
    pub(super) fn metres_per_driven_rad(&self) -> f64 {
        self.cycle().map_or(0.0, |c| {
            c.scooter.rear_wheel_radius / self.sys.gearbox.second_ratio
        })
    }

    /// Whether the rider's integral winds (k_i > 0, on a drive cycle): the anti-windup's
    /// branches, and their guards, exist only then.
    pub(super) fn winds_up(&self) -> bool {
        self.cycle().is_some_and(|c| c.rider.ki > 0.0)
    }
}

/// The tracking time of the rider's anti-windup, s: the command comes off its limit within a
/// few seconds of the error changing sign.
pub(super) const RIDER_TRACKING_S: f64 = 1.0;

pub(super) fn sign(x: f64) -> f64 {
    if x < 0.0 { -1.0 } else { 1.0 }
}
