//! Tests whose expected values are derived independently of the code under test (issue 22): by
//! hand, from a textbook value or from a limit case, never by calling the function under test or
//! a helper it uses. Every number below says where it comes from; the arithmetic was done with
//! python3 (double precision) from the stated inputs, not from this crate.
//!
//! The clutch is the scooter scene's (`scenes/scooter_config_a.toml`: `shoe_mass_kg = 0.1`,
//! `spring_preload_n = 135`, every other value the default of docs/physics.md §1):
//! n = 3, m = 0.1 kg, b = 23 mm, θ1 = 33°, θ2 = 93°, a = 46 mm, r_cm = 46.696 mm,
//! c = 39.516 mm, r_s1 = 50.655 mm, r_s2 = 0.887 mm, F_rbr = 9.064 N, d = 55 mm, r = 72.5 mm,
//! μ_s = 0.2, μ_d = 0.1, δ0 = 4.5 mm, k = F_pre/δ0 = 135/4.5e-3 = 30 000 N/m, x_max = 4.5 mm,
//! g = 0.5 mm; linkage L_A = 52, L_B = 12.5, |A S2| = 71, L0 = 38 mm.

use std::f64::consts::PI;

use super::clutch::{Clutch, ClutchParams, ShoeAction, SpringExtension};
use super::cycle::{Cycle, DEFAULT_TRACE_TOLERANCE, Rider, SpeedTrace};
use super::drive::Drive;
use super::limits::{self, Bound, Limit};
use super::load::{Scooter, TorquePhase};
use super::thermal::{Nodes, ThermalParams, c_to_k};

/// |actual − expected| ≤ tol·|expected|.
fn assert_rel(what: &str, actual: f64, expected: f64, tol: f64) {
    assert!(
        (actual - expected).abs() <= tol * expected.abs(),
        "{what}: got {actual:e}, expected {expected:e} (rel. tol {tol:e})"
    );
}

fn scooter_clutch() -> Clutch {
    Clutch::new(ClutchParams {
        spring_preload: 135.0,
        ..ClutchParams::paper()
    })
    .expect("the scooter scene's clutch is valid")
}

fn scooter_clutch_with_hysteresis() -> Clutch {
    let mut p = ClutchParams {
        spring_preload: 135.0,
        ..ClutchParams::paper()
    };
    p.corrections.disengagement_hysteresis = true;
    Clutch::new(p).expect("valid")
}

// ---------------------------------------------------------------------------------------------
// Hand values of the scooter clutch (python3, from the inputs in the module comment).
//
// Long-shoe integrals by Simpson quadrature (200 000 intervals) of the integrands themselves,
// not of the closed forms in clutch.rs:
//   I_N = ∫ sin²θ dθ            = 0.7781172558258828
//   I_F = ∫ sinθ (r − a cosθ) dθ = 0.04848349981154953 m
//   K   = ∫ sinθ dθ             = 0.8910065241883688
//   S   = ∫ sinθ cosθ dθ        = 0.35031463461103124   (the normal resultant's OA component)
const I_N: f64 = 0.778_117_255_825_882_8;
const I_F: f64 = 0.048_483_499_811_549_53;
const K: f64 = 0.891_006_524_188_368_8;
const S: f64 = 0.350_314_634_611_031_24;
const B: f64 = 23e-3;
const R: f64 = 72.5e-3;
const A: f64 = 46e-3;
//
// φ_c by construction, not by the acos/asin formula: O at the origin, pin A at (a, 0), toe P
// at ρ0 = r − x_max = 68 mm and θ2 = 93°; rotate P about A (the sense that increases |OP|)
// until |OP| = ρ1 = 68.5 mm, bisection: φ_c = 0.010881506487187761 rad.
const PHI_C: f64 = 0.010_881_506_487_187_761;
//
// Spring length by construction: A = (0, 0), B = (|AB|, 0), |AB| = 2·46·sin 60° = 79.67434 mm;
// S2 = the intersection of |A S2| = 71 mm and |B S2| = 12.5 mm, S1 = the intersection of
// |A S1| = 52 mm and |S1 S2| = 38 mm on the far side; then S1 rotated about A and S2 about B,
// both by φ, and L(φ) = |S1 S2|:
//   L(φ_c/2) = 38.27135715462454 mm  (extension 0.2713571546245422 mm)
//   L(φ_c)   = 38.543855448951454 mm (extension 0.5438554489514552 mm)
//   L(φ_c/4) extension 0.13553390578435742 mm
//   dL/dφ at φ = 0: 49.768 mm = r_s1 − r_s2 (the perpendicular distances from A and B to the
//   line S1S2 come out as 50.655 and 0.887 mm, the table's r_s1 and r_s2).
const EXT_HALF: f64 = 0.271_357_154_624_542_2e-3;
const EXT_QUARTER: f64 = 0.135_533_905_784_357_42e-3;
const EXT_C: f64 = 0.543_855_448_951_455_2e-3;
//
// F_spr,c = 135 + 30 000 × 0.5438554489514552e-3 = 151.31566346854365 N
// m·r_cm·c = 0.1 × 0.046696 × 0.039516 = 1.845239136e-4 kg·m²
// F_rbr·d = 9.064 × 0.055 = 0.49852 N·m
// ω_e    = √((151.31566346854365 × 0.051542 + 0.49852)/1.845239136e-4) = 212.05609250312585 rad/s
// ω_lift = √((135 × 0.051542 + 0.49852)/1.845239136e-4)                  = 201.02344698998377 rad/s
const F_SPR_C: f64 = 151.315_663_468_543_65;
const OMEGA_E: f64 = 212.056_092_503_125_85;
const OMEGA_LIFT: f64 = 201.023_446_989_983_77;
//
// At 3000 rpm, ω = 3000·2π/60 = 314.1592653589793 rad/s:
//   F_cf = m·r_cm·ω² = 0.1 × 0.046696 × 98 696.044 = 460.8710471132687 N
//   ΔM = F_cf·c − F_spr,c·(r_s1 + r_s2) − F_rbr·d
//      = 460.8710471 × 0.039516 − 151.3156635 × 0.051542 − 0.49852 = 9.914148371232251 N·m
const OMEGA_3000: f64 = 314.159_265_358_979_3;
const F_CF_3000: f64 = 460.871_047_113_268_7;
const DM_3000: f64 = 9.914_148_371_232_251;

