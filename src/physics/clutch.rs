//! The three-shoe centrifugal clutch, quasi-static (physics.md §1–2 and §6).
//!
//! Each shoe is a rigid body hinged at its pin A, a distance `a` from the clutch centre O. It turns
//! with its carrier at the carrier's absolute speed ω_s. Centrifugal force swings it out against a
//! spring (linked to the neighbouring shoe) and a rubber damper block; once the lining touches the
//! drum the remaining moment presses it on, and the long-shoe drum-brake theory (Shigley ch. 16)
//! turns that moment into a peak pressure and a friction torque.
//!
//! Everything here is SI: metres, kilograms, seconds, radians, newtons. Angles θ of the lining are
//! measured at O from the line O→A.

use std::f64::consts::PI;

use super::limits;
use crate::units::{deg_to_rad, fmt_num, m_to_mm, mm_to_m, n_per_m_to_n_per_mm, rad_to_deg};

/// Whether friction helps (energizing, leading shoe) or fights (de-energizing, trailing shoe)
/// the applied moment that presses a shoe against the drum.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum ShoeAction {
    /// Self-energizing shoe, ε = +1: the friction moment adds to the applied moment.
    Energizing,
    /// Self-de-energizing shoe, ε = −1: the friction moment opposes the applied moment.
    Deenergizing,
}

impl ShoeAction {
    /// The sign ε of the friction moment in the shoe equilibrium ΔM = M_N − ε·M_f.
    pub fn epsilon(self) -> f64 {
        match self {
            ShoeAction::Energizing => 1.0,
            ShoeAction::Deenergizing => -1.0,
        }
    }
}

/// Which friction coefficient applies: sticking (static) or sliding (dynamic).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Friction {
    /// μ_s: the capacity of a clutch that is stuck.
    Static,
    /// μ_d: the torque of a clutch that slips.
    Dynamic,
}

/// Corrections of the source's physics (physics.md §6). All default to off, which reproduces the
/// authors' model and their published numbers.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Corrections {
    /// Use the spring arm from virtual work on the linkage, dL/dφ = r_s1 − r_s2, instead of the
    /// source's r_s1 + r_s2.
    pub virtual_work_spring_arm: bool,
    /// Treat the rubber block as Coulomb friction that carries no moment once the shoe rests on
    /// the drum (the source keeps applying F_rbr·d in contact). This makes the pressure jump at
    /// contact: the torque is no longer continuous there.
    pub rubber_block_released_in_contact: bool,
    /// Let the rubber block oppose the shoe's motion both ways, so a shoe that touched the drum
    /// leaves it only at sqrt((F_spr,c·arm − F_rbr·d)/(m·r_cm·c)), below the contact speed.
    ///
    /// The block is a Coulomb element that changes its force only as much as equilibrium needs:
    /// while the linings press on the drum it still carries the force it had when the shoe
    /// arrived (opposing the outward swing), so the pressing moment and torque are those of the
    /// default model; below ω_e it unloads and reverses while the shoe rests on the drum with zero
    /// pressure, until it reaches −F_rbr at the release speed. The switch thus moves the shoe's
    /// contact state and its `shoe_release` event, not the torque.
    pub disengagement_hysteresis: bool,
    /// Scale the spring linkage's four lengths with `geo_scale` like every other length of the
    /// clutch. The source keeps them (its grid at 0.95 and 0.975 did so), which limits
    /// `geo_scale` to where the linkage's triangle still closes: 0.735 to 1.048 for its clutch.
    pub scaled_linkage: bool,
}

/// The spring linkage between a shoe and its neighbour (physics.md §1): the spring's own
/// installation, which the geometry scale leaves as it is unless
/// [`Corrections::scaled_linkage`]. Metres.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Linkage {
    /// L_A: the shoe's own spring anchor S1 to its pin A.
    pub own_anchor: f64,
    /// L_B: the neighbour's anchor S2 (on its heel) to the neighbouring pin B.
    pub neighbour_anchor: f64,
    /// |A S2|: pin A to the neighbour's anchor S2, at rest.
    pub pin_to_neighbour_anchor: f64,
    /// L0: the spring's length at rest (installed, pre-extended).
    pub rest_length: f64,
}

impl Linkage {
    /// The source's linkage: L_A = 52 mm, L_B = 12.5 mm, |A S2| = 71 mm, L0 = 38 mm.
    pub fn paper() -> Self {
        Linkage {
            own_anchor: mm_to_m(52.0),
            neighbour_anchor: mm_to_m(12.5),
            pin_to_neighbour_anchor: mm_to_m(71.0),
            rest_length: mm_to_m(38.0),
        }
    }
}

/// How the spring extension at contact is found.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum SpringExtension {
    /// From the linkage trigonometry of physics.md §2.
    Linkage(Linkage),
    /// Given directly (m, nominal, scaled with the geometry): for clutches whose linkage is not
    /// known. The extension is taken as proportional to the shoe's swing angle.
    AtContact(f64),
}

/// The clutch as specified: nominal (geometry scale 1) dimensions in SI units, plus the scale.
///
/// [`ClutchParams::paper`] gives the source's clutch; [`Clutch::new`] validates it and derives
/// everything else.
#[derive(Debug, Clone, PartialEq)]
pub struct ClutchParams {
    /// n: number of shoes.
    pub shoes: u32,
    /// m: mass of one shoe, kg.
    pub shoe_mass: f64,
    /// b: lining width, m.
    pub lining_width: f64,
    /// θ1: heel angle of the lining at O from O→A, rad.
    pub lining_start: f64,
    /// θ2: toe angle of the lining at O from O→A, rad.
    pub lining_end: f64,
    /// a: pin A to the clutch centre O, m.
    pub pin_radius: f64,
    /// r_cm: shoe centre of mass to O, m.
    pub shoe_cm_radius: f64,
    /// c: perpendicular distance from the pin to the line of the centrifugal force, m.
    pub centrifugal_arm: f64,
    /// r_s1: perpendicular distance from the pin to the shoe's own spring force line, m.
    pub spring_arm_own: f64,
    /// r_s2: perpendicular distance from the pin to the neighbour spring's force line, m.
    pub spring_arm_neighbour: f64,
    /// F_rbr: friction force of the rubber damper block, N.
    pub rubber_block_force: f64,
    /// d: perpendicular distance from the pin to the rubber-block friction force, m.
    pub rubber_block_arm: f64,
    /// r: drum inner radius, m.
    pub drum_radius: f64,
    /// μ_s: static friction coefficient of lining on drum.
    pub mu_static: f64,
    /// μ_d: dynamic friction coefficient of lining on drum.
    pub mu_dynamic: f64,
    /// F_pre: nominal spring preload at geometry scale 1, N.
    pub spring_preload: f64,
    /// k: spring rate, N/m. `None` couples it to the preload as the source does: k = F_pre/δ0.
    pub spring_rate: Option<f64>,
    /// δ0: spring pre-extension at rest, m.
    pub spring_pre_extension: f64,
    /// x_max: shoe body toe to drum at rest, m.
    pub body_clearance: f64,
    /// g: lining clearance to the drum at the toe, at rest, m.
    pub lining_gap: f64,
    /// Geometry scale: multiplies every clutch length (not the linkage) and F_rbr.
    pub geo_scale: f64,
    /// Where the spring extension at contact comes from.
    pub spring_extension: SpringExtension,
    /// Corrections of the source's physics, all off by default.
    pub corrections: Corrections,
    /// The shoe carrier without its shoes (hub and plate), about the clutch axis, kg·m².
    pub carrier_inertia: f64,
    /// The drum (clutch bell) about the clutch axis, kg·m².
    pub drum_inertia: f64,
}

