//! Unit conversions at the edges of the program.
//!
//! Everything inside clutchsim is SI (m, kg, s, rad, N, N·m, Pa). Scene files and displays use
//! rpm, mm and degrees; these helpers are the only place the factors live.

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
}