#[test]
fn centrifugal_force_at_3000_rpm_by_hand() {
    let c = scooter_clutch();
    // ω from rpm by hand, not through units::rpm_to_rad_s.
    assert_rel("ω", 3000.0 * 2.0 * PI / 60.0, OMEGA_3000, 1e-15);
    assert_rel("F_cf", c.centrifugal_force(OMEGA_3000), F_CF_3000, 1e-12);
    // Limit cases: nothing at rest, and ∝ ω²: four times as much at twice the speed.
    assert_eq!(c.centrifugal_force(0.0), 0.0);
    assert_rel(
        "F_cf(6000 rpm)",
        c.centrifugal_force(2.0 * OMEGA_3000),
        4.0 * 460.871_047_113_268_7,
        1e-12,
    );
    // The moment about the pin is the force times c = 39.516 mm: 18.21163 N·m.
    assert_rel(
        "M_cf",
        c.centrifugal_moment(OMEGA_3000),
        460.871_047_113_268_7 * 39.516e-3,
        1e-12,
    );
}

#[test]
fn applied_moment_at_3000_rpm_by_hand() {
    let c = scooter_clutch();
    assert_rel("F_spr,c", c.spring_force_at_contact(), F_SPR_C, 1e-9);
    assert_rel("ΔM", c.applied_moment(OMEGA_3000), DM_3000, 1e-9);
}

#[test]
fn contact_speed_by_hand_sets_in_contact() {
    let c = scooter_clutch();
    // ω_e = 212.0560925 rad/s (2024.99 rpm), the hand closed form above.
    assert!(!c.in_contact(OMEGA_E * (1.0 - 1e-9)), "just below ω_e");
    assert!(c.in_contact(OMEGA_E * (1.0 + 1e-9)), "just above ω_e");
    assert!(!c.in_contact(0.0));
    assert!(
        !c.in_contact(OMEGA_LIFT),
        "swinging, not touching, at lift-off"
    );
    assert!(c.in_contact(OMEGA_3000));
    assert_rel("ω_e", c.contact_speed(), OMEGA_E, 1e-9);
    // physics.md §2: in contact iff ω_s ≥ ω_e, so the edge itself is in contact.
    assert!(c.in_contact(c.contact_speed()));
}

#[test]
fn spring_geometry_by_construction() {
    let c = scooter_clutch();
    assert_rel("φ_c", c.contact_rotation(), PHI_C, 1e-9);
    assert_rel("L(0)", c.spring_length(0.0), 38e-3, 1e-12);
    assert!(
        c.spring_extension(0.0).abs() < 1e-15,
        "no extension at rest"
    );
    assert_rel(
        "L(φ_c/2)",
        c.spring_length(PHI_C / 2.0),
        38.271_357_154_624_54e-3,
        1e-10,
    );
    assert_rel(
        "L(φ_c)",
        c.spring_length(PHI_C),
        38.543_855_448_951_454e-3,
        1e-10,
    );
    assert_rel(
        "ext(φ_c/2)",
        c.spring_extension(PHI_C / 2.0),
        EXT_HALF,
        1e-7,
    );
    assert_rel("ext(φ_c)", c.spring_extension(PHI_C), EXT_C, 1e-7);
    assert_rel("Δs_c", c.spring_extension_at_contact(), EXT_C, 1e-7);
    // The slope of L at rest is the virtual-work arm r_s1 − r_s2 = 50.655 − 0.887 = 49.768 mm
    // (a central difference with h = 1e-7 rad; the construction gives 49.76806 mm).
    let h = 1e-7;
    let slope = (c.spring_length(h) - c.spring_length(-h)) / (2.0 * h);
    assert_rel("dL/dφ", slope, 49.768e-3, 1e-4);
    // The source's model uses r_s1 + r_s2 = 51.542 mm for the moment (physics.md §7).
    assert_rel("spring arm", c.spring_arm(), 51.542e-3, 1e-12);
}

#[test]
fn swing_angle_by_hand_at_two_speeds() {
    let c = scooter_clutch();
    // Outward equilibrium at φ: m·r_cm·ω²·c = (F_pre + k·ext(φ))·(r_s1 + r_s2) + F_rbr·d, so
    // ω(φ) = √((F_pre + k·ext(φ))·0.051542 + 0.49852)/1.845239136e-4):
    //   φ_c/4 = 2.7203766217969404e-3 rad: ext 0.13553 mm → ω = 203.82875987963817 rad/s
    //   φ_c/2 = 5.440753243593881e-3 rad:  ext 0.27136 mm → ω = 206.60185159913723 rad/s
    assert_rel(
        "φ(203.83)",
        c.swing_angle(203.828_759_879_638_17, true),
        PHI_C / 4.0,
        1e-8,
    );
    assert_rel(
        "φ(206.60)",
        c.swing_angle(206.601_851_599_137_23, true),
        PHI_C / 2.0,
        1e-8,
    );
    // Limits: at rest below ω_lift = 201.0234 rad/s, at φ_c above ω_e = 212.0561 rad/s.
    assert_eq!(c.swing_angle(OMEGA_LIFT * (1.0 - 1e-9), true), 0.0);
    assert_rel(
        "φ above ω_e",
        c.swing_angle(OMEGA_E * (1.0 + 1e-9), true),
        PHI_C,
        1e-9,
    );
    // Check the quarter-angle extension the speed above rests on.
    assert_rel(
        "ext(φ_c/4)",
        c.spring_extension(PHI_C / 4.0),
        EXT_QUARTER,
        1e-7,
    );
}

#[test]
fn hysteresis_opens_a_band_between_the_two_branches() {
    let c = scooter_clutch_with_hysteresis();
    // Inward branch (the block opposes an inward swing, −F_rbr·d):
    // ω_in(φ) = √(((F_pre + k·ext(φ))·0.051542 − 0.49852)/1.845239136e-4):
    //   ω_in(φ_c/2) = 193.08292152184612 rad/s; below ω_lift = 201.02, so outward the shoe
    //   is still at rest there.
    let w_in = 193.082_921_521_846_12;
    assert_rel(
        "inward φ(193.08)",
        c.swing_angle(w_in, false),
        PHI_C / 2.0,
        1e-8,
    );
    assert_eq!(c.swing_angle(w_in, true), 0.0);
    // At the outward φ_c/2 speed, 206.60 rad/s, the inward branch sits on the drum already:
    // the release speed √((151.3157 × 0.051542 − 0.49852)/1.845239e-4) = 198.90820965187368
    // rad/s is below it.
    let w_out = 206.601_851_599_137_23;
    assert_rel("inward φ(206.60)", c.swing_angle(w_out, false), PHI_C, 1e-9);
    assert_rel(
        "outward φ(206.60)",
        c.swing_angle(w_out, true),
        PHI_C / 2.0,
        1e-8,
    );
    assert_rel("ω_release", c.release_speed(), 198.908_209_651_873_68, 1e-9);
    // Never less on the inward branch, strictly more inside the band, from ω_in(0) =
    // 187.10188598449315 rad/s to ω_e = 212.056 rad/s.
    let mut strictly = 0;
    for i in 0..=500 {
        let w = 170.0 + 0.1 * i as f64;
        let (inward, outward) = (c.swing_angle(w, false), c.swing_angle(w, true));
        assert!(inward >= outward, "at {w}: {inward} < {outward}");
        if inward > outward {
            strictly += 1;
            assert!(
                w > 187.1 && w < 212.06,
                "strict only in the band, not at {w}"
            );
        }
    }
    // The band is 187.102 to 212.056 rad/s: 249 of the 0.1 rad/s steps (187.2 to 212.0).
    assert_eq!(strictly, 249);

    // Without hysteresis the branches are one.
    let plain = scooter_clutch();
    for w in [
        0.0, 190.0, 193.083, 201.5, 203.8, 206.6, 210.0, 212.1, 300.0,
    ] {
        assert_eq!(
            plain.swing_angle(w, false),
            plain.swing_angle(w, true),
            "at {w}"
        );
    }
}

