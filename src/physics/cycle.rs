//! Drive cycles: a speed trace and the rider who follows it on the scooter.
//!
//! The rider is a PI controller on the speed error with a feedforward term, the structure of
//! MathWorks' Longitudinal Driver and of Chrono's speed controller. Its command u ∈ [−1, 1]
//! splits into throttle (u > 0, scaling the motor map's torque at the motor's speed) and brake
//! (u < 0, scaling a wheel brake torque):
//!
//! ```text
//! e      = v_trace(t) − v                                  (m/s)
//! F_ff   = R(v) + M_eq·a_trace(t + t_preview)              (N at the wheel)
//!          a_trace: the trace's slope made continuous (linear between segment midpoints)
//! u_ff   = F_ff·r_r / (n_eff·T_motor(ω1))   if F_ff ≥ 0    (throttle that delivers it)
//!        = F_ff·r_r / T_brake,max           if F_ff < 0    (brake that delivers it)
//! u      = clamp(u_ff + k_p·e + k_i·∫e dt, −1, 1)               (k_p per m/s, k_i per m)
//! ```
//!
//! While u saturates the integral is pulled back by back-calculation (anti-windup, tracking
//! time 1 s), by the feedback's share of the excess only, so that a feedforward the motor or
//! the brake cannot deliver does not wind it up; it is reset when the vehicle stops. While the trace stands still, the rider brakes fully to rest and
//! holds the brake (no creep at a stop); it lets go when the trace moves.
//!
//! M_eq = (I1·n_eff² + I2·n2²)/r_r² is the model's own inertia referred to the wheel, so the
//! feedforward asks for what the model needs, and n_eff = ω1/ω_out the current ratio (n1 in
//! first gear, n2 in second, between while shifting, n1 at rest). Both are continuous across
//! gear changes, and a_trace is continuous at the trace's breakpoints, so the command never
//! jumps. That keeps the one-way clutch's release and re-engagement consistent: a command that
//! jumped at a breakpoint released the one-way clutch and let its overrun run negative unseen,
//! and the input shaft's energy was lost at the next stop.

use super::load::Scooter;

/// A speed trace: speeds at strictly increasing times, linear between them. SI units.
#[derive(Debug, Clone, PartialEq)]
pub struct SpeedTrace {
    name: String,
    times: Vec<f64>,
    speeds: Vec<f64>,
    /// Knots of the continuous acceleration: the start, every segment's midpoint, the end.
    accel_times: Vec<f64>,
    /// The acceleration at the knots: 0 at both ends, each segment's slope at its midpoint.
    accels: Vec<f64>,
    /// The road's grade at each point, rad, linear between them (a hilly route), if given.
    grades: Option<Vec<f64>>,
}

/// Why a list of trace points is not a trace; `index` is the 0-based point.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("point {index}: {rule}")]
pub struct TraceError {
    /// The offending point (0-based), or the count for "too few".
    pub index: usize,
    /// The rule it breaks.
    pub rule: String,
}

impl SpeedTrace {
    /// A trace from (time in s, speed in m/s) points: at least 2, times finite and strictly
    /// increasing from any start, speeds finite and ≥ 0.
    pub fn new(name: &str, points: &[(f64, f64)]) -> Result<Self, TraceError> {
        if points.len() < 2 {
            return Err(TraceError {
                index: points.len(),
                rule: format!("a trace needs at least 2 points, found {}", points.len()),
            });
        }
        for (i, &(t, v)) in points.iter().enumerate() {
            if !t.is_finite() {
                return Err(TraceError {
                    index: i,
                    rule: "the time is not a finite number".into(),
                });
            }
            if i > 0 && t <= points[i - 1].0 {
                return Err(TraceError {
                    index: i,
                    rule: format!(
                        "times must increase strictly: {t} s follows {} s",
                        points[i - 1].0
                    ),
                });
            }
            if !(v.is_finite() && v >= 0.0) {
                return Err(TraceError {
                    index: i,
                    rule: "the speed must be a finite number >= 0".into(),
                });
            }
        }
        let times: Vec<f64> = points.iter().map(|p| p.0).collect();
        let speeds: Vec<f64> = points.iter().map(|p| p.1).collect();
        let mut accel_times = vec![times[0]];
        let mut accels = vec![0.0];
        for k in 0..times.len() - 1 {
            accel_times.push(0.5 * (times[k] + times[k + 1]));
            accels.push((speeds[k + 1] - speeds[k]) / (times[k + 1] - times[k]));
        }
        accel_times.push(times[times.len() - 1]);
        accels.push(0.0);
        Ok(SpeedTrace {
            name: name.to_string(),
            times,
            speeds,
            accel_times,
            accels,
            grades: None,
        })
    }

