//! Robot IK (issue 9 targets): forward kinematics, the B.2 cost with and without its
//! gradient, and the online query of a Panda IK model (10 axes: 3 task, 7 joints): condition,
//! draw and re-score for 1 and 100 samples, single thread. The model is a random TT with the
//! shapes of the trained one (`tt ik train --robot panda --scene panda-shelf --grid 20,50
//! --max-rank 60` gives 20 nodes on the task axes, 50 on the joints, ranks up to 60): the
//! sampling cost depends on the shapes only. The floor of a draw is about
//! `2 N sum_k n_k r_k r_{k+1}` flops on the joint axes; `matmul` times one such product at
//! the sampler's shape so the rate is measured on the same machine.
//!
//! Each query runs on two model shapes (ranks up to 60, and the ranks of the `--beta 4`
//! rank-100 model) and both sampling densities: `squared` (`Pr ∝ P^2`, every draw reads
//! the whole joint cores) and `linear` (`Pr ∝ max(P, 0)`, one `r x n` matrix and one
//! `r x r` slice per axis).
//!
//! `pick_place` times one sample of a 62-D Panda pick-and-place model and its cost.
//!
//! `cargo bench -p tt-robotics --bench robot`

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use faer::linalg::matmul::matmul;
use faer::{Accum, Mat, Par};
use robotics::robot::{FkWorkspace, IkProblem, IkWeights, Kinematics, Orientation, Robot, Scene};
use std::hint::black_box;
use tensortrain::domain::{Axis, Domain};
use tensortrain::sample::DensityKind;
use tensortrain::ttgo::pipeline::{QueryParams, SearchMethod, TtgoModel};
use tensortrain::{TensorTrain, TtFunction};

