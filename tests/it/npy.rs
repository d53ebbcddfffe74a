//! NPY files written by numpy (2.4, `tests/data/npy/`, see `make.py` there) read as numpy
//! reads them; files we write read back by numpy when it is installed.

use granular_edmd::io::npy;
use std::path::PathBuf;

fn fixture(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data/npy")
        .join(name)
}

fn read(name: &str) -> npy::Array {
    npy::read_f64(&fixture(name)).unwrap_or_else(|e| panic!("{name}: {e}"))
}

#[test]
fn numpy_float_files_in_every_layout() {
    let c = read("f8_c.npy");
    assert_eq!(c.shape, vec![2, 3]);
    assert_eq!(c.data, vec![0.0, 1.0, 2.0, 3.0, 4.0, 5.0]);
    for name in ["f8_v2.npy", "f8_v3.npy", "f4_fortran.npy"] {
        assert_eq!(read(name), c, "{name}");
    }
    let big = read("f8_big_endian.npy");
    assert_eq!(big.shape, vec![3, 2]);
    assert_eq!(big.data, c.data);
    let f3 = read("f8_fortran_3d.npy");
    assert_eq!(f3.shape, vec![2, 3, 4]);
    assert_eq!(f3.data, (0..24).map(f64::from).collect::<Vec<_>>());
    let scalar = read("scalar.npy");
    assert_eq!((scalar.shape.len(), scalar.data), (0, vec![2.5]));
    let empty = read("empty.npy");
    assert_eq!((empty.shape, empty.data.len()), (vec![0, 2], 0));
}

#[test]
fn numpy_integer_files() {
    assert_eq!(npy::read_u32(&fixture("i8.npy")).unwrap(), vec![0, 1, 2, 7]);
    assert_eq!(
        npy::read_u32(&fixture("u4_big_endian.npy")).unwrap(),
        vec![0, 1, 2, 7]
    );
    let e = npy::read_u32(&fixture("i4_negative.npy"))
        .unwrap_err()
        .to_string();
    assert!(e.contains("value 1 is -1"), "{e}");
}

#[test]
fn unsupported_numpy_files_are_named_errors() {
    for (name, says) in [
        ("structured.npy", "structured dtypes"),
        ("complex.npy", "dtype <c16 is not float32 or float64"),
        ("i8.npy", "dtype <i8 is not float32 or float64"),
    ] {
        let e = npy::read_f64(&fixture(name)).unwrap_err().to_string();
        assert!(e.contains(name) && e.contains(says), "{name}: {e}");
    }
    let mut bytes = std::fs::read(fixture("f8_c.npy")).unwrap();
    bytes.extend([0; 8]);
    let e = npy::parse_f64(&bytes, "long.npy").unwrap_err().to_string();
    assert!(e.contains("8 bytes after the data"), "{e}");
}

/// numpy reads what we write (values, shape, dtype). Without python3 and numpy the test has
/// nothing to ask and says so, unless `GEDMD_REQUIRE_NUMPY` is set (CI sets it): then a
/// missing numpy fails too. numpy refusing our file always fails.
#[test]
fn numpy_reads_our_files() {
    let probe = std::process::Command::new("python3")
        .args(["-c", "import numpy"])
        .output();
    if !probe.is_ok_and(|o| o.status.success()) {
        assert!(
            std::env::var_os("GEDMD_REQUIRE_NUMPY").is_none(),
            "GEDMD_REQUIRE_NUMPY is set, but python3 cannot import numpy"
        );
        eprintln!("not checked: python3 with numpy is not available");
        return;
    }
    let dir = std::env::temp_dir().join(format!("gedmd-npy-numpy-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let (f, u) = (dir.join("f.npy"), dir.join("u.npy"));
    npy::write_f64(&f, &[3, 2], &[0.5, -1.0, 2.0, 1e300, -0.0, 7.25]).unwrap();
    npy::write_u32(&u, &[4], &[0, 1, 4_000_000_000, 7]).unwrap();
    let script = format!(
        "import numpy as np\nf = np.load({:?}); u = np.load({:?})\nprint(f.dtype, f.shape, f.tolist(), u.dtype, u.shape, u.tolist())",
        f.display().to_string(),
        u.display().to_string()
    );
    let out = std::process::Command::new("python3")
        .args(["-c", &script])
        .output()
        .expect("python3 ran a moment ago");
    std::fs::remove_dir_all(&dir).ok();
    assert!(
        out.status.success(),
        "numpy refused our files: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert_eq!(
        String::from_utf8_lossy(&out.stdout).trim(),
        "float64 (3, 2) [[0.5, -1.0], [2.0, 1e+300], [-0.0, 7.25]] uint32 (4,) [0, 1, 4000000000, 7]"
    );
}

/// A version 2 header may announce up to 4 GiB; the reader checks the announcement against
/// the file before reading it (the fuzzer found a 16-byte file that made it allocate 632 MiB).
#[test]
fn a_header_longer_than_the_file_is_refused_before_it_is_read() {
    let mut bytes = b"\x93NUMPY\x02\x00".to_vec();
    bytes.extend_from_slice(&u32::MAX.to_le_bytes());
    bytes.extend_from_slice(b"{'descr'");
    let e = granular_edmd::io::npy::parse_f64(&bytes, "f.npy")
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("truncated: its header announces 4294967295 bytes"),
        "{e}"
    );
}
