//! The simulated SR4000 on a moving vehicle.

use core::fmt;

use crate::camera::{
    self, flags, mode, pixel_ray, AMPLITUDE_SATURATION, COLS, FIXED_PATTERN_SIGMA_M,
    NOISE_FLOOR_AMPLITUDE, PIXELS, ROWS,
};
use crate::config::{ConfigError, SimConfig};
use crate::raycast::{RayCaster, ReferenceCaster};
use crate::rng::SimRng;
use crate::terrain::{SurfaceCache, Terrain, TerrainKind};

type Vec3 = [f32; 3];
type Mat3 = [[f32; 3]; 3];

// Independent random streams (see `SimRng::new`).
const STREAM_NOISE: u64 = 1;
const STREAM_FAULTS: u64 = 2;
const STREAM_FIXED_PATTERN: u64 = 3;

/// Why an acquisition produced no frame.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum AcquireError {
    /// The frame was lost in transfer (the camera is still there).
    Dropped,
    /// The camera did not answer within its timeout.
    Timeout,
    /// The camera is disconnected: close and reopen ([`Sr4000Sim::reconnect`]).
    Disconnected,
    /// A reopen attempt was refused (the camera is not back yet).
    Refused,
}

impl fmt::Display for AcquireError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            AcquireError::Dropped => "frame dropped in transfer",
            AcquireError::Timeout => "acquire timed out",
            AcquireError::Disconnected => "camera disconnected",
            AcquireError::Refused => "camera refused the connection",
        })
    }
}

impl std::error::Error for AcquireError {}

/// The vehicle's pose in the map frame (x forward at the start, y left, z up).
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct VehiclePose {
    /// Position of the vehicle origin (on the ground, under the camera mount's origin).
    pub x_m: f32,
    /// Lateral position.
    pub y_m: f32,
    /// Height (follows the step/ramp profile; 0 on the flat terrains).
    pub z_m: f32,
    /// Heading about z.
    pub yaw_rad: f32,
    /// Pitch about the vehicle's y (left) axis, positive nose down (R = Rz·Ry).
    pub pitch_rad: f32,
}

impl VehiclePose {
    /// Vehicle → map as a row-major 4×4 matrix (R = Rz(yaw)·Ry(pitch); last row 0 0 0 1).
    pub fn to_row_major(&self) -> [f32; 16] {
        let r = matmul(&rot_z(self.yaw_rad), &rot_y(self.pitch_rad));
        affine_row_major(&r, [self.x_m, self.y_m, self.z_m])
    }
}

/// One frame as libmesasr delivers it: row-major images (row 0 at the top) and the
/// `SR_CoordTrfFlt` point cloud in the camera frame.
#[derive(Clone, Debug, PartialEq)]
pub struct Frame {
    /// Frame slot since the drive started (dropped slots count).
    pub index: u64,
    /// Time of the frame since the drive started.
    pub time_s: f64,
    /// The vehicle's pose when the frame was taken (ground truth odometry).
    pub pose: VehiclePose,
    /// Distance words: 0xFFFF ≙ the unambiguous range, two low bits are [`flags`],
    /// 0 = rejected pixel (below the amplitude threshold).
    pub distance: Vec<u16>,
    /// Amplitude.
    pub amplitude: Vec<u16>,
    /// Confidence (0xFFFF best); meaningful only if `has_confidence`.
    pub confidence: Vec<u16>,
    /// True if the acquire mode includes CONF_MAP.
    pub has_confidence: bool,
    /// Camera-frame x (left), metres; 0 where the distance is 0.
    pub x_m: Vec<f32>,
    /// Camera-frame y (up).
    pub y_m: Vec<f32>,
    /// Camera-frame z (optical axis).
    pub z_m: Vec<f32>,
    /// Ground truth: pixels overwritten by a spurious burst in this frame.
    pub burst_pixels: u32,
    /// Ground truth: pixels overwritten by garbage distance words in this frame.
    pub garbage_pixels: u32,
    /// Ground truth: pixels with a NaN or infinite coordinate in this frame (each
    /// passes the driver's no-return, flag and confidence checks, so the driver must
    /// count exactly these as non-finite).
    pub nan_pixels: u32,
    /// The unambiguous range the distance words are scaled to.
    pub unambiguous_range_m: f32,
}

