//! The naive full-tensor ergodic controller (thesis Algorithm 2): every tensor is a dense
//! `K^d` array. The test reference and the "without TT" column of Table 3.1.

use super::basis::Basis;
use super::coeffs::{weights_dense, Coefficients, MAX_DENSE};
use super::params::{check_state, command_from_gradient, integrate, ErgodicParams};
use crate::{Error, Result};

/// Dense SMC controller with the same step API as [`super::ErgodicController`]; the weights
/// are exact and `W(t)` is kept exactly.
#[derive(Clone, Debug)]
pub struct NaiveController {
    basis: Basis,
    params: ErgodicParams,
    coeffs: Vec<f64>,
    lam: Vec<f64>,
    sum: Vec<f64>,
    count: usize,
    phi: Vec<f64>,
    dphi: Vec<f64>,
    e: Vec<f64>,
    buf: Vec<f64>,
    buf2: Vec<f64>,
    grad: Vec<f64>,
}

impl NaiveController {
    /// A controller for dense coefficients (C order over `k`, `K^d` entries).
    ///
    /// # Errors
    /// [`Error::Shape`] for a wrong number of coefficients; [`Error::InvalidParam`] for bad
    /// parameters or `K^d` above [`MAX_DENSE`].
    pub fn new(basis: Basis, coefficients: Vec<f64>, params: &ErgodicParams) -> Result<Self> {
        params.validate(&basis)?;
        let lam = weights_dense(&basis)?;
        if coefficients.len() != lam.len() {
            return Err(Error::shape(format!(
                "{} coefficients for a basis of {} functions",
                coefficients.len(),
                lam.len()
            )));
        }
        let (d, n, m) = (basis.ndim(), basis.size(), lam.len());
        Ok(NaiveController {
            params: params.clone(),
            coeffs: coefficients,
            lam,
            sum: vec![0.0; m],
            count: 0,
            phi: vec![0.0; d * n],
            dphi: vec![0.0; d * n],
            e: vec![0.0; m],
            buf: vec![0.0; m],
            buf2: vec![0.0; m],
            grad: vec![0.0; d],
            basis,
        })
    }

    /// A controller for the full tensor of TT coefficients.
    ///
    /// # Errors
    /// As [`NaiveController::new`]; [`Error::Tt`] if the full tensor is too large.
    pub fn from_coefficients(c: &Coefficients, params: &ErgodicParams) -> Result<Self> {
        let n = c.basis().size();
        if n.checked_pow(c.basis().ndim() as u32)
            .is_none_or(|m| m > MAX_DENSE)
        {
            return Err(Error::param("dim", format!("K^d above {MAX_DENSE}")));
        }
        Self::new(c.basis().clone(), c.tt().full()?, params)
    }

    /// The gradient `b` of the last step.
    pub fn gradient(&self) -> &[f64] {
        &self.grad
    }
    /// The dense `W(t)` (C order).
    pub fn statistics(&self) -> Vec<f64> {
        let inv = self.inv_count();
        self.sum.iter().map(|s| s * inv).collect()
    }
    /// Number of steps taken.
    pub fn steps(&self) -> usize {
        self.count
    }
    /// `1 / count` (0 before the first step: `W = 0`), which turns the running sum into `W`.
    fn inv_count(&self) -> f64 {
        if self.count > 0 {
            1.0 / self.count as f64
        } else {
            0.0
        }
    }
    /// Numbers stored per dense tensor (`K^d`).
    pub fn tensor_len(&self) -> usize {
        self.lam.len()
    }

    /// One step, as [`super::ErgodicController::step`]; allocates nothing.
    ///
    /// # Errors
    /// As [`super::ErgodicController::step`].
    pub fn step(&mut self, state: &[f64], command: &mut [f64]) -> Result<()> {
        check_state(&self.basis, &self.params, state, command)?;
        let (d, n) = (self.basis.ndim(), self.basis.size());
        self.basis
            .eval_point_with_derivative(state, &mut self.phi, &mut self.dphi);
        // Phi(x) as a dense outer product, built axis by axis in buf.
        self.buf[0] = 1.0;
        let mut len = 1;
        for i in 0..d {
            for p in (0..len).rev() {
                let v = self.buf[p];
                for j in 0..n {
                    self.buf[p * n + j] = v * self.phi[i * n + j];
                }
            }
            len *= n;
        }
        self.count += 1;
        let inv = 1.0 / self.count as f64;
        for q in 0..len {
            self.sum[q] += self.buf[q];
            self.e[q] = self.lam[q] * (self.sum[q] * inv - self.coeffs[q]);
        }
        for i in 0..d {
            // Contract the last axis first: after step j the buffer holds K^{d-1-j} numbers.
            let mut cur_len = len;
            let mut src_is_e = true;
            for ax in (0..d).rev() {
                let v = if ax == i {
                    &self.dphi[ax * n..(ax + 1) * n]
                } else {
                    &self.phi[ax * n..(ax + 1) * n]
                };
                let out_len = cur_len / n;
                let (src, dst): (&[f64], &mut [f64]) = if src_is_e {
                    (&self.e, &mut self.buf)
                } else {
                    // Alternate between buf and buf2 without aliasing.
                    std::mem::swap(&mut self.buf, &mut self.buf2);
                    (&self.buf2, &mut self.buf)
                };
                for p in 0..out_len {
                    let row = &src[p * n..(p + 1) * n];
                    dst[p] = row.iter().zip(v).map(|(a, b)| a * b).sum();
                }
                src_is_e = false;
                cur_len = out_len;
            }
            self.grad[i] = self.buf[0];
        }
        command_from_gradient(&self.grad, &self.basis, &self.params, state, command);
        Ok(())
    }

    /// The ergodic metric `sum_k Lambda_k (W_k - c_k)^2`, exactly.
    pub fn metric(&self) -> f64 {
        let inv = self.inv_count();
        self.sum
            .iter()
            .zip(&self.coeffs)
            .zip(&self.lam)
            .map(|((s, c), l)| l * (s * inv - c) * (s * inv - c))
            .sum()
    }

    /// Advance `state` by one step of the dynamics (as [`super::ErgodicController::advance`]).
    ///
    /// # Panics
    /// If the lengths do not fit the dynamics.
    pub fn advance(&self, state: &mut [f64], command: &[f64]) {
        integrate(&self.basis, &self.params, state, command);
    }
}
