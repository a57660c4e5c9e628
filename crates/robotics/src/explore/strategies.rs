//! The baseline strategies of thesis 3.6.1.
//!
//! - [`SamplingStrategy`] (strategy 2): track GMM samples in turn at full speed, drawing the
//!   next sample when the current one is reached.
//! - [`PathStrategy::spiral`] (strategy 3): an Archimedean spiral around the start in 2-D and
//!   its cylindrical extension in 3-D (a stack of spirals, alternately outward and inward,
//!   climbing from the floor).
//! - [`PathStrategy::ellipsoidal_spirals`] (strategy 4): per GMM component, in order of
//!   decreasing weight, a spiral (2-D) or a nest of spherical spirals (3-D) in whitened
//!   coordinates out to [`DEFAULT_SPIRAL_STDS`] standard deviations, mapped through the
//!   component's Cholesky factor onto its covariance ellipsoid.
//!
//! Paths are lists of waypoints tracked at full speed; points more than half a pitch outside
//! the box are dropped (the straight chord between the remaining neighbours stays in the
//! convex box) and the others clamped onto it. When a path
//! ends it runs again backwards, so the strategies never stop. The turn spacing `pitch` is
//! tuned to the target radius `R`: every point of the swept region is within
//! `sqrt(d - 1) pitch / 2 = 0.9 R` of the path ([`coverage_pitch`]).

use super::{in_unit_box, Strategy};
use crate::gmm::Gmm;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use std::f64::consts::PI;

/// Standard deviations swept around each component by the ellipsoidal spirals (a 2-D target
/// drawn from its component falls within 2.5 std with probability `1 - exp(-3.125) = 96%`).
pub const DEFAULT_SPIRAL_STDS: f64 = 2.5;

/// Turn (and layer) spacing that keeps every swept point within `0.9 R` of the path in `d`
/// dimensions (`d = 2` or `3`): `0.9 * 2 R / sqrt(d - 1)`.
pub fn coverage_pitch(dim: usize, radius: f64) -> f64 {
    0.9 * 2.0 * radius / ((dim.max(2) - 1) as f64).sqrt()
}

/// Moves toward `wp` at `speed`, landing on it when it is within one step; returns whether it
/// will be reached by this step.
fn toward(state: &[f64], wp: &[f64], speed: f64, dt: f64, out: &mut [f64]) -> bool {
    let d2: f64 = state.iter().zip(wp).map(|(a, b)| (b - a) * (b - a)).sum();
    let dist = d2.sqrt();
    if dist <= speed * dt {
        for ((o, a), b) in out.iter_mut().zip(state).zip(wp) {
            *o = (b - a) / dt;
        }
        true
    } else {
        let s = speed / dist;
        for ((o, a), b) in out.iter_mut().zip(state).zip(wp) {
            *o = (b - a) * s;
        }
        false
    }
}

/// Strategy 2: track samples of the reference GMM in turn (samples outside the box are
/// redrawn, up to 1000 times, then clamped).
pub struct SamplingStrategy {
    gmm: Gmm,
    seed: u64,
    rng: ChaCha8Rng,
    waypoint: Vec<f64>,
    fresh: bool,
    speed: f64,
    dt: f64,
}

impl SamplingStrategy {
    /// Tracks samples of `gmm` at `speed` with step `dt`; `reset` restarts the sample stream,
    /// `restart` continues it with a new waypoint.
    pub fn new(gmm: Gmm, speed: f64, dt: f64, seed: u64) -> Self {
        let d = gmm.ndim();
        SamplingStrategy {
            gmm,
            seed,
            rng: ChaCha8Rng::seed_from_u64(seed),
            waypoint: vec![0.0; d],
            fresh: true,
            speed,
            dt,
        }
    }
    fn draw(&mut self) {
        for _ in 0..1000 {
            self.gmm.sample_into(&mut self.rng, &mut self.waypoint);
            if in_unit_box(&self.waypoint) {
                return;
            }
        }
        super::clamp_unit(&mut self.waypoint);
    }
}

impl Strategy for SamplingStrategy {
    fn reset(&mut self, _start: &[f64]) {
        self.rng = ChaCha8Rng::seed_from_u64(self.seed);
        self.fresh = true;
    }
    /// Draws a new sample from the continuing stream: the waypoint being tracked when the
    /// target was hit lies just past the target, and heading there again from the start would
    /// be a shortcut that no memoryless sampler has.
    fn restart(&mut self, _start: &[f64]) {
        self.fresh = true;
    }
    fn command(&mut self, state: &[f64], out: &mut [f64]) {
        if self.fresh {
            self.draw();
        }
        self.fresh = toward(state, &self.waypoint, self.speed, self.dt, out);
    }
}

