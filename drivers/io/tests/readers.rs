//! Every reader against files written independently of it: LAS/LAZ by the `las`
//! crate's writer, PCD and PLY as bytes built by hand here, XYZ as text. Coordinates
//! are UTM-sized so the f64 origin handling is exercised on every format.

use ri_io::{read_cloud, ClassSet, Format, GeoKeys, ReadError, ReadOptions, UpAxis};
use std::io::Cursor;

/// UTM-like points: easting ~273 000 m, northing ~5 274 000 m, with millimetre
/// fractions that an f32 on its own would lose (f32 spacing at 5.27e6 is 0.5 m).
fn utm_points() -> Vec<[f64; 3]> {
    (0..200)
        .map(|i| {
            let f = f64::from(i);
            [
                273_357.001 + 0.137 * f,
                5_274_357.002 + 0.071 * f,
                789.003 + 0.005 * (f * 0.7).sin(),
            ]
        })
        .collect()
}

/// Asserts every point came back within `tol_m` of the original, in order.
fn assert_points(cloud: &ri_io::PointCloud, expected: &[[f64; 3]], tol_m: f64) {
    assert_eq!(cloud.len(), expected.len(), "point count");
    for (i, e) in expected.iter().enumerate() {
        let got = cloud.point_world_m(i).expect("point exists");
        for a in 0..3 {
            assert!(
                (got[a] - e[a]).abs() <= tol_m,
                "point {i} axis {a}: got {} expected {}",
                got[a],
                e[a]
            );
        }
    }
}

fn write_las(points: &[[f64; 3]], compressed: bool, geo_keys: Option<&[u16]>) -> Vec<u8> {
    let mut builder = las::Builder::from((1, 2));
    builder.point_format = las::point::Format::new(1).expect("format 1");
    builder.point_format.is_compressed = compressed;
    // Millimetre quantisation, as surveys use.
    builder.transforms = las::Vector {
        x: las::Transform {
            scale: 0.001,
            offset: 273_000.0,
        },
        y: las::Transform {
            scale: 0.001,
            offset: 5_274_000.0,
        },
        z: las::Transform {
            scale: 0.001,
            offset: 0.0,
        },
    };
    if let Some(keys) = geo_keys {
        builder.vlrs.push(las::Vlr {
            user_id: "LASF_Projection".into(),
            record_id: 34735,
            description: String::new(),
            data: keys.iter().flat_map(|k| k.to_le_bytes()).collect(),
        });
    }
    let header = builder.into_header().expect("header");
    let mut writer = las::Writer::new(Cursor::new(Vec::new()), header).expect("writer");
    for p in points {
        writer
            .write_point(las::Point {
                x: p[0],
                y: p[1],
                z: p[2],
                gps_time: Some(0.0),
                ..Default::default()
            })
            .expect("write point");
    }
    writer.into_inner().expect("finish").into_inner()
}

#[test]
fn las_keeps_utm_millimetres_and_crs() {
    let pts = utm_points();
    let keys = [1u16, 1, 0, 2, 1024, 0, 1, 1, 3072, 0, 1, 32633];
    let bytes = write_las(&pts, false, Some(&keys));
    assert_eq!(Format::detect(Some("survey.las"), &bytes), Ok(Format::Las));
    let cloud = read_cloud(&bytes, Format::Las, &ReadOptions::default()).expect("read");
    // LAS stores millimetres; the reader must not lose any of them on the way to f32.
    assert_points(&cloud, &pts, 0.0006);
    assert_eq!(
        cloud.geo_keys.as_ref().map(GeoKeys::epsg),
        Some(Some(32633))
    );
    // The origin is near the data, so the f32 remainders are small.
    assert!((cloud.origin_m[0] - 273_370.0).abs() < 20.0);
}

