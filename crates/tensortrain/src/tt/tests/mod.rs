use super::*;

#[test]
fn rank1_eval_and_full() {
    let tt = TensorTrain::rank1(&[vec![1.0, 2.0], vec![3.0, 4.0, 5.0]]).unwrap();
    assert_eq!(tt.eval(&[1, 2]), 10.0);
    assert_eq!(tt.full().unwrap(), vec![3.0, 4.0, 5.0, 6.0, 8.0, 10.0]);
}

#[test]
fn batch_eval_matches_single() {
    let tt = TensorTrain::random(&[3, 4, 5, 2], &[2, 3, 2], 7).unwrap();
    let full = tt.full().unwrap();
    let mut idx = Vec::new();
    for a in 0..3 {
        for b in 0..4 {
            for c in 0..5 {
                for e in 0..2 {
                    idx.extend_from_slice(&[a, b, c, e]);
                }
            }
        }
    }
    let vals = tt.try_eval_batch(&idx).unwrap();
    let tol = 16.0 * f64::EPSILON * 4.0 * 9.0;
    for (v, f) in vals.iter().zip(&full) {
        assert!((v - f).abs() <= tol * (1.0 + f.abs()));
    }
    // Long batch goes through the parallel path.
    let long: Vec<usize> = idx.iter().cycle().take(idx.len() * 20).copied().collect();
    let lv = tt.try_eval_batch(&long).unwrap();
    for (i, v) in lv.iter().enumerate() {
        assert_eq!(*v, vals[i % vals.len()]);
    }
}

#[test]
fn shape_errors() {
    assert!(TensorTrain::from_parts(vec![2, 2], vec![1, 2], vec![0.0; 4]).is_err());
    assert!(TensorTrain::from_parts(vec![2, 0], vec![1, 1, 1], vec![0.0; 2]).is_err());
    assert!(TensorTrain::from_parts(vec![2], vec![2, 1], vec![0.0; 4]).is_err());
    let tt = TensorTrain::constant(&[2, 3], 1.5).unwrap();
    assert!(tt.try_eval(&[0, 3]).is_err());
    assert!(tt.try_eval(&[0]).is_err());
    assert!(tt.try_eval_batch(&[0, 1, 2]).is_err());
    assert_eq!(tt.try_eval(&[1, 2]).unwrap(), 1.5);
}

#[test]
fn random_is_deterministic() {
    let a = TensorTrain::random(&[4, 4, 4], &[3, 3], 11).unwrap();
    let b = TensorTrain::random(&[4, 4, 4], &[3, 3], 11).unwrap();
    let c = TensorTrain::random(&[4, 4, 4], &[3, 3], 12).unwrap();
    assert_eq!(a, b);
    assert_ne!(a, c);
    a.check_invariants().unwrap();
}

mod algebra;
mod round;