#[test]
fn shoe_loads_slipping_by_hand() {
    let c = scooter_clutch();
    // Energizing shoe, slipping at 3000 rpm, μ = μ_d = 0.1:
    //   lever = a·I_N − μ·I_F = 0.046 × 0.7781173 − 0.1 × 0.0484835 = 0.030945043786835654 m
    //   p_a = sin 90°·ΔM/(b·r·lever) = 9.914148/(0.023 × 0.0725 × 0.0309450) = 192 131.45425 Pa
    //   T = n·μ·r·K·ΔM/lever = 3 × 0.1 × 0.0725 × 0.8910065 × 9.914148/0.0309450 = 6.2087541 N·m
    //   normal resultant = p_a·b·r·|(∫sinθcosθ, ∫sin²θ)| (vector integral of the pressure):
    //     (112.2335, 249.2926) N → 273.3919456216776 N;   friction = μ·N = 27.33919456 N
    let (t_e, pa_e, n_e) = (
        6.208_754_073_034_038,
        192_131.454_250_400_25,
        273.391_945_621_677_6,
    );
    let l = c.shoe_loads(OMEGA_3000, t_e, ShoeAction::Energizing, true);
    assert_rel("μ_eff E", l.friction_coefficient, 0.1, 1e-9);
    assert_rel("p_a E", l.peak_pressure, pa_e, 1e-9);
    assert_rel("N E", l.normal_force, n_e, 1e-9);
    assert_rel("F_f E", l.friction_force, 27.339_194_562_167_762, 1e-9);
    assert_rel("F_cf", l.centrifugal_force, F_CF_3000, 1e-12);

    // De-energizing shoe, μ_d: lever = 0.046 × 0.7781173 + 0.1 × 0.0484835 = 0.04064174374914556
    //   p_a = 146 290.8752 Pa, T = 4.727409528 N·m, N = 208.1634533 N, F_f = 20.81634533 N.
    let l = c.shoe_loads(
        OMEGA_3000,
        4.727_409_528_430_281,
        ShoeAction::Deenergizing,
        true,
    );
    assert_rel("μ_eff D", l.friction_coefficient, 0.1, 1e-9);
    assert_rel("p_a D", l.peak_pressure, 146_290.875_246_514_1, 1e-9);
    assert_rel("N D", l.normal_force, 208.163_453_331_376_08, 1e-9);
    assert_rel("F_f D", l.friction_force, 20.816_345_333_137_61, 1e-9);
}

#[test]
fn shoe_loads_give_back_the_torque() {
    let c = scooter_clutch();
    for (action, torque) in [
        (ShoeAction::Energizing, 6.208_754_073_034_038),
        (ShoeAction::Deenergizing, 4.727_409_528_430_281),
        (ShoeAction::Energizing, 3.0),
    ] {
        let l = c.shoe_loads(OMEGA_3000, torque, action, true);
        // The torque of the distributed friction: n·∫μ·p·b·r²dθ = n·μ·(p_a/sin θa)·b·r²·K.
        let from_pressure = 3.0 * l.friction_coefficient * l.peak_pressure * B * R * R * K;
        assert_rel("n·μ·p_a·b·r²·K", from_pressure, torque, 1e-9);
        // Moment balance about the pin with the loads found: M_N − ε·M_f = ΔM, with
        // M_N = p_a·b·r·a·I_N and M_f = μ·p_a·b·r·I_F.
        let m_n = l.peak_pressure * B * R * A * I_N;
        let m_f = l.friction_coefficient * l.peak_pressure * B * R * I_F;
        assert_rel("ΔM", m_n - action.epsilon() * m_f, DM_3000, 1e-9);
        // The normal resultant of p_a·sin θ·b·r·dθ, directions along OA and across it:
        // p_a·b·r·|(S, I_N)| with the quadrature values of S and I_N.
        let normal = l.peak_pressure * B * R * S.hypot(I_N);
        assert_rel("N from p_a", l.normal_force, normal, 1e-9);
        // The friction *resultant* times r is not the torque for a long shoe: the tangential
        // elements turn along the arc, so |∑dF| < ∑|dF|. n·F_f·r = T·|(S, I_N)|/K
        // = T × 0.853342/0.891007 = 0.9577243271878727·T (4.2 % short).
        let n_ff_r = 3.0 * l.friction_force * R;
        assert_rel("n·F_f·r", n_ff_r, 0.957_724_327_187_872_7 * torque, 1e-9);
    }
}

#[test]
fn shoe_loads_stuck_stay_within_static_friction() {
    let c = scooter_clutch();
    // Static capacity (energizing, μ_s = 0.2): lever = 0.0260966938056807 m,
    // T_s = 3 × 0.2 × 0.0725 × 0.8910065 × 9.914148/0.0260967 = 14.724483345082573 N·m.
    let t_s = 14.724_483_345_082_573;
    let at_capacity = c.shoe_loads(OMEGA_3000, t_s, ShoeAction::Energizing, true);
    assert_rel("μ_eff at T_s", at_capacity.friction_coefficient, 0.2, 1e-9);
    assert_rel(
        "p_a at T_s",
        at_capacity.peak_pressure,
        227_826.417_740_044_65,
        1e-9,
    );
    // Stuck at half of it: μ from T = n·μ·r·K·ΔM/(a·I_N − μ·I_F) by bisection on μ (not the
    // code's closed form): μ_eff = 0.11566761389821492, p_a = 196 966.4715 Pa, N = 280.2719 N.
    let half = c.shoe_loads(OMEGA_3000, 0.5 * t_s, ShoeAction::Energizing, true);
    assert_rel(
        "μ_eff at T_s/2",
        half.friction_coefficient,
        0.115_667_613_898_214_92,
        1e-9,
    );
    assert!(half.friction_coefficient <= 0.2);
    assert_rel(
        "p_a at T_s/2",
        half.peak_pressure,
        196_966.471_479_672_04,
        1e-9,
    );
    assert_rel("N at T_s/2", half.normal_force, 280.271_895_459_054_1, 1e-9);
    // Limit: stuck with no torque to carry, no friction; the pressure is then the frictionless
    // ΔM/(b·r·a·I_N) = 9.914148/(0.023 × 0.0725 × 0.046 × 0.7781173) = 166 106.5252 Pa.
    let none = c.shoe_loads(OMEGA_3000, 0.0, ShoeAction::Energizing, true);
    assert_eq!(none.friction_coefficient, 0.0);
    assert_eq!(none.friction_force, 0.0);
    assert_rel("p_a(μ=0)", none.peak_pressure, 166_106.525_219_299_45, 1e-9);
    // Off the drum: nothing but the centrifugal force.
    let off = c.shoe_loads(OMEGA_3000, 5.0, ShoeAction::Energizing, false);
    assert_eq!(
        (
            off.friction_coefficient,
            off.peak_pressure,
            off.normal_force,
            off.friction_force
        ),
        (0.0, 0.0, 0.0, 0.0)
    );
    assert_rel("F_cf off the drum", off.centrifugal_force, F_CF_3000, 1e-12);
}

