//! Plots (SVG through `plotters`). Display-only code: engineering units are fine here.

pub mod amplitude;
pub mod axis;
pub mod calibration;
pub mod campbell;
pub mod canvas;
pub mod labels;
pub mod polar;
pub mod replay;
pub mod residual;
