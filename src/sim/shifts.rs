//! Shift quality from a run's own located events: how long the shifts take and how hard the
//! driveline's acceleration steps at them (docs/physics.md, "Shift quality").
//!
//! At each shift event the driven shaft's acceleration α2 is evaluated in the mode before the
//! transition and in the mode after it, at the event's state: in a rigid driveline a lock-up or
//! a one-way clutch that locks changes α2 in a step (the jerk is a Dirac), and that step is the
//! shift shock. During an upshift the lowest α2 at the accepted steps' ends gives the torque
//! dip below α2 at the upshift's start. Nothing here reads sampled frames.

use super::EventKind;

/// One statistic of a list of values: how many, their mean and their largest.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Stat {
    /// How many values.
    pub count: usize,
    /// Their mean (0 when there are none).
    pub mean: f64,
    /// The largest (0 when there are none).
    pub max: f64,
}

impl Stat {
    /// The statistic of `values`.
    pub fn of(values: &[f64]) -> Stat {
        if values.is_empty() {
            return Stat::default();
        }
        Stat {
            count: values.len(),
            mean: values.iter().sum::<f64>() / values.len() as f64,
            max: values.iter().copied().fold(f64::NEG_INFINITY, f64::max),
        }
    }
}

/// How a run shifted, in the driven shaft's terms (rad/s²; a report turns them into the
/// vehicle's m/s² where there is a vehicle).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct ShiftSummary {
    /// Upshift starts (one-way clutch releases).
    pub upshifts: usize,
    /// Downshifts (one-way clutch locks again).
    pub downshifts: usize,
    /// Upshift start → lock-up, s, for the upshifts that lock up.
    pub upshift_durations: Vec<f64>,
    /// Break-away → downshift, s.
    pub downshift_durations: Vec<f64>,
    /// α2 just before and just after each lock-up, rad/s².
    pub lock_up_accels: Vec<[f64; 2]>,
    /// α2 at each upshift's start minus its lowest value during the upshift (≥ 0), rad/s².
    pub upshift_dips: Vec<f64>,
    /// α2 just before and just after each downshift, rad/s².
    pub downshift_accels: Vec<[f64; 2]>,
}

impl ShiftSummary {
    /// α2 after minus before at each lock-up, rad/s².
    pub fn lock_up_steps(&self) -> Vec<f64> {
        self.lock_up_accels.iter().map(|[a, b]| b - a).collect()
    }

    /// α2 after minus before at each downshift, rad/s².
    pub fn downshift_steps(&self) -> Vec<f64> {
        self.downshift_accels.iter().map(|[a, b]| b - a).collect()
    }
}

/// Follows the shift events of a run as they fire.
#[derive(Debug, Clone, Default)]
pub(super) struct ShiftTracker {
    summary: ShiftSummary,
    /// The upshift under way: its start time, α2 just after its start, the lowest α2 since.
    upshift: Option<(f64, f64, f64)>,
    /// The time of the last break-away, while no downshift or lock-up has followed it.
    break_away: Option<f64>,
}

impl ShiftTracker {
    /// Whether an upshift is under way (so the step loop reports α2 at its steps' ends).
    pub(super) fn in_upshift(&self) -> bool {
        self.upshift.is_some()
    }

    /// α2 at an accepted step's end during an upshift.
    pub(super) fn on_step(&mut self, driven_accel: f64) {
        if let Some((_, _, low)) = &mut self.upshift {
            *low = low.min(driven_accel);
        }
    }

