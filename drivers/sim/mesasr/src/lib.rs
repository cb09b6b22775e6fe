//! `libmesasr.so` backed by the simulated SR4000 of [`ri_sim`].
//!
//! Exports the libmesasr API subset declared in `drivers/sr4000/include/libMesaSR.h`
//! and the `RiSim_*` controls of `include/ri_sim_mesasr.h`. Every export checks its
//! pointers (a NULL or unknown handle is an error, never a crash) and catches panics,
//! so none crosses into C.
//!
//! Handles are looked up in a registry rather than dereferenced, so a closed or
//! made-up `SRCAM` is rejected instead of being undefined behaviour.

#![deny(unsafe_op_in_unsafe_fn)]

use std::collections::HashMap;
use std::ffi::{c_char, c_int, c_uint, c_void, CStr};
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::sync::{Mutex, MutexGuard};

use ri_sim::camera::mode;
use ri_sim::{AcquireError, Frame, ModulationFrequency, SimConfig, Sr4000Sim, COLS, PIXELS, ROWS};

/// libmesasr's `SRCAM`: an opaque pointer (here the address of a registry entry).
pub type SrCam = *mut c_void;

/// `IT_DISTANCE`.
pub const IT_DISTANCE: c_int = 0;
/// `IT_AMPLITUDE`.
pub const IT_AMPLITUDE: c_int = 1;
/// `IT_CONF_MAP`.
pub const IT_CONF_MAP: c_int = 8;
/// `DT_USHORT`.
pub const DT_USHORT: c_int = 3;

/// libmesasr's `ImgEntry` (C layout).
#[repr(C)]
#[derive(Clone, Copy, Debug)]
pub struct ImgEntry {
    /// `enum ImgType`.
    pub img_type: c_int,
    /// `enum DataType`.
    pub data_type: c_int,
    /// Library-owned pixels.
    pub data: *mut c_void,
    /// Columns.
    pub width: u16,
    /// Rows.
    pub height: u16,
}

/// `RiSimCounters` (C layout).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct RiSimCounters {
    /// `SR_Acquire` calls on an open handle.
    pub acquires: u64,
    /// Of which delivered a frame.
    pub frames: u64,
    /// Failed: lost in transfer.
    pub dropped: u64,
    /// Failed: timed out.
    pub timeouts: u64,
    /// Failed: disconnected.
    pub disconnected: u64,
    /// Successful opens.
    pub opens: u64,
    /// Refused opens.
    pub opens_refused: u64,
    /// Delivered frames with a burst.
    pub burst_frames: u64,
    /// Pixels overwritten by bursts.
    pub burst_pixels: u64,
    /// Delivered frames with garbage distance words.
    pub garbage_frames: u64,
    /// Pixels overwritten by garbage.
    pub garbage_pixels: u64,
    /// Pixels delivered with a NaN or infinite coordinate (each passing the driver's
    /// no-return, flag and confidence checks).
    pub nan_pixels: u64,
}

const FAIL: c_int = -1;

/// A simulated camera: the "hardware", which outlives handles.
struct Camera {
    sim: Sr4000Sim,
    counters: RiSimCounters,
    timeout_ms: c_int,
}

/// One open handle.
struct Handle {
    address: String,
    frame: Frame,
    images: [ImgEntry; 3],
}

// SAFETY: the raw pointers in `images` point into the handle's own heap buffers
// (`frame`), which move with it; the handle is only touched under the registry lock.
unsafe impl Send for Handle {}

#[derive(Default)]
struct Registry {
    spec: Option<String>,
    cameras: HashMap<String, Camera>,
    handles: HashMap<usize, Box<Handle>>,
}

static REGISTRY: Mutex<Option<Registry>> = Mutex::new(None);

fn with_registry<T>(f: impl FnOnce(&mut Registry) -> T) -> T {
    // A panic elsewhere must not make every later call fail: take the data anyway.
    let mut guard: MutexGuard<'_, Option<Registry>> =
        REGISTRY.lock().unwrap_or_else(|e| e.into_inner());
    f(guard.get_or_insert_with(Registry::default))
}

/// Runs `f`, turning a panic into `on_panic`.
fn guard<T>(on_panic: T, f: impl FnOnce() -> T) -> T {
    catch_unwind(AssertUnwindSafe(f)).unwrap_or(on_panic)
}

