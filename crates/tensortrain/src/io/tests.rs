use super::*;
use crate::domain::{Axis, Domain};
use crate::test_util::bits;
use crate::tt::TensorTrain;
use crate::Interp;
use proptest::prelude::*;

/// A model on one axis of every kind, with ranks > 1.
fn mixed_model() -> TtFunction {
    let axes = vec![
        Axis::uniform(-1.0, 2.0, 4).unwrap(),
        Axis::chebyshev(0.0, 1.0, 3).unwrap(),
        Axis::points(vec![0.1, 0.25, 0.7]).unwrap(),
        Axis::discrete(2).unwrap(),
    ];
    let dom = Domain::new(axes).unwrap();
    let tt = TensorTrain::random(&dom.modes(), &[2, 3, 2], 42).unwrap();
    TtFunction::new(tt, dom).unwrap()
}

/// `mixed_model` plus a Gauss-Legendre axis at position 2.
fn model_with_gauss_legendre() -> TtFunction {
    let mut axes = mixed_model().domain().axes().to_vec();
    axes.insert(2, Axis::gauss_legendre(-3.0, 3.0, 5).unwrap());
    let dom = Domain::new(axes).unwrap();
    let tt = TensorTrain::random(&dom.modes(), &[2, 3, 2, 2], 43).unwrap();
    TtFunction::new(tt, dom).unwrap()
}

/// `got` is `want` bit for bit: every axis's kind, bounds, size, nodes and weights, the
/// cores, the metadata, and the values at every grid point and between the nodes.
fn assert_same_model(got: &TtFunction, want: &TtFunction, how: &str) {
    let (ga, wa) = (got.domain().axes(), want.domain().axes());
    assert_eq!(ga.len(), wa.len(), "{how}: axis count");
    for (k, (g, w)) in ga.iter().zip(wa).enumerate() {
        assert_eq!(
            std::mem::discriminant(g),
            std::mem::discriminant(w),
            "{how}: kind of axis {k}: {g:?} vs {w:?}"
        );
        let (gb, wb) = (g.bounds(), w.bounds());
        assert_eq!(
            (gb.0.to_bits(), gb.1.to_bits(), g.len()),
            (wb.0.to_bits(), wb.1.to_bits(), w.len()),
            "{how}: bounds and size of axis {k}"
        );
        assert_eq!(
            bits(got.domain().nodes(k)),
            bits(want.domain().nodes(k)),
            "{how}: nodes {k}"
        );
        assert_eq!(bits(&g.weights()), bits(&w.weights()), "{how}: weights {k}");
    }
    assert_eq!(
        (got.tt().modes(), got.tt().ranks()),
        (want.tt().modes(), want.tt().ranks()),
        "{how}"
    );
    assert_eq!(
        bits(got.tt().data()),
        bits(want.tt().data()),
        "{how}: cores"
    );
    assert_eq!(got.metadata(), want.metadata(), "{how}: metadata");
    let full = |m: &TtFunction| bits(&m.tt().full().unwrap());
    assert_eq!(full(got), full(want), "{how}: values at the nodes");
    // Between the nodes the values depend on the nodes too (cubic interpolation).
    let x: Vec<f64> = (0..40)
        .flat_map(|t| {
            want.domain().axes().iter().map(move |a| {
                let (lo, hi) = a.bounds();
                if a.is_discrete() {
                    (t % a.len()) as f64
                } else {
                    lo + (hi - lo) * ((t as f64 + 0.5) / 40.0)
                }
            })
        })
        .collect();
    let at = |m: &TtFunction| bits(&m.eval_points_with(&x, Interp::Cubic).unwrap());
    assert_eq!(at(got), at(want), "{how}: values between the nodes");
}