#[test]
fn laz_reads_like_las() {
    let pts = utm_points();
    let bytes = write_las(&pts, true, None);
    assert_eq!(Format::sniff(&bytes), Some(Format::Laz));
    let cloud = read_cloud(&bytes, Format::Laz, &ReadOptions::default()).expect("read");
    assert_points(&cloud, &pts, 0.0006);
}

#[test]
fn truncated_las_and_laz_are_errors() {
    let pts = utm_points();
    for compressed in [false, true] {
        let bytes = write_las(&pts, compressed, None);
        let format = if compressed { Format::Laz } else { Format::Las };
        for cut in [bytes.len() - 7, bytes.len() / 2, 100] {
            let r = read_cloud(&bytes[..cut], format, &ReadOptions::default());
            assert!(
                matches!(
                    r,
                    Err(ReadError::Truncated { .. } | ReadError::Malformed { .. })
                ),
                "{format} cut at {cut}: {r:?}"
            );
        }
    }
    // An uncompressed cut is reported as truncated, with the numbers.
    let bytes = write_las(&pts, false, None);
    let err = read_cloud(
        &bytes[..bytes.len() - 10],
        Format::Las,
        &ReadOptions::default(),
    )
    .expect_err("truncated");
    let msg = err.to_string();
    assert!(
        msg.contains("truncated") && msg.contains("200 points"),
        "{msg}"
    );
}

fn pcd_header(data: &str, n: usize, fields: &str, size: &str, ty: &str, count: &str) -> String {
    format!(
        "# .PCD v0.7 - Point Cloud Data file format\nVERSION 0.7\nFIELDS {fields}\nSIZE {size}\n\
         TYPE {ty}\nCOUNT {count}\nWIDTH {n}\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS {n}\nDATA {data}\n"
    )
}

#[test]
fn pcd_ascii_with_f64_fields() {
    let pts = utm_points();
    let mut text = pcd_header(
        "ascii",
        pts.len(),
        "x y z intensity",
        "8 8 8 4",
        "F F F F",
        "1 1 1 1",
    );
    for p in &pts {
        text.push_str(&format!("{:.3} {:.3} {:.3} 7.5\n", p[0], p[1], p[2]));
    }
    let cloud = read_cloud(text.as_bytes(), Format::Pcd, &ReadOptions::default()).expect("read");
    assert_points(&cloud, &pts, 0.0006);
}

#[test]
fn pcd_binary_with_f32_and_nan_points() {
    // Organised PCL clouds mark missing returns with NaN; they are skipped and counted.
    let local: Vec<[f32; 3]> = vec![
        [1.25, -2.5, 0.125],
        [f32::NAN, f32::NAN, f32::NAN],
        [3.0, 4.0, -0.5],
    ];
    let mut bytes =
        pcd_header("binary", 3, "x y z rgb", "4 4 4 4", "F F F U", "1 1 1 1").into_bytes();
    for p in &local {
        for v in p {
            bytes.extend_from_slice(&v.to_le_bytes());
        }
        bytes.extend_from_slice(&0x00ff_0000u32.to_le_bytes());
    }
    let cloud = read_cloud(&bytes, Format::Pcd, &ReadOptions::default()).expect("read");
    assert_eq!(cloud.non_finite, 1);
    let expected = [[1.25, -2.5, 0.125], [3.0, 4.0, -0.5]];
    assert_points(&cloud, &expected, 1e-6);

    // Cut inside the last record.
    let r = read_cloud(
        &bytes[..bytes.len() - 5],
        Format::Pcd,
        &ReadOptions::default(),
    );
    assert!(matches!(r, Err(ReadError::Truncated { .. })), "{r:?}");
}

