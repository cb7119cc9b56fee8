//! One report of a run, in display units: the shape of `run --summary-json`, built once from a
//! run's [`RunSummary`] and its scene. The JSON, the terminal text, the recording's Markdown
//! summary and a sweep's CSV columns all read it; no renderer converts units of its own.

use serde::Serialize;

use crate::physics::k_to_c;
use crate::scene::Scenario;
use crate::sim::{self, Event, EventKind, RunSummary, System, WearLife};
use crate::units::{
    fmt_num, j_to_kj, m_s_to_km_h, m_to_km, m_to_mm, m3_to_mm3, mm_to_um, n_per_m_to_n_per_mm,
    rad_s_to_rpm, rad_to_deg,
};

/// A run in display units: rpm, °C, mm, km, km/h; energies in J.
#[derive(Debug, Clone, Serialize)]
pub struct RunReport {
    /// The scene and its overrides.
    pub scene: SceneInfo,
    /// The design simulated.
    pub design: DesignInfo,
    /// The shafts' inertias and where they come from.
    pub vehicle: VehicleInfo,
    /// "A" or "B".
    pub config: &'static str,
    /// The first lock-up, if any.
    pub full_engagement: Option<Engagement>,
    /// Every event.
    pub events: Vec<EventRow>,
    /// The energy balance, J, and whether it closes.
    pub energy_j: EnergyReport,
    /// Accepted integrator steps.
    pub steps: u64,
    /// Rejected integrator steps.
    pub rejected_steps: u64,
    /// Frames written to the recording.
    pub frames_logged: u64,
    /// How the rider followed the trace, on a drive cycle.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub cycle: Option<CycleReport>,
    /// Where the slip heat went.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub thermal: Option<ThermalReport>,
    /// How much lining wore away.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub wear: Option<WearReport>,
    /// How the run shifted.
    pub shifts: ShiftsReport,
    /// When the slip reversed with the shoes on the drum at their release speed, pressing with
    /// next to nothing, so that what follows is set by rounding, not by the model
    /// ([`RunReport::reversal_warning`]), s. Left out where there is none.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub reversals_at_release_s: Vec<f64>,
    /// What the text and Markdown say beyond the JSON.
    #[serde(skip)]
    pub extra: Extra,
}

/// The scene of a run.
#[derive(Debug, Clone, Serialize)]
pub struct SceneInfo {
    /// Its title.
    pub name: String,
    /// The `--set` overrides, as given.
    pub overrides: Vec<String>,
}

/// The design of a run.
#[derive(Debug, Clone, Serialize)]
pub struct DesignInfo {
    /// "A" or "B".
    pub config: &'static str,
    /// Shoe mass, kg.
    pub shoe_mass_kg: f64,
    /// Nominal spring preload, N.
    pub spring_preload_n: f64,
    /// Spring rate, N/mm.
    pub spring_rate_n_per_mm: f64,
    /// Geometry scale.
    pub geo_scale: f64,
}

/// The energy balance of a run, J, and whether it closes to [`sim::ENERGY_TOLERANCE`] of its
/// largest flow.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct EnergyReport {
    /// The balance.
    #[serde(flatten)]
    pub energy: sim::Energy,
    /// Whether it closes.
    pub closes: bool,
}

/// The shafts' inertias of a run, where they come from, and what they weigh at the road.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct VehicleInfo {
    /// I1, kg·m².
    pub input_inertia_kg_m2: f64,
    /// I2, kg·m².
    pub driven_inertia_kg_m2: f64,
    /// "derived" (from the vehicle) or "set" (by the scene).
    pub inertia_source: &'static str,
    /// The vehicle with rider, kg (vehicle loads).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub vehicle_mass_kg: Option<f64>,
    /// The equivalent mass at the road in first gear, (I1·n1² + I2·n2²)/r_r², kg.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub equivalent_mass_first_kg: Option<f64>,
    /// The equivalent mass at the road in second gear, (I1 + I2)·n2²/r_r², kg.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub equivalent_mass_second_kg: Option<f64>,
}

impl VehicleInfo {
    /// The inertias of `sys`, a system of `scenario`.
    pub fn of(scenario: &Scenario, sys: &System) -> Self {
        let g = &sys.gearbox;
        let vehicle = scenario.inertia.vehicle;
        let masses = vehicle.map(|v| {
            v.equivalent_masses(
                g.input_inertia,
                g.driven_inertia,
                g.first_ratio,
                g.second_ratio,
            )
        });
        VehicleInfo {
            input_inertia_kg_m2: g.input_inertia,
            driven_inertia_kg_m2: g.driven_inertia,
            inertia_source: scenario.inertia.source(),
            vehicle_mass_kg: vehicle.map(|v| v.vehicle_mass),
            equivalent_mass_first_kg: masses.map(|m| m.0),
            equivalent_mass_second_kg: masses.map(|m| m.1),
        }
    }

    /// One line for people: the inertias, where they come from, what they weigh at the road.
    pub fn line(&self) -> String {
        let mut l = format!(
            "inertias: I1 = {} kg·m², I2 = {} kg·m², {}",
            fmt_sig(self.input_inertia_kg_m2),
            fmt_sig(self.driven_inertia_kg_m2),
            if self.inertia_source == "derived" {
                "derived from the vehicle"
            } else {
                "set in the scene"
            }
        );
        if let (Some(m), Some(m1), Some(m2)) = (
            self.vehicle_mass_kg,
            self.equivalent_mass_first_kg,
            self.equivalent_mass_second_kg,
        ) {
            l += &format!(
                " ({} kg with rider weighs {m1:.0} kg at the road in first gear, {m2:.0} kg in second)",
                fmt_num(m)
            );
        }
        l
    }
}

