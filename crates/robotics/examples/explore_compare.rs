//! Table 3.2 of the thesis with the baseline strategies (and ergodic exploration once
//! available): `cargo run --release -p tt-robotics --example explore_compare -- [dim] [gmms] [trials]`.

use robotics::explore::{compare, CompareParams, StrategyKind};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<usize> = std::env::args()
        .skip(1)
        .map(|a| a.parse())
        .collect::<Result<_, _>>()?;
    let dim = args.first().copied().unwrap_or(2);
    let mut p = CompareParams {
        gmms: args.get(1).copied().unwrap_or(3),
        trials: args.get(2).copied().unwrap_or(3),
        ..CompareParams::thesis(dim)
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