#[test]
fn pcd_problems_are_errors() {
    let opts = ReadOptions::default();
    // No z field.
    let text = pcd_header("ascii", 1, "x y intensity", "4 4 4", "F F F", "1 1 1") + "1 2 3\n";
    let r = read_cloud(text.as_bytes(), Format::Pcd, &opts);
    assert!(matches!(r, Err(ReadError::NoCoordinates { .. })), "{r:?}");
    // A word where a number belongs.
    let text = pcd_header("ascii", 2, "x y z", "4 4 4", "F F F", "1 1 1") + "1 2 3\n1 two 3\n";
    let r = read_cloud(text.as_bytes(), Format::Pcd, &opts);
    assert!(matches!(r, Err(ReadError::Malformed { .. })), "{r:?}");
    // Fewer lines than POINTS says.
    let text = pcd_header("ascii", 3, "x y z", "4 4 4", "F F F", "1 1 1") + "1 2 3\n";
    let r = read_cloud(text.as_bytes(), Format::Pcd, &opts);
    assert!(matches!(r, Err(ReadError::Truncated { .. })), "{r:?}");
    // A header that is not PCD at all.
    let r = read_cloud(b"VERSION 0.7\nFIELDS x y z\nnonsense\n", Format::Pcd, &opts);
    assert!(r.is_err(), "{r:?}");
}

fn ply_header(format: &str, n: usize, xyz_type: &str) -> String {
    format!(
        "ply\nformat {format} 1.0\ncomment written by hand\nelement vertex {n}\n\
         property {xyz_type} x\nproperty {xyz_type} y\nproperty {xyz_type} z\nproperty uchar red\n\
         element face 1\nproperty list uchar int vertex_indices\nend_header\n"
    )
}

#[test]
fn ply_ascii_with_a_face_element() {
    let pts = utm_points();
    let mut text = ply_header("ascii", pts.len(), "double");
    for p in &pts {
        text.push_str(&format!("{:.3} {:.3} {:.3} 200\n", p[0], p[1], p[2]));
    }
    text.push_str("3 0 1 2\n");
    let cloud = read_cloud(text.as_bytes(), Format::Ply, &ReadOptions::default()).expect("read");
    assert_points(&cloud, &pts, 0.0006);
}

fn ply_binary_le(pts: &[[f64; 3]]) -> Vec<u8> {
    let mut bytes = ply_header("binary_little_endian", pts.len(), "double").into_bytes();
    for p in pts {
        for v in p {
            bytes.extend_from_slice(&v.to_le_bytes());
        }
        bytes.push(200);
    }
    bytes.push(3);
    for i in 0i32..3 {
        bytes.extend_from_slice(&i.to_le_bytes());
    }
    bytes
}

#[test]
fn ply_binary_little_endian() {
    let pts = utm_points();
    let bytes = ply_binary_le(&pts);
    assert_eq!(Format::sniff(&bytes), Some(Format::Ply));
    let cloud = read_cloud(&bytes, Format::Ply, &ReadOptions::default()).expect("read");
    assert_points(&cloud, &pts, 0.0006);
}

#[test]
fn ply_float_y_up_is_remapped() {
    // A graphics-style y-up file: the elevation is y.
    let mut bytes = b"ply\nformat binary_little_endian 1.0\nelement vertex 2\nproperty float x\n\
property float y\nproperty float z\nend_header\n"
        .to_vec();
    for v in [1.0f32, 0.5, 2.0, 3.0, 0.25, 4.0] {
        bytes.extend_from_slice(&v.to_le_bytes());
    }
    let opts = ReadOptions {
        up_axis: UpAxis::Y,
        ..ReadOptions::default()
    };
    let cloud = read_cloud(&bytes, Format::Ply, &opts).expect("read");
    // (x, y, z) → (z, x, y): elevation is the input's y.
    assert_points(&cloud, &[[2.0, 1.0, 0.5], [4.0, 3.0, 0.25]], 1e-6);
}

