//! Counting, caching, budgeting and finiteness checking around a [`TensorFn`].
//!
//! [`Cached`] keeps every value it has computed in a hash map keyed by the multi-index
//! (packed into 1, 2, 4 or 8 bytes per axis, whichever fits the largest mode; stored inline
//! in the table up to [`INLINE_KEY`] bytes, so a cache of short keys makes no allocation per
//! value; hashed with an Fx-style multiply-rotate hasher). A batch request is split into
//! hits, served from the map, and the *distinct* new multi-indices, which go to the user's
//! function in one [`TensorFn::eval_idx`] call. `evals` counts those distinct new indices,
//! `cache_hits` the requests served from the map (repeats inside one batch included). New
//! values enter the map in the order they were requested, never in the bucket order of
//! another map with the same unseeded hasher, which fills a smaller table in long runs.
//!
//! # Memory
//!
//! The map grows with the evaluations. With a byte budget ([`Cached::with_memory_budget`])
//! the cache keeps two generations: new values go to the young map; when the young map's
//! estimated size ([`Cached::memory_bytes`]: table slots plus key allocations) passes half
//! the budget, the old generation is dropped and the young one becomes old. A hit in the old
//! generation is copied back to the young one, so values in use survive. The result is an
//! approximate least-recently-used cache that never holds more than about the budget; a value
//! evicted and requested again is computed again, and counted again in `evals` (it is a real
//! call of the user's function). Eviction depends only on the sequence of requests, so it is
//! as deterministic as the algorithm that uses the cache.

use super::TensorFn;
use crate::error::{Error, Result};
use std::borrow::Borrow;
use std::collections::HashMap;
use std::hash::{BuildHasherDefault, Hash, Hasher};

/// Evaluation statistics.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct EvalStats {
    /// Distinct multi-indices sent to the user's function.
    pub evals: usize,
    /// Requests served from the cache.
    pub cache_hits: usize,
    /// Times the old generation of the cache was dropped to stay within its memory budget.
    pub evictions: usize,
}

/// A multiply-rotate hasher in the style of Firefox/rustc's FxHash: a few cycles per word,
/// fine for keys that are not adversarial (multi-indices chosen by the algorithm).
#[derive(Clone, Copy, Default)]
pub(crate) struct FxHasher {
    hash: u64,
}

const FX_MUL: u64 = 0x517c_c1b7_2722_0a95;

impl FxHasher {
    #[inline]
    fn add(&mut self, w: u64) {
        self.hash = (self.hash.rotate_left(5) ^ w).wrapping_mul(FX_MUL);
    }
}

impl Hasher for FxHasher {
    #[inline]
    fn write(&mut self, bytes: &[u8]) {
        let mut chunks = bytes.chunks_exact(8);
        for c in &mut chunks {
            self.add(u64::from_le_bytes(c.try_into().expect("8-byte chunk")));
        }
        let rest = chunks.remainder();
        if !rest.is_empty() {
            let mut buf = [0u8; 8];
            buf[..rest.len()].copy_from_slice(rest);
            self.add(u64::from_le_bytes(buf));
        }
    }
    #[inline]
    fn write_usize(&mut self, i: usize) {
        self.add(i as u64);
    }
    #[inline]
    fn finish(&self) -> u64 {
        // The multiply leaves the low bits weakest; the table indexes by low bits.
        self.hash ^ (self.hash >> 29)
    }
}

type FxBuild = BuildHasherDefault<FxHasher>;

/// Longest packed multi-index stored inline in the table (30 axes of up to 256 nodes, 15 of
/// up to 65536, 7 of more). A key of its own allocation costs a heap block per cached value:
/// at ten million values the allocator's bookkeeping (allocating them, and freeing them when
/// the cache is dropped) took longer than the cross itself.
const INLINE_KEY: usize = 30;

/// A packed multi-index, inline up to [`INLINE_KEY`] bytes. It hashes and compares as its
/// bytes, so the maps can be searched with a `&[u8]`.
#[derive(Clone)]
enum Key {
    Inline { len: u8, bytes: [u8; INLINE_KEY] },
    Boxed(Box<[u8]>),
}