// ---------------------------------------------------------------------------------------------
// Thermal nodes (docs/thermal.md §1, §3), defaults.

/// Without a linkage the spring is drawn from an assumed 38 mm rest length, scaled with the
/// geometry, and its extension grows in proportion to the swing. At geo_scale = 1.2 with a
/// given 4.5 mm extension at contact: L(0) = 38 × 1.2 = 45.6 mm, the extension at contact
/// 4.5 × 1.2 = 5.4 mm, so L(φ_c/2) = 45.6 + 2.7 = 48.3 mm and L(φ_c) = 51.0 mm.
#[test]
fn a_spring_without_a_linkage_scales_with_the_geometry() {
    let c = Clutch::new(ClutchParams {
        spring_preload: 135.0,
        spring_extension: SpringExtension::AtContact(4.5e-3),
        geo_scale: 1.2,
        ..ClutchParams::paper()
    })
    .expect("valid");
    let phi_c = c.contact_rotation();
    assert_rel("Δs_c", c.spring_extension_at_contact(), 5.4e-3, 1e-12);
    assert_rel("L(0)", c.spring_length(0.0), 45.6e-3, 1e-12);
    assert_rel("L(φ_c/2)", c.spring_length(phi_c / 2.0), 48.3e-3, 1e-12);
    assert_rel("L(φ_c)", c.spring_length(phi_c), 51.0e-3, 1e-12);
}

#[test]
fn drum_and_shoe_capacities_by_hand() {
    let p = ThermalParams::default();
    // C_d = m·c = 0.7 kg × 434 J/(kg·K) (AISI 1010) = 303.8 J/K.
    assert_rel("C_d", p.drum_capacity(), 303.8, 1e-12);
    // C_s = n·m·c_s = 3 × 0.1 kg × 880 J/(kg·K) = 264 J/K.
    assert_rel("C_s", p.shoe_capacity(&scooter_clutch()), 264.0, 1e-12);
    // A heavier drum, by hand: 1.5 kg × 434 = 651 J/K.
    let heavy = ThermalParams {
        drum_mass: 1.5,
        ..ThermalParams::default()
    };
    assert_rel("C_d(1.5 kg)", heavy.drum_capacity(), 651.0, 1e-12);
}

#[test]
fn the_shoe_node_relaxes_toward_ambient_with_its_time_constant() {
    let nodes = Nodes::new(&ThermalParams::default(), &scooter_clutch());
    let ta = c_to_k(25.0);
    assert_rel("T_a", nodes.ambient, 298.15, 1e-15);
    // Shoes 100 K over ambient, drum at ambient, no heat, off the drum, at rest:
    // dT_s/dt = −G_s·(T_s − T_a)/C_s = −0.08 × 100/264 = −0.030303030 K/s (τ = 264/0.08 =
    // 3300 s); the drum has nothing to do.
    let r = nodes.rates_with_factors(ta, ta + 100.0, 0.0, 0.0, 0.0, false);
    assert_rel("dT_s/dt still", r.shoe, -0.080 * 100.0 / 264.0, 1e-12);
    assert_eq!(r.drum, 0.0);
    assert_rel("cooling still", r.cooling, 8.0, 1e-12);
    // At 10 m/s (factor 1): G_s = 0.4 W/K, −0.4 × 100/264 = −0.15151515 K/s (τ = 660 s).
    let r = nodes.rates_with_factors(ta, ta + 100.0, 0.0, 0.0, 1.0, false);
    assert_rel("dT_s/dt 10 m/s", r.shoe, -0.151_515_151_515_151_5, 1e-12);
    // At 5 m/s through `rates`: (5/10)^0.8 = 0.5743491774985174, G_s = 0.08 + 0.32 × 0.57435 =
    // 0.2637917367995256 W/K, dT_s/dt = −0.09992111242406274 K/s.
    let r = nodes.rates(ta, ta + 100.0, 0.0, 5.0, 5.0, false);
    assert_rel("dT_s/dt 5 m/s", r.shoe, -0.099_921_112_424_062_74, 1e-9);
    // Each node at its own rim speed: shoes at rest on a drum turning at 10 m/s cool as still
    // air, −0.08 × 100/264 K/s; shoes at 5 m/s in a drum at rest as at 5 m/s.
    let r = nodes.rates(ta, ta + 100.0, 0.0, 10.0, 0.0, false);
    assert_rel("dT_s/dt shoes still", r.shoe, -0.080 * 100.0 / 264.0, 1e-12);
    let r = nodes.rates(ta, ta + 100.0, 0.0, 0.0, 5.0, false);
    assert_rel(
        "dT_s/dt shoes 5 m/s",
        r.shoe,
        -0.099_921_112_424_062_74,
        1e-9,
    );
    // Stepping the node (explicit Euler, 1 s steps) for one time constant, 3300 s, leaves
    // 100·e⁻¹ = 36.788 K of the excess (Euler: 100·(1 − 1/3300)^3300 = 36.7824 K).
    let mut ts = ta + 100.0;
    for _ in 0..3300 {
        ts += nodes.rates_with_factors(ta, ts, 0.0, 0.0, 0.0, false).shoe;
    }
    assert!(
        ((ts - ta) - 100.0 / std::f64::consts::E).abs() < 0.01,
        "after τ: {} K over ambient",
        ts - ta
    );
}

