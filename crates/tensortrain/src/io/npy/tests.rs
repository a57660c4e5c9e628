use super::*;
use std::io::Read;

fn data_path(name: &str) -> String {
    format!("{}/tests/data/{name}", env!("CARGO_MANIFEST_DIR"))
}

/// The entries of `tests/data/numpy_npy_cases.npz` (written by numpy, see
/// `tests/data/make_fixtures.py`).
fn numpy_case(name: &str) -> Vec<u8> {
    let bytes = std::fs::read(data_path("numpy_npy_cases.npz")).unwrap();
    let mut z = zip::ZipArchive::new(std::io::Cursor::new(bytes)).unwrap();
    let mut out = Vec::new();
    z.by_name(&format!("{name}.npy"))
        .unwrap()
        .read_to_end(&mut out)
        .unwrap();
    out
}

/// An npy file with a hand-written header (version 1.0, no padding rules).
fn hand_npy(header: &str, data: &[u8]) -> Vec<u8> {
    let mut b = MAGIC.to_vec();
    b.extend_from_slice(&[1, 0]);
    b.extend_from_slice(&(header.len() as u16).to_le_bytes());
    b.extend_from_slice(header.as_bytes());
    b.extend_from_slice(data);
    b
}

fn msg(r: Result<(Vec<usize>, Vec<f64>)>) -> String {
    match r {
        Err(Error::Format(m)) => m,
        r => panic!("expected a format error, got {r:?}"),
    }
}

const SIX: [f64; 6] = [0.0, 1.0, 2.0, 3.0, 4.0, 5.0];

#[test]
fn writer_matches_numpy_byte_for_byte() {
    assert_eq!(npy_bytes_f64(&[2, 3], &SIX).unwrap(), numpy_case("c_f8"));
    assert_eq!(
        npy_bytes_i64(&[6], &[0, 1, 2, 3, 4, 5]).unwrap(),
        numpy_case("c_i8")
    );
    assert_eq!(npy_bytes_f64(&[], &[3.5]).unwrap(), numpy_case("scalar"));
    assert_eq!(npy_bytes_f64(&[0, 3], &[]).unwrap(), numpy_case("empty"));
}

#[test]
fn reads_numpy_dtypes_and_orders() {
    for name in ["c_f8", "f_f4", "c_i4", "be_f8", "c_u2"] {
        assert_eq!(
            parse_npy(&numpy_case(name)).unwrap(),
            (vec![2, 3], SIX.to_vec()),
            "{name}"
        );
    }
    assert_eq!(
        parse_npy(&numpy_case("c_b1")).unwrap(),
        (vec![2, 3], vec![0.0, 1.0, 0.0, 1.0, 0.0, 1.0])
    );
    assert_eq!(
        parse_npy(&numpy_case("scalar")).unwrap(),
        (vec![], vec![3.5])
    );
    assert_eq!(
        parse_npy(&numpy_case("empty")).unwrap(),
        (vec![0, 3], vec![])
    );
    assert_eq!(
        read_npy(data_path("numpy_v2.npy")).unwrap(),
        (vec![2, 3], SIX.to_vec())
    );
}

#[test]
fn round_trip_shapes_and_alignment() {
    let shapes: [&[usize]; 5] = [&[], &[0], &[7], &[2, 3], &[2, 1, 3, 1]];
    for shape in shapes {
        let n: usize = shape.iter().product();
        let data: Vec<f64> = (0..n).map(|i| i as f64 * 0.5 - 1.0).collect();
        let b = npy_bytes_f64(shape, &data).unwrap();
        let hlen = u16::from_le_bytes([b[8], b[9]]) as usize;
        assert_eq!((10 + hlen) % 64, 0, "{shape:?}");
        assert_eq!(b[10 + hlen - 1], b'\n');
        assert_eq!(parse_npy(&b).unwrap(), (shape.to_vec(), data));
    }
    let ints = [-3i64, i64::from(i32::MIN), 1 << 40];
    let b = npy_bytes_i64(&[3], &ints).unwrap();
    assert_eq!(
        parse_npy(&b).unwrap().1,
        ints.iter().map(|&v| v as f64).collect::<Vec<_>>()
    );
    assert!(matches!(
        npy_bytes_f64(&[2, 2], &[1.0]),
        Err(Error::Shape(_))
    ));
}

#[test]
fn long_headers_use_version_2() {
    let shape = vec![1usize; 30000];
    let b = npy_bytes_f64(&shape, &[2.0]).unwrap();
    assert_eq!(b[6], 2);
    let hlen = u32::from_le_bytes([b[8], b[9], b[10], b[11]]) as usize;
    assert_eq!((12 + hlen) % 64, 0);
    assert_eq!(parse_npy(&b).unwrap(), (shape, vec![2.0]));
}

