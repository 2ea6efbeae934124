//! Unit conversions: the one place where non-SI units meet the SI core.
//!
//! Everything inside the crate is SI (m, kg, s, N, rad). Config files, the CLI and displays may use
//! engineering units (mm, N/mm, r/min, ...); they convert through these functions and nowhere else.

use std::f64::consts::PI;

/// Metres per millimetre [m/mm].
pub const M_PER_MM: f64 = 1e-3;
/// Pascals per gigapascal [Pa/GPa].
pub const PA_PER_GPA: f64 = 1e9;
/// (N/m) per (N/mm): stiffness conversion [(N/m)/(N/mm)].
pub const N_PER_M_PER_N_PER_MM: f64 = 1e3;
/// (N·s/m) per (N·s/mm): damping conversion [(N·s/m)/(N·s/mm)].
pub const NS_PER_M_PER_NS_PER_MM: f64 = 1e3;
/// Radians per degree [rad/°].
pub const RAD_PER_DEG: f64 = PI / 180.0;

/// Millimetres to metres [m].
pub fn mm(v: f64) -> f64 {
    v * M_PER_MM
}

/// Metres to millimetres [mm].
pub fn to_mm(v: f64) -> f64 {
    v / M_PER_MM
}

/// Micrometres to metres [m].
pub fn um(v: f64) -> f64 {
    v * 1e-6
}

/// Metres to micrometres [µm].
pub fn to_um(v: f64) -> f64 {
    v * 1e6
}

/// Unbalance moment in gram-millimetres to kilogram-metres [kg·m].
pub fn g_mm(v: f64) -> f64 {
    v * 1e-6
}

/// Gigapascals to pascals [Pa].
pub fn gpa(v: f64) -> f64 {
    v * PA_PER_GPA
}

/// Stiffness in N/mm to N/m [N/m].
pub fn n_per_mm(v: f64) -> f64 {
    v * N_PER_M_PER_N_PER_MM
}

/// Damping in N·s/mm to N·s/m [N·s/m].
pub fn ns_per_mm(v: f64) -> f64 {
    v * NS_PER_M_PER_NS_PER_MM
}

/// Degrees to radians [rad].
pub fn deg(v: f64) -> f64 {
    v * RAD_PER_DEG
}

/// Radians to degrees [°].
pub fn to_deg(v: f64) -> f64 {
    v / RAD_PER_DEG
}

/// Revolutions per minute to angular speed [rad/s].
pub fn rpm(v: f64) -> f64 {
    v * 2.0 * PI / 60.0
}

/// Angular speed in rad/s to revolutions per minute [r/min].
pub fn to_rpm(v: f64) -> f64 {
    v * 60.0 / (2.0 * PI)
}

/// Angular frequency in rad/s to hertz [Hz].
pub fn to_hz(v: f64) -> f64 {
    v / (2.0 * PI)
}

/// Frequency in hertz to angular frequency [rad/s].
pub fn hz(v: f64) -> f64 {
    v * 2.0 * PI
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trips() {
        for v in [0.0, 1.0, 5929.0, -3.5] {
            assert!((to_rpm(rpm(v)) - v).abs() < 1e-9);
            assert!((to_deg(deg(v)) - v).abs() < 1e-12);
            assert!((to_mm(mm(v)) - v).abs() < 1e-12);
        }
        // 60 r/min is one revolution per second.
        assert!((rpm(60.0) - 2.0 * PI).abs() < 1e-12);
        assert!((to_hz(hz(100.0)) - 100.0).abs() < 1e-12);
    }
}
