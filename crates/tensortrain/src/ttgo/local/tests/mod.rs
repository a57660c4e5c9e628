//! Tests of the local solver and its adapters.

mod fd;
mod solver;
mod timing;

use super::*;
use crate::autodiff::{Dual, Real};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;

/// Rosenbrock's function, generic: `sum_i 100 (x_{i+1} - x_i^2)^2 + (1 - x_i)^2`.
pub(super) fn rosen<T: Real>(x: &[T]) -> T {
    let mut s = T::from_f64(0.0);
    for i in 0..x.len() - 1 {
        let a = x[i + 1] - x[i] * x[i];
        let b = T::from_f64(1.0) - x[i];
        s += a * a * 100.0 + b * b;
    }
    s
}

/// Analytic gradient of [`rosen`].
pub(super) fn rosen_grad(x: &[f64], g: &mut [f64]) {
    g.iter_mut().for_each(|v| *v = 0.0);
    for i in 0..x.len() - 1 {
        let a = x[i + 1] - x[i] * x[i];
        g[i] += -400.0 * x[i] * a - 2.0 * (1.0 - x[i]);
        g[i + 1] += 200.0 * a;
    }
}

pub(super) fn rosen_obj(d: usize) -> impl Objective {
    WithGradient::new(d, rosen::<f64>, rosen_grad)
}

/// Counts every call and optionally records every point it is called at.
pub(super) struct Counted<O> {
    pub inner: O,
    pub calls: AtomicUsize,
    pub points: Option<Mutex<Vec<Vec<f64>>>>,
}

impl<O: Objective> Counted<O> {
    pub fn new(inner: O) -> Self {
        Counted {
            inner,
            calls: AtomicUsize::new(0),
            points: None,
        }
    }
    pub fn recording(inner: O) -> Self {
        Counted {
            points: Some(Mutex::new(Vec::new())),
            ..Counted::new(inner)
        }
    }
    pub fn calls(&self) -> usize {
        self.calls.load(Ordering::SeqCst)
    }
    fn record(&self, x: &[f64]) {
        self.calls.fetch_add(1, Ordering::SeqCst);
        if let Some(p) = &self.points {
            p.lock().unwrap().push(x.to_vec());
        }
    }
}

impl<O: Objective> Objective for Counted<O> {
    fn ndim(&self) -> usize {
        self.inner.ndim()
    }
    fn value(&self, x: &[f64]) -> f64 {
        self.record(x);
        self.inner.value(x)
    }
    fn value_grad(&self, x: &[f64], grad: &mut [f64]) -> f64 {
        self.record(x);
        self.inner.value_grad(x, grad)
    }
}

/// Projected gradient infinity norm, computed independently of the solver.
pub(super) fn proj_grad(obj: &dyn Objective, x: &[f64], lo: &[f64], hi: &[f64]) -> f64 {
    let mut g = vec![0.0; x.len()];
    obj.value_grad(x, &mut g);
    (0..x.len())
        .filter(|&i| lo[i] < hi[i])
        .map(|i| ((x[i] - g[i]).clamp(lo[i], hi[i]) - x[i]).abs())
        .fold(0.0, f64::max)
}

#[test]
fn public_types_are_send_sync() {
    fn assert_send_sync<T: Send + Sync>() {}
    assert_send_sync::<LocalParams>();
    assert_send_sync::<LocalReport>();
    assert_send_sync::<LocalStop>();
}
