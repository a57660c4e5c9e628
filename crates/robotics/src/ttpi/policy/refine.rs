//! Refinement of the continuous actions between grid nodes ([`Policy::refine_action`]).
//!
//! With every other action coordinate fixed, `A(s, a)` along a continuous action axis `k` is
//! the model's cubic interpolant of its `n_k` node values `c_j = l_k G_k[j] r_k`, where `l_k`
//! is the state's left vector `q(s)` contracted with the stencils of the action coordinates
//! before `k`, and `r_k` the contraction of those after `k` with the all-ones end. One
//! `O(n_k r^2)` contraction gives the node values; the interpolant is then maximized by
//! golden-section search over the two cells around the current coordinate (scalar work:
//! stencils of 4 weights). A coordinate moves only where the interpolant is higher than at
//! its current value, so the refined action is never worse than the grid action by the
//! model's own evaluation. Two passes over the continuous action axes.

use super::kernels::{dot, stencil_into};
use super::{Policy, PolicyWorkspace};
use tensortrain::domain::axis_stencil;
use tensortrain::ttgo::local::golden_section;
use tensortrain::Interp;

/// Golden-section steps per axis and pass (the bracket, two cells wide, shrinks by
/// `0.618^GOLDEN_STEPS`, about `1e-7` of a cell).
const GOLDEN_STEPS: usize = 36;
/// Coordinate-ascent passes over the continuous action axes.
const PASSES: usize = 2;

impl Policy {
    /// Refine the continuous coordinates of `action` (as [`Policy::act_with`] wrote it: a grid
    /// action) between nodes to a local maximum of the model's interpolant of `A(s, .)`; the
    /// discrete coordinates stay. Returns `A(s, action)` at the refined action, which is at
    /// least its value at the given one. Allocates nothing.
    ///
    /// # Panics
    /// As [`Policy::act_with`]; also if a continuous action coordinate is outside its axis.
    pub fn refine_action(
        &self,
        state: &[f64],
        ws: &mut PolicyWorkspace,
        action: &mut [f64],
    ) -> f64 {
        assert!(state.len() == self.ds && action.len() == self.action_dim());
        let dom = self.model.domain();
        let da = self.action_dim();
        // q(s) into ws.phi[..r_ds].
        self.left_vectors_dispatch(state, ws);
        for _ in 0..PASSES {
            for k in 0..da {
                let axis = dom.axis(self.ds + k);
                if axis.is_discrete() {
                    continue;
                }
                let nodes = dom.nodes(self.ds + k);
                let n = nodes.len();
                if n < 2 {
                    continue;
                }
                self.node_values(action, k, ws);
                let c = &ws.cn[..n];
                let f = |x: f64| -> f64 {
                    axis_stencil(axis, nodes, x, Interp::Cubic)
                        .pairs()
                        .map(|(j, w)| w * c[j])
                        .sum()
                };
                let x0 = action[k];
                let i = nodes.partition_point(|&v| v < x0).min(n - 1);
                let (lo, hi) = (nodes[i.saturating_sub(1)], nodes[(i + 1).min(n - 1)]);
                let (xb, neg) = golden_section(|x| -f(x), lo, hi, GOLDEN_STEPS);
                let fb = -neg;
                if fb > f(x0) {
                    action[k] = xb;
                }
            }
        }
        self.action_value(action, ws)
    }

    /// `ws.cn[j] = l_k G_k[j] r_k` for the nodes `j` of action axis `k`, the other action
    /// coordinates at `action`; needs `q(s)` in `ws.phi`.
    fn node_values(&self, action: &[f64], k: usize, ws: &mut PolicyWorkspace) {
        let dom = self.model.domain();
        let (ds, d) = (self.ds, self.ranks.len() - 1);
        // Left: q(s) through the action axes before k.
        let r = self.ranks[ds];
        ws.rl[..r].copy_from_slice(&ws.phi[..r]);
        for m in ds..ds + k {
            self.left_step(m, action[m - ds], ws);
        }
        // Right: the all-ones end through the action axes after k.
        ws.rr[0] = 1.0;
        for m in (ds + k + 1..d).rev() {
            let (r0, r1) = (self.ranks[m], self.ranks[m + 1]);
            let st = axis_stencil(dom.axis(m), dom.nodes(m), action[m - ds], Interp::Cubic);
            let out = &mut ws.rt[..r0];
            out.fill(0.0);
            for (i, wi) in st.pairs() {
                let block = &self.cores_t[m][i * r0 * r1..(i + 1) * r0 * r1];
                for (o, row) in out.iter_mut().zip(block.chunks_exact(r1)) {
                    *o += wi * dot(row, &ws.rr[..r1]);
                }
            }
            std::mem::swap(&mut ws.rr, &mut ws.rt);
        }
        // Node values.
        let m = ds + k;
        let (r0, r1) = (self.ranks[m], self.ranks[m + 1]);
        for j in 0..self.modes[m] {
            let block = &self.cores_t[m][j * r0 * r1..(j + 1) * r0 * r1];
            ws.cn[j] = block
                .chunks_exact(r1)
                .zip(&ws.rl[..r0])
                .map(|(row, &l)| l * dot(row, &ws.rr[..r1]))
                .sum();
        }
    }

    /// `A(s, action)` by the model's interpolation; needs `q(s)` in `ws.phi`.
    fn action_value(&self, action: &[f64], ws: &mut PolicyWorkspace) -> f64 {
        let ds = self.ds;
        let r = self.ranks[ds];
        ws.rl[..r].copy_from_slice(&ws.phi[..r]);
        for (k, &x) in action.iter().enumerate() {
            self.left_step(ds + k, x, ws);
        }
        ws.rl[0]
    }

    /// `ws.rl <- ws.rl G_m(x)`: the left vector through axis `m` at coordinate `x` (cubic
    /// stencil); `ws.rt` is scratch.
    fn left_step(&self, m: usize, x: f64, ws: &mut PolicyWorkspace) {
        let dom = self.model.domain();
        let (r0, r1) = (self.ranks[m], self.ranks[m + 1]);
        let st = axis_stencil(dom.axis(m), dom.nodes(m), x, Interp::Cubic);
        stencil_into(
            &self.cores_t[m],
            r0,
            r1,
            &st,
            &ws.rl[..r0],
            &mut ws.rt[..r1],
        );
        std::mem::swap(&mut ws.rl, &mut ws.rt);
    }
}
