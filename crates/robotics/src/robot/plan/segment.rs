//! One motion's share of the plan cost ([`PlanProblem::segment`]): the obstacle term
//! integrated over its trajectory and its excess joint and tip path lengths, with their
//! gradients.

use super::*;

impl PlanProblem {
    /// One motion's integrated obstacle cost and excess path length; with `grad`, adds
    /// their gradients (scaled by `1/beta_obst`, `1/beta_control`, before the final `/4`)
    /// to the entries of the motion's decided ends and weights.
    pub(super) fn segment(
        &self,
        s: Segment,
        x: &[f64],
        ws: &mut FkWorkspace,
        ik_x: &mut [f64],
        ik_g: &mut [f64],
        grad: Option<&mut [f64]>,
    ) -> (f64, f64) {
        let n = self.ik.robot.dof();
        let kb = self.primitive.basis();
        let k = self.ik.task_dims();
        let (qa, qb) = (self.end(s.from, x), self.end(s.to, x));
        let w = &x[s.weights..s.weights + n * kb];
        let (lo, hi) = &self.limits;
        let tau = self
            .primitive
            .trajectory(qa, qb, w, lo, hi)
            .expect("lengths checked");
        let np = self.primitive.points();
        let [_, bo, _, bc] = self.betas;
        // Joint lengths count in units of theta_ref, tip lengths in units of l_ref.
        let [uq, up] = self.control_units;
        let want_grad = grad.is_some();
        // dC/dtau, points x joints.
        let mut dtau = vec![0.0; if want_grad { np * n } else { 0 }];
        // Obstacles along the motion: the IK obstacle term alone at each point.
        let dt = 1.0 / (np - 1) as f64;
        let mut obstacle = 0.0;
        if !self.ik.scene.shapes.is_empty() {
            for t in 0..np {
                ik_x[k..].copy_from_slice(&tau[t * n..(t + 1) * n]);
                let parts = self.along.eval(ik_x, ws, want_grad.then_some(&mut *ik_g));
                obstacle += parts.obstacle * dt;
                if want_grad {
                    for j in 0..n {
                        dtau[t * n + j] += ik_g[k + j] * dt / bo;
                    }
                }
            }
        }
        // Control: joint path and tip path lengths.
        let kin = self.ik.kinematics();
        let mut control = 0.0;
        let tips: Vec<[f64; 3]> = (0..np)
            .map(|t| kin.tip(&tau[t * n..(t + 1) * n]).p)
            .collect();
        // dC/d(tip position) of each point, from the tip path's length.
        let mut gtip = vec![[0.0f64; 3]; if want_grad { np } else { 0 }];
        let mut dq = vec![0.0; n];
        for t in 0..np - 1 {
            for j in 0..n {
                dq[j] = tau[(t + 1) * n + j] - tau[t * n + j];
            }
            let lq = dq.iter().map(|v| v * v).sum::<f64>().sqrt();
            let dp = sub3(tips[t + 1], tips[t]);
            let lp = norm3(dp);
            control += lq / uq + lp / up;
            if want_grad {
                if lq > 0.0 {
                    for j in 0..n {
                        let g = dq[j] / lq / (bc * uq);
                        dtau[(t + 1) * n + j] += g;
                        dtau[t * n + j] -= g;
                    }
                }
                if lp > 0.0 {
                    for i in 0..3 {
                        let u = dp[i] / lp / (bc * up);
                        gtip[t + 1][i] += u;
                        gtip[t][i] -= u;
                    }
                }
            }
        }
        // The excess over the straight lines (the authors' `d_control`, `d_ee`): a motion
        // that goes straight in joint space and whose tip goes straight costs nothing. The
        // ends of the trajectory are `qa` and `qb` exactly (the primitive's Jacobian there
        // is the identity on that end and zero otherwise), so the straight lines' gradients
        // enter at the first and last points and reach the decided ends through the chain.
        for j in 0..n {
            dq[j] = qb[j] - qa[j];
        }
        let sq = dq.iter().map(|v| v * v).sum::<f64>().sqrt();
        let dp = sub3(tips[np - 1], tips[0]);
        let sp = norm3(dp);
        control -= sq / uq + sp / up;
        let Some(g) = grad else {
            return (obstacle, control);
        };
        if sq > 0.0 {
            for j in 0..n {
                let u = dq[j] / sq / (bc * uq);
                dtau[(np - 1) * n + j] -= u;
                dtau[j] += u;
            }
        }
        if sp > 0.0 {
            for i in 0..3 {
                let u = dp[i] / sp / (bc * up);
                gtip[np - 1][i] -= u;
                gtip[0][i] += u;
            }
        }
        // The tip path's gradient, one forward-kinematics pass per point.
        let mut gq = vec![0.0; n];
        for (t, gt) in gtip.iter().enumerate() {
            if *gt == [0.0; 3] {
                continue;
            }
            gq.fill(0.0);
            kin.eval(&tau[t * n..(t + 1) * n], ws);
            let tip = ws.tip.expect("eval sets the tip").p;
            kin.add_point_gradient(&ws.frames, n, &tip, gt, &mut gq);
            for j in 0..n {
                dtau[t * n + j] += gq[j];
            }
        }
        // Chain dC/dtau through the primitive to (qa, qb, w).
        let cols = 2 + kb;
        for j in 0..n {
            let jac = self
                .primitive
                .joint_jacobian(qa[j], qb[j], &w[j * kb..(j + 1) * kb], lo[j], hi[j])
                .expect("lengths checked");
            for c in 0..cols {
                let v: f64 = (0..np).map(|t| jac[t * cols + c] * dtau[t * n + j]).sum();
                match c {
                    0 | 1 => {
                        if let End::Var(o) = if c == 0 { s.from } else { s.to } {
                            g[o + j] += v;
                        }
                    }
                    c => g[s.weights + j * kb + c - 2] += v,
                }
            }
        }
        (obstacle, control)
    }
}
