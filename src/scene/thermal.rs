//! `[thermal]`, `[thermal.friction]` and `[wear]`: the scene's values over
//! [`ThermalParams::default`] and [`WearParams::default`], converted to SI (°C → K, mm → m,
//! mm³/J → m³/J). The range rules of these tables live here, once.

use super::raw::raw_table;
use super::schema::Kind::{self, Bool, Number, Numbers};
use super::{Checker, SceneError};
use crate::physics::{
    Clutch, Friction, FrictionTable, TableError, Thermal, ThermalParams, WearParams, c_to_k, k_to_c,
};
use crate::units::fmt_num;

raw_table! {
    /// `[thermal]`: the two thermal nodes (docs/thermal.md).
    RawThermal {
        ambient_c: Number => Option<f64>,
        drum_mass_kg: Number => Option<f64>,
        drum_specific_heat_j_per_kg_k: Number => Option<f64>,
        shoe_specific_heat_j_per_kg_k: Number => Option<f64>,
        heat_to_drum_fraction: Number => Option<f64>,
        contact_conductance_w_per_k: Number => Option<f64>,
        drum_cooling_still_w_per_k: Number => Option<f64>,
        drum_cooling_at_10_m_s_w_per_k: Number => Option<f64>,
        shoe_cooling_still_w_per_k: Number => Option<f64>,
        shoe_cooling_at_10_m_s_w_per_k: Number => Option<f64>,
        lining_max_c: Number => Option<f64>,
        initial_drum_c: Number => Option<f64>,
        initial_shoe_c: Number => Option<f64>,
        drum_emissivity: Number => Option<f64>,
        drum_radiating_area_m2: Number => Option<f64>,
        drum_wall_mm: Number => Option<f64>,
        friction: Kind::Table(RawFriction::KEYS) => Option<RawFriction>,
    }
}

raw_table! {
    /// `[thermal.friction]`: μ over the lining's temperature (all three keys needed).
    RawFriction {
        temperature_c: Numbers => Option<Vec<f64>>,
        mu_static: Numbers => Option<Vec<f64>>,
        mu_dynamic: Numbers => Option<Vec<f64>>,
    }
}

raw_table! {
    /// `[wear]`: the lining's wear (docs/thermal.md).
    RawWear {
        specific_wear_mm3_per_j: Number => Option<f64>,
        reference_c: Number => Option<f64>,
        doubling_per_k: Number => Option<f64>,
        lining_thickness_mm: Number => Option<f64>,
        wear_limit_mm: Number => Option<f64>,
        feedback: Bool => Option<bool>,
    }
}

const T: &str = "thermal";

use crate::physics::limits::{Bound::*, Limit};
use crate::units::{m_to_mm, m3_to_mm3, mm_to_m, mm3_per_j_to_m3_per_j};

/// Ambient air, °C: a cold morning to a desert noon.
const AMBIENT_C: Limit = Limit::new("ambient_c", Closed(-40.0), Closed(60.0));
/// The drum, kg: a light bell to a heavy flywheel.
const DRUM_MASS_KG: Limit = Limit::new("drum_mass_kg", Closed(0.05), Closed(100.0));
/// A start temperature, °C: a cold morning to a drum far past any lining's rating.
const fn start_temperature(key: &'static str) -> Limit {
    Limit::new(key, Closed(-40.0), Closed(600.0))
}
/// Emissivity: polished (0.05) to oxidised steel (0.6 to 0.8) and a black body (1).
const DRUM_EMISSIVITY: Limit = Limit::new("drum_emissivity", Closed(0.0), Closed(1.0));
/// The drum's radiating outside, m²: none to a metre square.
const DRUM_RADIATING_AREA_M2: Limit =
    Limit::new("drum_radiating_area_m2", Closed(0.0), Closed(1.0));
/// The drum's wall, mm: sheet steel to a cast flywheel's rim.
const DRUM_WALL_MM: Limit = Limit::new("drum_wall_mm", Closed(0.5), Closed(30.0));
const HEAT_TO_DRUM_FRACTION: Limit = Limit::new("heat_to_drum_fraction", Closed(0.0), Closed(1.0));
/// The most a conductance may be, W/K: a clutch's are below 10; ten times that.
const CONDUCTANCE_MAX: f64 = 100.0;
const LINING_THICKNESS_MM: Limit = Limit::new("lining_thickness_mm", Closed(0.1), Closed(50.0));
const SPECIFIC_WEAR_MM3_PER_J: Limit =
    Limit::new("specific_wear_mm3_per_j", Closed(0.0), Closed(1.0));