/// The shoe carrier's hub and plate without the shoes, kg·m²: an estimate for the source's
/// clutch (a steel plate of about 0.3 kg out to the pins at 46 mm, a hub; 0.34e-3 to 0.64e-3
/// kg·m²). The source gives no value; its model has no separate clutch halves.
pub const CARRIER_INERTIA_KG_M2: f64 = 0.5e-3;

/// The drum about its axis, kg·m²: the 0.7 kg steel bell of `[thermal]` (a 3 mm wall, 28 mm
/// deep, at the 72.5 mm bore: 0.31 kg and 1.7e-3 kg·m²; a 3 mm face: 0.40 kg and 1.2e-3
/// kg·m²), from its geometry; an estimate.
pub const DRUM_INERTIA_KG_M2: f64 = 2.8e-3;

impl ClutchParams {
    /// The source's clutch (physics.md §1: Lin & Lin's Table 1 completed from their MATLAB code)
    /// with the shoe mass and preload of its worked example, m = 0.1 kg and F_pre = 100 N.
    pub fn paper() -> Self {
        // Lengths are written in the source's mm and converted once, exactly as a scene file's
        // values are, so a scene that states a default gets the same bits as one that omits it.
        ClutchParams {
            shoes: 3,
            shoe_mass: 0.1,
            lining_width: mm_to_m(23.0),
            lining_start: deg_to_rad(33.0),
            lining_end: deg_to_rad(93.0),
            pin_radius: mm_to_m(46.0),
            shoe_cm_radius: mm_to_m(46.696),
            centrifugal_arm: mm_to_m(39.516),
            spring_arm_own: mm_to_m(50.655),
            spring_arm_neighbour: mm_to_m(0.887),
            rubber_block_force: 9.064,
            rubber_block_arm: mm_to_m(55.0),
            drum_radius: mm_to_m(72.5),
            mu_static: 0.2,
            mu_dynamic: 0.1,
            spring_preload: 100.0,
            spring_rate: None,
            spring_pre_extension: mm_to_m(4.5),
            body_clearance: mm_to_m(4.5),
            lining_gap: mm_to_m(0.5),
            geo_scale: 1.0,
            spring_extension: SpringExtension::Linkage(Linkage::paper()),
            corrections: Corrections::default(),
            carrier_inertia: CARRIER_INERTIA_KG_M2,
            drum_inertia: DRUM_INERTIA_KG_M2,
        }
    }
}

/// Why a clutch specification is impossible. Each message names the quantity and the rule.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ClutchError {
    /// A parameter is outside its own allowed range (see [`limits`]).
    #[error("{name} = {} is out of range: allowed {allowed}", fmt_num(*value))]
    OutOfRange {
        /// Parameter name, as in scene files (`linkage.` prefixed for the linkage table).
        name: &'static str,
        /// The offending value, in the unit of the name.
        value: f64,
        /// The allowed range, in words.
        allowed: String,
    },
    /// Parameters that are each in range but break a rule between them. Every key involved is
    /// listed with its value and what it would need, so a caller can blame the key its user
    /// changed.
    #[error("{}", self.first_bound())]
    Relation {
        /// The keys involved: (name, value in the unit of the name, what is allowed for it).
        bounds: Vec<(&'static str, f64, String)>,
    },
    /// The parameters are each valid but do not fit together.
    #[error("impossible geometry: {0}")]
    Geometry(String),
    /// An energizing shoe would lock itself onto the drum.
    #[error(
        "the energizing shoe self-locks: a·I_N − μ_s·I_F = {margin:.4e} m ≤ 0 (μ_s = {mu} must stay below μ* = {mu_star:.4})"
    )]
    SelfLocking {
        /// a·I_N − μ_s·I_F, m.
        margin: f64,
        /// The static friction coefficient.
        mu: f64,
        /// The self-locking friction coefficient μ* = a·I_N/I_F.
        mu_star: f64,
    },
}

impl From<limits::OutOfRange> for ClutchError {
    fn from(e: limits::OutOfRange) -> Self {
        ClutchError::OutOfRange {
            name: e.key,
            value: e.value,
            allowed: e.allowed,
        }
    }
}

impl ClutchError {
    fn first_bound(&self) -> String {
        match self {
            ClutchError::Relation { bounds } => match bounds.first() {
                Some((name, value, allowed)) => format!(
                    "{name} = {} is out of range: allowed {allowed}",
                    fmt_num(*value)
                ),
                None => "parameters that do not fit together".into(),
            },
            other => other.to_string(),
        }
    }
}

/// The loads on one shoe at an instant (see [`Clutch::shoe_loads`]). SI units.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ShoeLoads {
    /// μ_eff: the friction coefficient in use (μ_d slipping, ≤ μ_s stuck, 0 off the drum).
    pub friction_coefficient: f64,
    /// Peak lining pressure p_a, Pa.
    pub peak_pressure: f64,
    /// Magnitude of the drum's normal force resultant on the shoe, N.
    pub normal_force: f64,
    /// Magnitude of the drum's friction force resultant on the shoe, N.
    pub friction_force: f64,
    /// Centrifugal force on the shoe, N.
    pub centrifugal_force: f64,
}

/// A validated clutch with every derived quantity, at its geometry scale. SI units.
#[derive(Debug, Clone, PartialEq)]
pub struct Clutch {
    params: ClutchParams,
    // Effective (scaled) geometry.
    a: f64,
    b: f64,
    r: f64,
    r_cm: f64,
    c: f64,
    d: f64,
    f_rbr: f64,
    spring_arm: f64,
    preload: f64,
    rate: f64,
    // Derived.
    theta_a: f64,
    i_n: f64,
    i_f: f64,
    k_cos: f64,
    contact_rotation: f64,
    extension_at_contact: f64,
    spring_force_at_contact: f64,
    contact_speed: f64,
    lift_off_speed: f64,
    release_speed: f64,
    linkage: Option<LinkageGeometry>,
}

/// The source's unscaled linkage must keep its triangle pin A, pin B, anchor S2 closed:
/// |A S2| − L_B ≤ |AB| ≤ |A S2| + L_B with |AB| = 2·a·g·sin(π/n). Outside, the error is a rule
/// between the keys that set it, each with the range that closes the triangle for the others,
/// so that the key the user changed is the one blamed (`geo_scale` with the correction that
/// scales the linkage too, the pin radius, the linkage's two lengths, the shoe count).
fn check_unscaled_linkage(link: &Linkage, p: &ClutchParams, ab: f64) -> Result<(), ClutchError> {
    let (a_s2, l_b) = (link.pin_to_neighbour_anchor, link.neighbour_anchor);
    if ab >= a_s2 - l_b && ab <= a_s2 + l_b {
        return Ok(());
    }
    let round = |x: f64, up: bool| {
        let k = x * 1e3;
        (if up { k.ceil() } else { k.floor() }) / 1e3
    };
    let range = |lo: f64, hi: f64| (fmt_num(round(lo, true)), fmt_num(round(hi, false)));
    let closes = "its triangle pin A, pin B, anchor S2 must close";
    let per_scale = ab / p.geo_scale;
    let (g_lo, g_hi) = (
        ((a_s2 - l_b) / per_scale).max(limits::GEO_SCALE_MIN),
        ((a_s2 + l_b) / per_scale).min(limits::GEO_SCALE_MAX),
    );
    let (g_lo, g_hi) = range(g_lo, g_hi);
    let per_radius_mm = ab / m_to_mm(p.pin_radius);
    let (a_lo, a_hi) = range((a_s2 - l_b) / per_radius_mm, (a_s2 + l_b) / per_radius_mm);
    let (ab_mm, a_s2_mm, l_b_mm) = (m_to_mm(ab), m_to_mm(a_s2), m_to_mm(l_b));
    let (s_lo, s_hi) = range(ab_mm - l_b_mm, ab_mm + l_b_mm);
    let pins = fmt_num(round(ab_mm, false));
    Err(ClutchError::Relation {
        bounds: vec![
            (
                "geo_scale",
                p.geo_scale,
                format!(
                    "{g_lo} <= geo_scale <= {g_hi} with the source's linkage, which geo_scale does not scale ({closes}); [clutch.corrections] scaled_linkage = true scales it too, for 0.5 to 2"
                ),
            ),
            (
                "pin_radius_mm",
                m_to_mm(p.pin_radius),
                format!(
                    "{a_lo} <= pin_radius_mm <= {a_hi} with the linkage at geo_scale {} and {} shoes ({closes})",
                    fmt_num(p.geo_scale),
                    p.shoes
                ),
            ),
            (
                "linkage.pin_to_neighbour_anchor_mm",
                a_s2_mm,
                format!(
                    "{s_lo} <= pin_to_neighbour_anchor_mm <= {s_hi}: the pins are {pins} mm apart and neighbour_anchor_mm = {} ({closes})",
                    fmt_num(l_b_mm)
                ),
            ),
            (
                "linkage.neighbour_anchor_mm",
                l_b_mm,
                format!(
                    "at least {}: the pins are {pins} mm apart and pin_to_neighbour_anchor_mm = {} ({closes})",
                    fmt_num(round((ab_mm - a_s2_mm).abs(), true)),
                    fmt_num(a_s2_mm)
                ),
            ),
            (
                "shoes",
                f64::from(p.shoes),
                format!(
                    "a count whose pins, 2·a·geo_scale·sin(π/n) apart ({pins} mm now), lie within pin_to_neighbour_anchor_mm ± neighbour_anchor_mm = {} ± {} mm ({closes})",
                    fmt_num(a_s2_mm),
                    fmt_num(l_b_mm)
                ),
            ),
        ],
    })
}

