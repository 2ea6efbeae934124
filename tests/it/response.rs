//! Forced response: closed forms on tiny systems, and the low-rank path against the direct solve.

use std::sync::Arc;

use faer::{c64, Mat};
use gearbox_monitor::response::{
    DirectSolver, Excitation, LowRankPoint, LowRankSweep, MeshDampingScaling, MeshTerm,
    ParametricSystem, ResponseError, Scales, SupportTerm,
};
use nalgebra::Matrix2;
use rand::rngs::StdRng;
use rand::{RngExt, SeedableRng};

fn isotropic(k: f64, c: f64) -> gearbox_monitor::response::system::SupportLaw {
    Arc::new(move |_| (Matrix2::identity() * k, Matrix2::identity() * c))
}

/// `nodes` rigid nodes of mass `m` [kg] and inertia `j` [kg·m²], nothing between them.
fn point_masses(nodes: usize, m: f64, j: f64) -> ParametricSystem {
    let n = 6 * nodes;
    let mass = Mat::from_fn(n, n, |a, b| match (a == b, a % 6 < 3) {
        (true, true) => m,
        (true, false) => j,
        _ => 0.0,
    });
    ParametricSystem {
        mass,
        stiffness: Mat::zeros(n, n),
        damping: Mat::zeros(n, n),
        gyroscopic: Mat::zeros(n, n),
        meshes: vec![],
        supports: vec![],
        mesh_damping_scaling: MeshDampingScaling::Constant,
        node_speed_ratio: vec![1.0; nodes],
    }
}

#[test]
fn unbalance_on_a_rigid_mass_matches_the_closed_form() {
    // One node on an isotropic bearing: X = m·e·Ω² / (k − mΩ² + iΩc), circular forward orbit.
    let (m, k, c, me) = (50.0, 2.0e7, 3.0e3, 1e-3);
    let mut sys = point_masses(1, m, 1.0);
    sys.supports.push(SupportTerm {
        name: "b".into(),
        dofs: [0, 1],
        law: isotropic(k, c),
    });
    let exc = Excitation::Unbalance {
        node: 0,
        moment: me,
        phase: 0.0,
    };
    let scales = Scales::nominal(1);
    let direct = DirectSolver::new(&sys, exc).unwrap();
    for speed in [100.0, 500.0, (k / m).sqrt(), 900.0] {
        let expect = c64::from(me * speed * speed) / c64::new(k - m * speed * speed, speed * c);
        let x = direct.solve(speed, &scales, &[0, 1]).unwrap();
        assert!(
            (x[0] - expect).norm() <= 1e-12 * expect.norm(),
            "{speed}: {x:?} vs {expect}"
        );
        // y lags x by a quarter turn for spin about +z.
        assert!((x[1] - expect * c64::new(0.0, -1.0)).norm() <= 1e-12 * expect.norm());
        let p = LowRankPoint::new(&sys, &exc, speed, &[0]).unwrap();
        let scaled = Scales::uniform(1.0, 1.3, 0.6, 1);
        let expect2 =
            c64::from(me * speed * speed) / c64::new(1.3 * k - m * speed * speed, 0.6 * speed * c);
        let y = p.solve(&scaled)[0];
        assert!(
            (y - expect2).norm() <= 1e-10 * expect2.norm(),
            "{y} vs {expect2}"
        );
    }
}

#[test]
fn transmission_error_on_two_masses_matches_the_closed_form() {
    // Two equal masses on equal bearings, a mesh spring between their x DOFs: by symmetry
    // x₀ = −x₁ = X with X = d·e / (k_b − mω² + iωc_b + 2d), d = k_m + iωc_m.
    let (m, kb, cb, km, cm, e) = (80.0, 5.0e8, 2.0e4, 3.0e9, 1.0e4, 1e-5);
    let mut sys = point_masses(2, m, 1.0);
    for node in 0..2 {
        sys.supports.push(SupportTerm {
            name: format!("b{node}"),
            dofs: [6 * node, 6 * node + 1],
            law: isotropic(kb, cb),
        });
    }
    let mut v = [0.0; 12];
    v[0] = 1.0;
    v[6] = -1.0;
    sys.meshes.push(MeshTerm {
        dofs: std::array::from_fn(|i| i),
        v,
        stiffness: km,
        damping: cm,
    });
    sys.mesh_damping_scaling = MeshDampingScaling::SqrtOfStiffness;
    let order = 2.0;
    let exc = Excitation::TransmissionError {
        amplitude: e,
        order,
    };
    for speed in [300.0, 1500.0, 4000.0] {
        let w = order * speed;
        for sm in [1.0, 0.85, 1.2] {
            let d = c64::new(sm * km, w * sm.sqrt() * cm);
            let expect = d * e / (c64::new(kb - m * w * w, w * cb) + d * 2.0);
            let scales = Scales::uniform(sm, 1.0, 1.0, 2);
            let x = DirectSolver::new(&sys, exc)
                .unwrap()
                .solve(speed, &scales, &[0, 6])
                .unwrap();
            assert!((x[0] - expect).norm() <= 1e-12 * expect.norm());
            assert!((x[1] + expect).norm() <= 1e-12 * expect.norm());
            let y = LowRankPoint::new(&sys, &exc, speed, &[0])
                .unwrap()
                .solve(&scales)[0];
            assert!(
                (y - expect).norm() <= 1e-10 * expect.norm(),
                "{y} vs {expect}"
            );
        }
    }
}