const REFERENCE_C: Limit = Limit::new("reference_c", Closed(-40.0), Closed(1000.0));
/// Real linings double their wear every 15 to 30 K (docs/thermal.md §7). Below about 1.5 K
/// the factor 2^((T_i − T_ref)/ΔT) overflows f64 before the interface reaches the model's
/// 1500 °C end (1540 K above the lowest reference, −40 °C: 2^1027 at 1.5 K), and a run ended
/// on a non-finite wear volume instead; from 2 K it stays below 2^770.
const DOUBLING_PER_K: Limit = Limit::new("doubling_per_k", Closed(2.0), Closed(1000.0));

/// A specific heat, J/(kg·K): every solid is between 100 (lead) and 2000 (plastics).
const fn specific_heat(key: &'static str) -> Limit {
    Limit::new(key, Closed(100.0), Closed(1e4))
}

/// A conductance, W/K.
const fn conductance(key: &'static str) -> Limit {
    Limit::new(key, Closed(0.0), Closed(CONDUCTANCE_MAX))
}
const F: &str = "thermal.friction";
const W: &str = "wear";

/// The validated thermal model and wear of a scene whose clutch is `clutch`.
pub(super) fn thermal(
    t: &RawThermal,
    w: &RawWear,
    clutch: &Clutch,
    ck: &Checker,
) -> Result<Thermal, SceneError> {
    Ok(Thermal {
        heat: heat(t, clutch, ck)?,
        wear: wear(w, ck)?,
    })
}

fn heat(t: &RawThermal, clutch: &Clutch, ck: &Checker) -> Result<ThermalParams, SceneError> {
    let d = ThermalParams::default();
    let num = |limit: Limit, v: Option<f64>, dflt: f64| ck.limit(T, limit, v.unwrap_or(dflt));
    let ambient_c = num(AMBIENT_C, t.ambient_c, k_to_c(d.ambient))?;
    let cooling = |still_key: &'static str,
                   still: Option<f64>,
                   fast_key: &'static str,
                   fast: Option<f64>,
                   dflt: crate::physics::Cooling|
     -> Result<crate::physics::Cooling, SceneError> {
        let still = num(conductance(still_key), still, dflt.still)?;
        let fast_limit = Limit::new(
            fast_key,
            ClosedAt(still, still_key),
            Closed(CONDUCTANCE_MAX),
        );
        let at_10_m_s = num(fast_limit, fast, dflt.at_10_m_s.max(still))?;
        Ok(crate::physics::Cooling { still, at_10_m_s })
    };
    let lining_max_c = num(
        Limit::new(
            "lining_max_c",
            OpenAt(ambient_c, "ambient_c"),
            Closed(1000.0),
        ),
        t.lining_max_c,
        k_to_c(d.lining_max),
    )?;
    let initial_drum_c = num(
        start_temperature("initial_drum_c"),
        t.initial_drum_c,
        ambient_c,
    )?;
    let initial_shoe_c = num(
        start_temperature("initial_shoe_c"),
        t.initial_shoe_c,
        ambient_c,
    )?;
    Ok(ThermalParams {
        ambient: c_to_k(ambient_c),
        initial: (t.initial_drum_c.is_some() || t.initial_shoe_c.is_some())
            .then(|| (c_to_k(initial_drum_c), c_to_k(initial_shoe_c))),
        drum_emissivity: num(DRUM_EMISSIVITY, t.drum_emissivity, d.drum_emissivity)?,
        drum_radiating_area: num(
            DRUM_RADIATING_AREA_M2,
            t.drum_radiating_area_m2,
            d.drum_radiating_area,
        )?,
        drum_wall: mm_to_m(num(DRUM_WALL_MM, t.drum_wall_mm, m_to_mm(d.drum_wall))?),
        drum_mass: num(DRUM_MASS_KG, t.drum_mass_kg, d.drum_mass)?,
        drum_specific_heat: num(
            specific_heat("drum_specific_heat_j_per_kg_k"),
            t.drum_specific_heat_j_per_kg_k,
            d.drum_specific_heat,
        )?,
        shoe_specific_heat: num(
            specific_heat("shoe_specific_heat_j_per_kg_k"),
            t.shoe_specific_heat_j_per_kg_k,
            d.shoe_specific_heat,
        )?,
        heat_to_drum_fraction: ck.given(T, HEAT_TO_DRUM_FRACTION, t.heat_to_drum_fraction)?,
        contact_conductance: num(
            conductance("contact_conductance_w_per_k"),
            t.contact_conductance_w_per_k,
            d.contact_conductance,
        )?,
        drum_cooling: cooling(
            "drum_cooling_still_w_per_k",
            t.drum_cooling_still_w_per_k,
            "drum_cooling_at_10_m_s_w_per_k",
            t.drum_cooling_at_10_m_s_w_per_k,
            d.drum_cooling,
        )?,
        shoe_cooling: cooling(
            "shoe_cooling_still_w_per_k",
            t.shoe_cooling_still_w_per_k,
            "shoe_cooling_at_10_m_s_w_per_k",
            t.shoe_cooling_at_10_m_s_w_per_k,
            d.shoe_cooling,
        )?,
        lining_max: c_to_k(lining_max_c),
        friction: t
            .friction
            .as_ref()
            .map(|f| friction(f, clutch, ck))
            .transpose()?,
        ..d
    })
}

