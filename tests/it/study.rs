//! The uncertainty study: cases, the comparison metrics on hand-made numbers, PCE against Monte
//! Carlo on a small sweep of the real rotor, the lean uniform-factor solve against the direct solve,
//! and bad input.

use clap::Parser;
use gearbox_monitor::cli::{Cli, Command};
use gearbox_monitor::config::Config;
use gearbox_monitor::model::assembly::{Dof, Rotor};
use gearbox_monitor::response::{DirectSolver, Excitation, LowRankSweep, ParametricSystem, Scales};
use gearbox_monitor::study::compare::max_relative_difference;
use gearbox_monitor::study::{
    compare, paper_cases, run_monte_carlo, run_pce, CaseFamily, NoiseLevels, PceSummary, Remedy,
    StudyError, StudyOptions,
};
use gearbox_monitor::surrogate::UncertainParameter::{self, *};
use gearbox_monitor::units;
use gearbox_monitor::uq::{PceOptions, SampleStats, StatsSource};
use rand::rngs::StdRng;
use rand::{RngExt, SeedableRng};

const ALL: [UncertainParameter; 3] = UncertainParameter::ALL;

#[test]
fn paper_cases_are_nine_single_and_seven_distinct_hybrids() {
    let cases = paper_cases(&ALL, &[0.05, 0.1, 0.15], Some(0.05)).unwrap();
    let single = cases
        .iter()
        .filter(|c| matches!(c.family, CaseFamily::Single { .. }))
        .count();
    assert_eq!(single, 9);
    // Fig. 16: three families of three, the all-0.05 case shared by the three.
    assert_eq!(cases.len() - single, 7);
    let b = cases
        .iter()
        .find(|c| c.name == "hybrid_bearing_stiffness_xi0.15")
        .unwrap();
    let xi: Vec<(UncertainParameter, f64)> = b
        .intervals
        .iter()
        .map(|i| (i.parameter, i.deviation))
        .collect();
    assert_eq!(
        xi,
        vec![
            (MeshStiffness, 0.05),
            (BearingStiffness, 0.15),
            (BearingDamping, 0.05)
        ]
    );
    assert_eq!(b.xi(), 0.15);
    assert!(b.label().contains("ξ_kb = 0.15"), "{}", b.label());
    // One parameter: no hybrids.
    assert_eq!(
        paper_cases(&[BearingDamping], &[0.1], Some(0.05))
            .unwrap()
            .len(),
        1
    );
}

#[test]
fn bad_case_input_gets_named_errors() {
    let e = paper_cases(&[MeshStiffness, MeshStiffness], &[0.1], None).unwrap_err();
    assert!(
        matches!(e, StudyError::DuplicateParameter("mesh_stiffness")),
        "{e}"
    );
    let e = paper_cases(&[BearingDamping], &[0.1, 1.5], None).unwrap_err();
    assert!(
        e.to_string().contains("ξ_cb") && e.to_string().contains("1.5"),
        "{e}"
    );
    let e = paper_cases(&ALL, &[0.1], Some(-0.2)).unwrap_err();
    assert!(e.to_string().contains("-0.2"), "{e}");
    assert!(matches!(
        paper_cases(&[], &[0.1], None).unwrap_err(),
        StudyError::NoParameters
    ));
    assert!(matches!(
        paper_cases(&ALL, &[], None).unwrap_err(),
        StudyError::NoDeviations
    ));
    let opts = StudyOptions {
        mc_samples: 1,
        ..StudyOptions::default()
    };
    assert!(matches!(
        opts.validate().unwrap_err(),
        StudyError::TooFewMonteCarloSamples(1)
    ));
    let opts = StudyOptions {
        loo_tolerance: f64::NAN,
        ..StudyOptions::default()
    };
    assert!(opts.validate().unwrap_err().to_string().contains("NaN"));
}

fn summary(mean: &[f64], std: &[f64], lower: &[f64], upper: &[f64]) -> PceSummary {
    let n = mean.len();
    PceSummary {
        options: PceOptions::default(),
        n_samples: 10,
        degrees: vec![6; n],
        mean: mean.to_vec(),
        std: std.to_vec(),
        lower: lower.to_vec(),
        upper: upper.to_vec(),
        loo: vec![0.0; n],
        sobol_first: vec![vec![1.0]; n],
        sobol_total: vec![vec![1.0]; n],
        stats_source: StatsSource::Analytic,
        fit_warnings: Vec::new(),
        bound_warnings: Vec::new(),
    }
}

