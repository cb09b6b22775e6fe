//! PLY through `ply-rs-bw` (the maintained fork of `ply-rs`, which has been idle
//! since 2019): ascii, binary little- and big-endian, any scalar type for x, y, z.

use super::{Format, ReadError};
use ply_rs_bw::parser::Parser;
use ply_rs_bw::ply::{Property, PropertyAccess, PropertyType};

const FORMAT: Format = Format::Ply;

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

/// Elements other than `vertex` (faces, edges) are parsed to advance the stream
/// and dropped.
struct Ignored;

impl PropertyAccess for Ignored {
    fn new() -> Self {
        Ignored
    }
}

pub(super) fn read(
    bytes: &[u8],
    out: &mut Vec<[f64; 3]>,
    progress: &mut dyn FnMut(u64, u64),
) -> Result<(), ReadError> {
    let mut src: &[u8] = bytes;
    let vertex_parser = Parser::<Vertex>::new();
    let header = vertex_parser
        .read_header(&mut src)
        .map_err(|e| ReadError::Malformed {
            format: FORMAT,
            detail: format!("header: {e}"),
        })?;
    let Some(vertex_def) = header.elements.get("vertex") else {
        return Err(ReadError::NoCoordinates {
            format: FORMAT,
            detail: "no `element vertex` in the header".to_owned(),
        });
    };
    for axis in ["x", "y", "z"] {
        match vertex_def.properties.get(axis).map(|p| &p.data_type) {
            Some(PropertyType::Scalar(_)) => {}
            _ => {
                let names: Vec<&str> = vertex_def.properties.keys().map(String::as_str).collect();
                return Err(ReadError::NoCoordinates {
                    format: FORMAT,
                    detail: format!("vertex properties are: {}", names.join(" ")),
                });
            }
        }
    }
    let total = vertex_def.count as u64;
    let ignored_parser = Parser::<Ignored>::new();
    for (_, element) in &header.elements {
        let result = if element.name == "vertex" {
            vertex_parser
                .read_payload_for_element(&mut src, element, &header)
                .map(|vs| {
                    out.reserve(vs.len());
                    out.extend(vs.iter().filter(|v| v.seen == 0b111).map(|v| v.xyz));
                })
        } else {
            ignored_parser
                .read_payload_for_element(&mut src, element, &header)
                .map(|_| ())
        };
        if let Err(e) = result {
            let detail = format!("element `{}`: {e}", element.name);
            // ply-rs-bw sometimes wraps an end-of-file in another error kind; its
            // message still says so.
            let text = e.to_string();
            let eof = e.kind() == std::io::ErrorKind::UnexpectedEof
                || text.contains("UnexpectedEof")
                || text.contains("fill whole buffer");
            return Err(ReadError::ended_early_or_malformed(FORMAT, eof, detail));
        }
        if element.name == "vertex" {
            // Every vertex got all three coordinates (checked in the header), so a
            // shortfall here means the parser stopped early.
            if (out.len() as u64) < total {
                return Err(ReadError::Truncated {
                    format: FORMAT,
                    detail: format!("header declares {total} vertices, found {}", out.len()),
                });
            }
            progress(total, total);
        }
    }
    Ok(())
}
