//! Readers stream: peak heap while reading a file through `open_source` stays below a
//! fixed bound and does not grow with the file, and a header's point count is never
//! used to size an allocation. Measured with a counting global allocator in this test
//! binary; the measured sections run one at a time (a lock) so other tests' allocations
//! do not mix in.

use std::fs::File;
use std::io::{BufReader, BufWriter, Write};
use std::path::PathBuf;

use ri_io::{open_source, preferred_chunk_points, read_cloud, Format, ReadError, ReadOptions};

#[path = "common/counting_alloc.rs"]
mod counting_alloc;
use counting_alloc::peak_during;

const MB: usize = 1 << 20;

/// The fixed bound: a few 64 k-point chunks and buffers, far below any file here.
const BOUND_BYTES: usize = 64 * MB;

struct TempFile(PathBuf);

impl TempFile {
    fn new(name: &str) -> Self {
        let mut p = std::env::temp_dir();
        p.push(format!("ri-io-stream-{}-{name}", std::process::id()));
        TempFile(p)
    }
}

impl Drop for TempFile {
    fn drop(&mut self) {
        let _ = std::fs::remove_file(&self.0);
    }
}

/// The generator's point `i`: UTM-sized, millimetre values.
fn point(i: u64) -> [f64; 3] {
    let (col, row) = (i % 2000, i / 2000);
    [
        273_000.0 + 0.005 * col as f64,
        5_274_000.0 + 0.005 * row as f64,
        100.0 + 0.001 * (i % 997) as f64,
    ]
}

/// What the reader must deliver: count and the sum of z, from the generator.
fn expected(n: u64) -> (u64, f64) {
    (n, (0..n).map(|i| point(i)[2]).sum())
}

/// Streams `path` through `open_source` chunk by chunk (the way `ri map` does) and
/// returns (points, sum of z).
fn stream(path: &PathBuf, format: Format) -> Result<(u64, f64), ReadError> {
    let file = File::open(path).expect("open");
    let len = file.metadata().expect("len").len();
    let mut source = open_source(
        Box::new(BufReader::new(file)),
        len,
        format,
        &ReadOptions::default(),
    )?;
    let chunk = preferred_chunk_points(format);
    let mut buf = Vec::with_capacity(chunk);
    let (mut n, mut sum_z) = (0u64, 0.0f64);
    loop {
        buf.clear();
        if !source.read_chunk(&mut buf, chunk)? {
            break;
        }
        n += buf.len() as u64;
        sum_z += buf.iter().map(|p| p[2]).sum::<f64>();
    }
    Ok((n, sum_z))
}

fn write_file(name: &str, n: u64, format: &str) -> TempFile {
    let tmp = TempFile::new(name);
    let mut w = BufWriter::new(File::create(&tmp.0).expect("create"));
    match format {
        "xyz" => {}
        "pcd ascii" | "pcd binary" => write!(
            w,
            "# .PCD v0.7\nVERSION 0.7\nFIELDS x y z intensity\nSIZE 8 8 8 4\nTYPE F F F F\n\
             COUNT 1 1 1 1\nWIDTH {n}\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS {n}\nDATA {}\n",
            &format[4..]
        )
        .expect("write"),
        _ => write!(
            w,
            "ply\nformat {} 1.0\nelement vertex {n}\nproperty double x\nproperty double y\n\
             property double z\nproperty float intensity\nend_header\n",
            if format == "ply ascii" {
                "ascii"
            } else {
                "binary_little_endian"
            }
        )
        .expect("write"),
    }
    for i in 0..n {
        let p = point(i);
        match format {
            "xyz" => writeln!(w, "{:.3} {:.3} {:.3}", p[0], p[1], p[2]).expect("write"),
            "pcd ascii" | "ply ascii" => {
                writeln!(w, "{:.3} {:.3} {:.3} 7.5", p[0], p[1], p[2]).expect("write")
            }
            _ => {
                for v in p {
                    w.write_all(&v.to_le_bytes()).expect("write");
                }
                w.write_all(&7.5f32.to_le_bytes()).expect("write");
            }
        }
    }
    w.flush().expect("flush");
    tmp
}

