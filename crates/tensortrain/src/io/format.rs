//! The binary model-file format (layout in the [`crate::io`] module docs).

use crate::basis::{Basis, BasisKind};
use crate::domain::{Axis, Domain, MAX_AXIS_NODES};
use crate::error::{Error, Result};
use crate::model::TtFunction;
use crate::tt::TensorTrain;
use std::collections::BTreeMap;

/// The 8 bytes every model file starts with.
pub const MAGIC: [u8; 8] = *b"TTMODEL\0";

/// The format version this library writes, and the newest it reads.
pub const FORMAT_VERSION: u32 = 3;

const TAG_UNIFORM: u8 = 0;
const TAG_CHEBYSHEV: u8 = 1;
const TAG_GAUSS_LEGENDRE: u8 = 2;
const TAG_POINTS: u8 = 3;
const TAG_DISCRETE: u8 = 4;
const TAG_BASIS: u8 = 5;

/// Basis kind codes after [`TAG_BASIS`].
const BASIS_LEGENDRE: u8 = 0;
const BASIS_CHEBYSHEV: u8 = 1;
const BASIS_BSPLINE: u8 = 2;
const BASIS_FOURIER: u8 = 3;

/// Bytes of the fixed preamble: magic, version, `d`.
const PREAMBLE: usize = 8 + 4 + 8;
/// Bytes of the trailing checksum.
const CHECKSUM: usize = 4;

/// Serialize `model` in the model-file format (see the [`crate::io`] module docs).
pub fn to_bytes(model: &TtFunction) -> Vec<u8> {
    let tt = model.tt();
    let metadata = model.stored_metadata();
    let d = tt.ndim();
    let axes_len: usize = model
        .domain()
        .axes()
        .iter()
        .map(|a| match a {
            Axis::Points(p) => 1 + 8 + 8 * p.len(),
            Axis::Discrete(_) => 1 + 8,
            Axis::Basis(_) => 2 + 8 + 8 + 8 + 8,
            _ => 1 + 8 + 8 + 8,
        })
        .sum();
    let mut out =
        Vec::with_capacity(PREAMBLE + 16 * d + 8 + axes_len + 8 * tt.num_params() + CHECKSUM);
    let meta_len: usize = metadata.iter().map(|(k, v)| 16 + k.len() + v.len()).sum();
    out.reserve(meta_len + 8);
    out.extend_from_slice(&MAGIC);
    // The oldest version that can hold the file, so that files without the newer features
    // stay readable by older readers.
    let version: u32 = if model.domain().has_basis() {
        3
    } else if metadata.is_empty() {
        1
    } else {
        2
    };
    out.extend_from_slice(&version.to_le_bytes());
    put_u64(&mut out, d);
    for &n in tt.modes() {
        put_u64(&mut out, n);
    }
    for &r in tt.ranks() {
        put_u64(&mut out, r);
    }
    for axis in model.domain().axes() {
        match axis {
            Axis::Uniform { lo, hi, n }
            | Axis::Chebyshev { lo, hi, n }
            | Axis::GaussLegendre { lo, hi, n } => {
                out.push(match axis {
                    Axis::Uniform { .. } => TAG_UNIFORM,
                    Axis::Chebyshev { .. } => TAG_CHEBYSHEV,
                    _ => TAG_GAUSS_LEGENDRE,
                });
                out.extend_from_slice(&lo.to_le_bytes());
                out.extend_from_slice(&hi.to_le_bytes());
                put_u64(&mut out, *n);
            }
            Axis::Points(p) => {
                out.push(TAG_POINTS);
                put_u64(&mut out, p.len());
                for v in p {
                    out.extend_from_slice(&v.to_le_bytes());
                }
            }
            Axis::Discrete(k) => {
                out.push(TAG_DISCRETE);
                put_u64(&mut out, *k);
            }
            Axis::Basis(b) => {
                out.push(TAG_BASIS);
                let (code, degree) = match b.kind() {
                    BasisKind::Legendre => (BASIS_LEGENDRE, 0),
                    BasisKind::Chebyshev => (BASIS_CHEBYSHEV, 0),
                    BasisKind::BSpline { degree } => (BASIS_BSPLINE, degree),
                    BasisKind::Fourier => (BASIS_FOURIER, 0),
                };
                out.push(code);
                put_u64(&mut out, degree);
                out.extend_from_slice(&b.lo().to_le_bytes());
                out.extend_from_slice(&b.hi().to_le_bytes());
                put_u64(&mut out, b.len());
            }
        }
    }
    if version >= 2 {
        put_u64(&mut out, metadata.len());
        for (k, v) in &metadata {
            put_u64(&mut out, k.len());
            out.extend_from_slice(k.as_bytes());
            put_u64(&mut out, v.len());
            out.extend_from_slice(v.as_bytes());
        }
    }
    for v in tt.data() {
        out.extend_from_slice(&v.to_le_bytes());
    }
    let crc = crc32fast::hash(&out);
    out.extend_from_slice(&crc.to_le_bytes());
    out
}

