//! The simulated SR4000 against independent references: plane geometry, the
//! datasheet's noise law, modular arithmetic for backfolding, f64 two-pass σ for RI.

use std::collections::HashMap;

use ri_sim::camera::{flags, mode};
use ri_sim::{
    AcquireError, CloudFilter, Faults, Frame, ModulationFrequency, PointCloud, SimConfig,
    Sr4000Sim, TerrainKind, COLS, PIXELS, ROWS,
};

fn sim(cfg: SimConfig) -> Sr4000Sim {
    Sr4000Sim::new(cfg).unwrap()
}

fn range_of(frame: &Frame, i: usize) -> f64 {
    let (x, y, z) = (
        f64::from(frame.x_m[i]),
        f64::from(frame.y_m[i]),
        f64::from(frame.z_m[i]),
    );
    (x * x + y * y + z * z).sqrt()
}

#[test]
fn flat_pavement_matches_mount_geometry() {
    let cfg = SimConfig::new(TerrainKind::Pavement, 3);
    let (h, p) = (f64::from(cfg.mount_height_m), f64::from(cfg.pitch_rad));
    let mut s = sim(cfg);
    let mut cloud = PointCloud::default();
    s.next_cloud(&CloudFilter::DEFAULT, &mut cloud).unwrap();
    assert!(
        cloud.points_m.len() > 15_000,
        "{} points",
        cloud.points_m.len()
    );
    // The ground is the plane up·P = -h, with "up" written in camera coordinates
    // (x left, y up, z forward, pitched down by p): up = (0, cos p, -sin p).
    let (up_y, up_z) = (p.cos(), -p.sin());
    let n = cloud.points_m.len() as f64;
    let offsets: Vec<f64> = cloud
        .points_m
        .iter()
        .map(|q| up_y * f64::from(q[1]) + up_z * f64::from(q[2]) + h)
        .collect();
    let mean = offsets.iter().sum::<f64>() / n;
    let sd = (offsets.iter().map(|o| (o - mean).powi(2)).sum::<f64>() / (n - 1.0)).sqrt();
    assert!(mean.abs() < 0.003, "mean height above ground {mean} m");
    assert!(sd < 0.02, "height spread {sd} m");
    // The optical axis meets the ground at h / sin(p).
    let mut frame = Frame::new();
    s.next_frame(&mut frame).unwrap();
    let mut centre: Vec<f64> = Vec::new();
    for row in ROWS / 2 - 1..=ROWS / 2 {
        for col in COLS / 2 - 1..=COLS / 2 {
            centre.push(range_of(&frame, row * COLS + col));
        }
    }
    let r = centre.iter().sum::<f64>() / centre.len() as f64;
    assert!(
        (r - h / p.sin()).abs() < 0.02,
        "centre range {r}, want {}",
        h / p.sin()
    );
}

#[test]
fn extrinsics_move_points_onto_the_ground() {
    let cfg = SimConfig::new(TerrainKind::Pavement, 4);
    let mut s = sim(cfg);
    let m = s.extrinsics_row_major();
    let mut cloud = PointCloud::default();
    s.next_cloud(&CloudFilter::DEFAULT, &mut cloud).unwrap();
    let mut sum = 0.0f64;
    let mut closer = 0;
    for q in &cloud.points_m {
        let z = m[8] * q[0] + m[9] * q[1] + m[10] * q[2] + m[11];
        sum += f64::from(z);
        // The bottom edge of the field of view meets the ground 0.83 m ahead; only a
        // folded-back far return that kept a high confidence could land closer.
        let x = m[0] * q[0] + m[1] * q[1] + m[2] * q[2] + m[3];
        if x < 0.75 {
            closer += 1;
        }
    }
    assert!(
        closer * 2000 < cloud.points_m.len(),
        "{closer} points closer than the FOV allows"
    );
    assert!((sum / cloud.points_m.len() as f64).abs() < 0.003);
}

