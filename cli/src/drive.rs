//! Simulated SR4000 drives (ri-sim), shared by `demo` and `cellsize --sim`.

use crate::error::CliError;
use clap::{Args, ValueEnum};
use ri_core::{Extrinsics, Pose};
use ri_sim::{PointCloud, SimConfig, Sr4000Sim, TerrainKind};
use std::time::{Duration, Instant};

/// Where the simulated camera sits: a preset, then any of its values overridden.
#[derive(Debug, Clone, Args, Default)]
pub struct MountArgs {
    /// Camera mount preset: `vehicle` (0.9 m up, 30° down, points to 4.5 m) or
    /// `paper` (the paper's small vehicle: 0.3 m up, 21° down, integration setting 100,
    /// points to the full 5 m range; see docs/paper.md).
    #[arg(long, value_enum, default_value_t = MountPreset::Vehicle, value_name = "PRESET")]
    pub mount: MountPreset,
    /// Camera height above the ground, m (overrides the preset).
    #[arg(long, value_name = "M")]
    pub mount_height: Option<f64>,
    /// Camera pitch below the horizon, degrees (overrides the preset). Must satisfy
    /// the folding rule: pitch ≥ 17.3° + asin(height / 5 m).
    #[arg(long, value_name = "DEG", allow_hyphen_values = true)]
    pub pitch_deg: Option<f64>,
    /// Farthest range of the points kept, m (overrides the preset; at most the 5 m
    /// unambiguous range).
    #[arg(long, value_name = "M")]
    pub max_range: Option<f64>,
}

/// [`MountArgs::mount`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, ValueEnum)]
pub enum MountPreset {
    /// ri-sim's default vehicle mount.
    #[default]
    Vehicle,
    /// The paper's small vehicle ([`SimConfig::paper`]).
    Paper,
}

impl MountArgs {
    /// The paper's mount with nothing overridden.
    pub const PAPER: MountArgs = MountArgs {
        mount: MountPreset::Paper,
        mount_height: None,
        pitch_deg: None,
        max_range: None,
    };

    /// The simulator settings for a drive over `terrain`, checked (ranges, then the
    /// folding rule), with errors that name the option.
    pub fn config(&self, terrain: TerrainKind, seed: u64) -> Result<SimConfig, CliError> {
        let mut cfg = match self.mount {
            MountPreset::Vehicle => SimConfig::new(terrain, seed),
            MountPreset::Paper => SimConfig::paper(terrain, seed),
        };
        for (name, v) in [
            ("--mount-height", self.mount_height),
            ("--pitch-deg", self.pitch_deg),
            ("--max-range", self.max_range),
        ] {
            if v.is_some_and(|v| !v.is_finite()) {
                return Err(CliError::Usage(format!("{name} must be a finite number")));
            }
        }
        if let Some(h) = self.mount_height {
            cfg.mount_height_m = h as f32;
        }
        if let Some(p) = self.pitch_deg {
            cfg.pitch_rad = (p as f32).to_radians();
        }
        if let Some(r) = self.max_range {
            cfg.max_range_m = r as f32;
        }
        cfg.validate().map_err(|e| {
            CliError::Usage(match e.field {
                "mount_height_m" => format!(
                    "--mount-height {}: {} (over {terrain})",
                    cfg.mount_height_m, e.reason
                ),
                "pitch_rad" => format!("--pitch-deg: {}", e.reason),
                _ => e.to_string(),
            })
        })?;
        cfg.check_mount()
            .map_err(|e| CliError::Usage(format!("simulated camera mount: {e}")))?;
        Ok(cfg)
    }
}

/// One simulated frame: camera-frame points and the vehicle pose it was taken at.
pub struct SimFrame {
    /// Vehicle → map.
    pub pose: Pose,
    /// Interleaved x, y, z in the camera frame.
    pub xyz_m: Vec<f32>,
}

/// A recorded simulated drive.
pub struct Drive {
    /// Camera → vehicle.
    pub extrinsics: Extrinsics,
    /// The frames that arrived (dropped frames are skipped, as on the vehicle).
    pub frames: Vec<SimFrame>,
    /// Simulated time covered.
    pub drive_s: f64,
    /// Wall time spent simulating (the sensor's work, not ours).
    pub sim_time: Duration,
    /// The speed driven.
    pub speed_mps: f64,
    /// Farthest range of the points kept.
    pub max_range_m: f64,
}

/// Drives `duration_s` over `terrain`, keeping `fps` frames a second.
///
/// The SR4000 delivers up to ~50 fps, but consecutive frames at 1.5 m/s overlap by
/// 97 %; the demo keeps fewer to finish in seconds (ray-casting 25 344 pixels a frame
/// dominates its run time).
pub fn simulate(
    terrain: TerrainKind,
    seed: u64,
    speed_mps: f64,
    duration_s: f64,
    fps: f64,
    mount: &MountArgs,
) -> Result<Drive, CliError> {
    let mut cfg = mount.config(terrain, seed)?;
    cfg.speed_mps = speed_mps as f32;
    cfg.frame_rate_hz = fps as f32;
    simulate_config(cfg, duration_s)
}

/// [`simulate`] with every simulator setting given (faults too); `cfg` must already
/// have passed [`MountArgs::config`]'s checks.
pub fn simulate_config(cfg: SimConfig, duration_s: f64) -> Result<Drive, CliError> {
    let fps = f64::from(cfg.frame_rate_hz);
    let speed_mps = f64::from(cfg.speed_mps);
    // The mount passed the folding rule (MountArgs::config): the default one (0.9 m
    // up, pitched 30° down) keeps the top image row's ground 4.0 m ahead, inside the
    // 5 m unambiguous range at 30 MHz. Pitched less (25°) it would meet the ground at
    // 6.6 m, and on bright ground those returns fold back to ~1.6 m with enough
    // confidence to pass the filter: phantom points 0.7 m up that wreck the RI of the
    // cells just ahead. See "Mount pitch" in docs/sr4000.md.
    let filter = cfg.cloud_filter();
    let mut sim = Sr4000Sim::new(cfg).map_err(|e| CliError::Sim(e.to_string()))?;
    let extrinsics = Extrinsics::from_row_major(&sim.extrinsics_row_major())
        .map_err(|e| CliError::Sim(format!("camera extrinsics: {e}")))?;
    let n = (duration_s * fps).round().max(1.0) as usize;
    let started = Instant::now();
    let mut cloud = PointCloud::default();
    let mut frames = Vec::with_capacity(n);
    for _ in 0..n {
        if sim.next_cloud(&filter, &mut cloud).is_err() {
            continue;
        }
        let pose = Pose::from_row_major(&cloud.pose.to_row_major())
            .map_err(|e| CliError::Sim(format!("vehicle pose: {e}")))?;
        frames.push(SimFrame {
            pose,
            xyz_m: cloud.points_m.as_flattened().to_vec(),
        });
    }
    Ok(Drive {
        extrinsics,
        frames,
        drive_s: n as f64 / fps,
        sim_time: started.elapsed(),
        speed_mps,
        max_range_m: f64::from(cfg.max_range_m),
    })
}
