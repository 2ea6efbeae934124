//! Harmonic forced response of the gear-shaft-bearing system (paper Eq. 20–23) and its fast
//! parametric evaluation under scaled mesh and bearing coefficients (docs/design.md §Parametric
//! solves).
//!
//! - [`system`]: the linear system with the mesh and bearing terms kept apart as a low-rank part;
//! - [`excitation`]: transmission error and unbalance load cases;
//! - [`direct`]: the full dense solve, the reference;
//! - [`lowrank`]: one factorization of the nominal system per speed, then a rank-r (r ≈ 10) solve
//!   per parameter sample (Woodbury), equal to the direct solve to rounding.

pub mod direct;
pub mod excitation;
pub mod lowrank;
pub mod rotor;
pub mod sparse;
pub mod system;

pub use direct::DirectSolver;
pub use excitation::Excitation;
pub use lowrank::{LowRankPoint, LowRankSweep};
pub use system::{MeshDampingScaling, MeshTerm, ParametricSystem, Scales, SupportTerm};

/// Errors of the forced-response layer; each names the offending quantity and its value.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ResponseError {
    #[error("shaft speed {value:?} rad/s must be finite and > 0")]
    BadSpeed { value: f64 },
    #[error("excitation order {value:?} must be finite and > 0")]
    BadOrder { value: f64 },
    #[error("order {order}: the configured load is an unbalance, which is synchronous and takes no order")]
    OrderForUnbalance { order: f64 },
    #[error("{field} = {value:?} must be finite and > 0")]
    BadLoad { field: &'static str, value: f64 },
    #[error("output DOF {dof} does not exist (the system has {ndof} DOFs)")]
    NoSuchDof { dof: usize, ndof: usize },
    #[error("node {node} does not exist (the system has {nodes} nodes)")]
    NoSuchNode { node: usize, nodes: usize },
    #[error("the speed list is empty")]
    EmptySpeeds,
    #[error("no output DOF was asked for")]
    NoOutputs,
    #[error("transmission-error excitation needs at least one mesh")]
    NoMesh,
    #[error("scale {name} = {value} must be finite and > 0")]
    BadScale { name: String, value: f64 },
    #[error("{name}: expected {expected} values (one per bearing), got {got}")]
    ScaleCount {
        name: &'static str,
        expected: usize,
        got: usize,
    },
    #[error("the low-rank solver takes at most {max_meshes} meshes and {max_bearings} bearings, the system has {meshes} and {bearings}")]
    TooManyTerms {
        meshes: usize,
        bearings: usize,
        max_meshes: usize,
        max_bearings: usize,
    },
    #[error("the response at {speed} rad/s is not finite (singular dynamic stiffness?)")]
    NonFinite { speed: f64 },
}

/// Checks a speed [rad/s].
pub(crate) fn check_speed(speed: f64) -> Result<(), ResponseError> {
    if speed.is_finite() && speed > 0.0 {
        Ok(())
    } else {
        Err(ResponseError::BadSpeed { value: speed })
    }
}

/// Checks output DOFs against the system size.
pub(crate) fn check_outputs(outputs: &[usize], ndof: usize) -> Result<(), ResponseError> {
    if outputs.is_empty() {
        return Err(ResponseError::NoOutputs);
    }
    match outputs.iter().find(|&&d| d >= ndof) {
        Some(&dof) => Err(ResponseError::NoSuchDof { dof, ndof }),
        None => Ok(()),
    }
}
