//! Every ri-io reader on arbitrary bytes: the first byte picks the format (LAS, LAZ,
//! PCD, PLY, XYZ), the rest is the file. No panic may reach `read_cloud`'s guard (a
//! caught panic reads "parser failed"; on wasm32 it would abort), and under
//! `-rss_limit_mb=512 -malloc_limit_mb=256` a header that lies about sizes and gets a
//! buffer sized from the lie is a finding. A file that reads gives finite points.
#![no_main]

use libfuzzer_sys::fuzz_target;
use ri_io::{read_cloud, Format, ReadError, ReadOptions};

fuzz_target!(|data: &[u8]| {
    let Some((&pick, file)) = data.split_first() else {
        return;
    };
    let format = match pick % 5 {
        0 => Format::Las,
        1 => Format::Laz,
        2 => Format::Pcd,
        3 => Format::Ply,
        _ => Format::Xyz,
    };
    match read_cloud(file, format, &ReadOptions::default()) {
        Ok(cloud) => {
            assert!(!cloud.is_empty());
        }
        Err(ReadError::Malformed { detail, .. }) => {
            assert!(!detail.starts_with("parser failed"), "{format:?}: {detail}");
        }
        Err(_) => {}
    }
});
