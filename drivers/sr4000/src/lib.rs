//! The ri SR4000 driver (`ri_sr4000.c`, C99) compiled by this crate's build script,
//! with bindings ([`sys`]) and a small safe wrapper ([`Sr4000`]).
//!
//! By default (`sim` feature) the libmesasr symbols come from the simulated camera
//! (`drivers/sim/mesasr`), linked statically. For MESA's library build with
//! `--no-default-features` and `RI_MESASR_DIR=/path/to/mesa`.
//!
//! ```
//! use ri_sr4000::{Config, Sr4000};
//! let mut cam = Sr4000::new(&Config::default()).unwrap();
//! cam.open_usb(0).unwrap(); // the simulated camera: pavement, 1.5 m/s
//! let stats = cam.grab().unwrap();
//! assert_eq!(stats.pixels, 176 * 144);
//! let (x, _y, _z) = cam.points();
//! assert_eq!(x.len() as u32, stats.accepted);
//! ```

#![deny(unsafe_op_in_unsafe_fn)]

use core::ffi::{c_char, c_int, c_uint, c_void};
use core::fmt;
use core::ptr::NonNull;
use std::ffi::{CStr, CString};

// Without a use, rustc would not link these crates, and their C symbols with them.
#[cfg(feature = "sim")]
use mesasr as _;
use ri as _;

/// Raw declarations of `ri_sr4000.h`.
pub mod sys {
    #![allow(missing_docs)]
    use super::*;

    pub const COLS: usize = 176;
    pub const ROWS: usize = 144;
    pub const PIXELS: usize = COLS * ROWS;

    /// `ri_sr4000_sleep_fn`.
    pub type SleepFn = Option<unsafe extern "C" fn(user: *mut c_void, ms: c_uint)>;

    /// `ri_sr4000_config`.
    #[repr(C)]
    #[derive(Clone, Copy, Debug)]
    pub struct Config {
        pub acquire_mode: c_int,
        pub modulation: c_int,
        pub integration_time: u8,
        pub amplitude_threshold: u16,
        pub timeout_ms: c_int,
        pub min_confidence: u16,
        pub min_range_m: f32,
        pub max_range_m: f32,
        pub mount_x_m: f32,
        pub mount_y_m: f32,
        pub mount_height_m: f32,
        pub roll_rad: f32,
        pub pitch_rad: f32,
        pub yaw_rad: f32,
        pub reconnect_after_failures: c_uint,
        pub max_reconnect_attempts: c_uint,
        pub backoff_initial_ms: c_uint,
        pub backoff_max_ms: c_uint,
        pub sleep: SleepFn,
        pub sleep_user: *mut c_void,
    }

    /// `ri_ingest_stats`.
    #[repr(C)]
    #[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
    pub struct IngestStats {
        pub points_in: u64,
        pub non_finite: u64,
        pub out_of_grid: u64,
        pub cell_full: u64,
        pub accepted: u64,
    }

    /// `ri_sr4000_frame_stats`.
    #[repr(C)]
    #[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
    pub struct FrameStats {
        pub pixels: u32,
        pub rejected_no_return: u32,
        pub rejected_flagged: u32,
        pub rejected_low_confidence: u32,
        pub rejected_out_of_range: u32,
        pub rejected_non_finite: u32,
        pub accepted: u32,
        pub frames_dropped: u32,
        pub reconnects: u32,
        pub reconnect_failures: u32,
        pub ri_status: u32,
        pub ingest: IngestStats,
    }

    /// `ri_sr4000_totals`.
    #[repr(C)]
    #[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
    pub struct Totals {
        pub frames_acquired: u64,
        pub frames_dropped: u64,
        pub frames_ingested: u64,
        pub pixels_acquired: u64,
        pub rejected_no_return: u64,
        pub rejected_flagged: u64,
        pub rejected_low_confidence: u64,
        pub rejected_out_of_range: u64,
        pub rejected_non_finite: u64,
        pub accepted: u64,
        pub reconnects: u64,
        pub reconnect_failures: u64,
        pub backoff_ms: u64,
    }

    /// `ri_sr4000` (opaque).
    #[repr(C)]
    pub struct Device {
        _private: [u8; 0],
    }

