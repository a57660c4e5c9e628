//! The TTPI metadata of a saved policy or value model: the system's name and parameters,
//! the state dimension and the beam, so a file loads with its system. Re-exported from
//! [`super::policy`].

use super::checkpoint::META_ROLE;
use super::policy::{META_BEAM, META_PARAM, META_STATE_DIM, META_SYSTEM};
use super::system::{system_by_name, System};
use crate::error::{Error, Result};
use tensortrain::{Axis, TtFunction};

/// Write the TTPI metadata (system, parameters, state dimension, beam) into a model.
///
/// # Errors
/// Only for reserved keys (none are used).
pub fn tag_model(m: &mut TtFunction, sys: &dyn System, ds: usize, beam: usize) -> Result<()> {
    m.set_meta(META_SYSTEM, sys.name())?;
    m.set_meta(META_STATE_DIM, ds.to_string())?;
    m.set_meta(META_BEAM, beam.to_string())?;
    for (k, v) in sys.params() {
        m.set_meta(format!("{META_PARAM}{k}"), v)?;
    }
    Ok(())
}

/// The system a tagged model was made for, its state dimension and beam, after checking
/// that the model's axes fit the system (`what` names the file's role in messages).
///
/// # Errors
/// [`Error::InvalidParam`] (`policy`) naming what does not fit.
pub fn system_of(m: &TtFunction, what: &str) -> Result<(Box<dyn System>, usize, usize)> {
    let bad = |msg: String| Error::param("policy", format!("the {what} file {msg}"));
    let name = m.meta(META_SYSTEM).ok_or_else(|| {
        bad(format!(
            "has no '{META_SYSTEM}' entry: it is not a TTPI model"
        ))
    })?;
    // The value beside a policy (`P.value.ttm`) has the same tags; it was refused for its
    // axes only.
    if m.meta(META_ROLE) == Some("value") {
        return Err(bad(format!(
            "is the value function of a `{name}` run ({META_ROLE} = value), not a policy: \
             give the policy file beside it (P.ttm for P.value.ttm)"
        )));
    }
    let actuators = match m.meta(&format!("{META_PARAM}actuators")) {
        None => None,
        Some(v) => Some(
            v.parse::<usize>()
                .map_err(|_| bad(format!("has actuators = '{v}', not a count")))?,
        ),
    };
    let sys = system_by_name(name, actuators)
        .map_err(|e| bad(format!("names a system that cannot be built: {e}")))?;
    let num = |key: &str| -> Result<usize> {
        let v = m
            .meta(key)
            .ok_or_else(|| bad(format!("has no '{key}' entry")))?;
        v.parse::<usize>()
            .map_err(|_| bad(format!("has {key} = '{v}', not a count")))
    };
    let ds = num(META_STATE_DIM)?;
    let beam = num(META_BEAM)?;
    let axes = m.domain().axes();
    let want: Vec<&Axis> = sys.state_axes().iter().chain(sys.action_axes()).collect();
    if ds != sys.state_axes().len() || axes.len() != want.len() {
        return Err(bad(format!(
            "has {} axes with {ds} state axes, system '{name}' has {} state and {} action axes",
            axes.len(),
            sys.state_axes().len(),
            sys.action_axes().len()
        )));
    }
    for (k, (a, w)) in axes.iter().zip(want).enumerate() {
        let same = a.is_discrete() == w.is_discrete()
            && if a.is_discrete() {
                a.len() == w.len()
            } else {
                a.bounds() == w.bounds()
            };
        if !same {
            return Err(bad(format!(
                "has axis {k} = {a:?}, system '{name}' needs {w:?} (any node count)"
            )));
        }
    }
    Ok((sys, ds, beam))
}