/// A number to 4 significant figures, for people.
fn fmt_sig(x: f64) -> String {
    fmt_num(format!("{x:.3e}").parse().unwrap_or(x))
}

/// The first lock-up.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct Engagement {
    /// When, s.
    pub t_s: f64,
    /// Input speed, rpm.
    pub input_rpm: f64,
}

/// One event.
#[derive(Debug, Clone, Serialize)]
pub struct EventRow {
    /// Its snake_case name.
    pub kind: &'static str,
    /// When, s.
    pub t_s: f64,
    /// Input speed, rpm.
    pub input_rpm: f64,
    /// Driven speed, rpm.
    pub driven_rpm: f64,
}

/// The `cycle` object of a drive cycle's report.
#[derive(Debug, Clone, Serialize)]
pub struct CycleReport {
    /// The trace's name.
    pub trace: String,
    /// Simulated time, s.
    pub duration_s: f64,
    /// Distance ridden, km.
    pub distance_km: f64,
    /// Distance of the trace over the same time, km.
    pub trace_distance_km: f64,
    /// RMS of v − v_trace, km/h.
    pub speed_error_rms_km_h: f64,
    /// Largest |v − v_trace|, km/h.
    pub speed_error_max_km_h: f64,
    /// Time more than the tolerance off the trace, s.
    pub time_missed_s: f64,
    /// Upshift starts.
    pub upshifts: usize,
    /// Lock-ups.
    pub lock_ups: usize,
    /// Break-aways.
    pub break_aways: usize,
    /// Downshifts.
    pub downshifts: usize,
    /// Vehicle stops.
    pub stops: usize,
    /// Time slipping with the shoes on the drum, s.
    pub slip_time_s: f64,
    /// Time the vehicle rolled backwards, s.
    pub roll_back_s: f64,
    /// Clutch heat, J.
    pub clutch_heat_j: f64,
    /// Work of the wheel brake, J.
    pub brake_work_j: f64,
    /// Input work per km ridden, J/km.
    pub energy_per_km_j: f64,
    /// Each lap of the trace (`load.laps`; one for a trace ridden once).
    pub laps: Vec<LapReport>,
}

/// One lap of `cycle.laps` (J, s, km, °C).
#[derive(Debug, Clone, Copy, Serialize)]
pub struct LapReport {
    /// When the lap starts, s.
    pub start_s: f64,
    /// When it ends, s.
    pub end_s: f64,
    /// Distance ridden in the lap, km.
    pub distance_km: f64,
    /// Slip heat in the lap, J.
    pub clutch_heat_j: f64,
    /// Time slipping with the shoes on the drum, s.
    pub slip_time_s: f64,
    /// Highest drum temperature in the lap, °C.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub drum_peak_c: Option<f64>,
    /// Highest shoe temperature in the lap, °C.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub shoe_peak_c: Option<f64>,
    /// Highest friction-interface temperature in the lap, °C.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub interface_peak_c: Option<f64>,
    /// The drum's temperature at the lap's end, °C.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub drum_end_c: Option<f64>,
    /// The shoes' temperature at the lap's end, °C.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub shoe_end_c: Option<f64>,
}

impl LapReport {
    fn of(l: &sim::LapSummary) -> Self {
        let t = l.temperatures;
        LapReport {
            start_s: l.start,
            end_s: l.end,
            distance_km: m_to_km(l.distance),
            clutch_heat_j: l.clutch_heat,
            slip_time_s: l.slip_time,
            drum_peak_c: t.map(|t| k_to_c(t.drum_peak)),
            shoe_peak_c: t.map(|t| k_to_c(t.shoe_peak)),
            interface_peak_c: t.map(|t| k_to_c(t.interface_peak)),
            drum_end_c: t.map(|t| k_to_c(t.drum_end)),
            shoe_end_c: t.map(|t| k_to_c(t.shoe_end)),
        }
    }
}

/// The `thermal` object: where the slip heat went (J, °C, s).
#[derive(Debug, Clone, Copy, Serialize)]
pub struct ThermalReport {
    /// The slip heat, J.
    pub heat_in_j: f64,
    /// Heat stored at the end since the start (above ambient from a cold start), J.
    pub stored_j: f64,
    /// Heat cooled to ambient, J.
    pub cooled_j: f64,
    /// heat_in − stored − cooled, J.
    pub residual_j: f64,
    /// Highest drum temperature, °C.
    pub drum_peak_c: f64,
    /// Highest shoe (lining bulk) temperature, °C.
    pub shoe_peak_c: f64,
    /// Highest friction-interface temperature, °C: the rating, fade and wear are read here.
    pub interface_peak_c: f64,
    /// Drum temperature at the end, °C.
    pub drum_final_c: f64,
    /// Lining temperature at the end, °C.
    pub shoe_final_c: f64,
    /// Time the friction interface spent above the lining's rating, s.
    pub time_over_limit_s: f64,
    /// The most the lining's node ran above the friction interface while slipping, K (0 when
    /// it never did; above 0.5 K the text summary warns).
    pub interface_below_lining_k: f64,
}

/// The `wear` object: how much lining the run wore away, and how long it lasts at that rate.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct WearReport {
    /// Wear volume of all linings, mm³.
    pub volume_mm3: f64,
    /// Deepest wear on a lining, mm.
    pub max_depth_mm: f64,
    /// Where it is, deg from the line O→pin.
    pub max_depth_angle_deg: f64,
    /// Wear at the lining's toe, mm.
    pub toe_depth_mm: f64,
    /// Launches like this one to the wear limit (scenes without a trace).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub life_launches: Option<f64>,
    /// Km of this cycle to the wear limit (drive cycles).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub life_km: Option<f64>,
}

