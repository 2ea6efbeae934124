//! The vector shape of a channel ([`crate::detection::shape::VectorShape`]) from the rotor's
//! factorized points (docs/design.md §Detection, "The vector test").

use faer::c64;

use super::builder::{RotorBandBuilder, SurrogateError};
use super::rotor_model::ParameterInterval;
use crate::detection::shape::VectorShape;

impl RotorBandBuilder {
    /// The vector shape of this channel's response over its grid (the refined speeds of its
    /// last build, or the base grid) for `parameters` and the excitation factor `excitation`:
    /// the operating point at the nominals, the corners at nominal·(1 ± deviation) of the three
    /// scales.
    pub fn vector_shape(
        &self,
        parameters: &[ParameterInterval; 3],
        excitation: f64,
        speeds: &[f64],
    ) -> Result<Option<VectorShape>, SurrogateError> {
        let points = self.points_at(speeds)?;
        let extra = self.extra_points_at(speeds)?;
        let out = 0;
        // What the sensor measures: X, iωX or −ω²X at the load's frequency ω.
        let sensed: Vec<c64> = speeds
            .iter()
            .map(|&s| {
                let w = self.excitation().frequency(self.system(), s);
                match self.quantity() {
                    crate::sample::Quantity::Displacement => c64::ONE,
                    crate::sample::Quantity::Velocity => c64::new(0.0, w),
                    crate::sample::Quantity::Acceleration => c64::from(-w * w),
                }
            })
            .collect();
        let response = |s: [f64; 3]| -> Vec<c64> {
            points
                .iter()
                .enumerate()
                .map(|(i, p)| {
                    let mut z = p.solve_uniform(s[0], s[1], s[2], out) * excitation;
                    if let Some(e) = &extra {
                        z += e[i].solve_uniform(s[0], s[1], s[2], out);
                    }
                    z * sensed[i]
                })
                .collect()
        };
        let nominal = parameters.map(|p| p.nominal);
        let centre = response(nominal);
        let corners: Vec<Vec<c64>> = (0..8)
            .map(|bits: usize| {
                let s = std::array::from_fn(|k| {
                    let p = parameters[k];
                    let sign = if bits >> k & 1 == 1 { 1.0 } else { -1.0 };
                    p.nominal * (1.0 + sign * p.deviation)
                });
                response(s)
            })
            .collect();
        Ok(VectorShape::from_responses(speeds, &centre, &corners)
            .map(|s| s.at_excitation(excitation)))
    }
}
