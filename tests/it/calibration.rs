//! Calibration to the watched machine, end to end on seeded simulated plants (no DDS): coverage
//! of the posterior intervals, no false alarms after calibration, detection limits against the
//! uncalibrated prior band, model-form errors refused by the misfit, an independent check of the
//! sampler by quadrature, bad recordings refused with the reason, and the calibrated config and
//! parameter file loaded as they are.

use std::process::Command;
use std::sync::OnceLock;

use gearbox_monitor::calibration::likelihood::{Forward, Target};
use gearbox_monitor::calibration::{CalibrationStore, Unknown};
use gearbox_monitor::config::Config;
use gearbox_monitor::telemetry::plant::{SpeedProfile, TrueParameters};
use gearbox_monitor::units;
use gearbox_monitor::validation::studies::{
    coverage, detection, healthy_alarms, healthy_profiles, FaultKind,
};
use gearbox_monitor::validation::{Bench, Run};

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_gearbox_monitor"))
}

fn tmp(name: &str) -> std::path::PathBuf {
    let d = std::env::temp_dir().join(format!("gearbox_monitor_cal_{}_{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// The paper's range, one 40 s run-up and run-down at 25 Hz: 1001 samples.
fn paper() -> SpeedProfile {
    gearbox_monitor::validation::paper_profile(40.0)
}

fn bench() -> &'static Bench {
    static B: OnceLock<Bench> = OnceLock::new();
    B.get_or_init(|| {
        let cfg = Config::default_builtin();
        Bench::new(&cfg, &cfg, None, units::rpm(5400.0), units::rpm(6300.0)).unwrap()
    })
}

fn truth(excitation: f64, k: f64, c: f64) -> TrueParameters {
    TrueParameters {
        excitation,
        mesh_stiffness: 1.03,
        bearing_stiffness: k,
        bearing_damping: c,
    }
}

#[test]
fn posterior_intervals_hold_the_truth_about_ninety_percent_of_the_time() {
    // 20 plants: excitation from −50 % to +100 % of nominal, scales anywhere in the boxes.
    let r = coverage(bench(), 20, 11, (0.5, 2.0), paper(), 25.0, 0.02).unwrap();
    let exc = &r.per_unknown[Unknown::Excitation.index()];
    let noise = &r.per_unknown[Unknown::Noise.index()];
    // Over the paper's range the level is identified in every plant; the scales act as a level
    // shift there and stay near their priors (docs/design.md §Calibration), so they are not
    // "identified".
    assert_eq!(exc.identified_cases, 20, "{r:#?}");
    assert_eq!(noise.identified_cases, 20);
    // About 90 %: 20 plants give a binomial spread of ±7 % per unknown.
    assert!(
        (0.75..=1.0).contains(&r.identified_coverage),
        "coverage of identified unknowns {:.2}",
        r.identified_coverage
    );
    assert!((0.75..=1.0).contains(&r.overall_coverage));
    for c in &r.cases {
        assert!(
            c.accepted,
            "a healthy plant of the model itself is accepted: {c:?}"
        );
        assert!((0.85..1.2).contains(&c.misfit), "misfit {}", c.misfit);
        // The level is pinned to a few per cent even though the scales are not.
        let e = c.posterior[0];
        assert!((e[2] - e[0]) / e[1] < 0.25, "{e:?}");
    }
}

#[test]
fn a_wide_run_up_identifies_the_bearing_terms_and_still_covers() {
    let cfg = Config::default_builtin();
    let wide = SpeedProfile {
        low: units::rpm(2000.0),
        high: units::rpm(12000.0),
        duration: 40.0,
        cycles: 1,
    };
    let b = Bench::new(&cfg, &cfg, None, units::rpm(1900.0), units::rpm(12200.0)).unwrap();
    let r = coverage(&b, 12, 500, (0.5, 2.0), wide, 25.0, 0.02).unwrap();
    let id = |u: Unknown| r.per_unknown[u.index()].identified_cases;
    assert!(id(Unknown::BearingStiffness) >= 10, "{:?}", r.per_unknown);
    assert!(id(Unknown::BearingDamping) >= 10, "{:?}", r.per_unknown);
    assert!(
        r.identified_coverage >= 0.75,
        "{:.2}",
        r.identified_coverage
    );
}

#[test]
fn after_calibration_healthy_runs_raise_no_alarm_and_a_fault_is_caught_at_once() {
    let b = bench();
    // The issue's plant: excitation 30 % above the configured load.
    let t = truth(1.3, 0.96, 1.04);
    let run = |profile, fault, seed| Run {
        truth: t,
        profile,
        rate: 25.0,
        noise: 0.02,
        fault,
        seed,
    };
    let samples = b.simulate(&run(paper(), None, 1)).unwrap();
    // Uncalibrated, the healthy plant is in alarm at once.
    let prior = b.monitor(&samples, &*b.prior_band);
    let first = prior.raised();
    assert!(!first.is_empty() && first[0] < 1.0, "{first:?}");
    // Calibrated on that recording, 20 other healthy runs (other seeds, other profiles inside
    // the calibrated range) raise nothing.
    let o = b.calibrate(&samples, 7).unwrap();
    assert!(o.accepted(), "{:?}", o.refusals);
    let band = b.calibrated(&o.stored).unwrap();
    assert_eq!(band.calibration_id(), 2);
    let count =
        healthy_alarms(b, t, &*band, &healthy_profiles(paper(), 20), 25.0, 0.02, 3).unwrap();
    assert_eq!((count.runs, count.alarms), (20, 0), "{count:?}");
    // The 40 % damping loss is detected within 2 s of its onset.
    let r = detection(
        b,
        t,
        &*band,
        FaultKind::DampingLoss,
        &[0.4],
        paper(),
        0.25,
        0,
        25.0,
        0.02,
        9,
    )
    .unwrap();
    let delay = r.rows[0].delay_calibrated.expect("detected");
    assert!(delay <= 2.0, "detected {delay} s after onset");
}

#[test]
fn calibration_lowers_the_detection_limit() {
    let b = bench();
    // A plant inside the prior, so that the uncalibrated band is a fair comparison.
    let t = truth(1.0, 1.05, 0.95);
    let samples = b.simulate(&Run::healthy(t, paper(), 21)).unwrap();
    let o = b.calibrate(&samples, 5).unwrap();
    let band = b.calibrated(&o.stored).unwrap();
    let levels = [0.05, 0.1, 0.15, 0.2, 0.25, 0.3, 0.4, 0.5];
    let r = detection(
        b,
        t,
        &*band,
        FaultKind::DampingLoss,
        &levels,
        paper(),
        0.25,
        20,
        25.0,
        0.02,
        31,
    )
    .unwrap();
    assert_eq!(r.healthy_calibrated.alarmed_runs, 0, "{r:?}");
    assert_eq!(r.healthy_prior.alarmed_runs, 0, "{r:?}");
    let cal = r
        .limit_calibrated
        .expect("the calibrated band detects some loss");
    let prior = r.limit_prior.unwrap_or(1.0);
    assert!(cal < prior, "calibrated limit {cal}, prior {prior}");
    assert!(cal <= 0.25, "calibrated limit {cal}");
}

#[test]
fn a_plant_the_model_cannot_describe_is_refused_by_the_misfit() {
    let cfg = Config::default_builtin();
    let moved = gearbox_monitor::cli::validate::bearing_moved(&cfg, 1).unwrap();
    let wide = SpeedProfile {
        low: units::rpm(2000.0),
        high: units::rpm(12000.0),
        duration: 40.0,
        cycles: 1,
    };
    let run = |b: &Bench| {
        let s = b
            .simulate(&Run {
                truth: truth(1.2, 1.0, 1.0),
                profile: wide,
                rate: 25.0,
                noise: 0.02,
                fault: None,
                seed: 4,
            })
            .unwrap();
        b.calibrate(&s, 4).unwrap()
    };
    let (lo, hi) = (units::rpm(1900.0), units::rpm(12200.0));
    let control = run(&Bench::new(&cfg, &cfg, None, lo, hi).unwrap());
    assert!(control.accepted(), "{:?}", control.refusals);
    for (name, b) in [
        (
            "bearing moved",
            Bench::new(&cfg, &moved, None, lo, hi).unwrap(),
        ),
        (
            "unbalance added",
            Bench::new(&cfg, &cfg, Some((5000.0, 90.0)), lo, hi).unwrap(),
        ),
    ] {
        let o = run(&b);
        assert!(
            !o.accepted(),
            "{name}: accepted with misfit {}",
            o.inference.fit.misfit
        );
        assert!(
            o.inference.fit.misfit > 1.5,
            "{name}: {}",
            o.inference.fit.misfit
        );
        assert!(
            o.refusals[0].to_string().contains("cannot describe"),
            "{name}: {}",
            o.refusals[0]
        );
    }
}

#[test]
fn the_sampler_agrees_with_quadrature_of_the_same_posterior() {
    // An independent check of the MCMC: posterior means and spreads by a tensor-product midpoint
    // rule over the sampler's coordinates (u_m, u_kb, u_cb, ln σ) — grids set from the priors
    // and the model-free noise, not from the chains — against the ensemble sampler's draws.
    use gearbox_monitor::calibration::forward::{PceForward, RotorForward};
    let b = bench();
    let samples = b
        .simulate(&Run {
            truth: truth(1.1, 0.95, 1.0),
            profile: SpeedProfile {
                cycles: 2,
                ..paper()
            },
            rate: 25.0,
            noise: 0.02,
            fault: None,
            seed: 8,
        })
        .unwrap();
    let o = b.calibrate(&samples, 3).unwrap();
    let speeds: Vec<f64> = o.bins.iter().map(|x| x.speed).collect();
    let exact = RotorForward::new(b.node.builder.points_at(&speeds).unwrap());
    let pr = o.inference.priors;
    let fwd = PceForward::fit(&exact, &pr, 1).unwrap();
    let target = Target::new(&o.bins, &fwd, pr);
    let n_samples: f64 = o.bins.iter().map(|x| x.n).sum();
    let sigma0 = o.inference.fit.noise_reference;
    let sd_sigma = sigma0 / (2.0 * n_samples).sqrt();
    let (nu, ns) = (28, 9);
    let us: Vec<f64> = (0..nu)
        .map(|i| -7.0 + 14.0 * (i as f64 + 0.5) / nu as f64)
        .collect();
    let ls: Vec<f64> = (0..ns)
        .map(|i| (sigma0 + 6.0 * sd_sigma * (2.0 * (i as f64 + 0.5) / ns as f64 - 1.0)).ln())
        .collect();
    let mut pts = Vec::with_capacity(nu * nu * nu * ns);
    for &a in &us {
        for &c in &us {
            for &d in &us {
                for &l in &ls {
                    let x = [a, c, d, l];
                    pts.push((target.log_density(&x).0, target.scales(&x), l.exp()));
                }
            }
        }
    }
    let max = pts.iter().map(|v| v.0).fold(f64::MIN, f64::max);
    let w: Vec<f64> = pts.iter().map(|v| (v.0 - max).exp()).collect();
    let z: f64 = w.iter().sum();
    // (scales, noise) of a grid point.
    type Point = ([f64; 3], f64);
    let mean = |f: &dyn Fn(&Point) -> f64| {
        pts.iter()
            .zip(&w)
            .map(|(v, w)| w * f(&(v.1, v.2)))
            .sum::<f64>()
            / z
    };
    let s = &o.inference.summary;
    for (k, u) in [
        (0, Unknown::MeshStiffness),
        (1, Unknown::BearingStiffness),
        (2, Unknown::BearingDamping),
    ] {
        let m = mean(&|v| v.0[k]);
        let sd = (mean(&|v| v.0[k] * v.0[k]) - m * m).sqrt();
        let (mm, ms) = (s[u.index()].mean, s[u.index()].std);
        assert!(
            (mm - m).abs() < 0.2 * sd,
            "{u:?} mean: MCMC {mm}, quadrature {m} (sd {sd})"
        );
        assert!(
            (ms / sd - 1.0).abs() < 0.15,
            "{u:?} sd: MCMC {ms}, quadrature {sd}"
        );
    }
    let sg = mean(&|v| v.1);
    let s_mcmc = s[Unknown::Noise.index()].mean;
    assert!(
        (s_mcmc - sg).abs() < 0.5 * sd_sigma,
        "σ: MCMC {s_mcmc}, quadrature {sg}"
    );
    // The PCE forward model the sampler used is far below the noise.
    assert!(
        o.inference.fit.surrogate_error < 1e-3 * sigma0,
        "{}",
        o.inference.fit.surrogate_error
    );
    assert_eq!(fwd.n_bins(), o.bins.len());
}

#[test]
fn calibration_is_deterministic_and_a_stored_one_is_refused_by_another_model() {
    let b = bench();
    let s = b
        .simulate(&Run {
            truth: truth(0.8, 1.0, 1.0),
            profile: paper(),
            rate: 25.0,
            noise: 0.02,
            fault: None,
            seed: 2,
        })
        .unwrap();
    let a = b.calibrate(&s, 9).unwrap();
    let c = b.calibrate(&s, 9).unwrap();
    assert_eq!(a.stored.draws, c.stored.draws);
    let cfg = Config::default_builtin();
    let moved = gearbox_monitor::cli::validate::bearing_moved(&cfg, 1).unwrap();
    let other = Bench::new(&moved, &moved, None, units::rpm(5400.0), units::rpm(6300.0)).unwrap();
    let e = other
        .calibrated(&a.stored)
        .err()
        .expect("another model refuses it");
    assert!(e.to_string().contains("another model"), "{e}");
    // The store round-trips through JSON and keeps the previous calibration.
    let mut store = CalibrationStore::default();
    store.push(a.stored.clone());
    store.push(c.stored.clone());
    let back = CalibrationStore::from_json(&store.to_json()).unwrap();
    assert_eq!(back, store);
}

#[test]
fn bad_recordings_are_refused_with_the_reason_and_nothing_is_applied() {
    let d = tmp("bad");
    let sim = |name: &str, extra: &[&str]| {
        let path = d.join(name);
        let o = bin()
            .args(["simulate", "--out"])
            .arg(&path)
            .args(extra)
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        path
    };
    let cal = |input: &std::path::Path, out: &str| {
        let o = bin()
            .args(["calibrate", "--input"])
            .arg(input)
            .arg("--out")
            .arg(d.join(out))
            .output()
            .unwrap();
        assert!(!o.status.success(), "{out}: must fail");
        assert!(
            !d.join(out).join("calibration.json").exists(),
            "{out}: nothing applied"
        );
        String::from_utf8_lossy(&o.stderr).to_string()
    };
    let healthy = ["--damping-loss", "0"];
    let short = sim("short.csv", &["--duration", "4", "--damping-loss", "0"]);
    assert!(cal(&short, "short").contains("calibration needs at least 400"));
    let narrow = sim(
        "narrow.csv",
        &[
            "--low-rpm",
            "5600",
            "--high-rpm",
            "5700",
            "--damping-loss",
            "0",
        ],
    );
    let e = cal(&narrow, "narrow");
    assert!(e.contains("calibration needs at least 400 r/min"), "{e}");
    // A gap: the recording stops for 5 s.
    let ok = std::fs::read_to_string(sim("ok.csv", &healthy)).unwrap();
    let gap: String = ok
        .lines()
        .enumerate()
        .filter(|(i, _)| !(200..325).contains(i))
        .map(|(_, l)| format!("{l}\n"))
        .collect();
    std::fs::write(d.join("gap.csv"), gap).unwrap();
    let e = cal(&d.join("gap.csv"), "gap");
    assert!(e.contains("a gap of 5.0"), "{e}");
    // A NaN measurement, named by its sample.
    let nan: String = ok
        .lines()
        .enumerate()
        .map(|(i, l)| {
            if i == 100 {
                let mut f: Vec<&str> = l.split(',').collect();
                f[2] = "NaN";
                format!("{}\n", f.join(","))
            } else {
                format!("{l}\n")
            }
        })
        .collect();
    std::fs::write(d.join("nan.csv"), nan).unwrap();
    let e = cal(&d.join("nan.csv"), "nan");
    assert!(e.contains("measured amplitude = NaN"), "{e}");
    // A fault already present: the misfit refuses it.
    let faulty = sim(
        "faulty.csv",
        &["--damping-loss", "0.4", "--fault-at", "0.5"],
    );
    let e = cal(&faulty, "faulty");
    assert!(e.contains("misfit") && e.contains("nothing applied"), "{e}");
}

#[test]
fn calibrated_config_and_parameter_file_are_loaded_as_they_are() {
    let d = tmp("files");
    let rec = d.join("healthy.mcap");
    let o = bin()
        .args([
            "simulate",
            "--excitation",
            "1.3",
            "--damping-loss",
            "0",
            "--out",
        ])
        .arg(&rec)
        .output()
        .unwrap();
    assert!(o.status.success());
    let out = d.join("cal");
    let o = bin()
        .args(["calibrate", "--input"])
        .arg(&rec)
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(
        o.status.success(),
        "{stdout}{}",
        String::from_utf8_lossy(&o.stderr)
    );
    for f in [
        "calibration.json",
        "calibrated.yaml",
        "params.yaml",
        "summary.json",
        "predictive.svg",
        "marginals.svg",
        "traces.svg",
        "draws.csv",
    ] {
        assert!(out.join(f).exists(), "{f}");
    }
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["accepted"], true);
    let q = &summary["unknowns"][0];
    assert_eq!(q["unknown"], "excitation");
    assert!(
        q["q05"].as_f64().unwrap() < 1.3 && 1.3 < q["q95"].as_f64().unwrap(),
        "{q}"
    );
    // The calibrated config is a valid config pointing at the calibration beside it...
    let text = std::fs::read_to_string(out.join("calibrated.yaml")).unwrap();
    let cfg = Config::from_yaml_str(&text).unwrap();
    assert_eq!(cfg.node.calibration.file, "calibration.json");
    // ... and a replay with it serves the calibrated band: the healthy recording raises nothing,
    // where the default config alarms at once.
    let replay = |args: &[&str]| {
        let o = bin()
            .args(["replay", "--input"])
            .arg(&rec)
            .arg("--out")
            .arg(d.join("r"))
            .args(args)
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        String::from_utf8_lossy(&o.stdout).to_string()
    };
    let cal_cfg = out.join("calibrated.yaml");
    let with = replay(&["--config", cal_cfg.to_str().unwrap()]);
    assert!(
        with.contains("serving the calibration in") && with.contains("alarms raised: 0"),
        "{with}"
    );
    let without = replay(&[]);
    assert!(without.contains("alarms raised: 1"), "{without}");
    // The parameter file sets the calibration file for any node (ros__parameters, /** wildcard).
    let params = std::fs::read_to_string(out.join("params.yaml")).unwrap();
    let p =
        gearbox_monitor::ros_args::parse_params_file("params.yaml", &params, "/gearbox_monitor")
            .unwrap();
    let file = p
        .iter()
        .find(|(n, _)| n == "calibration.file")
        .map(|(_, v)| format!("{v:?}"))
        .unwrap();
    assert!(file.contains("calibration.json"), "{file}");
    let mut s = gearbox_monitor::node::NodeSettings::default();
    for (n, v) in &p {
        s.apply_param(n, v).unwrap();
    }
    assert!(std::path::Path::new(&s.calibration.file).is_absolute());
}

#[test]
fn replay_commissions_like_the_node() {
    let d = tmp("commission");
    let rec = d.join("plant.csv");
    let o = bin()
        .args([
            "simulate",
            "--excitation",
            "1.3",
            "--cycles",
            "3",
            "--duration",
            "60",
            "--fault-at",
            "0.8",
            "--out",
        ])
        .arg(&rec)
        .output()
        .unwrap();
    assert!(o.status.success());
    let o = bin()
        .args(["replay", "--commission", "--input"])
        .arg(&rec)
        .arg("--out")
        .arg(d.join("r"))
        .output()
        .unwrap();
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(
        o.status.success(),
        "{out}{}",
        String::from_utf8_lossy(&o.stderr)
    );
    // Calibrated once the data requirements (400 samples, 400 r/min) are met, in the first cycle.
    let at: f64 = out
        .lines()
        .find(|l| l.contains("calibrated on"))
        .and_then(|l| l.strip_prefix("at "))
        .and_then(|l| l.split(' ').next())
        .expect("a calibration")
        .parse()
        .unwrap();
    assert!((15.9..20.0).contains(&at), "{out}");
    // One alarm, after the fault at 48 s; none while learning (not armed) or after calibration.
    assert!(out.contains("alarms raised: 1"), "{out}");
    let csv = std::fs::read_to_string(d.join("r/alarms.csv")).unwrap();
    let first: f64 = csv
        .lines()
        .nth(1)
        .unwrap()
        .split(',')
        .next()
        .unwrap()
        .parse()
        .unwrap();
    assert!((48.0..50.0).contains(&first), "{csv}");
    let preds = std::fs::read_to_string(d.join("r/predictions.csv")).unwrap();
    let row = |i: usize| preds.lines().nth(i).unwrap().split(',').collect::<Vec<_>>();
    assert_eq!(
        &row(1)[10..12],
        ["0", "false"],
        "prior band, not armed at first"
    );
    assert_eq!(
        &row(1500)[10..12],
        ["2", "true"],
        "calibration 2, armed at the end"
    );
}

/// The early warning (issue 22): on a calibrated plant, bearing-damping losses and bearing-stiffness
/// changes of 5 % either way — which the threshold alarm never sees — are alerted within a few
/// seconds of their onset, in the direction the amplitude moved, while 20 healthy runs of the same
/// plant (other seeds and speed profiles) raise no alert.
#[test]
fn the_early_warning_sees_five_percent_faults_either_way_and_nothing_on_healthy_runs() {
    let b = bench();
    let t = truth(1.2, 1.02, 0.93);
    let samples = b.simulate(&Run::healthy(t, paper(), 31)).unwrap();
    let o = b.calibrate(&samples, 3).unwrap();
    assert!(o.accepted(), "{:?}", o.refusals);
    let band = b.calibrated(&o.stored).unwrap();
    for kind in [
        FaultKind::DampingLoss,
        FaultKind::StiffnessLoss,
        FaultKind::StiffnessGain,
    ] {
        let r = detection(
            b,
            t,
            &*band,
            kind,
            &[0.05],
            paper(),
            0.55,
            20,
            25.0,
            0.02,
            41,
        )
        .unwrap();
        assert_eq!(r.healthy_early.alarms, 0, "{kind:?}: {r:?}");
        let row = r.rows[0];
        assert_eq!(
            row.delay_calibrated, None,
            "{kind:?}: the alarm saw it: {row:?}"
        );
        let delay = row
            .delay_early
            .unwrap_or_else(|| panic!("{kind:?}: not alerted"));
        assert!(delay < 5.0, "{kind:?}: alerted {delay} s after onset");
        let onset = row.onset_error_early.unwrap();
        assert!(onset.abs() < 1.0, "{kind:?}: onset off by {onset} s");
        // The model-free baseline, learned on a healthy run of the same plant and profile, is
        // quiet on the healthy runs too, and never faster than the model-based early warning.
        assert_eq!(r.healthy_baseline.alarms, 0, "{kind:?}: {r:?}");
        if let Some(b) = row.delay_baseline {
            assert!(
                b >= delay,
                "{kind:?}: baseline {b} s, early warning {delay} s"
            );
        }
    }
}

/// Model-form errors over the paper's narrow range (issue 22 item 6): pinion bearing 2 at z 1370 mm
/// instead of 1220 mm fits with a misfit the misfit test accepts (the level absorbs it), but its
/// binned residuals are far from noise and the per-bin χ² test refuses it, with nothing applied and
/// the reason said; 20 of the model's own plants (other seeds and factors) pass the same test.
#[test]
fn a_bearing_elsewhere_is_refused_by_the_binned_residuals_over_the_paper_range() {
    let cfg = Config::default_builtin();
    let mut moved = cfg.clone();
    moved.model.bearings[1].z_mm = 1370.0;
    moved.validate().unwrap();
    let (lo, hi) = (units::rpm(5400.0), units::rpm(6300.0));
    let b = Bench::new(&cfg, &moved, None, lo, hi).unwrap();
    let t = truth(1.0, 1.0, 1.0);
    let o = b
        .calibrate(&b.simulate(&Run::healthy(t, paper(), 1)).unwrap(), 1)
        .unwrap();
    assert!(
        o.inference.fit.misfit < 1.5,
        "the misfit alone refuses it: {}",
        o.inference.fit.misfit
    );
    assert!(
        !o.accepted(),
        "accepted: χ² {} over {}",
        o.inference.fit.bin_chi2,
        o.inference.fit.bin_dof
    );
    assert!(
        o.refusals
            .iter()
            .any(|r| r.to_string().contains("binned residuals are not noise")),
        "{:?}",
        o.refusals
    );
    let own = bench();
    let mut refused = 0;
    for seed in 0..20u64 {
        let f = |k: u64| 0.92 + 0.16 * (((seed * 7 + k * 3) % 11) as f64 / 10.0);
        let t = truth(1.0 + 0.02 * seed as f64, f(1), f(2));
        let o = own
            .calibrate(
                &own.simulate(&Run::healthy(t, paper(), 100 + seed)).unwrap(),
                seed,
            )
            .unwrap();
        let fit = &o.inference.fit;
        assert!(fit.bin_dof >= 18.0, "{fit:?}");
        refused += usize::from(o.refusals.iter().any(|r| r.to_string().contains("binned")));
    }
    assert!(
        refused <= 1,
        "{refused} of 20 of the model's own plants refused by the bin test"
    );
}
