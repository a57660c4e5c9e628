//! Nested index sets and the batches of multi-indices built from them.
//!
//! `left[k]` (`k = 0..=d`) holds the row pivots `I_k`: prefixes `(i_0, .., i_{k-1})`;
//! `right[k]` holds the column pivots `J_k`: suffixes `(i_k, .., i_{d-1})`. `I_0` and `J_d`
//! hold one empty multi-index. A left-to-right sweep rebuilds `I_{k+1}` as rows of
//! `I_k x [n_k]` (nested), a right-to-left sweep rebuilds `J_k` inside `[n_k] x J_{k+1}`.

/// Row and column pivots of all bonds.
#[derive(Clone, Debug, PartialEq, Eq)]
pub(crate) struct IndexSets {
    pub left: Vec<Vec<Vec<usize>>>,
    pub right: Vec<Vec<Vec<usize>>>,
}

impl IndexSets {
    /// Prefixes and suffixes of the given pivots, duplicates dropped (first one kept).
    pub fn from_pivots(d: usize, pivots: &[Vec<usize>]) -> Self {
        let mut s = IndexSets {
            left: (0..=d).map(|_| Vec::new()).collect(),
            right: (0..=d).map(|_| Vec::new()).collect(),
        };
        s.left[0].push(Vec::new());
        s.right[d].push(Vec::new());
        for p in pivots {
            s.add_pivot(p);
        }
        s
    }

    /// Add the prefixes and suffixes of `p` where absent; returns whether anything was added.
    pub fn add_pivot(&mut self, p: &[usize]) -> bool {
        let d = p.len();
        let mut added = false;
        for k in 1..d {
            if !self.left[k].iter().any(|r| r[..] == p[..k]) {
                self.left[k].push(p[..k].to_vec());
                added = true;
            }
            if !self.right[k].iter().any(|r| r[..] == p[k..]) {
                self.right[k].push(p[k..].to_vec());
                added = true;
            }
        }
        added
    }
}

/// Which column-major unfolding a [`batch`] of multi-indices `(prefix, i, suffix)` fills.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Unfolding {
    /// `(prefix[a], i, suffix[c])` in the order `a + R (i + n c)` (`R` prefixes): the
    /// `(R n) x C` matrix whose rows are `prefixes x [n]`.
    Left,
    /// `(prefix[c], i, suffix[b])` in the order `i + n (b + S c)` (`S` suffixes): the
    /// `(n S) x C` matrix whose rows are `[n] x suffixes`, i.e. one [`Unfolding::Left`]
    /// block per prefix.
    Right,
}

/// Every multi-index `(prefix, i, suffix)`, `i < n`, of total length `d`, in the order of
/// `unfolding`.
pub(crate) fn batch(
    prefixes: &[Vec<usize>],
    n: usize,
    suffixes: &[Vec<usize>],
    d: usize,
    unfolding: Unfolding,
) -> Vec<usize> {
    let mut out = Vec::with_capacity(prefixes.len() * n * suffixes.len() * d);
    match unfolding {
        Unfolding::Left => extend_left_unfolding(&mut out, prefixes, n, suffixes),
        Unfolding::Right => {
            for p in prefixes {
                extend_left_unfolding(&mut out, std::slice::from_ref(p), n, suffixes);
            }
        }
    }
    out
}

/// Appends the multi-indices of [`Unfolding::Left`] to `out`.
fn extend_left_unfolding(
    out: &mut Vec<usize>,
    prefixes: &[Vec<usize>],
    n: usize,
    suffixes: &[Vec<usize>],
) {
    for s in suffixes {
        for i in 0..n {
            for p in prefixes {
                out.extend_from_slice(p);
                out.push(i);
                out.extend_from_slice(s);
            }
        }
    }
}

/// `[n] x suffixes` in the order `j + n b`.
pub(crate) fn extend_left(n: usize, suffixes: &[Vec<usize>]) -> Vec<Vec<usize>> {
    let mut out = Vec::with_capacity(n * suffixes.len());
    for s in suffixes {
        for j in 0..n {
            let mut v = Vec::with_capacity(s.len() + 1);
            v.push(j);
            v.extend_from_slice(s);
            out.push(v);
        }
    }
    out
}

/// `prefixes x [n]` in the order `a + R i`.
pub(crate) fn extend_right(prefixes: &[Vec<usize>], n: usize) -> Vec<Vec<usize>> {
    let mut out = Vec::with_capacity(n * prefixes.len());
    for i in 0..n {
        for p in prefixes {
            let mut v = p.clone();
            v.push(i);
            out.push(v);
        }
    }
    out
}
