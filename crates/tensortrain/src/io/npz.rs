//! Exchange of models with numpy through `.npz` files (a zip of `.npy` arrays).
//!
//! # Layout written by [`export_npz`]
//!
//! Zip entries, stored uncompressed, all `float64` in C order:
//!
//! | entry | shape | contents |
//! | --- | --- | --- |
//! | `core_0.npy` .. `core_{D-1}.npy` | `(r_{k-1}, n_k, r_k)` | the TT cores |
//! | `nodes_0.npy` .. `nodes_{D-1}.npy` | `(n_k,)` | coordinates of the grid nodes of axis `k` (a discrete axis stores `0, 1, .., k-1`) |
//! | `axes.npy` | `(D, 4)` | one row per axis: `kind, lo, hi, n`, see below |
//! | `metadata.json` | - | the model's metadata as one JSON object of strings (only when it has any; `json.loads(z["metadata.json"])`, numpy returns a non-`.npy` entry's bytes) |
//!
//! `kind` is `0` uniform, `1` Chebyshev, `2` Gauss-Legendre, `3` explicit points, `4`
//! discrete, the tags of the model file. `lo, hi` are the bounds (for points the first and
//! last node, for discrete `0, k-1`) and `n` the node count. In numpy:
//!
//! ```text
//! z = np.load("model.npz")
//! cores = [z[f"core_{k}"] for k in range(len(z["axes"]))]
//! value = functools.reduce(lambda m, g: m @ g[:, i, :], cores, np.ones((1, 1)))  # one entry
//! ```
//!
//! # What [`import_npz`] accepts
//!
//! Entries may be stored or deflated (`np.savez_compressed`). Cores are `core_0.npy`,
//! `core_1.npy`, ... or, failing those, the positional `arr_0.npy`, `arr_1.npy`, ... that
//! `np.savez(path, *cores)` writes (teneva, tntorch); any real or integer dtype is converted
//! to `f64`. The axes come from, in order of preference:
//! - `axes.npy`: parametric axes (uniform, Chebyshev, Gauss-Legendre) are rebuilt from their
//!   parameters (and `nodes_k.npy`, if present, must agree with them), explicit-point axes
//!   take their nodes from `nodes_k.npy`;
//! - otherwise `nodes_k.npy`: an explicit [`Axis::Points`] axis;
//! - otherwise a [`Axis::Discrete`] axis of `n_k` categories.
//!
//! A `metadata.json` entry, if present, must be a JSON object of strings with non-empty keys
//! outside the reserved `tt.` namespace; it becomes the model's metadata, so that a model
//! that went through `.npz` (an IK model, a TTPI policy) is still the same kind of model.

use super::npy::{npy_bytes_f64, parse_npy};
use crate::domain::{Axis, Domain};
use crate::error::{Error, Result};
use crate::model::TtFunction;
use crate::tt::{Core, TensorTrain};
use std::collections::HashSet;
use std::io::{Read, Write};
use std::path::Path;

/// Largest uncompressed zip entry that [`from_npz_bytes`] reads (16 GiB).
const MAX_ENTRY_BYTES: u64 = 1 << 34;

/// The zip entry of the metadata.
const META_ENTRY: &str = "metadata.json";

const KIND_UNIFORM: f64 = 0.0;
const KIND_CHEBYSHEV: f64 = 1.0;
const KIND_GAUSS_LEGENDRE: f64 = 2.0;
const KIND_POINTS: f64 = 3.0;
const KIND_DISCRETE: f64 = 4.0;

fn npz_err(msg: impl std::fmt::Display) -> Error {
    Error::Format(format!("npz: {msg}"))
}

/// Write `model` as an `.npz` file (layout in the module docs), atomically.
///
/// # Errors
/// [`Error::Io`] on write failure; [`Error::InvalidParam`] as [`to_npz_bytes`].
pub fn export_npz(model: &TtFunction, path: impl AsRef<Path>) -> Result<()> {
    super::write_atomic(path.as_ref(), &to_npz_bytes(model)?)
}

/// Read an `.npz` file written by [`export_npz`] or by numpy (see the module docs).
///
/// # Errors
/// [`Error::Io`] if the file cannot be read; [`Error::Format`] as [`from_npz_bytes`].
pub fn import_npz(path: impl AsRef<Path>) -> Result<TtFunction> {
    from_npz_bytes(&std::fs::read(path.as_ref())?)
}