/// A random system of `nodes` nodes with a beam-like chain stiffness, gyroscopics, two meshes and
/// four cross-coupled bearings: nothing symmetric that could hide a transposition.
fn random_system(rng: &mut StdRng, nodes: usize) -> ParametricSystem {
    let n = 6 * nodes;
    let mut sys = point_masses(nodes, 0.0, 0.0);
    let rand_spd = |rng: &mut StdRng, scale: f64| {
        let b = Mat::from_fn(n, n, |_, _| rng.random_range(-1.0..1.0));
        let mut a = &b * b.transpose();
        for i in 0..n {
            a[(i, i)] += n as f64;
        }
        a * faer::Scale(scale)
    };
    sys.mass = rand_spd(rng, 1.0);
    sys.stiffness = rand_spd(rng, 1e6);
    sys.damping = rand_spd(rng, 10.0);
    let g = Mat::from_fn(n, n, |_, _| rng.random_range(-1.0..1.0));
    sys.gyroscopic = (&g - g.transpose()) * faer::Scale(0.5);
    for _ in 0..2 {
        let a = rng.random_range(0..nodes / 2);
        let b = rng.random_range(nodes / 2..nodes);
        sys.meshes.push(MeshTerm {
            dofs: std::array::from_fn(|i| if i < 6 { 6 * a + i } else { 6 * b + i - 6 }),
            v: std::array::from_fn(|_| rng.random_range(-1.0..1.0)),
            stiffness: rng.random_range(1e6..1e7),
            damping: rng.random_range(10.0..100.0),
        });
    }
    for bearing in 0..4 {
        let node = (bearing * nodes) / 4;
        let k: Matrix2<f64> =
            Matrix2::from_fn(|_, _| rng.random_range(-0.3..1.0)) * 1e6 + Matrix2::identity() * 2e6;
        let c: Matrix2<f64> = Matrix2::from_fn(|_, _| rng.random_range(-0.3..1.0)) * 50.0
            + Matrix2::identity() * 100.0;
        // Speed-dependent, as tabulated journal-bearing data are.
        sys.supports.push(SupportTerm {
            name: format!("b{bearing}"),
            dofs: [6 * node, 6 * node + 1],
            law: Arc::new(move |speed| (k * (1.0 + 1e-4 * speed), c)),
        });
    }
    sys.mesh_damping_scaling = MeshDampingScaling::SqrtOfStiffness;
    sys.node_speed_ratio = (0..nodes)
        .map(|i| if i < nodes / 2 { 1.0 } else { -0.5 })
        .collect();
    sys
}

#[test]
fn low_rank_equals_direct_over_random_draws() {
    let mut rng = StdRng::seed_from_u64(7);
    let sys = random_system(&mut rng, 8);
    let outputs = [0, 7, 6 * 5 + 1, 6 * 7 + 4];
    let excitations = [
        Excitation::TransmissionError {
            amplitude: 1e-5,
            order: 1.0,
        },
        Excitation::Unbalance {
            node: 6,
            moment: 0.02,
            phase: 0.4,
        },
    ];
    let mut worst: f64 = 0.0;
    for exc in excitations {
        let direct = DirectSolver::new(&sys, exc).unwrap();
        for &speed in &[50.0, 400.0, 1200.0] {
            let point = LowRankPoint::new(&sys, &exc, speed, &outputs).unwrap();
            for draw in 0..40 {
                // Vary everything, or only some kinds: unchanged blocks drop out of the reduced
                // solve, and that path must be exact too.
                let mut pick = |kind: usize| {
                    if draw % 4 == 0 || draw % 4 == kind {
                        rng.random_range(0.5..1.5)
                    } else {
                        1.0
                    }
                };
                let scales = Scales {
                    mesh_stiffness: pick(1),
                    bearing_stiffness: (0..4).map(|_| pick(2)).collect(),
                    bearing_damping: (0..4).map(|_| pick(3)).collect(),
                };
                let a = direct.solve(speed, &scales, &outputs).unwrap();
                let b = point.solve(&scales);
                let scale = a.iter().map(|z| z.norm()).fold(0.0, f64::max);
                for (x, y) in a.iter().zip(&b) {
                    worst = worst.max((x - y).norm() / scale);
                }
            }
        }
    }
    assert!(worst <= 1e-9, "worst relative difference {worst:e}");
}