    /// The trace with the road's grade at each point (rad, one per point, each finite and
    /// steeper than neither −45° nor 45°), linear between them.
    pub fn with_grades(mut self, grades: Vec<f64>) -> Result<Self, TraceError> {
        if grades.len() != self.times.len() {
            return Err(TraceError {
                index: grades.len().min(self.times.len()),
                rule: format!(
                    "{} grades for {} points: give one per point",
                    grades.len(),
                    self.times.len()
                ),
            });
        }
        if let Some(i) = grades
            .iter()
            .position(|g| !(g.is_finite() && g.abs() < std::f64::consts::FRAC_PI_4))
        {
            return Err(TraceError {
                index: i,
                rule: "the grade must be a number between -100 % and 100 % (45°)".into(),
            });
        }
        self.grades = Some(grades);
        Ok(self)
    }

    /// The trace ridden `laps` times back to back (WMTC class 1 rides part 1 twice): each lap
    /// shifted by the trace's span, the joints shared. A trace that does not end at its start
    /// speed (and grade) cannot be repeated without a jump, and is refused.
    pub fn repeated(&self, laps: usize) -> Result<SpeedTrace, TraceError> {
        let last = self.times.len() - 1;
        if laps > 1 {
            if self.speeds[last] != self.speeds[0] {
                return Err(TraceError {
                    index: last,
                    rule: format!(
                        "laps > 1 needs a trace that ends at its start speed: it starts at {} km/h and ends at {} km/h",
                        crate::units::fmt_num(self.speeds[0] * 3.6),
                        crate::units::fmt_num(self.speeds[last] * 3.6)
                    ),
                });
            }
            if let Some(g) = &self.grades
                && g[last] != g[0]
            {
                return Err(TraceError {
                    index: last,
                    rule: "laps > 1 needs a trace that ends on its start grade".into(),
                });
            }
        }
        let (t0, t1) = self.span();
        let lap = t1 - t0;
        let mut points = vec![(self.times[0], self.speeds[0])];
        let mut grades = self.grades.as_ref().map(|g| vec![g[0]]);
        for k in 0..laps {
            let shift = k as f64 * lap;
            for i in 1..=last {
                points.push((self.times[i] + shift, self.speeds[i]));
                if let (Some(out), Some(g)) = (&mut grades, &self.grades) {
                    out.push(g[i]);
                }
            }
        }
        let trace = SpeedTrace::new(&self.name, &points)?;
        match grades {
            Some(g) => trace.with_grades(g),
            None => Ok(trace),
        }
    }

    /// Whether the trace gives the road's grade.
    pub fn has_grades(&self) -> bool {
        self.grades.is_some()
    }

    /// The grade at t on segment `seg` (held beyond the trace's ends), rad; `None` when the
    /// trace has none.
    pub fn grade_on(&self, seg: usize, t: f64) -> Option<f64> {
        let g = self.grades.as_ref()?;
        let (first, last) = self.span();
        if t <= first {
            return Some(g[0]);
        }
        if t >= last {
            return Some(g[g.len() - 1]);
        }
        let (t0, t1) = (self.times[seg], self.times[seg + 1]);
        Some(g[seg] + (g[seg + 1] - g[seg]) * (t - t0) / (t1 - t0))
    }