#[test]
fn ply_problems_are_errors() {
    let pts = utm_points();
    let opts = ReadOptions::default();
    let bytes = ply_binary_le(&pts);
    // Cut in the vertex list, and cut in the face list.
    for cut in [bytes.len() / 2, bytes.len() - 3] {
        let r = read_cloud(&bytes[..cut], Format::Ply, &opts);
        assert!(
            matches!(r, Err(ReadError::Truncated { .. })),
            "cut {cut}: {r:?}"
        );
    }
    // Ascii with a word in place of a number.
    let text = ply_header("ascii", 1, "float") + "1 2 zzz 4\n3 0 1 2\n";
    let r = read_cloud(text.as_bytes(), Format::Ply, &opts);
    assert!(matches!(r, Err(ReadError::Malformed { .. })), "{r:?}");
    // No z property.
    let text = "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\nend_header\n1 2\n";
    let r = read_cloud(text.as_bytes(), Format::Ply, &opts);
    assert!(matches!(r, Err(ReadError::NoCoordinates { .. })), "{r:?}");
    // A broken header.
    let r = read_cloud(
        b"ply\nformat ascii 1.0\nelement vertex x\nend_header\n",
        Format::Ply,
        &opts,
    );
    assert!(matches!(r, Err(ReadError::Malformed { .. })), "{r:?}");
}

#[test]
fn xyz_text_variants() {
    let pts = utm_points();
    let opts = ReadOptions::default();
    // Space-separated, no header, comments and blank lines.
    let mut text = String::from("# exported by hand\n\n");
    for p in &pts {
        text.push_str(&format!("{:.3} {:.3} {:.3}\n", p[0], p[1], p[2]));
    }
    let cloud = read_cloud(text.as_bytes(), Format::Xyz, &opts).expect("read");
    assert_points(&cloud, &pts, 0.0006);
    // CSV with a header naming the columns in another order.
    let mut csv = String::from("id,Z,X,Y\n");
    for (i, p) in pts.iter().enumerate() {
        csv.push_str(&format!("{i},{:.3},{:.3},{:.3}\r\n", p[2], p[0], p[1]));
    }
    let cloud = read_cloud(csv.as_bytes(), Format::Xyz, &opts).expect("read");
    assert_points(&cloud, &pts, 0.0006);
}

#[test]
fn xyz_problems_are_errors() {
    let opts = ReadOptions::default();
    let r = read_cloud(b"1 2 3\n4 5\n6 7 8\n", Format::Xyz, &opts);
    let msg = format!("{}", r.as_ref().expect_err("short line"));
    assert!(
        matches!(r, Err(ReadError::Malformed { .. })) && msg.contains("line 2"),
        "{msg}"
    );
    let r = read_cloud(b"1 2 3\n4 5 abc\n", Format::Xyz, &opts);
    assert!(matches!(r, Err(ReadError::Malformed { .. })), "{r:?}");
    // Cut mid-line at the end of the file.
    let r = read_cloud(b"1 2 3\n4 5 6\n7 8", Format::Xyz, &opts);
    assert!(matches!(r, Err(ReadError::Truncated { .. })), "{r:?}");
    let r = read_cloud(b"# only a comment\n", Format::Xyz, &opts);
    assert!(matches!(r, Err(ReadError::NoPoints { .. })), "{r:?}");
    let r = read_cloud(&[0xff, 0xfe, 0x00, 0x31], Format::Xyz, &opts);
    assert!(matches!(r, Err(ReadError::Malformed { .. })), "{r:?}");
}

#[test]
fn garbage_never_panics() {
    // Random-ish bytes behind each signature: every reader must answer with an error.
    let mut seed = 0x2545_f491_4f6c_dd1du64;
    let mut noise = |n: usize| -> Vec<u8> {
        (0..n)
            .map(|_| {
                seed ^= seed << 13;
                seed ^= seed >> 7;
                seed ^= seed << 17;
                (seed >> 24) as u8
            })
            .collect()
    };
    let las = write_las(&utm_points(), true, None);
    for round in 0..40 {
        let mut corrupt = las.clone();
        let at = 240 + round * 97 % (las.len() - 260);
        let junk = noise(16);
        corrupt[at..at + 16].copy_from_slice(&junk);
        let _ = read_cloud(&corrupt, Format::Laz, &ReadOptions::default());
        for (prefix, format) in [
            (&b"ply\nformat binary_little_endian 1.0\nelement vertex 9\nproperty float x\nproperty float y\nproperty float z\nend_header\n"[..], Format::Ply),
            (&b"VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH 9\nHEIGHT 1\nPOINTS 9\nDATA binary\n"[..], Format::Pcd),
        ] {
            let mut bytes = prefix.to_vec();
            bytes.extend(noise(round * 3));
            let _ = read_cloud(&bytes, format, &ReadOptions::default());
        }
    }
}

