//! The README's library example, compiled and run by CI: a TT function by cross, evaluated,
//! integrated, conditioned and saved. Run: `cargo run --release -p tensortrain --example readme`.

use tensortrain::cross::CrossParams;
use tensortrain::func::PointFn;
use tensortrain::{Domain, Interp, TtFunction};

fn main() -> Result<(), tensortrain::Error> {
    // exp(-|x|^2) on a 64^8 grid over [-1, 1]^8: rank 1, found in one sweep.
    let domain = Domain::uniform(8, -1.0, 1.0, 64)?;
    let f = PointFn::new(8, |x: &[f64]| (-x.iter().map(|v| v * v).sum::<f64>()).exp());
    let (g, report) = TtFunction::cross(&f, domain, &CrossParams::default())?;
    println!("{report}");
    let g = g.with_interp(Interp::Cubic);
    println!("value at the centre: {}", g.eval_points(&[0.0; 8])?[0]);
    println!("integral over the box: {}", g.integral()?);
    let slice = g.condition(&[(0, 0.5), (3, -0.25)])?; // a function of the other 6 axes
    println!("{} axes left, ranks {:?}", slice.ndim(), slice.ranks());
    let path = std::env::temp_dir().join("gauss.ttm");
    g.save(&path)?; // format version, checksum, domain, interpolation, metadata
    assert_eq!(TtFunction::load(&path)?, g);
    Ok(())
}
