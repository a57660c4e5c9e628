//! Checkpoints: a TTPI run's [`TtpiState`] in two model files.
//!
//! `P.ttm` is the policy (the advantage model with the metadata of [`super::policy`]: system
//! name and parameters, state dimension, beam) plus the iteration count and elapsed
//! seconds; `P.value.ttm` beside it holds the value (absent at iteration 0). Both are written
//! to temporary files first and renamed, the value first, so that an interrupted write
//! leaves the previous checkpoint whole.
//!
//! Each file also carries the final pivots of the cross that made it (`ttpi.pivots`, JSON
//! `{"left": [I_1, .., I_{d-1}], "right": [J_1, .., J_{d-1}]}`, each set a list of index
//! lists), where the next iteration's cross starts: a resumed run repeats the uninterrupted
//! run bit for bit. A checkpoint without them (iteration 0, or written before they were
//! kept) resumes from the pivots of its TTs instead, deterministic but not the same bytes.

use super::policy::{system_of, tag_model};
use super::system::System;
use super::train::TtpiState;
use crate::error::{Error, Result};
use std::path::{Path, PathBuf};
use tensortrain::cross::Pivots;
use tensortrain::TtFunction;

/// Metadata key of the completed iterations.
pub const META_ITERATION: &str = "ttpi.iteration";
/// Metadata key of the elapsed seconds.
pub const META_SECONDS: &str = "ttpi.seconds";
/// Metadata key of the discount.
pub const META_GAMMA: &str = "ttpi.gamma";
/// Metadata key of a model's role (`policy` or `value`).
pub const META_ROLE: &str = "ttpi.role";
/// Metadata key of the final pivots of the cross that made the model (see the module docs).
pub const META_PIVOTS: &str = "ttpi.pivots";

fn pivots_json(p: &Pivots) -> String {
    let d = p.ndim();
    let left: Vec<&[Vec<usize>]> = (1..d).map(|k| p.left(k)).collect();
    let right: Vec<&[Vec<usize>]> = (1..d).map(|k| p.right(k)).collect();
    serde_json::json!({ "left": left, "right": right }).to_string()
}

/// The pivots of `m`'s metadata entry, checked against its grid (`None` without an entry).
fn pivots_of(m: &TtFunction, path: &Path) -> Result<Option<Pivots>> {
    let Some(text) = m.meta(META_PIVOTS) else {
        return Ok(None);
    };
    #[derive(serde::Deserialize)]
    struct Sets {
        left: Vec<Vec<Vec<usize>>>,
        right: Vec<Vec<Vec<usize>>>,
    }
    let bad = |why: String| {
        Error::param(
            "policy",
            format!(
                "'{}' has an invalid '{META_PIVOTS}' entry ({why}): the file is damaged",
                path.display()
            ),
        )
    };
    let sets: Sets = serde_json::from_str(text).map_err(|e| bad(e.to_string()))?;
    Pivots::new(m.tt().modes(), sets.left, sets.right)
        .map(Some)
        .map_err(|e| bad(e.to_string()))
}

/// `P.ttm` -> `P.{suffix}.ttm` beside it.
fn beside(policy: &Path, suffix: &str) -> PathBuf {
    let stem = policy
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    policy.with_file_name(format!("{stem}.{suffix}.ttm"))
}

/// The value file beside a policy file: `P.ttm` -> `P.value.ttm`.
pub fn value_path(policy: &Path) -> PathBuf {
    beside(policy, "value")
}

/// Where the best iteration's policy is kept beside the checkpoint (`tt ttpi train
/// --keep-best`, Python's `keep_best=True`): `P.ttm` -> `P.best.ttm` (its value in
/// `P.best.value.ttm`).
pub fn best_path(policy: &Path) -> PathBuf {
    beside(policy, "best")
}

fn tagged(
    m: &TtFunction,
    sys: &dyn System,
    ds: usize,
    beam: usize,
    st: &TtpiState,
    gamma: f64,
    role: &str,
) -> Result<TtFunction> {
    let mut m = m.clone();
    tag_model(&mut m, sys, ds, beam)?;
    m.set_meta(META_ITERATION, st.iteration.to_string())?;
    m.set_meta(META_SECONDS, format!("{:.17e}", st.seconds))?;
    m.set_meta(META_GAMMA, format!("{gamma:.17e}"))?;
    m.set_meta(META_ROLE, role)?;
    Ok(m)
}

fn with_pivots(mut m: TtFunction, pivots: Option<&Pivots>) -> Result<TtFunction> {
    if let Some(p) = pivots {
        m.set_meta(META_PIVOTS, pivots_json(p))?;
    }
    Ok(m)
}

fn write_atomic(m: &TtFunction, path: &Path) -> Result<()> {
    let mut tmp = path.as_os_str().to_owned();
    tmp.push(".tmp");
    let tmp = PathBuf::from(tmp);
    m.save(&tmp)?;
    std::fs::rename(&tmp, path).map_err(tensortrain::Error::from)?;
    Ok(())
}

