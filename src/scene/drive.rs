//! `[gearbox]` and `[load]`: the configuration, the gearbox and what drives and loads it. The
//! defaults are the physics constructors' ([`Gearbox::paper`], [`Gearbox::scooter`],
//! [`TorquePhase::paper_case`], [`Scooter::paper`], [`VehicleInertia::paper`]); the gearbox's
//! range rules are [`Gearbox::check`]; the load's live here, once.

use serde::Deserialize;

use super::raw::raw_table;
use super::schema::{
    Key,
    Kind::{self, Integer, Number, Numbers, Text},
};
use super::{Checker, SceneError};
use crate::physics::load::VehicleInertia;
use crate::physics::{Configuration, Drive, Gearbox, MotorMap, Scooter, TorquePhase};
use crate::units::{deg_to_rad, mm_to_m, rpm_to_rad_s};

raw_table! {
    /// `[gearbox]`.
    RawGearbox {
        configuration: Text => Option<String>,
        first_ratio: Number => Option<f64>,
        second_ratio: Number => Option<f64>,
        input_inertia_kg_m2: Number => Option<f64>,
        driven_inertia_kg_m2: Number => Option<f64>,
    }
}

/// `[load]`: `kind = "phases"`, `kind = "scooter"` or `kind = "cycle"`.
#[derive(Debug, Clone, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
#[allow(missing_docs)]
pub enum RawLoad {
    Phases {
        #[serde(default)]
        phases: Vec<RawPhase>,
    },
    Scooter(Box<RawScooter>),
    Cycle(Box<RawScooter>),
}

/// The keys of `[load]` with `kind = "phases"` besides `kind`.
pub const PHASES_LOAD_KEYS: &[Key] = &[("phases", Kind::Tables(RawPhase::KEYS))];

raw_table! {
    /// `[load]` with `kind = "scooter"` (the source's electric-scooter drive) or
    /// `kind = "cycle"` (the same scooter ridden over a speed trace, with the rider's keys).
    RawScooter {
        motor_speed_step_rpm: Number => Option<f64>,
        motor_torque_nm: Numbers => Option<Vec<f64>>,
        air_density_kg_m3: Number => Option<f64>,
        drag_area_m2: Number => Option<f64>,
        rolling_coefficient: Number => Option<f64>,
        vehicle_mass_kg: Number => Option<f64>,
        grade_deg: Number => Option<f64>,
        gravity_m_s2: Number => Option<f64>,
        rear_wheel_radius_mm: Number => Option<f64>,
        front_wheel_radius_mm: Number => Option<f64>,
        input_shaft_inertia_kg_m2: Number => Option<f64>,
        motor_inertia_kg_m2: Number => Option<f64>,
        rear_wheel_inertia_kg_m2: Number => Option<f64>,
        front_wheel_inertia_kg_m2: Number => Option<f64>,
        trace: Text => Option<String>,
        driver_kp_per_km_h: Number => Option<f64>,
        driver_ki_per_m: Number => Option<f64>,
        driver_preview_s: Number => Option<f64>,
        brake_max_torque_nm: Number => Option<f64>,
        trace_tolerance_km_h: Number => Option<f64>,
        laps: Integer => Option<i64>,
    }
}

raw_table! {
    /// `[[load.phases]]`: constant torques for a while (all three keys needed).
    RawPhase {
        duration_s: Number => Option<f64>,
        input_torque_nm: Number => Option<f64>,
        load_torque_nm: Number => Option<f64>,
    }
}

/// What `[gearbox]` and `[load]` give.
pub(super) struct DriveTables {
    pub config: Configuration,
    pub gearbox: Gearbox,
    pub drive: Drive,
    /// The drive's own duration, s: the default of `sim.duration_s`.
    pub duration: f64,
    /// Where the shafts' inertias come from.
    pub inertia: Inertia,
}