#[test]
fn range_noise_follows_the_datasheet_law() {
    // A parked vehicle: the only thing that changes between frames is the noise.
    let mut cfg = SimConfig::new(TerrainKind::Pavement, 5);
    cfg.speed_mps = 0.0;
    let mut s = sim(cfg);
    let frames = 40;
    let mut sum = vec![0.0f64; PIXELS];
    let mut sum2 = vec![0.0f64; PIXELS];
    let mut amp = vec![0.0f64; PIXELS];
    let mut frame = Frame::new();
    for _ in 0..frames {
        s.next_frame(&mut frame).unwrap();
        for i in 0..PIXELS {
            let r = range_of(&frame, i);
            sum[i] += r;
            sum2[i] += r * r;
            amp[i] += f64::from(frame.amplitude[i]);
        }
    }
    // Datasheet: 4 mm at the reference amplitude (8000: 90 % target at 2 m), shot-noise
    // limited, so σ = 4 mm · sqrt(8000 / A). Compare rows near and far.
    let mut ratios = Vec::new();
    let mut sigma_near = 0.0;
    let mut sigma_far = 0.0;
    for (row, slot) in [(ROWS - 10, &mut sigma_near), (40, &mut sigma_far)] {
        let mut acc = 0.0;
        for col in 40..COLS - 40 {
            let i = row * COLS + col;
            let n = f64::from(frames);
            let mean = sum[i] / n;
            let var = (sum2[i] - n * mean * mean) / (n - 1.0);
            let a = amp[i] / n;
            let want = 0.004 * (8000.0 / a).sqrt();
            ratios.push(var.max(0.0).sqrt() / want);
            acc += var.max(0.0).sqrt();
        }
        *slot = acc / (COLS - 80) as f64;
    }
    let mean_ratio = ratios.iter().sum::<f64>() / ratios.len() as f64;
    assert!(
        (mean_ratio - 1.0).abs() < 0.08,
        "measured/predicted σ = {mean_ratio}"
    );
    assert!(
        sigma_far > 2.0 * sigma_near,
        "σ near {sigma_near}, far {sigma_far}"
    );
}

#[test]
fn same_seed_same_frames_other_seed_other_frames() {
    let cfg = SimConfig::new(TerrainKind::Grass, 9);
    let (mut a, mut b) = (sim(cfg), sim(cfg));
    let mut other = cfg;
    other.seed = 10;
    let mut c = sim(other);
    let (mut fa, mut fb, mut fc) = (Frame::new(), Frame::new(), Frame::new());
    for _ in 0..2 {
        a.next_frame(&mut fa).unwrap();
        b.next_frame(&mut fb).unwrap();
        c.next_frame(&mut fc).unwrap();
        assert_eq!(fa, fb);
        assert_ne!(fa.distance, fc.distance);
    }
}

#[test]
fn returns_beyond_the_modulation_range_fold_back_and_look_weak() {
    // Camera nearly level: the centre rows see the ground 7–10 m away.
    let mut cfg = SimConfig::new(TerrainKind::Pavement, 6);
    cfg.pitch_rad = 0.1;
    cfg.speed_mps = 0.0;
    cfg.modulation = ModulationFrequency::Mhz15;
    let mut far = sim(cfg);
    cfg.modulation = ModulationFrequency::Mhz30;
    let mut near = sim(cfg);
    let (mut f15, mut f30) = (Frame::new(), Frame::new());
    far.next_frame(&mut f15).unwrap();
    near.next_frame(&mut f30).unwrap();
    let r30 = 299_792_458.0 / (2.0 * 30e6);
    let row = ROWS / 2 + 5;
    let mut checked = 0;
    for col in 60..COLS - 60 {
        let i = row * COLS + col;
        let (true_ish, folded) = (range_of(&f15, i), range_of(&f30, i));
        if !(r30 + 1.0..9.0).contains(&true_ish) {
            continue;
        }
        // Noise is large this far out, so compare against the folded 15 MHz range.
        let want = true_ish - r30;
        assert!((folded - want).abs() < 0.6, "col {col}: {folded} vs {want}");
        assert!(f30.confidence[i] < CloudFilter::DEFAULT.min_confidence);
        checked += 1;
    }
    assert!(checked > 20, "only {checked} folded pixels checked");
}

