//! Evaluations per second of the IK cost of the Panda in the shelf (one thread and all).
//! `cargo run --release -p tt-robotics --example ik_cost_rate`
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use robotics::robot::{IkProblem, IkWeights, Orientation, Robot, Scene};
use std::time::Instant;
use tensortrain::func::BatchFn;

fn main() {
    let robot = Robot::builtin("panda", None).unwrap();
    let (lo, hi) = robot.limits();
    let p = IkProblem::new(
        robot,
        Scene::builtin("panda-shelf").unwrap(),
        Orientation::from_quaternion(
            [
                std::f64::consts::FRAC_1_SQRT_2,
                0.0,
                std::f64::consts::FRAC_1_SQRT_2,
                0.0,
            ],
            Some([0.0, 0.0, 1.0]),
        ),
        IkWeights::thesis(),
    )
    .unwrap();
    let n = 200_000;
    let mut rng = ChaCha8Rng::seed_from_u64(0);
    let mut x = Vec::with_capacity(n * 10);
    for _ in 0..n {
        x.extend([
            rng.random_range(0.45..0.75),
            rng.random_range(-0.35..0.35),
            rng.random_range(0.05..0.85),
        ]);
        for j in 0..7 {
            x.push(rng.random_range(lo[j]..hi[j]));
        }
    }
    let mut out = vec![0.0; n];
    let t = Instant::now();
    let mut ws = robotics::robot::FkWorkspace::default();
    for (o, row) in out.iter_mut().zip(x.chunks_exact(10)).take(n / 10) {
        *o = p.eval(row, &mut ws, None).cost;
    }
    let one = t.elapsed().as_secs_f64() / (n / 10) as f64;
    let t = Instant::now();
    p.eval_points(&x, &mut out).unwrap();
    let all = t.elapsed().as_secs_f64() / n as f64;
    println!(
        "one thread: {:.2} us/eval; {} threads: {:.2} us/eval",
        1e6 * one,
        rayon::current_num_threads(),
        1e6 * all
    );
}
