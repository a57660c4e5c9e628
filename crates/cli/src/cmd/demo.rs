//! `tt demo`: cross on a built-in default problem (a 10-D Gaussian mixture).

use crate::common::cross_job::{run_cross, CrossJob};
use crate::common::{build_domain, lib_err, outln, AxisKindArg};
use anyhow::Result;
use clap::Args;
use std::path::PathBuf;
use tensortrain::cross::CrossParams;
use tensortrain::testfns;

/// Arguments of `tt demo`.
#[derive(Args, Debug)]
pub struct DemoArgs {
    /// Where to write the model.
    #[arg(long, short = 'o', default_value = "demo.ttm")]
    pub output: PathBuf,
    /// Print one JSON object as the last line of stdout.
    #[arg(long)]
    pub json: bool,
}

/// Runs `tt demo`.
///
/// # Errors
/// The cross's and the model file's errors.
pub fn run(a: DemoArgs) -> Result<()> {
    let name = "gmm";
    let dim = 10;
    let f = testfns::by_name(name, dim).map_err(lib_err)?;
    let domain = build_domain(dim, &[], &[64], AxisKindArg::Uniform, &f.bounds(), 64)?;
    outln!("demo: TT-cross of a {dim}-D Gaussian mixture on a 64^{dim} grid");
    run_cross(CrossJob {
        f: f.as_ref(),
        label: name.into(),
        domain,
        params: CrossParams {
            tolerance: 1e-6,
            ..CrossParams::default()
        },
        output: &a.output,
        plot: None,
        json: a.json,
        flags: &[],
    })
}