#[test]
fn las_class_filter_keeps_only_the_given_codes() {
    // Ground (2), high vegetation (5) and building (6) points, written by `las`.
    let mut builder = las::Builder::from((1, 2));
    builder.point_format = las::point::Format::new(1).expect("format 1");
    let header = builder.into_header().expect("header");
    let mut writer = las::Writer::new(Cursor::new(Vec::new()), header).expect("writer");
    let mut want_ground = 0;
    for i in 0..300u32 {
        let class = [2u8, 5, 6][(i % 3) as usize];
        want_ground += usize::from(class == 2);
        writer
            .write_point(las::Point {
                x: f64::from(i) * 0.01,
                y: 1.0,
                z: if class == 2 { 0.0 } else { 12.0 },
                classification: las::point::Classification::new(class).expect("class"),
                gps_time: Some(0.0),
                ..Default::default()
            })
            .expect("write point");
    }
    let bytes = writer.into_inner().expect("finish").into_inner();
    let all = read_cloud(&bytes, Format::Las, &ReadOptions::default()).expect("all");
    assert_eq!(all.len(), 300);
    let ground_only = ReadOptions {
        las_classes: Some(ClassSet::from_codes(&[2])),
        ..ReadOptions::default()
    };
    let ground = read_cloud(&bytes, Format::Las, &ground_only).expect("ground");
    assert_eq!(ground.len(), want_ground);
    assert!(
        ground.max_m[2] < 1e-9,
        "no 12 m canopy or roof point survives"
    );
    let two = ReadOptions {
        las_classes: Some(ClassSet::from_codes(&[2, 6])),
        ..ReadOptions::default()
    };
    assert_eq!(
        read_cloud(&bytes, Format::Las, &two).expect("2+6").len(),
        200
    );
    // No point of the class: a clear error, not an empty map.
    let water = ReadOptions {
        las_classes: Some(ClassSet::from_codes(&[9])),
        ..ReadOptions::default()
    };
    assert!(matches!(
        read_cloud(&bytes, Format::Las, &water),
        Err(ReadError::NoPoints { .. })
    ));
    // A class filter on a format without classes is refused.
    assert!(read_cloud(b"0 0 0\n1 1 1\n", Format::Xyz, &ground_only).is_err());
}

// --- Issue #9, defect 4: XYZ/CSV must never misread silently. ---

#[test]
fn xyz_empty_field_is_an_error_naming_the_line_not_a_column_shift() {
    // Merging separator runs used to read `0.1,0.1,,250` as z = 250.
    let opts = ReadOptions::default();
    let text = "0.0,0.0,100.0\n0.1,0.1,,250\n0.2,0.2,100.0\n";
    let err = read_cloud(text.as_bytes(), Format::Xyz, &opts).expect_err("empty z");
    let msg = err.to_string();
    assert!(
        matches!(err, ReadError::Malformed { .. })
            && msg.contains("line 2")
            && msg.contains("empty"),
        "{msg}"
    );
    // Tab-separated: an empty cell is just as much an error.
    let err = read_cloud(b"1\t2\t3\n4\t\t6\t7\n", Format::Xyz, &opts).expect_err("empty y");
    assert!(err.to_string().contains("line 2"), "{err}");
    // An empty field in a column that is not x, y or z shifts nothing and is fine.
    let cloud = read_cloud(b"x,y,z,i\n1,2,3,\n4,5,6,9\n", Format::Xyz, &opts).expect("read");
    assert_points(&cloud, &[[1.0, 2.0, 3.0], [4.0, 5.0, 6.0]], 1e-5);
}

