//! One module per subcommand. Each owns its argument struct and a `run` function, and uses
//! only [`crate::common`] (and the figure module [`crate::plot`]), never another subcommand.

pub mod benchmark;
pub mod convert;
pub mod cross;
pub mod demo;
pub mod ergodic;
pub mod eval;
pub mod fit;
pub mod functions;
pub mod ik;
pub mod info;
pub mod optimize;
pub mod plan;
pub mod plot;
pub mod robot;
pub mod round;
pub mod sample;
pub mod search;
pub mod ttpi;