/// The linkage's lengths as the clutch uses them (scaled where the correction says) and its
/// fixed angles (physics.md §2), at the scaled pin spacing |AB|. Metres and radians.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LinkageGeometry {
    /// L0, the spring's installed length.
    pub rest_length: f64,
    /// L_A, pin A to the spring's own anchor S1.
    pub l_a: f64,
    /// L_B, pin B to the neighbour's anchor S2.
    pub l_b: f64,
    /// |AB|, the pin spacing 2·a·sin(π/n).
    pub ab: f64,
    /// α, the angle at B between BA and BS2.
    pub alpha: f64,
    /// β, the angle at A between AS2 and AS1.
    pub beta: f64,
    /// γ, the angle at A between AB and AS2.
    pub gamma: f64,
}

impl LinkageGeometry {
    fn new(link: &Linkage, ab: f64) -> Result<Self, ClutchError> {
        let (l_a, l_b, a_s2, l0) = (
            link.own_anchor,
            link.neighbour_anchor,
            link.pin_to_neighbour_anchor,
            link.rest_length,
        );
        let cos_alpha = (l_b * l_b + ab * ab - a_s2 * a_s2) / (2.0 * l_b * ab);
        let cos_beta = (l_a * l_a + a_s2 * a_s2 - l0 * l0) / (2.0 * l_a * a_s2);
        let alpha = checked_acos(cos_alpha).ok_or_else(|| {
            ClutchError::Geometry(format!(
                "the linkage triangle pin A, pin B, anchor S2 cannot close: |AB| = {:.3} mm, L_B = {:.3} mm, |A S2| = {:.3} mm",
                m_to_mm(ab),
                m_to_mm(l_b),
                m_to_mm(a_s2)
            ))
        })?;
        let beta = checked_acos(cos_beta).ok_or_else(|| {
            ClutchError::Geometry(format!(
                "the spring triangle pin A, anchor S1, anchor S2 cannot close: L_A = {:.3} mm, |A S2| = {:.3} mm, L0 = {:.3} mm",
                m_to_mm(l_a),
                m_to_mm(a_s2),
                m_to_mm(l0)
            ))
        })?;
        // γ, the angle at A opposite L_B, by the sine rule; it is obtuse where
        // L_B² > |AB|² + |A S2|², which asin alone cannot give.
        let obtuse = l_b * l_b > ab * ab + a_s2 * a_s2;
        let gamma = triangle_angle_by_sines(l_b * alpha.sin() / a_s2, obtuse).ok_or_else(|| {
            ClutchError::Geometry("the linkage angle γ at pin A is undefined".into())
        })?;
        Ok(LinkageGeometry {
            rest_length: l0,
            l_a,
            l_b,
            ab,
            alpha,
            beta,
            gamma,
        })
    }

    /// dL/dφ, m/rad: from d(L²)/dφ = 2|AB|·[L_A sin(β+γ+φ) − L_B sin(α−φ)].
    pub fn stretch_rate(&self, phi: f64) -> f64 {
        let LinkageGeometry {
            l_a,
            l_b,
            ab,
            alpha,
            beta,
            gamma,
            ..
        } = *self;
        ab * (l_a * (beta + gamma + phi).sin() - l_b * (alpha - phi).sin()) / self.length(phi)
    }

    /// Spring length L(φ) when every shoe has swung out by φ, m.
    pub fn length(&self, phi: f64) -> f64 {
        let LinkageGeometry {
            l_a,
            l_b,
            ab,
            alpha,
            beta,
            gamma,
            ..
        } = *self;
        let sq = l_a * l_a + l_b * l_b + ab * ab + 2.0 * l_a * l_b * (alpha + beta + gamma).cos()
            - 2.0 * ab * (l_a * (beta + gamma + phi).cos() + l_b * (alpha - phi).cos());
        sq.max(0.0).sqrt()
    }
}

fn checked_acos(x: f64) -> Option<f64> {
    (x.is_finite() && (-1.0..=1.0).contains(&x)).then(|| x.acos())
}

fn checked_asin(x: f64) -> Option<f64> {
    (x.is_finite() && (-1.0..=1.0).contains(&x)).then(|| x.asin())
}

/// A triangle's angle from the sine rule, sin θ = `sine`, on the branch `obtuse` says (the
/// caller knows it from the sides: the angle opposite side c is obtuse iff c² > a² + b²).
fn triangle_angle_by_sines(sine: f64, obtuse: bool) -> Option<f64> {
    checked_asin(sine).map(|acute| if obtuse { PI - acute } else { acute })
}

/// Long-shoe integrals (physics.md §2): I_N (dimensionless), I_F (m) and K = cos θ1 − cos θ2.
pub fn shoe_integrals(
    theta1: f64,
    theta2: f64,
    drum_radius: f64,
    pin_radius: f64,
) -> (f64, f64, f64) {
    let i_n = (theta2 - theta1) / 2.0 - ((2.0 * theta2).sin() - (2.0 * theta1).sin()) / 4.0;
    let i_f = drum_radius * (theta1.cos() - theta2.cos())
        - pin_radius / 2.0 * (theta2.sin().powi(2) - theta1.sin().powi(2));
    (i_n, i_f, theta1.cos() - theta2.cos())
}