impl Frame {
    /// An empty frame with its buffers allocated (reuse it: [`Sr4000Sim::next_frame`]
    /// allocates nothing).
    pub fn new() -> Self {
        Self {
            index: 0,
            time_s: 0.0,
            pose: VehiclePose::default(),
            distance: vec![0; PIXELS],
            amplitude: vec![0; PIXELS],
            confidence: vec![0; PIXELS],
            has_confidence: false,
            x_m: vec![0.0; PIXELS],
            y_m: vec![0.0; PIXELS],
            z_m: vec![0.0; PIXELS],
            burst_pixels: 0,
            garbage_pixels: 0,
            nan_pixels: 0,
            unambiguous_range_m: 0.0,
        }
    }

    /// Applies the driver's filter (the same rules as `ri_sr4000.c`) and appends the
    /// accepted camera-frame points to `out`.
    pub fn extract_points(&self, filter: &CloudFilter, out: &mut Vec<[f32; 3]>) -> FilterStats {
        let mut s = FilterStats {
            pixels: self.distance.len() as u32,
            ..FilterStats::default()
        };
        let min2 = filter.min_range_m * filter.min_range_m;
        let max2 = filter.max_range_m * filter.max_range_m;
        for i in 0..self.distance.len() {
            let d = self.distance[i];
            if d == 0 {
                s.no_return += 1;
            } else if d & flags::MASK != 0 {
                s.flagged += 1;
            } else if self.has_confidence && self.confidence[i] < filter.min_confidence {
                s.low_confidence += 1;
            } else {
                let p = [self.x_m[i], self.y_m[i], self.z_m[i]];
                let r2 = p[0] * p[0] + p[1] * p[1] + p[2] * p[2];
                if !(r2 >= min2 && r2 <= max2) {
                    s.out_of_range += 1;
                } else {
                    s.accepted += 1;
                    out.push(p);
                }
            }
        }
        s
    }
}

impl Default for Frame {
    fn default() -> Self {
        Self::new()
    }
}

/// Which pixels become points: the defaults are the C driver's defaults.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CloudFilter {
    /// Pixels with a lower confidence are dropped (weak returns: large range noise, and
    /// returns from beyond the unambiguous range that folded back close).
    pub min_confidence: u16,
    /// Closer points are dropped (the vehicle's own body, the sensor's near limit).
    pub min_range_m: f32,
    /// Farther points are dropped (sparse, noisy, grazing).
    pub max_range_m: f32,
}

impl CloudFilter {
    /// The C driver's defaults: confidence ≥ 0x8000, 0.3 m ≤ range ≤ 4.5 m.
    pub const DEFAULT: CloudFilter = CloudFilter {
        min_confidence: 0x8000,
        min_range_m: 0.3,
        max_range_m: 4.5,
    };
}

impl Default for CloudFilter {
    fn default() -> Self {
        Self::DEFAULT
    }
}

/// What the filter did with one frame's pixels. `accepted + no_return + flagged +
/// low_confidence + out_of_range == pixels`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub struct FilterStats {
    /// Pixels looked at.
    pub pixels: u32,
    /// Distance word 0.
    pub no_return: u32,
    /// A flag bit set (saturation, ambient light).
    pub flagged: u32,
    /// Confidence below the threshold.
    pub low_confidence: u32,
    /// Range outside [min, max].
    pub out_of_range: u32,
    /// Became points.
    pub accepted: u32,
}

/// A filtered camera-frame point cloud with the pose it was taken from.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct PointCloud {
    /// Frame slot since the drive started.
    pub frame_index: u64,
    /// Time since the drive started.
    pub time_s: f64,
    /// Vehicle → map when the frame was taken.
    pub pose: VehiclePose,
    /// Points in the camera frame (x left, y up, z forward), metres.
    pub points_m: Vec<[f32; 3]>,
    /// Filter counts.
    pub stats: FilterStats,
}

/// A simulated SR4000 on a vehicle driving along map +x.
///
/// ```
/// use ri_sim::{Sr4000Sim, SimConfig, TerrainKind, Frame};
/// let mut sim = Sr4000Sim::new(SimConfig::new(TerrainKind::Gravel, 7)).unwrap();
/// let mut frame = Frame::new();
/// sim.next_frame(&mut frame).unwrap();
/// assert_eq!(frame.distance.len(), 176 * 144);
/// ```
#[derive(Clone, Debug)]
pub struct Sr4000Sim {
    config: SimConfig,
    terrain: Terrain,
    rays: Vec<Vec3>,
    fixed_pattern_m: Vec<f32>,
    noise: SimRng,
    faults: SimRng,
    slot: u64,
    acquired_since_open: u64,
    connected: bool,
    refusals_left: u32,
    scratch: Frame,
    // Its caches (surface bounds, roots, noise cells) depend on the terrain only, so
    // they carry over from frame to frame.
    caster: RayCaster,
    reference: Option<ReferenceCaster>,
}