#[test]
fn sweep_amplitudes_match_points() {
    let mut rng = StdRng::seed_from_u64(11);
    let sys = random_system(&mut rng, 6);
    let exc = Excitation::TransmissionError {
        amplitude: 1e-5,
        order: 1.0,
    };
    let speeds = [100.0, 200.0, 300.0];
    let sweep = LowRankSweep::new(&sys, &exc, &speeds, &[3, 20]).unwrap();
    let samples: Vec<Scales> = (0..5)
        .map(|i| Scales::uniform(0.9 + 0.05 * i as f64, 1.1, 0.8, 4))
        .collect();
    let amp = sweep.amplitudes(&samples, 1).unwrap();
    assert_eq!((amp.nrows(), amp.ncols()), (5, 3));
    let direct = DirectSolver::new(&sys, exc).unwrap();
    for (i, s) in samples.iter().enumerate() {
        for (j, &w) in speeds.iter().enumerate() {
            let x = direct.solve(w, s, &[20]).unwrap()[0].norm();
            assert!((amp[(i, j)] - x).abs() <= 1e-9 * x);
        }
    }
}

#[test]
fn bad_input_is_named() {
    let mut rng = StdRng::seed_from_u64(3);
    let sys = random_system(&mut rng, 4);
    let te = |order: f64| Excitation::TransmissionError {
        amplitude: 1e-5,
        order,
    };
    let nominal = Scales::nominal(4);
    let d = DirectSolver::new(&sys, te(1.0)).unwrap();
    for bad in [0.0, -5.0, f64::NAN, f64::INFINITY] {
        let e = d.solve(bad, &nominal, &[0]).unwrap_err();
        assert!(e.to_string().contains("speed"), "{e}");
        assert!(matches!(
            LowRankPoint::new(&sys, &te(1.0), bad, &[0]),
            Err(ResponseError::BadSpeed { .. })
        ));
    }
    for bad in [0.0, -1.0, f64::NAN] {
        let e = DirectSolver::new(&sys, te(bad)).unwrap_err();
        assert!(matches!(e, ResponseError::BadOrder { .. }), "{e}");
    }
    let e = d.solve(100.0, &nominal, &[24]).unwrap_err();
    assert_eq!(e, ResponseError::NoSuchDof { dof: 24, ndof: 24 });
    assert!(e.to_string().contains("24"));
    assert!(matches!(
        LowRankSweep::new(&sys, &te(1.0), &[], &[0]),
        Err(ResponseError::EmptySpeeds)
    ));
    let mut bad_scales = nominal.clone();
    bad_scales.bearing_damping[2] = -0.1;
    let e = d.solve(100.0, &bad_scales, &[0]).unwrap_err();
    assert!(
        e.to_string().contains("bearing_damping[2]") && e.to_string().contains("-0.1"),
        "{e}"
    );
    let e = DirectSolver::new(
        &sys,
        Excitation::Unbalance {
            node: 9,
            moment: 1.0,
            phase: 0.0,
        },
    )
    .unwrap_err();
    assert_eq!(e, ResponseError::NoSuchNode { node: 9, nodes: 4 });
}

/// The paper's system from the built-in configuration, as a parametric system.
fn default_system() -> (gearbox_monitor::model::assembly::Rotor, ParametricSystem) {
    let cfg = gearbox_monitor::config::Config::default_builtin();
    let rotor = gearbox_monitor::model::assembly::Rotor::from_config(&cfg.model).unwrap();
    let sys = ParametricSystem::from_rotor(&rotor, (&cfg.model.mesh.damping).into());
    (rotor, sys)
}

#[test]
fn default_model_low_rank_equals_direct() {
    use gearbox_monitor::model::assembly::Dof;
    let (rotor, sys) = default_system();
    assert_eq!(sys.rank(), 10, "two meshes and four bearings");
    let node = rotor.monitored.node;
    let outputs = [rotor.dof(node, Dof::X), rotor.dof(node, Dof::Y)];
    let mut rng = StdRng::seed_from_u64(2024);
    let te = Excitation::TransmissionError {
        amplitude: 1e-5,
        order: 1.0,
    };
    let direct = DirectSolver::new(&sys, te).unwrap();
    let mut worst: f64 = 0.0;
    for rpm in [600.0, 5929.0, 9000.0] {
        let speed = gearbox_monitor::units::rpm(rpm);
        let point = LowRankPoint::new(&sys, &te, speed, &outputs).unwrap();
        for _ in 0..8 {
            let scales = Scales {
                mesh_stiffness: rng.random_range(0.5..1.5),
                bearing_stiffness: (0..4).map(|_| rng.random_range(0.5..1.5)).collect(),
                bearing_damping: (0..4).map(|_| rng.random_range(0.5..1.5)).collect(),
            };
            let a = direct.solve(speed, &scales, &outputs).unwrap();
            let b = point.solve(&scales);
            let scale = a.iter().map(|z| z.norm()).fold(0.0, f64::max);
            assert!(scale > 0.0);
            for (x, y) in a.iter().zip(&b) {
                worst = worst.max((x - y).norm() / scale);
            }
        }
    }
    assert!(worst <= 1e-9, "worst relative difference {worst:e}");
}