/// The shoe's rotation about its pin from rest to drum contact, rad: the toe point P at θ2
/// moves from ρ0 to ρ1 (`a` is the scaled pin radius).
fn contact_rotation(p: &ClutchParams, a: f64, theta2: f64) -> Result<f64, ClutchError> {
    let g = p.geo_scale;
    let rho0 = (p.drum_radius - p.body_clearance) * g;
    let rho1 = rho0 + p.lining_gap * g;
    let e = (a * a + rho0 * rho0 - 2.0 * a * rho0 * theta2.cos()).sqrt();
    // The toe's angle at the pin, from O, before (opposite ρ0) and at contact (opposite ρ1).
    // Before, it is obtuse where ρ0² > a² + e², a toe angle θ2 below acos(a/ρ0) (47.5° on the
    // source's clutch): there the sine rule's plain asin gave the supplement, and a 40° toe
    // swung 16.8° to contact instead of 0.97°.
    let obtuse = rho0 * rho0 > a * a + e * e;
    match (
        checked_acos((a * a + e * e - rho1 * rho1) / (2.0 * a * e)),
        triangle_angle_by_sines(rho0 * theta2.sin() / e, obtuse),
    ) {
        // With no lining gap the two angles are equal and their difference is rounding,
        // either side of zero: the toe is on the drum already.
        (Some(x), Some(y)) if (x - y).abs() <= 1e-12 => Ok(0.0),
        (Some(x), Some(y)) if x - y > 0.0 => Ok(x - y),
        _ => Err(ClutchError::Geometry(format!(
            "the toe cannot reach the drum by swinging about its pin (pin at {:.3} mm, toe at {:.3} mm, drum lining at {:.3} mm)",
            m_to_mm(a),
            m_to_mm(rho0),
            m_to_mm(rho1)
        ))),
    }
}

/// The spring's linkage geometry (when the scene gives one) and its extension at contact, m.
fn spring_at_contact(
    p: &ClutchParams,
    a: f64,
    contact_rotation: f64,
) -> Result<(Option<LinkageGeometry>, f64), ClutchError> {
    let g = p.geo_scale;
    Ok(match p.spring_extension {
        SpringExtension::Linkage(link) => {
            let ab = 2.0 * a * (PI / p.shoes as f64).sin();
            let link = if p.corrections.scaled_linkage {
                Linkage {
                    own_anchor: link.own_anchor * g,
                    neighbour_anchor: link.neighbour_anchor * g,
                    pin_to_neighbour_anchor: link.pin_to_neighbour_anchor * g,
                    rest_length: link.rest_length * g,
                }
            } else {
                check_unscaled_linkage(&link, p, ab)?;
                link
            };
            // Its angles are each triangle's own (γ on its branch), so L(0) is the rest length
            // by construction (tested over random linkages, obtuse γ included).
            let geo = LinkageGeometry::new(&link, ab)?;
            // The spring pulls the shoe in, and must pull harder the further it swings out:
            // a spring that shortened on the way would let go of the shoe (contact below its
            // lift-off), one that stretched most before contact would hold it off the drum
            // above the contact speed. L² is a sinusoid in φ, so dL/dφ, ≥ 0 at both ends of
            // a swing shorter than π, is ≥ 0 all along it.
            if let Some((phi, rate)) = [0.0, contact_rotation]
                .map(|phi| (phi, geo.stretch_rate(phi)))
                .into_iter()
                .find(|&(_, rate)| rate < 0.0)
            {
                return Err(ClutchError::Geometry(format!(
                    "the linkage shortens the spring as the shoe swings out (dL/dφ = {:.3} mm/rad at a swing of {:.3}° of the {:.3}° to contact, L0 = {:.3} mm): the spring would not hold the shoe in; check the four linkage lengths",
                    m_to_mm(rate),
                    rad_to_deg(phi),
                    rad_to_deg(contact_rotation),
                    m_to_mm(geo.rest_length)
                )));
            }
            let ext = geo.length(contact_rotation) - geo.rest_length;
            (Some(geo), ext)
        }
        SpringExtension::AtContact(ext) => (None, ext * g),
    })
}

/// The lining's angles: the start in range, the end beyond it and in range.
fn check_lining_angles(p: &ClutchParams) -> Result<(), ClutchError> {
    let (start, end) = (rad_to_deg(p.lining_start), rad_to_deg(p.lining_end));
    limits::LINING_START_DEG.check(start)?;
    if !(end.is_finite() && end <= limits::LINING_END_MAX_DEG) {
        return Err(ClutchError::OutOfRange {
            name: "lining_end_deg",
            value: end,
            allowed: format!(
                "lining_start_deg < lining_end_deg <= {}",
                limits::LINING_END_MAX_DEG
            ),
        });
    }
    if p.lining_end <= p.lining_start {
        return Err(ClutchError::Relation {
            bounds: vec![
                (
                    "lining_end_deg",
                    end,
                    format!("above lining_start_deg = {}", fmt_num(start)),
                ),
                (
                    "lining_start_deg",
                    start,
                    format!("below lining_end_deg = {}", fmt_num(end)),
                ),
            ],
        });
    }
    Ok(())
}

/// The static friction coefficient: in range and at least the dynamic one.
fn check_mu_static(p: &ClutchParams) -> Result<(), ClutchError> {
    if !(p.mu_static.is_finite() && p.mu_static <= limits::MU_MAX) {
        return Err(ClutchError::OutOfRange {
            name: "mu_static",
            value: p.mu_static,
            allowed: format!("mu_dynamic <= mu_static <= {}", limits::MU_MAX),
        });
    }
    if p.mu_static < p.mu_dynamic {
        return Err(ClutchError::Relation {
            bounds: vec![
                (
                    "mu_static",
                    p.mu_static,
                    format!("at least mu_dynamic = {}", fmt_num(p.mu_dynamic)),
                ),
                (
                    "mu_dynamic",
                    p.mu_dynamic,
                    format!("at most mu_static = {}", fmt_num(p.mu_static)),
                ),
            ],
        });
    }
    Ok(())
}

/// The radial clearances: the lining gap inside the body clearance, the body clearance inside
/// the drum beyond the pin.
fn check_clearances(p: &ClutchParams) -> Result<(), ClutchError> {
    let (r, a, x, gap) = (
        m_to_mm(p.drum_radius),
        m_to_mm(p.pin_radius),
        m_to_mm(p.body_clearance),
        m_to_mm(p.lining_gap),
    );
    if p.lining_gap >= p.body_clearance {
        return Err(ClutchError::Relation {
            bounds: vec![
                (
                    "lining_gap_mm",
                    gap,
                    format!(">= 0 and smaller than body_clearance_mm = {}", fmt_num(x)),
                ),
                (
                    "body_clearance_mm",
                    x,
                    format!("larger than lining_gap_mm = {}", fmt_num(gap)),
                ),
            ],
        });
    }
    if p.body_clearance >= p.drum_radius - p.pin_radius {
        return Err(ClutchError::Relation {
            bounds: vec![
                (
                    "body_clearance_mm",
                    x,
                    format!(
                        "smaller than drum_radius_mm − pin_radius_mm = {} − {} = {}",
                        fmt_num(r),
                        fmt_num(a),
                        fmt_num(r - a)
                    ),
                ),
                (
                    "drum_radius_mm",
                    r,
                    format!(
                        "larger than pin_radius_mm + body_clearance_mm = {} + {} = {}",
                        fmt_num(a),
                        fmt_num(x),
                        fmt_num(a + x)
                    ),
                ),
                (
                    "pin_radius_mm",
                    a,
                    format!(
                        "smaller than drum_radius_mm − body_clearance_mm = {} − {} = {}",
                        fmt_num(r),
                        fmt_num(x),
                        fmt_num(r - x)
                    ),
                ),
            ],
        });
    }
    Ok(())
}

