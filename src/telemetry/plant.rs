//! A simulated plant: the shaft runs up through a speed range and back, the measured vibration is
//! the rotor model's amplitude at "true" parameters (drawn once, inside the configured bands) plus
//! measurement noise, and a fault (bearing damping falling) sets in at a given time.

use rand::rngs::StdRng;
use rand::{RngExt, SeedableRng};
use rand_distr::{Distribution, StandardNormal};

use super::Row;
use crate::node::band::{ParamSetting, UncertainParams};
use crate::response::{LowRankSweep, ResponseError, Scales};

/// Speed against time: `cycles` linear run-ups from `low` to `high` and back down, one after the
/// other over the run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SpeedProfile {
    /// Start and end speed [rad/s].
    pub low: f64,
    /// Top speed, reached at the middle of each cycle [rad/s].
    pub high: f64,
    /// Length of the run [s].
    pub duration: f64,
    /// Up-and-down cycles in the run (≥ 1).
    pub cycles: u32,
}

impl SpeedProfile {
    /// The speed at time `t` [rad/s] (held at `low` outside the run).
    pub fn speed_at(&self, t: f64) -> f64 {
        let n = f64::from(self.cycles.max(1));
        let u = (t / self.duration).clamp(0.0, 1.0) * n;
        let u = if u >= n { 1.0 } else { u.fract() };
        let up = if u <= 0.5 { 2.0 * u } else { 2.0 - 2.0 * u };
        self.low + (self.high - self.low) * up
    }
}

/// What the plant really has: its excitation level and scale factors [-].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrueParameters {
    /// Factor on the configured load [-].
    pub excitation: f64,
    pub mesh_stiffness: f64,
    pub bearing_stiffness: f64,
    pub bearing_damping: f64,
}

impl TrueParameters {
    /// Draws each factor uniformly on its band [s(1 − ξ), s(1 + ξ)].
    pub fn draw(bands: &UncertainParams, rng: &mut StdRng) -> Self {
        let mut pick = |p: ParamSetting| {
            rng.random_range(p.scale * (1.0 - p.deviation)..=p.scale * (1.0 + p.deviation))
        };
        TrueParameters {
            excitation: pick(bands.excitation),
            mesh_stiffness: pick(bands.mesh_stiffness),
            bearing_stiffness: pick(bands.bearing_stiffness),
            bearing_damping: pick(bands.bearing_damping),
        }
    }

    /// The same factor on every bearing.
    pub fn scales(&self, bearings: usize) -> Scales {
        Scales::uniform(
            self.mesh_stiffness,
            self.bearing_stiffness,
            self.bearing_damping,
            bearings,
        )
    }
}

/// A fault: from `time` on, the bearing damping and stiffness are multiplied by these factors.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Fault {
    /// When the fault sets in [s].
    pub time: f64,
    /// Factor on the true bearing damping, e.g. 0.6 for a 40 % loss [-].
    pub bearing_damping_factor: f64,
    /// Factor on the true bearing stiffness, e.g. 0.8 for a 20 % loss [-].
    pub bearing_stiffness_factor: f64,
}

impl Fault {
    /// The parameters of a plant with `truth` once this fault is present.
    pub fn apply(&self, truth: &TrueParameters) -> TrueParameters {
        TrueParameters {
            bearing_damping: truth.bearing_damping * self.bearing_damping_factor,
            bearing_stiffness: truth.bearing_stiffness * self.bearing_stiffness_factor,
            ..*truth
        }
    }
}

/// Amplitude against speed, linearly interpolated between tabulated speeds.
#[derive(Debug, Clone, PartialEq)]
pub struct AmplitudeTable {
    /// Increasing speeds [rad/s].
    pub speeds: Vec<f64>,
    /// Amplitudes at those speeds [m].
    pub amplitudes: Vec<f64>,
    /// Phases at those speeds, unwrapped along speed: arg of the complex amplitude, so that
    /// x = A·cos(ωt + phase) [rad].
    pub phases: Vec<f64>,
}

impl AmplitudeTable {
    /// The amplitudes of output `output` of `sweep` for `scales`.
    pub fn from_sweep(
        sweep: &LowRankSweep,
        output: usize,
        scales: &Scales,
    ) -> Result<Self, ResponseError> {
        Self::from_sweeps(&[(sweep, 1.0)], output, scales)
    }

