//! Interpolation of TT cores along continuous axes (thesis 2.5.1, eq. 2.7; Catmull-Rom).
//! OWNED BY THE DOMAIN WORK: to be implemented.

/// Interpolation scheme along continuous axes.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Interp {
    /// Value of the nearest node.
    Nearest,
    /// Piecewise linear between the two neighbouring nodes (eq. 2.7).
    #[default]
    Linear,
    /// Cubic Catmull-Rom spline through the neighbouring four nodes (non-uniform nodes
    /// handled by the centripetal/finite-difference tangent form documented in the code).
    Cubic,
}

/// At most four (node index, weight) pairs: a point's interpolation stencil on one axis.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct InterpWeights {
    /// Node indices.
    pub idx: [usize; 4],
    /// Weights (sum to 1).
    pub w: [f64; 4],
    /// Number of used entries (1 to 4).
    pub len: usize,
}

use super::Domain;
use crate::error::Result;
use crate::tt::TensorTrain;

impl TensorTrain {
    /// Values at a row-major batch of points of `domain`, interpolating cores along continuous
    /// axes with `interp` (discrete axes exact).
    ///
    /// # Errors
    /// Shape mismatch between TT and domain, points outside the domain.
    pub fn eval_points(&self, domain: &Domain, x: &[f64], interp: Interp) -> Result<Vec<f64>> {
        let _ = (domain, x, interp);
        todo!("eval_points")
    }
}
