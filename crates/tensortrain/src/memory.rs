//! Memory budgets: every allocation whose size comes from the user (a grid, a sample count,
//! a validation set, the cross cache) is checked against a limit before it is made, so an
//! absurd size is a clear [`Error::TooLarge`] that names the parameter, the estimate and the
//! limit, never an abort in the allocator.
//!
//! The limit is process-wide ([`limit`], [`set_limit`]); its default is
//! [`DEFAULT_RAM_FRACTION`] of the machine's physical memory (read from `/proc/meminfo` on
//! Linux; [`FALLBACK_LIMIT`] where that is not available), or of the process's address-space
//! limit (`ulimit -v`) where that is smaller: an allocation above that limit fails, however
//! much memory the machine has. Algorithms with a budget of their
//! own (such as [`crate::cross::CrossParams::max_memory`]) use it in place of the global one.

use crate::error::{Error, Result};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::OnceLock;

/// Fraction of physical memory allowed by default: enough for any sensible job, while a
/// mistyped size fails at once instead of driving the machine into swap.
pub const DEFAULT_RAM_FRACTION: f64 = 0.5;

/// The default limit where physical memory cannot be read: 4 GiB.
pub const FALLBACK_LIMIT: usize = 4 << 30;

/// 0 means "not set": use the default.
static LIMIT: AtomicUsize = AtomicUsize::new(0);

/// Physical memory in bytes, when the operating system tells (`MemTotal` of `/proc/meminfo`).
pub fn physical_memory() -> Option<usize> {
    static RAM: OnceLock<Option<usize>> = OnceLock::new();
    *RAM.get_or_init(|| {
        let text = std::fs::read_to_string("/proc/meminfo").ok()?;
        let line = text.lines().find(|l| l.starts_with("MemTotal:"))?;
        let kib: usize = line.split_whitespace().nth(1)?.parse().ok()?;
        kib.checked_mul(1024)
    })
}

/// The soft address-space limit of this process in bytes (`ulimit -v`, the `Max address
/// space` line of `/proc/self/limits`, read once), when there is one.
pub fn address_space_limit() -> Option<usize> {
    static AS: OnceLock<Option<usize>> = OnceLock::new();
    *AS.get_or_init(|| {
        let text = std::fs::read_to_string("/proc/self/limits").ok()?;
        parse_address_space_limit(&text)
    })
}

fn parse_address_space_limit(limits: &str) -> Option<usize> {
    let line = limits
        .lines()
        .find(|l| l.starts_with("Max address space"))?;
    line["Max address space".len()..]
        .split_whitespace()
        .next()?
        .parse()
        .ok()
}

/// The default limit: [`DEFAULT_RAM_FRACTION`] of the smaller of [`physical_memory`] and
/// [`address_space_limit`] (the address space also holds the program, its thread stacks and
/// the allocator's reserves), or of [`FALLBACK_LIMIT`] when neither is known.
pub fn default_limit() -> usize {
    let cap = match (physical_memory(), address_space_limit()) {
        (Some(a), Some(b)) => a.min(b),
        (Some(a), None) | (None, Some(a)) => a,
        (None, None) => return FALLBACK_LIMIT,
    };
    ((cap as f64 * DEFAULT_RAM_FRACTION) as usize).max(1)
}

/// The process-wide limit in bytes.
pub fn limit() -> usize {
    match LIMIT.load(Ordering::Relaxed) {
        0 => default_limit(),
        b => b,
    }
}

/// Set the process-wide limit (`None`: back to [`default_limit`]).
///
/// # Errors
/// [`Error::InvalidParam`] (`max_memory`) for a limit of 0 bytes.
pub fn set_limit(bytes: Option<usize>) -> Result<()> {
    match bytes {
        Some(0) => Err(Error::param(
            "max_memory",
            "the memory limit must be > 0 bytes",
        )),
        Some(b) => {
            LIMIT.store(b, Ordering::Relaxed);
            Ok(())
        }
        None => {
            LIMIT.store(0, Ordering::Relaxed);
            Ok(())
        }
    }
}

/// `a * b * ...` in bytes, saturating at `usize::MAX` (an estimate that overflows is too
/// large for any limit).
pub fn bytes(factors: &[usize]) -> usize {
    factors
        .iter()
        .try_fold(1usize, |acc, &f| acc.checked_mul(f))
        .unwrap_or(usize::MAX)
}

/// Check an allocation of `estimate` bytes, made for parameter `name`, against `limit` bytes.
///
/// # Errors
/// [`Error::TooLarge`] naming the parameter, the estimate, the limit and the remedy.
pub fn check_within(name: &str, estimate: usize, limit: usize) -> Result<()> {
    if estimate > limit {
        // A saturated estimate is a bound, not an approximation.
        let need = if estimate == usize::MAX {
            human(estimate)
        } else {
            format!("about {}", human(estimate))
        };
        return Err(Error::TooLarge(format!(
            "`{name}` needs {need} but the memory limit is {}: lower `{name}`, or raise the \
             limit (max_memory, `--max-memory` on the command line)",
            human(limit)
        )));
    }
    Ok(())
}