    /// The knots of [`SpeedTrace::acceleration_on`], s: the trace's start and end and every
    /// segment's midpoint.
    pub fn acceleration_knots(&self) -> &[f64] {
        &self.accel_times
    }

    /// The piece of the continuous acceleration that holds t: an interval between knots, or
    /// the last index (zero acceleration) outside the trace.
    pub fn acceleration_piece(&self, t: f64) -> usize {
        let k = &self.accel_times;
        let outside = k.len() - 1;
        if t < k[0] || t >= k[outside] {
            return outside;
        }
        self.accel_times.partition_point(|&x| x <= t) - 1
    }

    /// The trace's acceleration made continuous, m/s²: linear between each segment's slope at
    /// its midpoint, zero at the ends and outside. It is what a rider reads ahead: unlike the
    /// piecewise-constant slope, it never jumps, so neither does the command built on it.
    /// Extended linearly beyond piece `piece` (frozen between breakpoints).
    pub fn acceleration_on(&self, piece: usize, t: f64) -> f64 {
        let (k, a) = (&self.accel_times, &self.accels);
        if piece + 1 >= k.len() {
            return 0.0;
        }
        a[piece] + (a[piece + 1] - a[piece]) * (t - k[piece]) / (k[piece + 1] - k[piece])
    }

    /// The trace's name (a built-in name or the file's).
    pub fn name(&self) -> &str {
        &self.name
    }

    /// The first and last time, s.
    pub fn span(&self) -> (f64, f64) {
        (self.times[0], self.times[self.times.len() - 1])
    }

    /// The breakpoints (every point's time), s.
    pub fn times(&self) -> &[f64] {
        &self.times
    }

    /// The segment [t_k, t_{k+1}) that holds t (clamped to the first and last).
    pub fn segment(&self, t: f64) -> usize {
        let last = self.times.len() - 2;
        match self.times.partition_point(|&x| x <= t) {
            0 => 0,
            k => (k - 1).min(last),
        }
    }

    /// The speed at t on segment `seg`, extended linearly beyond it, m/s. Holding the segment
    /// fixed between breakpoints keeps the right-hand side smooth.
    /// Before the trace's first point and after its last the trace holds its end speeds (those
    /// ends are breakpoints, so holding is smooth within a stretch).
    pub fn speed_on(&self, seg: usize, t: f64) -> f64 {
        let (first, last) = self.span();
        if t <= first {
            return self.speeds[0];
        }
        if t >= last {
            return self.speeds[self.speeds.len() - 1];
        }
        let (t0, t1) = (self.times[seg], self.times[seg + 1]);
        let (v0, v1) = (self.speeds[seg], self.speeds[seg + 1]);
        v0 + (v1 - v0) * (t - t0) / (t1 - t0)
    }

    /// The speed at t, m/s: linear between points, constant outside the trace.
    pub fn speed(&self, t: f64) -> f64 {
        let (a, b) = self.span();
        if t <= a {
            self.speeds[0]
        } else if t >= b {
            self.speeds[self.speeds.len() - 1]
        } else {
            self.speed_on(self.segment(t), t)
        }
    }

    /// The slope of segment `seg`, m/s². Beyond the trace's end the trace holds its last
    /// speed, so a segment index past the end has slope 0.
    pub fn slope(&self, seg: usize, t: f64) -> f64 {
        let (a, b) = self.span();
        if t < a || t >= b {
            return 0.0;
        }
        self.accels[seg + 1]
    }

    /// Whether the trace is at rest over all of segment `seg` (a stop).
    pub fn at_rest_on(&self, seg: usize) -> bool {
        self.speeds[seg] == 0.0 && self.speeds[seg + 1] == 0.0
    }