impl Sr4000Sim {
    /// A simulator at the start of its drive.
    pub fn new(config: SimConfig) -> Result<Self, ConfigError> {
        config.validate()?;
        let mut rays = Vec::with_capacity(PIXELS);
        for row in 0..ROWS {
            for col in 0..COLS {
                rays.push(pixel_ray(col, row));
            }
        }
        let mut fp = SimRng::new(config.seed, STREAM_FIXED_PATTERN);
        let fixed_pattern_m = (0..PIXELS)
            .map(|_| FIXED_PATTERN_SIGMA_M * fp.normal())
            .collect();
        Ok(Self {
            config,
            terrain: Terrain::new(config.terrain, config.seed),
            rays,
            fixed_pattern_m,
            noise: SimRng::new(config.seed, STREAM_NOISE),
            faults: SimRng::new(config.seed, STREAM_FAULTS),
            slot: 0,
            acquired_since_open: 0,
            connected: true,
            refusals_left: 0,
            scratch: Frame::new(),
            caster: RayCaster::new(),
            reference: None,
        })
    }

    /// Renders as the simulator did before [`RayCaster`]: the brute-force march of
    /// [`ReferenceCaster`] and uncached terrain look-ups. The same frames, at the old
    /// cost, for tests and benchmarks that compare the two.
    #[doc(hidden)]
    pub fn set_reference_caster(&mut self, on: bool) {
        self.reference = on.then(ReferenceCaster::default);
    }

    /// Its settings.
    pub fn config(&self) -> &SimConfig {
        &self.config
    }

    /// The terrain it drives over.
    pub fn terrain(&self) -> &Terrain {
        &self.terrain
    }

    /// Sets the modulation frequency (changes the unambiguous range).
    pub fn set_modulation(&mut self, modulation: camera::ModulationFrequency) {
        self.config.modulation = modulation;
    }

    /// Sets the integration time setting (0..255).
    pub fn set_integration_time(&mut self, setting: u8) {
        self.config.integration_time = setting;
    }

    /// Sets the amplitude threshold (pixels below get distance 0).
    pub fn set_amplitude_threshold(&mut self, threshold: u16) {
        self.config.amplitude_threshold = threshold;
    }

    /// Sets the acquire-mode flags.
    pub fn set_acquire_mode(&mut self, flags: u32) {
        self.config.acquire_mode = flags;
    }

    /// False after a simulated disconnect, until [`reconnect`](Self::reconnect) succeeds.
    pub fn is_connected(&self) -> bool {
        self.connected
    }

    /// Frame slots elapsed (successful or not).
    pub fn frame_slot(&self) -> u64 {
        self.slot
    }

    /// Reopens the camera after a disconnect. Refused
    /// `faults.reconnect_refusals` times after each disconnect, then succeeds.
    pub fn reconnect(&mut self) -> Result<(), AcquireError> {
        if self.refusals_left > 0 {
            self.refusals_left -= 1;
            return Err(AcquireError::Refused);
        }
        self.connected = true;
        self.acquired_since_open = 0;
        Ok(())
    }

    /// The vehicle's pose at a frame slot.
    pub fn pose_at(&self, slot: u64) -> VehiclePose {
        let t = slot as f64 / f64::from(self.config.frame_rate_hz);
        let x = self.config.start_x_m + (f64::from(self.config.speed_mps) * t) as f32;
        // The vehicle rides the step/ramp profile: its height and pitch follow the
        // terrain's large-scale shape (wheelbase ≈ 1 m), not the texture.
        let z = self.terrain.base_height_m(x, 0.0);
        let slope =
            self.terrain.base_height_m(x + 0.5, 0.0) - self.terrain.base_height_m(x - 0.5, 0.0);
        VehiclePose {
            x_m: x,
            y_m: 0.0,
            z_m: z,
            yaw_rad: 0.0,
            pitch_rad: -slope.atan2(1.0),
        }
    }

    /// Camera → vehicle as a row-major 4×4 matrix: the axis change (camera z forward,
    /// y up, x left → vehicle x forward, y left, z up), the pitch and the mount offsets.
    pub fn extrinsics_row_major(&self) -> [f32; 16] {
        affine_row_major(&self.camera_to_vehicle_rotation(), self.mount_m())
    }

