//! Simulation settings, fault injection, and a `key=value` text form of both (used by
//! the simulated `libmesasr.so` and the CLI).

use core::fmt;

use crate::camera::{mode, ModulationFrequency};
use crate::terrain::TerrainKind;

/// Faults to inject. All probabilities are per frame slot, drawn from a stream of their
/// own, so turning faults on does not change the terrain or the range noise.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Faults {
    /// A frame is lost in transfer: the acquire fails, the vehicle moves on.
    pub drop_probability: f32,
    /// The acquire times out.
    pub timeout_probability: f32,
    /// After this many successful acquisitions since the last (re)open the camera
    /// disconnects: every acquire fails until it is closed and reopened.
    pub disconnect_after_frames: Option<u64>,
    /// After a disconnect, this many reopen attempts are refused before one succeeds.
    pub reconnect_refusals: u32,
    /// A burst of spurious pixels (a street light in view) corrupts the frame.
    pub burst_probability: f32,
    /// Largest burst radius (pixels).
    pub burst_radius_px: u32,
}

impl Faults {
    /// No faults.
    pub const NONE: Faults = Faults {
        drop_probability: 0.0,
        timeout_probability: 0.0,
        disconnect_after_frames: None,
        reconnect_refusals: 0,
        burst_probability: 0.0,
        burst_radius_px: 6,
    };
}

impl Default for Faults {
    fn default() -> Self {
        Faults::NONE
    }
}

/// Everything that determines a simulated drive.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SimConfig {
    /// The terrain driven over.
    pub terrain: TerrainKind,
    /// Seeds the terrain, the range noise and the faults.
    pub seed: u64,
    /// Vehicle speed along map +x.
    pub speed_mps: f32,
    /// Frames per second.
    pub frame_rate_hz: f32,
    /// Camera height above the ground under the vehicle origin.
    pub mount_height_m: f32,
    /// Camera pitch below the horizon (positive looks down).
    pub pitch_rad: f32,
    /// Camera position ahead of the vehicle origin.
    pub mount_x_m: f32,
    /// Camera position left of the vehicle origin.
    pub mount_y_m: f32,
    /// Vehicle x (map frame) at the first frame.
    pub start_x_m: f32,
    /// Modulation frequency (sets the unambiguous range).
    pub modulation: ModulationFrequency,
    /// libmesasr integration time setting, 0..255 (0.3 ms + 0.1 ms per step).
    pub integration_time: u8,
    /// Pixels whose amplitude is below this get distance 0 (libmesasr semantics).
    pub amplitude_threshold: u16,
    /// Acquire-mode flags ([`mode`]).
    pub acquire_mode: u32,
    /// Faults to inject.
    pub faults: Faults,
}

impl SimConfig {
    /// The reference drive: pavement, 1.5 m/s, 50 fps, camera 0.9 m up and pitched 30°
    /// down, 30 MHz, the driver's default acquire mode, no faults.
    pub const DEFAULT: SimConfig = SimConfig {
        terrain: TerrainKind::Pavement,
        seed: 1,
        speed_mps: 1.5,
        frame_rate_hz: 50.0,
        mount_height_m: 0.9,
        pitch_rad: 30.0 * core::f32::consts::PI / 180.0,
        mount_x_m: 0.0,
        mount_y_m: 0.0,
        start_x_m: 0.0,
        modulation: ModulationFrequency::Mhz30,
        integration_time: 30,
        amplitude_threshold: 0,
        acquire_mode: mode::DEFAULT,
        faults: Faults::NONE,
    };

    /// The default drive over `terrain` with `seed`.
    pub const fn new(terrain: TerrainKind, seed: u64) -> Self {
        let mut c = Self::DEFAULT;
        c.terrain = terrain;
        c.seed = seed;
        c
    }