/// A strategy that tracks a fixed list of waypoints, forwards then backwards, forever.
pub struct PathStrategy {
    dim: usize,
    points: Vec<f64>,
    cursor: usize,
    backwards: bool,
    reached: bool,
    speed: f64,
    dt: f64,
}

impl PathStrategy {
    /// A path through row-major `points` (`n x dim`, `n >= 1`), tracked at `speed`.
    ///
    /// # Panics
    /// If `points` is empty or not a multiple of `dim`.
    pub fn new(dim: usize, points: Vec<f64>, speed: f64, dt: f64) -> Self {
        assert!(dim > 0 && !points.is_empty() && points.len().is_multiple_of(dim));
        PathStrategy {
            dim,
            points,
            cursor: 0,
            backwards: false,
            reached: false,
            speed,
            dt,
        }
    }

    /// Strategy 3 around `start`: an Archimedean spiral (2-D) or a cylindrical stack of them
    /// (3-D, layers from `start`'s height upward) with turn spacing `pitch`, out to the
    /// farthest corner of the box. `None` for other dimensions.
    pub fn spiral(start: &[f64], pitch: f64, speed: f64, dt: f64) -> Option<Self> {
        let spacing = 0.5 * pitch;
        let c = [start[0], start[1]];
        // One turn past the farthest corner, so the corners are swept too.
        let rmax = corner_distance(c) + pitch;
        let ring = archimedean(pitch, rmax, spacing);
        let mut pts = Vec::new();
        match start.len() {
            2 => {
                for p in &ring {
                    pts.extend_from_slice(&[c[0] + p[0], c[1] + p[1]]);
                }
            }
            3 => {
                let mut z = start[2] + 0.5 * pitch;
                let mut layer = 0;
                while z <= 1.0 + 0.5 * pitch {
                    let zc = z.min(1.0);
                    let it: Box<dyn Iterator<Item = &[f64; 2]>> = if layer % 2 == 0 {
                        Box::new(ring.iter())
                    } else {
                        Box::new(ring.iter().rev())
                    };
                    for p in it {
                        pts.extend_from_slice(&[c[0] + p[0], c[1] + p[1], zc]);
                    }
                    z += pitch;
                    layer += 1;
                }
            }
            _ => return None,
        }
        Some(Self::new(
            start.len(),
            keep_in_box(pts, start.len(), 0.5 * pitch),
            speed,
            dt,
        ))
    }

    /// Strategy 4: ellipsoidal spirals around every component of `gmm` (2-D or 3-D), in order
    /// of decreasing weight, out to `stds` standard deviations; `pitch` is the spacing of
    /// turns and shells in the direction of the largest standard deviation. `None` for other
    /// dimensions.
    pub fn ellipsoidal_spirals(
        gmm: &Gmm,
        pitch: f64,
        stds: f64,
        speed: f64,
        dt: f64,
    ) -> Option<Self> {
        let d = gmm.ndim();
        if d != 2 && d != 3 {
            return None;
        }
        let mut order: Vec<usize> = (0..gmm.components().len()).collect();
        order.sort_by(|&a, &b| gmm.weights()[b].total_cmp(&gmm.weights()[a]));
        let mut pts = Vec::new();
        for k in order {
            let c = &gmm.components()[k];
            let sigma_max = largest_eigenvalue(&c.covariance(), d).sqrt();
            let pw = pitch / sigma_max;
            let local: Vec<f64> = if d == 2 {
                archimedean(pw, stds, 0.5 * pw)
                    .iter()
                    .flat_map(|p| *p)
                    .collect()
            } else {
                spherical_shells(pw, stds, 0.5 * pw)
            };
            for w in local.chunks_exact(d) {
                let start = pts.len();
                pts.extend_from_slice(w);
                c.map_standard(&mut pts[start..]);
            }
        }
        let pts = keep_in_box(pts, d, 0.5 * pitch);
        if pts.is_empty() {
            return None;
        }
        Some(Self::new(d, pts, speed, dt))
    }

    /// The waypoints, row-major.
    pub fn points(&self) -> &[f64] {
        &self.points
    }

    fn advance(&mut self) {
        let n = self.points.len() / self.dim;
        if n == 1 {
            return;
        }
        if self.backwards {
            if self.cursor == 0 {
                self.backwards = false;
                self.cursor = 1;
            } else {
                self.cursor -= 1;
            }
        } else if self.cursor + 1 == n {
            self.backwards = true;
            self.cursor -= 1;
        } else {
            self.cursor += 1;
        }
    }
}