/// What a shoe's own geometry allows: the centrifugal force acts along the line from O through
/// the centre of mass, so its arm about the pin is a·sin ψ ≤ a (ψ the angle at O between pin
/// and centre of mass); the centre of mass lies inside the drum; and n linings, each spanning
/// θ2 − θ1 at the drum centre, fit around it without overlapping.
fn check_shoe_layout(p: &ClutchParams) -> Result<(), ClutchError> {
    let (a, c) = (m_to_mm(p.pin_radius), m_to_mm(p.centrifugal_arm));
    if p.centrifugal_arm > p.pin_radius {
        return Err(ClutchError::Relation {
            bounds: vec![
                (
                    "centrifugal_arm_mm",
                    c,
                    format!(
                        "at most pin_radius_mm = {} (the arm of a force through the clutch centre about the pin, a·sin ψ)",
                        fmt_num(a)
                    ),
                ),
                (
                    "pin_radius_mm",
                    a,
                    format!("at least centrifugal_arm_mm = {}", fmt_num(c)),
                ),
            ],
        });
    }
    let (r, r_cm) = (m_to_mm(p.drum_radius), m_to_mm(p.shoe_cm_radius));
    if p.shoe_cm_radius >= p.drum_radius {
        return Err(ClutchError::Relation {
            bounds: vec![
                (
                    "shoe_cm_radius_mm",
                    r_cm,
                    format!(
                        "smaller than drum_radius_mm = {} (the shoe sits inside the drum)",
                        fmt_num(r)
                    ),
                ),
                (
                    "drum_radius_mm",
                    r,
                    format!("larger than shoe_cm_radius_mm = {}", fmt_num(r_cm)),
                ),
            ],
        });
    }
    let (start, end) = (rad_to_deg(p.lining_start), rad_to_deg(p.lining_end));
    let span = end - start;
    let pitch = 360.0 / f64::from(p.shoes);
    if span > pitch {
        let most = (360.0 / span).floor();
        return Err(ClutchError::Relation {
            bounds: vec![
                (
                    "lining_end_deg",
                    end,
                    format!(
                        "at most lining_start_deg + 360°/shoes = {} + {} = {} (the {} linings overlap)",
                        fmt_num(start),
                        fmt_num(pitch),
                        fmt_num(start + pitch),
                        p.shoes
                    ),
                ),
                (
                    "lining_start_deg",
                    start,
                    format!(
                        "at least lining_end_deg − 360°/shoes = {} − {} = {}",
                        fmt_num(end),
                        fmt_num(pitch),
                        fmt_num(end - pitch)
                    ),
                ),
                (
                    "shoes",
                    f64::from(p.shoes),
                    format!(
                        "at most {most} for linings of {} each (360°/{most} = {})",
                        fmt_num(span),
                        fmt_num(360.0 / most)
                    ),
                ),
            ],
        });
    }
    Ok(())
}

impl Clutch {
    /// Validates the parameters and derives the clutch's characteristic quantities.
    pub fn new(params: ClutchParams) -> Result<Self, ClutchError> {
        let p = &params;
        Self::check_ranges(p)?;

        let g = p.geo_scale;
        let a = p.pin_radius * g;
        let r = p.drum_radius * g;
        let theta1 = p.lining_start;
        let theta2 = p.lining_end;
        let (i_n, i_f, k_cos) = shoe_integrals(theta1, theta2, r, a);
        let theta_a = if theta1 <= PI / 2.0 && PI / 2.0 <= theta2 {
            PI / 2.0
        } else if theta2 < PI / 2.0 {
            theta2
        } else {
            // Both edges beyond 90°: the pressure peaks at the heel (sin θ is largest there).
            theta1
        };

        let margin = a * i_n - p.mu_static * i_f;
        if margin <= 0.0 {
            return Err(ClutchError::SelfLocking {
                margin,
                mu: p.mu_static,
                mu_star: a * i_n / i_f,
            });
        }

        let contact_rotation = contact_rotation(p, a, theta2)?;

        let spring_arm = if p.corrections.virtual_work_spring_arm {
            p.spring_arm_own - p.spring_arm_neighbour
        } else {
            p.spring_arm_own + p.spring_arm_neighbour
        } * g;
        if spring_arm <= 0.0 {
            return Err(ClutchError::Geometry(
                "the spring arm (spring_arm_own_mm ∓ spring_arm_neighbour_mm) must be positive"
                    .into(),
            ));
        }
        let rate = p
            .spring_rate
            .unwrap_or(p.spring_preload / p.spring_pre_extension);
        let preload = p.spring_preload * g;

        let (linkage, extension_at_contact) = spring_at_contact(p, a, contact_rotation)?;
        let spring_force_at_contact = preload + rate * extension_at_contact;
        let m_c = p.shoe_mass * p.shoe_cm_radius * g * p.centrifugal_arm * g;
        let rubber = p.rubber_block_force * g * p.rubber_block_arm * g;
        let contact_speed = ((spring_force_at_contact * spring_arm + rubber) / m_c).sqrt();
        let lift_off_speed = ((preload * spring_arm + rubber) / m_c).sqrt();
        let release_speed = if p.corrections.disengagement_hysteresis {
            ((spring_force_at_contact * spring_arm - rubber).max(0.0) / m_c).sqrt()
        } else {
            contact_speed
        };
        if !contact_speed.is_finite() {
            return Err(ClutchError::Geometry(
                "the contact speed is not finite".into(),
            ));
        }

        Ok(Clutch {
            a,
            b: p.lining_width * g,
            r,
            r_cm: p.shoe_cm_radius * g,
            c: p.centrifugal_arm * g,
            d: p.rubber_block_arm * g,
            f_rbr: p.rubber_block_force * g,
            spring_arm,
            preload,
            rate,
            theta_a,
            i_n,
            i_f,
            k_cos,
            contact_rotation,
            extension_at_contact,
            spring_force_at_contact,
            contact_speed,
            lift_off_speed,
            release_speed,
            linkage,
            params,
        })
    }

    /// Every range rule of the parameters, one at a time, in the units of the scene keys.
    fn check_ranges(p: &ClutchParams) -> Result<(), ClutchError> {
        use limits::{length, length_or_zero};
        limits::SHOES.check(p.shoes as f64)?;
        limits::SHOE_MASS_KG.check(p.shoe_mass)?;
        length("lining_width_mm").check(m_to_mm(p.lining_width))?;
        check_lining_angles(p)?;
        for (key, v) in [
            ("pin_radius_mm", p.pin_radius),
            ("shoe_cm_radius_mm", p.shoe_cm_radius),
            ("centrifugal_arm_mm", p.centrifugal_arm),
            ("drum_radius_mm", p.drum_radius),
            ("spring_pre_extension_mm", p.spring_pre_extension),
            ("body_clearance_mm", p.body_clearance),
        ] {
            length(key).check(m_to_mm(v))?;
        }
        for (key, v) in [
            ("spring_arm_own_mm", p.spring_arm_own),
            ("spring_arm_neighbour_mm", p.spring_arm_neighbour),
            ("rubber_block_arm_mm", p.rubber_block_arm),
            ("lining_gap_mm", p.lining_gap),
        ] {
            length_or_zero(key).check(m_to_mm(v))?;
        }
        limits::RUBBER_BLOCK_FORCE_N.check(p.rubber_block_force)?;
        limits::CARRIER_INERTIA_KG_M2.check(p.carrier_inertia)?;
        limits::DRUM_INERTIA_KG_M2.check(p.drum_inertia)?;
        limits::MU_DYNAMIC.check(p.mu_dynamic)?;
        check_mu_static(p)?;
        limits::SPRING_PRELOAD_N.check(p.spring_preload)?;
        if let Some(k) = p.spring_rate {
            limits::SPRING_RATE_N_PER_MM.check(n_per_m_to_n_per_mm(k))?;
        }
        limits::GEO_SCALE.check(p.geo_scale)?;
        check_clearances(p)?;
        check_shoe_layout(p)?;
        match p.spring_extension {
            SpringExtension::Linkage(link) => {
                for (key, v) in [
                    ("linkage.own_anchor_mm", link.own_anchor),
                    ("linkage.neighbour_anchor_mm", link.neighbour_anchor),
                    (
                        "linkage.pin_to_neighbour_anchor_mm",
                        link.pin_to_neighbour_anchor,
                    ),
                    ("linkage.rest_length_mm", link.rest_length),
                ] {
                    length(key).check(m_to_mm(v))?;
                }
            }
            SpringExtension::AtContact(ext) => {
                length_or_zero("spring_extension_at_contact_mm").check(m_to_mm(ext))?;
            }
        }
        Ok(())
    }