    /// A camera-frame point in the vehicle frame.
    pub fn camera_to_vehicle(&self, p: [f32; 3]) -> [f32; 3] {
        add(
            matvec(&self.camera_to_vehicle_rotation(), p),
            self.mount_m(),
        )
    }

    fn mount_m(&self) -> Vec3 {
        [
            self.config.mount_x_m,
            self.config.mount_y_m,
            self.config.mount_height_m,
        ]
    }

    fn camera_to_vehicle_rotation(&self) -> Mat3 {
        // Columns: camera x (left) → vehicle y; camera y (up) and z (optical axis)
        // pitched down by `pitch_rad` about vehicle y.
        let (s, c) = self.config.pitch_rad.sin_cos();
        [[0.0, s, c], [1.0, 0.0, 0.0], [0.0, c, -s]]
    }

    /// Acquires the next frame into `frame` (allocation-free). On an error the frame is
    /// left as it was; the frame slot (and the vehicle) still advances, except while
    /// disconnected.
    pub fn next_frame(&mut self, frame: &mut Frame) -> Result<(), AcquireError> {
        if !self.connected {
            self.slot += 1;
            return Err(AcquireError::Disconnected);
        }
        let slot = self.slot;
        self.slot += 1;
        let f = self.config.faults;
        if let Some(n) = f.disconnect_after_frames {
            if self.acquired_since_open >= n {
                self.connected = false;
                self.refusals_left = f.reconnect_refusals;
                return Err(AcquireError::Disconnected);
            }
        }
        // Always draw both, so one fault's rate does not shift the other's pattern.
        let dropped = self.faults.chance(f.drop_probability);
        let timed_out = self.faults.chance(f.timeout_probability);
        let burst = self.faults.chance(f.burst_probability);
        if dropped {
            return Err(AcquireError::Dropped);
        }
        if timed_out {
            return Err(AcquireError::Timeout);
        }
        // Drawn only when enabled, so configurations without them keep the fault
        // pattern they always had.
        let garbage = f.garbage_probability > 0.0 && self.faults.chance(f.garbage_probability);
        let nan = f.nan_probability > 0.0 && self.faults.chance(f.nan_probability);
        self.acquired_since_open += 1;
        self.render(slot, frame);
        frame.burst_pixels = if burst { self.inject_burst(frame) } else { 0 };
        frame.garbage_pixels = if garbage {
            self.inject_garbage(frame)
        } else {
            0
        };
        frame.nan_pixels = if nan { self.inject_nan(frame) } else { 0 };
        Ok(())
    }

    /// Acquires the next frame and returns its filtered camera-frame points with the
    /// pose (`out` is overwritten; its buffer is reused).
    pub fn next_cloud(
        &mut self,
        filter: &CloudFilter,
        out: &mut PointCloud,
    ) -> Result<(), AcquireError> {
        let mut frame = core::mem::take(&mut self.scratch);
        let r = self.next_frame(&mut frame);
        if r.is_ok() {
            out.points_m.clear();
            out.stats = frame.extract_points(filter, &mut out.points_m);
            out.frame_index = frame.index;
            out.time_s = frame.time_s;
            out.pose = frame.pose;
        }
        self.scratch = frame;
        r
    }

