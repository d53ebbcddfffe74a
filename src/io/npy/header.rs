//! The NPY header: the Python dict literal that gives dtype, order and shape, read and written.

/// Byte order and element type of an array, from its `descr`.
#[derive(Clone, Debug, PartialEq)]
pub(super) struct DType {
    /// `'f'` (float), `'i'` (signed) or `'u'` (unsigned integer); anything else is refused
    /// by the readers.
    pub kind: char,
    /// Bytes per element.
    pub size: usize,
    /// Big-endian storage (`'>'`); `'<'`, `'|'` and `'='` (native, this crate's targets are
    /// little-endian) read as little-endian.
    pub big_endian: bool,
    /// The `descr` as written, for messages.
    pub descr: String,
}

/// What the header says.
#[derive(Clone, Debug, PartialEq)]
pub(super) struct Header {
    pub dtype: DType,
    pub fortran_order: bool,
    pub shape: Vec<usize>,
}

/// A Python literal as NPY headers use them.
#[derive(Clone, Debug, PartialEq)]
enum Literal {
    Str(String),
    Bool(bool),
    Int(u64),
    /// A tuple or a list.
    Seq(Vec<Literal>),
    Dict(Vec<(Literal, Literal)>),
    None,
}

/// Deepest nesting accepted (structured dtypes nest lists of tuples; the fields we read do
/// not nest deeper than 2): bounds the parser's recursion on hostile input.
const MAX_DEPTH: usize = 32;

/// Splits an NPY file into its header and its data; errors say what is wrong.
pub(super) fn split(bytes: &[u8]) -> Result<(Header, &[u8]), String> {
    const MAGIC: &[u8] = b"\x93NUMPY";
    if bytes.len() < MAGIC.len() + 2 || &bytes[..MAGIC.len()] != MAGIC {
        return Err("not an NPY file (no \\x93NUMPY magic)".into());
    }
    let major = bytes[6];
    let (len_bytes, start) = match major {
        1 => (2, 10),
        2 | 3 => (4, 12),
        v => return Err(format!("NPY format version {v}.{} is not known", bytes[7])),
    };
    if bytes.len() < start {
        return Err("truncated header".into());
    }
    let len = bytes[8..8 + len_bytes]
        .iter()
        .rev()
        .fold(0usize, |l, &b| (l << 8) | usize::from(b));
    let end = start
        .checked_add(len)
        .filter(|&e| e <= bytes.len())
        .ok_or("truncated header")?;
    let text =
        std::str::from_utf8(&bytes[start..end]).map_err(|_| "header is not text".to_string())?;
    if major < 3 && !text.is_ascii() {
        return Err("header of a version 1 or 2 file is not ASCII".into());
    }
    Ok((parse_header(text)?, &bytes[end..]))
}

fn parse_header(text: &str) -> Result<Header, String> {
    let mut p = Parser {
        s: text.as_bytes(),
        i: 0,
    };
    let dict = match p.value(0)? {
        Literal::Dict(d) => d,
        _ => return Err("header is not a dict".into()),
    };
    p.space();
    if p.i != p.s.len() {
        return Err("header has text after its dict".into());
    }
    let get = |key: &str| {
        dict.iter()
            .find(|(k, _)| *k == Literal::Str(key.into()))
            .map(|(_, v)| v)
            .ok_or(format!("header has no '{key}'"))
    };
    let dtype = match get("descr")? {
        Literal::Str(d) => parse_descr(d)?,
        _ => return Err("structured dtypes (a list as 'descr') are not supported".into()),
    };
    let fortran_order = match get("fortran_order")? {
        Literal::Bool(b) => *b,
        _ => return Err("'fortran_order' is not True or False".into()),
    };
    let shape = match get("shape")? {
        Literal::Seq(dims) => dims
            .iter()
            .map(|d| match d {
                Literal::Int(n) => usize::try_from(*n).map_err(|_| "shape too large".to_string()),
                _ => Err("'shape' holds something other than integers".into()),
            })
            .collect::<Result<Vec<_>, _>>()?,
        _ => return Err("'shape' is not a tuple".into()),
    };
    Ok(Header {
        dtype,
        fortran_order,
        shape,
    })
}

fn parse_descr(d: &str) -> Result<DType, String> {
    let bad = || format!("dtype {d} is not understood");
    let mut chars = d.chars();
    let order = chars.next().ok_or_else(bad)?;
    let (big_endian, kind) = match order {
        '<' | '|' | '=' => (false, chars.next().ok_or_else(bad)?),
        '>' => (true, chars.next().ok_or_else(bad)?),
        c => (false, c),
    };
    let size: usize = chars.as_str().parse().map_err(|_| bad())?;
    Ok(DType {
        kind,
        size,
        big_endian,
        descr: d.to_string(),
    })
}

struct Parser<'a> {
    s: &'a [u8],
    i: usize,
}