#[test]
fn xyz_semicolons_with_decimal_commas_read_as_numbers() {
    // A European spreadsheet export: `;` between fields, `,` as the decimal mark.
    let expected: Vec<[f64; 3]> = (0..50)
        .map(|i| {
            let f = f64::from(i);
            [0.12 + f, 3.4 + 0.5 * f, 0.5 + 0.01 * f]
        })
        .collect();
    let mut text = String::from("x;y;z\n");
    for p in &expected {
        let s = format!("{:.2};{:.2};{:.2}\n", p[0], p[1], p[2]).replace('.', ",");
        text.push_str(&s);
    }
    assert!(text.contains("0,12;3,40;0,50"), "{text}");
    let cloud = read_cloud(text.as_bytes(), Format::Xyz, &ReadOptions::default()).expect("read");
    assert_points(&cloud, &expected, 1e-5);
    // Without a header too.
    let cloud = read_cloud(
        b"0,12;3,4;0,5\n1;2;3\n",
        Format::Xyz,
        &ReadOptions::default(),
    )
    .expect("read");
    assert_points(&cloud, &[[0.12, 3.4, 0.5], [1.0, 2.0, 3.0]], 1e-5);
}

#[test]
fn xyz_cr_only_line_ends_read_every_point() {
    let pts = utm_points();
    let mut text = String::new();
    for p in pts.iter().take(100) {
        text.push_str(&format!("{:.3} {:.3} {:.3}\r", p[0], p[1], p[2]));
    }
    let cloud = read_cloud(text.as_bytes(), Format::Xyz, &ReadOptions::default()).expect("read");
    assert_points(&cloud, &pts[..100], 0.0006);
    // Line numbers count CR-only line ends too.
    let err = read_cloud(
        b"1 2 3\r4 5 6\r7 8\r9 9 9\r",
        Format::Xyz,
        &ReadOptions::default(),
    )
    .expect_err("short line");
    assert!(err.to_string().contains("line 3"), "{err}");
}

#[test]
fn xyz_utf8_bom_keeps_the_first_point_and_the_header() {
    let opts = ReadOptions::default();
    // No header: the first line is a point.
    let bytes = b"\xEF\xBB\xBF1.5 2.5 3.5\n4 5 6\n";
    assert_eq!(Format::detect(None, bytes), Ok(Format::Xyz));
    let cloud = read_cloud(bytes, Format::Xyz, &opts).expect("read");
    assert_points(&cloud, &[[1.5, 2.5, 3.5], [4.0, 5.0, 6.0]], 1e-5);
    // A header after the BOM still names the columns: z first.
    let bytes = b"\xEF\xBB\xBFz,x,y\n30,10,20\n31,11,21\n";
    let cloud = read_cloud(bytes, Format::Xyz, &opts).expect("read");
    assert_points(&cloud, &[[10.0, 20.0, 30.0], [11.0, 21.0, 31.0]], 1e-5);
}

#[test]
fn xyz_separator_is_decided_once_per_file() {
    let opts = ReadOptions::default();
    // Spaces after commas are part of the comma layout.
    let cloud = read_cloud(b"1, 2, 3\n4, 5, 6\n", Format::Xyz, &opts).expect("read");
    assert_points(&cloud, &[[1.0, 2.0, 3.0], [4.0, 5.0, 6.0]], 1e-5);
    // A line in another layout is an error naming it, not a guess.
    let err = read_cloud(b"1,2,3\n4 5 6\n", Format::Xyz, &opts).expect_err("mixed");
    assert!(err.to_string().contains("line 2"), "{err}");
    // Runs of spaces (aligned columns) are one separator.
    let cloud = read_cloud(b"  1   2    3\n 10  20   30\n", Format::Xyz, &opts).expect("read");
    assert_points(&cloud, &[[1.0, 2.0, 3.0], [10.0, 20.0, 30.0]], 1e-5);
}

