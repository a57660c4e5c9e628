//! A minimal reader and writer of numpy's `.npy` arrays.
//!
//! # The format (numpy's `NEP 1`)
//!
//! | bytes | field |
//! | --- | --- |
//! | 6 | magic `\x93NUMPY` |
//! | 2 | major and minor version: `1 0`, `2 0` or `3 0` |
//! | 2 (v1) or 4 (v2, v3) | header length `H`, little-endian |
//! | `H` | header: a Python dict literal such as `{'descr': '<f8', 'fortran_order': False, 'shape': (2, 3), }`, padded with spaces and ending in `\n` |
//! | rest | the raw elements |
//!
//! The writer emits version 1.0 (2.0 if the header would exceed 65535 bytes), C order, and pads
//! the header so that the data starts at a multiple of 64 bytes, as numpy does.
//!
//! The reader accepts versions 1.0-3.0, C or Fortran order (Fortran data are transposed to C
//! order), and element types `f8`, `f4`, `i8`, `i4`, `i2`, `i1`, `u8`, `u4`, `u2`, `u1` and
//! `b1` of either byte order, all converted to `f64` (integers beyond 2^53 lose precision).
//! It checks that the data length is exactly what the shape needs before allocating.
//!
//! Arrays are returned as `(shape, data)` with `data` in C order (last index fastest), so a
//! batch of `m` points in `d` dimensions is shape `[m, d]`, row-major.

use crate::error::{Error, Result};
use std::path::Path;

const MAGIC: &[u8; 6] = b"\x93NUMPY";

fn npy_err(msg: impl std::fmt::Display) -> Error {
    Error::Format(format!("npy: {msg}"))
}

/// Read a `.npy` file as `(shape, data)`, data in C order converted to `f64`.
///
/// # Errors
/// [`Error::Io`] if the file cannot be read; [`Error::Format`] as [`parse_npy`].
pub fn read_npy(path: impl AsRef<Path>) -> Result<(Vec<usize>, Vec<f64>)> {
    let path = path.as_ref();
    let bytes = std::fs::read(path)?;
    parse_npy(&bytes).map_err(|e| match e {
        Error::Format(m) => Error::Format(format!("{}: {m}", path.display())),
        e => e,
    })
}

/// Parse the bytes of a `.npy` file as `(shape, data)` (see the module docs).
///
/// # Errors
/// [`Error::Format`] for a bad magic, an unsupported version or dtype, a malformed header,
/// or a data length that does not match the shape.
pub fn parse_npy(bytes: &[u8]) -> Result<(Vec<usize>, Vec<f64>)> {
    let header = parse_header(bytes)?;
    let data = &bytes[header.data_start..];
    let count = header
        .shape
        .iter()
        .try_fold(1usize, |a, &n| a.checked_mul(n))
        .and_then(|c| c.checked_mul(header.dtype.size).map(|b| (c, b)));
    let (count, nbytes) =
        count.ok_or_else(|| npy_err(format!("shape {:?} is too large", header.shape)))?;
    if data.len() < nbytes {
        return Err(npy_err(format!(
            "truncated: shape {:?} of {} needs {nbytes} data bytes, the file has {}",
            header.shape,
            header.dtype.descr,
            data.len()
        )));
    }
    if data.len() > nbytes {
        return Err(npy_err(format!(
            "{} trailing bytes after the data of shape {:?}",
            data.len() - nbytes,
            header.shape
        )));
    }
    let mut out = Vec::with_capacity(count);
    out.extend(
        data.chunks_exact(header.dtype.size)
            .map(|c| header.dtype.decode(c)),
    );
    if header.fortran_order && header.shape.len() > 1 {
        out = fortran_to_c(&header.shape, &out);
    }
    Ok((header.shape, out))
}

/// Write `data` (C order, `shape.iter().product()` entries) as a `<f8` `.npy` file.
///
/// # Errors
/// [`Error::Shape`] if the length does not match the shape; [`Error::Io`] on write failure.
pub fn write_npy_f64(path: impl AsRef<Path>, shape: &[usize], data: &[f64]) -> Result<()> {
    super::write_atomic(path.as_ref(), &npy_bytes_f64(shape, data)?)
}