#[test]
fn gauss_legendre_axes_round_trip() {
    let m = model_with_gauss_legendre();
    // The fixture really has a Gauss-Legendre axis, with the 5-point rule's nodes
    // 0, ±sqrt(5 ∓ 2 sqrt(10 / 7)) / 3 scaled to [-3, 3] (to a few ulps of 3).
    assert_eq!(
        m.domain().axis(2),
        &Axis::GaussLegendre {
            lo: -3.0,
            hi: 3.0,
            n: 5
        }
    );
    let (a, b) = (
        (5.0 - 2.0 * (10.0f64 / 7.0).sqrt()).sqrt(),
        (5.0 + 2.0 * (10.0f64 / 7.0).sqrt()).sqrt(),
    );
    let want = [-b, -a, 0.0, a, b];
    for (got, w) in m.domain().nodes(2).iter().zip(want) {
        assert!((got - w).abs() <= 8.0 * f64::EPSILON * 3.0, "{got} vs {w}");
    }
    assert_same_model(&from_bytes(&to_bytes(&m)).unwrap(), &m, "model file");
    assert_same_model(
        &from_npz_bytes(&to_npz_bytes(&m).unwrap()).unwrap(),
        &m,
        "npz",
    );
    let dir = temp_dir("gauss-legendre");
    let path = dir.join("m.ttm");
    save(&m, &path).unwrap();
    assert_same_model(&load(&path).unwrap(), &m, "saved file");
    std::fs::remove_dir_all(&dir).unwrap();
}

/// A small model for exhaustive corruption tests.
fn small_model() -> TtFunction {
    let dom = Domain::new(vec![
        Axis::uniform(0.0, 1.0, 2).unwrap(),
        Axis::discrete(3).unwrap(),
    ])
    .unwrap();
    let tt = TensorTrain::random(&[2, 3], &[2], 1).unwrap();
    TtFunction::new(tt, dom).unwrap()
}

fn reseal(bytes: &mut [u8]) {
    let n = bytes.len() - 4;
    let crc = crc32fast::hash(&bytes[..n]);
    bytes[n..].copy_from_slice(&crc.to_le_bytes());
}

fn format_msg(r: Result<TtFunction>) -> String {
    match r {
        Err(Error::Format(m)) => m,
        Err(e) => panic!("expected a format error, got {e}"),
        Ok(_) => panic!("expected a format error, got a model"),
    }
}