#[test]
fn the_nodes_split_heat_and_conduct_by_hand() {
    let nodes = Nodes::new(&ThermalParams::default(), &scooter_clutch());
    let ta = c_to_k(25.0);
    // 1 kW of slip heat at ambient: f = 14 738/(14 738 + 1000) = 0.9364595247172449;
    // dT_d/dt = 936.46/303.8 = 3.0824869 K/s, dT_s/dt = 63.54/264 = 0.24068362 K/s.
    let r = nodes.rates_with_factors(ta, ta, 1000.0, 0.0, 0.0, true);
    assert_rel("drum heating", r.drum, 3.082_486_914_803_307_6, 1e-9);
    assert_rel("shoe heating", r.shoe, 0.240_683_618_495_284_4, 1e-9);
    // Drum 50 K over ambient, shoes at ambient, on the drum, at rest:
    //   conduction 0.9 × 50 = 45 W, convection 0.24 × 50 = 12 W,
    //   radiation 0.7 × 5.670374419e-8 × 0.03 × (348.15⁴ − 298.15⁴) = 8.0847214 W;
    //   dT_d/dt = −65.0847214/303.8 = −0.21423542 K/s, dT_s/dt = 45/264 = 0.17045455 K/s.
    let r = nodes.rates_with_factors(ta + 50.0, ta, 0.0, 0.0, 0.0, true);
    assert_rel("drum cooling", r.drum, -0.214_235_422_590_821_73, 1e-9);
    assert_rel("shoe from drum", r.shoe, 0.170_454_545_454_545_44, 1e-12);
    // Off the drum the contact conducts nothing: the shoes stay put.
    let r = nodes.rates_with_factors(ta + 50.0, ta, 0.0, 0.0, 0.0, false);
    assert_eq!(r.shoe, 0.0);
}

// ---------------------------------------------------------------------------------------------
// Limits.

#[test]
fn every_kind_of_bound_on_both_sides_of_its_edge() {
    let below = |x: f64| x.next_down();
    let above = |x: f64| x.next_up();
    // Closed low, closed high: shoes 2 to 12.
    let l = limits::SHOES;
    assert!(l.allows(2.0) && l.allows(12.0) && l.allows(7.0));
    assert!(!l.allows(below(2.0)) && !l.allows(above(12.0)));
    // Closed low, open high: lining start 0 to 180°.
    let l = limits::LINING_START_DEG;
    assert!(l.allows(0.0) && l.allows(below(180.0)));
    assert!(!l.allows(below(0.0)) && !l.allows(180.0));
    // Open low, open high.
    let l = Limit::new("x", Bound::Open(-1.0), Bound::Open(1.0));
    assert!(!l.allows(-1.0) && l.allows(above(-1.0)));
    assert!(!l.allows(1.0) && l.allows(below(1.0)));
    // Open low, closed high.
    let l = Limit::new("x", Bound::Open(0.0), Bound::Closed(5.0));
    assert!(!l.allows(0.0) && l.allows(above(0.0)));
    assert!(l.allows(5.0) && !l.allows(above(5.0)));
    // Another key's value: OpenAt low, ClosedAt high.
    let l = Limit::new(
        "lining_max_c",
        Bound::OpenAt(25.0, "ambient_c"),
        Bound::ClosedAt(1000.0, "cap_c"),
    );
    assert!(!l.allows(25.0) && l.allows(above(25.0)));
    assert!(l.allows(1000.0) && !l.allows(above(1000.0)));
    // ClosedAt low, OpenAt high.
    let l = Limit::new("y", Bound::ClosedAt(-3.0, "lo"), Bound::OpenAt(3.0, "hi"));
    assert!(l.allows(-3.0) && !l.allows(below(-3.0)));
    assert!(!l.allows(3.0) && l.allows(below(3.0)));
    // Free on one side, then both.
    let l = Limit::new("z", Bound::Free, Bound::Closed(0.0));
    assert!(l.allows(-1e300) && l.allows(0.0) && !l.allows(above(0.0)));
    let l = Limit::new("z", Bound::Open(0.0), Bound::Free);
    assert!(l.allows(1e300) && !l.allows(0.0));
    let l = Limit::new("z", Bound::Free, Bound::Free);
    assert!(l.allows(-1e300) && l.allows(1e300));
    // Never a non-finite value.
    for v in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        assert!(!l.allows(v) && !limits::SHOES.allows(v), "{v}");
    }
}

#[test]
fn a_range_says_itself_and_names_its_key() {
    let cases: [(Limit, &str); 6] = [
        (limits::SHOES, "2 <= shoes <= 12"),
        (limits::LINING_START_DEG, "0 <= lining_start_deg < 180"),
        (limits::GEO_SCALE, "0.5 <= geo_scale <= 2"),
        (
            Limit::new(
                "lining_max_c",
                Bound::OpenAt(25.0, "ambient_c"),
                Bound::ClosedAt(1000.0, "cap_c"),
            ),
            "ambient_c = 25 < lining_max_c <= cap_c = 1000",
        ),
        (Limit::new("k", Bound::Open(0.0), Bound::Free), "> 0"),
        (Limit::new("k", Bound::Free, Bound::Closed(5.5)), "<= 5.5"),
    ];
    for (l, words) in cases {
        let allowed = l.allowed();
        assert!(!allowed.is_empty());
        assert_eq!(allowed, words);
    }
    // The error names the key, the value and the range.
    let e = limits::SHOES.check(13.0).expect_err("13 shoes").to_string();
    assert_eq!(e, "shoes = 13 is out of range: allowed 2 <= shoes <= 12");
    let e = Limit::new("k", Bound::Open(0.0), Bound::Free)
        .check(-1.0)
        .expect_err("negative")
        .to_string();
    assert_eq!(e, "k = -1 is out of range: allowed > 0");
    assert_eq!(limits::SHOES.check(12.0), Ok(12.0));
}

// ---------------------------------------------------------------------------------------------
// Speed traces. A hand-made trace that starts at t = 10 s:
//   (10 s, 0), (12 s, 3 m/s), (16 s, 3 m/s), (17 s, 1 m/s)
//   slopes 3/2 = 1.5, 0, −2/1 = −2 m/s²;
//   knots: start 10, midpoints 11, 14, 16.5, end 17; accelerations 0, 1.5, 0, −2, 0.

fn hand_trace() -> SpeedTrace {
    SpeedTrace::new(
        "hand",
        &[(10.0, 0.0), (12.0, 3.0), (16.0, 3.0), (17.0, 1.0)],
    )
    .expect("valid")
}