    /// The parameters this clutch was built from.
    pub fn params(&self) -> &ClutchParams {
        &self.params
    }

    /// Number of shoes n.
    pub fn shoes(&self) -> u32 {
        self.params.shoes
    }

    /// I_N, the long-shoe normal-moment integral (dimensionless).
    pub fn normal_integral(&self) -> f64 {
        self.i_n
    }

    /// I_F, the long-shoe friction-moment integral, m.
    pub fn friction_integral(&self) -> f64 {
        self.i_f
    }

    /// K = cos θ1 − cos θ2.
    pub fn torque_integral(&self) -> f64 {
        self.k_cos
    }

    /// θa, the angle of maximum pressure, rad.
    pub fn max_pressure_angle(&self) -> f64 {
        self.theta_a
    }

    /// φ_c, the shoe's rotation about its pin from rest to drum contact, rad.
    pub fn contact_rotation(&self) -> f64 {
        self.contact_rotation
    }

    /// Δs_c, the spring's extension beyond its installed length at contact, m.
    pub fn spring_extension_at_contact(&self) -> f64 {
        self.extension_at_contact
    }

    /// F_spr,c = F_pre·g + k·Δs_c, the spring force at contact, N.
    pub fn spring_force_at_contact(&self) -> f64 {
        self.spring_force_at_contact
    }

    /// The preload in effect, F_pre·g, N.
    pub fn effective_preload(&self) -> f64 {
        self.preload
    }

    /// The spring rate k, N/m.
    pub fn spring_rate(&self) -> f64 {
        self.rate
    }

    /// The spring's moment arm about the pin (r_s1 ± r_s2, scaled), m.
    pub fn spring_arm(&self) -> f64 {
        self.spring_arm
    }

    /// Drum inner radius at the geometry scale, m.
    pub fn drum_radius(&self) -> f64 {
        self.r
    }

    /// Pin radius a at the geometry scale, m.
    pub fn pin_radius(&self) -> f64 {
        self.a
    }

    /// Lining width b at the geometry scale, m.
    pub fn lining_width(&self) -> f64 {
        self.b
    }

    /// ω_e: the carrier speed at which the linings touch the drum, rad/s.
    pub fn contact_speed(&self) -> f64 {
        self.contact_speed
    }

    /// ω_lift: the carrier speed at which the shoes start to swing out, rad/s.
    pub fn lift_off_speed(&self) -> f64 {
        self.lift_off_speed
    }

    /// The carrier speed below which a shoe in contact leaves the drum, rad/s: ω_e unless
    /// [`Corrections::disengagement_hysteresis`] is on.
    pub fn release_speed(&self) -> f64 {
        self.release_speed
    }

    /// μ* = a·I_N/I_F: the friction coefficient at which an energizing shoe self-locks.
    pub fn self_lock_mu(&self) -> f64 {
        self.a * self.i_n / self.i_f
    }

    /// The shoes' inertia about the clutch axis, n·m·r_cm², kg·m² (each shoe a point mass at
    /// its centre of mass; its own inertia about that point, about 1/5 more, is left out).
    pub fn shoes_inertia(&self) -> f64 {
        f64::from(self.params.shoes) * self.params.shoe_mass * self.r_cm * self.r_cm
    }

    /// The shoe carrier with its shoes, kg·m².
    pub fn carrier_inertia(&self) -> f64 {
        self.params.carrier_inertia + self.shoes_inertia()
    }

    /// The centrifugal moment of one shoe about its pin at carrier speed ω, N·m.
    pub fn centrifugal_moment(&self, omega: f64) -> f64 {
        self.params.shoe_mass * self.r_cm * omega * omega * self.c
    }

    /// The centrifugal force on one shoe at carrier speed ω, N.
    pub fn centrifugal_force(&self, omega: f64) -> f64 {
        self.params.shoe_mass * self.r_cm * omega * omega
    }

    /// ΔM: the moment pressing a shoe that rests on the drum onto it, N·m (negative means the
    /// shoe would lift off if nothing held it).
    pub fn applied_moment(&self, omega: f64) -> f64 {
        let rubber = if self.params.corrections.rubber_block_released_in_contact {
            0.0
        } else {
            self.f_rbr * self.d
        };
        self.centrifugal_moment(omega) - self.spring_force_at_contact * self.spring_arm - rubber
    }

    /// The scene's constant μ_s or μ_d.
    pub fn friction_coefficient(&self, friction: Friction) -> f64 {
        match friction {
            Friction::Static => self.params.mu_static,
            Friction::Dynamic => self.params.mu_dynamic,
        }
    }

    /// a·I_N − ε·μ·I_F, the denominator of pressure and torque, m. Positive for a valid clutch
    /// and any μ below [`Clutch::self_lock_mu`].
    fn lever(&self, mu: f64, action: ShoeAction) -> f64 {
        self.a * self.i_n - action.epsilon() * mu * self.i_f
    }

    /// Whether the static characteristic has the linings on the drum at carrier speed ω: ω ≥ ω_e.
    pub fn in_contact(&self, omega: f64) -> bool {
        omega >= self.contact_speed
    }

    /// Peak lining pressure p_a of a shoe resting on the drum, Pa; zero when the applied moment
    /// is not positive.
    pub fn contact_pressure(&self, omega: f64, friction: Friction, action: ShoeAction) -> f64 {
        let dm = self.applied_moment(omega).max(0.0);
        let lever = self.lever(self.friction_coefficient(friction), action);
        self.theta_a.sin() * dm / (self.b * self.r * lever)
    }

    /// Torque of all n shoes resting on the drum, N·m (the paper's Eq. 1); zero when the applied
    /// moment is not positive.
    pub fn contact_torque(&self, omega: f64, friction: Friction, action: ShoeAction) -> f64 {
        self.contact_torque_mu(omega, self.friction_coefficient(friction), action)
    }

    /// [`Clutch::contact_torque`] with the friction coefficient μ given (a lining whose μ
    /// depends on its temperature). μ must stay below [`Clutch::self_lock_mu`].
    pub fn contact_torque_mu(&self, omega: f64, mu: f64, action: ShoeAction) -> f64 {
        let dm = self.applied_moment(omega).max(0.0);
        self.params.shoes as f64 * mu * self.r * self.k_cos * dm / self.lever(mu, action)
    }

    /// The static characteristic: torque at carrier speed ω, zero below ω_e, N·m.
    pub fn torque(&self, omega: f64, friction: Friction, action: ShoeAction) -> f64 {
        if self.in_contact(omega) {
            self.contact_torque(omega, friction, action)
        } else {
            0.0
        }
    }

    /// The static characteristic's peak pressure at carrier speed ω, zero below ω_e, Pa.
    pub fn pressure(&self, omega: f64, friction: Friction, action: ShoeAction) -> f64 {
        if self.in_contact(omega) {
            self.contact_pressure(omega, friction, action)
        } else {
            0.0
        }
    }

