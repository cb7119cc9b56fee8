//! Visualization: turns plain simulation data into Rerun recordings. The physics never calls in
//! here; data flows from the simulator's frames to the logger thread over a bounded channel.

pub mod blueprint;
mod clutch3d;
pub mod front_rec;
mod gearbox_view;
pub mod geometry;
pub mod heatmap;
pub mod logger;
pub mod output;
pub mod palette;
pub mod paths;
pub mod series;
mod solver_view;
pub mod sweep_rec;

use crate::scene::Scenario;
use crate::sim::{EventKind, RunSummary};

/// The logger's plan for a scene.
pub fn plan_for(scenario: &Scenario) -> logger::RecordingPlan {
    let sys = &scenario.system;
    let clutch = &sys.clutch;
    let mut scene_text = scenario.source.clone();
    if !scenario.overrides.is_empty() {
        scene_text += &format!(
            "\n# overridden on the command line:\n# --set {}\n",
            scenario.overrides.join("\n# --set ")
        );
    }
    let reference_speed = clutch.contact_speed() * 1.8;
    logger::RecordingPlan {
        title: scenario.title(),
        scene_text,
        drawing: geometry::ClutchDrawing::new(clutch),
        config: sys.config,
        swing_exaggeration: scenario.record.swing_exaggeration,
        force_reference: clutch.centrifugal_force(clutch.contact_speed()),
        pressure_reference: clutch
            .contact_pressure(
                reference_speed,
                crate::physics::Friction::Static,
                crate::physics::ShoeAction::Energizing,
            )
            .max(1.0),
        ratios: (sys.gearbox.first_ratio, sys.gearbox.second_ratio),
        carrier_frame: scenario.record.carrier_frame,
        cycle: matches!(sys.drive, crate::physics::Drive::Cycle(_)),
        thermal: sys.thermal.as_ref().map(|t| {
            (
                crate::physics::k_to_c(t.heat.ambient),
                crate::physics::k_to_c(t.heat.lining_max),
            )
        }),
        prefix: String::new(),
        compare: None,
        speed_per_driven: sys.drive.speed_per_driven(sys.gearbox.second_ratio),
    }
}

/// A run's label as one entity-path part: letters, digits, `_`, `-` and `.` kept, anything else
/// (`=`, spaces) written as `_`, so paths need no escaping: `shoe_mass_kg=0.08` is
/// `runs/shoe_mass_kg_0.08`.
pub fn path_label(label: &str) -> String {
    label
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || matches!(c, '_' | '-' | '.') {
                c
            } else {
                '_'
            }
        })
        .collect()
}

/// The wear depth along a lining at the end of the run, as bars over the lining angle (µm
/// over degrees), when the run has thermal nodes; under `prefix` in a comparison.
pub fn log_wear_profile(
    rec: &rerun::RecordingStream,
    prefix: &str,
    scenario: &Scenario,
    summary: &RunSummary,
) -> anyhow::Result<()> {
    let Some(w) = summary.wear else {
        return Ok(());
    };
    let profile = crate::physics::WearProfile::of(&scenario.system.clutch, w.volume, 31);
    let depth_um: Vec<f64> = profile
        .depth
        .iter()
        .map(|d| crate::units::m_to_um(*d))
        .collect();
    let angle_deg: Vec<f64> = profile.angle.iter().map(|a| a.to_degrees()).collect();
    let width = (angle_deg[1] - angle_deg[0]) * 0.8;
    rec.log_static(
        logger::prefixed(prefix, paths::WEAR_PROFILE),
        &rerun::BarChart::new(depth_um.as_slice())
            .with_abscissa(angle_deg.as_slice())
            .with_widths([width as f32; 31])
            .with_color(palette::LINING_HOT),
    )?;
    Ok(())
}

/// The time range the recording opens on: from the upshift start (or shoe contact) shortly
/// before the first lock-up to just after it; the whole run if it never locks up, and the
/// whole cycle on a drive cycle (which shifts dozens of times).
pub fn default_selection(summary: &RunSummary) -> Option<(f64, f64)> {
    if summary.cycle.is_some() {
        return Some((0.0, summary.end_time));
    }
    let lock = summary
        .events
        .iter()
        .find(|e| e.kind == EventKind::LockUp)?;
    let start = summary
        .events
        .iter()
        .filter(|e| e.t < lock.t && e.kind == EventKind::UpshiftStart)
        .map(|e| e.t)
        .fold(lock.t, f64::min);
    let margin = 0.15 * (lock.t - start).max(0.2);
    Some(((start - margin).max(0.0), lock.t + margin))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::{NullSink, simulate};

    #[test]
    fn the_recording_opens_on_the_shift_to_the_first_lock_up() {
        let s = crate::study::scene().expect("valid");
        let r = simulate(&s.system, &s.sim, &mut NullSink).expect("runs");
        let t = |k: EventKind| r.events.iter().find(|e| e.kind == k).expect("event").t;
        let (lo, hi) = default_selection(&r).expect("locks up");
        let (up, lock) = (t(EventKind::UpshiftStart), t(EventKind::LockUp));
        assert!(lo < up && up < lock && lock < hi, "{lo} {up} {lock} {hi}");
        assert!(hi - lo < 2.0 * (lock - up), "a tight window: {lo}..{hi}");
        // A run that never locks up opens on the whole run (no selection).
        let mut never = s.clone();
        never.sim.duration = 1.0;
        let r = simulate(&never.system, &never.sim, &mut NullSink).expect("runs");
        assert_eq!(default_selection(&r), None);
    }
}