    fn render(&mut self, slot: u64, frame: &mut Frame) {
        let cfg = self.config;
        let pose = self.pose_at(slot);
        let r_wv = matmul(&rot_z(pose.yaw_rad), &rot_y(pose.pitch_rad));
        let r_wc = matmul(&r_wv, &self.camera_to_vehicle_rotation());
        let origin = add(
            matvec(&r_wv, self.mount_m()),
            [pose.x_m, pose.y_m, pose.z_m],
        );
        let range_max = cfg.modulation.unambiguous_range_m();
        let fix_pattern = cfg.acquire_mode & mode::COR_FIX_PTRN == 0;

        frame.index = slot;
        frame.time_s = slot as f64 / f64::from(cfg.frame_rate_hz);
        frame.pose = pose;
        frame.has_confidence = cfg.acquire_mode & mode::CONF_MAP != 0;
        frame.unambiguous_range_m = range_max;
        frame.burst_pixels = 0;
        frame.garbage_pixels = 0;
        frame.nan_pixels = 0;

        let terrain = self.terrain;
        for (i, ray_c) in self.rays.iter().enumerate() {
            let dir = matvec(&r_wc, *ray_c);
            let t_hit = match &mut self.reference {
                Some(slow) => slow.cast(&terrain, origin, dir),
                None => self.caster.cast(&terrain, origin, dir),
            };
            let (true_range_m, amplitude) = match t_hit {
                Some(t_hit) => {
                    // The same values as the plain terrain functions, from warm caches
                    // (or, for the reference, computed afresh as they used to be).
                    let reference = self.reference.is_some();
                    let cache = self.caster.cache(&terrain);
                    let hit = add(origin, scale(dir, t_hit));
                    let depth = if reference {
                        terrain.canopy_m(hit[0], hit[1])
                    } else {
                        terrain.canopy_cached_m(cache, hit[0], hit[1])
                    };
                    let t = t_hit + terrain.penetration_m(&mut self.noise, depth, dir[2]);
                    let p = add(origin, scale(dir, t));
                    let cos_inc = if terrain.kind() == TerrainKind::Grass {
                        // The light meets blades of every orientation, not the canopy's
                        // envelope.
                        self.noise.uniform_in(0.3, 1.0)
                    } else {
                        -dot(surface_normal(&terrain, cache, reference, p[0], p[1]), dir)
                    };
                    let refl = if reference {
                        terrain.reflectivity(p[0], p[1])
                    } else {
                        terrain.reflectivity_cached(cache, p[0], p[1])
                    };
                    (
                        t,
                        camera::amplitude_model(t, cos_inc, refl, cfg.integration_time),
                    )
                }
                // Nothing within reach: background light only, a random phase.
                None => (
                    self.noise.uniform() * range_max,
                    self.noise.uniform() * NOISE_FLOOR_AMPLITUDE,
                ),
            };
            let saturated = amplitude >= AMPLITUDE_SATURATION;
            let sigma = camera::range_noise_sigma_m(amplitude, cfg.modulation, cfg.acquire_mode);
            let mut measured = true_range_m + sigma * self.noise.normal();
            if fix_pattern {
                measured += self.fixed_pattern_m[i];
            }
            // Phase wraps: a return from beyond the unambiguous range folds back close.
            let folded = measured.rem_euclid(range_max);
            let amp_word = amplitude.round().clamp(0.0, 65535.0) as u16;
            frame.amplitude[i] = amp_word;
            frame.confidence[i] = if saturated {
                0x0400
            } else {
                camera::confidence_from_amplitude(amplitude)
            };
            if amp_word < cfg.amplitude_threshold {
                set_pixel(frame, i, 0, *ray_c, range_max);
                continue;
            }
            let mut word =
                ((folded / range_max) * 65536.0).round().clamp(4.0, 65532.0) as u16 & !flags::MASK;
            if saturated {
                word |= flags::SATURATED;
            }
            set_pixel(frame, i, word, *ray_c, range_max);
        }
    }

    /// A street light in view: a disc of pixels with strong, random returns.
    fn inject_burst(&mut self, frame: &mut Frame) -> u32 {
        let radius = 1 + self.faults.below(self.config.faults.burst_radius_px);
        let cc = self.faults.below(COLS as u32) as i64;
        let cr = self.faults.below(ROWS as u32) as i64;
        let range_max = frame.unambiguous_range_m;
        let r = i64::from(radius);
        let mut count = 0;
        for row in (cr - r).max(0)..=(cr + r).min(ROWS as i64 - 1) {
            for col in (cc - r).max(0)..=(cc + r).min(COLS as i64 - 1) {
                if (row - cr).pow(2) + (col - cc).pow(2) > r * r {
                    continue;
                }
                let i = row as usize * COLS + col as usize;
                let range = self.faults.uniform_in(0.05, 1.0) * range_max;
                let mut word = ((range / range_max) * 65536.0).round().clamp(4.0, 65532.0) as u16
                    & !flags::MASK;
                if self.faults.chance(0.5) {
                    word |= flags::AMBIENT;
                }
                frame.amplitude[i] = self.faults.uniform_in(2_000.0, 20_000.0) as u16;
                frame.confidence[i] = (self.faults.uniform_in(0.3, 1.0) * 65535.0) as u16;
                set_pixel(frame, i, word, self.rays[i], range_max);
                count += 1;
            }
        }
        count
    }
}

