//! Which cause explains a change across every vector channel at once (docs/design.md §Diagnosis,
//! "Across channels"): fault isolation by the pattern of channels a cause moves.
//!
//! One channel cannot tell its load's level from its sensor's gain: both scale its vector without
//! turning it. Several channels can, because each cause moves a different set of them:
//!
//! | cause | channels it moves | by |
//! |---|---|---|
//! | `bearing_damping`, `bearing_stiffness`, `mesh_stiffness` | every channel | each channel's rotor ln X change (complex), one factor |
//! | `excitation` of order k | the channels of order k | (u, 0), one u |
//! | `unbalance` of order k (the load vector moved) | the channels of order k | (a, p), one pair |
//! | `sensor_gain` of sensor s | the channels of sensor s | (u, 0), one u |
//!
//! and leaves the others as the vector test learned them. A probe whose gain steps moves its own
//! channels and no other; a load that grows moves that order on every sensor. Each cause's
//! likelihood is the product over channels (their noises independent), integrated over its size as
//! in the one-channel diagnosis ([`super::vector`]); the weighing, the set and the fit test are the
//! scalar diagnosis's. Two causes that move the same channels the same way (the excitation of the
//! only 1X channel and that channel's sensor) stay one set, as they must.
//!
//! Pure: the caller supplies each channel's residuals and rotor.

use super::likelihood::{integrate, Fit};
use super::report::{speed_range, weigh, Diagnosis, Estimate};
use super::vector::{
    ChannelLikelihood, VectorChangeEstimate, VectorDiagnosis, VectorSensitivity, VectorWindow,
};
use super::{DiagnosisConfig, Hypothesis};

/// One channel of a diagnosis across channels.
pub struct Part<'a> {
    /// The sensor it is read from.
    pub sensor: &'a str,
    /// The order of the pinion speed it tracks [-].
    pub order: f64,
    /// Its vector test's residuals since the change's onset.
    pub window: &'a VectorWindow,
    /// Its rotor's complex response.
    pub sensitivity: &'a dyn VectorSensitivity,
}

/// The label of order `k` ("1X", "46X").
fn order_label(k: f64) -> String {
    format!("{k}X")
}

/// Diagnoses a change from every channel in `parts`; with more than one, the causes of one order
/// or one sensor name it as their subject.
pub fn isolate(parts: &[Part], config: &DiagnosisConfig) -> VectorDiagnosis {
    let channels: Vec<ChannelLikelihood> = parts
        .iter()
        .map(|p| ChannelLikelihood::new(p.window, p.sensitivity))
        .collect();
    // Each channel as the vector test learned it: no change.
    let unchanged: Vec<(f64, f64)> = channels.iter().map(|c| c.constant(0.0, 0.0)).collect();
    let n: f64 = channels.iter().map(|c| c.blocks() as f64).sum();
    let half = config.max_log_change();
    let several = parts.len() > 1;
    let subject = |s: String| several.then_some(s);
    // (ln p, χ²) of every channel: `moved(c)` for those in `set`, unchanged for the others.
    let joint = |set: &dyn Fn(usize) -> bool, moved: &dyn Fn(&ChannelLikelihood) -> (f64, f64)| {
        channels
            .iter()
            .enumerate()
            .map(|(i, c)| if set(i) { moved(c) } else { unchanged[i] })
            .fold((0.0, 0.0), |a, b| (a.0 + b.0, a.1 + b.1))
    };
    let one = |h: Hypothesis, about: Option<String>, eval: &dyn Fn(f64) -> (f64, f64)| {
        let g = integrate(half, config.interval, |u| eval(u).0);
        let mut fit = g.fit(h, eval(g.best).1, 2.0 * n - 1.0);
        fit.subject = about;
        fit
    };
    let mut fits: Vec<Fit> = Vec::new();
    for h in [
        Hypothesis::BearingDamping,
        Hypothesis::BearingStiffness,
        Hypothesis::MeshStiffness,
    ] {
        let p = h.parameter().expect("a machine parameter");
        fits.push(one(h, None, &|u| joint(&|_| true, &|c| c.parameter(p, u))));
    }
    let mut orders: Vec<f64> = parts.iter().map(|p| p.order).collect();
    orders.sort_by(f64::total_cmp);
    orders.dedup();
    let mut unbalance = None;
    for &k in &orders {
        let of_order = |i: usize| parts[i].order == k;
        fits.push(one(Hypothesis::Excitation, subject(order_label(k)), &|u| {
            joint(&of_order, &|c| c.constant(u, 0.0))
        }));
        let (fit, estimate) = load_vector(&channels, &unchanged, &of_order, n, config);
        fits.push(Fit {
            subject: subject(order_label(k)),
            ..fit
        });
        unbalance.get_or_insert(estimate);
    }
    let mut sensors: Vec<&str> = parts.iter().map(|p| p.sensor).collect();
    sensors.sort_unstable();
    sensors.dedup();
    for &s in &sensors {
        let of_sensor = |i: usize| parts[i].sensor == s;
        fits.push(one(Hypothesis::SensorGain, subject(s.to_string()), &|u| {
            joint(&of_sensor, &|c| c.constant(u, 0.0))
        }));
    }
    let (assessments, chi2, dof, chi2_limit) = weigh(&fits, config);
    let observations = || parts.iter().flat_map(|p| &p.window.observations);
    let nan = Estimate {
        value: f64::NAN,
        lower: f64::NAN,
        upper: f64::NAN,
    };
    VectorDiagnosis {
        diagnosis: Diagnosis {
            onset: parts.first().map_or(f64::NAN, |p| p.window.onset),
            time: observations().map(|o| o.t).fold(f64::NAN, f64::max),
            samples: observations().count(),
            reference_samples: 0,
            speed_range: speed_range(observations().map(|o| o.speed)),
            assessments,
            explained: chi2 <= chi2_limit,
            chi2,
            dof,
            chi2_limit,
        },
        unbalance: unbalance.unwrap_or(VectorChangeEstimate {
            amplitude: nan,
            phase: nan,
        }),
    }
}