fn put_u64(out: &mut Vec<u8>, v: usize) {
    out.extend_from_slice(&(v as u64).to_le_bytes());
}

fn format_err(msg: impl Into<String>) -> Error {
    Error::Format(msg.into())
}

/// A bounds-checked little-endian cursor.
struct Cursor<'a> {
    buf: &'a [u8],
    pos: usize,
}

impl<'a> Cursor<'a> {
    fn remaining(&self) -> usize {
        self.buf.len() - self.pos
    }
    fn take(&mut self, n: usize, what: &str) -> Result<&'a [u8]> {
        if self.remaining() < n {
            return Err(format_err(format!(
                "truncated: {what} needs {n} bytes at offset {}, but the file ends after {} bytes",
                self.pos,
                self.buf.len()
            )));
        }
        let s = &self.buf[self.pos..self.pos + n];
        self.pos += n;
        Ok(s)
    }
    fn u8(&mut self, what: &str) -> Result<u8> {
        Ok(self.take(1, what)?[0])
    }
    fn u32(&mut self, what: &str) -> Result<u32> {
        Ok(u32::from_le_bytes(self.take(4, what)?.try_into().unwrap()))
    }
    fn f64(&mut self, what: &str) -> Result<f64> {
        Ok(f64::from_le_bytes(self.take(8, what)?.try_into().unwrap()))
    }
    /// A `u64` that must fit in `usize`.
    fn size(&mut self, what: &str) -> Result<usize> {
        let v = u64::from_le_bytes(self.take(8, what)?.try_into().unwrap());
        usize::try_from(v).map_err(|_| format_err(format!("{what} = {v} does not fit in memory")))
    }
}

/// Parse a model file (see the [`crate::io`] module docs for the layout and the checks).
///
/// # Errors
/// [`Error::Format`] naming the first problem found; nothing large is allocated before the
/// sizes have been checked against the length of `bytes`.
pub fn from_bytes(bytes: &[u8]) -> Result<TtFunction> {
    if bytes.len() < MAGIC.len() {
        return Err(if MAGIC.starts_with(bytes) {
            format_err(format!("truncated: only {} bytes", bytes.len()))
        } else {
            format_err("not a TT model file (wrong magic number)")
        });
    }
    if bytes[..MAGIC.len()] != MAGIC {
        return Err(format_err("not a TT model file (wrong magic number)"));
    }
    let mut cur = Cursor {
        buf: bytes,
        pos: MAGIC.len(),
    };
    let version = cur.u32("the format version")?;
    if version == 0 {
        return Err(format_err("invalid format version 0"));
    }
    if version > FORMAT_VERSION {
        return Err(format_err(format!(
            "format version {version} is newer than this library supports (version \
             {FORMAT_VERSION}); upgrade tensortrain to read this file"
        )));
    }
    let d = cur.size("the number of cores")?;
    if d == 0 {
        return Err(format_err("the number of cores is 0"));
    }
    // Modes and ranks take 16 d + 8 bytes; check before allocating them.
    if d > cur.remaining() / 16 {
        return Err(format_err(format!(
            "truncated or corrupt: the header claims {d} cores, more than the {} bytes \
             after it can describe",
            cur.remaining()
        )));
    }
    let mut modes = Vec::with_capacity(d);
    for k in 0..d {
        let n = cur.size("a mode")?;
        if n == 0 || n > MAX_AXIS_NODES {
            return Err(format_err(format!(
                "mode {k} is {n}, outside 1..={MAX_AXIS_NODES}"
            )));
        }
        modes.push(n);
    }
    let mut ranks = Vec::with_capacity(d + 1);
    for k in 0..=d {
        let r = cur.size("a rank")?;
        if r == 0 {
            return Err(format_err(format!("rank r_{k} is 0")));
        }
        ranks.push(r);
    }
    if ranks[0] != 1 || ranks[d] != 1 {
        return Err(format_err(format!(
            "boundary ranks must be 1, got r_0 = {} and r_{d} = {}",
            ranks[0], ranks[d]
        )));
    }
    let mut axes = Vec::with_capacity(d);
    for (k, &mode) in modes.iter().enumerate() {
        axes.push(read_axis(&mut cur, k, mode)?);
    }
    let mut metadata = BTreeMap::new();
    if version >= 2 {
        let count = cur.size("the number of metadata entries")?;
        if count > cur.remaining() / 16 {
            return Err(format_err(format!(
                "truncated or corrupt: {count} metadata entries claimed, more than the file holds"
            )));
        }
        for _ in 0..count {
            let key = read_string(&mut cur, "a metadata key")?;
            let value = read_string(&mut cur, "a metadata value")?;
            metadata.insert(key, value);
        }
    }
    // Core sizes, with overflow checks, against what is left.
    let mut params = 0usize;
    for k in 0..d {
        params = ranks[k]
            .checked_mul(modes[k])
            .and_then(|v| v.checked_mul(ranks[k + 1]))
            .and_then(|v| v.checked_add(params))
            .filter(|&p| p <= usize::MAX / 8)
            .ok_or_else(|| format_err("core sizes overflow"))?;
    }
    let need = params * 8 + CHECKSUM;
    let left = cur.remaining();
    if left < need {
        return Err(format_err(format!(
            "truncated: modes {modes:?} and ranks {ranks:?} need {} bytes of cores and \
             checksum after offset {}, but only {left} remain",
            need, cur.pos
        )));
    }
    if left > need {
        return Err(format_err(format!(
            "{} trailing bytes after the checksum",
            left - need
        )));
    }
    let body = &bytes[..bytes.len() - CHECKSUM];
    let stored = u32::from_le_bytes(bytes[body.len()..].try_into().unwrap());
    let computed = crc32fast::hash(body);
    if stored != computed {
        return Err(format_err(format!(
            "corrupt: checksum mismatch (stored {stored:08x}, computed {computed:08x})"
        )));
    }
    let raw = cur.take(params * 8, "the cores")?;
    let mut data = Vec::with_capacity(params);
    for (p, chunk) in raw.chunks_exact(8).enumerate() {
        let v = f64::from_le_bytes(chunk.try_into().unwrap());
        if !v.is_finite() {
            return Err(format_err(format!(
                "non-finite core entry {v} at flat position {p}"
            )));
        }
        data.push(v);
    }
    let domain = Domain::new(axes).map_err(|e| format_err(format!("invalid domain: {e}")))?;
    let tt = TensorTrain::from_parts(modes, ranks, data)
        .map_err(|e| format_err(format!("invalid tensor train: {e}")))?;
    TtFunction::from_stored(tt, domain, metadata).map_err(|e| match e {
        Error::Format(m) => Error::Format(m),
        other => format_err(other.to_string()),
    })
}