    /// The loads on one shoe resting on the drum at carrier speed ω while the clutch carries
    /// `torque` (|τ_c|, N·m) with shoes acting as `action`; all zero with the shoes off the drum.
    ///
    /// The friction actually used is μ_eff, solved from T = n·μ·r·K·ΔM/(a·I_N − ε·μ·I_F): μ_d
    /// while slipping, at most μ_s while stuck. The peak pressure p_a and the normal force
    /// follow from it (the normal resultant of the long-shoe pressure p_a·sin θ/sin θa has the
    /// components b·r·p_a/sin θa·(I_N, ½(sin²θ2 − sin²θ1))).
    pub fn shoe_loads(
        &self,
        omega: f64,
        torque: f64,
        action: ShoeAction,
        on_drum: bool,
    ) -> ShoeLoads {
        let dm = self.applied_moment(omega).max(0.0);
        let (n, r) = (self.params.shoes as f64, self.r);
        let (a, i_n, i_f, k) = (self.a, self.i_n, self.i_f, self.k_cos);
        let mu_eff = if on_drum && dm > 0.0 {
            torque * a * i_n / (n * r * k * dm + action.epsilon() * torque * i_f)
        } else {
            0.0
        };
        let lever = a * i_n - action.epsilon() * mu_eff * i_f;
        let peak_pressure = if on_drum {
            self.theta_a.sin() * dm / (self.b * r * lever)
        } else {
            0.0
        };
        let (t1, t2) = (self.params.lining_start, self.params.lining_end);
        let s_int = 0.5 * (t2.sin().powi(2) - t1.sin().powi(2));
        let normal_force = peak_pressure * self.b * r / self.theta_a.sin() * i_n.hypot(s_int);
        ShoeLoads {
            friction_coefficient: mu_eff,
            peak_pressure,
            normal_force,
            friction_force: mu_eff * normal_force,
            centrifugal_force: self.centrifugal_force(omega),
        }
    }

    /// The spring linkage's lengths and angles, when the scene gives a linkage (not an
    /// extension at contact).
    pub fn linkage(&self) -> Option<&LinkageGeometry> {
        self.linkage.as_ref()
    }

    /// Spring extension beyond the installed length when the shoes have swung by φ, m:
    /// L(φ) − L0.
    pub fn spring_extension(&self, phi: f64) -> f64 {
        // A linkage is built only from `SpringExtension::Linkage`; an extension given at
        // contact has none and grows linearly with the swing.
        match &self.linkage {
            Some(geo) => geo.length(phi) - geo.rest_length,
            // With no lining gap the shoes rest on the drum: at contact from the start.
            None if self.contact_rotation == 0.0 => self.extension_at_contact,
            None => self.extension_at_contact * phi / self.contact_rotation,
        }
    }

    /// Spring length when the shoes have swung by φ, m (the rest length plus the extension).
    ///
    /// With a linkage this is the formula L(φ) of physics.md §2 itself; without one, an assumed
    /// 38 mm (scaled) rest length plus the extension.
    pub fn spring_length(&self, phi: f64) -> f64 {
        match &self.linkage {
            Some(geo) => geo.length(phi),
            None => 38e-3 * self.params.geo_scale + self.spring_extension(phi),
        }
    }