#[test]
fn comparison_metrics_on_a_hand_made_case() {
    let d = max_relative_difference(&[1.0, 2.2, 2.9], &[1.0, 2.0, 3.0]);
    assert!((d.value - 0.1).abs() < 1e-12 && d.speed_index == 1, "{d:?}");
    let pce = summary(&[10.0, 20.0], &[1.0, 2.1], &[8.0, 15.0], &[12.0, 26.0]);
    let mc = SampleStats {
        n: 20_000,
        mean: vec![10.1, 20.0],
        std: vec![1.0, 2.0],
        min: vec![8.0, 15.3],
        max: vec![12.0, 26.0],
        levels: vec![],
        quantiles: vec![],
    };
    let c = compare(&pce, &mc);
    assert!((c.mean.value - 0.1 / 10.1).abs() < 1e-12 && c.mean.speed_index == 0);
    assert!((c.std.value - 0.05).abs() < 1e-12 && c.std.speed_index == 1);
    assert!((c.lower.value - 0.3 / 15.3).abs() < 1e-12 && c.lower.speed_index == 1);
    assert_eq!(c.upper.value, 0.0);
    let noise = NoiseLevels::of_monte_carlo(&mc, 0.01);
    // 3σ/(√n·mean): 3·1/(141.42·10.1) at the first speed, 3·2/(141.42·20) (larger) at the second.
    assert!(
        (noise.mean - 3.0 * 0.1 / 20_000f64.sqrt()).abs() < 1e-15,
        "{noise:?}"
    );
    assert!((noise.std - 3.0 / (2.0 * 19_999.0f64).sqrt()).abs() < 1e-15);
    // Δmean ≈ 1 % > 0.2 % noise, Δstd 5 % > 1.5 %, Δlower 2 % > 1 %: not within noise.
    assert!(!c.within(&noise));
    let agree = compare(
        &pce,
        &SampleStats {
            mean: pce.mean.clone(),
            std: pce.std.clone(),
            min: pce.lower.clone(),
            max: pce.upper.clone(),
            ..mc
        },
    );
    assert!(agree.within(&noise));
}

fn paper_sweep(
    order: f64,
    speeds_rpm: &[f64],
) -> (ParametricSystem, Excitation, LowRankSweep, usize) {
    let cfg = Config::default_builtin();
    let rotor = Rotor::from_config(&cfg.model).unwrap();
    let sys = ParametricSystem::from_rotor(&rotor, (&cfg.model.mesh.damping).into());
    let exc = Excitation::TransmissionError {
        amplitude: 1e-5,
        order,
    };
    let out = rotor.dof(rotor.monitored.node, Dof::X);
    let speeds: Vec<f64> = speeds_rpm.iter().map(|&r| units::rpm(r)).collect();
    let sweep = LowRankSweep::new(&sys, &exc, &speeds, &[out]).unwrap();
    (sys, exc, sweep, out)
}

#[test]
fn pce_agrees_with_monte_carlo_within_its_noise_on_a_small_sweep() {
    // Around the paper's 5929 r/min critical and at the mesh order's broad peak near 2270 r/min.
    for (order, speeds) in [
        (1.0, [5700.0, 5929.0, 6100.0]),
        (46.0, [2150.0, 2270.0, 2400.0]),
    ] {
        let (_, _, sweep, _) = paper_sweep(order, &speeds);
        let cases = paper_cases(&ALL, &[0.15], Some(0.05)).unwrap();
        let opts = StudyOptions {
            mc_samples: 20_000,
            ..StudyOptions::default()
        };
        for case in cases {
            let mut rng = StdRng::seed_from_u64(7);
            let pce = run_pce(&sweep, 0, &case, &opts, &mut rng).unwrap();
            let mc = run_monte_carlo(&sweep, 0, &case, &opts, &mut rng).unwrap();
            let c = compare(pce.best(), &mc);
            let noise = NoiseLevels::of_monte_carlo(&mc, 0.01);
            assert!(
                c.within(&noise),
                "order {order}, {}: {c:?} vs {noise:?}",
                case.name
            );
            // Interval bounds enclose every Monte Carlo sample, up to the surrogate's own error.
            for k in 0..speeds.len() {
                let (lo, hi) = (pce.best().lower[k], pce.best().upper[k]);
                assert!(
                    lo <= mc.min[k] * (1.0 + 1e-4),
                    "{}: {lo:e} vs {:e}",
                    case.name,
                    mc.min[k]
                );
                assert!(
                    hi >= mc.max[k] * (1.0 - 1e-4),
                    "{}: {hi:e} vs {:e}",
                    case.name,
                    mc.max[k]
                );
            }
            // Sobol indices of a single parameter are 1; in a hybrid they sum to ≤ 1 (first order).
            // Sampled indices (the reciprocal-square fit) carry pick-freeze noise.
            let tol = match pce.best().stats_source {
                StatsSource::Analytic => 1e-9,
                _ => 0.02,
            };
            for s in &pce.best().sobol_first {
                let sum: f64 = s.iter().sum();
                assert!(sum <= 1.0 + tol && sum > 0.5, "{}: {s:?}", case.name);
            }
        }
    }
}

