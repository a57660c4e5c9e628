//! Model files of the robot pipelines tagged with their kind and their problem's
//! description (IK and planning models), so a file is self-contained and a model of the
//! wrong kind is refused by name.

use super::pipeline::META_KIND;
use crate::error::{Error, Result};
use serde::Serialize;
use tensortrain::ttgo::pipeline::TtgoModel;

/// A built model tagged with its kind and its problem's description (so the file is
/// self-contained): `kind` under [`META_KIND`], `spec` as JSON under `key`.
pub(super) fn tag_model(
    model: TtgoModel,
    kind: &str,
    key: &str,
    spec: &impl Serialize,
    task_dims: usize,
) -> Result<TtgoModel> {
    let f = model
        .into_function()
        .with_meta(META_KIND, kind)?
        .with_meta(
            key,
            serde_json::to_string(spec)
                .map_err(|e| Error::robot(format!("cannot record the problem: {e}")))?,
        )?;
    Ok(TtgoModel::from_function(f, Some(task_dims))?)
}

/// An error unless `f` was written as a model of `kind` (`command` names the command that
/// writes those, for the message).
pub(super) fn check_kind(
    f: &tensortrain::TtFunction,
    what: &str,
    kind: &str,
    command: &str,
) -> Result<()> {
    if f.meta(META_KIND) == Some(kind) {
        return Ok(());
    }
    Err(Error::robot(format!(
        "{what} is not a model of `{command}` (kind `{kind}`{}); give a model from `{command} \
         --output`",
        f.meta(META_KIND)
            .map(|k| format!("; its kind is `{k}`"))
            .unwrap_or_default()
    )))
}

/// The description stored under `key` of a tagged model.
pub(super) fn read_spec<T: serde::de::DeserializeOwned>(
    f: &tensortrain::TtFunction,
    key: &str,
    what: &str,
) -> Result<T> {
    serde_json::from_str(f.meta(key).unwrap_or(""))
        .map_err(|e| Error::robot(format!("{what}: unreadable problem description: {e}")))
}