/// `restart` is `reset`: the path is followed again from its beginning (a sweep has no
/// memory of where the target was, and its place along the path is next to the last target).
impl Strategy for PathStrategy {
    fn reset(&mut self, _start: &[f64]) {
        self.cursor = 0;
        self.backwards = false;
        self.reached = false;
    }
    fn command(&mut self, state: &[f64], out: &mut [f64]) {
        if self.reached {
            self.advance();
        }
        let d = self.dim;
        let wp = &self.points[self.cursor * d..(self.cursor + 1) * d];
        self.reached = toward(state, wp, self.speed, self.dt, out);
    }
}

fn corner_distance(c: [f64; 2]) -> f64 {
    let dx = c[0].max(1.0 - c[0]);
    let dy = c[1].max(1.0 - c[1]);
    dx.hypot(dy)
}

/// Points of `r = pitch theta / (2 pi)` from the centre out to `rmax`, about `spacing` apart.
fn archimedean(pitch: f64, rmax: f64, spacing: f64) -> Vec<[f64; 2]> {
    let a = pitch / (2.0 * PI);
    let mut out = vec![[0.0, 0.0]];
    let mut theta: f64 = 0.0;
    loop {
        let r = a * theta;
        // Arc length ds = sqrt(r^2 + a^2) d theta.
        theta += spacing / (r * r + a * a).sqrt();
        let r = a * theta;
        if r > rmax {
            break;
        }
        out.push([r * theta.cos(), r * theta.sin()]);
    }
    out
}

/// Nested spherical spirals (shells `pitch` apart out to `rmax`, each swept pole to pole with
/// turns `pitch` apart, alternating direction), flattened `n x 3`.
fn spherical_shells(pitch: f64, rmax: f64, spacing: f64) -> Vec<f64> {
    let mut out = vec![0.0, 0.0, 0.0];
    let mut rho = 0.5 * pitch;
    let mut shell = 0;
    while rho <= rmax {
        let turns = (PI * rho / pitch).ceil().max(1.0);
        let mut phi: f64 = 0.0;
        let mut pts = Vec::new();
        while phi <= PI {
            let theta = 2.0 * turns * phi;
            pts.push([
                rho * phi.sin() * theta.cos(),
                rho * phi.sin() * theta.sin(),
                rho * phi.cos(),
            ]);
            // ds^2 = rho^2 (1 + 4 turns^2 sin^2 phi) dphi^2.
            phi += spacing / (rho * (1.0 + 4.0 * turns * turns * phi.sin().powi(2)).sqrt());
        }
        if shell % 2 == 1 {
            pts.reverse();
        }
        out.extend(pts.iter().flatten());
        rho += pitch;
        shell += 1;
    }
    out
}

/// Drops the points farther than `slack` outside the box and clamps the others onto it (so
/// that turns grazing an edge or a corner still sweep it).
fn keep_in_box(pts: Vec<f64>, d: usize, slack: f64) -> Vec<f64> {
    pts.chunks_exact(d)
        .filter(|p| p.iter().all(|v| (-slack..=1.0 + slack).contains(v)))
        .flatten()
        .map(|v| v.clamp(0.0, 1.0))
        .collect()
}

/// Largest eigenvalue of a small symmetric positive definite matrix by power iteration (the
/// Rayleigh quotient converges quadratically; 100 iterations from the all-ones vector are
/// plenty for the spacing of a spiral). Never below the largest diagonal entry, which is a
/// lower bound, in case the start vector is orthogonal to the top eigenvector.
fn largest_eigenvalue(a: &[f64], d: usize) -> f64 {
    let max_diag = (0..d).map(|i| a[i * d + i]).fold(0.0, f64::max);
    power_iteration(a, d).max(max_diag)
}

fn power_iteration(a: &[f64], d: usize) -> f64 {
    let mut v = vec![1.0 / (d as f64).sqrt(); d];
    let mut lambda = 0.0;
    for _ in 0..100 {
        let w: Vec<f64> = (0..d)
            .map(|i| (0..d).map(|j| a[i * d + j] * v[j]).sum())
            .collect();
        let n = w.iter().map(|x| x * x).sum::<f64>().sqrt();
        if n == 0.0 {
            return 0.0;
        }
        lambda = w.iter().zip(&v).map(|(x, y)| x * y).sum();
        v = w.iter().map(|x| x / n).collect();
    }
    lambda
}