#[test]
fn file_round_trip() {
    let dir = std::env::temp_dir().join(format!("tt-npy-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let p = dir.join("x.npy");
    write_npy_f64(&p, &[3, 2], &SIX).unwrap();
    assert_eq!(read_npy(&p).unwrap(), (vec![3, 2], SIX.to_vec()));
    write_npy_i64(&p, &[2], &[7, -7]).unwrap();
    assert_eq!(read_npy(&p).unwrap(), (vec![2], vec![7.0, -7.0]));
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn header_variants_are_accepted() {
    let one = 1.0f64.to_le_bytes();
    let two = [1.0f64.to_le_bytes(), 2.0f64.to_le_bytes()].concat();
    // Double quotes, no trailing comma, other key order, extra whitespace, unknown keys.
    let h = "{ \"shape\" : (2,) , \"fortran_order\":False,'descr':'<f8'}\n";
    assert_eq!(
        parse_npy(&hand_npy(h, &two)).unwrap(),
        (vec![2], vec![1.0, 2.0])
    );
    let h = "{'descr': '<f8', 'fortran_order': False, 'shape': (), 'extra': 'x'}";
    assert_eq!(parse_npy(&hand_npy(h, &one)).unwrap(), (vec![], vec![1.0]));
    // Fortran order of a 1-D array is the same as C order.
    let h = "{'descr': '<f8', 'fortran_order': True, 'shape': (2,)}";
    assert_eq!(parse_npy(&hand_npy(h, &two)).unwrap().1, vec![1.0, 2.0]);
    // Fortran (2, 2, 2): element (i, j, k) at i + 2 j + 4 k.
    let f: Vec<u8> = (0..8).flat_map(|v| (v as f64).to_le_bytes()).collect();
    let h = "{'descr': '<f8', 'fortran_order': True, 'shape': (2, 2, 2)}";
    let (_, c) = parse_npy(&hand_npy(h, &f)).unwrap();
    let want: Vec<f64> = (0..8)
        .map(|c_idx| {
            let (i, j, k) = (c_idx / 4, (c_idx / 2) % 2, c_idx % 2);
            (i + 2 * j + 4 * k) as f64
        })
        .collect();
    assert_eq!(c, want);
    // Signed 1- and 2-byte integers are sign-extended.
    let h = "{'descr': '|i1', 'fortran_order': False, 'shape': (2,)}";
    assert_eq!(
        parse_npy(&hand_npy(h, &[0xff, 0x05])).unwrap().1,
        vec![-1.0, 5.0]
    );
    let h = "{'descr': '>i2', 'fortran_order': False, 'shape': (1,)}";
    assert_eq!(
        parse_npy(&hand_npy(h, &[0xff, 0xfe])).unwrap().1,
        vec![-2.0]
    );
}

#[test]
fn malformed_files_are_rejected() {
    let two = [1.0f64.to_le_bytes(), 2.0f64.to_le_bytes()].concat();
    let ok = "{'descr': '<f8', 'fortran_order': False, 'shape': (2,)}";
    assert!(msg(parse_npy(b"PK\x03\x04")).contains("not a .npy file"));
    let mut v9 = hand_npy(ok, &two);
    v9[6] = 9;
    assert!(msg(parse_npy(&v9)).contains("unsupported format version 9.0"));
    assert!(msg(parse_npy(&hand_npy(ok, &two[..8]))).contains("truncated"));
    assert!(
        msg(parse_npy(&hand_npy(ok, &[two.clone(), vec![0]].concat()))).contains("trailing bytes")
    );
    let mut short = hand_npy(ok, &two);
    short.truncate(20);
    assert!(msg(parse_npy(&short)).contains("truncated header"));
    let cases = [
        (
            "{'descr': '<c16', 'fortran_order': False, 'shape': (2,)}",
            "unsupported dtype",
        ),
        (
            "{'descr': '|f8', 'fortran_order': False, 'shape': (2,)}",
            "unsupported dtype",
        ),
        (
            "{'descr': [('a', '<f8')], 'fortran_order': False, 'shape': (2,)}",
            "structured",
        ),
        ("{'descr': '<f8', 'shape': (2,)}", "no 'fortran_order'"),
        (
            "{'descr': '<f8', 'fortran_order': 0, 'shape': (2,)}",
            "malformed header",
        ),
        (
            "{'descr': '<f8', 'fortran_order': False, 'shape': (-2,)}",
            "malformed header",
        ),
        (
            "{'descr': '<f8', 'fortran_order': False, 'shape': (2,)} x",
            "malformed header",
        ),
        (
            "{'descr': '<f8', 'fortran_order': False, 'shape': '2'}",
            "wrong type",
        ),
    ];
    for (h, want) in cases {
        let m = msg(parse_npy(&hand_npy(h, &two)));
        assert!(m.contains(want), "{h}: {m}");
    }
    // A shape whose size overflows is an error, not an allocation.
    let h = "{'descr': '<f8', 'fortran_order': False, 'shape': (4294967296, 4294967296, 16)}";
    assert!(msg(parse_npy(&hand_npy(h, &two))).contains("too large"));
    let h = "{'descr': '<f8', 'fortran_order': False, 'shape': (1000000000000,)}";
    assert!(msg(parse_npy(&hand_npy(h, &two))).contains("truncated"));
}

#[test]
fn every_truncation_of_a_numpy_file_is_an_error() {
    let b = numpy_case("f_f4");
    for len in 0..b.len() {
        assert!(parse_npy(&b[..len]).is_err(), "length {len}");
    }
}
