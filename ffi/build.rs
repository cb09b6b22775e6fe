//! Gives the shared library a SONAME on ELF targets, so programs linked against
//! `libri.so` record `libri.so.<ABI>` and keep working across compatible upgrades.

/// The ABI version in the SONAME (`libri.so.0`). Bump it when a release breaks the C
/// ABI (a function removed or its signature changed, a struct's layout or an enum's
/// values changed); adding functions or status codes at the end keeps it. It is
/// independent of the crate version, as a C library's SONAME usually is;
/// `ffi/install.sh` reads it back from the built library rather than repeating it.
const ABI_VERSION: u32 = 0;

fn main() {
    println!("cargo:rerun-if-changed=build.rs");
    let os = std::env::var("CARGO_CFG_TARGET_OS").unwrap_or_default();
    let family = std::env::var("CARGO_CFG_TARGET_FAMILY").unwrap_or_default();
    // GNU ld and lld on Linux and the BSDs take `-soname`; macOS uses install names and
    // Windows has no SONAME, so they are left as cargo builds them.
    let elf = family.split(',').any(|f| f == "unix") && !matches!(os.as_str(), "macos" | "ios");
    if elf {
        println!("cargo:rustc-cdylib-link-arg=-Wl,-soname,libri.so.{ABI_VERSION}");
    }
}
