//! The real surrogate behind the node's traits: [`RotorBandBuilder`] builds prior bands, a
//! [`SpeedSurrogate`] with its id answers; [`RotorNodeBuilder`] adds the calibration (its
//! settings, the MCMC, the posterior predictive band, answered by a [`CalibratedSurrogate`]).
//! (The node depends on the surrogate and the calibration, not the reverse.)

use std::sync::Arc;
use std::time::Instant;

use crate::calibration::band::PredictiveTable;
use crate::calibration::{CalibrationOptions, RotorCalibrator, StoredCalibration};
use crate::detection::VectorShape;
use crate::diagnosis::vector::{VectorSensitivity, VectorWindow};
use crate::diagnosis::{Diagnosis, DiagnosisConfig, Sensitivity, Window};
use crate::node::band::{
    Band, BandModel, BandModelBuilder, CalibrationJob, CalibrationReport, MeasurementError,
    UncertainParams,
};
use crate::node::monitor::ChannelInfo;
use crate::node::tracked::channel_info;
use crate::surrogate::{intervals, ParameterInterval, RotorBandBuilder, SpeedSurrogate};
use crate::uq::BoundKind;

/// A [`SpeedSurrogate`] stamped with its build id.
#[derive(Debug, Clone)]
pub struct IdentifiedSurrogate {
    pub id: u64,
    /// Shared by every gearbox of the model built for the same parameters.
    pub surrogate: Arc<SpeedSurrogate>,
    /// The complex response along speed at the band's operating point and its spread over the
    /// box, for the vector test (docs/design.md §Detection); None if it could not be formed.
    pub shape: Option<Arc<VectorShape>>,
}