/// Reads `n_small` and `n_big` points of one format and checks the peaks.
fn check_format(format_name: &str, format: Format, n_small: u64, n_big: u64) {
    let mut peaks = Vec::new();
    for n in [n_small, n_big] {
        let file = write_file(
            &format!("{format_name}-{n}").replace(' ', "-"),
            n,
            format_name,
        );
        let size = std::fs::metadata(&file.0).expect("size").len();
        let (got, peak) = peak_during(|| stream(&file.0, format));
        let (count, sum_z) = got.expect("stream");
        let (want_n, want_sum) = expected(n);
        assert_eq!(count, want_n, "{format_name}: point count");
        assert!(
            (sum_z - want_sum).abs() <= 1e-9 * want_sum.abs() + 1e-3,
            "{format_name}: sum of z {sum_z} vs {want_sum}"
        );
        eprintln!(
            "{format_name}: {n} points, {:.1} MB file, peak heap {:.2} MB",
            size as f64 / MB as f64,
            peak as f64 / MB as f64
        );
        assert!(
            peak < BOUND_BYTES,
            "{format_name}: {n} points peaked at {peak} bytes"
        );
        peaks.push((peak, size));
    }
    // Four times the file, (nearly) the same peak: memory does not follow the file.
    let (small, big) = (peaks[0].0, peaks[1].0);
    assert!(
        big <= small + MB,
        "{format_name}: peak grew from {small} to {big} bytes with the file"
    );
    assert!(
        (big as u64) < peaks[1].1 / 4,
        "{format_name}: peak {big} bytes is not small next to the {}-byte file",
        peaks[1].1
    );
}

#[test]
fn xyz_streams_in_bounded_memory() {
    check_format("xyz", Format::Xyz, 500_000, 2_000_000);
}

#[test]
fn pcd_and_ply_stream_in_bounded_memory() {
    for name in ["pcd ascii", "pcd binary"] {
        check_format(name, Format::Pcd, 150_000, 600_000);
    }
    for name in ["ply ascii", "ply binary"] {
        check_format(name, Format::Ply, 150_000, 600_000);
    }
}

/// Issue #9 defect 5: a 154-byte PCD declaring 2^28 points used to reserve 6 GB from the
/// header's count (and abort under a memory limit).
#[test]
fn a_tiny_file_declaring_huge_counts_allocates_nothing_big() {
    let header = |data: &str| {
        format!(
            "VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH 268435456\n\
             HEIGHT 1\nPOINTS 268435456\nDATA {data}\n"
        )
    };
    let ascii = header("ascii") + "1 2 3\n4 5 6\n";
    let mut binary = header("binary").into_bytes();
    binary.extend_from_slice(&[0u8; 24]);
    let mut compressed = header("binary_compressed").into_bytes();
    // 40 compressed bytes claiming to decompress to 2^28 × 12 bytes (u32 wraps: use
    // the largest u32).
    compressed.extend_from_slice(&40u32.to_le_bytes());
    compressed.extend_from_slice(&u32::MAX.to_le_bytes());
    compressed.extend_from_slice(&[0u8; 40]);
    let ply = b"ply\nformat binary_little_endian 1.0\nelement vertex 268435456\n\
property float x\nproperty float y\nproperty float z\nend_header\n\0\0\0\0\0\0\0\0\0\0\0\0"
        .to_vec();
    let cases: [(&str, &[u8], Format); 4] = [
        ("pcd ascii", ascii.as_bytes(), Format::Pcd),
        ("pcd binary", &binary, Format::Pcd),
        ("pcd binary_compressed", &compressed, Format::Pcd),
        ("ply binary", &ply, Format::Ply),
    ];
    for (name, bytes, format) in cases {
        let (r, peak) = peak_during(|| read_cloud(bytes, format, &ReadOptions::default()));
        eprintln!(
            "{name}: {} bytes declaring 2^28 points: {r:?}, peak heap {peak} bytes",
            bytes.len()
        );
        assert!(
            matches!(
                r,
                Err(ReadError::Truncated { .. } | ReadError::Malformed { .. })
            ),
            "{name}: {r:?}"
        );
        assert!(peak < MB, "{name}: peak heap {peak} bytes");
    }
}