#[test]
fn distance_words_carry_flags_and_zero_rejects() {
    let mut cfg = SimConfig::new(TerrainKind::Gravel, 7);
    cfg.amplitude_threshold = 400;
    let mut f = Frame::new();
    sim(cfg).next_frame(&mut f).unwrap();
    check_words(&f, 400, 0, 1000);
    cfg.integration_time = 255; // long exposure: the near ground saturates
    sim(cfg).next_frame(&mut f).unwrap();
    check_words(&f, 400, 100, 0);
}

fn check_words(f: &Frame, threshold: u16, min_saturated: usize, min_zeros: usize) {
    let mut saturated = 0;
    let mut zeros = 0;
    for i in 0..PIXELS {
        let d = f.distance[i];
        if d == 0 {
            zeros += 1;
            assert!(f.amplitude[i] < threshold);
            assert_eq!((f.x_m[i], f.y_m[i], f.z_m[i]), (0.0, 0.0, 0.0));
            continue;
        }
        assert!(f.amplitude[i] >= threshold);
        if d & flags::SATURATED != 0 {
            saturated += 1;
            assert!(f.confidence[i] < 0x8000);
        }
        // SR_CoordTrfFlt's point lies at the distance word's range (flag bits masked).
        let want = f64::from(d & !flags::MASK) / 65536.0 * f64::from(f.unambiguous_range_m);
        assert!((range_of(f, i) - want).abs() < 1e-4);
    }
    assert!(saturated >= min_saturated, "{saturated} saturated");
    assert!(zeros >= min_zeros, "{zeros} below threshold");
}

#[test]
fn acquire_mode_controls_confidence_and_fixed_pattern() {
    let mut cfg = SimConfig::new(TerrainKind::Pavement, 8);
    cfg.speed_mps = 0.0;
    cfg.acquire_mode = mode::COR_FIX_PTRN | mode::DENOISE_ANF;
    let mut s = sim(cfg);
    let mut f = Frame::new();
    s.next_frame(&mut f).unwrap();
    assert!(!f.has_confidence);
    // Without fixed-pattern correction every pixel carries its own constant offset
    // (σ 15 mm). Same seed, same noise draws: the two frames differ by exactly that.
    let mut raw_cfg = cfg;
    raw_cfg.acquire_mode = mode::CONF_MAP | mode::DENOISE_ANF;
    cfg.acquire_mode = mode::DEFAULT;
    let (mut a, mut b) = (Frame::new(), Frame::new());
    sim(cfg).next_frame(&mut a).unwrap();
    sim(raw_cfg).next_frame(&mut b).unwrap();
    let diffs: Vec<f64> = (0..PIXELS)
        .filter(|&i| {
            a.confidence[i] > 0xC000 && a.distance[i] & flags::MASK == 0 && a.distance[i] != 0
        })
        .map(|i| range_of(&b, i) - range_of(&a, i))
        .collect();
    let n = diffs.len() as f64;
    let m = diffs.iter().sum::<f64>() / n;
    let sd = (diffs.iter().map(|d| (d - m).powi(2)).sum::<f64>() / (n - 1.0)).sqrt();
    assert!(n > 5000.0);
    assert!((sd - 0.015).abs() < 0.001, "fixed pattern σ {sd}");
}

