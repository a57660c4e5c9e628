//! The beam over the axes (Algorithm 5, inner loop over `m`), on a [`PreparedTt`].

use super::prepared::PreparedTt;
use super::{SearchParams, SearchWorkspace};
use crate::linalg::clear_avx_upper;
use crate::memory;
use faer::linalg::matmul::matmul;
use faer::{Accum, MatMut, MatRef, Par};
use std::cmp::Ordering;

/// Parents expanded by the first matrix product; each further block doubles. Small blocks
/// let pruning stop early on concentrated distributions, large ones run the product nearer
/// the machine's peak on diffuse ones (measured on `d = 7, n = 50, r = 60`, beam 100: fixed
/// blocks of 16, 32, 100 took 6.7, 5.9, 5.1 ms of CPU).
pub(crate) const CHUNK: usize = 32;

/// A ranked child: priority `q pi` and its expansion ordinal `parent_rank * n + i`. Ordinals
/// grow in the order children are generated, so ties are broken by generation order.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Entry {
    pri: f64,
    ord: u64,
}

impl PartialEq for Entry {
    fn eq(&self, o: &Self) -> bool {
        self.cmp(o) == Ordering::Equal
    }
}
impl Eq for Entry {}
impl PartialOrd for Entry {
    fn partial_cmp(&self, o: &Self) -> Option<Ordering> {
        Some(self.cmp(o))
    }
}
impl Ord for Entry {
    /// `Greater` means *worse*, so a max-heap keeps its worst entry on top.
    fn cmp(&self, o: &Self) -> Ordering {
        o.pri.total_cmp(&self.pri).then(self.ord.cmp(&o.ord))
    }
}

/// Bytes of the beam's buffers over axes `start..` of a TT with these modes and ranks: at
/// each axis `k` the row vectors and masses of all children of the beam, `b n_k (r_{k+1} +
/// 1)` numbers, with `b` at most `beam` and at most the number of prefixes so far.
pub(crate) fn workspace_bytes(
    modes: &[usize],
    ranks: &[usize],
    start: usize,
    beam: usize,
) -> usize {
    let mut b = 1usize;
    let mut most = 0usize;
    for k in start..modes.len() {
        let n = modes[k];
        most = most.max(memory::bytes(&[b, n, ranks[k + 1].saturating_add(1), 8]));
        b = b.saturating_mul(n).min(beam);
    }
    most
}