fn read_string(cur: &mut Cursor<'_>, what: &str) -> Result<String> {
    let len = cur.size(what)?;
    let bytes = cur.take(len, what)?;
    String::from_utf8(bytes.to_vec()).map_err(|_| format_err(format!("{what} is not UTF-8")))
}

fn read_axis(cur: &mut Cursor<'_>, k: usize, mode: usize) -> Result<Axis> {
    let tag = cur.u8("an axis kind")?;
    let axis = match tag {
        TAG_UNIFORM | TAG_CHEBYSHEV | TAG_GAUSS_LEGENDRE => {
            let lo = cur.f64("an axis bound")?;
            let hi = cur.f64("an axis bound")?;
            let n = cur.size("an axis node count")?;
            match tag {
                TAG_UNIFORM => Axis::Uniform { lo, hi, n },
                TAG_CHEBYSHEV => Axis::Chebyshev { lo, hi, n },
                _ => Axis::GaussLegendre { lo, hi, n },
            }
        }
        TAG_POINTS => {
            let n = cur.size("an axis node count")?;
            if n != mode {
                return Err(axis_len_err(k, n, mode));
            }
            if n > cur.remaining() / 8 {
                return Err(format_err(format!(
                    "truncated: axis {k} claims {n} explicit nodes, more than the file holds"
                )));
            }
            let mut p = Vec::with_capacity(n);
            for _ in 0..n {
                p.push(cur.f64("an axis node")?);
            }
            Axis::Points(p)
        }
        TAG_DISCRETE => Axis::Discrete(cur.size("a category count")?),
        TAG_BASIS => {
            let code = cur.u8("a basis kind")?;
            let degree = cur.size("a B-spline degree")?;
            let lo = cur.f64("an axis bound")?;
            let hi = cur.f64("an axis bound")?;
            let n = cur.size("a basis size")?;
            let kind = match code {
                BASIS_LEGENDRE => BasisKind::Legendre,
                BASIS_CHEBYSHEV => BasisKind::Chebyshev,
                BASIS_BSPLINE => BasisKind::BSpline { degree },
                BASIS_FOURIER => BasisKind::Fourier,
                c => {
                    return Err(format_err(format!(
                        "axis {k} has unknown basis kind {c} (known: 0 legendre, 1 chebyshev, \
                         2 bspline, 3 fourier)"
                    )))
                }
            };
            Axis::Basis(
                Basis::new(kind, lo, hi, n)
                    .map_err(|e| format_err(format!("axis {k}: invalid basis: {e}")))?,
            )
        }
        t => {
            return Err(format_err(format!(
                "axis {k} has unknown kind tag {t} (known: 0 uniform, 1 chebyshev, \
                 2 gauss-legendre, 3 points, 4 discrete, 5 basis)"
            )))
        }
    };
    if axis.len() != mode {
        return Err(axis_len_err(k, axis.len(), mode));
    }
    Ok(axis)
}

fn axis_len_err(k: usize, n: usize, mode: usize) -> Error {
    format_err(format!("axis {k} has {n} nodes but mode {k} is {mode}"))
}
