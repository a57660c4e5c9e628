//! End-to-end tests of what every subcommand shares: help, and exit codes decided in one
//! place (bad usage is 2, a failure while running is 1) with messages that say what is wrong.

mod common;

use common::{tt, words, Scratch};

#[test]
fn help_everywhere() {
    let s = Scratch::new("help");
    for sub in [
        "cross",
        "demo",
        "info",
        "eval",
        "round",
        "convert",
        "functions",
        "sample",
        "optimize",
        "plot",
        "search",
        "benchmark",
        "ergodic",
    ] {
        assert!(s.ok(&format!("{sub} --help")).contains("Usage"), "{sub}");
    }
    s.ok("--help");
}

#[test]
fn ergodic_subcommands_have_help() {
    let s = Scratch::new("ergodic-help");
    for sub in ["run", "bench", "compare"] {
        assert!(
            s.ok(&format!("ergodic {sub} --help")).contains("Usage"),
            "{sub}"
        );
    }
}

#[test]
fn bad_input_gets_clear_errors_and_exit_codes() {
    let s = Scratch::new("bad");
    s.usage_each(
        "cross --output {m}",
        &[
            ("--expr 'x0 +' --dim 1", "expr"),
            ("--expr x3 --dim 2", "x3"),
            ("--expr x0 --dim 1 --bounds 1:-1", "bounds"),
            ("--expr x0 --dim 2 --grid 3 --grid 4 --grid 5", "--grid"),
            ("--function nosuch --dim 2", "nosuch"),
            ("--expr x0 --dim 1 --tol -1", "tol"),
        ],
    );
    // A non-finite value from the user's expression names the point.
    s.fails(
        "cross --expr log(x0) --dim 1 --bounds -1:1 --output {m}",
        &["point"],
    );
    // Corrupt and missing model files.
    std::fs::write(s.path("corrupt.ttm"), b"definitely not a model").unwrap();
    s.fails("info {dir}/corrupt.ttm", &[]);
    s.fails("info {dir}/missing.ttm", &[]);
}

/// Exit codes are decided in one place: bad usage is 2 and a failure while running is 1, for
/// every subcommand, whether clap or the command itself finds the problem.
#[test]
fn exit_codes_are_two_for_usage_and_one_for_failures_everywhere() {
    let s = Scratch::new("exit-codes");
    s.ok("cross -e x0*x1 --dim 2 --grid 8 -o {m}");
    std::fs::write(s.path("corrupt.ttm"), b"TTM\0 truncated").unwrap();
    // Usage errors (2): from clap, from argument checks, from the library's parameter checks.
    for cmd in [
        "info",
        "eval {m} --points 0.1,zz",
        "eval {m} --points 0.1,0.2,0.3",
        "round {m} --tol -1 -o {dir}/out.npy",
        "convert {m} {dir}/x.txt",
        "sample {m} --count 5 --alpha 2 -o {dir}/out.npy",
        "search {m} --top-k 0",
        "optimize -f himmelblau --dim 2 --task-dims 2",
        "benchmark -f himmelblau --dim 2 --cases 0",
        "benchmark -f himmelblau --dim 2 --samples ,",
        "benchmark -f himmelblau --dim 2 --threshold nan",
        "ergodic run --dim 0",
    ] {
        s.usage(cmd, &["error"]);
    }
    // Failures while running (1): unreadable or corrupt model files.
    for model in ["corrupt.ttm", "missing.ttm"] {
        for cmd in [
            "info MODEL",
            "eval MODEL --points 0.1,0.2",
            "round MODEL -o {dir}/out.npy",
            "convert MODEL {dir}/y.npz",
            "sample MODEL --count 5 -o {dir}/out.npy",
            "search MODEL",
            "optimize -e x0+x1 --dim 2 --model MODEL",
            "ergodic run --model MODEL --steps 1",
        ] {
            s.fails(
                &cmd.replace("MODEL", &format!("{{dir}}/{model}")),
                &["cannot read"],
            );
        }
    }
}

/// The command lines of these tests: one string, split at white space outside single quotes.
#[test]
fn command_lines_split_at_spaces_outside_quotes() {
    assert_eq!(words(" a  b\tc "), ["a", "b", "c"]);
    assert_eq!(
        words("-e 'x0 + x1' --dim 2"),
        ["-e", "x0 + x1", "--dim", "2"]
    );
    assert_eq!(words("a '' b"), ["a", "", "b"]);
    assert!(words("").is_empty());
    // Arguments as they are, without splitting.
    assert!(tt(&["--version"]).status.success());
}
