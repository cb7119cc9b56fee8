//! Unit conversions at the edges of the program.
//!
//! Everything inside clutchsim is SI (m, kg, s, rad, N, N·m, Pa). Scene files and displays use
//! rpm, mm, degrees, km/h and °C; these helpers hold the conversion factors, and
//! [`fmt_num`] is how a number a person typed is printed back.

use std::f64::consts::PI;

/// Radians per second in one revolution per minute.
pub const RAD_S_PER_RPM: f64 = 2.0 * PI / 60.0;

/// Converts a speed in rpm to rad/s.
pub fn rpm_to_rad_s(rpm: f64) -> f64 {
    rpm * RAD_S_PER_RPM
}

/// Converts a speed in rad/s to rpm.
pub fn rad_s_to_rpm(rad_s: f64) -> f64 {
    rad_s / RAD_S_PER_RPM
}

/// Converts millimetres to metres.
pub fn mm_to_m(mm: f64) -> f64 {
    mm * 1e-3
}

/// Converts metres to millimetres.
pub fn m_to_mm(m: f64) -> f64 {
    m * 1e3
}

/// Converts degrees to radians.
pub fn deg_to_rad(deg: f64) -> f64 {
    deg.to_radians()
}

/// Converts radians to degrees.
pub fn rad_to_deg(rad: f64) -> f64 {
    rad.to_degrees()
}

/// Converts a spring rate in N/mm to N/m.
pub fn n_per_mm_to_n_per_m(k: f64) -> f64 {
    k * 1e3
}

/// Converts a speed in km/h to m/s.
pub fn km_h_to_m_s(v: f64) -> f64 {
    v / 3.6
}

/// Converts a speed in m/s to km/h.
pub fn m_s_to_km_h(v: f64) -> f64 {
    v * 3.6
}

/// Converts a spring rate in N/m to N/mm.
pub fn n_per_m_to_n_per_mm(k: f64) -> f64 {
    k * 1e-3
}

/// Converts joules to kilojoules.
pub fn j_to_kj(j: f64) -> f64 {
    j / 1e3
}

/// Converts watts to kilowatts.
pub fn w_to_kw(w: f64) -> f64 {
    w * 1e-3
}

/// Converts pascals to megapascals.
pub fn pa_to_mpa(pa: f64) -> f64 {
    pa * 1e-6
}

/// Converts metres to kilometres.
pub fn m_to_km(m: f64) -> f64 {
    m / 1e3
}

/// Converts metres to micrometres.
pub fn m_to_um(m: f64) -> f64 {
    m * 1e6
}

/// Converts millimetres to micrometres.
pub fn mm_to_um(mm: f64) -> f64 {
    mm * 1e3
}

/// Converts seconds to milliseconds.
pub fn s_to_ms(s: f64) -> f64 {
    s * 1e3
}

/// Converts seconds to microseconds.
pub fn s_to_us(s: f64) -> f64 {
    s * 1e6
}

/// Converts cubic metres to cubic millimetres.
pub fn m3_to_mm3(v: f64) -> f64 {
    v * 1e9
}

/// Converts cubic millimetres to cubic metres.
pub fn mm3_to_m3(v: f64) -> f64 {
    v * 1e-9
}

/// Converts a specific wear in mm³/J to m³/J.
pub fn mm3_per_j_to_m3_per_j(k: f64) -> f64 {
    k * 1e-9
}

/// Prints a number for a person: 9 significant digits at most (so 4.5 mm that went through
/// metres prints as 4.5, not 4.500000000000001), in exponent form when very large or small.
pub fn fmt_num(x: f64) -> String {
    if !x.is_finite() {
        return format!("{x}");
    }
    if x == 0.0 {
        return "0".into();
    }
    let rounded: f64 = format!("{x:.8e}").parse().unwrap_or(x);
    let a = rounded.abs();
    if (1e-6..1e9).contains(&a) {
        format!("{rounded}")
    } else {
        format!("{rounded:e}")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trips() {
        assert!((rad_s_to_rpm(rpm_to_rad_s(6000.0)) - 6000.0).abs() < 1e-9);
        assert!((rpm_to_rad_s(60.0) - 2.0 * PI).abs() < 1e-12);
        assert_eq!(mm_to_m(72.5), 0.0725);
        assert!((deg_to_rad(180.0) - PI).abs() < 1e-15);
    }

    #[test]
    fn numbers_print_round_and_huge_ones_in_exponent_form() {
        assert_eq!(fmt_num(m_to_mm(mm_to_m(4.5))), "4.5");
        assert_eq!(fmt_num(4.500000000000001), "4.5");
        assert_eq!(fmt_num(-0.1), "-0.1");
        assert_eq!(fmt_num(100000.0), "100000");
        assert_eq!(fmt_num(1e308), "1e308");
        assert_eq!(fmt_num(2.5e-9), "2.5e-9");
        assert_eq!(fmt_num(0.0), "0");
        assert_eq!(fmt_num(f64::NAN), "NaN");
    }
}
