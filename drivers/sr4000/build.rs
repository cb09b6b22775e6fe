//! Compiles `src/ri_sr4000.c` (C99, warnings as errors) against `include/ri.h` and the
//! project's `libMesaSR.h`. With `RI_MESASR_DIR` set, links MESA's `libmesasr.so`
//! from that folder (or its `lib/`); otherwise the `sim` feature supplies the symbols.

use std::path::PathBuf;

fn main() {
    let here = PathBuf::from(std::env::var_os("CARGO_MANIFEST_DIR").unwrap_or_default());
    let root = here.join("../..");
    println!("cargo:rerun-if-changed=src/ri_sr4000.c");
    println!("cargo:rerun-if-changed=include/ri_sr4000.h");
    println!("cargo:rerun-if-changed=include/libMesaSR.h");
    println!("cargo:rerun-if-changed=../../include/ri.h");
    println!("cargo:rerun-if-env-changed=RI_MESASR_DIR");

    cc::Build::new()
        .file(here.join("src/ri_sr4000.c"))
        .include(here.join("include"))
        .include(root.join("include"))
        .std("c99")
        .warnings(true)
        .extra_warnings(true)
        .warnings_into_errors(true)
        .flag_if_supported("-pedantic")
        .compile("ri_sr4000");

    let sim = std::env::var_os("CARGO_FEATURE_SIM").is_some();
    match std::env::var_os("RI_MESASR_DIR") {
        Some(dir) if !dir.is_empty() => {
            if sim {
                // Both would define SR_Acquire & co.
                println!(
                    "cargo:warning=RI_MESASR_DIR is set: build with --no-default-features so the simulated libmesasr is not linked too"
                );
                std::process::exit(1);
            }
            let dir = PathBuf::from(dir);
            let lib = if dir.join("lib/libmesasr.so").exists() {
                dir.join("lib")
            } else {
                dir
            };
            println!("cargo:rustc-link-search=native={}", lib.display());
            println!("cargo:rustc-link-lib=dylib=mesasr");
        }
        _ if !sim => {
            println!(
                "cargo:warning=neither the `sim` feature nor RI_MESASR_DIR: the SR_* symbols must come from elsewhere"
            );
        }
        _ => {}
    }
}
