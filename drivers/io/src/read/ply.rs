//! PLY through `ply-rs-bw` (the maintained fork of `ply-rs`, which has been idle
//! since 2019): ascii, binary little- and big-endian, any scalar type for x, y, z.
//!
//! Its whole-element reader collects an element into a `Vec`, so this reader uses its
//! one-element parsers instead and streams: the header is read (bounded) and parsed by
//! the crate, then every element is parsed one at a time in file order — vertices
//! become points, other elements (faces, edges, before or after the vertices) are
//! parsed only to advance the stream and to notice a cut-off file.

use super::source::{
    buffered, consumed_bytes, read_header, Counted, LineError, LineReader, PointSource, ReadSeek,
    SourceInfo,
};
use super::{Format, ReadError};
use ply_rs_bw::parser::Parser;
use ply_rs_bw::ply::{ElementDef, Encoding, Property, PropertyAccess, PropertyType};
use std::io::BufReader;

const FORMAT: Format = Format::Ply;

/// A PLY header is a few dozen short lines.
const MAX_HEADER_BYTES: usize = 1 << 20;

/// The longest ascii element line accepted.
const MAX_LINE_BYTES: usize = 1 << 20;

/// One vertex; only x, y, z are kept (colour, normals, … are skipped).
struct Vertex {
    xyz: [f64; 3],
    seen: u8,
}

impl PropertyAccess for Vertex {
    fn new() -> Self {
        Vertex {
            xyz: [0.0; 3],
            seen: 0,
        }
    }
    fn set_property(&mut self, name: &str, property: Property) {
        let axis = match name {
            "x" => 0,
            "y" => 1,
            "z" => 2,
            _ => return,
        };
        let v = match property {
            Property::Char(v) => f64::from(v),
            Property::UChar(v) => f64::from(v),
            Property::Short(v) => f64::from(v),
            Property::UShort(v) => f64::from(v),
            Property::Int(v) => f64::from(v),
            Property::UInt(v) => f64::from(v),
            Property::Float(v) => f64::from(v),
            Property::Double(v) => v,
            _ => return,
        };
        self.xyz[axis] = v;
        self.seen |= 1 << axis;
    }
}

/// Elements other than `vertex` (faces, edges) are parsed and dropped.
struct Ignored;

impl PropertyAccess for Ignored {
    fn new() -> Self {
        Ignored
    }
}

/// A PLY file read an element at a time.
pub(super) struct PlySource {
    reader: BufReader<Counted>,
    encoding: Encoding,
    /// The elements in file order.
    elements: Vec<ElementDef>,
    vertex_element: usize,
    /// The element being read, and how many of it are done.
    at_element: usize,
    done_in_element: usize,
    vertex_parser: Parser<Vertex>,
    ignored_parser: Parser<Ignored>,
    lines: LineReader,
    header_lines: u64,
    len_bytes: u64,
    info: SourceInfo,
}

fn malformed(detail: String) -> ReadError {
    ReadError::Malformed {
        format: FORMAT,
        detail,
    }
}

/// Opens a PLY stream of `len_bytes` bytes (for progress) and parses its header.
pub(super) fn open(input: Box<dyn ReadSeek>, len_bytes: u64) -> Result<PlySource, ReadError> {
    let mut reader = buffered(input);
    let (header_bytes, _) = read_header(&mut reader, MAX_HEADER_BYTES, |l| {
        l.trim_ascii() == b"end_header"
    })
    .map_err(|e| match e {
        LineError::Io(e) => malformed(format!("header: {e}")),
        LineError::TooLong => malformed(format!(
            "header: no end_header in the first {MAX_HEADER_BYTES} bytes"
        )),
    })?;
    // ply-rs-bw reports a header that never ends (the input ended first) itself.
    let vertex_parser = Parser::<Vertex>::new();
    let header = vertex_parser
        .read_header(&mut &header_bytes[..])
        .map_err(|e| malformed(format!("header: {e}")))?;
    let elements: Vec<ElementDef> = header.elements.values().cloned().collect();
    let Some(vertex_element) = elements.iter().position(|e| e.name == "vertex") else {
        return Err(ReadError::NoCoordinates {
            format: FORMAT,
            detail: "no `element vertex` in the header".to_owned(),
        });
    };
    let vertex_def = elements.get(vertex_element);
    for axis in ["x", "y", "z"] {
        let ty = vertex_def
            .and_then(|v| v.properties.get(axis))
            .map(|p| &p.data_type);
        if !matches!(ty, Some(PropertyType::Scalar(_))) {
            let names: Vec<&str> = vertex_def
                .map(|v| v.properties.keys().map(String::as_str).collect())
                .unwrap_or_default();
            return Err(ReadError::NoCoordinates {
                format: FORMAT,
                detail: format!("vertex properties are: {}", names.join(" ")),
            });
        }
    }
    let declared = vertex_def.map_or(0, |v| v.count as u64);
    Ok(PlySource {
        reader,
        encoding: header.encoding,
        elements,
        vertex_element,
        at_element: 0,
        done_in_element: 0,
        vertex_parser,
        ignored_parser: Parser::<Ignored>::new(),
        lines: LineReader::new(true, MAX_LINE_BYTES),
        header_lines: header_bytes.iter().filter(|&&b| b == b'\n').count() as u64,
        len_bytes,
        info: SourceInfo {
            declared_points: Some(declared),
            ..SourceInfo::default()
        },
    })
}

