//! Error classification. A [`UsageError`] is bad usage (invalid arguments); every other
//! error is a failure while running. `main` turns the two into exit codes 2 and 1, and a
//! closed stdout ([`StdoutClosed`]) into a quiet exit 0; nothing else decides exit codes.

use std::fmt;

/// Invalid arguments (exit code 2), with a message that names the flag.
#[derive(Debug)]
pub struct UsageError(pub String);

impl fmt::Display for UsageError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for UsageError {}

/// A [`UsageError`] as an `anyhow` error.
pub fn usage(msg: impl Into<String>) -> anyhow::Error {
    anyhow::Error::new(UsageError(msg.into()))
}

/// Library errors that come from the caller's arguments (a parameter out of range, shapes
/// that do not fit, an invalid expression) are usage errors; the others (I/O, file format,
/// non-finite function values, numerical failures) are failures while running.
pub fn lib_err(e: tensortrain::Error) -> anyhow::Error {
    match e {
        tensortrain::Error::InvalidParam { .. }
        | tensortrain::Error::Shape(_)
        | tensortrain::Error::OutOfDomain(_)
        | tensortrain::Error::TooLarge(_)
        | tensortrain::Error::Expr(_) => usage(e.to_string()),
        other => anyhow::Error::new(other),
    }
}

/// Pairs (library parameter, command-line flag) for [`lib_err_as`]: `("kick_rank",
/// "--kick-rank")`.
pub type Flags = [(&'static str, &'static str)];

/// As [`lib_err`], naming the command's flags instead of the library's parameters: each
/// parameter of `flags` that the message quotes (`` `kick_rank` ``) becomes its flag
/// (`` `--kick-rank` ``), so that "lower `count`" reads "lower `--samples`" in `tt optimize`.
pub fn lib_err_as(e: tensortrain::Error, flags: &Flags) -> anyhow::Error {
    name_flags(lib_err(e), flags)
}

/// As [`lib_err_as`], for the robotics crate's errors.
pub fn rob_err_as(e: robotics::Error, flags: &Flags) -> anyhow::Error {
    name_flags(rob_err(e), flags)
}

fn name_flags(e: anyhow::Error, flags: &Flags) -> anyhow::Error {
    match e.downcast::<UsageError>() {
        Ok(UsageError(msg)) => usage(flags.iter().fold(msg, |m, (param, flag)| {
            m.replace(&format!("`{param}`"), &format!("`{flag}`"))
        })),
        Err(other) => other,
    }
}

/// As [`lib_err`], for the robotics crate's errors (which may wrap a library error).
pub fn rob_err(e: robotics::Error) -> anyhow::Error {
    match e {
        robotics::Error::InvalidParam { .. }
        | robotics::Error::Shape(_)
        | robotics::Error::Robot(_) => usage(e.to_string()),
        robotics::Error::Tt(t) => lib_err(t),
        other => anyhow::Error::new(other),
    }
}

/// Stdout was closed by the reader (`tt info m.ttm | head`): a normal end of output.
#[derive(Debug)]
pub struct StdoutClosed;

impl fmt::Display for StdoutClosed {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str("stdout was closed")
    }
}

impl std::error::Error for StdoutClosed {}

#[cfg(test)]
mod tests {
    use super::*;

    fn is_usage(e: &anyhow::Error) -> bool {
        e.downcast_ref::<UsageError>().is_some()
    }

    #[test]
    fn argument_errors_are_usage_and_the_rest_are_failures() {
        let expr = tensortrain::func::expr::Expr::parse("x0 +", 1).unwrap_err();
        assert!(is_usage(&lib_err(tensortrain::Error::param("tol", "bad"))));
        assert!(is_usage(&lib_err(tensortrain::Error::shape("bad"))));
        assert!(is_usage(&lib_err(expr.into())));
        assert!(!is_usage(&lib_err(tensortrain::Error::Format(
            "bad".into()
        ))));
        assert!(is_usage(&rob_err(robotics::Error::param("dim", "bad"))));
        assert!(is_usage(&rob_err(tensortrain::Error::shape("bad").into())));
        assert!(!is_usage(&rob_err(
            tensortrain::Error::Linalg("bad".into()).into()
        )));
    }

    #[test]
    fn library_parameters_are_named_by_their_flags() {
        let flags = [("count", "--samples"), ("grid", "--grid")];
        let big = tensortrain::memory::check_within("count", 2 << 30, 1 << 30).unwrap_err();
        let e = lib_err_as(big, &flags);
        assert!(is_usage(&e));
        let msg = e.to_string();
        assert!(
            msg.contains("`--samples` needs about 2.0 GiB") && msg.contains("lower `--samples`"),
            "{msg}"
        );
        assert!(
            msg.contains("1.0 GiB") && msg.contains("--max-memory"),
            "{msg}"
        );
        // Only quoted names are replaced, and failures keep their type.
        let e = lib_err_as(tensortrain::Error::param("grid_count", "gridded"), &flags);
        assert!(e.to_string().contains("`grid_count`: gridded"), "{e}");
        let io = lib_err_as(tensortrain::Error::Format("`count`".into()), &flags);
        assert!(!is_usage(&io) && io.to_string().contains("`count`"));
        let e = rob_err_as(robotics::Error::param("count", "bad"), &flags);
        assert!(is_usage(&e) && e.to_string().contains("`--samples`"), "{e}");
    }
}
