//! The SR4000's fixed properties and the sensor model's constants.

use core::fmt;

/// Sensor columns.
pub const COLS: usize = 176;
/// Sensor rows.
pub const ROWS: usize = 144;
/// Pixels per frame.
pub const PIXELS: usize = COLS * ROWS;
/// Horizontal field of view (43.6°).
pub const HFOV_RAD: f32 = 43.6 * core::f32::consts::PI / 180.0;
/// Vertical field of view (34.6°).
pub const VFOV_RAD: f32 = 34.6 * core::f32::consts::PI / 180.0;
/// Speed of light (m/s).
pub const SPEED_OF_LIGHT_MPS: f64 = 299_792_458.0;

/// Acquire-mode flags, the values of libmesasr's `AcquireMode`.
pub mod mode {
    /// Fixed-pattern-noise correction. Without it each pixel carries a constant offset.
    pub const COR_FIX_PTRN: u32 = 0x01;
    /// 3×3 median filter.
    pub const MEDIAN: u32 = 0x04;
    /// Amplitude scaled by distance² (a more camera-like grey image).
    pub const CONV_GRAY: u32 = 0x10;
    /// Produce the confidence map (`IT_CONF_MAP`).
    pub const CONF_MAP: u32 = 0x100;
    /// Software trigger.
    pub const SW_TRIGGER: u32 = 0x400;
    /// 5×5 adaptive neighbourhood filter: less range noise.
    pub const DENOISE_ANF: u32 = 0x800;
    /// The driver's default: COR_FIX_PTRN | CONF_MAP | DENOISE_ANF.
    pub const DEFAULT: u32 = COR_FIX_PTRN | CONF_MAP | DENOISE_ANF;
}

/// Flag bits in the two low bits of a distance word (this project's convention).
pub mod flags {
    /// The pixel's amplitude saturated: its distance is unreliable.
    pub const SATURATED: u16 = 0x1;
    /// Strong ambient light (sun, street lights) overloaded the pixel.
    pub const AMBIENT: u16 = 0x2;
    /// Both flag bits.
    pub const MASK: u16 = 0x3;
}

/// Amplitude at which a pixel saturates.
pub const AMPLITUDE_SATURATION: f32 = 30_000.0;
/// Reference amplitude: a 90 % target, 2 m away, facing the camera, integration time 30.
pub const AMPLITUDE_REF: f32 = 8_000.0;
/// Range noise (1σ) at [`AMPLITUDE_REF`], 30 MHz, in the recommended mode (with
/// DENOISE_ANF): the datasheet's 4 mm repeatability.
pub const RANGE_SIGMA_REF_M: f32 = 0.004;
/// Without the adaptive neighbourhood filter the range noise is this much larger.
pub const NO_ANF_NOISE_FACTOR: f32 = 1.4;
/// Amplitude at which the confidence reaches 1 - 1/e of its maximum.
pub const CONFIDENCE_AMPLITUDE_SCALE: f32 = 200.0;
/// Fixed-pattern offset (1σ) per pixel when COR_FIX_PTRN is off.
pub const FIXED_PATTERN_SIGMA_M: f32 = 0.015;
/// Returns farther than this are lost in the noise floor.
pub const MAX_TRACE_M: f32 = 15.0;
/// Amplitude of pixels that receive no return (background only): uniform in [0, this).
pub const NOISE_FLOOR_AMPLITUDE: f32 = 25.0;

/// Modulation frequencies of the SR4000 (libmesasr's `ModulationFrq` entries for it).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum ModulationFrequency {
    /// 30 MHz: 5 m unambiguous range (the default).
    Mhz30,
    /// 15 MHz: 10 m.
    Mhz15,
    /// 29 MHz: 5.17 m.
    Mhz29,
    /// 31 MHz: 4.84 m.
    Mhz31,
    /// 14.5 MHz: 10.34 m.
    Mhz14_5,
    /// 15.5 MHz: 9.68 m.
    Mhz15_5,
}

impl ModulationFrequency {
    /// The frequency (MHz).
    pub const fn mhz(self) -> f32 {
        match self {
            ModulationFrequency::Mhz30 => 30.0,
            ModulationFrequency::Mhz15 => 15.0,
            ModulationFrequency::Mhz29 => 29.0,
            ModulationFrequency::Mhz31 => 31.0,
            ModulationFrequency::Mhz14_5 => 14.5,
            ModulationFrequency::Mhz15_5 => 15.5,
        }
    }

    /// Unambiguous (modulation) range c / 2f: a return from farther away folds back
    /// into [0, this).
    pub fn unambiguous_range_m(self) -> f32 {
        (SPEED_OF_LIGHT_MPS / (2.0 * f64::from(self.mhz()) * 1e6)) as f32
    }

    /// From libmesasr's `ModulationFrq` value (`MF_30MHz` = 1, `MF_15MHz` = 6,
    /// `MF_29MHz` = 8, `MF_31MHz` = 9, `MF_14_5MHz` = 10, `MF_15_5MHz` = 11); `None` for
    /// frequencies the SR4000 does not support.
    pub const fn from_mesa(value: i32) -> Option<Self> {
        match value {
            1 => Some(ModulationFrequency::Mhz30),
            6 => Some(ModulationFrequency::Mhz15),
            8 => Some(ModulationFrequency::Mhz29),
            9 => Some(ModulationFrequency::Mhz31),
            10 => Some(ModulationFrequency::Mhz14_5),
            11 => Some(ModulationFrequency::Mhz15_5),
            _ => None,
        }
    }

