//! The probe's temperature along the hole: informational (it is logged with every sample);
//! no sensor of the model depends on it.

/// Temperature at the surface, degC.
pub const SURFACE_TEMPERATURE_C: f64 = 15.0;

/// Temperature gradient along measured depth, degC per metre.
pub const TEMPERATURE_GRADIENT_C_PER_M: f64 = 0.03;

/// The temperature at measured depth `md_m` (m), degC: `15 + 0.03 md`.
pub fn temperature_c(md_m: f64) -> f64 {
    SURFACE_TEMPERATURE_C + TEMPERATURE_GRADIENT_C_PER_M * md_m
}
