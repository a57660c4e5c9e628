//! The simulated 6-D insertion: closed-loop ergodic exploration against open-loop tracking of
//! a precomputed ergodic trajectory and GMM sampling, under a compliant contact that blocks
//! some steps: `cargo run --release -p tt-robotics --example explore_insertion -- [trials]`.

use robotics::explore::insertion::{insertion, InsertionParams};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let trials = std::env::args()
        .nth(1)
        .map(|a| a.parse())
        .transpose()?
        .unwrap_or(20);
    let p = InsertionParams {
        trials,
        ..InsertionParams::default()
    };
    let t = std::time::Instant::now();
    let r = insertion(&p)?;
    print!("{r}");
    println!("({:.1} s)", t.elapsed().as_secs_f64());
    Ok(())
}