    /// libmesasr's `ModulationFrq` value.
    pub const fn to_mesa(self) -> i32 {
        match self {
            ModulationFrequency::Mhz30 => 1,
            ModulationFrequency::Mhz15 => 6,
            ModulationFrequency::Mhz29 => 8,
            ModulationFrequency::Mhz31 => 9,
            ModulationFrequency::Mhz14_5 => 10,
            ModulationFrequency::Mhz15_5 => 11,
        }
    }

    /// From a frequency in MHz (30, 15, 29, 31, 14.5, 15.5).
    pub fn from_mhz(mhz: f32) -> Option<Self> {
        [
            ModulationFrequency::Mhz30,
            ModulationFrequency::Mhz15,
            ModulationFrequency::Mhz29,
            ModulationFrequency::Mhz31,
            ModulationFrequency::Mhz14_5,
            ModulationFrequency::Mhz15_5,
        ]
        .into_iter()
        .find(|m| (m.mhz() - mhz).abs() < 0.01)
    }
}

impl fmt::Display for ModulationFrequency {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{} MHz", self.mhz())
    }
}

/// Integration time in milliseconds for libmesasr's 0..255 setting (SR4000:
/// 0.3 ms + 0.1 ms per step).
pub fn integration_time_ms(setting: u8) -> f32 {
    0.3 + 0.1 * f32::from(setting)
}

/// Received amplitude (counts) of a return from `range_m` at incidence cosine
/// `cos_incidence`, reflectivity `reflectivity` (0..1) and integration setting.
/// Inverse-square falloff, Lambertian surface.
pub fn amplitude_model(
    range_m: f32,
    cos_incidence: f32,
    reflectivity: f32,
    integration: u8,
) -> f32 {
    let gain = AMPLITUDE_REF * 4.0 / 0.9; // AMPLITUDE_REF at 2 m, 90 %, normal incidence
    let exposure = integration_time_ms(integration) / integration_time_ms(30);
    let r2 = (range_m * range_m).max(1e-4);
    gain * reflectivity.max(0.0) * cos_incidence.clamp(0.0, 1.0) * exposure / r2
}

/// Radial range noise (1σ, metres) of a pixel with amplitude `amplitude`: shot-noise
/// limited, so σ ∝ 1/√amplitude (it grows with range and incidence through the
/// amplitude) and ∝ 1/frequency.
pub fn range_noise_sigma_m(
    amplitude: f32,
    modulation: ModulationFrequency,
    acquire_mode: u32,
) -> f32 {
    let base =
        RANGE_SIGMA_REF_M * (30.0 / modulation.mhz()) * (AMPLITUDE_REF / amplitude.max(1.0)).sqrt();
    if acquire_mode & mode::DENOISE_ANF != 0 {
        base
    } else {
        base * NO_ANF_NOISE_FACTOR
    }
}

/// Confidence (0..0xFFFF, 0xFFFF best) from amplitude.
pub fn confidence_from_amplitude(amplitude: f32) -> u16 {
    let c = 65535.0 * (1.0 - (-amplitude.max(0.0) / CONFIDENCE_AMPLITUDE_SCALE).exp());
    c.round().clamp(0.0, 65535.0) as u16
}

/// Unit ray of pixel (col, row) in the camera frame (z along the optical axis, y up,
/// x left). Row 0 is the top of the image, column 0 its left edge as seen from behind
/// the camera, i.e. towards +x.
pub fn pixel_ray(col: usize, row: usize) -> [f32; 3] {
    let fx = (COLS as f32 / 2.0) / (HFOV_RAD / 2.0).tan();
    let fy = (ROWS as f32 / 2.0) / (VFOV_RAD / 2.0).tan();
    let u = (col as f32 + 0.5 - COLS as f32 / 2.0) / fx;
    let v = (row as f32 + 0.5 - ROWS as f32 / 2.0) / fy;
    let (x, y, z) = (-u, -v, 1.0f32);
    let n = (x * x + y * y + z * z).sqrt();
    [x / n, y / n, z / n]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn unambiguous_ranges() {
        assert!((ModulationFrequency::Mhz30.unambiguous_range_m() - 4.9965).abs() < 1e-3);
        assert!((ModulationFrequency::Mhz15.unambiguous_range_m() - 9.9931).abs() < 1e-3);
        for m in [1, 6, 8, 9, 10, 11] {
            assert_eq!(
                ModulationFrequency::from_mesa(m).map(|f| f.to_mesa()),
                Some(m)
            );
        }
        assert_eq!(ModulationFrequency::from_mesa(0), None);
    }

    #[test]
    fn field_of_view_edges() {
        // The outer edges of the corner pixels span the datasheet's field of view.
        let fx = (COLS as f64 / 2.0) / (f64::from(HFOV_RAD) / 2.0).tan();
        let half = (COLS as f64 / 2.0) / fx;
        assert!((2.0 * half.atan() - 43.6f64.to_radians()).abs() < 1e-6);
        let left = pixel_ray(0, ROWS / 2);
        let right = pixel_ray(COLS - 1, ROWS / 2);
        assert!(left[0] > 0.0 && right[0] < 0.0, "column 0 looks left (+x)");
        assert!(pixel_ray(COLS / 2, 0)[1] > 0.0, "row 0 looks up (+y)");
    }

    #[test]
    fn noise_spec_at_reference() {
        let a = amplitude_model(2.0, 1.0, 0.9, 30);
        assert!((a - AMPLITUDE_REF).abs() < 1.0);
        let s = range_noise_sigma_m(a, ModulationFrequency::Mhz30, mode::DEFAULT);
        assert!((s - 0.004).abs() < 1e-5);
        let s15 = range_noise_sigma_m(a, ModulationFrequency::Mhz15, mode::DEFAULT);
        assert!((s15 - 0.008).abs() < 1e-5);
        assert!(confidence_from_amplitude(a) == 0xFFFF);
        assert!(confidence_from_amplitude(10.0) < 0x1400);
    }
}