/// The load vector of the channels in `set` moved by one constant (a, p), the others unchanged:
/// its fit (its size the relative change of the vector, |e^{a+ip} − 1|) and its two numbers.
/// Given (a, p) the components are independent: the evidence is the product of the integrals.
fn load_vector(
    channels: &[ChannelLikelihood],
    unchanged: &[(f64, f64)],
    set: &dyn Fn(usize) -> bool,
    n: f64,
    config: &DiagnosisConfig,
) -> (Fit, VectorChangeEstimate) {
    let moved = |k: usize, c: f64| -> (f64, f64) {
        channels
            .iter()
            .enumerate()
            .filter(|&(i, _)| set(i))
            .map(|(_, ch)| ch.component(k, c))
            .fold((0.0, 0.0), |a, b| (a.0 + b.0, a.1 + b.1))
    };
    let rest = unchanged
        .iter()
        .enumerate()
        .filter(|&(i, _)| !set(i))
        .fold((0.0, 0.0), |a, (_, b)| (a.0 + b.0, a.1 + b.1));
    let ga = integrate(config.max_log_change(), config.interval, |a| moved(0, a).0);
    let gp = integrate(std::f64::consts::PI, config.interval, |p| moved(1, p).0);
    let chi2 = moved(0, ga.best).1 + moved(1, gp.best).1 + rest.1;
    let magnitude = |a: f64, p: f64| (a.exp() * p.cos() - 1.0).hypot(a.exp() * p.sin());
    let (a, p) = (ga.quantiles, gp.quantiles);
    let corners = [(a.0, p.0), (a.0, p.2), (a.2, p.0), (a.2, p.2)];
    let at_corners = corners.iter().map(|&(x, y)| magnitude(x, y));
    let hi = at_corners.clone().fold(0.0, f64::max);
    let lo = if a.0 <= 0.0 && a.2 >= 0.0 && p.0 <= 0.0 && p.2 >= 0.0 {
        0.0
    } else {
        at_corners.fold(f64::INFINITY, f64::min)
    };
    let mid = magnitude(a.1, p.1);
    let estimate = VectorChangeEstimate {
        amplitude: Estimate {
            value: a.1.exp_m1(),
            lower: a.0.exp_m1(),
            upper: a.2.exp_m1(),
        },
        phase: Estimate {
            value: p.1,
            lower: p.0,
            upper: p.2,
        },
    };
    let fit = Fit {
        hypothesis: Hypothesis::Unbalance,
        subject: None,
        log_evidence: ga.log_evidence + gp.log_evidence + rest.0,
        max_log_likelihood: ga.max_log_likelihood + gp.max_log_likelihood + rest.0,
        best: mid.ln_1p(),
        // The size of an unbalance: the relative change of the load vector.
        quantiles: (lo.min(mid).ln_1p(), mid.ln_1p(), hi.max(mid).ln_1p()),
        chi2,
        dof: 2.0 * n - 2.0,
    };
    (fit, estimate)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::diagnosis::vector::VectorObservation;
    use rand::rngs::StdRng;
    use rand::SeedableRng;
    use rand_distr::{Distribution, StandardNormal};

    /// One degree of freedom of natural frequency `wn` [rad/s] (stiffness 70 % bearing, 30 %
    /// mesh): the channels see the rotor differently.
    struct Sdof {
        speeds: Vec<f64>,
        wn: f64,
    }

    impl Sdof {
        fn x(&self, w: f64, s: [f64; 3]) -> [f64; 2] {
            let k = self.wn * self.wn;
            let re = 0.7 * k * s[1] + 0.3 * k * s[0] - w * w;
            let im = 2.0 * 0.05 * self.wn * s[2] * w;
            [-(re.hypot(im)).ln(), -im.atan2(re)]
        }
    }

    impl VectorSensitivity for Sdof {
        fn speeds(&self) -> &[f64] {
            &self.speeds
        }
        fn log_response(&self, s: [f64; 3], out: &mut [[f64; 2]]) {
            for (o, &w) in out.iter_mut().zip(&self.speeds) {
                *o = self.x(w, s);
            }
        }
    }

    /// The plant: (sensor, order, natural frequency seen) of each channel.
    const CHANNELS: [(&str, f64, f64); 3] = [
        ("probe", 1.0, 100.0),
        ("accel", 1.0, 100.0),
        ("accel", 46.0, 120.0),
    ];

    /// 150 blocks per channel over 80–95 rad/s after the onset, noise 0.2 % / 0.2°, the change
    /// `truth(channel, Ω)` on (ln A, φ).
    fn windows(truth: impl Fn(usize, f64) -> [f64; 2], seed: u64) -> Vec<VectorWindow> {
        let mut rng = StdRng::seed_from_u64(seed);
        (0..CHANNELS.len())
            .map(|c| VectorWindow {
                observations: (0..150)
                    .map(|i| {
                        let w = 80.0 + 15.0 * (i as f64 / 149.0);
                        let d = truth(c, w);
                        VectorObservation {
                            t: 10.0 + 0.1 * i as f64,
                            speed: w,
                            residual: std::array::from_fn(|k| {
                                let z: f64 = StandardNormal.sample(&mut rng);
                                d[k] + 0.002 * z
                            }),
                        }
                    })
                    .collect(),
                onset: 10.0,
                noise: [0.002; 2],
                rho: [0.0; 2],
                scales: [1.0; 3],
            })
            .collect()
    }

    fn diagnose(w: &[VectorWindow]) -> Diagnosis {
        let rotors: Vec<Sdof> = CHANNELS
            .iter()
            .zip(w)
            .map(|(c, w)| Sdof {
                speeds: w.profile_speeds(32),
                wn: c.2,
            })
            .collect();
        let parts: Vec<Part> = CHANNELS
            .iter()
            .zip(w)
            .zip(&rotors)
            .map(|((c, w), r)| Part {
                sensor: c.0,
                order: c.1,
                window: w,
                sensitivity: r,
            })
            .collect();
        isolate(&parts, &DiagnosisConfig::default()).diagnosis
    }

    fn set(d: &Diagnosis) -> Vec<String> {
        d.assessments
            .iter()
            .filter(|a| a.in_set)
            .map(Assessment::label)
            .collect()
    }

    use super::super::Assessment;

    /// A gain step of one probe moves its channel only: the sensor is named, alone, and no load
    /// change is in the set (one channel alone could not tell them apart).
    #[test]
    fn a_sensor_that_disagrees_with_the_others_is_named() {
        let gain = 0.05f64.ln_1p();
        for seed in 1..4 {
            let d = diagnose(&windows(
                |c, _| [if c == 0 { gain } else { 0.0 }, 0.0],
                seed,
            ));
            let top = d.most_probable().unwrap();
            assert_eq!(
                (top.hypothesis, top.subject.as_deref()),
                (Hypothesis::SensorGain, Some("probe")),
                "{d:?}"
            );
            assert!((top.size.value - 0.05).abs() < 0.002, "{:?}", top.size);
            assert_eq!(set(&d), vec!["sensor gain step of probe"], "{d:?}");
            assert!(d.explained);
        }
    }

    /// The 1X load grows 5 %: both 1X channels move alike and the mesh order does not: the
    /// excitation of 1X, not a sensor (each sensor's gain would move its other channels too).
    #[test]
    fn a_load_that_grows_is_told_from_either_sensor() {
        let d = diagnose(&windows(
            |c, _| {
                [
                    if CHANNELS[c].1 == 1.0 {
                        0.05f64.ln_1p()
                    } else {
                        0.0
                    },
                    0.0,
                ]
            },
            2,
        ));
        let top = d.most_probable().unwrap();
        assert_eq!(
            (top.hypothesis, top.subject.as_deref()),
            (Hypothesis::Excitation, Some("1X")),
            "{d:?}"
        );
        assert!(
            set(&d).iter().all(|s| !s.starts_with("sensor")),
            "{:?}",
            set(&d)
        );
    }

    /// A 10 % damping loss moves every channel by its own rotor's change: named, sized.
    #[test]
    fn a_machine_change_moves_every_channel_its_own_way() {
        let w = windows(
            |c, w| {
                let r = Sdof {
                    speeds: vec![],
                    wn: CHANNELS[c].2,
                };
                let (a, b) = (r.x(w, [1.0; 3]), r.x(w, [1.0, 1.0, 0.9]));
                [b[0] - a[0], b[1] - a[1]]
            },
            3,
        );
        let d = diagnose(&w);
        let top = d.most_probable().unwrap();
        assert_eq!(top.hypothesis, Hypothesis::BearingDamping, "{d:?}");
        assert!((top.size.value + 0.1).abs() < 0.003, "{:?}", top.size);
        assert_eq!(set(&d), vec!["bearing damping"], "{d:?}");
        assert!(d.explained);
    }
}
