//! What every end-to-end test of the `tt` binary shares: a scratch folder, command lines
//! written as one string, and the checks of what `tt` printed and how it exited.
//!
//! A command line is split at white space; single quotes keep a word with spaces together
//! (`cross -e 'x0 + x1' --dim 2`). In each word `{dir}` stands for the scratch folder and
//! `{m}` for the model `{dir}/m.ttm`.

// Each test file is its own crate and uses only some of these helpers.
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// Runs `tt` with `args` as they are.
pub fn tt(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_tt"))
        .args(args)
        .output()
        .expect("run tt")
}

/// The words of a command line: split at white space outside single quotes.
pub fn words(line: &str) -> Vec<String> {
    let mut out = Vec::new();
    // The word being read, if one has started (a quote starts one, even an empty one).
    let mut word: Option<String> = None;
    let mut quoted = false;
    for c in line.chars() {
        if c == '\'' {
            quoted = !quoted;
            word.get_or_insert_with(String::new);
        } else if c.is_whitespace() && !quoted {
            out.extend(word.take());
        } else {
            word.get_or_insert_with(String::new).push(c);
        }
    }
    assert!(!quoted, "unbalanced quote in {line:?}");
    out.extend(word);
    out
}

/// The last line of stdout, as JSON (every command prints its `--json` object last).
pub fn last_json(out: &Output) -> serde_json::Value {
    let s = String::from_utf8_lossy(&out.stdout);
    let line = s.lines().last().expect("some stdout");
    serde_json::from_str(line).unwrap_or_else(|e| panic!("last line is not JSON ({e}): {line}"))
}

/// A scratch folder for one test, removed when it goes out of scope.
pub struct Scratch {
    dir: PathBuf,
}

impl Scratch {
    /// An empty folder named after the test.
    pub fn new(name: &str) -> Self {
        let dir = std::env::temp_dir().join(format!("tt-cli-test-{}-{name}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        Scratch { dir }
    }

    /// A folder with a small 2-D model `{m}` (8 x 8 nodes on [-1, 1]^2, values in [0, 2]).
    pub fn with_model(name: &str) -> Self {
        let s = Scratch::new(name);
        s.ok("cross -e x0*x1+1 --dim 2 --grid 8 -o {m}");
        s
    }

    /// `name` inside the folder.
    pub fn path(&self, name: &str) -> PathBuf {
        self.dir.join(name)
    }

    /// Runs the command line `cmd`; returns what `tt` did and the line as it ran.
    pub fn run(&self, cmd: &str) -> (Output, String) {
        let dir = self.dir.to_str().unwrap();
        let model = format!("{dir}/m.ttm");
        let args: Vec<String> = words(cmd)
            .iter()
            .map(|w| w.replace("{m}", &model).replace("{dir}", dir))
            .collect();
        (
            tt(&args.iter().map(String::as_str).collect::<Vec<_>>()),
            args.join(" "),
        )
    }

    /// Runs `cmd`, expects success; returns stdout.
    pub fn ok(&self, cmd: &str) -> String {
        let (out, line) = self.run(cmd);
        assert!(
            out.status.success(),
            "{line}: {}\n{}",
            String::from_utf8_lossy(&out.stdout),
            String::from_utf8_lossy(&out.stderr)
        );
        String::from_utf8_lossy(&out.stdout).into_owned()
    }

    /// Runs `cmd`, expects success; returns the last line of stdout as JSON.
    pub fn json(&self, cmd: &str) -> serde_json::Value {
        let out = self.ok(cmd);
        let line = out.lines().last().expect("some stdout");
        serde_json::from_str(line).unwrap_or_else(|e| panic!("{cmd}: not JSON ({e}): {line}"))
    }

    /// Runs `cmd`, expects exit code `code`, no panic and every needle in stderr; returns
    /// stderr.
    pub fn exits(&self, code: i32, cmd: &str, needles: &[&str]) -> String {
        let (out, line) = self.run(cmd);
        let err = String::from_utf8_lossy(&out.stderr).into_owned();
        assert_eq!(out.status.code(), Some(code), "{line}: {err}");
        assert!(!err.contains("panicked"), "{line}: {err}");
        for n in needles {
            assert!(err.contains(n), "{line}: stderr lacks '{n}': {err}");
        }
        err
    }

    /// Runs `cmd`, expects a usage error (exit code 2) with every needle in stderr.
    pub fn usage(&self, cmd: &str, needles: &[&str]) -> String {
        self.exits(2, cmd, needles)
    }

    /// Runs `base` followed by each case's arguments, expecting a usage error whose message
    /// holds the case's needle.
    pub fn usage_each(&self, base: &str, cases: &[(&str, &str)]) {
        for (extra, needle) in cases {
            self.usage(&format!("{base} {extra}"), &[needle]);
        }
    }

    /// Runs `cmd`, expects a failure while running (exit code 1) with every needle in stderr.
    pub fn fails(&self, cmd: &str, needles: &[&str]) -> String {
        self.exits(1, cmd, needles)
    }
}

impl Drop for Scratch {
    fn drop(&mut self) {
        std::fs::remove_dir_all(&self.dir).ok();
    }
}

/// A float64 `.npy` of the given shape, C order.
#[allow(dead_code)] // not every test file writes arrays
pub fn write_npy(path: &Path, shape: &[usize], data: &[f64]) {
    let dims: Vec<String> = shape.iter().map(|n| n.to_string()).collect();
    let tuple = if shape.len() == 1 {
        format!("({},)", dims[0])
    } else {
        format!("({})", dims.join(", "))
    };
    let mut header = format!("{{'descr': '<f8', 'fortran_order': False, 'shape': {tuple}, }}");
    while (10 + header.len() + 1) % 64 != 0 {
        header.push(' ');
    }
    header.push('\n');
    let mut bytes = b"\x93NUMPY\x01\x00".to_vec();
    bytes.extend_from_slice(&(header.len() as u16).to_le_bytes());
    bytes.extend_from_slice(header.as_bytes());
    for v in data {
        bytes.extend_from_slice(&v.to_le_bytes());
    }
    std::fs::write(path, bytes).unwrap();
}