impl Parser<'_> {
    fn space(&mut self) {
        while self.s.get(self.i).is_some_and(|c| c.is_ascii_whitespace()) {
            self.i += 1;
        }
    }

    fn eat(&mut self, c: u8) -> bool {
        self.space();
        let hit = self.s.get(self.i) == Some(&c);
        if hit {
            self.i += 1;
        }
        hit
    }

    fn value(&mut self, depth: usize) -> Result<Literal, String> {
        if depth > MAX_DEPTH {
            return Err("header nests too deeply".into());
        }
        self.space();
        let c = *self.s.get(self.i).ok_or("header ends early")?;
        match c {
            b'{' => {
                self.i += 1;
                let mut items = Vec::new();
                while !self.eat(b'}') {
                    let key = self.value(depth + 1)?;
                    if !self.eat(b':') {
                        return Err("header dict lacks a ':'".into());
                    }
                    items.push((key, self.value(depth + 1)?));
                    if !self.eat(b',') && !self.eat(b'}') {
                        return Err("header dict lacks a ',' or '}'".into());
                    } else if self.s[self.i - 1] == b'}' {
                        break;
                    }
                }
                Ok(Literal::Dict(items))
            }
            b'(' | b'[' => {
                let close = if c == b'(' { b')' } else { b']' };
                self.i += 1;
                let mut items = Vec::new();
                while !self.eat(close) {
                    items.push(self.value(depth + 1)?);
                    if !self.eat(b',') && !self.eat(close) {
                        return Err("header tuple or list lacks a ',' or its end".into());
                    } else if self.s[self.i - 1] == close {
                        break;
                    }
                }
                Ok(Literal::Seq(items))
            }
            b'\'' | b'"' => {
                self.i += 1;
                let start = self.i;
                while self.s.get(self.i).is_some_and(|&d| d != c) {
                    self.i += 1;
                }
                if self.i == self.s.len() {
                    return Err("header string is not closed".into());
                }
                let text = String::from_utf8_lossy(&self.s[start..self.i]).into_owned();
                self.i += 1;
                Ok(Literal::Str(text))
            }
            b'0'..=b'9' => {
                let start = self.i;
                while self.s.get(self.i).is_some_and(u8::is_ascii_digit) {
                    self.i += 1;
                }
                let digits = std::str::from_utf8(&self.s[start..self.i]).expect("ASCII digits");
                // Python 2's long suffix, as old numpy wrote shapes.
                if self.s.get(self.i) == Some(&b'L') {
                    self.i += 1;
                }
                digits
                    .parse()
                    .map(Literal::Int)
                    .map_err(|_| format!("header number {digits} is too large"))
            }
            _ => {
                for (word, lit) in [
                    ("True", Literal::Bool(true)),
                    ("False", Literal::Bool(false)),
                    ("None", Literal::None),
                ] {
                    if self.s[self.i..].starts_with(word.as_bytes()) {
                        self.i += word.len();
                        return Ok(lit);
                    }
                }
                Err(format!(
                    "header has an unexpected {:?} at byte {}",
                    c as char, self.i
                ))
            }
        }
    }
}

/// The bytes of a version 1.0 header (magic to newline) for a C-order array, padded with
/// spaces so that the data start at a multiple of 64 bytes, as numpy does.
pub(super) fn format(descr: &str, shape: &[usize]) -> Vec<u8> {
    let dims: Vec<String> = shape.iter().map(usize::to_string).collect();
    let shape = match dims.len() {
        1 => format!("({},)", dims[0]),
        _ => format!("({})", dims.join(", ")),
    };
    let mut dict = format!("{{'descr': '{descr}', 'fortran_order': False, 'shape': {shape}, }}");
    let unpadded = 10 + dict.len() + 1;
    dict.extend(std::iter::repeat_n(
        ' ',
        unpadded.next_multiple_of(64) - unpadded,
    ));
    dict.push('\n');
    let len = u16::try_from(dict.len()).expect("a header of a few numbers fits version 1.0");
    let mut out = b"\x93NUMPY\x01\x00".to_vec();
    out.extend(len.to_le_bytes());
    out.extend(dict.as_bytes());
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn headers_as_numpy_writes_them() {
        let h =
            parse_header("{'descr': '>f8', 'fortran_order': True, 'shape': (3L, 2), }          \n")
                .unwrap();
        assert_eq!(h.shape, vec![3, 2]);
        assert!(h.fortran_order && h.dtype.big_endian);
        assert_eq!((h.dtype.kind, h.dtype.size), ('f', 8));
        assert_eq!(
            parse_header("{\"shape\":(),\"fortran_order\":False,\"descr\":\"<i4\"}")
                .unwrap()
                .shape,
            Vec::<usize>::new()
        );
        for (text, says) in [
            (
                "{'descr': [('x', '<f8')], 'fortran_order': False, 'shape': (2,)}",
                "structured",
            ),
            ("{'descr': '<f8', 'shape': (2,)}", "no 'fortran_order'"),
            (
                "{'descr': '<f8', 'fortran_order': False, 'shape': (2,)} x",
                "after its dict",
            ),
            (
                "{'descr': '<f8', 'fortran_order': False, 'shape': (two,)}",
                "unexpected 't'",
            ),
            (&"(".repeat(1000), "nests too deeply"),
            (
                "{'descr': 'zz', 'fortran_order': False, 'shape': ()}",
                "not understood",
            ),
        ] {
            let e = parse_header(text).unwrap_err();
            assert!(e.contains(says), "{text}: {e}");
        }
    }

    #[test]
    fn written_headers_align_the_data_at_64_bytes() {
        for shape in [vec![], vec![7], vec![200_000, 2], vec![3, 4, 5]] {
            let h = format("<f8", &shape);
            assert_eq!(h.len() % 64, 0);
            let (back, rest) = split(&h).unwrap();
            assert!(rest.is_empty());
            assert_eq!(back.shape, shape);
        }
    }
}