    /// Checks every field; the first problem found is returned.
    pub fn validate(&self) -> Result<(), ConfigError> {
        let bad = |field: &'static str, reason: &'static str| Err(ConfigError { field, reason });
        if !(self.speed_mps.is_finite() && (0.0..=30.0).contains(&self.speed_mps)) {
            return bad("speed_mps", "must be finite, 0..30 m/s");
        }
        if !(self.frame_rate_hz.is_finite()
            && self.frame_rate_hz > 0.0
            && self.frame_rate_hz <= 1000.0)
        {
            return bad("frame_rate_hz", "must be in (0, 1000] Hz");
        }
        if !(self.mount_height_m.is_finite()
            && self.mount_height_m > 0.3
            && self.mount_height_m < 5.0)
        {
            // Below 0.3 m the camera would sit inside the tallest simulated roots/grass.
            return bad("mount_height_m", "must be in (0.3, 5) m");
        }
        if !(self.pitch_rad.is_finite() && self.pitch_rad.abs() < 1.5) {
            return bad("pitch_rad", "must be finite and within ±1.5 rad");
        }
        for (field, v) in [("mount_x_m", self.mount_x_m), ("mount_y_m", self.mount_y_m)] {
            if !(v.is_finite() && v.abs() < 10.0) {
                return bad(field, "must be finite and within ±10 m");
            }
        }
        if !(self.start_x_m.is_finite() && self.start_x_m.abs() < 1.0e5) {
            return bad("start_x_m", "must be finite and within ±100 km");
        }
        let f = &self.faults;
        for (field, p) in [
            ("faults.drop_probability", f.drop_probability),
            ("faults.timeout_probability", f.timeout_probability),
            ("faults.burst_probability", f.burst_probability),
        ] {
            if !(p.is_finite() && (0.0..=1.0).contains(&p)) {
                return bad(field, "must be a probability in [0, 1]");
            }
        }
        if f.disconnect_after_frames == Some(0) {
            return bad("faults.disconnect_after_frames", "must be at least 1");
        }
        if f.burst_radius_px == 0 || f.burst_radius_px > 72 {
            return bad("faults.burst_radius_px", "must be in 1..=72");
        }
        Ok(())
    }

    /// Applies settings written as `key=value` pairs separated by commas, semicolons or
    /// white space, e.g. `"terrain=roots seed=3 drop=0.05 disconnect=40"`. Keys:
    /// `terrain`, `seed`, `speed` (m/s), `fps`, `height` (m), `pitch` (rad), `pitch_deg`,
    /// `mount_x`, `mount_y`, `start_x` (m), `modulation` (MHz), `integration`,
    /// `amp_threshold`, `mode` (flags, decimal or 0x hex), `drop`, `timeout`, `burst`
    /// (probabilities), `burst_radius` (px), `disconnect` (frames, 0 = never), `refuse`.
    ///
    /// On any error `self` is left unchanged.
    pub fn apply_spec(&mut self, spec: &str) -> Result<(), SpecError> {
        let mut next = *self;
        for item in spec
            .split(|c: char| c == ',' || c == ';' || c.is_whitespace())
            .filter(|s| !s.is_empty())
        {
            let (key, value) = item
                .split_once('=')
                .ok_or_else(|| SpecError::Malformed(item.to_string()))?;
            let (key, value) = (key.trim(), value.trim());
            let bad = |reason: &'static str| SpecError::BadValue {
                key: key.to_string(),
                value: value.to_string(),
                reason,
            };
            let float = || value.parse::<f32>().map_err(|_| bad("not a number"));
            let int = || parse_u64(value).ok_or_else(|| bad("not a non-negative integer"));
            match key {
                "terrain" => {
                    next.terrain = value
                        .parse()
                        .map_err(|_| bad("pavement, gravel, grass, roots, step or ramp"))?
                }
                "seed" => next.seed = int()?,
                "speed" | "speed_mps" => next.speed_mps = float()?,
                "fps" | "frame_rate_hz" => next.frame_rate_hz = float()?,
                "height" | "mount_height_m" => next.mount_height_m = float()?,
                "pitch" | "pitch_rad" => next.pitch_rad = float()?,
                "pitch_deg" => next.pitch_rad = float()?.to_radians(),
                "mount_x" | "mount_x_m" => next.mount_x_m = float()?,
                "mount_y" | "mount_y_m" => next.mount_y_m = float()?,
                "start_x" | "start_x_m" => next.start_x_m = float()?,
                "modulation" | "mhz" => {
                    next.modulation = ModulationFrequency::from_mhz(float()?)
                        .ok_or_else(|| bad("SR4000 frequencies: 30, 15, 29, 31, 14.5, 15.5"))?
                }
                "integration" | "integration_time" => {
                    next.integration_time = u8::try_from(int()?).map_err(|_| bad("0..255"))?
                }
                "amp_threshold" | "amplitude_threshold" => {
                    next.amplitude_threshold = u16::try_from(int()?).map_err(|_| bad("0..65535"))?
                }
                "mode" => {
                    next.acquire_mode = u32::try_from(int()?).map_err(|_| bad("32-bit flags"))?
                }
                "drop" => next.faults.drop_probability = float()?,
                "timeout" => next.faults.timeout_probability = float()?,
                "burst" => next.faults.burst_probability = float()?,
                "burst_radius" => {
                    next.faults.burst_radius_px =
                        u32::try_from(int()?).map_err(|_| bad("too large"))?
                }
                "disconnect" => {
                    let n = int()?;
                    next.faults.disconnect_after_frames = if n == 0 { None } else { Some(n) };
                }
                "refuse" => {
                    next.faults.reconnect_refusals =
                        u32::try_from(int()?).map_err(|_| bad("too large"))?
                }
                _ => return Err(SpecError::UnknownKey(key.to_string())),
            }
        }
        next.validate().map_err(SpecError::Invalid)?;
        *self = next;
        Ok(())
    }
}

