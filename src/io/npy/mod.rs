//! NPY files as numpy writes and reads them: written as `float64`/`uint32`, C order; read in format versions 1–3, either byte order, C or Fortran order.

use crate::error::{Error, Result};
use std::path::Path;

mod header;

/// Writes an `f64` array of the given shape (C order) atomically.
pub fn write_f64(path: &Path, shape: &[usize], data: &[f64]) -> Result<()> {
    write(path, "<f8", shape, data, |v| v.to_le_bytes())
}

/// Writes a `u32` array of the given shape (C order) atomically.
pub fn write_u32(path: &Path, shape: &[usize], data: &[u32]) -> Result<()> {
    write(path, "<u4", shape, data, |v| v.to_le_bytes())
}

fn write<T: Copy, const S: usize>(
    path: &Path,
    descr: &str,
    shape: &[usize],
    data: &[T],
    bytes_of: fn(T) -> [u8; S],
) -> Result<()> {
    assert_eq!(
        shape.iter().product::<usize>(),
        data.len(),
        "shape {shape:?} does not match {} values",
        data.len()
    );
    let mut bytes = header::format(descr, shape);
    bytes.reserve(S * data.len());
    for &v in data {
        bytes.extend(bytes_of(v));
    }
    crate::io::write_atomic(path, &bytes)
}

/// An array read from NPY: values as `f64` in C order, and the shape.
#[derive(Clone, Debug, PartialEq)]
pub struct Array {
    /// Shape, outermost first.
    pub shape: Vec<usize>,
    /// Values in C (row-major) order.
    pub data: Vec<f64>,
}

/// Reads a float32 or float64 NPY array of any shape, converting Fortran order to C order.
/// Truncated files, other dtypes and non-finite values are errors that say what was found.
pub fn read_f64(path: &Path) -> Result<Array> {
    let bytes = std::fs::read(path).map_err(|e| Error::io(path, e))?;
    parse_f64(&bytes, &path.display().to_string())
}

/// The file's header and exactly its data bytes.
fn open<'a>(bytes: &'a [u8], name: &str) -> Result<(header::Header, &'a [u8])> {
    let bad = |m: String| Error::Input(format!("{name}: {m}"));
    let (h, data) =
        header::split(bytes).map_err(|e| bad(format!("not a readable NPY file ({e})")))?;
    let need = h
        .shape
        .iter()
        .try_fold(h.dtype.size, |n, &d| n.checked_mul(d))
        .ok_or_else(|| bad(format!("shape {:?} is too large", h.shape)))?;
    if data.len() < need {
        return Err(bad(format!(
            "truncated or unreadable data ({} bytes, shape {:?} of {} needs {need})",
            data.len(),
            h.shape,
            h.dtype.descr
        )));
    }
    if data.len() > need {
        return Err(bad(format!(
            "{} bytes after the data its shape {:?} of {} holds",
            data.len() - need,
            h.shape,
            h.dtype.descr
        )));
    }
    Ok((h, data))
}

/// The elements of `data`, `S` bytes each, in little-endian order.
fn elements<const S: usize>(data: &[u8], big_endian: bool) -> impl Iterator<Item = [u8; S]> {
    data.chunks_exact(S).map(move |c| {
        let mut b: [u8; S] = c.try_into().expect("chunks of S bytes");
        if big_endian {
            b.reverse();
        }
        b
    })
}

/// [`read_f64`] on bytes in memory; `name` labels errors.
pub fn parse_f64(bytes: &[u8], name: &str) -> Result<Array> {
    let bad = |m: String| Error::Input(format!("{name}: {m}"));
    let (h, raw) = open(bytes, name)?;
    let big = h.dtype.big_endian;
    let data: Vec<f64> = match (h.dtype.kind, h.dtype.size) {
        ('f', 8) => elements(raw, big).map(f64::from_le_bytes).collect(),
        ('f', 4) => elements(raw, big)
            .map(|b| f64::from(f32::from_le_bytes(b)))
            .collect(),
        _ => {
            return Err(bad(format!(
                "dtype {} is not float32 or float64",
                h.dtype.descr
            )));
        }
    };
    if let Some(i) = data.iter().position(|v| !v.is_finite()) {
        return Err(bad(format!(
            "value {i} (flat index) is {}: NaN and infinity are not allowed",
            data[i]
        )));
    }
    let data = if h.fortran_order && h.shape.len() > 1 {
        fortran_to_c(&data, &h.shape)
    } else {
        data
    };
    Ok(Array {
        shape: h.shape,
        data,
    })
}

