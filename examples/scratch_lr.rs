use faer::Mat;
use gearbox_monitor::response::*;
use nalgebra::Matrix2;
use std::sync::Arc;
use std::time::Instant;
fn main() {
    let nodes = 50;
    let n = 6 * nodes;
    let mass = Mat::from_fn(n, n, |i, j| {
        if i == j {
            1.0 + (i % 7) as f64
        } else if i.abs_diff(j) == 6 {
            0.1
        } else {
            0.0
        }
    });
    let stiff = Mat::from_fn(n, n, |i, j| {
        if i == j {
            2e6
        } else if i.abs_diff(j) == 6 {
            -1e6
        } else {
            0.0
        }
    });
    let damp = Mat::from_fn(n, n, |i, j| stiff[(i, j)] * 1e-5);
    let gy = Mat::from_fn(n, n, |i, j| {
        if i + 1 == j && i % 6 == 3 {
            0.01
        } else if j + 1 == i && j % 6 == 3 {
            -0.01
        } else {
            0.0
        }
    });
    let mut v = [0.0; 12];
    v[0] = 1.0;
    v[6] = -1.0;
    v[5] = 0.17;
    v[11] = 0.35;
    let meshes = vec![
        MeshTerm {
            dofs: std::array::from_fn(|i| if i < 6 { 60 + i } else { 240 + i - 6 }),
            v,
            stiffness: 1e10,
            damping: 1e4,
        },
        MeshTerm {
            dofs: std::array::from_fn(|i| if i < 6 { 66 + i } else { 246 + i - 6 }),
            v,
            stiffness: 1e10,
            damping: 1e4,
        },
    ];
    let supports = (0..4)
        .map(|b| SupportTerm {
            name: format!("{b}"),
            dofs: [6 * (b * 12 + 3), 6 * (b * 12 + 3) + 1],
            law: Arc::new(|_| {
                (
                    Matrix2::new(5e8, 1e8, -1e8, 8e8),
                    Matrix2::new(1e6, -1e5, -1e5, 3e6),
                )
            }),
        })
        .collect();
    let sys = ParametricSystem {
        mass,
        stiffness: stiff,
        damping: damp,
        gyroscopic: gy,
        meshes,
        supports,
        mesh_damping_scaling: MeshDampingScaling::SqrtOfStiffness,
        node_speed_ratio: vec![1.0; nodes],
    };
    let exc = Excitation::TransmissionError {
        amplitude: 1e-5,
        order: 1.0,
    };
    let speeds: Vec<f64> = (0..501).map(|i| 580.0 + i as f64 * 0.1).collect();
    let t = Instant::now();
    let d = DirectSolver::new(&sys, exc).unwrap();
    for _ in 0..10 {
        d.solve(600.0, &Scales::nominal(4), &[66]).unwrap();
    }
    println!("direct {:?}", t.elapsed() / 10);
    let t = Instant::now();
    let sw = LowRankSweep::new(&sys, &exc, &speeds, &[66]).unwrap();
    println!("factor 501 {:?}", t.elapsed());
    for (name, f) in [
        ("all", [1.0, 1.0, 1.0]),
        ("mesh", [1.0, 0.0, 0.0]),
        ("bearing-k", [0.0, 1.0, 0.0]),
    ] {
        let samples: Vec<Scales> = (0..20000)
            .map(|i| {
                let x = 0.2 * (i as f64 / 20000.0);
                Scales::uniform(1.0 + f[0] * x, 1.0 + f[1] * x, 1.0 + f[2] * x, 4)
            })
            .collect();
        let t = Instant::now();
        let a = sw.amplitudes(&samples, 0).unwrap();
        let e = t.elapsed();
        println!(
            "{name} sweep {:?} per sample {:?} {}",
            e,
            e / (20000 * 501),
            a[(0, 0)]
        );
    }
}