/// A mean and a maximum, with how many values they summarise.
#[derive(Debug, Clone, Copy, Serialize, PartialEq)]
pub struct MeanMax {
    /// How many.
    pub count: usize,
    /// Their mean.
    pub mean: f64,
    /// The largest.
    pub max: f64,
}

/// The largest and the mean magnitude of a list of signed steps.
#[derive(Debug, Clone, Copy, Serialize, PartialEq)]
pub struct AbsStats {
    /// How many.
    pub count: usize,
    /// The largest |step|.
    pub max_abs: f64,
    /// The mean |step|.
    pub mean_abs: f64,
}

/// The largest of a list of non-negative values.
#[derive(Debug, Clone, Copy, Serialize, PartialEq)]
pub struct MaxOnly {
    /// How many.
    pub count: usize,
    /// The largest.
    pub max: f64,
}

/// The acceleration figures of the shifts, in the vehicle's m/s² where there is a vehicle,
/// else the driven shaft's rad/s² (the key's suffix says which).
#[derive(Debug, Clone, Copy, Serialize, PartialEq)]
pub struct ShiftAccels {
    /// Acceleration just after minus just before each lock-up: a rigid driveline's shift shock.
    pub lock_up_accel_step: Option<AbsStats>,
    /// How far the acceleration drops during an upshift below its value at the upshift's start.
    pub upshift_accel_dip: Option<MaxOnly>,
    /// Acceleration just after minus just before each downshift.
    pub downshift_accel_step: Option<AbsStats>,
}

/// The `shifts` object: counts, durations and acceleration steps of the run's shifts, from its
/// located events (docs/physics.md, "Shift quality").
#[derive(Debug, Clone, Copy, Serialize, PartialEq)]
pub struct ShiftsReport {
    /// Upshift starts.
    pub upshifts: usize,
    /// Downshifts.
    pub downshifts: usize,
    /// Upshift start → lock-up, s (the upshifts that lock up).
    pub upshift_duration_s: Option<MeanMax>,
    /// Break-away → downshift, s.
    pub downshift_duration_s: Option<MeanMax>,
    /// Lock-up step, vehicle, m/s².
    #[serde(skip_serializing_if = "Option::is_none")]
    pub lock_up_accel_step_m_s2: Option<AbsStats>,
    /// Upshift dip, vehicle, m/s².
    #[serde(skip_serializing_if = "Option::is_none")]
    pub upshift_accel_dip_m_s2: Option<MaxOnly>,
    /// Downshift step, vehicle, m/s².
    #[serde(skip_serializing_if = "Option::is_none")]
    pub downshift_accel_step_m_s2: Option<AbsStats>,
    /// Lock-up step, driven shaft, rad/s² (no vehicle).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub lock_up_accel_step_rad_s2: Option<AbsStats>,
    /// Upshift dip, driven shaft, rad/s² (no vehicle).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub upshift_accel_dip_rad_s2: Option<MaxOnly>,
    /// Downshift step, driven shaft, rad/s² (no vehicle).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub downshift_accel_step_rad_s2: Option<AbsStats>,
}

impl ShiftsReport {
    /// The report of `s`; `per_driven` is the vehicle's speed per rad/s of the driven shaft
    /// (m), `None` without a vehicle.
    pub fn of(s: &sim::ShiftSummary, per_driven: Option<f64>) -> Self {
        let scale = per_driven.unwrap_or(1.0);
        let mean_max = |v: &[f64]| {
            let st = sim::Stat::of(v);
            (st.count > 0).then_some(MeanMax {
                count: st.count,
                mean: st.mean,
                max: st.max,
            })
        };
        let abs = |v: &[f64]| {
            let a: Vec<f64> = v.iter().map(|x| (x * scale).abs()).collect();
            let st = sim::Stat::of(&a);
            (st.count > 0).then_some(AbsStats {
                count: st.count,
                max_abs: st.max,
                mean_abs: st.mean,
            })
        };
        let dips: Vec<f64> = s.upshift_dips.iter().map(|x| x * scale).collect();
        let dip = sim::Stat::of(&dips);
        let accels = ShiftAccels {
            lock_up_accel_step: abs(&s.lock_up_steps()),
            upshift_accel_dip: (dip.count > 0).then_some(MaxOnly {
                count: dip.count,
                max: dip.max,
            }),
            downshift_accel_step: abs(&s.downshift_steps()),
        };
        let (vehicle, shaft) = match per_driven {
            Some(_) => (Some(accels), None),
            None => (None, Some(accels)),
        };
        ShiftsReport {
            upshifts: s.upshifts,
            downshifts: s.downshifts,
            upshift_duration_s: mean_max(&s.upshift_durations),
            downshift_duration_s: mean_max(&s.downshift_durations),
            lock_up_accel_step_m_s2: vehicle.and_then(|a| a.lock_up_accel_step),
            upshift_accel_dip_m_s2: vehicle.and_then(|a| a.upshift_accel_dip),
            downshift_accel_step_m_s2: vehicle.and_then(|a| a.downshift_accel_step),
            lock_up_accel_step_rad_s2: shaft.and_then(|a| a.lock_up_accel_step),
            upshift_accel_dip_rad_s2: shaft.and_then(|a| a.upshift_accel_dip),
            downshift_accel_step_rad_s2: shaft.and_then(|a| a.downshift_accel_step),
        }
    }

