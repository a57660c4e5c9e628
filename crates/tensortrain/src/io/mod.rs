//! Model files and `.npz` exchange.
//!
//! A [`TtFunction`] (a [`crate::TensorTrain`] together with the [`crate::Domain`] its grid
//! indices live on, its interpolation and its metadata) is stored in one of two formats:
//!
//! - our own binary **model file** (extension `.ttm` by convention): versioned, checksummed,
//!   validated completely before anything is allocated ([`save`], [`load`], [`to_bytes`],
//!   [`from_bytes`]);
//! - numpy's **`.npz`** (a zip of `.npy` arrays) for exchange with Python
//!   ([`export_npz`], [`import_npz`]; layout in [`npz`]).
//!
//! Helpers for the command-line tool: [`npy`] reads and writes single `.npy` arrays and
//! [`csv`] reads numeric tables.
//!
//! # The model file, byte by byte (format versions 1 and 2)
//!
//! All integers are unsigned little-endian, all reals IEEE-754 `f64` little-endian. `d` is the
//! number of cores.
//!
//! | offset | size | field |
//! | --- | --- | --- |
//! | 0 | 8 | magic `b"TTMODEL\0"` (`54 54 4d 4f 44 45 4c 00`) |
//! | 8 | 4 | format version, `u32`: 1 without metadata, 2 with it, 3 ([`FORMAT_VERSION`]) when an axis is a basis axis (tag 5) |
//! | 12 | 8 | `d`, `u64`, `1 <= d` |
//! | 20 | 8 `d` | modes `n_0 .. n_{d-1}`, `u64` each |
//! | 20 + 8 `d` | 8 (`d` + 1) | ranks `r_0 .. r_d`, `u64` each, `r_0 = r_d = 1` |
//! | 28 + 16 `d` | variable | `d` axis records, see below |
//! | after the axes | variable | versions 2 and 3: the metadata, see below |
//! | after that | 8 `P` | the cores, `P = sum_k r_{k-1} n_k r_k` entries of `f64` |
//! | last 4 | 4 | CRC-32 (IEEE, as zlib's `crc32`) of every byte before it, `u32` |
//!
//! Each axis record starts with a one-byte kind tag followed by its parameters:
//!
//! | tag | kind | parameters |
//! | --- | --- | --- |
//! | 0 | [`Axis::Uniform`](crate::Axis::Uniform) | `lo: f64`, `hi: f64`, `n: u64` (17 + 8 = 25 bytes in all) |
//! | 1 | [`Axis::Chebyshev`](crate::Axis::Chebyshev) | as uniform |
//! | 2 | [`Axis::GaussLegendre`](crate::Axis::GaussLegendre) | as uniform |
//! | 3 | [`Axis::Points`](crate::Axis::Points) | `n: u64`, then `n` nodes `f64` |
//! | 4 | [`Axis::Discrete`](crate::Axis::Discrete) | `k: u64` |
//! | 5 | [`Axis::Basis`](crate::Axis::Basis) (version 3) | kind `u8` (0 legendre, 1 chebyshev, 2 bspline, 3 fourier), B-spline degree `u64` (0 otherwise), `lo: f64`, `hi: f64`, `n: u64` (34 bytes in all) |
//!
//! The metadata ([`TtFunction::metadata`], plus the reserved entries such as
//! [`crate::model::META_INTERP`]) is a `u64` count of entries followed by, for each entry
//! in key order, the key and then the value, each a `u64` byte length and that many UTF-8
//! bytes. A model without metadata is written as version 1, one without basis axes as
//! version 2 at most, so that older readers accept every file they can represent.
//!
//! The node count of axis `k` must equal the mode `n_k`. Core `k` is stored as in memory
//! (see [`crate::tt`]): column-major `(r_{k-1}, n_k, r_k)`, entry `(a, i, b)` at
//! `a + r_{k-1} (i + n_k b)`, cores one after another.
//!
//! ## What the reader checks
//!
//! In this order, each failure an [`Error::Format`] with a message saying what is wrong:
//! the magic (`not a TT model file`), the version (a file written by a newer library is
//! refused, naming both versions), every size against the bytes actually left in the file
//! (so absurd `d`, modes or ranks never cause a large allocation), the exact total length
//! (`truncated` / `trailing bytes`), the checksum (`corrupt: checksum mismatch`), then the
//! contents: valid axes, axis lengths equal to the modes, unit boundary ranks, finite cores.
//!
//! # Examples
//!
//! ```
//! use tensortrain::io;
//! use tensortrain::{Axis, Domain, TensorTrain, TtFunction};
//!
//! let tt = TensorTrain::random(&[3, 4], &[2], 7).unwrap();
//! let dom = Domain::new(vec![Axis::uniform(0.0, 1.0, 3).unwrap(), Axis::discrete(4).unwrap()])
//!     .unwrap();
//! let model = TtFunction::new(tt, dom).unwrap().with_meta("built by", "a doctest").unwrap();
//! let bytes = io::to_bytes(&model);
//! assert_eq!(io::from_bytes(&bytes).unwrap(), model);
//! ```

pub mod csv;
mod format;
pub mod npy;
pub mod npz;

pub use format::{from_bytes, to_bytes, FORMAT_VERSION, MAGIC};
pub use npz::{export_npz, from_npz_bytes, import_npz, to_npz_bytes};

use crate::error::{Error, Result};
use crate::model::TtFunction;
use std::io::Write;
use std::path::Path;

/// Write `model` to `path` in the model-file format (see the module docs).
///
/// The bytes go to a temporary file in the same directory, which is flushed to disk and
/// then renamed over `path`, so a crash never leaves a half-written model behind.
///
/// # Errors
/// [`Error::Io`] if the file cannot be written or renamed.
pub fn save(model: &TtFunction, path: impl AsRef<Path>) -> Result<()> {
    write_atomic(path.as_ref(), &to_bytes(model))
}

/// Read a model file written by [`save`].
///
/// # Errors
/// [`Error::Io`] if the file cannot be read, [`Error::Format`] if it is not a valid model
/// file (see the module docs for the checks).
pub fn load(path: impl AsRef<Path>) -> Result<TtFunction> {
    let bytes = std::fs::read(path.as_ref())?;
    from_bytes(&bytes)
}

/// Write `bytes` to `path` through a temporary sibling file and a rename.
pub(crate) fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    let dir = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => std::path::PathBuf::from("."),
    };
    let name = path
        .file_name()
        .ok_or_else(|| Error::param("path", format!("{} names no file", path.display())))?;
    let mut tmp_name = std::ffi::OsString::from(".");
    tmp_name.push(name);
    // Unique per process and per call, so concurrent saves never share a temporary file.
    static COUNTER: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);
    let seq = COUNTER.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    tmp_name.push(format!(".tmp{}-{seq}", std::process::id()));
    let tmp = dir.join(tmp_name);
    let result = (|| {
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()?;
        drop(f);
        std::fs::rename(&tmp, path)
    })();
    if result.is_err() {
        // Best effort: the original error is the one worth reporting.
        let _ = std::fs::remove_file(&tmp);
    }
    Ok(result?)
}

#[cfg(test)]
mod tests;