/// The configuration for a newly created camera: defaults, then the environment,
/// then the `RiSim_Configure` string. `Ok(None)`: `absent=1`, no camera answers.
fn camera_config(spec: Option<&str>) -> Result<Option<SimConfig>, String> {
    let mut cfg = SimConfig::DEFAULT;
    let mut absent = false;
    let mut apply = |text: &str, origin: &str| -> Result<(), String> {
        let mut rest = Vec::new();
        for item in text.split(|c: char| c == ',' || c == ';' || c.is_whitespace()) {
            match item.split_once('=') {
                Some(("absent", v)) => absent = v.trim() != "0",
                // The frames' range filter is the driver's (ri_sr4000_config.max_range_m);
                // a camera setting of that name would silently do nothing here.
                Some(("max_range" | "max_range_m", _)) => {
                    return Err(format!(
                        "{origin}: max_range is the driver's filter here: set \
                         ri_sr4000_config.max_range_m instead"
                    ))
                }
                _ if !item.is_empty() => rest.push(item),
                _ => {}
            }
        }
        cfg.apply_spec(&rest.join(" "))
            .map_err(|e| format!("{origin}: {e}"))
    };
    if let Ok(t) = std::env::var("RI_SIM_TERRAIN") {
        apply(&format!("terrain={t}"), "RI_SIM_TERRAIN")?;
    }
    if let Ok(s) = std::env::var("RI_SIM_SEED") {
        apply(&format!("seed={s}"), "RI_SIM_SEED")?;
    }
    for var in ["RI_SIM_FAULTS", "RI_SIM_CONFIG"] {
        if let Ok(v) = std::env::var(var) {
            apply(&v, var)?;
        }
    }
    if let Some(s) = spec {
        apply(s, "RiSim_Configure")?;
    }
    Ok(if absent { None } else { Some(cfg) })
}

fn open(out: *mut SrCam, address: String) -> c_int {
    if out.is_null() {
        return FAIL;
    }
    let handle = with_registry(|reg| {
        if !reg.cameras.contains_key(&address) {
            match camera_config(reg.spec.as_deref()) {
                Ok(Some(cfg)) => match Sr4000Sim::new(cfg) {
                    Ok(sim) => {
                        reg.cameras.insert(
                            address.clone(),
                            Camera {
                                sim,
                                counters: RiSimCounters::default(),
                                timeout_ms: 3000,
                            },
                        );
                    }
                    Err(e) => {
                        eprintln!("simulated libmesasr: {e}");
                        return None;
                    }
                },
                Ok(None) => return None,
                Err(e) => {
                    eprintln!("simulated libmesasr: {e}");
                    return None;
                }
            }
        }
        let cam = reg.cameras.get_mut(&address)?;
        if !cam.sim.is_connected() && cam.sim.reconnect().is_err() {
            cam.counters.opens_refused += 1;
            return None;
        }
        cam.counters.opens += 1;
        let mut h = Box::new(Handle {
            address,
            frame: Frame::new(),
            images: [ImgEntry {
                img_type: IT_DISTANCE,
                data_type: DT_USHORT,
                data: std::ptr::null_mut(),
                width: COLS as u16,
                height: ROWS as u16,
            }; 3],
        });
        // The image list points into the handle's own frame buffers, which are
        // allocated once and never reallocated (acquiring writes in place).
        h.images[0].data = h.frame.distance.as_mut_ptr().cast();
        h.images[1].img_type = IT_AMPLITUDE;
        h.images[1].data = h.frame.amplitude.as_mut_ptr().cast();
        h.images[2].img_type = IT_CONF_MAP;
        h.images[2].data = h.frame.confidence.as_mut_ptr().cast();
        let key = &*h as *const Handle as usize;
        reg.handles.insert(key, h);
        Some(key)
    });
    match handle {
        Some(key) => {
            // SAFETY: `out` was checked non-NULL; the caller promises it is writable.
            unsafe { out.write(key as SrCam) };
            1
        }
        None => FAIL,
    }
}