/// A parse error: `Truncated` when it is the input ending, else `Malformed`.
fn element_error(element: &ElementDef, done: usize, e: &std::io::Error, line: String) -> ReadError {
    // ply-rs-bw sometimes wraps an end-of-file in another error kind; its message still
    // says so.
    let text = e.to_string();
    let eof = e.kind() == std::io::ErrorKind::UnexpectedEof
        || text.contains("UnexpectedEof")
        || text.contains("fill whole buffer");
    let detail = format!(
        "{line}element `{}` {} of {}: {e}",
        element.name, done, element.count
    );
    ReadError::ended_early_or_malformed(FORMAT, eof, detail)
}

impl PlySource {
    /// Parses the next element of `element`: `Some(xyz)` for a vertex, `None` else.
    fn next_element(&mut self, vertex: bool) -> Result<Option<[f64; 3]>, ReadError> {
        let Some(element) = self.elements.get(self.at_element) else {
            return Ok(None);
        };
        let done = self.done_in_element;
        let parsed: Result<Option<Vertex>, ReadError> = match self.encoding {
            Encoding::Ascii => {
                let more = self.lines.next_line(&mut self.reader).map_err(|e| {
                    let n = self.header_lines + self.lines.line_no() + 1;
                    malformed(match e {
                        LineError::Io(e) => format!("line {n}: {e}"),
                        LineError::TooLong => {
                            format!("line {n} is longer than {MAX_LINE_BYTES} bytes")
                        }
                    })
                })?;
                if !more {
                    return Err(ReadError::Truncated {
                        format: FORMAT,
                        detail: format!(
                            "header declares {} `{}` elements, found {done}",
                            element.count, element.name
                        ),
                    });
                }
                let n = self.header_lines + self.lines.line_no();
                let line = std::str::from_utf8(self.lines.line())
                    .map_err(|_| malformed(format!("line {n}: not UTF-8 text")))?;
                let at = format!("line {n}: ");
                if vertex {
                    self.vertex_parser
                        .read_ascii_element(line, element)
                        .map(Some)
                        .map_err(|e| element_error(element, done, &e, at))
                } else {
                    self.ignored_parser
                        .read_ascii_element(line, element)
                        .map(|_| None)
                        .map_err(|e| element_error(element, done, &e, at))
                }
            }
            Encoding::BinaryLittleEndian | Encoding::BinaryBigEndian => {
                let little = self.encoding == Encoding::BinaryLittleEndian;
                let r = &mut self.reader;
                let result = match (vertex, little) {
                    (true, true) => self.vertex_parser.read_little_endian_element(r, element),
                    (true, false) => self.vertex_parser.read_big_endian_element(r, element),
                    (false, true) => self
                        .ignored_parser
                        .read_little_endian_element(r, element)
                        .map(|_| Vertex::new()),
                    (false, false) => self
                        .ignored_parser
                        .read_big_endian_element(r, element)
                        .map(|_| Vertex::new()),
                };
                result
                    .map(|v| vertex.then_some(v))
                    .map_err(|e| element_error(element, done, &e, String::new()))
            }
        };
        match parsed? {
            Some(v) if v.seen == 0b111 => Ok(Some(v.xyz)),
            Some(_) => Err(malformed(format!("vertex {done}: x, y or z missing"))),
            None => Ok(None),
        }
    }
}

impl PointSource for PlySource {
    fn format(&self) -> Format {
        FORMAT
    }

    fn info(&self) -> &SourceInfo {
        &self.info
    }

    fn read_chunk(&mut self, out: &mut Vec<[f64; 3]>, max: usize) -> Result<bool, ReadError> {
        let max = max.max(1);
        let mut added = 0usize;
        while added < max {
            let Some(count) = self.elements.get(self.at_element).map(|e| e.count) else {
                break;
            };
            if self.done_in_element >= count {
                self.at_element += 1;
                self.done_in_element = 0;
                continue;
            }
            let vertex = self.at_element == self.vertex_element;
            if let Some(p) = self.next_element(vertex)? {
                out.push(p);
                added += 1;
            }
            self.done_in_element += 1;
        }
        Ok(added > 0)
    }

    fn progress(&self) -> (u64, u64) {
        (consumed_bytes(&self.reader), self.len_bytes)
    }
}