/// Write `data` (C order) as a `<i8` `.npy` file.
///
/// # Errors
/// As [`write_npy_f64`].
pub fn write_npy_i64(path: impl AsRef<Path>, shape: &[usize], data: &[i64]) -> Result<()> {
    super::write_atomic(path.as_ref(), &npy_bytes_i64(shape, data)?)
}

/// The bytes of a `<f8` `.npy` file holding `data` (C order) of the given shape.
///
/// # Errors
/// [`Error::Shape`] if the length does not match the shape.
pub fn npy_bytes_f64(shape: &[usize], data: &[f64]) -> Result<Vec<u8>> {
    let mut out = header_bytes("<f8", shape, data.len())?;
    out.reserve(8 * data.len());
    for v in data {
        out.extend_from_slice(&v.to_le_bytes());
    }
    Ok(out)
}

/// The bytes of a `<i8` `.npy` file holding `data` (C order) of the given shape.
///
/// # Errors
/// [`Error::Shape`] if the length does not match the shape.
pub fn npy_bytes_i64(shape: &[usize], data: &[i64]) -> Result<Vec<u8>> {
    let mut out = header_bytes("<i8", shape, data.len())?;
    out.reserve(8 * data.len());
    for v in data {
        out.extend_from_slice(&v.to_le_bytes());
    }
    Ok(out)
}

fn header_bytes(descr: &str, shape: &[usize], len: usize) -> Result<Vec<u8>> {
    let numel = shape.iter().try_fold(1usize, |a, &n| a.checked_mul(n));
    if numel != Some(len) {
        return Err(Error::shape(format!(
            "an array of shape {shape:?} needs {numel:?} entries, got {len}"
        )));
    }
    let dims: Vec<String> = shape.iter().map(|n| n.to_string()).collect();
    let shape_str = match dims.len() {
        1 => format!("({},)", dims[0]),
        _ => format!("({})", dims.join(", ")),
    };
    let dict = format!("{{'descr': '{descr}', 'fortran_order': False, 'shape': {shape_str}, }}");
    // Pad with spaces and a final newline so that the data starts on a 64-byte boundary;
    // version 1.0 stores the header length in 2 bytes, 2.0 in 4.
    let padded = |prefix: usize| (prefix + dict.len() + 1).div_ceil(64) * 64 - prefix;
    let (version, prefix) = if padded(10) <= u16::MAX as usize {
        (1u8, 10)
    } else {
        (2u8, 12)
    };
    let hlen = padded(prefix);
    let mut out = Vec::with_capacity(prefix + hlen);
    out.extend_from_slice(MAGIC);
    out.extend_from_slice(&[version, 0]);
    if version == 1 {
        out.extend_from_slice(&(hlen as u16).to_le_bytes());
    } else {
        out.extend_from_slice(&(hlen as u32).to_le_bytes());
    }
    out.extend_from_slice(dict.as_bytes());
    out.resize(prefix + hlen - 1, b' ');
    out.push(b'\n');
    Ok(out)
}

#[derive(Clone, Copy, Debug, PartialEq)]
enum Kind {
    Float,
    Int,
    Uint,
    Bool,
}

#[derive(Clone, Debug)]
struct Dtype {
    descr: String,
    kind: Kind,
    size: usize,
    little: bool,
}

