//! The rotor as a model of the uncertainty engine.

use faer::Mat;
use gearbox_monitor::config::Config;
use gearbox_monitor::model::assembly::{Dof, Rotor};
use gearbox_monitor::response::{DirectSolver, Excitation, LowRankSweep, ParametricSystem, Scales};
use gearbox_monitor::surrogate::{RotorResponseModel, UncertainParameter};
use gearbox_monitor::units;
use gearbox_monitor::uq::Model;

#[test]
fn rotor_model_rows_are_direct_solves_of_their_scales() {
    let cfg = Config::default_builtin();
    let rotor = Rotor::from_config(&cfg.model).unwrap();
    let sys = ParametricSystem::from_rotor(&rotor, (&cfg.model.mesh.damping).into());
    let exc = Excitation::TransmissionError {
        amplitude: 1e-5,
        order: 1.0,
    };
    let out = rotor.dof(rotor.monitored.node, Dof::X);
    let speeds = [units::rpm(5600.0), units::rpm(5929.0)];
    let sweep = LowRankSweep::new(&sys, &exc, &speeds, &[out]).unwrap();
    let params = [
        UncertainParameter::BearingDamping,
        UncertainParameter::MeshStiffness,
    ];
    let model = RotorResponseModel::new(&sweep, 0, &params);
    assert_eq!((model.n_inputs(), model.n_outputs()), (2, 2));
    let x = Mat::from_fn(3, 2, |i, j| [[0.9, 1.1], [1.15, 0.85], [1.0, 1.0]][i][j]);
    let y = model.evaluate(x.as_ref()).unwrap();
    let direct = DirectSolver::new(&sys, exc).unwrap();
    for i in 0..3 {
        // Inputs in the order given: damping first, then mesh stiffness.
        let scales = Scales::uniform(x[(i, 1)], 1.0, x[(i, 0)], 4);
        for (j, &w) in speeds.iter().enumerate() {
            let a = direct.solve(w, &scales, &[out]).unwrap()[0].norm();
            assert!((y[(i, j)] - a).abs() <= 1e-9 * a, "row {i} speed {j}");
        }
    }
}