impl Default for SimConfig {
    fn default() -> Self {
        Self::DEFAULT
    }
}

fn parse_u64(s: &str) -> Option<u64> {
    match s.strip_prefix("0x").or_else(|| s.strip_prefix("0X")) {
        Some(hex) => u64::from_str_radix(hex, 16).ok(),
        None => s.parse().ok(),
    }
}

/// A [`SimConfig`] field out of range.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ConfigError {
    /// Which field.
    pub field: &'static str,
    /// What it must be.
    pub reason: &'static str,
}

impl fmt::Display for ConfigError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "simulator setting {}: {}", self.field, self.reason)
    }
}

impl std::error::Error for ConfigError {}

/// A settings string that could not be applied.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum SpecError {
    /// An item without `=`.
    Malformed(String),
    /// A key this simulator does not know.
    UnknownKey(String),
    /// A value that does not parse.
    BadValue {
        /// The key.
        key: String,
        /// The value given.
        value: String,
        /// What was expected.
        reason: &'static str,
    },
    /// The values parse but the resulting settings are invalid.
    Invalid(ConfigError),
}

impl fmt::Display for SpecError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            SpecError::Malformed(item) => {
                write!(f, "simulator setting {item:?}: expected key=value")
            }
            SpecError::UnknownKey(key) => write!(f, "unknown simulator setting {key:?}"),
            SpecError::BadValue { key, value, reason } => {
                write!(f, "simulator setting {key}={value:?}: {reason}")
            }
            SpecError::Invalid(e) => e.fmt(f),
        }
    }
}

impl std::error::Error for SpecError {}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn default_is_valid() {
        assert_eq!(SimConfig::DEFAULT.validate(), Ok(()));
    }

    #[test]
    fn spec_applies_and_rejects_atomically() {
        let mut c = SimConfig::DEFAULT;
        c.apply_spec("terrain=roots, seed=0x10 speed=2.5;drop=0.1 disconnect=40 modulation=15")
            .unwrap();
        assert_eq!(c.terrain, TerrainKind::Roots);
        assert_eq!(c.seed, 16);
        assert_eq!(c.speed_mps, 2.5);
        assert_eq!(c.faults.drop_probability, 0.1);
        assert_eq!(c.faults.disconnect_after_frames, Some(40));
        assert_eq!(c.modulation, ModulationFrequency::Mhz15);
        let before = c;
        assert!(matches!(
            c.apply_spec("seed=3 drop=2"),
            Err(SpecError::Invalid(_))
        ));
        assert!(matches!(
            c.apply_spec("seed=3 colour=red"),
            Err(SpecError::UnknownKey(_))
        ));
        assert!(matches!(c.apply_spec("seed"), Err(SpecError::Malformed(_))));
        assert!(matches!(
            c.apply_spec("terrain=lava"),
            Err(SpecError::BadValue { .. })
        ));
        assert_eq!(c, before);
    }

    #[test]
    fn rejects_bad_numbers() {
        let mut c = SimConfig::DEFAULT;
        c.speed_mps = f32::NAN;
        assert_eq!(c.validate().map_err(|e| e.field), Err("speed_mps"));
        let mut c = SimConfig::DEFAULT;
        c.mount_height_m = 0.1;
        assert!(c.validate().is_err());
    }
}