/// The band of a table at `speed`: NaN and flagged outside the grid, never extrapolated.
#[inline]
fn band_of(table: &crate::surrogate::BandTable, speed: f64) -> Band {
    let kind: BoundKind = table.kind();
    match table.query(speed) {
        Some(b) => Band {
            mean: b.mean,
            std: b.std,
            lower: b.lower,
            upper: b.upper,
            kind,
            in_range: true,
        },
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

/// The calibrated band: the posterior predictive band of this machine, with its ids.
#[derive(Debug, Clone)]
pub struct CalibratedSurrogate {
    pub id: u64,
    pub calibration_id: u64,
    pub table: PredictiveTable,
    /// The calibration's estimate of the noise and of the model's error.
    pub error: MeasurementError,
    /// The posterior mean of (mesh stiffness, bearing stiffness, bearing damping) [-].
    pub operating_point: [f64; 3],
}

impl BandModel for CalibratedSurrogate {
    fn id(&self) -> u64 {
        self.id
    }

    #[inline]
    fn predict(&self, speed: f64) -> Band {
        band_of(&self.table.table, speed)
    }

    fn calibration_id(&self) -> u64 {
        self.calibration_id
    }

    fn measurement_error(&self) -> Option<MeasurementError> {
        Some(self.error)
    }

    fn operating_point(&self) -> [f64; 3] {
        self.operating_point
    }
}

impl BandModel for IdentifiedSurrogate {
    fn id(&self) -> u64 {
        self.id
    }

    #[inline]
    fn predict(&self, speed: f64) -> Band {
        band_of(&self.surrogate.table, speed)
    }

    fn operating_point(&self) -> [f64; 3] {
        self.surrogate.parameters.map(|p| p.nominal)
    }

    fn vector_shape(&self) -> Option<&VectorShape> {
        self.shape.as_deref()
    }
}

/// ln |X| of a channel at factorized speeds: the rotor's answer to the diagnosis.
struct RotorSensitivity {
    speeds: Vec<f64>,
    points: Vec<Arc<crate::response::LowRankPoint>>,
}

impl Sensitivity for RotorSensitivity {
    fn speeds(&self) -> &[f64] {
        &self.speeds
    }

    fn log_amplitudes(&self, s: [f64; 3], out: &mut [f64]) {
        for (o, p) in out.iter_mut().zip(&self.points) {
            *o = p.solve_uniform(s[0], s[1], s[2], 0).norm().ln();
        }
    }
}

/// (ln|X|, arg X) of a channel at factorized speeds: the rotor's answer to the vector diagnosis
/// (the sensor's factor iω or −ω² is the same before and after a change and left out).
struct RotorVectorSensitivity {
    speeds: Vec<f64>,
    points: Vec<Arc<crate::response::LowRankPoint>>,
    /// The second load's points (an unbalance beside the configured load), if any.
    extra: Option<Vec<Arc<crate::response::LowRankPoint>>>,
    /// The factor on the first load [-].
    excitation: f64,
}

impl VectorSensitivity for RotorVectorSensitivity {
    fn speeds(&self) -> &[f64] {
        &self.speeds
    }

    fn log_response(&self, s: [f64; 3], out: &mut [[f64; 2]]) {
        for (i, o) in out.iter_mut().enumerate() {
            let mut z = self.points[i].solve_uniform(s[0], s[1], s[2], 0) * self.excitation;
            if let Some(e) = &self.extra {
                z += e[i].solve_uniform(s[0], s[1], s[2], 0);
            }
            *o = [z.norm().ln(), z.arg()];
        }
    }
}

/// The rotor's complex response on `builder` at the profile speeds of `window`, its first load
/// at the factor `excitation` [-].
pub fn vector_sensitivity_on(
    builder: &RotorBandBuilder,
    window: &VectorWindow,
    excitation: f64,
    config: &DiagnosisConfig,
) -> Result<Box<dyn VectorSensitivity>, String> {
    let speeds = window.profile_speeds(config.profile_speeds as usize);
    if speeds.is_empty() {
        return Err("no tested block after the onset".into());
    }
    let points = builder.points_at(&speeds).map_err(|e| e.to_string())?;
    let extra = builder
        .extra_points_at(&speeds)
        .map_err(|e| e.to_string())?;
    Ok(Box::new(RotorVectorSensitivity {
        speeds,
        points,
        extra,
        excitation,
    }))
}

/// The diagnosis of `window` on `builder`'s rotor (its channel's load and output).
fn diagnose_on(
    builder: &RotorBandBuilder,
    window: &Window,
    config: &DiagnosisConfig,
) -> Result<Diagnosis, String> {
    let speeds = window.profile_speeds(config.profile_speeds as usize);
    if speeds.is_empty() {
        return Err("no measurement after the onset".into());
    }
    let points = builder.points_at(&speeds).map_err(|e| e.to_string())?;
    Ok(crate::diagnosis::diagnose(
        window,
        &RotorSensitivity { speeds, points },
        config,
    ))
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
    /// The shared build of these parameters (`src/surrogate/prepared.rs`), stamped `id`.
    fn build(&self, params: &UncertainParams, id: u64) -> Result<Arc<dyn BandModel>, String> {
        let p = self
            .prepare(&params.intervals(), &params.excitation_interval())
            .map_err(|e| e.to_string())?;
        Ok(Arc::new(IdentifiedSurrogate {
            id,
            surrogate: p.surrogate,
            shape: p.shape,
        }))
    }

    fn diagnose(&self, window: &Window, config: &DiagnosisConfig) -> Result<Diagnosis, String> {
        diagnose_on(self, window, config)
    }

    fn vector_sensitivity(
        &self,
        window: &VectorWindow,
        excitation: f64,
        config: &DiagnosisConfig,
    ) -> Result<Box<dyn VectorSensitivity>, String> {
        vector_sensitivity_on(self, window, excitation, config)
    }
}

/// The rotor surrogate with the calibration settings: everything the node's worker builds.
pub struct RotorNodeBuilder {
    pub builder: RotorBandBuilder,
    pub calibration: CalibrationOptions,
    /// The tracked channels' surrogates (prior bands only), with their infos.
    pub channels: Vec<(ChannelInfo, Arc<RotorBandBuilder>)>,
}

impl RotorNodeBuilder {
    /// The builders of every channel of `cfg.tracking` (each factorizes its own grid).
    pub fn tracked_channels(
        cfg: &crate::config::Config,
    ) -> Result<Vec<(ChannelInfo, Arc<RotorBandBuilder>)>, crate::surrogate::SurrogateError> {
        Self::tracked_channels_with(cfg, |ch| RotorBandBuilder::for_channel(cfg, ch))
    }

    /// The channels of `cfg.tracking` with their infos, each builder made by `make` (built, or
    /// restored from a snapshot).
    pub fn tracked_channels_with<E>(
        cfg: &crate::config::Config,
        mut make: impl FnMut(&crate::config::tracking::ChannelConfig) -> Result<RotorBandBuilder, E>,
    ) -> Result<Vec<(ChannelInfo, Arc<RotorBandBuilder>)>, E> {
        cfg.tracking
            .channels
            .iter()
            .map(|ch| {
                let b = make(ch)?;
                let direction = cfg
                    .tracking
                    .sensor(&ch.sensor)
                    .map_or(crate::config::tracking::SensorDirection::X, |s| s.direction);
                let info = channel_info(
                    &ch.name,
                    b.order(),
                    b.quantity(),
                    b.monitored_node(),
                    direction,
                    cfg.tracking.tracker.reference,
                );
                Ok((info, Arc::new(b)))
            })
            .collect()
    }
}

impl RotorNodeBuilder {
    /// The calibrated band of `stored`, checked against this model.
    pub fn calibrated(
        &self,
        stored: &StoredCalibration,
        id: u64,
        calibration_id: u64,
    ) -> Result<CalibratedSurrogate, String> {
        let table = RotorCalibrator::new(&self.builder)
            .table(stored)
            .map_err(|e| e.to_string())?;
        Ok(CalibratedSurrogate {
            id,
            calibration_id,
            table,
            error: MeasurementError {
                noise: stored.fit.noise_reference,
                model_error: stored.model_error,
            },
            operating_point: posterior_mean(stored),
        })
    }

    /// Calibrates on `job` (the MCMC; seconds).
    pub fn calibrate_job(&self, job: &CalibrationJob) -> Result<CalibrationReport, String> {
        let t0 = Instant::now();
        let reference = |s: f64| job.reference.predict(s).mean;
        let outcome = RotorCalibrator::new(&self.builder)
            .calibrate(
                &job.bins,
                &reference,
                &job.prior.intervals(),
                &job.source,
                job.created_unix_s,
                &self.calibration,
            )
            .map_err(|e| e.to_string())?;
        Ok(CalibrationReport {
            refusals: outcome.refusals.iter().map(|r| r.to_string()).collect(),
            stored: outcome.stored,
            seconds: t0.elapsed().as_secs_f64(),
        })
    }
}

/// The posterior mean of (mesh stiffness, bearing stiffness, bearing damping) [-].
fn posterior_mean(stored: &StoredCalibration) -> [f64; 3] {
    let n = stored.draws.len().max(1) as f64;
    let mut m = [0.0; 3];
    for d in &stored.draws {
        for k in 0..3 {
            m[k] += d[k + 1] / n;
        }
    }
    m
}

impl BandModelBuilder for RotorNodeBuilder {
    fn build(&self, params: &UncertainParams, id: u64) -> Result<Arc<dyn BandModel>, String> {
        BandModelBuilder::build(&self.builder, params, id)
    }

    fn speed_range(&self) -> Option<(f64, f64)> {
        Some(self.builder.options().speed_range)
    }

    fn calibrate(&self, job: &CalibrationJob) -> Result<CalibrationReport, String> {
        self.calibrate_job(job)
    }

    fn build_calibrated(
        &self,
        stored: &StoredCalibration,
        id: u64,
        calibration_id: u64,
    ) -> Result<Arc<dyn BandModel>, String> {
        Ok(Arc::new(self.calibrated(stored, id, calibration_id)?))
    }

    fn diagnose(&self, window: &Window, config: &DiagnosisConfig) -> Result<Diagnosis, String> {
        diagnose_on(&self.builder, window, config)
    }

    fn vector_sensitivity(
        &self,
        window: &VectorWindow,
        excitation: f64,
        config: &DiagnosisConfig,
    ) -> Result<Box<dyn VectorSensitivity>, String> {
        vector_sensitivity_on(&self.builder, window, excitation, config)
    }

    fn channels(&self) -> Vec<(ChannelInfo, Arc<dyn BandModelBuilder>)> {
        self.channels
            .iter()
            .map(|(i, b)| (i.clone(), b.clone() as Arc<dyn BandModelBuilder>))
            .collect()
    }
}