/// Runs `f` on an open handle and its camera; `None` for NULL / unknown handles.
fn with_handle<T>(cam: SrCam, f: impl FnOnce(&mut Handle, &mut Camera) -> T) -> Option<T> {
    if cam.is_null() {
        return None;
    }
    with_registry(|reg| {
        let h = reg.handles.get_mut(&(cam as usize))?;
        let c = reg.cameras.get_mut(&h.address)?;
        Some(f(h, c))
    })
}

/// Opens a simulated USB camera (`serial` 0 = the first).
///
/// # Safety
/// `out` must be NULL or valid for writing one `SRCAM`.
#[no_mangle]
pub unsafe extern "C" fn SR_OpenUSB(out: *mut SrCam, serial: c_uint) -> c_int {
    guard(FAIL, || open(out, format!("usb:{serial}")))
}

/// Opens a simulated Ethernet camera.
///
/// # Safety
/// `out` must be NULL or writable; `addr` must be NULL or a NUL-terminated string.
#[no_mangle]
pub unsafe extern "C" fn SR_OpenETH(out: *mut SrCam, addr: *const c_char) -> c_int {
    guard(FAIL, || {
        if addr.is_null() {
            return FAIL;
        }
        // SAFETY: non-NULL and NUL-terminated by the caller's contract.
        let a = unsafe { CStr::from_ptr(addr) }
            .to_string_lossy()
            .into_owned();
        open(out, format!("eth:{a}"))
    })
}

/// Closes a handle (the simulated camera lives on).
///
/// # Safety
/// None beyond passing any value: unknown handles return -1.
#[no_mangle]
pub unsafe extern "C" fn SR_Close(cam: SrCam) -> c_int {
    guard(FAIL, || {
        with_registry(|reg| match reg.handles.remove(&(cam as usize)) {
            Some(_) => 0,
            None => FAIL,
        })
    })
}

/// Sets the acquire mode.
///
/// # Safety
/// Any value may be passed.
#[no_mangle]
pub unsafe extern "C" fn SR_SetMode(cam: SrCam, mode_flags: c_int) -> c_int {
    guard(FAIL, || {
        with_handle(cam, |_, c| {
            c.sim.set_acquire_mode(mode_flags as u32);
            0
        })
        .unwrap_or(FAIL)
    })
}

/// The acquire mode (-1 for an unknown handle).
///
/// # Safety
/// Any value may be passed.
#[no_mangle]
pub unsafe extern "C" fn SR_GetMode(cam: SrCam) -> c_int {
    guard(FAIL, || {
        with_handle(cam, |_, c| c.sim.config().acquire_mode as c_int).unwrap_or(FAIL)
    })
}

/// Acquires a frame: bytes transferred, or -1 (dropped), -2 (timeout),
/// -3 (disconnected), -1 for an unknown handle.
///
/// # Safety
/// Any value may be passed.
#[no_mangle]
pub unsafe extern "C" fn SR_Acquire(cam: SrCam) -> c_int {
    guard(FAIL, || {
        with_handle(cam, |h, c| {
            c.counters.acquires += 1;
            match c.sim.next_frame(&mut h.frame) {
                Ok(()) => {
                    c.counters.frames += 1;
                    if h.frame.burst_pixels > 0 {
                        c.counters.burst_frames += 1;
                        c.counters.burst_pixels += u64::from(h.frame.burst_pixels);
                    }
                    if h.frame.garbage_pixels > 0 {
                        c.counters.garbage_frames += 1;
                        c.counters.garbage_pixels += u64::from(h.frame.garbage_pixels);
                    }
                    c.counters.nan_pixels += u64::from(h.frame.nan_pixels);
                    let images = if h.frame.has_confidence { 3 } else { 2 };
                    (images * PIXELS * 2) as c_int
                }
                Err(AcquireError::Dropped) => {
                    c.counters.dropped += 1;
                    -1
                }
                Err(AcquireError::Timeout) => {
                    c.counters.timeouts += 1;
                    -2
                }
                Err(AcquireError::Disconnected | AcquireError::Refused) => {
                    c.counters.disconnected += 1;
                    -3
                }
            }
        })
        .unwrap_or(FAIL)
    })
}

/// 144 (0 for an unknown handle).
///
/// # Safety
/// Any value may be passed.
#[no_mangle]
pub unsafe extern "C" fn SR_GetRows(cam: SrCam) -> c_uint {
    guard(0, || with_handle(cam, |_, _| ROWS as c_uint).unwrap_or(0))
}