    extern "C" {
        pub fn ri_sr4000_status_str(status: c_int) -> *const c_char;
        pub fn ri_sr4000_config_default() -> Config;
        pub fn ri_sr4000_config_check(
            config: *const Config,
            out_field: *mut *const c_char,
        ) -> c_int;
        pub fn ri_sr4000_storage_size() -> usize;
        pub fn ri_sr4000_create(config: *const Config, out: *mut *mut Device) -> c_int;
        pub fn ri_sr4000_destroy(device: *mut Device);
        pub fn ri_sr4000_open_usb(device: *mut Device, serial: c_uint) -> c_int;
        pub fn ri_sr4000_open_eth(device: *mut Device, address: *const c_char) -> c_int;
        pub fn ri_sr4000_close(device: *mut Device) -> c_int;
        pub fn ri_sr4000_grab(device: *mut Device, out: *mut FrameStats) -> c_int;
        pub fn ri_sr4000_ingest(
            device: *mut Device,
            grid: *mut c_void,
            out: *mut FrameStats,
        ) -> c_int;
        pub fn ri_sr4000_ingest_grabbed(
            device: *mut Device,
            grid: *mut c_void,
            out: *mut FrameStats,
        ) -> c_int;
        pub fn ri_sr4000_points(
            device: *const Device,
            x: *mut *const f32,
            y: *mut *const f32,
            z: *mut *const f32,
            n: *mut usize,
        ) -> c_int;
        pub fn ri_sr4000_extrinsics(device: *const Device, out: *mut f32) -> c_int;
        pub fn ri_sr4000_totals_get(device: *const Device, out: *mut Totals) -> c_int;
        pub fn ri_sr4000_camera(device: *const Device) -> *mut c_void;
    }
}

pub use sys::{Config, FrameStats, IngestStats, Totals};

impl Default for Config {
    /// `ri_sr4000_config_default()`.
    fn default() -> Self {
        // SAFETY: no arguments; returns a value.
        unsafe { sys::ri_sr4000_config_default() }
    }
}

impl Config {
    /// `Ok`, or the name of the first bad field.
    pub fn check(&self) -> Result<(), String> {
        let mut field: *const c_char = core::ptr::null();
        // SAFETY: both pointers are valid for the call.
        let st = unsafe { sys::ri_sr4000_config_check(self, &mut field) };
        if st == 0 {
            return Ok(());
        }
        if field.is_null() {
            return Err(Status(st).to_string());
        }
        // SAFETY: the driver returns static NUL-terminated strings.
        Err(unsafe { CStr::from_ptr(field) }
            .to_string_lossy()
            .into_owned())
    }
}

/// A non-OK `ri_sr4000_status`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Status(pub c_int);

impl Status {
    /// `RI_SR4000_ERR_NO_FRAME`: the acquire failed; call again.
    pub const NO_FRAME: Status = Status(8);
    /// `RI_SR4000_ERR_DISCONNECTED`: reconnecting failed; call again to retry.
    pub const DISCONNECTED: Status = Status(9);
    /// `RI_SR4000_ERR_NOT_OPEN`.
    pub const NOT_OPEN: Status = Status(7);
    /// `RI_SR4000_ERR_OPEN_FAILED`.
    pub const OPEN_FAILED: Status = Status(4);
}

impl fmt::Display for Status {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        // SAFETY: returns a static string for any value.
        let s = unsafe { CStr::from_ptr(sys::ri_sr4000_status_str(self.0)) };
        write!(f, "{} (ri_sr4000 status {})", s.to_string_lossy(), self.0)
    }
}

impl std::error::Error for Status {}

fn check(st: c_int) -> Result<(), Status> {
    if st == 0 {
        Ok(())
    } else {
        Err(Status(st))
    }
}

/// An SR4000 device (owns the driver's state; closes on drop).
pub struct Sr4000 {
    dev: NonNull<sys::Device>,
}

impl Sr4000 {
    /// A closed device with these settings.
    pub fn new(config: &Config) -> Result<Self, Status> {
        let mut dev = core::ptr::null_mut();
        // SAFETY: valid pointers; on success `dev` is a live device.
        check(unsafe { sys::ri_sr4000_create(config, &mut dev) })?;
        NonNull::new(dev).map(|dev| Self { dev }).ok_or(Status(3))
    }

    /// Opens a USB camera (0 = the first).
    pub fn open_usb(&mut self, serial: u32) -> Result<(), Status> {
        // SAFETY: `self.dev` is live.
        check(unsafe { sys::ri_sr4000_open_usb(self.dev.as_ptr(), serial) })
    }