/// [`check_within`] the process-wide [`limit`].
///
/// # Errors
/// As [`check_within`].
pub fn check(name: &str, estimate: usize) -> Result<()> {
    check_within(name, estimate, limit())
}

/// A byte count for people: `1.5 GiB`, `12 MiB`, `640 B`.
pub fn human(b: usize) -> String {
    if b == usize::MAX {
        return "more than 16 EiB".into();
    }
    const UNITS: [&str; 6] = ["B", "KiB", "MiB", "GiB", "TiB", "PiB"];
    let mut v = b as f64;
    let mut u = 0;
    while v >= 1024.0 && u + 1 < UNITS.len() {
        v /= 1024.0;
        u += 1;
    }
    if u == 0 {
        format!("{b} B")
    } else if v < 10.0 {
        format!("{v:.1} {}", UNITS[u])
    } else {
        format!("{v:.0} {}", UNITS[u])
    }
}

/// Parse a size such as `512M`, `4G`, `1.5GiB`, `2e9` or `1000000` (bytes; K/M/G/T are powers
/// of 1024, with or without `iB`/`B`).
///
/// # Errors
/// [`Error::InvalidParam`] (`max_memory`) naming the text that is not a size.
pub fn parse_size(s: &str) -> Result<usize> {
    let t = s.trim();
    let bad = || {
        Error::param(
            "max_memory",
            format!("'{s}' is not a size: give bytes, or a number with K, M, G or T (e.g. 8G)"),
        )
    };
    let lower = t.to_ascii_lowercase();
    let stripped = lower
        .strip_suffix("ib")
        .or_else(|| lower.strip_suffix('b'))
        .unwrap_or(&lower);
    let (num, mult) = match stripped.chars().last() {
        Some('k') => (&stripped[..stripped.len() - 1], 1u64 << 10),
        Some('m') => (&stripped[..stripped.len() - 1], 1 << 20),
        Some('g') => (&stripped[..stripped.len() - 1], 1 << 30),
        Some('t') => (&stripped[..stripped.len() - 1], 1 << 40),
        _ => (stripped, 1),
    };
    let v: f64 = num.trim().parse().map_err(|_| bad())?;
    let total = v * mult as f64;
    if !(total.is_finite() && total >= 1.0) || total >= usize::MAX as f64 {
        return Err(bad());
    }
    Ok(total as usize)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sizes_parse_and_print() {
        assert_eq!(parse_size("512").unwrap(), 512);
        assert_eq!(parse_size("4K").unwrap(), 4096);
        assert_eq!(parse_size("8G").unwrap(), 8 << 30);
        assert_eq!(parse_size("1.5GiB").unwrap(), 3 << 29);
        assert_eq!(parse_size("2e3").unwrap(), 2000);
        assert_eq!(parse_size(" 3mb ").unwrap(), 3 << 20);
        for bad in ["", "G", "-1", "0", "nan", "1e400", "12X", "inf"] {
            assert!(parse_size(bad).is_err(), "{bad}");
        }
        assert_eq!(human(640), "640 B");
        assert_eq!(human(3 << 29), "1.5 GiB");
        assert_eq!(human(12 << 20), "12 MiB");
    }

    #[test]
    fn checks_name_the_parameter_and_the_limit() {
        assert!(check_within("count", 10, 10).is_ok());
        let e = check_within("count", 11 << 30, 1 << 30)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("`count`") && e.contains("11 GiB") && e.contains("1.0 GiB"),
            "{e}"
        );
        assert_eq!(bytes(&[usize::MAX, 2]), usize::MAX);
        assert_eq!(bytes(&[3, 4, 8]), 96);
    }

    #[test]
    fn default_limit_is_a_fraction_of_ram() {
        let l = default_limit();
        assert!(l > 0);
        if let Some(ram) = physical_memory() {
            assert!(l <= ram);
        }
        if let Some(vm) = address_space_limit() {
            assert!(l <= vm);
        }
    }

    #[test]
    fn the_address_space_limit_is_read_from_proc_limits() {
        let unlimited =
            "Limit                     Soft Limit           Hard Limit           Units\n\
            Max stack size            8388608              unlimited            bytes\n\
            Max address space         unlimited            unlimited            bytes\n";
        assert_eq!(parse_address_space_limit(unlimited), None);
        let limited = "Max address space         8192000000           unlimited            bytes\n";
        assert_eq!(parse_address_space_limit(limited), Some(8_192_000_000));
        assert_eq!(
            parse_address_space_limit("Max open files 1024 1024 files"),
            None
        );
    }
}