    /// The vehicle's (m/s²) or else the driven shaft's (rad/s²) acceleration figures.
    pub fn accels(&self) -> (ShiftAccels, &'static str) {
        if self.lock_up_accel_step_rad_s2.is_some()
            || self.upshift_accel_dip_rad_s2.is_some()
            || self.downshift_accel_step_rad_s2.is_some()
        {
            (
                ShiftAccels {
                    lock_up_accel_step: self.lock_up_accel_step_rad_s2,
                    upshift_accel_dip: self.upshift_accel_dip_rad_s2,
                    downshift_accel_step: self.downshift_accel_step_rad_s2,
                },
                "rad/s²",
            )
        } else {
            (
                ShiftAccels {
                    lock_up_accel_step: self.lock_up_accel_step_m_s2,
                    upshift_accel_dip: self.upshift_accel_dip_m_s2,
                    downshift_accel_step: self.downshift_accel_step_m_s2,
                },
                "m/s²",
            )
        }
    }

    /// One acceleration figure picked by `pick` with its unit, or "–".
    pub fn accel_text(&self, pick: impl Fn(&ShiftAccels) -> Option<f64>) -> String {
        let (a, unit) = self.accels();
        pick(&a).map_or("–".into(), |v| format!("{v:.2} {unit} max"))
    }

    /// One line for a person: `shifts: 1 up in 1.80 s, 1 down 0.52 s after break-away; lock-up
    /// step 2.31 m/s², upshift dip 0.40 m/s², downshift step 1.10 m/s²`.
    pub fn line(&self) -> String {
        let (a, unit) = self.accels();
        let mut t = format!("shifts: {} up", self.upshifts);
        if let Some(d) = self.upshift_duration_s {
            t += &format!(
                " ({} locking up after {:.2} s mean, {:.2} s max)",
                d.count, d.mean, d.max
            );
        }
        t += &format!(", {} down", self.downshifts);
        if let Some(d) = self.downshift_duration_s {
            t += &format!(" ({:.2} s mean after break-away)", d.mean);
        }
        let mut parts = Vec::new();
        if let Some(x) = a.lock_up_accel_step {
            parts.push(format!("lock-up step max {:.2} {unit}", x.max_abs));
        }
        if let Some(x) = a.upshift_accel_dip {
            parts.push(format!("upshift dip max {:.2} {unit}", x.max));
        }
        if let Some(x) = a.downshift_accel_step {
            parts.push(format!("downshift step max {:.2} {unit}", x.max_abs));
        }
        if !parts.is_empty() {
            t += &format!("; {}", parts.join(", "));
        }
        t
    }
}

/// What the text and Markdown renderings show beyond the JSON.
#[derive(Debug, Clone, Default)]
pub struct Extra {
    /// The run's title, with its overrides.
    pub title: String,
    /// Every event, with its torques and its sentence.
    pub events: Vec<Event>,
    /// Right-hand-side evaluations.
    pub evaluations: u64,
    /// A drive cycle's trace tolerance and its largest acceleration, km/h and m/s².
    pub trace: Option<(f64, f64)>,
    /// The lining's wear limit and thickness, mm.
    pub lining_mm: Option<(f64, f64)>,
    /// The vehicle's speed per rad/s of the driven shaft, r_r/n2 (m), on a vehicle scene.
    pub speed_per_driven: Option<f64>,
}

/// Above this, a run whose lining ran hotter than its friction interface says so, K (rounding
/// at a lock-up, where the heat falls to zero, stays far below it).
pub const INTERFACE_BELOW_LINING_WARN_K: f64 = 0.5;

/// Up to this many events are listed after a run's summary without `--events`.
pub const EVENTS_LISTED: usize = 20;

impl RunReport {
    /// The report of run `s` of `scenario`.
    pub fn new(scenario: &Scenario, s: &RunSummary) -> Self {
        Self::of(scenario, &scenario.system, s)
    }

    /// The report of run `s` of system `sys`, a design of `scenario` (a sweep's).
    pub fn of(scenario: &Scenario, sys: &System, s: &RunSummary) -> Self {
        let p = sys.clutch.params();
        RunReport {
            scene: SceneInfo {
                name: scenario.name.clone(),
                overrides: scenario.overrides.clone(),
            },
            design: DesignInfo {
                config: s.config.name(),
                shoe_mass_kg: p.shoe_mass,
                spring_preload_n: p.spring_preload,
                spring_rate_n_per_mm: n_per_m_to_n_per_mm(sys.clutch.spring_rate()),
                geo_scale: p.geo_scale,
            },
            vehicle: VehicleInfo::of(scenario, sys),
            config: s.config.name(),
            full_engagement: s.full_engagement.map(|(t, w)| Engagement {
                t_s: t,
                input_rpm: rad_s_to_rpm(w),
            }),
            events: s
                .events
                .iter()
                .map(|e| EventRow {
                    kind: e.kind.name(),
                    t_s: e.t,
                    input_rpm: rad_s_to_rpm(e.input_speed),
                    driven_rpm: rad_s_to_rpm(e.driven_speed),
                })
                .collect(),
            energy_j: EnergyReport {
                energy: s.energy,
                closes: s.energy.closes(),
            },
            steps: s.steps,
            rejected_steps: s.rejected_steps,
            frames_logged: s.frames,
            cycle: CycleReport::of(s),
            thermal: s.thermal.map(|t| ThermalReport {
                heat_in_j: t.heat_in,
                stored_j: t.stored,
                cooled_j: t.cooled,
                residual_j: t.residual,
                drum_peak_c: k_to_c(t.drum_peak),
                shoe_peak_c: k_to_c(t.shoe_peak),
                interface_peak_c: k_to_c(t.interface_peak),
                drum_final_c: k_to_c(t.drum_final),
                shoe_final_c: k_to_c(t.shoe_final),
                time_over_limit_s: t.time_over_limit,
                interface_below_lining_k: t.interface_below_lining,
            }),
            wear: s.wear.map(|w| {
                let (mut life_launches, mut life_km) = (None, None);
                match w.life {
                    Some(WearLife::Launches(n)) => life_launches = Some(n),
                    Some(WearLife::Distance(d)) => life_km = Some(m_to_km(d)),
                    None => {}
                }
                WearReport {
                    volume_mm3: m3_to_mm3(w.volume),
                    max_depth_mm: m_to_mm(w.max_depth),
                    max_depth_angle_deg: rad_to_deg(w.max_depth_angle),
                    toe_depth_mm: m_to_mm(w.toe_depth),
                    life_launches,
                    life_km,
                }
            }),
            shifts: ShiftsReport::of(
                &s.shifts,
                sys.drive.speed_per_driven(sys.gearbox.second_ratio),
            ),
            reversals_at_release_s: s.reversals_at_release.clone(),
            extra: Extra {
                title: scenario.title(),
                events: s.events.clone(),
                evaluations: s.evaluations,
                trace: s
                    .cycle
                    .as_ref()
                    .map(|c| (m_s_to_km_h(c.trace_tolerance), c.trace_max_acceleration)),
                lining_mm: sys
                    .thermal
                    .as_ref()
                    .map(|t| (m_to_mm(t.wear.wear_limit), m_to_mm(t.wear.lining_thickness))),
                speed_per_driven: sys.drive.speed_per_driven(sys.gearbox.second_ratio),
            },
        }
    }

