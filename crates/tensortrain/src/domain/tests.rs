use super::*;

#[test]
fn uniform_includes_both_ends() {
    let a = Axis::uniform(-2.0, 3.0, 6).unwrap();
    assert_eq!(a.nodes(), vec![-2.0, -1.0, 0.0, 1.0, 2.0, 3.0]);
}

#[test]
fn bad_bounds_are_rejected() {
    assert!(Axis::uniform(1.0, 1.0, 5).is_err());
    assert!(Axis::uniform(2.0, 1.0, 5).is_err());
    assert!(Axis::uniform(f64::NAN, 1.0, 5).is_err());
    assert!(Axis::uniform(0.0, 1.0, 0).is_err());
    assert!(Axis::points(vec![0.0, 0.0]).is_err());
    assert!(Axis::discrete(0).is_err());
    assert!(Domain::new(vec![]).is_err());
}