impl Key {
    fn new(s: &[u8]) -> Self {
        if s.len() <= INLINE_KEY {
            let mut bytes = [0u8; INLINE_KEY];
            bytes[..s.len()].copy_from_slice(s);
            Key::Inline {
                len: s.len() as u8,
                bytes,
            }
        } else {
            Key::Boxed(s.into())
        }
    }

    fn as_slice(&self) -> &[u8] {
        match self {
            Key::Inline { len, bytes } => &bytes[..*len as usize],
            Key::Boxed(b) => b,
        }
    }
}

impl Borrow<[u8]> for Key {
    fn borrow(&self) -> &[u8] {
        self.as_slice()
    }
}

impl PartialEq for Key {
    fn eq(&self, other: &Self) -> bool {
        self.as_slice() == other.as_slice()
    }
}

impl Eq for Key {}

impl Hash for Key {
    fn hash<H: Hasher>(&self, state: &mut H) {
        // As `[u8]` hashes, which `Borrow<[u8]>` requires.
        self.as_slice().hash(state);
    }
}

/// A caching, counting, budgeted wrapper around a [`TensorFn`].
///
/// # Examples
/// ```
/// use tensortrain::func::{Cached, IdxFn};
/// let f = IdxFn::new(vec![4, 4], |i: &[usize]| (i[0] + i[1]) as f64);
/// let mut c = Cached::new(&f);
/// let mut out = [0.0; 3];
/// assert!(c.eval(&[1, 2, 1, 2, 3, 3], &mut out).unwrap());
/// assert_eq!(out, [3.0, 3.0, 6.0]);
/// assert_eq!((c.stats().evals, c.stats().cache_hits), (2, 1));
/// ```
pub struct Cached<'a, F: ?Sized> {
    f: &'a F,
    ndim: usize,
    width: usize,
    /// The young generation (every new value goes here).
    map: HashMap<Key, f64, FxBuild>,
    /// The old generation (empty until the first eviction).
    old: HashMap<Key, f64, FxBuild>,
    stats: EvalStats,
    max_evals: usize,
    /// Byte budget of both generations together (`usize::MAX`: none).
    max_bytes: usize,
    key: Vec<u8>,
}

/// Bytes of the heap allocation of a key of `len` bytes: none inline, otherwise as a typical
/// allocator rounds it (16-byte granules with an 8-byte header, 32 bytes at least).
fn key_alloc_bytes(len: usize) -> usize {
    if len <= INLINE_KEY {
        0
    } else {
        ((len + 8).div_ceil(16) * 16).max(32)
    }
}

/// Bytes of the table of a map with this capacity: one slot (boxed key and value) and one
/// control byte per bucket; the bucket count is the capacity rounded up as hashbrown does
/// (7/8 load, power of two).
fn table_bytes(capacity: usize) -> usize {
    if capacity == 0 {
        return 0;
    }
    let buckets = (capacity * 8 / 7).next_power_of_two();
    buckets * (std::mem::size_of::<(Key, f64)>() + 1)
}

impl<'a, F: TensorFn + ?Sized> Cached<'a, F> {
    /// Wrap `f` with no evaluation budget.
    pub fn new(f: &'a F) -> Self {
        Self::with_budget(f, usize::MAX)
    }

    /// Wrap `f`; at most `max_evals` distinct indices will ever be sent to it.
    pub fn with_budget(f: &'a F, max_evals: usize) -> Self {
        let nmax = f.modes().iter().copied().max().unwrap_or(1);
        let width = if nmax <= 1 << 8 {
            1
        } else if nmax <= 1 << 16 {
            2
        } else if nmax as u64 <= 1 << 32 {
            4
        } else {
            8
        };
        Cached {
            f,
            ndim: f.modes().len(),
            width,
            map: HashMap::default(),
            old: HashMap::default(),
            stats: EvalStats::default(),
            max_evals,
            max_bytes: usize::MAX,
            key: Vec::new(),
        }
    }

    /// Keep the cache within about `bytes` (see the module docs on eviction).
    #[must_use]
    pub fn with_memory_budget(mut self, bytes: usize) -> Self {
        self.max_bytes = bytes;
        self
    }