    /// The warning when the energy balance does not close.
    pub fn energy_warning(&self) -> Option<String> {
        let e = &self.energy_j.energy;
        (!self.energy_j.closes).then(|| {
            format!(
                "the energy balance does not close: residual {:.3e} J is {:.1e} of the largest flow ({:.3e} J), more than {:.0e}: energy was lost at a transition or in the integration (a tighter sim.relative_tolerance tells which), so the run's figures are suspect",
                e.residual,
                e.residual.abs() / e.scale().max(1e-300),
                e.scale(),
                sim::ENERGY_TOLERANCE
            )
        })
    }

    /// The run's warnings: the energy balance's, then the reversal's (the text, the Markdown
    /// summary and the terminal each say them).
    pub fn warnings(&self) -> Vec<String> {
        [self.energy_warning(), self.reversal_warning()]
            .into_iter()
            .flatten()
            .collect()
    }

    /// The warning when the slip reversed at the shoes' release speed, with the times.
    pub fn reversal_warning(&self) -> Option<String> {
        let t = &self.reversals_at_release_s;
        let first = t.first()?;
        let more = match t.len() {
            1 => String::new(),
            2 => format!(" (and once more, at {:.4} s)", t[1]),
            n => format!(" (and {} times more, the last at {:.4} s)", n - 1, t[n - 1]),
        };
        Some(format!(
            "the slip reversed at t = {first:.4} s{more} with the shoes on the drum at their release speed, pressing with next to nothing, and the drum now dragging the shaft they ride on: the model has no drag on the shafts, so whether the shoes pull it back up, and when, may be set by rounding and the tolerance, not by the model; the events after it may not be reproducible (docs/physics.md, The shoes' release band)"
        ))
    }

    /// The report as pretty JSON (`run --summary-json`).
    pub fn json(&self) -> serde_json::Result<String> {
        serde_json::to_string_pretty(self)
    }

    /// The report for a person, the answer first: the title, the design and its inertias, the
    /// first lock-up, a cycle's table, heat and wear, the energy balance; then the events: all
    /// of them with `all_events` or when there are at most [`EVENTS_LISTED`], else their
    /// counts.
    pub fn text(&self, all_events: bool) -> String {
        let d = &self.design;
        let mut t = format!("{}\n", self.extra.title);
        t += &format!(
            "design: configuration {}, m = {} kg, F_pre = {} N, k = {} N/mm, geo_scale {}\n",
            d.config,
            fmt_num(d.shoe_mass_kg),
            fmt_num(d.spring_preload_n),
            fmt_num(d.spring_rate_n_per_mm),
            fmt_num(d.geo_scale)
        );
        t += &format!("{}\n", self.vehicle.line());
        t += &match self.full_engagement {
            Some(e) => format!(
                "first lock-up at t = {:.4} s, input {:.1} rpm\n",
                e.t_s, e.input_rpm
            ),
            None => "no lock-up within the operating range\n".to_string(),
        };
        if let Some(c) = &self.cycle {
            t += &format!("{}\n", self.cycle_table(c));
        }
        t += &format!("{}\n", self.shifts.line());
        let thermal = self.thermal_lines();
        if !thermal.is_empty() {
            t += &format!("{}\n", thermal.trim_start_matches('\n'));
        }
        let e = &self.energy_j.energy;
        t += &format!(
            "energy: input {:.1} J, load {:.1} J, brake {:.1} J, kinetic change {:.1} J, clutch heat {:.1} J, residual {:.2e} J",
            e.input, e.load, e.brake, e.kinetic_change, e.clutch_heat, e.residual
        );
        for w in self.warnings() {
            t += &format!("\nwarning: {w}");
        }
        t += &format!("\n{}", self.event_lines(all_events));
        t
    }

