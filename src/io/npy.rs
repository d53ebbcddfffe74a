//! NPY files as numpy writes and reads them, through `npyz`: written as `float64`/`uint32`, C order; read in format versions 1–3, either byte order, C or Fortran order, with errors that say what was found.

use crate::error::{Error, Result};
use npyz::{DType, NpyHeader, Order, TypeChar, WriterBuilder};
use std::path::Path;

/// Writes an `f64` array of the given shape (C order) atomically.
pub fn write_f64(path: &Path, shape: &[usize], data: &[f64]) -> Result<()> {
    write(path, "<f8", shape, data)
}

/// Writes a `u32` array of the given shape (C order) atomically.
pub fn write_u32(path: &Path, shape: &[usize], data: &[u32]) -> Result<()> {
    write(path, "<u4", shape, data)
}

fn write<T: npyz::Serialize + Copy>(
    path: &Path,
    descr: &str,
    shape: &[usize],
    data: &[T],
) -> Result<()> {
    assert_eq!(
        shape.iter().product::<usize>(),
        data.len(),
        "shape {shape:?} does not match {} values",
        data.len()
    );
    let dtype = DType::Plain(descr.parse().expect("a static type string"));
    let shape: Vec<u64> = shape.iter().map(|&d| d as u64).collect();
    let mut bytes = Vec::with_capacity(128 + std::mem::size_of_val(data));
    // Writes into memory cannot fail.
    let mut writer = npyz::WriteOptions::new()
        .dtype(dtype)
        .shape(&shape)
        .writer(&mut bytes)
        .begin_nd()
        .expect("an NPY header in memory");
    writer
        .extend(data.iter().copied())
        .expect("NPY data in memory");
    writer.finish().expect("an NPY file in memory");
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

/// A file's header, its plain dtype's kind and size, its shape, and exactly its data bytes.
struct Opened<'a> {
    header: NpyHeader,
    kind: TypeChar,
    size: u64,
    descr: String,
    shape: Vec<usize>,
    data: &'a [u8],
}

/// The file's header, checked against the data that follows it.
fn open<'a>(bytes: &'a [u8], name: &str) -> Result<Opened<'a>> {
    let bad = |m: String| Error::Input(format!("{name}: {m}"));
    // The header's length field, checked against the bytes there are before the header is
    // read: a version 2 or 3 file may announce up to 4 GiB of header, which the reader
    // would allocate whatever the file's size.
    if let Some(&[major, ..]) = bytes.get(6..8).filter(|_| bytes.starts_with(b"\x93NUMPY")) {
        let (field, start) = if major == 1 { (2, 10) } else { (4, 12) };
        let len = bytes
            .get(8..8 + field)
            .map(|b| b.iter().rev().fold(0usize, |n, &x| (n << 8) | x as usize));
        if let Some(len) = len
            && start + len > bytes.len()
        {
            return Err(bad(format!(
                "truncated: its header announces {len} bytes, the file has {} after the \
                 preamble",
                bytes.len().saturating_sub(start)
            )));
        }
    }
    let mut data = bytes;
    let header = NpyHeader::from_reader(&mut data)
        .map_err(|e| bad(format!("not a readable NPY file ({e})")))?;
    let DType::Plain(ty) = header.dtype() else {
        return Err(bad(format!(
            "structured dtypes ({}) are not supported: save one plain array per file",
            header.dtype().descr()
        )));
    };
    let descr = ty.to_string();
    let shape = header
        .shape()
        .iter()
        .map(|&d| usize::try_from(d))
        .collect::<std::result::Result<Vec<usize>, _>>()
        .map_err(|_| bad(format!("shape {:?} is too large", header.shape())))?;
    let item = ty.num_bytes().unwrap_or(0);
    let need = shape
        .iter()
        .try_fold(item, |n, &d| n.checked_mul(d))
        .ok_or_else(|| bad(format!("shape {shape:?} is too large")))?;
    if data.len() < need {
        return Err(bad(format!(
            "truncated or unreadable data ({} bytes, shape {shape:?} of {descr} needs {need})",
            data.len()
        )));
    }
    if data.len() > need {
        return Err(bad(format!(
            "{} bytes after the data its shape {shape:?} of {descr} holds",
            data.len() - need
        )));
    }
    Ok(Opened {
        kind: ty.type_char(),
        size: ty.size_field(),
        header,
        descr,
        shape,
        data,
    })
}

impl Opened<'_> {
    /// The values as `T`, in the file's order (the dtype was matched to `T` by the caller).
    fn values<T: npyz::Deserialize>(self, name: &str) -> Result<Vec<T>> {
        npyz::NpyFile::with_header(self.header, self.data)
            .into_vec()
            .map_err(|e| Error::Input(format!("{name}: unreadable data ({e})")))
    }
}

