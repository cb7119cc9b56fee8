//! `clutchsim clutch`: the clutch characteristic over shoe-carrier speed.

use clap::Args;
use serde::Serialize;
use std::path::PathBuf;

use super::out::outln;
use super::{SetArgs, parse_values};
use crate::physics::{Clutch, Friction, ShoeAction};
use crate::units::{rad_s_to_rpm, rad_to_deg, rpm_to_rad_s};

/// `clutchsim clutch`.
#[derive(Debug, Args)]
pub struct ClutchArgs {
    /// Scene file whose `[clutch]` to characterise.
    #[arg(value_name = "SCENE.toml")]
    pub scene: PathBuf,
    /// Shoe-carrier speeds, rpm: a list `0,1000,2500` or a range `start:stop:step`.
    #[arg(long, default_value = "0:8000:500")]
    pub rpm: String,
    /// Print one JSON object instead of a table.
    #[arg(long)]
    pub json: bool,
    /// Scene overrides.
    #[command(flatten)]
    pub set: SetArgs,
}

#[derive(Serialize)]
struct Point {
    rpm: f64,
    torque_dynamic_energizing_nm: f64,
    torque_dynamic_deenergizing_nm: f64,
    torque_static_energizing_nm: f64,
    torque_static_deenergizing_nm: f64,
    max_pressure_static_energizing_mpa: f64,
    swing_angle_deg: f64,
    in_contact: bool,
}

#[derive(Serialize)]
struct Characteristic {
    contact_speed_rad_s: f64,
    contact_speed_rpm: f64,
    lift_off_speed_rpm: f64,
    self_lock_mu: f64,
    spring_force_at_contact_n: f64,
    points: Vec<Point>,
}

fn characteristic(clutch: &Clutch, rpms: &[f64]) -> Characteristic {
    let points = rpms
        .iter()
        .map(|&rpm| {
            let w = rpm_to_rad_s(rpm);
            let t = |f, a| clutch.torque(w, f, a);
            Point {
                rpm,
                torque_dynamic_energizing_nm: t(Friction::Dynamic, ShoeAction::Energizing),
                torque_dynamic_deenergizing_nm: t(Friction::Dynamic, ShoeAction::Deenergizing),
                torque_static_energizing_nm: t(Friction::Static, ShoeAction::Energizing),
                torque_static_deenergizing_nm: t(Friction::Static, ShoeAction::Deenergizing),
                max_pressure_static_energizing_mpa: clutch.pressure(
                    w,
                    Friction::Static,
                    ShoeAction::Energizing,
                ) * 1e-6,
                swing_angle_deg: rad_to_deg(clutch.swing_angle(w, true)),
                in_contact: clutch.in_contact(w),
            }
        })
        .collect();
    Characteristic {
        contact_speed_rad_s: clutch.contact_speed(),
        contact_speed_rpm: rad_s_to_rpm(clutch.contact_speed()),
        lift_off_speed_rpm: rad_s_to_rpm(clutch.lift_off_speed()),
        self_lock_mu: clutch.self_lock_mu(),
        spring_force_at_contact_n: clutch.spring_force_at_contact(),
        points,
    }
}

pub fn run(args: &ClutchArgs) -> anyhow::Result<()> {
    let scenario = args.set.load_warn(&args.scene, false)?;
    let rpms = parse_values(&args.rpm, "--rpm")?;
    if let Some(bad) = rpms.iter().find(|v| **v < 0.0) {
        return Err(super::UsageError(format!("--rpm: speeds must be >= 0, got {bad}")).into());
    }
    let clutch = &scenario.system.clutch;
    let c = characteristic(clutch, &rpms);
    if args.json {
        outln!("{}", serde_json::to_string(&c)?);
        return Ok(());
    }
    let p = clutch.params();
    outln!("{} ({})", scenario.name, args.scene.display());
    outln!(
        "  {} shoes, m = {} kg, F_pre = {} N (in effect {:.3} N at geo_scale {}), k = {:.4} N/mm",
        p.shoes,
        p.shoe_mass,
        p.spring_preload,
        clutch.effective_preload(),
        p.geo_scale,
        clutch.spring_rate() * 1e-3
    );
    outln!(
        "  lift-off {:.1} rpm; contact ω_e = {:.4} rad/s = {:.1} rpm; spring force at contact {:.3} N; release {:.1} rpm",
        c.lift_off_speed_rpm,
        c.contact_speed_rad_s,
        c.contact_speed_rpm,
        c.spring_force_at_contact_n,
        rad_s_to_rpm(clutch.release_speed())
    );
    outln!(
        "  energizing shoes self-lock at μ* = {:.4} (μ_s = {}, μ_d = {})",
        c.self_lock_mu,
        p.mu_static,
        p.mu_dynamic
    );
    outln!();
    outln!("  carrier   dynamic torque (N·m)    static torque (N·m)    p_a static    swing   on");
    outln!("    (rpm)   energiz.  de-energ.     energiz.  de-energ.    energ. (MPa)  (deg)   drum");
    for pt in &c.points {
        outln!(
            "  {:>7.0}  {:>9.3}  {:>9.3}    {:>9.3}  {:>9.3}    {:>10.4}  {:>6.3}   {}",
            pt.rpm,
            pt.torque_dynamic_energizing_nm,
            pt.torque_dynamic_deenergizing_nm,
            pt.torque_static_energizing_nm,
            pt.torque_static_deenergizing_nm,
            pt.max_pressure_static_energizing_mpa,
            pt.swing_angle_deg,
            if pt.in_contact { "yes" } else { "no" }
        );
    }
    Ok(())
}