#[test]
fn trace_slopes_and_knots_by_hand() {
    let t = hand_trace();
    assert_eq!(t.slope(0, 11.0), 1.5);
    assert_eq!(t.slope(1, 13.0), 0.0);
    assert_eq!(t.slope(2, 16.5), -2.0);
    assert_eq!(t.slope(2, 17.0), 0.0, "held after the end");
    assert_eq!(t.slope(0, 9.0), 0.0, "held before the start");
    assert_eq!(
        t.slope(0, 10.0),
        1.5,
        "the first segment holds from its start"
    );
    assert_eq!(t.slope(2, 17.0 - 1e-9), -2.0, "and the last up to its end");
    assert_eq!(t.max_slope(), 2.0);
    assert_eq!(t.acceleration_knots(), &[10.0, 11.0, 14.0, 16.5, 17.0]);
    for (time, piece) in [
        (10.0, 0),
        (10.5, 0),
        (11.0, 1),
        (13.9, 1),
        (14.0, 2),
        (16.5, 3),
        (16.9, 3),
        (17.0, 4),
        (9.9, 4),
        (30.0, 4),
    ] {
        assert_eq!(t.acceleration_piece(time), piece, "piece at {time}");
    }
}

#[test]
fn trace_acceleration_by_hand() {
    let t = hand_trace();
    let a = |x: f64| t.acceleration_on(t.acceleration_piece(x), x);
    // 10.5 s: 0 + 1.5 × (0.5/1) = 0.75; 12.5 s: 1.5 + (0 − 1.5) × 1.5/3 = 0.75;
    // 15 s: 0 + (−2 − 0) × 1/2.5 = −0.8; 16.75 s: −2 + 2 × 0.25/0.5 = −1.
    let close = |x: f64, y: f64| (x - y).abs() < 1e-12;
    assert!(close(a(10.5), 0.75), "{}", a(10.5));
    assert!(close(a(12.5), 0.75), "{}", a(12.5));
    assert!(close(a(15.0), -0.8), "{}", a(15.0));
    assert!(close(a(16.75), -1.0), "{}", a(16.75));
    assert_eq!(
        (a(11.0), a(14.0), a(16.5)),
        (1.5, 0.0, -2.0),
        "the slopes at the midpoints"
    );
    assert_eq!((a(10.0), a(17.0), a(9.0), a(20.0)), (0.0, 0.0, 0.0, 0.0));
    // Frozen piece 0 read beyond its end: 1.5 × (11.5 − 10)/1 = 2.25.
    assert!(close(t.acceleration_on(0, 11.5), 2.25));
}

#[test]
fn trace_distance_by_hand() {
    let t = hand_trace();
    // Trapezoids: ½·3·2 + 3·4 + ½·(3 + 1)·1 = 3 + 12 + 2 = 17 m.
    assert_eq!(t.distance_between(10.0, 17.0), 17.0);
    assert_eq!(t.distance(), 17.0);
    // 11 to 16.5 s: ½(1.5 + 3)·1 + 3·4 + ½(3 + 2)·0.5 = 2.25 + 12 + 1.25 = 15.5 m.
    assert!((t.distance_between(11.0, 16.5) - 15.5).abs() < 1e-12);
    // Outside the span the end speeds hold: 0 before, 1 m/s after (17 to 20 s: 3 m).
    assert_eq!(t.distance_between(8.0, 10.0), 0.0);
    assert!((t.distance_between(17.0, 20.0) - 3.0).abs() < 1e-12);
    // 16.5 to 19 s: ½(2 + 1)·0.5 + 1·2 = 2.75 m.
    assert!((t.distance_between(16.5, 19.0) - 2.75).abs() < 1e-12);
}

#[test]
fn a_cycle_is_stopped_where_its_trace_stands_still() {
    let cycle = |trace: SpeedTrace| Cycle {
        scooter: Scooter::paper(),
        trace,
        rider: Rider::default_for_wmtc(),
        trace_tolerance: DEFAULT_TRACE_TOLERANCE,
        laps: 1,
    };
    // (0, 0), (2, 0), (4, 2), (6, 0), (8, 0): at rest on [0, 2) and [6, 8], moving between.
    let c = cycle(
        SpeedTrace::new(
            "stop",
            &[(0.0, 0.0), (2.0, 0.0), (4.0, 2.0), (6.0, 0.0), (8.0, 0.0)],
        )
        .expect("valid"),
    );
    for (t, stopped) in [
        (-1.0, true),
        (1.0, true),
        (2.0, false),
        (3.0, false),
        (5.9, false),
        (6.0, true),
        (7.0, true),
        (8.0, true),
        (20.0, true),
    ] {
        assert_eq!(c.stopped(t), stopped, "at {t} s");
    }
    // The hand trace starts at rest and ends at 1 m/s.
    let c = cycle(hand_trace());
    assert!(c.stopped(9.0));
    assert!(!c.stopped(10.0), "it moves off at its first point");
    assert!(!c.stopped(18.0), "it ends moving");
}

#[test]
fn the_default_trace_tolerance_is_2_km_h() {
    // 2 km/h = 2000 m/3600 s = 0.5555… m/s.
    assert!((DEFAULT_TRACE_TOLERANCE - 0.555_555_555_555_555_6).abs() < 1e-15);
    assert!((DEFAULT_TRACE_TOLERANCE * 3600.0 / 1000.0 - 2.0).abs() < 1e-12);
}

/// The vehicle's speed per rad/s of the driven shaft is r_r/n2: the paper scooter's 236.4 mm
/// rear wheel behind n2 = 5 gives 0.2364/5 = 0.04728 m; the paper's constant torques have no
/// vehicle.
#[test]
fn the_vehicle_speed_per_driven_rad_s_is_the_wheel_over_the_second_ratio() {
    let scooter = Scooter::paper();
    assert_eq!(scooter.rear_wheel_radius, 0.2364, "the scene's 236.4 mm");
    let v = Drive::Scooter(scooter.clone()).speed_per_driven(5.0);
    assert!((v.expect("a vehicle") - 0.04728).abs() < 1e-15, "{v:?}");
    let cycle = Drive::Cycle(Box::new(Cycle {
        scooter,
        trace: hand_trace(),
        rider: Rider::default_for_wmtc(),
        trace_tolerance: DEFAULT_TRACE_TOLERANCE,
        laps: 1,
    }));
    assert!((cycle.speed_per_driven(4.0).expect("a vehicle") - 0.0591).abs() < 1e-15);
    let phases = Drive::Phases(vec![TorquePhase {
        start: 0.0,
        input_torque: 10.0,
        load_torque: 0.0,
    }]);
    assert_eq!(phases.speed_per_driven(5.0), None);
    assert!(!phases.has_vehicle() && cycle.has_vehicle());
}

