//! Simulated SR4000 drives (ri-sim), shared by `demo` and `cellsize --sim`.

use crate::error::CliError;
use ri_core::{Extrinsics, Pose};
use ri_sim::{CloudFilter, PointCloud, SimConfig, Sr4000Sim, TerrainKind};
use std::time::{Duration, Instant};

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
) -> Result<Drive, CliError> {
    let mut cfg = SimConfig::new(terrain, seed);
    cfg.speed_mps = speed_mps as f32;
    cfg.frame_rate_hz = fps as f32;
    // The simulator's default mount (0.9 m up, pitched 30° down) keeps the top image
    // row's ground 4.0 m ahead, inside the 5 m unambiguous range at 30 MHz. Pitched
    // less (25°) it meets the ground at 6.6 m, and on bright ground those returns fold
    // back to ~1.6 m with enough confidence to pass the filter: phantom points 0.7 m up
    // that wreck the RI of the cells just ahead. See docs on the SR4000 mount.
    let mut sim = Sr4000Sim::new(cfg).map_err(|e| CliError::Sim(e.to_string()))?;
    let extrinsics = Extrinsics::from_row_major(&sim.extrinsics_row_major())
        .map_err(|e| CliError::Sim(format!("camera extrinsics: {e}")))?;
    let n = (duration_s * fps).round().max(1.0) as usize;
    let started = Instant::now();
    let mut cloud = PointCloud::default();
    let mut frames = Vec::with_capacity(n);
    for _ in 0..n {
        if sim.next_cloud(&CloudFilter::DEFAULT, &mut cloud).is_err() {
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
    })
}
