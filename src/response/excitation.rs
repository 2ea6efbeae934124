//! What drives the forced response: transmission error at the meshes, or mass unbalance at a node.

use faer::{c64, Col};

use super::system::{Blocks, ParametricSystem};
use super::ResponseError;

/// A harmonic load case.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Excitation {
    /// Static transmission error e·sin(order·Ω·t) at every mesh (paper Eq. 4, 14): the load on mesh j is
    /// (k_j + iω c_j)·vⱼᵀ·e. `order` 1 is once per pinion revolution (runout-like, the paper's reading);
    /// the mesh order is z_p.
    TransmissionError {
        /// Transmission-error amplitude e [m].
        amplitude: f64,
        /// Excitation order: ω = order·Ω (dimensionless).
        order: f64,
    },
    /// Mass unbalance at a node, synchronous with the spin of that node's shaft.
    Unbalance {
        /// Global node index.
        node: usize,
        /// Unbalance moment m·e [kg·m].
        moment: f64,
        /// Angular position of the unbalance at t = 0 [rad].
        phase: f64,
    },
}

impl Excitation {
    /// Checks the load case against the system.
    pub fn validate(&self, sys: &ParametricSystem) -> Result<(), ResponseError> {
        match *self {
            Self::TransmissionError { amplitude, order } => {
                if !(order.is_finite() && order > 0.0) {
                    return Err(ResponseError::BadOrder { value: order });
                }
                if !(amplitude.is_finite() && amplitude > 0.0) {
                    return Err(ResponseError::BadLoad {
                        field: "transmission_error.amplitude",
                        value: amplitude,
                    });
                }
                if sys.meshes.is_empty() {
                    return Err(ResponseError::NoMesh);
                }
            }
            Self::Unbalance {
                node,
                moment,
                phase,
            } => {
                let nodes = sys.node_speed_ratio.len();
                if node >= nodes {
                    return Err(ResponseError::NoSuchNode { node, nodes });
                }
                if !(moment.is_finite() && moment > 0.0) {
                    return Err(ResponseError::BadLoad {
                        field: "unbalance.moment",
                        value: moment,
                    });
                }
                if !phase.is_finite() {
                    return Err(ResponseError::BadLoad {
                        field: "unbalance.phase",
                        value: phase,
                    });
                }
            }
        }
        Ok(())
    }

    /// Excitation frequency ω at reference speed Ω [rad/s].
    pub fn frequency(&self, sys: &ParametricSystem, speed: f64) -> f64 {
        match *self {
            Self::TransmissionError { order, .. } => order * speed,
            Self::Unbalance { node, .. } => sys.node_speed_ratio[node].abs() * speed,
        }
    }

    /// The load vector Q(θ) in full [N, N·m]; `blocks` are the low-rank blocks D(θ) at (Ω, ω).
    pub fn load(&self, sys: &ParametricSystem, speed: f64, blocks: &Blocks) -> Col<c64> {
        let mut q = Col::<c64>::zeros(sys.ndof());
        match *self {
            Self::TransmissionError { amplitude, .. } => {
                for (mesh, &d) in sys.meshes.iter().zip(&blocks.mesh) {
                    for (&dof, &v) in mesh.dofs.iter().zip(&mesh.v) {
                        q[dof] += d * (v * amplitude);
                    }
                }
            }
            Self::Unbalance { node, .. } => {
                let (fx, fy) = self.unbalance_force(sys, speed);
                q[6 * node] = fx;
                q[6 * node + 1] = fy;
            }
        }
        q
    }

    /// Complex amplitudes (F_x, F_y) of an unbalance force [N]: m·e·Ω_s² rotating with the shaft
    /// (for spin about +z, F_y = −i·F_x, so that Re(F e^{iωt}) turns counter-clockwise).
    pub(crate) fn unbalance_force(&self, sys: &ParametricSystem, speed: f64) -> (c64, c64) {
        let Self::Unbalance {
            node,
            moment,
            phase,
        } = *self
        else {
            return (c64::ZERO, c64::ZERO);
        };
        let ratio = sys.node_speed_ratio[node];
        let spin = ratio * speed;
        let fx = c64::from_polar(moment * spin * spin, phase);
        let fy = fx * c64::new(0.0, -ratio.signum());
        (fx, fy)
    }
}