#[test]
fn remedy_runs_only_when_loo_asks_for_it() {
    let (_, _, sweep, _) = paper_sweep(1.0, &[5929.0]);
    let case = &paper_cases(&[BearingDamping], &[0.15], None).unwrap()[0];
    let mut rng = StdRng::seed_from_u64(3);
    let strict = StudyOptions {
        loo_tolerance: 1e-300,
        remedy: Remedy::HigherDegree { max: 8 },
        ..StudyOptions::default()
    };
    let out = run_pce(&sweep, 0, case, &strict, &mut rng).unwrap();
    let rem = out
        .remedied
        .as_ref()
        .expect("a tolerance no fit meets triggers the remedy");
    assert!(rem.degrees.iter().all(|&p| (1..=8).contains(&p)));
    let lax = StudyOptions {
        loo_tolerance: 1.0,
        ..strict
    };
    assert!(run_pce(&sweep, 0, case, &lax, &mut rng)
        .unwrap()
        .remedied
        .is_none());
    let e = run_pce(&sweep, 3, case, &lax, &mut rng).unwrap_err();
    assert!(
        matches!(
            e,
            StudyError::NoSuchOutput {
                index: 3,
                outputs: 1
            }
        ),
        "{e}"
    );
}

#[test]
fn uniform_factor_path_matches_the_direct_solve() {
    let cfg = Config::default_builtin();
    let rotor = Rotor::from_config(&cfg.model).unwrap();
    let sys = ParametricSystem::from_rotor(&rotor, (&cfg.model.mesh.damping).into());
    let out = [
        rotor.dof(rotor.monitored.node, Dof::X),
        rotor.dof(3, Dof::Y),
    ];
    let speeds = [units::rpm(2270.0), units::rpm(5929.0)];
    let excitations = [
        Excitation::TransmissionError {
            amplitude: 1e-5,
            order: 1.0,
        },
        Excitation::TransmissionError {
            amplitude: 1e-5,
            order: 46.0,
        },
        Excitation::Unbalance {
            node: rotor.monitored.node,
            moment: 1e-3,
            phase: 0.3,
        },
    ];
    let mut rng = StdRng::seed_from_u64(11);
    for exc in excitations {
        let direct = DirectSolver::new(&sys, exc).unwrap();
        let sweep = LowRankSweep::new(&sys, &exc, &speeds, &out).unwrap();
        // Every kind alone, pairs, all three, and nominal: each takes its own elimination size.
        let mut samples = vec![Scales::nominal(4)];
        for draw in 0..24 {
            let mut f = |on: bool| if on { rng.random_range(0.8..1.2) } else { 1.0 };
            samples.push(Scales::uniform(
                f(draw & 1 != 0),
                f(draw & 2 != 0),
                f(draw & 4 != 0),
                4,
            ));
        }
        for o in 0..out.len() {
            let amp = sweep.amplitudes(&samples, o).unwrap();
            for (i, s) in samples.iter().enumerate() {
                for (k, &w) in speeds.iter().enumerate() {
                    let a = direct.solve(w, s, &out).unwrap()[o].norm();
                    let rel = (amp[(i, k)] - a).abs() / a;
                    assert!(
                        rel < 1e-9,
                        "{exc:?} output {o} sample {i} speed {k}: {rel:e}"
                    );
                }
            }
        }
    }
}

#[test]
fn cli_rejects_bad_study_input_by_name() {
    let e =
        Cli::try_parse_from(["gearbox_monitor", "uq", "--params", "mesh-stifness"]).unwrap_err();
    assert!(e.to_string().contains("mesh-stifness"), "{e}");
    let e = Cli::try_parse_from(["gearbox_monitor", "uq", "--xi", "0.1,abc"]).unwrap_err();
    assert!(e.to_string().contains("abc"), "{e}");
    let dir = std::env::temp_dir().join("gearbox_monitor_study_bad_input");
    let run = |extra: &[&str]| {
        let mut argv = vec!["gearbox_monitor", "uq", "--out", dir.to_str().unwrap()];
        argv.extend_from_slice(extra);
        match Cli::try_parse_from(argv).unwrap().command {
            Command::Uq(a) => gearbox_monitor::cli::uq::run(a).unwrap_err(),
            other => panic!("parsed as {other:?}"),
        }
    };
    let e = format!("{:#}", run(&["--xi", "0.1,1.2"]));
    assert!(e.contains("ξ_km") && e.contains("1.2"), "{e}");
    let e = format!(
        "{:#}",
        run(&["--params", "bearing-damping,bearing-damping"])
    );
    assert!(e.contains("bearing_damping"), "{e}");
    let e = format!("{:#}", run(&["--mc", "1"]));
    assert!(e.contains("at least 2") && e.contains('1'), "{e}");
    let e = format!("{:#}", run(&["--oversampling", "0.5"]));
    assert!(e.contains("--oversampling 0.5"), "{e}");
}