    /// The distance the trace covers, m (exact for the piecewise-linear trace).
    pub fn distance(&self) -> f64 {
        let (a, b) = self.span();
        self.distance_between(a, b)
    }

    /// The distance the trace covers from `a` to `b`, m (the trace holds its end speeds
    /// outside its span).
    pub fn distance_between(&self, a: f64, b: f64) -> f64 {
        let mut pts: Vec<f64> = self
            .times
            .iter()
            .copied()
            .filter(|&t| t > a && t < b)
            .collect();
        pts.insert(0, a);
        pts.push(b);
        pts.windows(2)
            .map(|w| 0.5 * (self.speed(w[0]) + self.speed(w[1])) * (w[1] - w[0]))
            .sum()
    }

    /// The largest acceleration or deceleration the trace asks for, m/s².
    pub fn max_slope(&self) -> f64 {
        // The end values of `accels` are the held speeds' zero slopes.
        self.accels.iter().map(|a| a.abs()).fold(0.0, f64::max)
    }
}

/// The rider's gains and limits (see the module documentation). SI units.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Rider {
    /// k_p: command per m/s of speed error.
    pub kp: f64,
    /// k_i: command per metre of accumulated distance lag ∫e dt.
    pub ki: f64,
    /// t_preview: how far ahead the feedforward reads the trace's slope, s.
    pub preview: f64,
    /// T_brake,max: wheel brake torque at full brake, N·m.
    pub brake_max_torque: f64,
}

impl Rider {
    /// The default rider: k_p = KP_DEFAULT_PER_KM_H per km/h, k_i = 0.1 per m, a 0.5 s
    /// preview and 450 N·m of wheel brake (the figures behind them are in the README).
    ///
    /// Chrono's speed controller uses k_p ≈ 0.4 per m/s on a throttle of its own scale; with
    /// the feedforward carrying the mean torque, this loop can be stiffer. A 0.5 s preview
    /// reads each 1 s segment's slope at its midpoint when the segment starts, so its
    /// breakpoints fall on the trace's own. The brake's 450 N·m at the wheel is about what
    /// the tyres can take (μ ≈ 1 on dry asphalt: μ·M·g·r_r = 464 N·m for 200 kg); it stops the
    /// scooter at 1904 N / 211 to 219 kg ≈ 9 m/s², where WMTC asks at most 2.0 m/s² (about
    /// 100 N·m).
    pub fn default_for_wmtc() -> Self {
        Rider {
            kp: KP_DEFAULT_PER_KM_H * 3.6,
            ki: 0.1,
            preview: 0.5,
            brake_max_torque: BRAKE_MAX_TORQUE_NM,
        }
    }
}

/// The wheel brake's torque at full lever, N·m (see [`Rider::default_for_wmtc`]).
pub const BRAKE_MAX_TORQUE_NM: f64 = 450.0;

/// How closely the rider must follow the trace before a miss is reported, m/s: 2 km/h, the
/// FASTSim-style check.
pub const DEFAULT_TRACE_TOLERANCE: f64 = 2.0 / 3.6;

/// A scooter ridden over a speed trace.
#[derive(Debug, Clone, PartialEq)]
pub struct Cycle {
    /// The vehicle and its motor.
    pub scooter: Scooter,
    /// The trace to follow.
    pub trace: SpeedTrace,
    /// The rider.
    pub rider: Rider,
    /// |v − v_trace| above this is a trace miss, m/s.
    pub trace_tolerance: f64,
    /// How many times the trace is ridden back to back; `trace` holds all laps.
    pub laps: usize,
}

/// The default proportional gain, per km/h of speed error.
pub const KP_DEFAULT_PER_KM_H: f64 = 0.3;