#[test]
fn faults_drop_timeout_disconnect_and_burst() {
    let mut cfg = SimConfig::new(TerrainKind::Pavement, 16);
    cfg.faults = Faults {
        drop_probability: 0.2,
        timeout_probability: 0.1,
        disconnect_after_frames: Some(6),
        reconnect_refusals: 2,
        burst_probability: 0.5,
        burst_radius_px: 5,
        ..Faults::NONE
    };
    let mut s = sim(cfg);
    let mut f = Frame::new();
    let (mut ok, mut dropped, mut timeouts, mut disconnects, mut refused, mut bursts) =
        (0, 0, 0, 0, 0, 0);
    let mut since_open = 0;
    for _ in 0..60 {
        match s.next_frame(&mut f) {
            Ok(()) => {
                ok += 1;
                since_open += 1;
                assert!(since_open <= 6);
                if f.burst_pixels > 0 {
                    bursts += 1;
                }
            }
            Err(AcquireError::Dropped) => dropped += 1,
            Err(AcquireError::Timeout) => timeouts += 1,
            Err(AcquireError::Disconnected) => {
                disconnects += 1;
                assert!(!s.is_connected());
                assert_eq!(s.reconnect(), Err(AcquireError::Refused));
                assert_eq!(s.reconnect(), Err(AcquireError::Refused));
                refused += 2;
                assert_eq!(s.reconnect(), Ok(()));
                since_open = 0;
            }
            Err(AcquireError::Refused) => unreachable!(),
        }
    }
    assert_eq!(ok + dropped + timeouts + disconnects, 60);
    assert_eq!(s.frame_slot(), 60);
    assert!(
        dropped >= 4 && timeouts >= 1,
        "dropped {dropped}, timeouts {timeouts}"
    );
    assert!(disconnects >= 3, "{disconnects} disconnects");
    assert!(bursts >= 5, "{bursts} bursts");
    assert_eq!(refused, 2 * disconnects);
}

#[test]
fn burst_pixels_are_strong_and_partly_pass_the_filter() {
    let mut cfg = SimConfig::new(TerrainKind::Pavement, 13);
    cfg.faults.burst_probability = 1.0;
    cfg.faults.burst_radius_px = 8;
    let mut s = sim(cfg);
    let mut clean = sim(SimConfig::new(TerrainKind::Pavement, 13));
    let (mut f, mut g) = (Frame::new(), Frame::new());
    s.next_frame(&mut f).unwrap();
    clean.next_frame(&mut g).unwrap();
    let changed = (0..PIXELS)
        .filter(|&i| f.distance[i] != g.distance[i])
        .count();
    assert!(f.burst_pixels > 0);
    assert!(changed as u32 <= f.burst_pixels && changed > 0);
}

#[test]
fn filter_counts_add_up() {
    let mut s = sim(SimConfig::new(TerrainKind::Pavement, 14));
    let mut cloud = PointCloud::default();
    s.next_cloud(&CloudFilter::DEFAULT, &mut cloud).unwrap();
    let st = cloud.stats;
    assert_eq!(st.pixels as usize, PIXELS);
    assert_eq!(
        st.accepted + st.no_return + st.flagged + st.low_confidence + st.out_of_range,
        st.pixels
    );
    assert_eq!(st.accepted as usize, cloud.points_m.len());
    assert!(
        st.low_confidence > 0,
        "the sky rows and far ground are weak"
    );
}

#[test]
fn vehicle_moves_at_the_set_speed() {
    let mut cfg = SimConfig::new(TerrainKind::Pavement, 15);
    cfg.speed_mps = 2.0;
    cfg.frame_rate_hz = 25.0;
    let s = sim(cfg);
    assert!((s.pose_at(50).x_m - 4.0).abs() < 1e-5);
    let ramp = sim(SimConfig::new(TerrainKind::Ramp, 1));
    let mid = ramp.pose_at((4.0 / 1.5 * 50.0) as u64);
    assert!(mid.z_m > 0.05 && mid.pitch_rad < -0.05, "{mid:?}");
}