    /// |Σ fₖ·Xₖ| of output `output` for `scales`, over sweeps (load cases) with factors fₖ at the
    /// same speeds: load cases at the same frequency (transmission error at order 1 and an
    /// unbalance, say) add as complex amplitudes.
    pub fn from_sweeps(
        sweeps: &[(&LowRankSweep, f64)],
        output: usize,
        scales: &Scales,
    ) -> Result<Self, ResponseError> {
        let first = sweeps.first().ok_or(ResponseError::NoOutputs)?.0;
        scales.validate(first.bearings())?;
        let speeds = first.speeds();
        let mut sum = vec![faer::c64::ZERO; speeds.len()];
        for (sweep, f) in sweeps {
            if sweep.speeds() != speeds {
                return Err(ResponseError::EmptySpeeds);
            }
            for (acc, p) in sum.iter_mut().zip(sweep.points()) {
                *acc += p.solve(scales)[output] * *f;
            }
        }
        let mut phases: Vec<f64> = Vec::with_capacity(sum.len());
        for z in &sum {
            let p = z.arg();
            phases.push(match phases.last() {
                Some(&prev) => prev + crate::detection::shape::wrap(p - prev),
                None => p,
            });
        }
        Ok(AmplitudeTable {
            speeds,
            amplitudes: sum.iter().map(|z| z.norm()).collect(),
            phases,
        })
    }

    /// The amplitude at `speed` [rad/s] → [m]; the end values outside the table.
    pub fn at(&self, speed: f64) -> f64 {
        interpolate(&self.speeds, &self.amplitudes, speed)
    }
}

/// Linear interpolation of `ys` over increasing `xs` at `x`, clamped at the ends.
pub fn interpolate(xs: &[f64], ys: &[f64], x: f64) -> f64 {
    let n = xs.len();
    if n == 1 || x <= xs[0] {
        return ys[0];
    }
    if x >= xs[n - 1] {
        return ys[n - 1];
    }
    let j = xs.partition_point(|&v| v <= x).clamp(1, n - 1);
    let (x0, x1) = (xs[j - 1], xs[j]);
    let w = (x - x0) / (x1 - x0);
    ys[j - 1] * (1.0 - w) + ys[j] * w
}

/// Settings of a simulated run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlantConfig {
    pub profile: SpeedProfile,
    /// Samples per second of both signals [Hz].
    pub rate: f64,
    /// Standard deviation of the multiplicative measurement noise [-].
    pub noise: f64,
    pub fault: Option<Fault>,
}

/// The simulated plant: yields its rows in time order, deterministic for a given RNG seed.
#[derive(Debug)]
pub struct Plant {
    pub config: PlantConfig,
    pub truth: TrueParameters,
    healthy: AmplitudeTable,
    faulty: AmplitudeTable,
    rng: StdRng,
    index: usize,
}

impl Plant {
    /// A plant with the amplitude tables of its healthy and faulty states; `rng` draws the noise.
    pub fn new(
        config: PlantConfig,
        truth: TrueParameters,
        healthy: AmplitudeTable,
        faulty: AmplitudeTable,
        rng: StdRng,
    ) -> Self {
        Plant {
            config,
            truth,
            healthy,
            faulty,
            rng,
            index: 0,
        }
    }

    /// Draws the true parameters inside `bands` (seed `seed`) and tabulates the amplitudes over
    /// `sweep` (whose speeds must cover the profile) before and after the fault.
    pub fn from_sweep(
        config: PlantConfig,
        bands: &UncertainParams,
        sweep: &LowRankSweep,
        output: usize,
        seed: u64,
    ) -> Result<Self, ResponseError> {
        let mut rng = StdRng::seed_from_u64(seed);
        let truth = TrueParameters::draw(bands, &mut rng);
        Self::with_truth(config, truth, &[(sweep, 1.0)], output, rng)
    }

    /// A plant with the given `truth`, whose response is the sum of the load cases `sweeps`
    /// (each with its factor; the truth's excitation multiplies the first), tabulated before and
    /// after the fault; `rng` draws the noise.
    pub fn with_truth(
        config: PlantConfig,
        truth: TrueParameters,
        sweeps: &[(&LowRankSweep, f64)],
        output: usize,
        rng: StdRng,
    ) -> Result<Self, ResponseError> {
        let loads: Vec<(&LowRankSweep, f64)> = sweeps
            .iter()
            .enumerate()
            .map(|(k, &(s, f))| (s, if k == 0 { f * truth.excitation } else { f }))
            .collect();
        let bearings = loads.first().ok_or(ResponseError::NoOutputs)?.0.bearings();
        let healthy = AmplitudeTable::from_sweeps(&loads, output, &truth.scales(bearings))?;
        let faulty = match config.fault {
            Some(f) => {
                AmplitudeTable::from_sweeps(&loads, output, &f.apply(&truth).scales(bearings))?
            }
            None => healthy.clone(),
        };
        Ok(Self::new(config, truth, healthy, faulty, rng))
    }

