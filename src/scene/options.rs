//! `[sim]` and `[record]`: the solver's and the recording's options. Defaults are
//! [`SimOptions::default`], [`FrameRate::default`] and [`RecordSettings::default`]; the range
//! rules live here, once.

use super::raw::raw_table;
use super::schema::Kind::{Number, Text};
use super::{Checker, RecordSettings, SceneError};
use crate::sim::integrator::Method;
use crate::sim::{FrameRate, SimOptions};

raw_table! {
    /// `[sim]`.
    RawSim {
        duration_s: Number => Option<f64>,
        relative_tolerance: Number => Option<f64>,
        absolute_tolerance: Number => Option<f64>,
        max_step_s: Number => Option<f64>,
        method: Text => Option<String>,
    }
}

raw_table! {
    /// `[record]`.
    RawRecord {
        rate_hz: Number => Option<f64>,
        event_window_s: Number => Option<f64>,
        event_rate_hz: Number => Option<f64>,
        swing_exaggeration: Number => Option<f64>,
        view_frame: Text => Option<String>,
    }
}

use crate::physics::limits::{Bound, Limit};
use Bound::{Closed, Open};

const DURATION_S: Limit = Limit::new("duration_s", Open(0.0), Closed(1e5));
/// Looser than 1e-7 the integration error alone can open the energy balance past its 1e-6
/// check (paper B at 1e-6: 6e-7 of the input; at 1e-3 the WMTC rides lose 4e-4).
const RELATIVE_TOLERANCE: Limit = Limit::new("relative_tolerance", Closed(1e-12), Closed(1e-7));
/// Looser than 1e-5 the same (WMTC part 1 in B at rtol 1e-7 and atol 1e-3: 1.1e-6 of the input).
const ABSOLUTE_TOLERANCE: Limit = Limit::new("absolute_tolerance", Closed(1e-12), Closed(1e-5));
const SWING_EXAGGERATION: Limit = Limit::new("swing_exaggeration", Closed(1.0), Closed(100.0));
const RATE_HZ: Limit = Limit::new("rate_hz", Open(0.0), Closed(1e4));
const EVENT_WINDOW_S: Limit = Limit::new("event_window_s", Closed(0.0), Closed(10.0));
/// The most steps a run may take: a larger duration over the largest step is refused.
const STEPS_AT_MAX_STEP: f64 = 1e7;

/// A drive cycle's default relative tolerance: its ride integrates ten thousand steps, and at
/// the other scenes' 1e-9 a downhill ride (part 1 in B at −2°) closed its energy only to
/// 1.8e-8 of the input work; 5e-10 closes every grade from −15° to +15° to 1e-8.
pub const CYCLE_RELATIVE_TOLERANCE: f64 = 5e-10;

pub(super) fn sim(
    s: &RawSim,
    duration: f64,
    ck: &Checker,
    cycle: bool,
) -> Result<SimOptions, SceneError> {
    const T: &str = "sim";
    let mut o = SimOptions {
        duration,
        ..SimOptions::default()
    };
    if cycle {
        o.tolerances.rtol = CYCLE_RELATIVE_TOLERANCE;
    }
    o.method = Method::for_drive(cycle);
    o.duration = ck.limit(T, DURATION_S, s.duration_s.unwrap_or(o.duration))?;
    if let Some(v) = ck.given(T, RELATIVE_TOLERANCE, s.relative_tolerance)? {
        o.tolerances.rtol = v;
    }
    if let Some(v) = ck.given(T, ABSOLUTE_TOLERANCE, s.absolute_tolerance)? {
        o.tolerances.atol = v;
    }
    // The largest step from a millisecond, and no more than 10⁷ of them to the end.
    let max_step = Limit::new(
        "max_step_s",
        Closed(1e-3_f64.max(o.duration / STEPS_AT_MAX_STEP)),
        Closed(100.0),
    );
    if let Some(v) = ck.given(T, max_step, s.max_step_s)? {
        o.tolerances.max_step = v;
    }
    o.method = match s.method.as_deref() {
        None => o.method,
        Some("dop853") => Method::Dop853,
        Some("dopri5") => Method::Dopri5,
        Some("vern9") => Method::Vern9,
        Some(other) => {
            return Err(ck.error(
                T,
                "method",
                format!("{other:?}: allowed \"dop853\", \"dopri5\" or \"vern9\""),
            ));
        }
    };
    Ok(o)
}

pub(super) fn record(
    r: &RawRecord,
    cycle: bool,
    ck: &Checker,
) -> Result<RecordSettings, SceneError> {
    const T: &str = "record";
    let d = if cycle {
        RecordSettings::cycle()
    } else {
        RecordSettings::default()
    };
    let rate_hz = ck.limit(T, RATE_HZ, r.rate_hz.unwrap_or(d.frames.rate_hz))?;
    let frames = FrameRate {
        rate_hz,
        event_window_s: ck.limit(
            T,
            EVENT_WINDOW_S,
            r.event_window_s.unwrap_or(d.frames.event_window_s),
        )?,
        // Dense windows are never sparser than the regular frames.
        event_rate_hz: ck.limit(
            T,
            Limit::new(
                "event_rate_hz",
                Bound::ClosedAt(rate_hz, "rate_hz"),
                Closed(1e5),
            ),
            r.event_rate_hz
                .unwrap_or(d.frames.event_rate_hz.max(rate_hz)),
        )?,
    };
    let swing_exaggeration = ck.limit(
        T,
        SWING_EXAGGERATION,
        r.swing_exaggeration.unwrap_or(d.swing_exaggeration),
    )?;
    let carrier_frame = match r.view_frame.as_deref() {
        None => d.carrier_frame,
        Some("carrier") => true,
        Some("ground") => false,
        Some(other) => {
            return Err(ck.error(
                T,
                "view_frame",
                format!("{other:?}: allowed \"carrier\" or \"ground\""),
            ));
        }
    };
    Ok(RecordSettings {
        frames,
        swing_exaggeration,
        carrier_frame,
    })
}