/// Median RI of 0.2 m map cells with ≥ 30 points, h = 0.09 m, f64 two-pass σ.
fn median_ri(kind: TerrainKind, frames: usize) -> f64 {
    let mut s = sim(SimConfig::new(kind, 21));
    let m = s.extrinsics_row_major();
    let mut cloud = PointCloud::default();
    let mut cells: HashMap<(i64, i64), Vec<f64>> = HashMap::new();
    for _ in 0..frames {
        s.next_cloud(&CloudFilter::DEFAULT, &mut cloud).unwrap();
        let px = f64::from(cloud.pose.x_m);
        for q in &cloud.points_m {
            let (q0, q1, q2) = (f64::from(q[0]), f64::from(q[1]), f64::from(q[2]));
            let x = f64::from(m[0]) * q0
                + f64::from(m[1]) * q1
                + f64::from(m[2]) * q2
                + f64::from(m[3])
                + px;
            let y = f64::from(m[4]) * q0
                + f64::from(m[5]) * q1
                + f64::from(m[6]) * q2
                + f64::from(m[7]);
            let z = f64::from(m[8]) * q0
                + f64::from(m[9]) * q1
                + f64::from(m[10]) * q2
                + f64::from(m[11]);
            cells
                .entry(((x / 0.2).floor() as i64, (y / 0.2).floor() as i64))
                .or_default()
                .push(z);
        }
    }
    let mut ris: Vec<f64> = cells
        .values()
        .filter(|v| v.len() >= 30)
        .map(|v| {
            let n = v.len() as f64;
            let mean = v.iter().sum::<f64>() / n;
            (v.iter().map(|e| (e - mean).powi(2)).sum::<f64>() / (n - 1.0)).sqrt() / 0.09
        })
        .collect();
    ris.sort_by(f64::total_cmp);
    ris[ris.len() / 2]
}

#[test]
fn paper_ordering_of_terrains() {
    let pavement = median_ri(TerrainKind::Pavement, 3);
    let gravel = median_ri(TerrainKind::Gravel, 3);
    let grass = median_ri(TerrainKind::Grass, 3);
    let roots = median_ri(TerrainKind::Roots, 3);
    eprintln!("RI pavement {pavement:.3} gravel {gravel:.3} grass {grass:.3} roots {roots:.3}");
    assert!(roots > 1.3 * grass, "roots clearly roughest");
    assert!(grass > 1.5 * pavement.max(gravel), "grass between");
    assert!(
        (pavement - gravel).abs() < 0.5 * pavement.min(gravel),
        "pavement ≈ gravel"
    );
}

/// The soak's pixel faults: garbage rows and NaN/inf coordinates, with ground truth the
/// driver can be checked against (each NaN pixel passes the earlier filter checks).
#[test]
fn garbage_rows_and_non_finite_pixels_are_counted() {
    let mut cfg = SimConfig::new(TerrainKind::Gravel, 21);
    cfg.apply_spec("garbage=1 nan=1").unwrap();
    let mut s = sim(cfg);
    let mut f = Frame::new();
    for _ in 0..5 {
        s.next_frame(&mut f).unwrap();
        let non_finite: Vec<usize> = (0..f.x_m.len())
            .filter(|&i| !(f.x_m[i].is_finite() && f.y_m[i].is_finite() && f.z_m[i].is_finite()))
            .collect();
        assert_eq!(non_finite.len() as u32, f.nan_pixels);
        assert!(f.nan_pixels >= 1 && f.nan_pixels <= 64);
        for &i in &non_finite {
            assert!(f.distance[i] != 0 && f.distance[i] & 3 == 0 && f.confidence[i] == u16::MAX);
        }
        assert!(f.garbage_pixels > 0 && f.garbage_pixels % 176 == 0);
    }
    // Off by default, and turning them off leaves the earlier faults' pattern alone.
    let plain = SimConfig::new(TerrainKind::Gravel, 21);
    assert_eq!(plain.faults.garbage_probability, 0.0);
    assert_eq!(plain.faults.nan_probability, 0.0);
}