    /// Number of rows in the run.
    pub fn len(&self) -> usize {
        (self.config.profile.duration * self.config.rate).floor() as usize + 1
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Whether the fault is present at time `t` [s].
    pub fn faulty_at(&self, t: f64) -> bool {
        self.config.fault.is_some_and(|f| t >= f.time)
    }

    /// The noise-free amplitude at time `t` [s] → [m].
    pub fn true_amplitude(&self, t: f64) -> f64 {
        let w = self.config.profile.speed_at(t);
        if self.faulty_at(t) {
            self.faulty.at(w)
        } else {
            self.healthy.at(w)
        }
    }
}

impl Iterator for Plant {
    type Item = Row;

    fn next(&mut self) -> Option<Row> {
        if self.index >= self.len() {
            return None;
        }
        let t = self.index as f64 / self.config.rate;
        self.index += 1;
        let n: f64 = StandardNormal.sample(&mut self.rng);
        let a = self.true_amplitude(t);
        Some(Row {
            time: t,
            speed: self.config.profile.speed_at(t),
            measured: (a * (1.0 + self.config.noise * n)).max(0.0),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn table(level: f64) -> AmplitudeTable {
        AmplitudeTable {
            speeds: vec![100.0, 200.0],
            amplitudes: vec![level, 2.0 * level],
            phases: vec![0.0, 0.0],
        }
    }

    #[test]
    fn profile_interpolation_and_fault() {
        let p = SpeedProfile {
            low: 100.0,
            high: 200.0,
            duration: 10.0,
            cycles: 1,
        };
        let two = SpeedProfile { cycles: 2, ..p };
        assert_eq!(
            (two.speed_at(2.5), two.speed_at(5.0), two.speed_at(7.5)),
            (200.0, 100.0, 200.0)
        );
        assert_eq!(two.speed_at(10.0), 100.0);
        assert_eq!(
            (p.speed_at(0.0), p.speed_at(5.0), p.speed_at(10.0)),
            (100.0, 200.0, 100.0)
        );
        assert_eq!(p.speed_at(2.5), 150.0);
        assert_eq!(interpolate(&[0.0, 1.0, 3.0], &[0.0, 2.0, 0.0], 2.0), 1.0);
        let cfg = PlantConfig {
            profile: p,
            rate: 10.0,
            noise: 0.0,
            fault: Some(Fault {
                time: 6.0,
                bearing_damping_factor: 0.6,
                bearing_stiffness_factor: 1.0,
            }),
        };
        let truth = TrueParameters {
            excitation: 1.0,
            mesh_stiffness: 1.0,
            bearing_stiffness: 1.0,
            bearing_damping: 1.0,
        };
        let plant = Plant::new(
            cfg,
            truth,
            table(1e-6),
            table(3e-6),
            StdRng::seed_from_u64(1),
        );
        let rows: Vec<Row> = plant.collect();
        assert_eq!(rows.len(), 101);
        // At 2.5 s: 150 rad/s, healthy 1.5 µm; at 7.5 s: 150 rad/s, faulty 4.5 µm.
        assert!((rows[25].measured - 1.5e-6).abs() < 1e-15);
        assert!((rows[75].measured - 4.5e-6).abs() < 1e-15);
        assert_eq!(rows[100].time, 10.0);
    }

    #[test]
    fn draws_inside_the_bands_and_repeats_with_the_seed() {
        let s = ParamSetting {
            scale: 1.2,
            deviation: 0.1,
        };
        let bands = UncertainParams {
            excitation: s,
            mesh_stiffness: s,
            bearing_stiffness: s,
            bearing_damping: s,
        };
        let mut rng = StdRng::seed_from_u64(7);
        for _ in 0..200 {
            let t = TrueParameters::draw(&bands, &mut rng);
            for v in [
                t.excitation,
                t.mesh_stiffness,
                t.bearing_stiffness,
                t.bearing_damping,
            ] {
                assert!((1.08..=1.32).contains(&v), "{v}");
            }
        }
        let a = TrueParameters::draw(&bands, &mut StdRng::seed_from_u64(3));
        let b = TrueParameters::draw(&bands, &mut StdRng::seed_from_u64(3));
        assert_eq!(a, b);
    }
}