// --- Issue #9, defect 5: PCD padding fields. ---

/// Points with an intensity that differs from z, so a shifted column shows.
fn padded_points() -> Vec<([f64; 3], f32)> {
    (0..40)
        .map(|i| {
            let f = f64::from(i);
            (
                [10.0 + f, 20.0 + 0.5 * f, 1.25 + 0.01 * f],
                500.0 + i as f32,
            )
        })
        .collect()
}

#[test]
fn pcd_padding_field_before_z_does_not_shift_columns() {
    let pts = padded_points();
    let expected: Vec<[f64; 3]> = pts.iter().map(|(p, _)| *p).collect();
    let opts = ReadOptions::default();
    // PCL names padding `_`; here 4 bytes of it sit between y and z.
    let fields = "x y _ z intensity";
    let (size, ty, count) = ("8 8 1 8 4", "F F U F F", "1 1 4 1 1");

    let mut text = pcd_header("ascii", pts.len(), fields, size, ty, count);
    for (p, i) in &pts {
        text.push_str(&format!("{} {} 0 0 0 0 {} {}\n", p[0], p[1], p[2], i));
    }
    let cloud = read_cloud(text.as_bytes(), Format::Pcd, &opts).expect("ascii");
    assert_points(&cloud, &expected, 1e-5);

    let mut bin = pcd_header("binary", pts.len(), fields, size, ty, count).into_bytes();
    for (p, i) in &pts {
        bin.extend_from_slice(&p[0].to_le_bytes());
        bin.extend_from_slice(&p[1].to_le_bytes());
        bin.extend_from_slice(&[0xAB; 4]);
        bin.extend_from_slice(&p[2].to_le_bytes());
        bin.extend_from_slice(&i.to_le_bytes());
    }
    let cloud = read_cloud(&bin, Format::Pcd, &opts).expect("binary");
    assert_points(&cloud, &expected, 1e-5);

    // Padding first, as in PCL's aligned point types.
    let mut bin = pcd_header(
        "binary",
        pts.len(),
        "_ x y z",
        "4 8 8 8",
        "F F F F",
        "1 1 1 1",
    )
    .into_bytes();
    for (p, _) in &pts {
        bin.extend_from_slice(&[0u8; 4]);
        p.iter()
            .for_each(|v| bin.extend_from_slice(&v.to_le_bytes()));
    }
    let cloud = read_cloud(&bin, Format::Pcd, &opts).expect("binary, padding first");
    assert_points(&cloud, &expected, 1e-5);
}

/// binary_compressed written by `pcd-rs`'s own writer (an LZF block, column-major).
fn pcd_compressed(pts: &[([f64; 3], f32)]) -> Vec<u8> {
    use pcd_rs::{DataKind, DynRecord, Field, Schema, ValueKind, WriterInit};
    let schema: Schema = [
        ("x", ValueKind::F64, 1),
        ("y", ValueKind::F64, 1),
        ("_", ValueKind::U8, 4),
        ("z", ValueKind::F64, 1),
        ("intensity", ValueKind::F32, 1),
    ]
    .into_iter()
    .collect();
    let mut out = Cursor::new(Vec::new());
    let mut writer = WriterInit {
        width: pts.len() as u64,
        height: 1,
        viewpoint: Default::default(),
        data_kind: DataKind::BinaryCompressed,
        schema: Some(schema),
        version: None,
    }
    .build_from_writer::<DynRecord, _>(&mut out)
    .expect("writer");
    for (p, i) in pts {
        writer
            .push(&DynRecord(vec![
                Field::F64(vec![p[0]]),
                Field::F64(vec![p[1]]),
                Field::U8(vec![7; 4]),
                Field::F64(vec![p[2]]),
                Field::F32(vec![*i]),
            ]))
            .expect("push");
    }
    writer.finish().expect("finish");
    out.into_inner()
}