/// Write a checkpoint (see the module docs).
///
/// # Errors
/// [`Error::Tt`] for a file that cannot be written.
pub fn save_checkpoint(
    path: &Path,
    sys: &dyn System,
    beam: usize,
    gamma: f64,
    st: &TtpiState,
) -> Result<()> {
    let ds = sys.state_axes().len();
    if let Some(v) = &st.value {
        write_atomic(
            &with_pivots(
                tagged(v, sys, ds, beam, st, gamma, "value")?,
                st.value_pivots.as_ref(),
            )?,
            &value_path(path),
        )?;
    }
    write_atomic(
        &with_pivots(
            tagged(&st.advantage, sys, ds, beam, st, gamma, "policy")?,
            st.advantage_pivots.as_ref(),
        )?,
        path,
    )
}

/// Read a checkpoint: the system (built from the file's name and parameters), the state,
/// the beam width.
///
/// # Errors
/// [`Error::Tt`] for an unreadable or corrupt file (the library names what is wrong);
/// [`Error::InvalidParam`] (`policy`) for a file that is not a TTPI checkpoint, a value file
/// missing or of another system or iteration.
pub fn load_checkpoint(path: &Path) -> Result<(Box<dyn System>, TtpiState, usize)> {
    let a = TtFunction::load(path)?;
    let (sys, _, beam) = system_of(&a, "checkpoint")?;
    let bad = |msg: String| Error::param("policy", msg);
    let iteration: usize = a
        .meta(META_ITERATION)
        .and_then(|v| v.parse().ok())
        .ok_or_else(|| {
            bad(format!(
                "'{}' has no valid '{META_ITERATION}' entry: not a checkpoint",
                path.display()
            ))
        })?;
    let seconds: f64 = a
        .meta(META_SECONDS)
        .and_then(|v| v.parse().ok())
        .ok_or_else(|| {
            bad(format!(
                "'{}' has no valid '{META_SECONDS}' entry",
                path.display()
            ))
        })?;
    let value = if iteration == 0 {
        None
    } else {
        let vp = value_path(path);
        let v = TtFunction::load(&vp).map_err(|e| {
            bad(format!(
                "the value file '{}' of checkpoint '{}' cannot be read: {e}",
                vp.display(),
                path.display()
            ))
        })?;
        let same = v.meta(super::policy::META_SYSTEM) == Some(sys.name())
            && v.meta(META_ITERATION) == a.meta(META_ITERATION)
            && v.meta(META_ROLE) == Some("value")
            && v.ndim() == sys.state_axes().len();
        if !same {
            return Err(bad(format!(
                "the value file '{}' does not belong to checkpoint '{}' (system, iteration or role differ)",
                vp.display(),
                path.display()
            )));
        }
        let pivots = pivots_of(&v, &vp)?;
        let mut v = v.with_interp(tensortrain::Interp::Cubic);
        v.remove_meta(META_PIVOTS);
        Some((v, pivots))
    };
    let (value, value_pivots) = value.map_or((None, None), |(v, p)| (Some(v), p));
    let advantage_pivots = pivots_of(&a, path)?;
    let mut advantage = a.with_interp(tensortrain::Interp::Cubic);
    for k in [
        META_ITERATION,
        META_SECONDS,
        META_GAMMA,
        META_ROLE,
        META_PIVOTS,
    ] {
        advantage.remove_meta(k);
    }
    Ok((
        sys,
        TtpiState {
            iteration,
            seconds,
            value,
            advantage,
            value_pivots,
            advantage_pivots,
        },
        beam,
    ))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ttpi::{train, Pendulum, TtpiParams, TtpiStop};
    use std::ops::ControlFlow;

    fn small() -> TtpiParams {
        TtpiParams::for_system("pendulum")
            .value_sweeps(2)
            .test_starts(0)
            .max_iterations(2)
    }

    #[test]
    fn a_resumed_run_continues_where_the_checkpoint_stopped() {
        let dir = std::env::temp_dir().join(format!("ttpi-ckpt-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("p.ttm");
        let sys = Pendulum::new();
        let grid = Some((16, 9));
        let p = small();
        let mut saves = 0;
        let rep = train(&sys, &p, grid, None, &mut |_, st| {
            save_checkpoint(&path, &sys, p.beam, p.gamma, st).unwrap();
            saves += 1;
            ControlFlow::Continue(())
        })
        .unwrap();
        assert_eq!((rep.stop, saves), (TtpiStop::MaxIterations, 2));
        let (s2, st, beam) = load_checkpoint(&path).unwrap();
        assert_eq!((s2.name(), st.iteration, beam), ("pendulum", 2, p.beam));
        assert_eq!(st.advantage.tt(), rep.state.advantage.tt());
        assert_eq!(
            st.value.as_ref().unwrap().tt(),
            rep.state.value.as_ref().unwrap().tt()
        );
        // Resuming with a budget already spent returns at once with the same state.
        let r2 = train(&sys, &p, grid, Some(st.clone()), &mut |_, _| {
            ControlFlow::Continue(())
        })
        .unwrap();
        assert_eq!((r2.stop, r2.history.len()), (TtpiStop::MaxIterations, 0));
        // One more iteration continues the count.
        let r3 = train(
            &sys,
            &p.clone().max_iterations(3),
            grid,
            Some(st),
            &mut |_, _| ControlFlow::Continue(()),
        )
        .unwrap();
        assert_eq!(r3.history.len(), 1);
        assert_eq!(r3.history[0].iteration, 3);
        assert!(r3.history[0].delta.is_finite());
        // Another grid is refused.
        let (_, st, _) = load_checkpoint(&path).unwrap();
        let e = train(&sys, &p, Some((12, 9)), Some(st), &mut |_, _| {
            ControlFlow::Continue(())
        })
        .unwrap_err()
        .to_string();
        assert!(e.contains("grids differ"), "{e}");
        // A corrupt policy file and a missing value file are errors, not panics.
        let bytes = std::fs::read(&path).unwrap();
        let bad = dir.join("bad.ttm");
        std::fs::write(&bad, &bytes[..bytes.len() / 2]).unwrap();
        assert!(load_checkpoint(&bad).is_err());
        std::fs::write(&bad, &bytes).unwrap();
        let e = load_checkpoint(&bad).unwrap_err().to_string();
        assert!(e.contains("value file"), "{e}");
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn a_resumed_run_is_the_uninterrupted_run_bit_for_bit() {
        let dir = std::env::temp_dir().join(format!("ttpi-resume-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("p.ttm");
        let sys = Pendulum::new();
        let grid = Some((16, 9));
        let p = small().max_iterations(4);
        let whole = train(&sys, &p, grid, None, &mut |_, st| {
            if st.iteration == 2 {
                save_checkpoint(&path, &sys, p.beam, p.gamma, st).unwrap();
            }
            ControlFlow::Continue(())
        })
        .unwrap();
        let (_, st, _) = load_checkpoint(&path).unwrap();
        assert!(st.value_pivots.is_some() && st.advantage_pivots.is_some());
        let resumed = train(&sys, &p, grid, Some(st.clone()), &mut |_, _| {
            ControlFlow::Continue(())
        })
        .unwrap();
        assert_eq!(resumed.history.len(), 2);
        assert_eq!(resumed.state.advantage.tt(), whole.state.advantage.tt());
        assert_eq!(
            resumed.state.value.as_ref().unwrap().tt(),
            whole.state.value.as_ref().unwrap().tt()
        );
        assert_eq!(resumed.state.value_pivots, whole.state.value_pivots);
        assert_eq!(resumed.state.advantage_pivots, whole.state.advantage_pivots);
        // Without the pivots (an older checkpoint) the run still resumes, from the TTs.
        let old = TtpiState {
            value_pivots: None,
            advantage_pivots: None,
            ..st
        };
        let r = train(&sys, &p, grid, Some(old), &mut |_, _| {
            ControlFlow::Continue(())
        })
        .unwrap();
        assert_eq!(r.history.len(), 2);
        // (Which is another run: the pivots are what makes the bytes the same.)
        assert_ne!(r.state.advantage.tt(), whole.state.advantage.tt());
        // A damaged pivots entry is named.
        let mut m = TtFunction::load(&path).unwrap();
        m.set_meta(META_PIVOTS, "{\"left\": [[[99]]], \"right\": []}")
            .unwrap();
        m.save(&path).unwrap();
        let e = load_checkpoint(&path).unwrap_err().to_string();
        assert!(e.contains(META_PIVOTS) && e.contains("damaged"), "{e}");
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn budgets_and_observers_stop_a_run_with_a_reason() {
        let sys = Pendulum::new();
        let grid = Some((12, 7));
        let r = train(&sys, &small().max_seconds(1e-9), grid, None, &mut |_, _| {
            ControlFlow::Continue(())
        })
        .unwrap();
        assert_eq!((r.stop, r.history.len()), (TtpiStop::MaxSeconds, 1));
        let r = train(&sys, &small(), grid, None, &mut |_, _| {
            ControlFlow::Break(())
        })
        .unwrap();
        assert_eq!((r.stop, r.history.len()), (TtpiStop::Observer, 1));
        let r = train(
            &sys,
            &small().max_iterations(50).convergence(0.5),
            grid,
            None,
            &mut |_, _| ControlFlow::Continue(()),
        )
        .unwrap();
        assert_eq!(r.stop, TtpiStop::Converged);
        let last = r.history.last().unwrap();
        assert!(last.delta <= 0.5 && r.history.iter().rev().skip(1).all(|h| h.delta > 0.5));
        assert!(train(&sys, &small().gamma(1.0), grid, None, &mut |_, _| {
            ControlFlow::Continue(())
        })
        .is_err());
    }
}