    /// Estimated bytes held by the cache (tables and keys of both generations).
    pub fn memory_bytes(&self) -> usize {
        let key = key_alloc_bytes(self.ndim * self.width);
        table_bytes(self.map.capacity())
            + table_bytes(self.old.capacity())
            + (self.map.len() + self.old.len()) * key
    }

    /// Estimated bytes per cached value (slot, control byte and key allocation), for budgets.
    pub fn bytes_per_entry(&self) -> usize {
        2 * (std::mem::size_of::<(Key, f64)>() + 1) + key_alloc_bytes(self.ndim * self.width)
    }

    /// Drop the old generation when the young one has used its half of the budget.
    fn maybe_evict(&mut self) {
        if self.max_bytes == usize::MAX {
            return;
        }
        let key = key_alloc_bytes(self.ndim * self.width);
        let young = table_bytes(self.map.capacity()) + self.map.len() * key;
        if young > self.max_bytes / 2 {
            self.old = std::mem::take(&mut self.map);
            self.stats.evictions += 1;
        }
    }

    /// The wrapped function.
    pub fn inner(&self) -> &'a F {
        self.f
    }

    /// Counters so far.
    pub fn stats(&self) -> EvalStats {
        self.stats
    }

    /// Distinct evaluations still allowed.
    pub fn remaining(&self) -> usize {
        self.max_evals - self.stats.evals
    }

    /// Number of distinct indices in `idx` (row-major, `len x d`) not yet in the cache.
    pub fn count_new(&mut self, idx: &[usize]) -> usize {
        let mut seen: HashMap<Key, (), FxBuild> = HashMap::default();
        let mut key = std::mem::take(&mut self.key);
        let mut n = 0;
        for row in idx.chunks_exact(self.ndim.max(1)) {
            self.pack(row, &mut key);
            if !self.map.contains_key(key.as_slice())
                && !self.old.contains_key(key.as_slice())
                && seen.insert(Key::new(&key), ()).is_none()
            {
                n += 1;
            }
        }
        self.key = key;
        n
    }

    fn pack(&self, row: &[usize], key: &mut Vec<u8>) {
        key.clear();
        for &i in row {
            key.extend_from_slice(&(i as u64).to_le_bytes()[..self.width]);
        }
    }

    /// Values at a row-major batch of multi-indices (`idx.len() == out.len() * d`).
    ///
    /// Returns `Ok(true)` when `out` is filled. Returns `Ok(false)`, having evaluated and
    /// counted nothing and leaving `out` unspecified, when the batch's distinct new indices
    /// would exceed the remaining budget: the caller stops before it.
    ///
    /// # Errors
    /// [`Error::Shape`] on a bad batch; [`Error::NonFinite`] naming the first multi-index
    /// (and its point) where the function returned NaN or an infinity (none of that batch is
    /// cached then); whatever the user's function reports.
    pub fn eval(&mut self, idx: &[usize], out: &mut [f64]) -> Result<bool> {
        let d = self.ndim;
        super::check_batch(idx.len(), out.len(), d)?;
        // Every row's key, packed once into one buffer: the lookups below borrow from it, and
        // only the keys of new values are copied into allocations of their own.
        let kw = d * self.width;
        let mut keys = std::mem::take(&mut self.key);
        keys.clear();
        keys.reserve(out.len() * kw);
        for row in idx.chunks_exact(d.max(1)).take(out.len()) {
            for &i in row {
                keys.extend_from_slice(&(i as u64).to_le_bytes()[..self.width]);
            }
        }
        let key_of = |t: usize| &keys[t * kw..(t + 1) * kw];
        // Rows to compute, by first occurrence; `slot[t]` says where row t's value comes from.
        let mut new_rows: Vec<usize> = Vec::new();
        // Sized for the whole batch up front: growing it by doubling rehashed every key
        // several times per batch (a tenth of a 30-D cross's time).
        let mut pending: HashMap<&[u8], usize, FxBuild> =
            HashMap::with_capacity_and_hasher(out.len(), FxBuild::default());
        let mut slot: Vec<usize> = vec![usize::MAX; out.len()];
        let mut hits = 0usize;
        for (t, o) in out.iter_mut().enumerate() {
            let key = key_of(t);
            if let Some(&v) = self.map.get(key) {
                *o = v;
                hits += 1;
            } else if let Some(v) = (!self.old.is_empty())
                .then(|| self.old.remove(key))
                .flatten()
            {
                // In use again: back to the young generation.
                self.map.insert(Key::new(key), v);
                *o = v;
                hits += 1;
            } else if let Some(&p) = pending.get(key) {
                slot[t] = p;
                hits += 1;
            } else {
                pending.insert(key, new_rows.len());
                slot[t] = new_rows.len();
                new_rows.push(t);
            }
        }
        drop(pending);
        if new_rows.len() > self.remaining() {
            self.key = keys;
            return Ok(false);
        }
        if !new_rows.is_empty() {
            let mut batch = Vec::with_capacity(new_rows.len() * d);
            for &t in &new_rows {
                batch.extend_from_slice(&idx[t * d..(t + 1) * d]);
            }
            let mut vals = vec![0.0; new_rows.len()];
            self.f.eval_idx(&batch, &mut vals)?;
            if let Some(p) = vals.iter().position(|v| !v.is_finite()) {
                let bad = &batch[p * d..(p + 1) * d];
                self.key = keys;
                return Err(Error::NonFinite {
                    idx: bad.to_vec(),
                    x: self.f.point_of(bad),
                    value: vals[p],
                });
            }
            // In request order, not in the iteration order of a hash map: inserting a map's
            // entries in its own bucket order into a smaller map with the same (unseeded)
            // hasher fills the new table in runs and makes every probe sequence long, which
            // was quadratic in practice (a 1e6-node 2-D grid took a minute instead of seconds).
            self.map.reserve(new_rows.len());
            for (&t, &v) in new_rows.iter().zip(&vals) {
                self.map.insert(Key::new(key_of(t)), v);
            }
            self.maybe_evict();
            for (o, &s) in out.iter_mut().zip(&slot) {
                if s != usize::MAX {
                    *o = vals[s];
                }
            }
        }
        self.key = keys;
        self.stats.evals += new_rows.len();
        self.stats.cache_hits += hits;
        Ok(true)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::func::IdxFn;

    /// Short keys live in the table, long ones in allocations of their own; both must find
    /// their values, count repeats inside a batch as hits, and serve later batches.
    #[test]
    fn inline_and_boxed_keys_cache_alike() {
        for d in [2, INLINE_KEY, INLINE_KEY + 1, 40] {
            let value = |i: &[usize]| {
                i.iter()
                    .enumerate()
                    .map(|(k, &v)| (k + 1) * v)
                    .sum::<usize>() as f64
            };
            let f = IdxFn::new(vec![300; d], value);
            let mut c = Cached::new(&f);
            let row = |v: usize| (0..d).map(|k| (v + k) % 300).collect::<Vec<_>>();
            let truth = |v: usize| value(&row(v));
            let batch: Vec<usize> = [1, 2, 1, 299].iter().flat_map(|&v| row(v)).collect();
            let mut out = [0.0; 4];
            assert!(c.eval(&batch, &mut out).unwrap());
            assert_eq!(out, [truth(1), truth(2), truth(1), truth(299)], "d = {d}");
            assert_eq!((c.stats().evals, c.stats().cache_hits), (3, 1), "d = {d}");
            let again: Vec<usize> = [299, 3].iter().flat_map(|&v| row(v)).collect();
            let mut out = [0.0; 2];
            assert!(c.eval(&again, &mut out).unwrap());
            assert_eq!(out, [truth(299), truth(3)], "d = {d}");
            assert_eq!((c.stats().evals, c.stats().cache_hits), (4, 2), "d = {d}");
        }
    }

    #[test]
    fn inline_keys_cost_no_allocation_in_the_estimate() {
        assert_eq!(key_alloc_bytes(INLINE_KEY), 0);
        assert_eq!(key_alloc_bytes(INLINE_KEY + 1), 48);
        let f = IdxFn::new(vec![4; 3], |_: &[usize]| 1.0);
        let c = Cached::new(&f);
        assert_eq!(
            c.bytes_per_entry(),
            2 * (std::mem::size_of::<(Key, f64)>() + 1)
        );
    }
}