/// Where a scene's shaft inertias come from: the vehicle's parts (vehicle loads), or the
/// scene's `[gearbox]` keys (or Table 1's for the paper's phases).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Inertia {
    /// The vehicle, for a vehicle load.
    pub vehicle: Option<VehicleInertia>,
    /// Whether the scene sets I1 and I2 itself (else they are derived from the vehicle).
    pub set: (bool, bool),
}

impl Inertia {
    /// "derived", or "set" when the scene sets either inertia (or has no vehicle).
    pub fn source(&self) -> &'static str {
        match (self.vehicle, self.set) {
            (Some(_), (false, false)) => "derived",
            _ => "set",
        }
    }

    /// The gearbox's inertias for `clutch` in `config`: derived from the vehicle where the
    /// scene does not set them.
    pub fn apply(
        &self,
        gearbox: &mut Gearbox,
        clutch: &crate::physics::Clutch,
        config: Configuration,
    ) {
        if let Some(v) = &self.vehicle {
            let (i1, i2) = v.shafts(
                gearbox.second_ratio,
                config,
                clutch.carrier_inertia(),
                clutch.params().drum_inertia,
            );
            if !self.set.0 {
                gearbox.input_inertia = i1;
            }
            if !self.set.1 {
                gearbox.driven_inertia = i2;
            }
        }
    }
}

const LOAD: &str = "load";

use crate::physics::limits::{Bound::Closed, Bound::Open, Limit};

const PHASE_DURATION_S: Limit = Limit::new("duration_s", Open(0.0), Closed(1e5));
const INPUT_TORQUE_NM: Limit = Limit::new("input_torque_nm", Closed(-1e5), Closed(1e5));
/// A load resists: it is not below zero.
const LOAD_TORQUE_NM: Limit = Limit::new("load_torque_nm", Closed(0.0), Closed(1e5));
const MOTOR_SPEED_STEP_RPM: Limit = Limit::new("motor_speed_step_rpm", Closed(1.0), Closed(1e4));
const MOTOR_TORQUE_NM: Limit = Limit::new("motor_torque_nm", Closed(0.0), Closed(1e4));
/// The vehicle with its rider, kg: from a kick scooter to a van.
const VEHICLE_MASS_KG: Limit = Limit::new("vehicle_mass_kg", Closed(10.0), Closed(5000.0));
const AIR_DENSITY_KG_M3: Limit = Limit::new("air_density_kg_m3", Closed(0.0), Closed(10.0));
const DRAG_AREA_M2: Limit = Limit::new("drag_area_m2", Closed(0.0), Closed(10.0));
const ROLLING_COEFFICIENT: Limit = Limit::new("rolling_coefficient", Closed(0.0), Closed(1.0));
const GRADE_DEG: Limit = Limit::new("grade_deg", Open(-45.0), Open(45.0));
const GRAVITY_M_S2: Limit = Limit::new("gravity_m_s2", Closed(0.0), Closed(30.0));

/// A wheel's radius, mm.
const fn wheel(key: &'static str) -> Limit {
    Limit::new(key, Closed(50.0), Closed(2000.0))
}

/// A rotating part's inertia, kg·m².
const fn part_inertia(key: &'static str) -> Limit {
    Limit::new(key, Closed(0.0), Closed(100.0))
}