/// A trace ridden several laps: (0, 0), (2 s, 3 m/s), (4 s, 0) three times is 0, 2, 4, … 12 s
/// with the joints shared, and its laps end at 4, 8 and 12 s. The hand trace ends at 1 m/s,
/// not at its start's 0, so it can be ridden once but not twice (a jump at the joint); nor can
/// a trace that ends on another grade than it starts.
#[test]
fn a_trace_repeats_only_when_it_ends_where_it_starts() {
    let closed = SpeedTrace::new("closed", &[(0.0, 0.0), (2.0, 3.0), (4.0, 0.0)]).expect("valid");
    let three = closed.repeated(3).expect("closed");
    assert_eq!(
        three.times(),
        &[0.0, 2.0, 4.0, 6.0, 8.0, 10.0, 12.0],
        "joints shared"
    );
    assert_eq!(three.speed(6.0), 3.0);
    assert_eq!(three.speed(8.0), 0.0);
    let cycle = Cycle {
        scooter: Scooter::paper(),
        trace: three,
        rider: Rider::default_for_wmtc(),
        trace_tolerance: DEFAULT_TRACE_TOLERANCE,
        laps: 3,
    };
    assert_eq!(cycle.lap_ends(), vec![4.0, 8.0, 12.0]);

    let open = hand_trace();
    assert_eq!(open.repeated(1).expect("once").times(), open.times());
    let err = open.repeated(2).expect_err("ends at 1 m/s");
    assert_eq!(err.index, 3, "the last point");
    assert!(err.rule.contains("ends at its start speed"), "{}", err.rule);

    let graded = closed
        .clone()
        .with_grades(vec![0.01, 0.02, 0.03])
        .expect("valid grades");
    assert!(graded.repeated(1).is_ok());
    let err = graded.repeated(2).expect_err("ends on another grade");
    assert!(err.rule.contains("start grade"), "{}", err.rule);
}

/// The road's grade is linear between the points and held beyond the ends: on (0, 1 %),
/// (2 s, 3 %), (4 s, 2 %) it is 2 % at 1 s, 3 % at the knot, 2.5 % at 3 s, 1 % before the start
/// and 2 % after the end. A trace without grades has none.
#[test]
fn the_grade_is_linear_between_the_points() {
    let closed = SpeedTrace::new("closed", &[(0.0, 0.0), (2.0, 3.0), (4.0, 0.0)]).expect("valid");
    assert_eq!(closed.grade_on(0, 1.0), None);
    let graded = closed
        .clone()
        .with_grades(vec![0.01, 0.03, 0.02])
        .expect("valid grades");
    for (t, want) in [
        (1.0, 0.02),
        (2.0, 0.03),
        (3.0, 0.025),
        (-1.0, 0.01),
        (5.0, 0.02),
    ] {
        let g = graded.grade_on(graded.segment(t), t).expect("graded");
        assert!((g - want).abs() < 1e-15, "t = {t} s: {g}, want {want}");
    }
    // Grades steeper than neither −45° nor 45° (±100 %): the edge itself is refused, either way.
    let below = std::f64::consts::FRAC_PI_4.next_down();
    for g in [below, -below] {
        assert!(closed.clone().with_grades(vec![0.0, g, 0.0]).is_ok(), "{g}");
    }
    for g in [std::f64::consts::FRAC_PI_4, -std::f64::consts::FRAC_PI_4] {
        let e = closed
            .clone()
            .with_grades(vec![0.0, g, 0.0])
            .expect_err("45° is no road");
        assert_eq!(e.index, 1);
        assert!(
            e.rule.contains("between -100 % and 100 % (45°)"),
            "{}",
            e.rule
        );
    }
}

/// A trace that starts later than 0 repeats with its own length, not its end time: (5 s, 0),
/// (7 s, 3 m/s), (9 s, 0) is 4 s long, and twice it is 5, 7, 9, 11, 13 s.
#[test]
fn a_late_trace_repeats_with_its_own_length() {
    let late = SpeedTrace::new("late", &[(5.0, 0.0), (7.0, 3.0), (9.0, 0.0)]).expect("valid");
    let two = late.repeated(2).expect("closed");
    assert_eq!(two.times(), &[5.0, 7.0, 9.0, 11.0, 13.0]);
    assert_eq!(two.speed(11.0), 3.0);
}

/// A zero lining gap (the range's lower edge) puts the toe on the drum at rest: no swing to
/// contact, for every geometry scale. The triangle's two angles are then equal and their
/// difference is rounding, ±1e-16 rad, taken as 0; it was refused as "the toe cannot reach
/// the drum" at geo_scale 1.2, where the rounding fell below zero.
#[test]
fn a_zero_lining_gap_needs_no_swing_to_contact() {
    for g in [0.8, 1.0, 1.2, 1.5, 2.0] {
        let c = Clutch::new(ClutchParams {
            lining_gap: 0.0,
            geo_scale: g,
            spring_extension: SpringExtension::AtContact(4.5e-3),
            ..ClutchParams::paper()
        })
        .unwrap_or_else(|e| panic!("geo_scale {g}: {e}"));
        assert_eq!(c.contact_rotation(), 0.0, "geo_scale {g}");
        // The spring is at its contact extension from the start (4.5 mm, scaled), not 0/0.
        assert_rel("Δs at rest", c.spring_extension(0.0), 4.5e-3 * g, 1e-12);
        assert_eq!(c.swing_angle(0.0, true), 0.0, "geo_scale {g}");
    }
}

/// The toe's swing to contact, found by construction: the toe point P at ρ0 = r − x_max =
/// 68 mm and angle θ2 from O→A is turned about the pin A (a = 46 mm) until |OP| = ρ0 + g =
/// 68.5 mm, by bisection on the rotated coordinates (python3, 200 halvings), not by the
/// triangle's cosine and sine rules. Below θ2 = acos(a/ρ0) = 47.5° the toe's angle at the pin
/// is obtuse, and the sine rule's plain asin swung a 40° toe 16.84° to contact (contact at
/// 3416 rpm instead of 1810).
#[test]
fn the_toe_swings_to_the_drum_about_its_pin_at_any_toe_angle() {
    for (toe_deg, swing_deg) in [
        (93.0, 0.623_464_396_460_085_1),
        (60.0, 0.720_863_467_526_741_6),
        (47.0, 0.854_755_057_904_861_5),
        (40.0, 0.973_635_682_613_057_8),
        (30.0, 1.255_454_459_826_318),
    ] {
        let c = Clutch::new(ClutchParams {
            lining_start: 10f64.to_radians(),
            lining_end: f64::to_radians(toe_deg),
            ..ClutchParams::paper()
        })
        .unwrap_or_else(|e| panic!("toe at {toe_deg}°: {e}"));
        assert_rel(
            &format!("φ_c at a {toe_deg}° toe"),
            c.contact_rotation().to_degrees(),
            swing_deg,
            1e-9,
        );
    }
}