/// 176 (0 for an unknown handle).
///
/// # Safety
/// Any value may be passed.
#[no_mangle]
pub unsafe extern "C" fn SR_GetCols(cam: SrCam) -> c_uint {
    guard(0, || with_handle(cam, |_, _| COLS as c_uint).unwrap_or(0))
}

/// The image list: distance, amplitude and (with AM_CONF_MAP) confidence.
///
/// # Safety
/// `list` must be NULL or valid for writing one pointer. The list and its images
/// stay valid until `SR_Close` on this handle.
#[no_mangle]
pub unsafe extern "C" fn SR_GetImageList(cam: SrCam, list: *mut *mut ImgEntry) -> c_int {
    guard(FAIL, || {
        if list.is_null() {
            return FAIL;
        }
        with_handle(cam, |h, c| {
            let n = if c.sim.config().acquire_mode & mode::CONF_MAP != 0 {
                3
            } else {
                2
            };
            // SAFETY: checked non-NULL; writable by the caller's contract.
            unsafe { list.write(h.images.as_mut_ptr()) };
            n
        })
        .unwrap_or(FAIL)
    })
}

/// The last frame's points (metres, camera frame) at byte pitches.
///
/// # Safety
/// Each of `x`, `y`, `z` must be NULL or valid for writing `(PIXELS - 1) * pitch + 4`
/// bytes at its pitch; pitches below 4 are rejected.
#[no_mangle]
pub unsafe extern "C" fn SR_CoordTrfFlt(
    cam: SrCam,
    x: *mut f32,
    y: *mut f32,
    z: *mut f32,
    pitch_x: c_int,
    pitch_y: c_int,
    pitch_z: c_int,
) -> c_int {
    guard(FAIL, || {
        if x.is_null() || y.is_null() || z.is_null() {
            return FAIL;
        }
        let (Ok(px), Ok(py), Ok(pz)) = (
            usize::try_from(pitch_x),
            usize::try_from(pitch_y),
            usize::try_from(pitch_z),
        ) else {
            return FAIL;
        };
        if px < 4 || py < 4 || pz < 4 {
            return FAIL;
        }
        with_handle(cam, |h, _| {
            for i in 0..PIXELS {
                // SAFETY: the caller provides room for PIXELS values at these pitches;
                // the writes need no alignment.
                unsafe {
                    x.cast::<u8>()
                        .add(i * px)
                        .cast::<f32>()
                        .write_unaligned(h.frame.x_m[i]);
                    y.cast::<u8>()
                        .add(i * py)
                        .cast::<f32>()
                        .write_unaligned(h.frame.y_m[i]);
                    z.cast::<u8>()
                        .add(i * pz)
                        .cast::<f32>()
                        .write_unaligned(h.frame.z_m[i]);
                }
            }
            0
        })
        .unwrap_or(FAIL)
    })
}

/// Sets the integration time (0..255).
///
/// # Safety
/// Any value may be passed.
#[no_mangle]
pub unsafe extern "C" fn SR_SetIntegrationTime(cam: SrCam, setting: u8) -> c_int {
    guard(FAIL, || {
        with_handle(cam, |_, c| {
            c.sim.set_integration_time(setting);
            0
        })
        .unwrap_or(FAIL)
    })
}

/// Sets the amplitude threshold.
///
/// # Safety
/// Any value may be passed.
#[no_mangle]
pub unsafe extern "C" fn SR_SetAmplitudeThreshold(cam: SrCam, threshold: u16) -> c_int {
    guard(FAIL, || {
        with_handle(cam, |_, c| {
            c.sim.set_amplitude_threshold(threshold);
            0
        })
        .unwrap_or(FAIL)
    })
}

/// Sets the modulation frequency; -1 for frequencies the SR4000 lacks.
///
/// # Safety
/// Any value may be passed.
#[no_mangle]
pub unsafe extern "C" fn SR_SetModulationFrequency(cam: SrCam, frequency: c_int) -> c_int {
    guard(FAIL, || {
        let Some(m) = ModulationFrequency::from_mesa(frequency) else {
            return FAIL;
        };
        with_handle(cam, |_, c| {
            c.sim.set_modulation(m);
            0
        })
        .unwrap_or(FAIL)
    })
}