fn problem() -> IkProblem {
    IkProblem::new(
        Robot::builtin("panda", None).unwrap(),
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
    .unwrap()
}

const Q: [f64; 7] = [0.3, -0.4, 0.2, -2.0, 0.1, 1.8, 0.5];
const RANKS: [usize; 9] = [7, 45, 60, 60, 60, 60, 60, 60, 50];
/// The ranks of `tt ik train ... --max-rank 100 --beta 4` (docs/ROBOTICS.md).
const RANKS_100: [usize; 9] = [17, 95, 100, 98, 100, 100, 100, 100, 46];

/// A model with the given ranks; its cores are nonnegative so that the linear density
/// (`--density linear`) is defined (the timings depend on the shapes only).
fn model(p: &IkProblem, ranks: &[usize]) -> TtgoModel {
    let mut axes = vec![
        Axis::uniform(0.45, 0.75, 20).unwrap(),
        Axis::uniform(-0.35, 0.35, 20).unwrap(),
        Axis::uniform(0.05, 0.85, 20).unwrap(),
    ];
    for j in &p.robot.joints {
        axes.push(Axis::uniform(j.lower, j.upper, 50).unwrap());
    }
    let dom = Domain::new(axes).unwrap();
    let tt = TensorTrain::random(&dom.modes(), ranks, 1).unwrap();
    let cores = tt
        .cores()
        .into_iter()
        .map(|mut c| {
            c.data.iter_mut().for_each(|v| *v = v.abs());
            c
        })
        .collect();
    let tt = TensorTrain::from_cores(cores).unwrap();
    TtgoModel::new(TtFunction::new(tt, dom).unwrap(), 3).unwrap()
}

fn kinematics(c: &mut Criterion) {
    let p = problem();
    let kin = Kinematics::new(&p.robot);
    let mut g = c.benchmark_group("robot");
    g.bench_function("fk_tip_panda", |b| b.iter(|| kin.tip(black_box(&Q))));
    let mut ws = FkWorkspace::default();
    g.bench_function("fk_all_frames_and_spheres_panda", |b| {
        b.iter(|| kin.eval(black_box(&Q), &mut ws))
    });
    let mut x = vec![0.6, 0.1, 0.4];
    x.extend(Q);
    g.bench_function("ik_cost_panda_shelf", |b| {
        b.iter(|| p.eval(black_box(&x), &mut ws, None).cost)
    });
    let mut grad = vec![0.0; 10];
    g.bench_function("ik_cost_and_gradient_panda_shelf", |b| {
        b.iter(|| p.eval(black_box(&x), &mut ws, Some(&mut grad)).cost)
    });
    g.finish();
}

fn query(c: &mut Criterion) {
    let p = problem();
    let task = [0.6, 0.1, 0.4];
    let mut g = c.benchmark_group("ik_query");
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap();
    let cases = [("r60", &RANKS[..]), ("r100", &RANKS_100[..])];
    for (name, ranks) in cases {
        let m = model(&p, ranks);
        for (dname, density) in [
            ("squared", DensityKind::Squared),
            ("linear", DensityKind::Linear),
        ] {
            for &n in &[1usize, 100] {
                let qp = QueryParams::default()
                    .search(SearchMethod::Sample {
                        alpha: 0.9,
                        samples: n,
                        seed: 3,
                    })
                    .explore_samples(0)
                    .density(density)
                    .refine(false);
                // Condition + draw + re-score, no refinement, one thread.
                let id = format!("{dname}-{name}-N{n}");
                g.bench_with_input(
                    BenchmarkId::new("sample_rescore_1thread", id),
                    &n,
                    |b, _| {
                        pool.install(|| {
                            b.iter(|| {
                                let mut ws = tensortrain::ttgo::pipeline::QueryWorkspace::new();
                                let (idx, dom, _, _) = m.candidates(&task, &qp, &mut ws).unwrap();
                                let pts: Vec<f64> = idx
                                    .chunks(7)
                                    .flat_map(|r| {
                                        r.iter()
                                            .enumerate()
                                            .map(|(j, &i)| dom.nodes(j)[i])
                                            .collect::<Vec<_>>()
                                    })
                                    .collect();
                                m.polish(&task, &p, &pts, &qp).unwrap()
                            })
                        })
                    },
                );
            }
        }
    }
    g.finish();
    // The sampler's product at its largest shape: (N x r) times (r x n r), N = 100.
    let mut g = c.benchmark_group("matmul_rate");
    let (nn, r, n) = (100, 60, 50);
    let a = Mat::<f64>::from_fn(nn, r, |i, j| (i + j) as f64 * 1e-3);
    let bm = Mat::<f64>::from_fn(r, n * r, |i, j| (i * 3 + j) as f64 * 1e-4);
    let mut out = Mat::<f64>::zeros(nn, n * r);
    g.bench_function("100x60_times_60x3000_1thread", |b| {
        b.iter(|| {
            matmul(
                out.as_mut(),
                Accum::Replace,
                a.as_ref(),
                bm.as_ref(),
                1.0,
                Par::Seq,
            );
        })
    });
    g.finish();
}

/// The online side of a Panda pick-and-place model (62 axes: the pick and place targets,
/// the two configurations, 3 x 14 weights): one sample (condition + draw + re-score with the
/// true cost of the three motions), one thread. A random TT with the shapes of
/// `tt plan train --robot panda --task pick-place --grid 20,30 --max-rank 40`.
fn pick_place(c: &mut Criterion) {
    use robotics::robot::motion::Primitive;
    use robotics::robot::plan::{PlanProblem, PlanTask};
    let q0 = vec![0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785];
    let p = PlanProblem::new(
        problem(),
        Primitive::new(2, 20).unwrap(),
        PlanTask::PickPlace { q0 },
    )
    .unwrap();
    let bounds = [
        (0.45, 0.75),
        (-0.35, 0.35),
        (0.05, 0.85),
        (-0.1, 0.1),
        (0.45, 0.65),
        (0.3, 0.4),
    ];
    let mut axes: Vec<Axis> = bounds
        .iter()
        .map(|&(lo, hi)| Axis::uniform(lo, hi, 20).unwrap())
        .collect();
    let (lo, hi) = p.ik.robot.limits();
    for i in 0..p.ndim() - 6 {
        let j = if i < 14 { i % 7 } else { ((i - 14) / 2) % 7 };
        axes.push(Axis::uniform(lo[j], hi[j], 30).unwrap());
    }
    let dom = Domain::new(axes).unwrap();
    let d = dom.ndim();
    let mut ranks = vec![40; d - 1];
    ranks[0] = 20;
    ranks[d - 2] = 30;
    let tt = TensorTrain::random(&dom.modes(), &ranks, 1).unwrap();
    let cores = tt
        .cores()
        .into_iter()
        .map(|mut c| {
            c.data.iter_mut().for_each(|v| *v = v.abs());
            c
        })
        .collect();
    let tt = TensorTrain::from_cores(cores).unwrap();
    let m = TtgoModel::new(TtFunction::new(tt, dom).unwrap(), 6).unwrap();
    let task = [0.6, 0.1, 0.4, 0.0, 0.55, 0.35];
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap();
    let mut g = c.benchmark_group("pick_place_query");
    for (dname, density) in [
        ("squared", DensityKind::Squared),
        ("linear", DensityKind::Linear),
    ] {
        let qp = QueryParams::default()
            .search(SearchMethod::Sample {
                alpha: 0.9,
                samples: 1,
                seed: 3,
            })
            .explore_samples(0)
            .density(density)
            .refine(false);
        g.bench_function(BenchmarkId::new("sample_rescore_1thread", dname), |b| {
            pool.install(|| {
                b.iter(|| {
                    let mut ws = tensortrain::ttgo::pipeline::QueryWorkspace::new();
                    let (idx, dom, _, _) = m.candidates(&task, &qp, &mut ws).unwrap();
                    let pts: Vec<f64> = idx
                        .iter()
                        .enumerate()
                        .map(|(j, &i)| dom.nodes(j)[i])
                        .collect();
                    m.polish(&task, &p, &pts, &qp).unwrap()
                })
            })
        });
    }
    let mut ws = FkWorkspace::default();
    let mut x = task.to_vec();
    x.extend(Q);
    x.extend(Q);
    x.extend(std::iter::repeat_n(0.1, 42));
    g.bench_function("cost", |b| {
        b.iter(|| p.eval(black_box(&x), &mut ws, None).cost)
    });
    let mut grad = vec![0.0; x.len()];
    g.bench_function("cost_and_gradient", |b| {
        b.iter(|| p.eval(black_box(&x), &mut ws, Some(&mut grad)).cost)
    });
    g.finish();
}

criterion_group!(benches, kinematics, query, pick_place);
criterion_main!(benches);