    /// The events: a count by kind, then one aligned row per event (time, kind, shaft speeds,
    /// the vehicle's speed on a vehicle scene, τ_req against T_s, and what happened) when
    /// `all` or when there are at most [`EVENTS_LISTED`].
    pub fn event_lines(&self, all: bool) -> String {
        let events = &self.extra.events;
        let mut counts: Vec<(EventKind, usize)> = Vec::new();
        for e in events {
            match counts.iter_mut().find(|(k, _)| *k == e.kind) {
                Some((_, n)) => *n += 1,
                None => counts.push((e.kind, 1)),
            }
        }
        let listed = all || events.len() <= EVENTS_LISTED;
        let mut t = format!(
            "events ({}): {}{}",
            events.len(),
            counts
                .iter()
                .map(|(k, n)| format!("{n} {}", k.label()))
                .collect::<Vec<_>>()
                .join(", "),
            if listed { "" } else { "; --events lists them" }
        );
        if !listed {
            return t;
        }
        for e in events {
            t += &format!(
                "\n  #{:<3} {:>10.4} s  {:<26} input {:>7.1} rpm  driven {:>7.1} rpm",
                e.index,
                e.t,
                e.kind.label(),
                rad_s_to_rpm(e.input_speed),
                rad_s_to_rpm(e.driven_speed),
            );
            if let Some(k) = self.extra.speed_per_driven {
                t += &format!("  {:>5.1} km/h", m_s_to_km_h(k * e.driven_speed));
            }
            t += &format!(
                "  τ_req {:>7.2} N·m, T_s {:>7.2} N·m  {}",
                e.required_torque, e.static_capacity, e.detail
            );
        }
        t
    }

    /// The heat and wear lines of [`RunReport::text`].
    fn thermal_lines(&self) -> String {
        let (Some(t), Some(w)) = (&self.thermal, &self.wear) else {
            return String::new();
        };
        let mut out = format!(
            "\nheat: {:.1} kJ in, {:.1} kJ stored, {:.1} kJ cooled, residual {:.2e} J; peaks: interface {:.0} °C, drum {:.0} °C, shoe {:.0} °C",
            j_to_kj(t.heat_in_j),
            j_to_kj(t.stored_j),
            j_to_kj(t.cooled_j),
            t.residual_j,
            t.interface_peak_c,
            t.drum_peak_c,
            t.shoe_peak_c
        );
        if t.time_over_limit_s > 0.0 {
            out += &format!(
                "; interface over the lining's rated temperature for {:.1} s",
                t.time_over_limit_s
            );
        }
        if t.interface_below_lining_k > INTERFACE_BELOW_LINING_WARN_K {
            out += &format!(
                "\nwarning: the lining ran up to {:.1} K above the friction interface while slipping, where the heat is made: the interface model follows the drum's share of the heat (heat_to_drum_fraction), so the interface's peak, its rating and the wear read there are too low",
                t.interface_below_lining_k
            );
        }
        out += &format!(
            "\nwear: {:.3} mm³, deepest {:.2} µm at {:.0}°",
            w.volume_mm3,
            mm_to_um(w.max_depth_mm),
            w.max_depth_angle_deg
        );
        if let Some(n) = w.life_launches {
            out += &format!(
                "; lining life about {} launches like this one",
                round_life(n)
            );
        }
        if let Some(km) = w.life_km {
            out += &format!("; lining life about {} km of this cycle", round_life(km));
        }
        // The wear model has no floor: say when one run wears more than the lining allows.
        if let Some((limit_mm, thickness_mm)) = self.extra.lining_mm {
            if w.max_depth_mm >= thickness_mm {
                out += &format!(
                    "\nwarning: this run wears {:.2} mm, more than the {} mm lining: it would be worn through",
                    w.max_depth_mm,
                    fmt_num(thickness_mm)
                );
            } else if w.max_depth_mm >= limit_mm {
                out += &format!(
                    "\nwarning: this run wears {:.2} mm, past the {} mm wear limit",
                    w.max_depth_mm,
                    fmt_num(limit_mm)
                );
            }
        }
        out
    }

    /// The cycle's figures as a short table for people.
    fn cycle_table(&self, c: &CycleReport) -> String {
        let (tolerance_km_h, max_accel) = self.extra.trace.unwrap_or_default();
        let mut t = format!(
            "cycle {}: {:.1} s, {:.3} km ridden of {:.3} km traced\n",
            c.trace, c.duration_s, c.distance_km, c.trace_distance_km
        );
        t += &format!(
            "  speed error      RMS {:.2} km/h, max {:.2} km/h; off the trace (> {:.1} km/h) for {:.1} s\n",
            c.speed_error_rms_km_h, c.speed_error_max_km_h, tolerance_km_h, c.time_missed_s
        );
        t += &format!(
            "  shifts           {}, {}, {}, {}, {}\n",
            plural(c.upshifts as u64, "upshift"),
            plural(c.lock_ups as u64, "lock-up"),
            plural(c.break_aways as u64, "break-away"),
            plural(c.downshifts as u64, "downshift"),
            plural(c.stops as u64, "stop")
        );
        t += &format!(
            "  clutch           slipping {:.1} s, heat {:.1} kJ\n",
            c.slip_time_s,
            j_to_kj(c.clutch_heat_j)
        );
        t += &format!(
            "  energy           {:.0} kJ/km drawn; brakes took {:.1} kJ",
            j_to_kj(c.energy_per_km_j),
            j_to_kj(c.brake_work_j)
        );
        if c.laps.len() > 1 {
            t += &format!("\n  {} laps:", c.laps.len());
            for (i, l) in c.laps.iter().enumerate() {
                t += &format!(
                    "\n    lap {:>2}  {:7.1} to {:7.1} s  slipping {:5.1} s, heat {:6.1} kJ",
                    i + 1,
                    l.start_s,
                    l.end_s,
                    l.slip_time_s,
                    j_to_kj(l.clutch_heat_j)
                );
                if let (Some(ti), Some(td)) = (l.interface_peak_c, l.drum_peak_c) {
                    t += &format!("; peaks interface {ti:.0} °C, drum {td:.0} °C");
                }
            }
        }
        if c.roll_back_s > 0.0 {
            t += &format!(
                "\n  the vehicle rolled back for {:.1} s: the drive and the brake could not hold it on the grade",
                c.roll_back_s
            );
        }
        if c.time_missed_s > 0.0 {
            t += &format!(
                "\n  the vehicle cannot follow the whole trace: it asks for up to {max_accel:.2} m/s², and the rider was more than {tolerance_km_h:.1} km/h off for {:.1} s",
                c.time_missed_s
            );
        }
        t
    }