impl Cycle {
    /// The times at which each lap ends, s: trace points, the last the trace's end.
    pub fn lap_ends(&self) -> Vec<f64> {
        let times = self.trace.times();
        // k·per_lap ≤ laps·⌊(N − 1)/laps⌋ ≤ N − 1: every index is a point of the trace.
        let per_lap = (times.len() - 1) / self.laps.max(1);
        (1..=self.laps.max(1)).map(|k| times[k * per_lap]).collect()
    }

    /// The road load at the output at t on trace segment `seg` (the trace's grade when it has
    /// one, else the scooter's), N·m; see [`Scooter::load_torque`].
    pub fn load_torque(&self, seg: usize, t: f64, omega_out: f64, backward: bool) -> f64 {
        match self.trace.grade_on(seg, t) {
            Some(grade) => self.scooter.load_torque_on(omega_out, backward, grade),
            None => self.scooter.load_torque(omega_out, backward),
        }
    }

    /// Whether the trace stands still on its segment at t (outside its span: at its end
    /// speeds): then the rider brakes fully to rest and holds the brake, until the trace moves.
    pub fn stopped(&self, t: f64) -> bool {
        let tr = &self.trace;
        let (first, last) = tr.span();
        let end_speed = if t < first {
            Some(tr.speed(first))
        } else if t >= last {
            Some(tr.speed(last))
        } else {
            None
        };
        match end_speed {
            Some(v) => v == 0.0,
            None => tr.at_rest_on(tr.segment(t)),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn trace() -> SpeedTrace {
        SpeedTrace::new("t", &[(0.0, 0.0), (10.0, 10.0), (20.0, 10.0), (30.0, 0.0)]).expect("valid")
    }

    #[test]
    fn the_trace_is_linear_between_points_and_constant_outside() {
        let t = trace();
        assert_eq!(t.speed(5.0), 5.0);
        assert_eq!(t.speed(15.0), 10.0);
        assert_eq!(t.speed(25.0), 5.0);
        assert_eq!((t.speed(-1.0), t.speed(31.0)), (0.0, 0.0));
        assert_eq!(t.segment(10.0), 1, "segments are right-continuous");
        assert_eq!(t.segment(30.0), 2, "clamped to the last");
        assert_eq!(t.slope(0, 5.0), 1.0);
        assert_eq!(t.slope(2, 25.0), -1.0);
        assert_eq!(t.slope(2, 30.0), 0.0, "at rest after the end");
        assert_eq!(t.distance(), 50.0 + 100.0 + 50.0);
        assert_eq!(t.max_slope(), 1.0);
        assert!(!t.at_rest_on(0));
    }

    #[test]
    fn the_continuous_acceleration_passes_each_slope_at_its_midpoint() {
        let t = trace();
        let a = |x: f64| t.acceleration_on(t.acceleration_piece(x), x);
        assert_eq!(a(5.0), 1.0);
        assert_eq!(a(15.0), 0.0);
        assert_eq!(a(25.0), -1.0);
        assert_eq!(a(10.0), 0.5, "halfway between 1 and 0");
        assert_eq!((a(0.0), a(2.5)), (0.0, 0.5), "from zero at the start");
        assert_eq!((a(30.0), a(40.0), a(-1.0)), (0.0, 0.0, 0.0));
        // Continuous at every knot.
        for &k in t.acceleration_knots() {
            assert!((a(k - 1e-9) - a(k)).abs() < 1e-6, "at {k}");
        }
    }

    #[test]
    fn bad_points_are_refused_with_their_index() {
        let e = SpeedTrace::new("t", &[(0.0, 0.0)]).expect_err("one point");
        assert!(e.rule.contains("at least 2"), "{e}");
        let e = SpeedTrace::new("t", &[(0.0, 0.0), (1.0, 1.0), (1.0, 2.0)]).expect_err("equal");
        assert_eq!(e.index, 2);
        let e = SpeedTrace::new("t", &[(0.0, 0.0), (1.0, -1.0)]).expect_err("negative");
        assert_eq!(e.index, 1);
        assert!(e.rule.contains(">= 0"), "{e}");
    }
}