/// The bytes of the `.npz` file [`export_npz`] writes.
///
/// # Errors
/// [`Error::Io`] if the zip writer fails (it writes to memory, so only on a bug);
/// [`Error::InvalidParam`] (`format`) for a model with basis axes, which `.npz` cannot
/// describe (its `axes.npy` has no basis kind; save such a model as `.ttm`).
pub fn to_npz_bytes(model: &TtFunction) -> Result<Vec<u8>> {
    if let Some(k) = model.domain().axes().iter().position(|a| a.is_basis()) {
        return Err(Error::param(
            "format",
            format!(
                "axis {k} is a basis axis, which .npz cannot describe; save the model as .ttm \
                 (or project it onto nodes first)"
            ),
        ));
    }
    let tt = model.tt();
    let mut zip = zip::ZipWriter::new(std::io::Cursor::new(Vec::new()));
    let mut add = |name: String, bytes: Vec<u8>| -> Result<()> {
        let opts = zip::write::SimpleFileOptions::default()
            .compression_method(zip::CompressionMethod::Stored)
            .large_file(bytes.len() as u64 >= u32::MAX as u64);
        zip.start_file(name, opts).map_err(zip_io)?;
        zip.write_all(&bytes)?;
        Ok(())
    };
    for k in 0..tt.ndim() {
        let c = tt.core(k);
        let mut data = vec![0.0; c.data.len()];
        for b in 0..c.r1 {
            for i in 0..c.n {
                for a in 0..c.r0 {
                    data[(a * c.n + i) * c.r1 + b] = c.at(a, i, b);
                }
            }
        }
        add(
            format!("core_{k}.npy"),
            npy_bytes_f64(&[c.r0, c.n, c.r1], &data)?,
        )?;
    }
    let mut axes = Vec::with_capacity(4 * tt.ndim());
    for (k, axis) in model.domain().axes().iter().enumerate() {
        let nodes = model.domain().nodes(k);
        add(
            format!("nodes_{k}.npy"),
            npy_bytes_f64(&[nodes.len()], nodes)?,
        )?;
        let kind = match axis {
            Axis::Uniform { .. } => KIND_UNIFORM,
            Axis::Chebyshev { .. } => KIND_CHEBYSHEV,
            Axis::GaussLegendre { .. } => KIND_GAUSS_LEGENDRE,
            Axis::Points(_) => KIND_POINTS,
            Axis::Discrete(_) => KIND_DISCRETE,
            Axis::Basis(_) => unreachable!("basis axes are refused above"),
        };
        let (lo, hi) = axis.bounds();
        axes.extend_from_slice(&[kind, lo, hi, axis.len() as f64]);
    }
    add("axes.npy".into(), npy_bytes_f64(&[tt.ndim(), 4], &axes)?)?;
    if !model.metadata().is_empty() {
        let json =
            serde_json::to_vec(model.metadata()).map_err(|e| npz_err(format!("metadata: {e}")))?;
        add(META_ENTRY.into(), json)?;
    }
    let cursor = zip.finish().map_err(zip_io)?;
    Ok(cursor.into_inner())
}

fn zip_io(e: zip::result::ZipError) -> Error {
    match e {
        zip::result::ZipError::Io(e) => Error::Io(e),
        e => npz_err(e),
    }
}