    /// The report as Markdown, for the recording's summary panel.
    pub fn markdown(&self) -> String {
        let mut md = format!(
            "# Run summary: {}\n\nConfiguration **{}**. ",
            self.extra.title, self.config
        );
        match self.full_engagement {
            Some(e) => {
                md += &format!(
                    "First lock-up at **t = {:.3} s, input {:.0} rpm**.\n\n",
                    e.t_s, e.input_rpm
                )
            }
            None => md += "**No lock-up** within the operating range.\n\n",
        }
        for w in self.warnings() {
            md += &format!("**Warning**: {w}.\n\n");
        }
        md += "| # | event | t (s) | input (rpm) | driven (rpm) |\n|---|---|---|---|---|\n";
        for (i, e) in self.events.iter().enumerate() {
            let label = self.extra.events.get(i).map_or(e.kind, |e| e.kind.label());
            md += &format!(
                "| {i} | {label} | {:.4} | {:.1} | {:.1} |\n",
                e.t_s, e.input_rpm, e.driven_rpm
            );
        }
        let en = &self.energy_j.energy;
        md += &format!(
            "\n**Energy (kJ)**: input {:.3}, load {:.3}, brake {:.3}, kinetic change {:.3}, clutch heat {:.3}, residual {:.2e} J ({:.1e} of input).\n\n",
            j_to_kj(en.input),
            j_to_kj(en.load),
            j_to_kj(en.brake),
            j_to_kj(en.kinetic_change),
            j_to_kj(en.clutch_heat),
            en.residual,
            en.residual / en.input.abs().max(1e-300)
        );
        if let Some(t) = &self.thermal {
            md += &format!(
                "**Heat (kJ)**: slip heat {:.3} = stored {:.3} + cooled {:.3} + residual {:.2e} J. Interface peak **{:.0} °C**, drum peak {:.0} °C, shoe peak {:.0} °C; interface over the lining's rating for {:.1} s.\n\n",
                j_to_kj(t.heat_in_j),
                j_to_kj(t.stored_j),
                j_to_kj(t.cooled_j),
                t.residual_j,
                t.interface_peak_c,
                t.drum_peak_c,
                t.shoe_peak_c,
                t.time_over_limit_s
            );
        }
        if let Some(w) = &self.wear {
            md += &format!(
                "**Wear**: {:.3} mm³ over all linings, deepest {:.2} µm at {:.0}° from the pin line.\n\n",
                w.volume_mm3,
                mm_to_um(w.max_depth_mm),
                w.max_depth_angle_deg
            );
        }
        md += &format!(
            "Integrator: {} steps ({} rejected), {} derivative evaluations; {} frames logged.\n",
            self.steps, self.rejected_steps, self.extra.evaluations, self.frames_logged
        );
        md
    }
}

impl CycleReport {
    fn of(s: &RunSummary) -> Option<Self> {
        let c = s.cycle.as_ref()?;
        let km = m_to_km(c.distance);
        Some(CycleReport {
            trace: c.trace.clone(),
            duration_s: c.duration,
            distance_km: km,
            trace_distance_km: m_to_km(c.trace_distance),
            speed_error_rms_km_h: m_s_to_km_h(c.speed_error_rms),
            speed_error_max_km_h: m_s_to_km_h(c.speed_error_max),
            time_missed_s: c.time_missed,
            upshifts: s.count(EventKind::UpshiftStart),
            lock_ups: s.count(EventKind::LockUp),
            break_aways: s.count(EventKind::BreakAway),
            downshifts: s.count(EventKind::Downshift),
            stops: s.count(EventKind::VehicleStop),
            slip_time_s: c.slip_time,
            roll_back_s: c.roll_back_time,
            clutch_heat_j: s.energy.clutch_heat,
            brake_work_j: c.brake_work,
            energy_per_km_j: if km > 0.0 { s.energy.input / km } else { 0.0 },
            laps: c.laps.iter().map(LapReport::of).collect(),
        })
    }
}

/// One line describing an event, for logs and terminals.
pub fn event_line(e: &Event) -> String {
    format!(
        "#{} {} at t = {:.4} s: input {:.1} rpm, driven {:.1} rpm, τ_req {:.2} N·m vs T_s {:.2} N·m — {}",
        e.index,
        e.kind.label(),
        e.t,
        rad_s_to_rpm(e.input_speed),
        rad_s_to_rpm(e.driven_speed),
        e.required_torque,
        e.static_capacity,
        e.detail
    )
}

/// A life estimate to 2 significant figures: its inputs are calibrations, not measurements.
pub fn round_life(x: f64) -> String {
    if !x.is_finite() || x <= 0.0 {
        return fmt_num(x);
    }
    let mag = 10f64.powi(x.log10().floor() as i32 - 1);
    fmt_num((x / mag).round() * mag)
}

/// "1 design", "2 designs": a count with its noun, singular or plural.
pub fn plural(n: impl Into<u64>, noun: &str) -> String {
    let n = n.into();
    if n == 1 {
        format!("1 {noun}")
    } else {
        format!("{n} {noun}s")
    }
}

/// Several runs side by side: one row per figure, one column per run. The rows are the ones a
/// reviewer compares (the first lock-up, the shifts, slip and heat, the peaks and the life).
pub struct Comparison {
    /// The figures' names.
    pub rows: Vec<&'static str>,
    /// Each run's label and its value of every row, as text.
    pub columns: Vec<(String, Vec<String>)>,
}

