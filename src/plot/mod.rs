//! Plots (SVG through `plotters`). Display-only code: engineering units are fine here.

pub mod amplitude;
pub mod calibration;
pub mod campbell;
pub mod replay;