pub(super) fn drive(
    g: &RawGearbox,
    load: Option<&RawLoad>,
    clutch: &crate::physics::Clutch,
    ck: &Checker,
) -> Result<DriveTables, SceneError> {
    let config = match &g.configuration {
        None => Configuration::default(),
        Some(s) => s
            .parse()
            .map_err(|m: String| ck.error("gearbox", "configuration", m))?,
    };
    let mut gearbox = match load {
        Some(RawLoad::Scooter(_) | RawLoad::Cycle(_)) => Gearbox::scooter(),
        _ => Gearbox::paper(),
    };
    if let Some(n1) = g.first_ratio {
        gearbox.first_ratio = n1;
    }
    if let Some(n2) = g.second_ratio {
        gearbox.second_ratio = n2;
    }
    let mut vehicle = None;
    let (drive, duration) = match load {
        None => (
            Drive::Phases(TorquePhase::paper_case()),
            TorquePhase::PAPER_CASE_DURATION_S,
        ),
        Some(RawLoad::Phases { phases }) => phases_of(phases, ck)?,
        Some(RawLoad::Scooter(sc)) => {
            if let Some(key) = super::cycle::cycle_key_given(sc) {
                return Err(ck.error(
                    LOAD,
                    key,
                    "belongs to kind = \"cycle\" (a rider following a trace), not to kind = \"scooter\"".into(),
                ));
            }
            let (scooter, body) = scooter_of(sc, ck)?;
            vehicle = Some(body);
            (Drive::Scooter(scooter), Scooter::PAPER_DURATION_S)
        }
        Some(RawLoad::Cycle(sc)) => {
            let (scooter, body) = scooter_of(sc, ck)?;
            vehicle = Some(body);
            let cycle = super::cycle::cycle(sc, scooter, ck)?;
            let duration = cycle.trace.span().1;
            (Drive::Cycle(Box::new(cycle)), duration)
        }
    };
    let inertia = Inertia {
        vehicle,
        set: (
            g.input_inertia_kg_m2.is_some(),
            g.driven_inertia_kg_m2.is_some(),
        ),
    };
    inertia.apply(&mut gearbox, clutch, config);
    if let Some(i) = g.input_inertia_kg_m2 {
        gearbox.input_inertia = i;
    }
    if let Some(i) = g.driven_inertia_kg_m2 {
        gearbox.driven_inertia = i;
    }
    // Each key's own range first, then the rule between it and the clutch.
    gearbox
        .check()
        .map_err(|e| ck.error("gearbox", e.key, ck.out_of_range(e.value, &e.allowed)))?;
    check_clutch_halves(&gearbox, g, clutch, config, ck)?;
    Ok(DriveTables {
        config,
        gearbox,
        drive,
        duration,
        inertia,
    })
}

/// A shaft's inertia, where the scene gives it, is the whole shaft's, so at least that of the
/// clutch half it carries: the shoe carrier with its shoes on the input shaft in
/// Configuration A (the drum on the driven one), the other way round in B. Below it the shaft
/// is lighter than its own part of the clutch (a driven shaft of 1e-5 kg·m² under a vehicle
/// also made the ride so stiff that it stopped on the step limit after 85 s).
fn check_clutch_halves(
    gearbox: &Gearbox,
    g: &RawGearbox,
    clutch: &crate::physics::Clutch,
    config: Configuration,
    ck: &Checker,
) -> Result<(), SceneError> {
    let carrier = (clutch.carrier_inertia(), "shoe carrier with its shoes");
    let drum = (clutch.params().drum_inertia, "drum");
    let (on_input, on_driven) = match config {
        Configuration::A => (carrier, drum),
        Configuration::B => (drum, carrier),
    };
    for (given, key, value, (half, what)) in [
        (
            g.input_inertia_kg_m2.is_some(),
            "input_inertia_kg_m2",
            gearbox.input_inertia,
            on_input,
        ),
        (
            g.driven_inertia_kg_m2.is_some(),
            "driven_inertia_kg_m2",
            gearbox.driven_inertia,
            on_driven,
        ),
    ] {
        if given && value < half {
            let allowed = format!(
                "at least {half:.4e} kg·m², the {what}, which this shaft carries in Configuration {config:?} (a shaft's inertia includes its clutch half)"
            );
            return Err(ck.error("gearbox", key, ck.out_of_range(value, &allowed)));
        }
    }
    Ok(())
}