fn temp_dir(tag: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("tt-io-{tag}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

#[test]
fn model_new_checks_modes() {
    let tt = TensorTrain::random(&[3, 4], &[2], 0).unwrap();
    let dom = Domain::uniform(2, 0.0, 1.0, 3).unwrap();
    assert!(matches!(
        TtFunction::new(tt.clone(), dom),
        Err(Error::Shape(_))
    ));
    let m = TtFunction::on_index_grid(tt).unwrap();
    assert_eq!(m.domain().axes(), &[Axis::Discrete(3), Axis::Discrete(4)]);
}

#[test]
fn bytes_round_trip_mixed_axes() {
    let m = mixed_model();
    let bytes = to_bytes(&m);
    assert_eq!(&bytes[..8], b"TTMODEL\0");
    assert_eq!(from_bytes(&bytes).unwrap(), m);
}

#[test]
fn layout_matches_the_documented_offsets() {
    let m = small_model();
    let b = to_bytes(&m);
    let u64_at = |o: usize| u64::from_le_bytes(b[o..o + 8].try_into().unwrap());
    // Without metadata the file is version 1.
    assert_eq!(u32::from_le_bytes(b[8..12].try_into().unwrap()), 1);
    assert_eq!(u64_at(12), 2);
    assert_eq!((u64_at(20), u64_at(28)), (2, 3));
    assert_eq!((u64_at(36), u64_at(44), u64_at(52)), (1, 2, 1));
    // Uniform axis record at 28 + 16 d = 60: tag, lo, hi, n.
    assert_eq!(b[60], 0);
    assert_eq!(f64::from_le_bytes(b[61..69].try_into().unwrap()), 0.0);
    assert_eq!(f64::from_le_bytes(b[69..77].try_into().unwrap()), 1.0);
    assert_eq!(u64_at(77), 2);
    // Discrete axis record at 85: tag, k; then the cores; then the checksum.
    assert_eq!((b[85], u64_at(86)), (4, 3));
    let first = f64::from_le_bytes(b[94..102].try_into().unwrap());
    assert_eq!(first, m.tt().data()[0]);
    assert_eq!(b.len(), 94 + 8 * m.tt().num_params() + 4);
}

#[test]
fn save_load_round_trip_leaves_no_temporary() {
    let dir = temp_dir("save");
    let path = dir.join("model.ttm");
    let m = mixed_model();
    save(&m, &path).unwrap();
    // Overwriting is atomic too.
    save(&m, &path).unwrap();
    assert_eq!(load(&path).unwrap(), m);
    let names: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(names, vec![std::ffi::OsString::from("model.ttm")]);
    assert!(matches!(load(dir.join("missing.ttm")), Err(Error::Io(_))));
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn wrong_magic_is_not_a_model_file() {
    let mut b = to_bytes(&small_model());
    b[0] = b'X';
    assert!(format_msg(from_bytes(&b)).contains("not a TT model file"));
    assert!(format_msg(from_bytes(b"PK\x03\x04")).contains("not a TT model file"));
    assert!(format_msg(from_bytes(b"")).contains("truncated"));
}

#[test]
fn future_version_names_both_versions() {
    let mut b = to_bytes(&small_model());
    b[8..12].copy_from_slice(&7u32.to_le_bytes());
    reseal(&mut b);
    let msg = format_msg(from_bytes(&b));
    assert!(msg.contains("version 7"), "{msg}");
    assert!(msg.contains(&format!("version {FORMAT_VERSION}")), "{msg}");
}

#[test]
fn checksum_mismatch_and_trailing_bytes() {
    let good = to_bytes(&small_model());
    let mut b = good.clone();
    let k = b.len() - 10;
    b[k] ^= 0x40;
    assert!(format_msg(from_bytes(&b)).contains("corrupt: checksum mismatch"));
    let mut b = good.clone();
    b.push(0);
    assert!(format_msg(from_bytes(&b)).contains("trailing bytes"));
}

#[test]
fn every_truncation_is_rejected() {
    let b = to_bytes(&small_model());
    for len in 0..b.len() {
        let msg = format_msg(from_bytes(&b[..len]));
        assert!(
            msg.contains("truncated") || msg.contains("checksum"),
            "length {len}: {msg}"
        );
    }
}

/// Flipping the lowest, the highest or all bits of any byte of `b` makes a file error.
fn assert_every_flip_is_rejected(b: &[u8]) {
    for pos in 0..b.len() {
        for mask in [0x01u8, 0x80, 0xff] {
            let mut c = b.to_vec();
            c[pos] ^= mask;
            assert!(
                matches!(from_bytes(&c), Err(Error::Format(_))),
                "flip {mask:#x} at {pos}"
            );
        }
    }
}

#[test]
fn every_byte_flip_is_rejected() {
    assert_every_flip_is_rejected(&to_bytes(&small_model()));
}

#[test]
fn absurd_sizes_are_errors_not_allocations() {
    let b = to_bytes(&small_model());
    // d = 2^60.
    let mut c = b.clone();
    c[12..20].copy_from_slice(&(1u64 << 60).to_le_bytes());
    reseal(&mut c);
    assert!(format_msg(from_bytes(&c)).contains("claims 1152921504606846976 cores"));
    // A middle rank of 2^40: the cores would need terabytes.
    let mut c = b.clone();
    c[44..52].copy_from_slice(&(1u64 << 40).to_le_bytes());
    reseal(&mut c);
    assert!(format_msg(from_bytes(&c)).contains("truncated"));
    // A rank that overflows the core size.
    let mut c = b.clone();
    c[44..52].copy_from_slice(&u64::MAX.to_le_bytes());
    reseal(&mut c);
    from_bytes(&c).unwrap_err();
    // A mode of 2^50.
    let mut c = b.clone();
    c[28..36].copy_from_slice(&(1u64 << 50).to_le_bytes());
    reseal(&mut c);
    assert!(format_msg(from_bytes(&c)).contains("mode 1"));
}

#[test]
fn non_finite_cores_and_invalid_axes_are_rejected() {
    let b = to_bytes(&small_model());
    let mut c = b.clone();
    c[94..102].copy_from_slice(&f64::NAN.to_le_bytes());
    reseal(&mut c);
    assert!(format_msg(from_bytes(&c)).contains("non-finite"));
    // Inverted bounds on the uniform axis: lo = 5 > hi = 1.
    let mut c = b.clone();
    c[61..69].copy_from_slice(&5.0f64.to_le_bytes());
    reseal(&mut c);
    assert!(format_msg(from_bytes(&c)).contains("invalid domain"));
    // Unknown axis tag.
    let mut c = b.clone();
    c[60] = 9;
    reseal(&mut c);
    assert!(format_msg(from_bytes(&c)).contains("unknown kind tag 9"));
    // Discrete axis with the wrong count.
    let mut c = b;
    c[86..94].copy_from_slice(&4u64.to_le_bytes());
    reseal(&mut c);
    assert!(format_msg(from_bytes(&c)).contains("axis 1 has 4 nodes but mode 1 is 3"));
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]
    #[test]
    fn random_mutations_never_panic(
        edits in proptest::collection::vec((0usize..200, any::<u8>()), 1..8),
        cut in 0usize..200,
    ) {
        let mut b = to_bytes(&small_model());
        for (pos, v) in edits {
            let n = b.len();
            b[pos % n] = v;
        }
        let _ = from_bytes(&b);
        reseal(&mut b);
        let _ = from_bytes(&b);
        let _ = from_bytes(&b[..cut.min(b.len())]);
    }

    #[test]
    fn random_npz_mutations_never_panic(
        edits in proptest::collection::vec((0usize..4096, any::<u8>()), 1..8),
        cut in 0usize..4096,
    ) {
        let mut b = to_npz_bytes(&model_with_metadata()).unwrap();
        for (pos, v) in edits {
            let n = b.len();
            b[pos % n] = v;
        }
        let _ = from_npz_bytes(&b);
        let _ = from_npz_bytes(&b[..cut.min(b.len())]);
    }
}

// ---- npz ----

#[test]
fn npz_round_trip_mixed_axes() {
    let m = mixed_model();
    let bytes = to_npz_bytes(&m).unwrap();
    assert_eq!(from_npz_bytes(&bytes).unwrap(), m);
    let dir = temp_dir("npz");
    let path = dir.join("m.npz");
    export_npz(&m, &path).unwrap();
    assert_eq!(import_npz(&path).unwrap(), m);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn npz_cores_are_c_order() {
    let m = mixed_model();
    let bytes = to_npz_bytes(&m).unwrap();
    let mut zip = zip::ZipArchive::new(std::io::Cursor::new(&bytes[..])).unwrap();
    let mut buf = Vec::new();
    std::io::Read::read_to_end(&mut zip.by_name("core_1.npy").unwrap(), &mut buf).unwrap();
    let (shape, data) = npy::parse_npy(&buf).unwrap();
    let c = m.tt().core(1);
    assert_eq!(shape, vec![c.r0, c.n, c.r1]);
    for a in 0..c.r0 {
        for i in 0..c.n {
            for b in 0..c.r1 {
                assert_eq!(data[(a * c.n + i) * c.r1 + b], c.at(a, i, b));
            }
        }
    }
}

/// Build an npz from named arrays (stored or deflated), like `np.savez`.
fn npz_of(entries: &[(&str, Vec<usize>, Vec<f64>)], deflate: bool) -> Vec<u8> {
    use std::io::Write;
    let mut z = zip::ZipWriter::new(std::io::Cursor::new(Vec::new()));
    let method = if deflate {
        zip::CompressionMethod::Deflated
    } else {
        zip::CompressionMethod::Stored
    };
    for (name, shape, data) in entries {
        let opts = zip::write::SimpleFileOptions::default().compression_method(method);
        z.start_file(*name, opts).unwrap();
        z.write_all(&npy::npy_bytes_f64(shape, data).unwrap())
            .unwrap();
    }
    z.finish().unwrap().into_inner()
}

#[test]
fn npz_without_axes_gives_points_or_discrete() {
    let c0 = vec![1.0, 2.0, 3.0, 4.0]; // (1, 2, 2)
    let c1 = vec![1.0, 0.0, 0.5, 0.0, 1.0, 0.5]; // (2, 3, 1)
    let bytes = npz_of(
        &[
            ("arr_0.npy", vec![1, 2, 2], c0.clone()),
            ("arr_1.npy", vec![2, 3, 1], c1.clone()),
        ],
        true,
    );
    let m = from_npz_bytes(&bytes).unwrap();
    assert_eq!(m.domain().axes(), &[Axis::Discrete(2), Axis::Discrete(3)]);
    // T[i, j] = sum_b c0[i, b] c1[b, j].
    let full = m.tt().full().unwrap();
    for i in 0..2 {
        for j in 0..3 {
            let want: f64 = (0..2).map(|b| c0[i * 2 + b] * c1[b * 3 + j]).sum();
            assert_eq!(full[i * 3 + j], want);
        }
    }
    let bytes = npz_of(
        &[
            ("core_0.npy", vec![1, 2, 2], c0),
            ("core_1.npy", vec![2, 3, 1], c1),
            ("nodes_1.npy", vec![3], vec![-1.0, 0.0, 4.0]),
        ],
        false,
    );
    let m = from_npz_bytes(&bytes).unwrap();
    assert_eq!(
        m.domain().axes(),
        &[Axis::Discrete(2), Axis::Points(vec![-1.0, 0.0, 4.0])]
    );
}

#[test]
fn npz_bad_inputs_are_format_errors() {
    let msg = |b: &[u8]| match from_npz_bytes(b) {
        Err(Error::Format(m)) => m,
        r => panic!("expected a format error, got {r:?}"),
    };
    assert!(msg(b"not a zip").contains("not a zip archive"));
    assert!(msg(&npz_of(&[("x.npy", vec![1], vec![1.0])], false)).contains("no core_0.npy"));
    let two_d = npz_of(&[("core_0.npy", vec![1, 2], vec![1.0, 2.0])], false);
    assert!(msg(&two_d).contains("3-dimensional"));
    let unchained = npz_of(
        &[
            ("core_0.npy", vec![1, 2, 2], vec![1.0; 4]),
            ("core_1.npy", vec![3, 2, 1], vec![1.0; 6]),
        ],
        false,
    );
    assert!(msg(&unchained).contains("cores"));
    let nan = npz_of(&[("core_0.npy", vec![1, 2, 1], vec![1.0, f64::NAN])], false);
    assert!(msg(&nan).contains("non-finite"));
    let unsorted = npz_of(
        &[
            ("core_0.npy", vec![1, 2, 1], vec![1.0, 2.0]),
            ("nodes_0.npy", vec![2], vec![1.0, 0.0]),
        ],
        false,
    );
    assert!(msg(&unsorted).contains("axis 0"));
    // axes.npy whose uniform parameters disagree with the stored nodes.
    let wrong = npz_of(
        &[
            ("core_0.npy", vec![1, 2, 1], vec![1.0, 2.0]),
            ("nodes_0.npy", vec![2], vec![0.0, 2.0]),
            ("axes.npy", vec![1, 4], vec![0.0, 0.0, 1.0, 2.0]),
        ],
        false,
    );
    assert!(msg(&wrong).contains("disagrees"));
}

/// `tests/data/numpy_tt.npz` was written by numpy 2.4 with `np.savez_compressed` (by
/// `tests/data/make_fixtures.py`): cores of shape (1,3,2), (2,4,1) with entries 0, 1, 2, ..., and
/// `nodes_1 = [0.5, 1, 2, 4]`, no `axes` entry.
#[test]
fn npz_written_by_numpy_loads() {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/numpy_tt.npz");
    let m = import_npz(path).unwrap();
    assert_eq!(m.tt().modes(), &[3, 4]);
    assert_eq!(m.tt().ranks(), &[1, 2, 1]);
    assert_eq!(
        m.domain().axes(),
        &[Axis::Discrete(3), Axis::Points(vec![0.5, 1.0, 2.0, 4.0])]
    );
    // g0[0, i, b] = 2 i + b, g1[b, j, 0] = 4 b + j (np.arange in C order).
    let full = m.tt().full().unwrap();
    for i in 0..3 {
        for j in 0..4 {
            let want: f64 = (0..2).map(|b| ((2 * i + b) * (4 * b + j)) as f64).sum();
            assert_eq!(full[i * 4 + j], want);
        }
    }
}

// ---- csv ----

#[test]
fn csv_comma_whitespace_and_header() {
    let (r, c, d) = csv::parse_csv("x,y,z\n1,2,3\n\n# note\n4, 5, 6e-1\n").unwrap();
    assert_eq!((r, c, d), (2, 3, vec![1.0, 2.0, 3.0, 4.0, 5.0, 0.6]));
    let (r, c, d) = csv::parse_csv("1 2\t3\n 4  5 6 \n").unwrap();
    assert_eq!((r, c, d), (2, 3, vec![1.0, 2.0, 3.0, 4.0, 5.0, 6.0]));
}

#[test]
fn csv_errors_name_the_line() {
    let err = |t: &str| match csv::parse_csv(t) {
        Err(Error::Format(m)) => m,
        r => panic!("expected an error, got {r:?}"),
    };
    assert!(err("a,b\n1,2\n3,x\n").contains("line 3, column 2: cannot parse \"x\""));
    assert!(err("1,2\n3\n").contains("line 2: 1 fields, but the first data row has 2"));
    assert!(err("1,2,3\n1,,2\n").contains("line 2, column 2: empty field"));
    assert!(err("a,b\n").contains("no data rows"));
}

fn model_with_metadata() -> TtFunction {
    let mut m = small_model();
    m.set_meta("ttgo.task_dims", "2").unwrap();
    m.set_meta("function", "rosenbrock-task · ünïcode").unwrap();
    m
}

#[test]
fn metadata_round_trips_in_version_2_and_absence_writes_version_1() {
    let m = model_with_metadata();
    let b = to_bytes(&m);
    assert_eq!(u32::from_le_bytes(b[8..12].try_into().unwrap()), 2);
    assert_eq!(from_bytes(&b).unwrap(), m);
    let plain = to_bytes(&small_model());
    assert_eq!(u32::from_le_bytes(plain[8..12].try_into().unwrap()), 1);
    assert!(from_bytes(&plain).unwrap().metadata().is_empty());
}

#[test]
fn every_truncation_and_flip_of_a_version_2_file_is_rejected() {
    let b = to_bytes(&model_with_metadata());
    for len in 0..b.len() {
        assert!(
            matches!(from_bytes(&b[..len]), Err(Error::Format(_))),
            "length {len}"
        );
    }
    assert_every_flip_is_rejected(&b);
}

#[test]
fn absurd_metadata_counts_are_errors_not_allocations() {
    let m = model_with_metadata();
    let mut b = to_bytes(&m);
    // The metadata count sits right after the axis records: 12 + 8 + 16 d + 8 + axes.
    let d = 2;
    let axes = 25 + 9;
    let at = 12 + 8 + 16 * d + 8 + axes;
    b[at..at + 8].copy_from_slice(&(u64::MAX / 2).to_le_bytes());
    reseal(&mut b);
    let msg = format_msg(from_bytes(&b));
    assert!(msg.contains("metadata"), "{msg}");
}

#[test]
fn npz_keeps_the_metadata_and_rejects_a_bad_metadata_entry() {
    // `tt convert` to .npz dropped it: an IK model or a policy came back as a plain TT.
    let m = model_with_metadata();
    let back = from_npz_bytes(&to_npz_bytes(&m).unwrap()).unwrap();
    assert_eq!(back.metadata(), m.metadata());
    assert_eq!(back.tt(), m.tt());
    // No metadata, no entry (files for numpy users stay as they were).
    let plain = to_npz_bytes(&small_model()).unwrap();
    let zip = zip::ZipArchive::new(std::io::Cursor::new(&plain[..])).unwrap();
    assert!(zip.file_names().all(|n| n != "metadata.json"));
    let with_meta = |json: &str| {
        use std::io::Write;
        let base = npz_of(&[("core_0.npy", vec![1, 2, 1], vec![1.0, 2.0])], false);
        let mut z = zip::ZipWriter::new_append(std::io::Cursor::new(base)).unwrap();
        z.start_file("metadata.json", zip::write::SimpleFileOptions::default())
            .unwrap();
        z.write_all(json.as_bytes()).unwrap();
        z.finish().unwrap().into_inner()
    };
    let ok = from_npz_bytes(&with_meta(r#"{"ik.kind": "ik"}"#)).unwrap();
    assert_eq!(ok.meta("ik.kind"), Some("ik"));
    for (json, needle) in [
        ("[1, 2]", "not a JSON object of strings"),
        (r#"{"a": 1}"#, "not a JSON object of strings"),
        ("{", "not a JSON object of strings"),
        (r#"{"tt.version": "9"}"#, "reserved"),
        (r#"{"": "x"}"#, "non-empty"),
    ] {
        match from_npz_bytes(&with_meta(json)) {
            Err(Error::Format(m)) => assert!(m.contains(needle), "{json}: {m}"),
            r => panic!("{json}: expected a format error, got {r:?}"),
        }
    }
}
