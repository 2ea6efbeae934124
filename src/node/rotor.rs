//! The real surrogate behind the node's traits: [`RotorBandBuilder`] builds, a
//! [`SpeedSurrogate`] with its id answers. (The node depends on the surrogate, not the reverse.)

use std::sync::Arc;

use crate::node::band::{Band, BandModel, BandModelBuilder, UncertainParams};
use crate::surrogate::{intervals, ParameterInterval, RotorBandBuilder, SpeedSurrogate};

/// A [`SpeedSurrogate`] stamped with its build id.
#[derive(Debug, Clone)]
pub struct IdentifiedSurrogate {
    pub id: u64,
    pub surrogate: SpeedSurrogate,
}

impl BandModel for IdentifiedSurrogate {
    fn id(&self) -> u64 {
        self.id
    }

    #[inline]
    fn predict(&self, speed: f64) -> Band {
        let kind = self.surrogate.kind();
        match self.surrogate.query(speed) {
            Some(b) => Band {
                mean: b.mean,
                std: b.std,
                lower: b.lower,
                upper: b.upper,
                kind,
                in_range: true,
            },
            // Outside the grid there is no band: NaN, flagged, never extrapolated.
            None => Band {
                mean: f64::NAN,
                std: f64::NAN,
                lower: f64::NAN,
                upper: f64::NAN,
                kind,
                in_range: false,
            },
        }
    }
}

impl UncertainParams {
    /// The excitation factor's interval.
    pub fn excitation_interval(&self) -> ParameterInterval {
        ParameterInterval {
            parameter: crate::surrogate::UncertainParameter::Excitation,
            nominal: self.excitation.scale,
            deviation: self.excitation.deviation,
        }
    }

    /// The intervals of the surrogate: scale as the nominal, ξ as the deviation.
    pub fn intervals(&self) -> [ParameterInterval; 3] {
        let p = |s: crate::node::band::ParamSetting| (s.scale, s.deviation);
        intervals(
            p(self.mesh_stiffness),
            p(self.bearing_stiffness),
            p(self.bearing_damping),
        )
    }
}

impl BandModelBuilder for RotorBandBuilder {
    fn build(&self, params: &UncertainParams, id: u64) -> Result<Arc<dyn BandModel>, String> {
        let surrogate = self
            .build_with_excitation(&params.intervals(), &params.excitation_interval())
            .map_err(|e| e.to_string())?;
        Ok(Arc::new(IdentifiedSurrogate { id, surrogate }))
    }
}