impl Comparison {
    /// The comparison of `runs` (label, report).
    pub fn of(runs: &[(&str, &RunReport)]) -> Self {
        let mut rows: Vec<&'static str> = vec![
            "configuration",
            "shoe mass",
            "spring preload",
            "first lock-up",
            "upshifts",
            "lock-ups",
            "break-aways",
            "downshifts",
            "upshift time",
            "lock-up step",
            "upshift dip",
            "downshift step",
            "clutch heat",
        ];
        let cycle = runs.iter().any(|(_, r)| r.cycle.is_some());
        let thermal = runs.iter().any(|(_, r)| r.thermal.is_some());
        if cycle {
            rows.extend(["slipping", "energy drawn", "speed error RMS"]);
        }
        if thermal {
            rows.extend(["interface peak", "drum peak", "deepest wear", "lining life"]);
        }
        rows.push("energy balance");
        let columns = runs
            .iter()
            .map(|(label, r)| {
                let count = |k: EventKind| {
                    r.extra
                        .events
                        .iter()
                        .filter(|e| e.kind == k)
                        .count()
                        .to_string()
                };
                let values = rows
                    .iter()
                    .map(|&row| match row {
                        "configuration" => r.design.config.to_string(),
                        "shoe mass" => format!("{} kg", fmt_num(r.design.shoe_mass_kg)),
                        "spring preload" => format!("{} N", fmt_num(r.design.spring_preload_n)),
                        "first lock-up" => r.full_engagement.map_or("none".into(), |e| {
                            format!("{:.0} rpm at {:.2} s", e.input_rpm, e.t_s)
                        }),
                        "upshifts" => count(EventKind::UpshiftStart),
                        "lock-ups" => count(EventKind::LockUp),
                        "break-aways" => count(EventKind::BreakAway),
                        "downshifts" => count(EventKind::Downshift),
                        "upshift time" => r.shifts.upshift_duration_s.map_or("–".into(), |d| {
                            format!("{:.2} s mean, {:.2} max", d.mean, d.max)
                        }),
                        "lock-up step" => r
                            .shifts
                            .accel_text(|a| a.lock_up_accel_step.map(|x| x.max_abs)),
                        "upshift dip" => {
                            r.shifts.accel_text(|a| a.upshift_accel_dip.map(|x| x.max))
                        }
                        "downshift step" => r
                            .shifts
                            .accel_text(|a| a.downshift_accel_step.map(|x| x.max_abs)),
                        "clutch heat" => {
                            format!("{:.1} kJ", j_to_kj(r.energy_j.energy.clutch_heat))
                        }
                        "slipping" => r
                            .cycle
                            .as_ref()
                            .map_or("–".into(), |c| format!("{:.1} s", c.slip_time_s)),
                        "energy drawn" => r.cycle.as_ref().map_or("–".into(), |c| {
                            format!("{:.0} kJ/km", j_to_kj(c.energy_per_km_j))
                        }),
                        "speed error RMS" => r.cycle.as_ref().map_or("–".into(), |c| {
                            format!("{:.2} km/h", c.speed_error_rms_km_h)
                        }),
                        "interface peak" => r
                            .thermal
                            .map_or("–".into(), |t| format!("{:.0} °C", t.interface_peak_c)),
                        "drum peak" => r
                            .thermal
                            .map_or("–".into(), |t| format!("{:.0} °C", t.drum_peak_c)),
                        "deepest wear" => r.wear.map_or("–".into(), |w| {
                            format!("{:.2} µm", mm_to_um(w.max_depth_mm))
                        }),
                        "lining life" => {
                            r.wear
                                .map_or("–".into(), |w| match (w.life_launches, w.life_km) {
                                    (Some(n), _) => format!("{} launches", round_life(n)),
                                    (_, Some(km)) => format!("{} km", round_life(km)),
                                    _ => "–".into(),
                                })
                        }
                        "energy balance" => {
                            if r.energy_j.closes { "closes" } else { "OPEN" }.into()
                        }
                        _ => unreachable!("every row has a value"),
                    })
                    .collect();
                (label.to_string(), values)
            })
            .collect();
        Comparison { rows, columns }
    }

    /// An aligned text table.
    pub fn text(&self) -> String {
        let first = self
            .rows
            .iter()
            .map(|r| r.chars().count())
            .max()
            .unwrap_or(0);
        let widths: Vec<usize> = self
            .columns
            .iter()
            .map(|(l, v)| {
                v.iter()
                    .map(|x| x.chars().count())
                    .chain([l.chars().count()])
                    .max()
                    .unwrap_or(0)
            })
            .collect();
        let pad = |s: &str, w: usize| format!("{s}{}", " ".repeat(w - s.chars().count()));
        let mut t = pad("", first);
        for ((l, _), &w) in self.columns.iter().zip(&widths) {
            t += &format!("  {}", pad(l, w));
        }
        for (i, row) in self.rows.iter().enumerate() {
            t += &format!("\n{}", pad(row, first));
            for ((_, v), &w) in self.columns.iter().zip(&widths) {
                t += &format!("  {}", pad(&v[i], w));
            }
        }
        t.lines().map(str::trim_end).collect::<Vec<_>>().join("\n")
    }

    /// A Markdown table (for the recording's summary view).
    pub fn markdown(&self) -> String {
        let mut md = String::from("| |");
        for (l, _) in &self.columns {
            md += &format!(" {l} |");
        }
        md += "\n|---|";
        md += &"---|".repeat(self.columns.len());
        for (i, row) in self.rows.iter().enumerate() {
            md += &format!("\n| {row} |");
            for (_, v) in &self.columns {
                md += &format!(" {} |", v[i]);
            }
        }
        md + "\n"
    }
}