/// Parse the bytes of an `.npz` file (see the module docs for what is accepted).
///
/// # Errors
/// [`Error::Format`] if it is not a zip archive, lacks the cores, holds malformed arrays,
/// cores that do not chain or are not finite, or axes inconsistent with the cores.
pub fn from_npz_bytes(bytes: &[u8]) -> Result<TtFunction> {
    let mut zip = zip::ZipArchive::new(std::io::Cursor::new(bytes))
        .map_err(|e| npz_err(format!("not a zip archive ({e})")))?;
    let names: HashSet<String> = zip.file_names().map(str::to_string).collect();
    let prefix = if names.contains("core_0.npy") {
        "core_"
    } else if names.contains("arr_0.npy") {
        "arr_"
    } else {
        return Err(npz_err(
            "no core_0.npy (or arr_0.npy) entry: not a tensor train",
        ));
    };
    let d = (0..)
        .take_while(|k| names.contains(&format!("{prefix}{k}.npy")))
        .count();
    let mut read_raw = |name: &str| -> Result<Vec<u8>> {
        let mut f = zip
            .by_name(name)
            .map_err(|e| npz_err(format!("{name}: {e}")))?;
        let size = f.size();
        if size > MAX_ENTRY_BYTES {
            return Err(Error::TooLarge(format!(
                "npz entry {name} claims {size} bytes, more than {MAX_ENTRY_BYTES}"
            )));
        }
        let mut buf = Vec::with_capacity(size.min(1 << 26) as usize);
        (&mut f)
            .take(size + 1)
            .read_to_end(&mut buf)
            .map_err(|e| npz_err(format!("{name}: {e}")))?;
        if buf.len() as u64 != size {
            return Err(npz_err(format!(
                "{name}: entry holds {} bytes but its header says {size}",
                buf.len()
            )));
        }
        Ok(buf)
    };
    let mut read = |name: &str| -> Result<(Vec<usize>, Vec<f64>)> {
        parse_npy(&read_raw(name)?).map_err(|e| npz_err(format!("{name}: {e}")))
    };
    let mut cores = Vec::with_capacity(d);
    for k in 0..d {
        let name = format!("{prefix}{k}.npy");
        let (shape, c_data) = read(&name)?;
        let [r0, n, r1] = shape[..] else {
            return Err(npz_err(format!(
                "{name} has shape {shape:?}; a core must be 3-dimensional (r0, n, r1)"
            )));
        };
        if let Some(p) = c_data.iter().position(|v| !v.is_finite()) {
            return Err(npz_err(format!(
                "{name} holds a non-finite entry {} at flat position {p}",
                c_data[p]
            )));
        }
        let mut core = Core::zeros(r0, n, r1);
        for a in 0..r0 {
            for i in 0..n {
                for b in 0..r1 {
                    *core.at_mut(a, i, b) = c_data[(a * n + i) * r1 + b];
                }
            }
        }
        cores.push(core);
    }
    let tt = TensorTrain::from_cores(cores).map_err(|e| npz_err(format!("cores: {e}")))?;
    let params = if names.contains("axes.npy") {
        let (shape, a) = read("axes.npy")?;
        if shape != [d, 4] {
            return Err(npz_err(format!(
                "axes.npy has shape {shape:?}, expected ({d}, 4)"
            )));
        }
        Some(a)
    } else {
        None
    };
    let mut axes = Vec::with_capacity(d);
    for k in 0..d {
        let n = tt.modes()[k];
        let nodes_name = format!("nodes_{k}.npy");
        let nodes = if names.contains(&nodes_name) {
            let (shape, v) = read(&nodes_name)?;
            if shape != [n] {
                return Err(npz_err(format!(
                    "{nodes_name} has shape {shape:?}, but core {k} has mode {n}"
                )));
            }
            Some(v)
        } else {
            None
        };
        let axis = match &params {
            Some(p) => axis_from_row(k, &p[4 * k..4 * k + 4], nodes)?,
            None => match nodes {
                Some(v) => Axis::Points(v),
                None => Axis::Discrete(n),
            },
        };
        axis.validate()
            .map_err(|e| npz_err(format!("axis {k}: {e}")))?;
        axes.push(axis);
    }
    let domain = Domain::new(axes).map_err(|e| npz_err(format!("axes: {e}")))?;
    let mut model = TtFunction::new(tt, domain).map_err(|e| npz_err(e.to_string()))?;
    if names.contains(META_ENTRY) {
        let bytes = read_raw(META_ENTRY)?;
        let meta: std::collections::BTreeMap<String, String> = serde_json::from_slice(&bytes)
            .map_err(|e| npz_err(format!("{META_ENTRY}: not a JSON object of strings ({e})")))?;
        for (k, v) in meta {
            model
                .set_meta(k, v)
                .map_err(|e| npz_err(format!("{META_ENTRY}: {e}")))?;
        }
    }
    Ok(model)
}

/// Rebuild axis `k` from its `axes.npy` row `kind, lo, hi, n` and optional nodes.
fn axis_from_row(k: usize, row: &[f64], nodes: Option<Vec<f64>>) -> Result<Axis> {
    let (kind, lo, hi, nf) = (row[0], row[1], row[2], row[3]);
    if !(nf >= 1.0 && nf.fract() == 0.0 && nf <= crate::domain::MAX_AXIS_NODES as f64) {
        return Err(npz_err(format!(
            "axes.npy row {k}: node count {nf} is not a valid size"
        )));
    }
    let n = nf as usize;
    let axis = if kind == KIND_UNIFORM {
        Axis::Uniform { lo, hi, n }
    } else if kind == KIND_CHEBYSHEV {
        Axis::Chebyshev { lo, hi, n }
    } else if kind == KIND_GAUSS_LEGENDRE {
        Axis::GaussLegendre { lo, hi, n }
    } else if kind == KIND_POINTS {
        let p = nodes.ok_or_else(|| {
            npz_err(format!(
                "axis {k} has explicit points but there is no nodes_{k}.npy"
            ))
        })?;
        if p.len() != n {
            return Err(npz_err(format!(
                "nodes_{k}.npy has {} nodes but axes.npy says {n}",
                p.len()
            )));
        }
        return Ok(Axis::Points(p));
    } else if kind == KIND_DISCRETE {
        Axis::Discrete(n)
    } else {
        return Err(npz_err(format!(
            "axes.npy row {k}: unknown kind {kind} (0 uniform, 1 chebyshev, 2 gauss-legendre, \
             3 points, 4 discrete)"
        )));
    };
    axis.validate()
        .map_err(|e| npz_err(format!("axis {k}: {e}")))?;
    if let Some(v) = nodes {
        if v.len() != n {
            return Err(npz_err(format!(
                "nodes_{k}.npy has {} nodes but axes.npy says {n}",
                v.len()
            )));
        }
        // The nodes were computed by the same formulas when written; allow for a writer
        // that computed them independently, to a few ulps of the interval's scale.
        let scale = lo.abs().max(hi.abs()).max(f64::MIN_POSITIVE);
        let tol = 64.0 * f64::EPSILON * scale;
        let expect = axis.nodes();
        if let Some(i) = (0..n).find(|&i| (v[i] - expect[i]).abs() > tol) {
            return Err(npz_err(format!(
                "nodes_{k}.npy node {i} = {} disagrees with the axis in axes.npy ({})",
                v[i], expect[i]
            )));
        }
    }
    Ok(axis)
}