#[test]
fn pcd_binary_compressed_with_padding_reads_z_from_z() {
    let pts = padded_points();
    let expected: Vec<[f64; 3]> = pts.iter().map(|(p, _)| *p).collect();
    let bytes = pcd_compressed(&pts);
    assert!(
        String::from_utf8_lossy(&bytes).contains("DATA binary_compressed"),
        "the writer made a compressed file"
    );
    let cloud = read_cloud(&bytes, Format::Pcd, &ReadOptions::default()).expect("read");
    assert_points(&cloud, &expected, 1e-5);
    // A cut block, and sizes that lie, are errors.
    let r = read_cloud(
        &bytes[..bytes.len() - 9],
        Format::Pcd,
        &ReadOptions::default(),
    );
    assert!(matches!(r, Err(ReadError::Truncated { .. })), "{r:?}");
    let at = bytes
        .windows(22)
        .position(|w| w == b"DATA binary_compressed")
        .expect("DATA line")
        + 23;
    let mut lying = bytes.clone();
    // Decompressed size: claims 4 GB.
    lying[at + 4..at + 8].copy_from_slice(&u32::MAX.to_le_bytes());
    let r = read_cloud(&lying, Format::Pcd, &ReadOptions::default());
    assert!(matches!(r, Err(ReadError::Malformed { .. })), "{r:?}");
}

// --- PLY: the vertex element anywhere, either endianness, any property types. ---

#[test]
fn ply_vertex_after_another_element_big_endian_mixed_types() {
    // A face list first, then vertices with int x, float y, double z and a list.
    let header = "ply\nformat binary_big_endian 1.0\nelement face 2\n\
                  property list uchar int vertex_indices\nelement vertex 3\nproperty uchar flag\n\
                  property int x\nproperty float y\nproperty list uchar short extra\n\
                  property double z\nend_header\n";
    let mut bytes = header.as_bytes().to_vec();
    for face in [[0i32, 1, 2], [2, 1, 0]] {
        bytes.push(3);
        face.iter()
            .for_each(|v| bytes.extend_from_slice(&v.to_be_bytes()));
    }
    let expected: [[f64; 3]; 3] = [
        [-7.0, 2.5, 1000.125],
        [100_000.0, -0.25, 0.0],
        [3.0, 4.0, 5.0],
    ];
    for (k, p) in expected.iter().enumerate() {
        bytes.push(9);
        bytes.extend_from_slice(&(p[0] as i32).to_be_bytes());
        bytes.extend_from_slice(&(p[1] as f32).to_be_bytes());
        bytes.push(k as u8);
        (0..k).for_each(|j| bytes.extend_from_slice(&(j as i16).to_be_bytes()));
        bytes.extend_from_slice(&p[2].to_be_bytes());
    }
    let cloud = read_cloud(&bytes, Format::Ply, &ReadOptions::default()).expect("read");
    assert_points(&cloud, &expected, 1e-5);
    let r = read_cloud(
        &bytes[..bytes.len() - 1],
        Format::Ply,
        &ReadOptions::default(),
    );
    assert!(matches!(r, Err(ReadError::Truncated { .. })), "{r:?}");

    // The same in ascii, with CR LF line ends.
    let mut text = header
        .replace("binary_big_endian", "ascii")
        .replace('\n', "\r\n");
    text.push_str("3 0 1 2\r\n3 2 1 0\r\n");
    for (k, p) in expected.iter().enumerate() {
        let extra: String = (0..k).map(|j| format!(" {j}")).collect();
        text.push_str(&format!("9 {} {} {k}{extra} {}\r\n", p[0], p[1], p[2]));
    }
    let cloud = read_cloud(text.as_bytes(), Format::Ply, &ReadOptions::default()).expect("ascii");
    assert_points(&cloud, &expected, 1e-5);
}
