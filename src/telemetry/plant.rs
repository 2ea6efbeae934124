//! A simulated plant: the shaft runs up through a speed range and back, the measured vibration is
//! the rotor model's amplitude at "true" parameters (drawn once, inside the configured bands) plus
//! measurement noise, and a fault (bearing damping falling) sets in at a given time.

use rand::rngs::StdRng;
use rand::{RngExt, SeedableRng};
use rand_distr::{Distribution, StandardNormal};

use super::Row;
use crate::node::band::{ParamSetting, UncertainParams};
use crate::response::{LowRankSweep, ResponseError, Scales};

/// Speed against time: a linear run-up from `low` to `high` over the first half, then back down.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SpeedProfile {
    /// Start and end speed [rad/s].
    pub low: f64,
    /// Top speed, reached at half time [rad/s].
    pub high: f64,
    /// Length of the run [s].
    pub duration: f64,
}

impl SpeedProfile {
    /// The speed at time `t` [rad/s] (held at `low` outside the run).
    pub fn speed_at(&self, t: f64) -> f64 {
        let u = (t / self.duration).clamp(0.0, 1.0);
        let up = if u <= 0.5 { 2.0 * u } else { 2.0 - 2.0 * u };
        self.low + (self.high - self.low) * up
    }
}

/// The scale factors the plant really has [-].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrueParameters {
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

/// A fault: from `time` on, the bearing damping is multiplied by `bearing_damping_factor`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Fault {
    /// When the fault sets in [s].
    pub time: f64,
    /// Factor on the true bearing damping, e.g. 0.6 for a 40 % loss [-].
    pub bearing_damping_factor: f64,
}

/// Amplitude against speed, linearly interpolated between tabulated speeds.
#[derive(Debug, Clone, PartialEq)]
pub struct AmplitudeTable {
    /// Increasing speeds [rad/s].
    pub speeds: Vec<f64>,
    /// Amplitudes at those speeds [m].
    pub amplitudes: Vec<f64>,
}

impl AmplitudeTable {
    /// The amplitudes of output `output` of `sweep` for `scales`.
    pub fn from_sweep(
        sweep: &LowRankSweep,
        output: usize,
        scales: &Scales,
    ) -> Result<Self, ResponseError> {
        let a = sweep.amplitudes(std::slice::from_ref(scales), output)?;
        Ok(AmplitudeTable {
            speeds: sweep.speeds(),
            amplitudes: (0..a.ncols()).map(|j| a[(0, j)]).collect(),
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
        let healthy = AmplitudeTable::from_sweep(sweep, output, &truth.scales(sweep.bearings()))?;
        let faulty = match config.fault {
            Some(f) => {
                let broken = TrueParameters {
                    bearing_damping: truth.bearing_damping * f.bearing_damping_factor,
                    ..truth
                };
                AmplitudeTable::from_sweep(sweep, output, &broken.scales(sweep.bearings()))?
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
        }
    }

    #[test]
    fn profile_interpolation_and_fault() {
        let p = SpeedProfile {
            low: 100.0,
            high: 200.0,
            duration: 10.0,
        };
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
            }),
        };
        let truth = TrueParameters {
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
            mesh_stiffness: s,
            bearing_stiffness: s,
            bearing_damping: s,
        };
        let mut rng = StdRng::seed_from_u64(7);
        for _ in 0..200 {
            let t = TrueParameters::draw(&bands, &mut rng);
            for v in [t.mesh_stiffness, t.bearing_stiffness, t.bearing_damping] {
                assert!((1.08..=1.32).contains(&v), "{v}");
            }
        }
        let a = TrueParameters::draw(&bands, &mut StdRng::seed_from_u64(3));
        let b = TrueParameters::draw(&bands, &mut StdRng::seed_from_u64(3));
        assert_eq!(a, b);
    }
}