    /// Opens an Ethernet camera.
    pub fn open_eth(&mut self, address: &str) -> Result<(), Status> {
        let a = CString::new(address).map_err(|_| Status(2))?;
        // SAFETY: `self.dev` is live; `a` is NUL-terminated.
        check(unsafe { sys::ri_sr4000_open_eth(self.dev.as_ptr(), a.as_ptr()) })
    }

    /// Closes the camera.
    pub fn close(&mut self) {
        // SAFETY: `self.dev` is live.
        unsafe { sys::ri_sr4000_close(self.dev.as_ptr()) };
    }

    /// Acquires and filters one frame. The frame's counts are returned with the
    /// error too (dropped frames, reconnects).
    pub fn grab(&mut self) -> Result<FrameStats, (Status, FrameStats)> {
        let mut s = FrameStats::default();
        // SAFETY: `self.dev` is live; `s` is writable.
        let st = unsafe { sys::ri_sr4000_grab(self.dev.as_ptr(), &mut s) };
        if st == 0 {
            Ok(s)
        } else {
            Err((Status(st), s))
        }
    }

    /// Grabs a frame and ingests it into a grid from the C ABI (`ri_grid*`).
    ///
    /// # Safety
    /// `grid` must be a live `ri_grid` handle (`ri_grid_new` / `ri_grid_init`) not used
    /// by another thread.
    pub unsafe fn ingest_raw(
        &mut self,
        grid: *mut c_void,
    ) -> Result<FrameStats, (Status, FrameStats)> {
        let mut s = FrameStats::default();
        // SAFETY: `self.dev` is live; the caller vouches for `grid`.
        let st = unsafe { sys::ri_sr4000_ingest(self.dev.as_ptr(), grid, &mut s) };
        if st == 0 {
            Ok(s)
        } else {
            Err((Status(st), s))
        }
    }

    /// The accepted points of the last frame (camera frame: x left, y up, z forward).
    pub fn points(&self) -> (&[f32], &[f32], &[f32]) {
        let (mut x, mut y, mut z, mut n) = (
            core::ptr::null(),
            core::ptr::null(),
            core::ptr::null(),
            0usize,
        );
        // SAFETY: `self.dev` is live; outputs writable.
        let st =
            unsafe { sys::ri_sr4000_points(self.dev.as_ptr(), &mut x, &mut y, &mut z, &mut n) };
        if st != 0 || x.is_null() || y.is_null() || z.is_null() {
            return (&[], &[], &[]);
        }
        // SAFETY: the driver's buffers hold `n` points and live as long as the device;
        // `&self` keeps them from being overwritten (grab takes `&mut self`).
        unsafe {
            (
                core::slice::from_raw_parts(x, n),
                core::slice::from_raw_parts(y, n),
                core::slice::from_raw_parts(z, n),
            )
        }
    }

    /// Camera → vehicle (row-major) that the driver gives ri.
    pub fn extrinsics_row_major(&self) -> [f32; 16] {
        let mut m = [0.0f32; 16];
        // SAFETY: `self.dev` is live; room for 16 floats.
        unsafe { sys::ri_sr4000_extrinsics(self.dev.as_ptr(), m.as_mut_ptr()) };
        m
    }

    /// Running totals.
    pub fn totals(&self) -> Totals {
        let mut t = Totals::default();
        // SAFETY: `self.dev` is live; `t` writable.
        unsafe { sys::ri_sr4000_totals_get(self.dev.as_ptr(), &mut t) };
        t
    }

    /// The libmesasr handle while open (NULL otherwise).
    pub fn camera(&self) -> *mut c_void {
        // SAFETY: `self.dev` is live.
        unsafe { sys::ri_sr4000_camera(self.dev.as_ptr()) }
    }
}

impl Drop for Sr4000 {
    fn drop(&mut self) {
        // SAFETY: created by ri_sr4000_create, destroyed once.
        unsafe { sys::ri_sr4000_destroy(self.dev.as_ptr()) };
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn layout_matches_the_c_header() {
        // The C struct's size as the C compiler sees it is checked by the driver test
        // (driver_vs_sim); here the Rust mirror's own arithmetic.
        assert_eq!(core::mem::size_of::<IngestStats>(), 40);
        assert_eq!(core::mem::size_of::<FrameStats>(), 11 * 4 + 4 + 40);
        assert!(Config::default().check().is_ok());
        let c = Config {
            max_range_m: 0.1,
            ..Config::default()
        };
        assert!(c.check().unwrap_err().starts_with("max_range_m"));
    }
}