/// [`read_f64`] on bytes in memory; `name` labels errors.
pub fn parse_f64(bytes: &[u8], name: &str) -> Result<Array> {
    let bad = |m: String| Error::Input(format!("{name}: {m}"));
    let file = open(bytes, name)?;
    let (shape, fortran) = (file.shape.clone(), file.header.order() == Order::Fortran);
    let data: Vec<f64> = match (file.kind, file.size) {
        (TypeChar::Float, 8) => file.values(name)?,
        (TypeChar::Float, 4) => file
            .values::<f32>(name)?
            .into_iter()
            .map(f64::from)
            .collect(),
        _ => {
            return Err(bad(format!(
                "dtype {} is not float32 or float64",
                file.descr
            )));
        }
    };
    if let Some(i) = data.iter().position(|v| !v.is_finite()) {
        return Err(bad(format!(
            "value {i} (flat index) is {}: NaN and infinity are not allowed",
            data[i]
        )));
    }
    let data = if fortran && shape.len() > 1 {
        fortran_to_c(&data, &shape)
    } else {
        data
    };
    Ok(Array { shape, data })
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
    let file = open(bytes, name)?;
    if file.shape.len() != 1 {
        return Err(bad(format!(
            "shape {:?}, expected one dimension",
            file.shape
        )));
    }
    let wide: Vec<i128> = match (file.kind, file.size) {
        (TypeChar::Uint, 4) => widen(file.values::<u32>(name)?),
        (TypeChar::Uint, 8) => widen(file.values::<u64>(name)?),
        (TypeChar::Int, 4) => widen(file.values::<i32>(name)?),
        (TypeChar::Int, 8) => widen(file.values::<i64>(name)?),
        _ => {
            return Err(bad(format!(
                "dtype {} is not a 32- or 64-bit integer",
                file.descr
            )));
        }
    };
    wide.into_iter()
        .enumerate()
        .map(|(i, v)| u32::try_from(v).map_err(|_| bad(format!("value {i} is {v}, not a u32"))))
        .collect()
}

fn widen<T: Into<i128>>(values: Vec<T>) -> Vec<i128> {
    values.into_iter().map(Into::into).collect()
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

    /// An NPY version 1.0 file with this header text and data.
    fn npy_with_header(text: &str, data: &[u8]) -> Vec<u8> {
        let mut bytes = b"\x93NUMPY\x01\x00".to_vec();
        bytes.extend((text.len() as u16).to_le_bytes());
        bytes.extend(text.as_bytes());
        bytes.extend(data);
        bytes
    }

    #[test]
    fn headers_as_numpy_and_python_write_them() {
        let data: Vec<u8> = [0.0f64, 1.0, 2.0, 3.0, 4.0, 5.0]
            .iter()
            .flat_map(|v| v.to_be_bytes())
            .collect();
        let a = parse_f64(
            &npy_with_header(
                "{'descr': '>f8', 'fortran_order': True, 'shape': (3, 2), }          \n",
                &data,
            ),
            "t.npy",
        )
        .unwrap();
        assert_eq!(a.shape, vec![3, 2]);
        assert_eq!(a.data, vec![0.0, 3.0, 1.0, 4.0, 2.0, 5.0]);
        let scalar = npy_with_header(
            "{\"shape\":(),\"fortran_order\":False,\"descr\":\"<i4\"}\n",
            &7i32.to_le_bytes(),
        );
        let e = parse_u32(&scalar, "s.npy").unwrap_err().to_string();
        assert!(e.contains("expected one dimension"), "{e}");
        for (text, says) in [
            (
                "{'descr': [('x', '<f8')], 'fortran_order': False, 'shape': (2,)}\n",
                "structured dtypes",
            ),
            ("{'descr': '<f8', 'shape': (2,)}\n", "not a readable NPY"),
            (
                "{'descr': '<f8', 'fortran_order': False, 'shape': (two,)}\n",
                "not a readable NPY",
            ),
            (&format!("{}\n", "(".repeat(1000)), "not a readable NPY"),
            (
                "{'descr': 'zz', 'fortran_order': False, 'shape': ()}\n",
                "not a readable NPY",
            ),
        ] {
            let e = parse_f64(&npy_with_header(text, &[0; 16]), "h.npy")
                .unwrap_err()
                .to_string();
            assert!(e.contains("h.npy") && e.contains(says), "{text}: {e}");
        }
    }

    #[test]
    fn written_files_align_the_data_at_64_bytes() {
        let dir = std::env::temp_dir().join(format!("gedmd-npy-align-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let p = dir.join("a.npy");
        for shape in [vec![], vec![7], vec![2000, 2], vec![3, 4, 5]] {
            let n: usize = shape.iter().product();
            write_f64(&p, &shape, &vec![1.5; n]).unwrap();
            let bytes = std::fs::read(&p).unwrap();
            assert_eq!((bytes.len() - 8 * n) % 64, 0, "{shape:?}");
            assert_eq!(read_f64(&p).unwrap().shape, shape);
        }
        std::fs::remove_dir_all(&dir).ok();
    }
}
