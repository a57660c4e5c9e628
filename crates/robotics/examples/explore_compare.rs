//! Table 3.2 of the thesis, all four strategies (`NO_ERGODIC=1` leaves out ergodic
//! exploration): `cargo run --release -p tt-robotics --example explore_compare -- [dim] [gmms]
//! [trials] [spiral radius factor]` (defaults 2-D, 3 x 3 trials, spirals tuned to the target
//! radius; 0.5 or 2 misjudge it by a factor of two).

use robotics::explore::{compare, CompareParams, StrategyKind};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<f64> = std::env::args()
        .skip(1)
        .map(|a| a.parse())
        .collect::<Result<_, _>>()?;
    let arg = |i: usize, default: f64| args.get(i).copied().unwrap_or(default);
    let mut p = CompareParams {
        gmms: arg(1, 3.0) as usize,
        trials: arg(2, 3.0) as usize,
        spiral_radius_factor: arg(3, 1.0),
        ..CompareParams::thesis(arg(0, 2.0) as usize)
    };
    if std::env::var_os("NO_ERGODIC").is_some() {
        p.strategies.retain(|k| *k != StrategyKind::Ergodic);
    }
    let t = std::time::Instant::now();
    let r = compare(&p)?;
    print!("{r}");
    println!("({:.1} s)", t.elapsed().as_secs_f64());
    Ok(())
}