/// Sets the communication timeout (ms). The simulator never blocks; the value is
/// kept for completeness.
///
/// # Safety
/// Any value may be passed.
#[no_mangle]
pub unsafe extern "C" fn SR_SetTimeout(cam: SrCam, ms: c_int) {
    guard((), || {
        let _ = with_handle(cam, |_, c| c.timeout_ms = ms);
    })
}

/// Forgets all cameras and sets the configuration string for new ones.
///
/// # Safety
/// `spec` must be NULL or a NUL-terminated string.
#[no_mangle]
pub unsafe extern "C" fn RiSim_Configure(spec: *const c_char) -> c_int {
    guard(FAIL, || {
        let text = if spec.is_null() {
            None
        } else {
            // SAFETY: non-NULL and NUL-terminated by the caller's contract.
            Some(
                unsafe { CStr::from_ptr(spec) }
                    .to_string_lossy()
                    .into_owned(),
            )
        };
        let text = text.filter(|t| !t.trim().is_empty());
        // Validate now, so a typo is reported here rather than as a failed open.
        if let Err(e) = camera_config(text.as_deref()) {
            eprintln!("simulated libmesasr: {e}");
            return FAIL;
        }
        with_registry(|reg| {
            reg.cameras.clear();
            reg.handles.clear();
            reg.spec = text;
        });
        0
    })
}

/// Forgets all cameras, handles and the configuration string.
///
/// # Safety
/// None. Handles still held by the caller become invalid (and are rejected).
#[no_mangle]
pub unsafe extern "C" fn RiSim_Reset() {
    guard((), || with_registry(|reg| *reg = Registry::default()))
}

fn write16(out: *mut f32, m: &[f32; 16]) {
    for (i, v) in m.iter().enumerate() {
        // SAFETY: callers check `out` non-NULL; the contract gives room for 16 floats.
        unsafe { out.add(i).write_unaligned(*v) };
    }
}

/// Vehicle → map (row-major) of the handle's last frame.
///
/// # Safety
/// `out` must be NULL or valid for writing 16 floats.
#[no_mangle]
pub unsafe extern "C" fn RiSim_GetPose(cam: SrCam, out: *mut f32) -> c_int {
    guard(FAIL, || {
        if out.is_null() {
            return FAIL;
        }
        with_handle(cam, |h, _| h.frame.pose.to_row_major())
            .map(|m| {
                write16(out, &m);
                0
            })
            .unwrap_or(FAIL)
    })
}

/// Camera → vehicle (row-major) of the simulated mount.
///
/// # Safety
/// `out` must be NULL or valid for writing 16 floats.
#[no_mangle]
pub unsafe extern "C" fn RiSim_GetExtrinsics(cam: SrCam, out: *mut f32) -> c_int {
    guard(FAIL, || {
        if out.is_null() {
            return FAIL;
        }
        with_handle(cam, |_, c| c.sim.extrinsics_row_major())
            .map(|m| {
                write16(out, &m);
                0
            })
            .unwrap_or(FAIL)
    })
}

/// Ground-truth counters by handle, or (handle NULL) by address.
///
/// # Safety
/// `address` must be NULL or NUL-terminated; `out` NULL or writable.
#[no_mangle]
pub unsafe extern "C" fn RiSim_GetCounters(
    cam: SrCam,
    address: *const c_char,
    out: *mut RiSimCounters,
) -> c_int {
    guard(FAIL, || {
        if out.is_null() {
            return FAIL;
        }
        let counters = if !cam.is_null() {
            with_handle(cam, |_, c| c.counters)
        } else if !address.is_null() {
            // SAFETY: non-NULL and NUL-terminated by the caller's contract.
            let a = unsafe { CStr::from_ptr(address) }
                .to_string_lossy()
                .into_owned();
            with_registry(|reg| reg.cameras.get(&a).map(|c| c.counters))
        } else {
            None
        };
        match counters {
            Some(c) => {
                // SAFETY: checked non-NULL; writable by contract.
                unsafe { out.write(c) };
                0
            }
            None => FAIL,
        }
    })
}

#[cfg(test)]
mod tests;