impl Dtype {
    fn parse(descr: &str) -> Result<Self> {
        let bad = || {
            npy_err(format!(
                "unsupported dtype '{descr}' (supported: f8 f4 i8 i4 i2 i1 u8 u4 u2 u1 b1)"
            ))
        };
        let mut chars = descr.chars();
        let order = chars.next().ok_or_else(bad)?;
        let kind = match chars.next().ok_or_else(bad)? {
            'f' => Kind::Float,
            'i' => Kind::Int,
            'u' => Kind::Uint,
            'b' => Kind::Bool,
            _ => return Err(bad()),
        };
        let size: usize = chars.as_str().parse().map_err(|_| bad())?;
        let ok = match kind {
            Kind::Float => matches!(size, 4 | 8),
            Kind::Int | Kind::Uint => matches!(size, 1 | 2 | 4 | 8),
            Kind::Bool => size == 1,
        };
        if !ok {
            return Err(bad());
        }
        let little = match order {
            '<' => true,
            '>' => false,
            '=' => cfg!(target_endian = "little"),
            '|' if size == 1 => true,
            _ => return Err(bad()),
        };
        Ok(Dtype {
            descr: descr.to_string(),
            kind,
            size,
            little,
        })
    }

    fn decode(&self, c: &[u8]) -> f64 {
        let mut b = [0u8; 8];
        b[..self.size].copy_from_slice(c);
        if !self.little {
            b[..self.size].reverse();
        }
        match (self.kind, self.size) {
            (Kind::Float, 8) => f64::from_le_bytes(b),
            (Kind::Float, _) => f32::from_le_bytes([b[0], b[1], b[2], b[3]]) as f64,
            (Kind::Bool, _) => (b[0] != 0) as u8 as f64,
            (Kind::Uint, _) => u64::from_le_bytes(b) as f64,
            (Kind::Int, s) => {
                // Sign-extend from `s` bytes.
                let shift = 64 - 8 * s as u32;
                ((i64::from_le_bytes(b) << shift) >> shift) as f64
            }
        }
    }
}

struct Header {
    dtype: Dtype,
    fortran_order: bool,
    shape: Vec<usize>,
    data_start: usize,
}

fn parse_header(bytes: &[u8]) -> Result<Header> {
    if bytes.len() < 8 || &bytes[..6] != MAGIC {
        return Err(npy_err("not a .npy file (missing the \\x93NUMPY magic)"));
    }
    let (major, minor) = (bytes[6], bytes[7]);
    let (len, start) = match major {
        1 if bytes.len() >= 10 => (u16::from_le_bytes([bytes[8], bytes[9]]) as usize, 10),
        2 | 3 if bytes.len() >= 12 => (
            u32::from_le_bytes([bytes[8], bytes[9], bytes[10], bytes[11]]) as usize,
            12,
        ),
        1..=3 => return Err(npy_err("truncated header")),
        _ => {
            return Err(npy_err(format!(
                "unsupported format version {major}.{minor} (supported: 1.0, 2.0, 3.0)"
            )))
        }
    };
    if bytes.len() - start < len {
        return Err(npy_err(format!(
            "truncated header: it claims {len} bytes, the file has {} after the preamble",
            bytes.len() - start
        )));
    }
    let text = std::str::from_utf8(&bytes[start..start + len])
        .map_err(|_| npy_err("the header is not valid text"))?;
    let entries = parse_dict(text)?;
    let mut descr = None;
    let mut fortran = None;
    let mut shape = None;
    for (key, value) in entries {
        match (key.as_str(), value) {
            ("descr", Value::Str(s)) => descr = Some(s),
            ("fortran_order", Value::Bool(b)) => fortran = Some(b),
            ("shape", Value::Tuple(t)) => shape = Some(t),
            ("descr", _) => {
                return Err(npy_err(
                    "structured dtypes are not supported; 'descr' must be a string",
                ))
            }
            ("fortran_order" | "shape", _) => {
                return Err(npy_err(format!("header key '{key}' has the wrong type")))
            }
            _ => {}
        }
    }
    let missing = |k: &str| npy_err(format!("the header has no '{k}' key"));
    Ok(Header {
        dtype: Dtype::parse(&descr.ok_or_else(|| missing("descr"))?)?,
        fortran_order: fortran.ok_or_else(|| missing("fortran_order"))?,
        shape: shape.ok_or_else(|| missing("shape"))?,
        data_start: start + len,
    })
}

enum Value {
    Str(String),
    Bool(bool),
    Tuple(Vec<usize>),
}