/// Run the beam over axes `start..d` from the left state `left` (length `r_start`). On return
/// `ws.fin_idx` holds the final beam's multi-indices of the free axes (row-major, `d - start`
/// per row) and `ws.fin_val` their values in the stored cores' scale, best priority first.
pub(crate) fn run(
    p: &PreparedTt,
    start: usize,
    left: &[f64],
    params: &SearchParams,
    ws: &mut SearchWorkspace,
) {
    let tt = p.tt();
    let d = tt.ndim();
    let nbeam = params.beam;
    ws.phi.clear();
    ws.phi.extend_from_slice(left);
    ws.phi_mass.clear();
    ws.phi_mass.push(left.iter().map(|x| x * x).sum());
    ws.back.clear();
    ws.back_len.clear();
    ws.expanded = 0;
    ws.parents = 0;
    let mut b = 1usize; // beam size
    for k in start..d {
        let c = tt.core(k);
        let (r0, n, r1) = (c.r0, c.n, c.r1);
        let continuous = params.is_continuous(k - start);
        let eps = params.peak_epsilon;
        // Right orthogonality makes a child's mass at most its parent's, up to the rounding
        // of the children's squared norms and of the orthogonalization itself.
        let slack = 1.0 + 16.0 * f64::EPSILON * (r0 * n * r1) as f64;

        // Parents by decreasing mass (ties: beam position), copied contiguously.
        ws.order.clear();
        ws.order.extend(0..b as u32);
        let mass = &ws.phi_mass;
        ws.order.sort_unstable_by(|&x, &y| {
            mass[y as usize]
                .total_cmp(&mass[x as usize])
                .then(x.cmp(&y))
        });
        ws.phi_sorted.clear();
        for &q in &ws.order {
            ws.phi_sorted
                .extend_from_slice(&ws.phi[q as usize * r0..(q as usize + 1) * r0]);
        }
        ws.sorted_mass.clear();
        ws.sorted_mass
            .extend(ws.order.iter().map(|&q| mass[q as usize]));
        ws.y.resize(b * n * r1, 0.0);
        ws.cmass.resize(b * n, 0.0);
        ws.heap.clear();

        ws.parents += b;
        let mut done = 0usize;
        ws.chunks.clear();
        'chunks: while done < b {
            let cc = (CHUNK << ws.chunks.len().min(16)).min(b - done);
            ws.chunks.push((done, cc));
            if ws.heap.len() == nbeam {
                let worst = ws.heap.peek().map_or(f64::NEG_INFINITY, |e| e.pri);
                if ws.sorted_mass[done] * slack <= worst {
                    break;
                }
            }
            let y = &mut ws.y[done * n * r1..(done + cc) * n * r1];
            matmul(
                MatMut::from_column_major_slice_mut(y, cc, n * r1),
                Accum::Replace,
                MatRef::from_row_major_slice(&ws.phi_sorted[done * r0..(done + cc) * r0], cc, r0),
                c.right(),
                1.0,
                Par::Seq,
            );
            clear_avx_upper();
            // Children masses, (cc x n) column-major: sum over b of the squared entries.
            let cm = &mut ws.cmass[..cc * n];
            cm.fill(0.0);
            for blk in y.chunks_exact(cc * n) {
                for (m, v) in cm.iter_mut().zip(blk) {
                    *m += v * v;
                }
            }
            for l in 0..cc {
                if ws.heap.len() == nbeam {
                    let worst = ws.heap.peek().map_or(f64::NEG_INFINITY, |e| e.pri);
                    if ws.sorted_mass[done + l] * slack <= worst {
                        break 'chunks;
                    }
                }
                ws.expanded += 1;
                let base = ((done + l) * n) as u64;
                let m = |i: usize| cm[l + cc * i];
                for i in 0..n {
                    let mi = m(i);
                    let peak =
                        !continuous || ((i == 0 || mi > m(i - 1)) && (i + 1 == n || mi > m(i + 1)));
                    let pri = if peak { mi } else { eps * mi };
                    let e = Entry {
                        pri,
                        ord: base + i as u64,
                    };
                    if ws.heap.len() < nbeam {
                        ws.heap.push(e);
                    } else if let Some(mut top) = ws.heap.peek_mut() {
                        // Later ordinals lose ties, so only a strictly larger priority enters.
                        if pri > top.pri {
                            *top = e;
                        }
                    }
                }
            }
            done += cc;
        }

        // Select, best first, and gather the children's row vectors.
        ws.sel.clear();
        ws.sel.extend(ws.heap.drain());
        ws.sel.sort_unstable();
        let nb = ws.sel.len();
        ws.phi_next.clear();
        ws.phi_mass.clear();
        let level = ws.back.len();
        ws.back.resize(level + 2 * nb, 0);
        for (j, e) in ws.sel.iter().enumerate() {
            let pr = (e.ord / n as u64) as usize;
            let i = (e.ord % n as u64) as usize;
            let &(cstart, cc) = ws
                .chunks
                .iter()
                .rev()
                .find(|c| c.0 <= pr)
                .expect("a selected child comes from an expanded block");
            let l = pr - cstart;
            let y = &ws.y[cstart * n * r1..];
            let mut s = 0.0;
            for bb in 0..r1 {
                let v = y[l + cc * (i + n * bb)];
                s += v * v;
                ws.phi_next.push(v);
            }
            ws.phi_mass.push(s);
            ws.back[level + 2 * j] = ws.order[pr];
            ws.back[level + 2 * j + 1] = i as u32;
        }
        std::mem::swap(&mut ws.phi, &mut ws.phi_next);
        ws.back_len.push(nb);
        b = nb;
    }

    // Backtrack the multi-indices of the free axes.
    let dfree = d - start;
    ws.fin_idx.clear();
    ws.fin_idx.resize(b * dfree, 0);
    ws.fin_val.clear();
    ws.fin_val.extend_from_slice(&ws.phi[..b]);
    let mut offs = Vec::with_capacity(dfree);
    let mut acc = 0;
    for &len in &ws.back_len[ws.back_len.len() - dfree..] {
        offs.push(acc);
        acc += 2 * len;
    }
    for j in 0..b {
        let mut pos = j;
        for lev in (0..dfree).rev() {
            let at = offs[lev] + 2 * pos;
            ws.fin_idx[j * dfree + lev] = ws.back[at + 1] as usize;
            pos = ws.back[at] as usize;
        }
    }
}
