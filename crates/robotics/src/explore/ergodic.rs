//! Strategy 1: ergodic exploration, an adapter over [`crate::ergodic::ErgodicController`].
//!
//! Pre-processing (once per reference mixture, [`ErgodicPrepared::new`]): the Fourier
//! coefficients of the GMM on `[0, 1]^d` with `basis` cosines per axis, either by TT-cross of
//! the density on the Gauss-Legendre grid and the core-wise projection (equation 3.6,
//! normalized by the mass inside the box: the reference is the GMM *restricted to the box*),
//! or, with `closed_form`, by the closed form of a mixture with diagonal covariances (exact on
//! the infinite domain, ignores the mass outside the box and the off-diagonal entries).
//!
//! Each trial gets a fresh controller ([`ErgodicPrepared::strategy`]) with `u_max = speed`
//! and the simulation's `dt`; it reads the actual state at every step (closed loop), so a
//! perturbed or teleported state is taken into account; `reset` forgets the history,
//! `restart` (the system put back at the start within a run) keeps it.
//!
//! **Faces of the box.** The cosine basis satisfies Neumann conditions, so every
//! `d/dx_i Phi_k` vanishes on the faces `x_i = 0` and `x_i = 1`: a state exactly on a face gets
//! no gradient across it and slides along the face forever. The thesis's 3-D start
//! `(0.5, 0.5, 0)` is on a face (measured: 2 of 15 targets found in 300 s from there, 15 of 15
//! from `z = 0.001`). The adapter therefore shows the controller the state moved inside by at
//! most one step, `u_max dt`, per coordinate.

use super::Strategy;
use crate::ergodic::{
    fourier_coefficients, gmm_coefficients_diagonal, Basis, CoefficientParams, Coefficients,
    ErgodicController, ErgodicParams, MixtureParams,
};
use crate::error::Result;
use crate::gmm::Gmm;

/// Default number of cosine basis functions per axis (thesis: K = 10).
pub const DEFAULT_BASIS: usize = 10;

/// Settings of the ergodic controller used as an exploration strategy.
#[derive(Clone, Debug)]
pub struct ErgodicStrategyParams {
    /// Cosine functions per axis.
    pub basis: usize,
    /// Use the closed-form diagonal-mixture coefficients instead of TT-cross.
    pub closed_form: bool,
    /// Controller settings; `u_max` and `dt` are replaced by the simulation's speed and step.
    pub controller: ErgodicParams,
}

impl Default for ErgodicStrategyParams {
    /// K = 10, coefficients by TT-cross, the controller's defaults.
    fn default() -> Self {
        ErgodicStrategyParams {
            basis: DEFAULT_BASIS,
            closed_form: false,
            controller: ErgodicParams::default(),
        }
    }
}

/// Per-mixture pre-processing of the ergodic controller (its Fourier coefficients).
pub struct ErgodicPrepared {
    coefficients: Coefficients,
    params: ErgodicParams,
}

impl ErgodicPrepared {
    /// Computes the coefficients of `gmm` (see the module docs) and fixes the controller's
    /// speed and step.
    ///
    /// # Errors
    /// Basis, coefficient and parameter errors of [`crate::ergodic`].
    pub fn new(gmm: &Gmm, p: &ErgodicStrategyParams, speed: f64, dt: f64) -> Result<Self> {
        let basis = Basis::cube(gmm.ndim(), 0.0, 1.0, p.basis)?;
        let coefficients = if p.closed_form {
            let comps = gmm.components();
            let means: Vec<Vec<f64>> = comps.iter().map(|c| c.mean().to_vec()).collect();
            let covs: Vec<Vec<f64>> = comps.iter().map(|c| c.covariance().into_owned()).collect();
            gmm_coefficients_diagonal(
                &basis,
                &MixtureParams {
                    weights: gmm.weights(),
                    means: &means,
                    covariances: &covs,
                },
            )?
        } else {
            fourier_coefficients(gmm, &basis, &CoefficientParams::for_basis(p.basis))?.0
        };
        let params = ErgodicParams {
            u_max: speed,
            dt,
            ..p.controller.clone()
        };
        params.validate(coefficients.basis())?;
        Ok(ErgodicPrepared {
            coefficients,
            params,
        })
    }

    /// The coefficients.
    pub fn coefficients(&self) -> &Coefficients {
        &self.coefficients
    }

    /// A fresh controller.
    ///
    /// # Errors
    /// Errors of [`ErgodicController::new`].
    pub fn controller(&self) -> Result<ErgodicController> {
        ErgodicController::new(&self.coefficients, &self.params)
    }

    /// A fresh controller as a [`Strategy`].
    ///
    /// # Errors
    /// Errors of [`ErgodicController::new`].
    pub fn strategy(&self) -> Result<Box<dyn Strategy>> {
        Ok(Box::new(ErgodicStrategy::new(self.controller()?)))
    }
}

/// The ergodic controller as a [`Strategy`].
pub struct ErgodicStrategy {
    ctl: ErgodicController,
    /// How far inside the faces the controller sees the state (`u_max dt`).
    inset: f64,
    seen: Vec<f64>,
}

impl ErgodicStrategy {
    /// Wraps a controller (first-order dynamics on the unit box).
    pub fn new(ctl: ErgodicController) -> Self {
        let p = ctl.params();
        let inset = p.u_max * p.dt;
        let seen = vec![0.0; ctl.basis().ndim()];
        ErgodicStrategy { ctl, inset, seen }
    }
    /// The controller (for its metric and statistics).
    pub fn controller(&self) -> &ErgodicController {
        &self.ctl
    }
}

impl Strategy for ErgodicStrategy {
    fn reset(&mut self, _start: &[f64]) {
        self.ctl.reset();
    }
    /// Keeps the statistics `W(t)`: the controller remembers the regions it has visited (and
    /// that it never got inside the target, where each attempt ended), as in the thesis.
    fn restart(&mut self, _start: &[f64]) {}
    fn command(&mut self, state: &[f64], out: &mut [f64]) {
        // The harness keeps the state in the box, so the step cannot fail on its input; stay
        // put rather than panic if it ever does.
        let h = self.inset;
        for (s, x) in self.seen.iter_mut().zip(state) {
            *s = x.clamp(h, 1.0 - h);
        }
        if self.ctl.step(&self.seen, out).is_err() {
            out.iter_mut().for_each(|v| *v = 0.0);
        }
    }
}