    /// Swing angle of a free shoe in equilibrium at carrier speed ω, rad, clamped to [0, φ_c].
    ///
    /// `outward` selects the branch on which the rubber block opposes an outward swing (the one
    /// the source uses); `false` gives the branch on which it opposes an inward swing (only
    /// different from the first when disengagement hysteresis is on).
    pub fn swing_angle(&self, omega: f64, outward: bool) -> f64 {
        let rubber_sign = if outward || !self.params.corrections.disengagement_hysteresis {
            1.0
        } else {
            -1.0
        };
        let excess = |phi: f64| {
            self.centrifugal_moment(omega)
                - (self.preload + self.rate * self.spring_extension(phi)) * self.spring_arm
                - rubber_sign * self.f_rbr * self.d
        };
        let (mut lo, mut hi) = (0.0, self.contact_rotation);
        if excess(lo) <= 0.0 {
            return 0.0;
        }
        if excess(hi) >= 0.0 {
            return hi;
        }
        for _ in 0..60 {
            let mid = 0.5 * (lo + hi);
            if excess(mid) > 0.0 {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        0.5 * (lo + hi)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The geometry's inverse functions refuse what has no angle (a mutation run found that
    /// nothing tested their range: `&&` → `||` passed a finite 1.5 through as asin's NaN).
    #[test]
    fn inverse_trig_refuses_what_has_no_angle() {
        assert!((checked_asin(0.5).expect("in range") - std::f64::consts::FRAC_PI_6).abs() < 1e-15);
        assert!((checked_acos(0.5).expect("in range") - std::f64::consts::FRAC_PI_3).abs() < 1e-15);
        assert_eq!(checked_asin(1.0), Some(std::f64::consts::FRAC_PI_2));
        assert_eq!(checked_acos(-1.0), Some(std::f64::consts::PI));
        for bad in [1.5, -1.0000001, f64::NAN, f64::INFINITY] {
            assert_eq!(checked_asin(bad), None, "asin({bad})");
            assert_eq!(checked_acos(bad), None, "acos({bad})");
        }
    }

    fn paper() -> Clutch {
        Clutch::new(ClutchParams::paper()).expect("paper clutch is valid")
    }

    fn close(a: f64, b: f64, rel: f64) -> bool {
        (a - b).abs() <= rel * b.abs().max(1e-300)
    }

    #[test]
    fn check_values_of_physics_reference() {
        let c = paper();
        assert!(
            close(c.normal_integral(), 0.778117, 1e-6),
            "I_N = {}",
            c.normal_integral()
        );
        assert!(
            close(c.friction_integral() * 1e3, 48.4835, 1e-6),
            "I_F = {}",
            c.friction_integral()
        );
        assert!(
            close(c.torque_integral(), 0.891007, 1e-6),
            "K = {}",
            c.torque_integral()
        );
        assert!(
            close(c.contact_rotation(), 0.0108815, 1e-5),
            "φ_c = {}",
            c.contact_rotation()
        );
        assert!(
            close(c.spring_extension_at_contact() * 1e3, 0.543855, 1e-5),
            "Δs_c = {}",
            c.spring_extension_at_contact()
        );
        assert!(
            close(c.spring_length(0.0) * 1e3, 38.0, 1e-9),
            "L(0) = {}",
            c.spring_length(0.0)
        );
        assert!(
            close(c.contact_speed(), 184.4177, 1e-6),
            "ω_e = {}",
            c.contact_speed()
        );
        assert!(close(c.self_lock_mu(), 0.738, 1e-3));
        assert_eq!(c.max_pressure_angle(), PI / 2.0);
    }

    #[test]
    fn contact_speed_by_hand() {
        // ω_e² = (F_spr,c·(r_s1 + r_s2) + F_rbr·d) / (m·r_cm·c), with F_spr,c = F_pre + (F_pre/δ0)·Δs_c.
        let c = paper();
        let f_spr = 100.0 + 100.0 / 4.5e-3 * c.spring_extension_at_contact();
        let num = f_spr * (50.655e-3 + 0.887e-3) + 9.064 * 55e-3;
        let den = 0.1 * 46.696e-3 * 39.516e-3;
        assert!(close(c.contact_speed(), (num / den).sqrt(), 1e-12));
        assert!(close(c.spring_force_at_contact(), f_spr, 1e-12));
        // Lift-off uses the preload alone.
        let lift = ((100.0 * 51.542e-3 + 9.064 * 55e-3) / den).sqrt();
        assert!(close(c.lift_off_speed(), lift, 1e-12));
    }

    #[test]
    fn torque_by_hand_at_4000_rpm() {
        let c = paper();
        let w = 4000.0 * 2.0 * PI / 60.0;
        let dm = 0.1 * 46.696e-3 * w * w * 39.516e-3
            - c.spring_force_at_contact() * 51.542e-3
            - 9.064 * 55e-3;
        let (a, i_n, i_f, r, k) = (
            46e-3,
            c.normal_integral(),
            c.friction_integral(),
            72.5e-3,
            c.torque_integral(),
        );
        let t = |mu: f64, eps: f64| 3.0 * mu * r * k * dm / (a * i_n - eps * mu * i_f);
        assert!(close(
            c.torque(w, Friction::Dynamic, ShoeAction::Energizing),
            t(0.1, 1.0),
            1e-12
        ));
        assert!(close(
            c.torque(w, Friction::Dynamic, ShoeAction::Deenergizing),
            t(0.1, -1.0),
            1e-12
        ));
        assert!(close(
            c.torque(w, Friction::Static, ShoeAction::Energizing),
            t(0.2, 1.0),
            1e-12
        ));
        assert!(close(
            c.torque(w, Friction::Static, ShoeAction::Deenergizing),
            t(0.2, -1.0),
            1e-12
        ));
        // Eq. 1 form: T = n·μ·r²·b·p_a·K / sin θa.
        let pa = c.pressure(w, Friction::Static, ShoeAction::Energizing);
        let eq1 = 3.0 * 0.2 * r * r * 23e-3 * pa * k / 1.0;
        assert!(close(
            c.torque(w, Friction::Static, ShoeAction::Energizing),
            eq1,
            1e-12
        ));
        // T_s/T_d differs from μ_s/μ_d because μ also enters the lever.
        let ratio = c.torque(w, Friction::Static, ShoeAction::Energizing)
            / c.torque(w, Friction::Dynamic, ShoeAction::Energizing);
        assert!(ratio > 2.0);
    }

    #[test]
    fn zero_below_contact_and_continuous_at_it() {
        let c = paper();
        let we = c.contact_speed();
        assert_eq!(
            c.torque(we * 0.999, Friction::Static, ShoeAction::Energizing),
            0.0
        );
        assert!(c.torque(we, Friction::Static, ShoeAction::Energizing).abs() < 1e-9);
        assert!(c.torque(we * 1.000001, Friction::Static, ShoeAction::Energizing) < 1e-3);
    }

    #[test]
    fn self_locking_is_an_error() {
        let mut p = ClutchParams::paper();
        p.mu_static = 0.8;
        p.mu_dynamic = 0.5;
        match Clutch::new(p) {
            Err(ClutchError::SelfLocking { mu_star, .. }) => assert!(close(mu_star, 0.738, 1e-3)),
            other => panic!("expected self-locking, got {other:?}"),
        }
    }

    #[test]
    fn impossible_inputs_are_errors() {
        type Edit = Box<dyn Fn(&mut ClutchParams)>;
        let cases: Vec<(Edit, &str)> = vec![
            (
                Box::new(|p| p.lining_end = p.lining_start),
                "lining_end_deg",
            ),
            // A finite end past 180° (an 81° lining, within the 120° pitch of three shoes).
            (
                Box::new(|p| {
                    p.lining_start = deg_to_rad(100.0);
                    p.lining_end = deg_to_rad(181.0);
                }),
                "lining_start_deg < lining_end_deg <= 180",
            ),
            (Box::new(|p| p.shoe_mass = 0.0), "shoe_mass_kg"),
            (Box::new(|p| p.drum_radius = 0.0), "drum_radius_mm"),
            (Box::new(|p| p.lining_width = -1.0), "lining_width_mm"),
            (Box::new(|p| p.lining_gap = 5e-3), "lining_gap_mm"),
            (Box::new(|p| p.mu_static = 0.05), "mu_static"),
            (Box::new(|p| p.shoes = 1), "shoes"),
            (
                Box::new(|p| {
                    p.spring_extension = SpringExtension::Linkage(Linkage {
                        rest_length: 200e-3,
                        ..Linkage::paper()
                    })
                }),
                "cannot close",
            ),
        ];
        for (edit, needle) in cases {
            let mut p = ClutchParams::paper();
            edit(&mut p);
            let err = Clutch::new(p).expect_err(needle).to_string();
            assert!(err.contains(needle), "{err} should mention {needle}");
        }
    }

    #[test]
    fn swing_angle_spans_lift_off_to_contact() {
        let c = paper();
        assert_eq!(c.swing_angle(c.lift_off_speed() * 0.99, true), 0.0);
        assert_eq!(
            c.swing_angle(c.contact_speed() * 1.01, true),
            c.contact_rotation()
        );
        let mid = c.swing_angle(0.5 * (c.lift_off_speed() + c.contact_speed()), true);
        assert!(mid > 0.0 && mid < c.contact_rotation());
        // At the computed angle the moments balance.
        let w = 0.5 * (c.lift_off_speed() + c.contact_speed());
        let spring =
            (c.effective_preload() + c.spring_rate() * c.spring_extension(mid)) * c.spring_arm();
        assert!((c.centrifugal_moment(w) - spring - 9.064 * 55e-3).abs() < 1e-9);
    }

    #[test]
    fn the_source_linkage_bounds_the_geometry_scale_and_a_scaled_one_does_not() {
        // By hand: |AB| = 2·46·sin 60° = 79.674 mm must lie in 71 ∓ 12.5 mm, so
        // g ∈ [58.5/79.674, 83.5/79.674] = [0.73424, 1.04802].
        let at = |g: f64, scaled: bool| {
            let mut p = ClutchParams::paper();
            p.geo_scale = g;
            p.corrections.scaled_linkage = scaled;
            Clutch::new(p)
        };
        assert!(at(0.7343, false).is_ok() && at(1.0480, false).is_ok());
        for g in [0.7342, 1.0481] {
            let e = at(g, false).expect_err("outside").to_string();
            assert!(
                e.contains("geo_scale") && e.contains("0.735 <= geo_scale <= 1.048"),
                "{e}"
            );
            assert!(e.contains("scaled_linkage = true"), "{e}");
        }
        // Scaled with the clutch, the linkage's triangle closes at every scale, and the spring
        // stretches g times as far to contact.
        for g in [0.5, 1.05, 2.0] {
            let c = at(g, true).expect("every scale");
            let ratio = c.spring_extension_at_contact() / paper().spring_extension_at_contact();
            assert!((ratio - g).abs() < 1e-9, "{g}: {ratio}");
            assert!((c.spring_length(0.0) - 38e-3 * g).abs() < 1e-12);
        }
        assert_eq!(
            at(1.0, true).expect("1").contact_speed(),
            paper().contact_speed()
        );
    }

    #[test]
    fn geometry_scale_scales_preload_not_rate() {
        let mut p = ClutchParams::paper();
        p.geo_scale = 0.95;
        let c = Clutch::new(p).expect("valid");
        assert!(close(c.effective_preload(), 95.0, 1e-12));
        assert!(close(c.spring_rate(), 100.0 / 4.5e-3, 1e-12));
        assert!(c.contact_speed() != paper().contact_speed());
    }

    #[test]
    fn corrections_move_speeds_the_documented_way() {
        let base = paper();
        let mut p = ClutchParams::paper();
        p.corrections.virtual_work_spring_arm = true;
        let vw = Clutch::new(p).expect("valid");
        // −1.6 % on ω_e (physics.md §6).
        let change = vw.contact_speed() / base.contact_speed() - 1.0;
        assert!((change + 0.016).abs() < 0.003, "change {change}");

        let mut p = ClutchParams::paper();
        p.corrections.disengagement_hysteresis = true;
        let h = Clutch::new(p).expect("valid");
        let expected = ((h.spring_force_at_contact() * 51.542e-3 - 9.064 * 55e-3)
            / (0.1 * 46.696e-3 * 39.516e-3))
            .sqrt();
        assert!(close(h.release_speed(), expected, 1e-12));
        assert!(h.release_speed() < h.contact_speed());
        assert_eq!(base.release_speed(), base.contact_speed());

        let mut p = ClutchParams::paper();
        p.corrections.rubber_block_released_in_contact = true;
        let rb = Clutch::new(p).expect("valid");
        assert_eq!(rb.contact_speed(), base.contact_speed());
        let jump = rb.torque(rb.contact_speed(), Friction::Static, ShoeAction::Energizing);
        assert!(jump > 0.0);
    }
}
