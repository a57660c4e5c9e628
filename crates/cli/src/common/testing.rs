//! What the subcommands' unit tests share.

/// The argument struct `A` of a subcommand parsed from `args` (without the program name), as
/// clap parses a command line.
///
/// # Panics
/// If clap refuses `args`.
pub fn parse<A: clap::Args + clap::FromArgMatches>(args: &[&str]) -> A {
    let cmd = A::augment_args(clap::Command::new("tt"));
    let m = cmd
        .try_get_matches_from(std::iter::once("tt").chain(args.iter().copied()))
        .unwrap_or_else(|e| panic!("{args:?}: {e}"));
    A::from_arg_matches(&m).unwrap_or_else(|e| panic!("{args:?}: {e}"))
}