    /// An event at `t` with α2 just before and just after its transition.
    pub(super) fn on_event(&mut self, kind: EventKind, t: f64, before: f64, after: f64) {
        let s = &mut self.summary;
        match kind {
            EventKind::UpshiftStart => {
                s.upshifts += 1;
                self.upshift = Some((t, after, after));
            }
            EventKind::LockUp => {
                s.lock_up_accels.push([before, after]);
                if let Some((t0, a0, low)) = self.upshift.take() {
                    s.upshift_durations.push(t - t0);
                    s.upshift_dips.push((a0 - low.min(before)).max(0.0));
                }
                self.break_away = None;
            }
            EventKind::Downshift => {
                s.downshifts += 1;
                s.downshift_accels.push([before, after]);
                if let Some((_, a0, low)) = self.upshift.take() {
                    // An upshift that ends in a downshift, never locking up, still dipped.
                    s.upshift_dips.push((a0 - low.min(before)).max(0.0));
                }
                if let Some(t0) = self.break_away.take() {
                    s.downshift_durations.push(t - t0);
                }
            }
            EventKind::BreakAway => self.break_away = Some(t),
            _ => {}
        }
    }

    /// Whether α2 before and after the transition is wanted for this kind of event.
    pub(super) fn wants(kind: EventKind) -> bool {
        matches!(
            kind,
            EventKind::UpshiftStart
                | EventKind::LockUp
                | EventKind::Downshift
                | EventKind::BreakAway
        )
    }

    /// What the run's shifts came to.
    pub(super) fn finish(self) -> ShiftSummary {
        self.summary
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The lock-up and downshift steps are α2 after minus before: from 1.5 to 4.0 rad/s² is
    /// +2.5, from 3.0 down to −1.0 is −4.0.
    #[test]
    fn lock_up_steps_are_after_minus_before() {
        let s = ShiftSummary {
            lock_up_accels: vec![[1.5, 4.0], [3.0, -1.0]],
            ..ShiftSummary::default()
        };
        assert_eq!(s.lock_up_steps(), vec![2.5, -4.0]);
        // The same for the downshifts: 2.0 → −0.5 is −2.5.
        let d = ShiftSummary {
            downshift_accels: vec![[2.0, -0.5]],
            ..ShiftSummary::default()
        };
        assert_eq!(d.downshift_steps(), vec![-2.5]);
        assert!(d.lock_up_steps().is_empty());
    }

    #[test]
    fn a_statistic_by_hand() {
        let s = Stat::of(&[1.0, 4.0, 2.5]);
        assert_eq!((s.count, s.mean, s.max), (3, 2.5, 4.0));
        assert_eq!(Stat::of(&[]), Stat::default());
    }

    #[test]
    fn a_shift_sequence_by_hand() {
        let mut t = ShiftTracker::default();
        // Upshift at 1 s: α2 goes 10 → 4 rad/s²; it falls to 3 during the shift; lock-up at
        // 1.5 s steps α2 from 3.5 to 6.
        t.on_event(EventKind::UpshiftStart, 1.0, 10.0, 4.0);
        assert!(t.in_upshift());
        t.on_step(3.0);
        t.on_step(3.5);
        t.on_event(EventKind::LockUp, 1.5, 3.5, 6.0);
        assert!(!t.in_upshift());
        // Break-away at 4 s, downshift at 4.75 s with α2 −2 → −5.
        t.on_event(EventKind::BreakAway, 4.0, 0.0, 0.0);
        t.on_event(EventKind::Downshift, 4.75, -2.0, -5.0);
        // An upshift that never locks up: starts at α2 2, dips to −1, ends in a downshift.
        t.on_event(EventKind::UpshiftStart, 6.0, 3.0, 2.0);
        t.on_step(-1.0);
        t.on_event(EventKind::Downshift, 7.0, 0.5, 1.0);
        let s = t.finish();
        assert_eq!((s.upshifts, s.downshifts), (2, 2));
        assert_eq!(s.upshift_durations, [0.5]);
        assert_eq!(s.downshift_durations, [0.75]);
        assert_eq!(s.lock_up_accels, [[3.5, 6.0]]);
        assert_eq!(s.upshift_dips, [1.0, 3.0]);
        assert_eq!(s.downshift_accels, [[-2.0, -5.0], [0.5, 1.0]]);
    }
}