fn friction(f: &RawFriction, clutch: &Clutch, ck: &Checker) -> Result<FrictionTable, SceneError> {
    let temperature_c = ck.required(F, "temperature_c", f.temperature_c.as_ref())?;
    let mu_static = ck.required(F, "mu_static", f.mu_static.clone())?;
    let mu_dynamic = ck.required(F, "mu_dynamic", f.mu_dynamic.clone())?;
    let kelvin = temperature_c.iter().map(|&c| c_to_k(c)).collect();
    let table = FrictionTable::new(kelvin, mu_static, mu_dynamic).map_err(|e| {
        let key = match &e {
            TableError::Empty | TableError::Unsorted { .. } => "temperature_c",
            TableError::Length { key, .. } | TableError::Value { key, .. } => key,
        };
        ck.error(F, key, e.to_string())
    })?;
    if let Some((i, kind, mu)) = table.self_locking_point(clutch) {
        let key = match kind {
            Friction::Static => "mu_static",
            Friction::Dynamic => "mu_dynamic",
        };
        return Err(ck.error(
            F,
            key,
            format!(
                "{key}[{i}] = {} makes an energizing shoe self-lock: allowed below μ* = a·I_N/I_F = {:.4} for this clutch",
                fmt_num(mu),
                clutch.self_lock_mu()
            ),
        ));
    }
    Ok(table)
}

fn wear(w: &RawWear, ck: &Checker) -> Result<WearParams, SceneError> {
    let d = WearParams::default();
    let num = |limit: Limit, v: Option<f64>, dflt: f64| ck.limit(W, limit, v.unwrap_or(dflt));
    let thickness_mm = num(
        LINING_THICKNESS_MM,
        w.lining_thickness_mm,
        m_to_mm(d.lining_thickness),
    )?;
    let wear_limit = Limit::new(
        "wear_limit_mm",
        Open(0.0),
        ClosedAt(thickness_mm, "lining_thickness_mm"),
    );
    Ok(WearParams {
        specific_wear: mm3_per_j_to_m3_per_j(num(
            SPECIFIC_WEAR_MM3_PER_J,
            w.specific_wear_mm3_per_j,
            m3_to_mm3(d.specific_wear),
        )?),
        reference: c_to_k(num(REFERENCE_C, w.reference_c, k_to_c(d.reference))?),
        doubling: num(DOUBLING_PER_K, w.doubling_per_k, d.doubling)?,
        lining_thickness: mm_to_m(thickness_mm),
        wear_limit: mm_to_m(num(
            wear_limit,
            w.wear_limit_mm,
            m_to_mm(d.wear_limit).min(thickness_mm),
        )?),
        feedback: w.feedback.unwrap_or(d.feedback),
    })
}