impl Sr4000Sim {
    /// A corrupt transfer: a run of rows gets random distance words (zeros and flag
    /// bits included), amplitudes and confidences.
    fn inject_garbage(&mut self, frame: &mut Frame) -> u32 {
        let rows = 1 + self.faults.below(8) as usize;
        let first = self.faults.below((ROWS - rows + 1) as u32) as usize;
        let range_max = frame.unambiguous_range_m;
        for i in first * COLS..(first + rows) * COLS {
            let word = self.faults.below(65536) as u16;
            frame.amplitude[i] = self.faults.below(65536) as u16;
            frame.confidence[i] = self.faults.below(65536) as u16;
            set_pixel(frame, i, word, self.rays[i], range_max);
        }
        (rows * COLS) as u32
    }

    /// A faulty coordinate transform: 1–64 pixels get a NaN or ±inf coordinate. Each
    /// is made to pass the driver's earlier checks (a non-zero, unflagged word, full
    /// confidence), so the driver's non-finite count must equal the returned number.
    fn inject_nan(&mut self, frame: &mut Frame) -> u32 {
        let n = 1 + self.faults.below(64);
        let mut hit = 0;
        for _ in 0..n {
            let i = self.faults.below(PIXELS as u32) as usize;
            if frame.x_m[i].is_finite() && frame.y_m[i].is_finite() && frame.z_m[i].is_finite() {
                hit += 1;
            }
            let word = frame.distance[i];
            if word == 0 || word & flags::MASK != 0 {
                frame.distance[i] = 0x8000;
            }
            frame.confidence[i] = u16::MAX;
            let bad = [f32::NAN, f32::INFINITY, f32::NEG_INFINITY][self.faults.below(3) as usize];
            match self.faults.below(3) {
                0 => frame.x_m[i] = bad,
                1 => frame.y_m[i] = bad,
                _ => frame.z_m[i] = bad,
            }
        }
        hit
    }
}

/// Stores a distance word and its `SR_CoordTrfFlt` point (flag bits masked off).
fn set_pixel(frame: &mut Frame, i: usize, word: u16, ray_c: Vec3, range_max: f32) {
    frame.distance[i] = word;
    let r = f32::from(word & !flags::MASK) / 65536.0 * range_max;
    frame.x_m[i] = r * ray_c[0];
    frame.y_m[i] = r * ray_c[1];
    frame.z_m[i] = r * ray_c[2];
}

fn surface_normal(
    terrain: &Terrain,
    cache: &mut SurfaceCache,
    uncached: bool,
    x: f32,
    y: f32,
) -> Vec3 {
    let eps_m = 0.004;
    let mut h = |x, y| {
        if uncached {
            terrain.surface_height_m(x, y)
        } else {
            terrain.surface_bound_cache_m(cache, x, y)
        }
    };
    let dzdx = (h(x + eps_m, y) - h(x - eps_m, y)) / (2.0 * eps_m);
    let dzdy = (h(x, y + eps_m) - h(x, y - eps_m)) / (2.0 * eps_m);
    let n = [-dzdx, -dzdy, 1.0];
    let len = dot(n, n).sqrt();
    scale(n, 1.0 / len)
}

fn add(a: Vec3, b: Vec3) -> Vec3 {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}

fn scale(a: Vec3, s: f32) -> Vec3 {
    [a[0] * s, a[1] * s, a[2] * s]
}

fn dot(a: Vec3, b: Vec3) -> f32 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

fn matvec(m: &Mat3, v: Vec3) -> Vec3 {
    [dot(m[0], v), dot(m[1], v), dot(m[2], v)]
}

fn matmul(a: &Mat3, b: &Mat3) -> Mat3 {
    let mut r = [[0.0; 3]; 3];
    for (i, row) in r.iter_mut().enumerate() {
        for (j, v) in row.iter_mut().enumerate() {
            *v = a[i][0] * b[0][j] + a[i][1] * b[1][j] + a[i][2] * b[2][j];
        }
    }
    r
}

fn rot_z(a: f32) -> Mat3 {
    let (s, c) = a.sin_cos();
    [[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]]
}

fn rot_y(a: f32) -> Mat3 {
    let (s, c) = a.sin_cos();
    [[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]]
}

fn affine_row_major(r: &Mat3, t: Vec3) -> [f32; 16] {
    [
        r[0][0], r[0][1], r[0][2], t[0], //
        r[1][0], r[1][1], r[1][2], t[1], //
        r[2][0], r[2][1], r[2][2], t[2], //
        0.0, 0.0, 0.0, 1.0,
    ]
}