fn phases_of(phases: &[RawPhase], ck: &Checker) -> Result<(Drive, f64), SceneError> {
    if phases.is_empty() {
        return Err(ck.error(
            LOAD,
            "phases",
            "needs at least one [[load.phases]] entry with duration_s, input_torque_nm and load_torque_nm".into(),
        ));
    }
    let mut start = 0.0;
    let mut out = Vec::new();
    for (i, p) in phases.iter().enumerate() {
        let table = format!("load.phases.{i}");
        let dur = ck.limit(
            &table,
            PHASE_DURATION_S,
            ck.required(&table, "duration_s", p.duration_s)?,
        )?;
        let input_torque = ck.limit(
            &table,
            INPUT_TORQUE_NM,
            ck.required(&table, "input_torque_nm", p.input_torque_nm)?,
        )?;
        let load_torque = ck.limit(
            &table,
            LOAD_TORQUE_NM,
            ck.required(&table, "load_torque_nm", p.load_torque_nm)?,
        )?;
        out.push(TorquePhase {
            start,
            input_torque,
            load_torque,
        });
        start += dur;
    }
    Ok((Drive::Phases(out), start))
}

/// The scooter drive and the vehicle's mass and rotating parts.
pub(super) fn scooter_of(
    sc: &RawScooter,
    ck: &Checker,
) -> Result<(Scooter, VehicleInertia), SceneError> {
    let given = |limit: Limit, v: Option<f64>| ck.given(LOAD, limit, v);
    let mut s = Scooter::paper();
    let mut body = VehicleInertia::paper();
    if let Some(step) = given(MOTOR_SPEED_STEP_RPM, sc.motor_speed_step_rpm)? {
        s.motor.spacing = rpm_to_rad_s(step);
    }
    if let Some(torque) = &sc.motor_torque_nm {
        if torque.len() < 2 {
            return Err(ck.error(
                LOAD,
                "motor_torque_nm",
                format!("has {} value: a table needs at least 2", torque.len()),
            ));
        }
        for (i, &t) in torque.iter().enumerate() {
            if !MOTOR_TORQUE_NM.allows(t) {
                return Err(ck.error(
                    LOAD,
                    "motor_torque_nm",
                    format!(
                        "motor_torque_nm[{i}] = {} is out of range: allowed {}",
                        crate::units::fmt_num(t),
                        MOTOR_TORQUE_NM.allowed()
                    ),
                ));
            }
        }
        s.motor = MotorMap {
            spacing: s.motor.spacing,
            torque: torque.clone(),
        };
    }
    if let Some(m) = given(VEHICLE_MASS_KG, sc.vehicle_mass_kg)? {
        s.vehicle_mass = m;
        body.vehicle_mass = m;
    }
    if let Some(r) = given(wheel("rear_wheel_radius_mm"), sc.rear_wheel_radius_mm)? {
        s.rear_wheel_radius = mm_to_m(r);
        body.rear_radius = mm_to_m(r);
    }
    if let Some(r) = given(wheel("front_wheel_radius_mm"), sc.front_wheel_radius_mm)? {
        body.front_radius = mm_to_m(r);
    }
    for (key, value, dst) in [
        (
            "input_shaft_inertia_kg_m2",
            sc.input_shaft_inertia_kg_m2,
            &mut body.input_shaft,
        ),
        (
            "motor_inertia_kg_m2",
            sc.motor_inertia_kg_m2,
            &mut body.motor,
        ),
        (
            "rear_wheel_inertia_kg_m2",
            sc.rear_wheel_inertia_kg_m2,
            &mut body.rear_wheel,
        ),
        (
            "front_wheel_inertia_kg_m2",
            sc.front_wheel_inertia_kg_m2,
            &mut body.front_wheel,
        ),
    ] {
        if let Some(v) = given(part_inertia(key), value)? {
            *dst = v;
        }
    }
    if let Some(v) = given(AIR_DENSITY_KG_M3, sc.air_density_kg_m3)? {
        s.air_density = v;
    }
    if let Some(v) = given(DRAG_AREA_M2, sc.drag_area_m2)? {
        s.drag_area = v;
    }
    if let Some(v) = given(ROLLING_COEFFICIENT, sc.rolling_coefficient)? {
        s.rolling_coefficient = v;
    }
    if let Some(v) = given(GRADE_DEG, sc.grade_deg)? {
        s.grade = deg_to_rad(v);
    }
    if let Some(v) = given(GRAVITY_M_S2, sc.gravity_m_s2)? {
        s.gravity = v;
    }
    Ok((s, body))
}