/// Reads an `(M, 2)` array (float32 or float64) as pairs; `what` says what the file should
/// hold, for the error.
pub fn read_pairs(path: &Path, what: &str) -> Result<Vec<[f64; 2]>> {
    let a = read_f64(path)?;
    if a.shape.len() != 2 || a.shape[1] != 2 {
        return Err(Error::Input(format!(
            "{}: shape {:?}; expected (M, 2) {what}",
            path.display(),
            a.shape
        )));
    }
    Ok(a.data.chunks_exact(2).map(|v| [v[0], v[1]]).collect())
}

/// Reads a one-dimensional NPY array of unsigned or signed 32- or 64-bit integers as `u32`
/// (indices such as species); negative or larger values are errors.
pub fn read_u32(path: &Path) -> Result<Vec<u32>> {
    let name = path.display().to_string();
    let bytes = std::fs::read(path).map_err(|e| Error::io(path, e))?;
    parse_u32(&bytes, &name)
}

/// [`read_u32`] on bytes in memory; `name` labels errors.
pub fn parse_u32(bytes: &[u8], name: &str) -> Result<Vec<u32>> {
    let bad = |m: String| Error::Input(format!("{name}: {m}"));
    let (h, raw) = open(bytes, name)?;
    if h.shape.len() != 1 {
        return Err(bad(format!("shape {:?}, expected one dimension", h.shape)));
    }
    let big = h.dtype.big_endian;
    let wide: Vec<i128> = match (h.dtype.kind, h.dtype.size) {
        ('u', 4) => elements(raw, big)
            .map(|b| i128::from(u32::from_le_bytes(b)))
            .collect(),
        ('u', 8) => elements(raw, big)
            .map(|b| i128::from(u64::from_le_bytes(b)))
            .collect(),
        ('i', 4) => elements(raw, big)
            .map(|b| i128::from(i32::from_le_bytes(b)))
            .collect(),
        ('i', 8) => elements(raw, big)
            .map(|b| i128::from(i64::from_le_bytes(b)))
            .collect(),
        _ => {
            return Err(bad(format!(
                "dtype {} is not a 32- or 64-bit integer",
                h.dtype.descr
            )));
        }
    };
    wide.into_iter()
        .enumerate()
        .map(|(i, v)| u32::try_from(v).map_err(|_| bad(format!("value {i} is {v}, not a u32"))))
        .collect()
}

fn fortran_to_c(data: &[f64], shape: &[usize]) -> Vec<f64> {
    let mut out = vec![0.0; data.len()];
    let mut idx = vec![0usize; shape.len()];
    for v in data {
        // `idx` runs through the array with the first index fastest (Fortran order).
        let mut c = 0;
        for (k, &i) in idx.iter().enumerate() {
            c = c * shape[k] + i;
        }
        out[c] = *v;
        for k in 0..shape.len() {
            idx[k] += 1;
            if idx[k] < shape[k] {
                break;
            }
            idx[k] = 0;
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn roundtrip_and_errors() {
        let dir = std::env::temp_dir().join(format!("gedmd-npy-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let p = dir.join("a.npy");
        write_f64(&p, &[2, 3], &[1.0, 2.0, 3.0, 4.0, 5.0, 6.0]).unwrap();
        let a = read_f64(&p).unwrap();
        assert_eq!(a.shape, vec![2, 3]);
        assert_eq!(a.data, vec![1.0, 2.0, 3.0, 4.0, 5.0, 6.0]);
        let bytes = std::fs::read(&p).unwrap();
        let e = parse_f64(&bytes[..bytes.len() - 5], "cut.npy")
            .unwrap_err()
            .to_string();
        assert!(e.contains("cut.npy") && e.contains("truncated"), "{e}");
        write_u32(&p, &[3], &[1, 2, 3]).unwrap();
        let e = read_f64(&p).unwrap_err().to_string();
        assert!(e.contains("dtype") && e.contains("<u4"), "{e}");
        write_f64(&p, &[2], &[1.0, f64::NAN]).unwrap();
        assert!(read_f64(&p).unwrap_err().to_string().contains("NaN"));
        let e = parse_f64(b"hello", "junk.npy").unwrap_err().to_string();
        assert!(
            e.contains("junk.npy") && e.contains("not a readable NPY"),
            "{e}"
        );
        std::fs::remove_dir_all(&dir).ok();
    }

    #[test]
    fn fortran_order_becomes_c_order() {
        // Fortran storage of [[1, 2, 3], [4, 5, 6]] is 1 4 2 5 3 6.
        assert_eq!(
            fortran_to_c(&[1.0, 4.0, 2.0, 5.0, 3.0, 6.0], &[2, 3]),
            vec![1.0, 2.0, 3.0, 4.0, 5.0, 6.0]
        );
    }
}