/// A linkage whose angle γ at pin A is obtuse (L_B² > |AB|² + |A S2|²): L_A = 52, L_B = 95,
/// |A S2| = 30, L0 = 25 mm with |AB| = 2·46·sin 60° = 79.674 mm gives γ = 111.82°. Built by
/// coordinates (python3): A = (0, 0), B = (|AB|, 0), S2 where the circles |A S2| = 30 and
/// |B S2| = 95 meet above AB, S1 at L_A from A, β = 39.79° beyond A→S2 (the spring triangle's
/// cosine rule); each shoe turns its anchor about its own pin by φ. Then |S1 S2| is 25 mm at rest
/// and 25.44044 mm at the paper's φ_c = 0.62346°. It was refused ("gives a rest length of
/// 22.0697 mm"): the sine rule's asin closed the triangle on the acute side.
#[test]
fn a_linkage_with_an_obtuse_angle_at_the_pin_is_built_by_its_own_triangle() {
    let link = |l_b: f64, l0: f64| ClutchParams {
        spring_extension: SpringExtension::Linkage(super::clutch::Linkage {
            own_anchor: 52e-3,
            neighbour_anchor: l_b,
            pin_to_neighbour_anchor: 30e-3,
            rest_length: l0,
        }),
        ..ClutchParams::paper()
    };
    let c = Clutch::new(link(95e-3, 25e-3)).expect("a linkage that closes");
    let gamma = c.linkage().expect("a linkage").gamma;
    assert_rel("γ", gamma.to_degrees(), 111.821_827_860_394_59, 1e-12);
    assert_rel("L(0)", c.spring_length(0.0), 25e-3, 1e-12);
    assert_rel(
        "L(φ_c/2)",
        c.spring_length(PHI_C / 2.0),
        25.218_469_310_476_273e-3,
        1e-10,
    );
    assert_rel(
        "L(φ_c)",
        c.spring_length(PHI_C),
        25.440_435_386_896_99e-3,
        1e-10,
    );
    // With L0 = 38 mm the same linkage shortens the spring from the start: dL/dφ at rest is
    // −17.566 mm/rad (a central difference of the coordinates' |S1 S2|, h = 1e-6 rad). A
    // tension spring that pulls less as the shoe swings out cannot hold it, and is refused.
    let e = Clutch::new(link(95e-3, 38e-3))
        .expect_err("a spring that shortens")
        .to_string();
    assert!(
        e.contains("shortens the spring as the shoe swings out (dL/dφ = -17.566 mm/rad at a swing of 0.000°"),
        "{e}"
    );
}

/// A spring that stretches most before contact: L_A = 60.72, L_B = 46.48, |A S2| = 94.26,
/// L0 = 108.25 mm with x_max = 21.55, g = 14.55 mm and the toe at 165.66° (heel at 50°) swings
/// φ_c = 29.341° to contact (the bisection on rotated coordinates above), and by the
/// coordinates' |S1 S2| the spring peaks at 109.169 mm at 16.8°: dL/dφ is +6.263 mm/rad at rest
/// and −4.708 mm/rad at contact. A shoe held back by that peak stays off the drum above the
/// contact speed the spring's length at contact gives (1738 rpm against 1820 rpm to pass the
/// peak). Refused, with the rate at contact.
#[test]
fn a_spring_that_stretches_most_before_contact_is_refused() {
    let e = Clutch::new(ClutchParams {
        spring_extension: SpringExtension::Linkage(super::clutch::Linkage {
            own_anchor: 60.72e-3,
            neighbour_anchor: 46.48e-3,
            pin_to_neighbour_anchor: 94.26e-3,
            rest_length: 108.25e-3,
        }),
        body_clearance: 21.55e-3,
        lining_gap: 14.55e-3,
        lining_start: 50f64.to_radians(),
        lining_end: 165.66f64.to_radians(),
        ..ClutchParams::paper()
    })
    .expect_err("a spring that peaks mid-swing")
    .to_string();
    assert!(
        e.contains("(dL/dφ = -4.708 mm/rad at a swing of 29.341° of the 29.341° to contact"),
        "{e}"
    );
}

/// The shoe's own geometry, each rule on both sides of its edge (the source's clutch
/// otherwise). The centrifugal force acts along O→centre of mass, so its arm about the pin A is
/// a·sin ψ ≤ a = 46 mm (the source's c = 39.516 mm is ψ = 59.21°); the centre of mass lies
/// inside the 72.5 mm drum; three linings fit around the drum when each spans at most 120°.
#[test]
fn a_shoe_fits_its_pin_its_drum_and_its_neighbours() {
    let build = |f: &dyn Fn(&mut ClutchParams)| {
        let mut p = ClutchParams::paper();
        f(&mut p);
        Clutch::new(p).map(|_| ()).map_err(|e| e.to_string())
    };
    assert_eq!(build(&|p| p.centrifugal_arm = 46e-3), Ok(()));
    let e = build(&|p| p.centrifugal_arm = 46.001e-3).expect_err("c > a");
    assert!(
        e.contains("centrifugal_arm_mm") && e.contains("at most pin_radius_mm = 46"),
        "{e}"
    );
    assert_eq!(build(&|p| p.shoe_cm_radius = 72.499e-3), Ok(()));
    let e = build(&|p| p.shoe_cm_radius = 72.5e-3).expect_err("r_cm = r");
    assert!(
        e.contains("shoe_cm_radius_mm") && e.contains("smaller than drum_radius_mm = 72.5"),
        "{e}"
    );
    assert_eq!(build(&|p| p.lining_end = 153f64.to_radians()), Ok(()));
    let e = build(&|p| p.lining_end = 153.001f64.to_radians()).expect_err("overlap");
    assert!(
        e.contains("at most lining_start_deg + 360°/shoes = 33 + 120 = 153"),
        "{e}"
    );
    // Four shoes leave 90° each: the source's 60° linings fit, 93° do not.
    assert_eq!(build(&|p| p.shoes = 4), Ok(()));
    let e = build(&|p| {
        p.shoes = 4;
        p.lining_start = 0.0;
    })
    .expect_err("overlap");
    assert!(e.contains("0 + 90 = 90 (the 4 linings overlap)"), "{e}");
    // Seven shoes leave 51.4° each: the source's 60° linings fit six at most (360°/6 = 60°),
    // which is what the shoe count is told.
    let p = ClutchParams {
        shoes: 7,
        ..ClutchParams::paper()
    };
    match Clutch::new(p) {
        Err(super::clutch::ClutchError::Relation { bounds }) => {
            let shoes = bounds
                .iter()
                .find(|b| b.0 == "shoes")
                .expect("the shoes' bound");
            assert_eq!(shoes.1, 7.0);
            assert_eq!(shoes.2, "at most 6 for linings of 60 each (360°/6 = 60)");
        }
        other => panic!("{other:?}"),
    }
}