/// Parse the restricted Python dict literal of an npy header.
fn parse_dict(text: &str) -> Result<Vec<(String, Value)>> {
    let s = text.as_bytes();
    let mut p = 0usize;
    let bad = |p: usize, what: &str| {
        npy_err(format!(
            "malformed header at byte {p}: expected {what} in {:?}",
            text.trim_end()
        ))
    };
    let skip_ws = |p: &mut usize| {
        while *p < s.len() && s[*p].is_ascii_whitespace() {
            *p += 1;
        }
    };
    let expect = |p: &mut usize, c: u8, what: &str| -> Result<()> {
        skip_ws(p);
        if *p < s.len() && s[*p] == c {
            *p += 1;
            Ok(())
        } else {
            Err(bad(*p, what))
        }
    };
    let string = |p: &mut usize| -> Result<String> {
        skip_ws(p);
        let q = *s.get(*p).ok_or_else(|| bad(*p, "a string"))?;
        if q != b'\'' && q != b'"' {
            return Err(bad(*p, "a string"));
        }
        let begin = *p + 1;
        let end = s[begin..]
            .iter()
            .position(|&c| c == q)
            .ok_or_else(|| bad(*p, "a closed string"))?;
        *p = begin + end + 1;
        Ok(text[begin..begin + end].to_string())
    };
    expect(&mut p, b'{', "'{'")?;
    let mut out = Vec::new();
    loop {
        skip_ws(&mut p);
        if p < s.len() && s[p] == b'}' {
            p += 1;
            break;
        }
        let key = string(&mut p)?;
        expect(&mut p, b':', "':'")?;
        skip_ws(&mut p);
        let value = match s.get(p) {
            Some(b'\'' | b'"') => Value::Str(string(&mut p)?),
            Some(b'T') if s[p..].starts_with(b"True") => {
                p += 4;
                Value::Bool(true)
            }
            Some(b'F') if s[p..].starts_with(b"False") => {
                p += 5;
                Value::Bool(false)
            }
            Some(b'(') => {
                p += 1;
                let mut dims = Vec::new();
                loop {
                    skip_ws(&mut p);
                    if p < s.len() && s[p] == b')' {
                        p += 1;
                        break;
                    }
                    let begin = p;
                    while p < s.len() && s[p].is_ascii_digit() {
                        p += 1;
                    }
                    let n: usize = text[begin..p]
                        .parse()
                        .map_err(|_| bad(begin, "a dimension (non-negative integer)"))?;
                    dims.push(n);
                    skip_ws(&mut p);
                    match s.get(p) {
                        Some(b',') => p += 1,
                        Some(b')') => {}
                        _ => return Err(bad(p, "',' or ')'")),
                    }
                }
                Value::Tuple(dims)
            }
            Some(b'[') => return Err(npy_err("structured dtypes are not supported")),
            _ => return Err(bad(p, "a string, True, False or a tuple")),
        };
        out.push((key, value));
        skip_ws(&mut p);
        match s.get(p) {
            Some(b',') => p += 1,
            Some(b'}') => {}
            _ => return Err(bad(p, "',' or '}'")),
        }
    }
    skip_ws(&mut p);
    if p != s.len() {
        return Err(bad(p, "the end of the header"));
    }
    Ok(out)
}

/// Reorder Fortran-order (first index fastest) data of `shape` into C order.
fn fortran_to_c(shape: &[usize], data: &[f64]) -> Vec<f64> {
    let m = shape.len();
    let mut stride = vec![1usize; m];
    for k in 1..m {
        stride[k] = stride[k - 1] * shape[k - 1];
    }
    let mut idx = vec![0usize; m];
    let mut out = Vec::with_capacity(data.len());
    for _ in 0..data.len() {
        out.push(data[idx.iter().zip(&stride).map(|(i, s)| i * s).sum::<usize>()]);
        for k in (0..m).rev() {
            idx[k] += 1;
            if idx[k] < shape[k] {
                break;
            }
            idx[k] = 0;
        }
    }
    out
}

#[cfg(test)]
mod tests;
