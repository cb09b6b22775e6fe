//! `ri paper`: every result of the paper, computed with the project's own code (ri-core
//! for the RI, ri-sim for the SR4000 drives, ri-io for the pictures) and printed beside
//! the paper's value with a verdict. Seeded, so every number but the timings repeats.
//!
//! What is compared, and how each verdict is decided, is written down in
//! docs/paper.md; the thresholds below are the paper's statements turned into numbers.

use crate::cellsize::{effective_range_m, Forward};
use crate::drive::{simulate_config, Drive, MountArgs};
use crate::error::CliError;
use crate::gridding::config;
use crate::output::{ensure_dir, write_all_atomic};
use clap::Args;
use ri_core::{CellState, Config, GridView, Pose, Welford};
use ri_io::{CellKind, MapLayers, PngOptions};
use ri_sim::rng::SimRng;
use ri_sim::{Terrain, TerrainKind};
use std::fmt::Write as _;
use std::path::PathBuf;
use std::time::{Duration, Instant};

/// `ri paper` options.
#[derive(Debug, Clone, Args)]
pub struct PaperArgs {
    /// Folder for the report (report.md, results.json) and the figures (created if
    /// missing).
    #[arg(long, default_value = "ri-paper", value_name = "DIR")]
    pub out: PathBuf,
    /// Seed of every terrain, sensor noise and random draw.
    #[arg(long, default_value_t = 7)]
    pub seed: u64,
    /// Simulated frames per drive (5 per second of driving at 1.5 m/s). Fewer run
    /// faster and are noisier.
    #[arg(long, default_value_t = 15, value_name = "N")]
    pub frames: u32,
}

/// The paper's reference setting.
const CLEARANCE_M: f64 = 0.09;
const MIN_POINTS: u32 = 30;
const SPEED_MPS: f64 = 1.5;
/// Frames kept per second of driving: distinct views (at 50 fps consecutive frames
/// overlap by 97 %).
const FPS: f64 = 5.0;
/// The SR4000's frame period at its 50 fps, the budget one frame's RI must fit in.
const CAMERA_FRAME_PERIOD_S: f64 = 1.0 / 50.0;
/// The grid-size study's cell sizes and the paper's effective range for each (m).
const GRID_SIZES: [(f64, f64, f64); 5] = [
    (0.05, 1.0, 1.5),
    (0.1, 1.5, 2.0),
    (0.2, 2.5, 3.0),
    // "about 4.5 m" and "about 5 m": ± a quarter metre, i.e. half a 0.5 m cell.
    (0.5, 4.25, 4.75),
    (1.0, 4.75, 5.0),
];
/// A cell the paper would call rough: a trunk's side in it.
const ROUGH_RI: f64 = 0.3;
/// The ego grid of the single-frame study (as `ri cellsize --sim`).
const EGO_LENGTH_M: f64 = 6.0;
const EGO_HALF_WIDTH_M: f64 = 3.0;
/// World map half-width across the drive (the field of view spans ±2 m at 5 m).
const MAP_HALF_WIDTH_M: f64 = 2.2;
/// Where the world maps begin along the drive: the vehicle starts at x = 0, and for
/// its first metre and a half ahead the camera's narrow near field (±0.4 m at 1 m)
/// sees only the path, never what is beside it.
const MAP_START_X_M: f64 = 1.5;
/// The most cells (RI ≥ 0.5) one street-light burst may leave side by side and still
/// count as isolated: a 2 × 2 block of 0.2 m cells.
const MAX_BURST_GROUP: usize = 4;
/// Street lights: the share of frames with a burst of spurious pixels, and the largest
/// burst's radius in pixels (a lamp some metres away covers a few of the SR4000's
/// 4 mrad pixels; ri-sim's default of 6 px is a lamp close by).
const BURST_PROBABILITY: f32 = 0.3;
const BURST_RADIUS_PX: u32 = 3;

/// Cell size, the paper's band (lo, hi), our range and the vehicle mount's (m).
type RangeRow = (f64, f64, f64, Option<f64>, Option<f64>);

/// One compared result.
struct Verdict {
    result: String,
    paper: String,
    ours: String,
    /// `None`: not judged (timings of a debug build).
    pass: Option<bool>,
}

impl Verdict {
    fn mark(&self) -> &'static str {
        match self.pass {
            Some(true) => "agrees",
            Some(false) => "DIFFERS",
            None => "not judged",
        }
    }
}

/// The worked example: a sigmoid step of 0.15 m, 200 random points, h = 0.1 m.
struct Worked {
    mean_m: f64,
    ri: f64,
    reference_mean_m: f64,
    reference_ri: f64,
    /// RI over 1000 further draws: 2.5 % and 97.5 % quantiles.
    spread: (f64, f64),
    /// The same for the mean elevation.
    mean_spread_m: (f64, f64),
}

fn worked_example(seed: u64) -> Result<Worked, CliError> {
    let cfg = config(2.0, 0.1, MIN_POINTS)?;
    let draw = |stream: u64| -> Vec<f32> {
        let mut rng = SimRng::new(seed, 100 + stream);
        (0..200)
            .flat_map(|_| {
                let x = 2.0 * rng.uniform() - 1.0;
                let y = 2.0 * rng.uniform() - 1.0;
                [x, y, (0.15 / (1.0 + (-8.5 * f64::from(x)).exp())) as f32]
            })
            .collect()
    };
    let ri_core = |xyz: &[f32]| -> Result<(f64, f64), CliError> {
        let mut cells = [Welford::EMPTY; 1];
        let mut grid = GridView::with_storage(&mut cells[..], 1, 1, cfg, [-1.0, -1.0])
            .map_err(|e| CliError::Usage(format!("grid: {e}")))?;
        grid.ingest_xyz(xyz)
            .map_err(|e| CliError::Sim(format!("ingest: {e}")))?;
        match grid.cell(0, 0) {
            Some(CellState::Valid { ri, mean_m, .. }) => Ok((f64::from(mean_m), f64::from(ri))),
            other => Err(CliError::Sim(format!("worked example: cell is {other:?}"))),
        }
    };
    let xyz = draw(0);
    let (mean_m, ri) = ri_core(&xyz)?;
    // The independent reference: f64 two-pass over the same points.
    let z: Vec<f64> = xyz.chunks_exact(3).map(|p| f64::from(p[2])).collect();
    let n = z.len() as f64;
    let m = z.iter().sum::<f64>() / n;
    let var = z.iter().map(|v| (v - m) * (v - m)).sum::<f64>() / (n - 1.0);
    let (mut ris, mut means) = (Vec::with_capacity(1000), Vec::with_capacity(1000));
    for k in 1..=1000 {
        let (m, r) = ri_core(&draw(k))?;
        ris.push(r);
        means.push(m);
    }
    ris.sort_by(f64::total_cmp);
    means.sort_by(f64::total_cmp);
    Ok(Worked {
        mean_m,
        ri,
        reference_mean_m: m,
        reference_ri: var.sqrt() / 0.1,
        spread: (ris[25], ris[974]),
        mean_spread_m: (means[25], means[974]),
    })
}

/// An empty grid over `cols` × `rows` cells from `origin`, filled by `fill`.
fn with_grid<T>(
    cfg: Config,
    cols: u32,
    rows: u32,
    origin: [f32; 2],
    fill: impl FnOnce(&mut GridView<'_, Welford>) -> Result<T, CliError>,
) -> Result<T, CliError> {
    let mut cells = vec![Welford::EMPTY; cols as usize * rows as usize];
    let mut grid = GridView::with_storage(&mut cells[..], cols, rows, cfg, origin)
        .map_err(|e| CliError::Usage(format!("grid: {e}")))?;
    fill(&mut grid)
}

/// The world-fixed map of a whole drive (what a vehicle builds), and the time spent
/// in ri-core per frame.
fn world_map(drive: &Drive, cell_m: f64) -> Result<(MapLayers, Duration), CliError> {
    let cfg = config(cell_m, CLEARANCE_M, MIN_POINTS)?;
    let length_m = drive.speed_mps * drive.drive_s + drive.max_range_m - MAP_START_X_M;
    let cols = (length_m / cell_m).ceil() as u32;
    // An even number of rows: the path (y = 0) runs along a row boundary at every cell
    // size, so no row holds the path alone.
    let rows = 2 * (MAP_HALF_WIDTH_M / cell_m).ceil() as u32;
    let origin = [
        MAP_START_X_M as f32,
        -(f64::from(rows) * cell_m / 2.0) as f32,
    ];
    with_grid(cfg, cols, rows, origin, |grid| {
        grid.set_extrinsics(drive.extrinsics);
        let started = Instant::now();
        for f in &drive.frames {
            grid.set_pose(f.pose);
            grid.ingest_xyz(&f.xyz_m)
                .map_err(|e| CliError::Sim(format!("ingest: {e}")))?;
        }
        let per_frame = started.elapsed() / drive.frames.len().max(1) as u32;
        grid.set_pose(Pose::IDENTITY);
        Ok((MapLayers::from_grid(grid, [0.0; 3]), per_frame))
    })
}

/// Median over the frames of the single-frame effective range (`ri cellsize --sim`'s
/// definition), and the last frame's ego map.
fn frame_range(drive: &Drive, cell_m: f64) -> Result<(Option<f64>, MapLayers), CliError> {
    let cfg = config(cell_m, CLEARANCE_M, MIN_POINTS)?;
    let cols = (EGO_LENGTH_M / cell_m).ceil() as u32;
    let rows = (2.0 * EGO_HALF_WIDTH_M / cell_m).ceil() as u32;
    let origin = [0.0, -(f64::from(rows) * cell_m / 2.0) as f32];
    with_grid(cfg, cols, rows, origin, |grid| {
        grid.set_extrinsics(drive.extrinsics);
        let mut ranges = Vec::new();
        let mut last = None;
        for f in &drive.frames {
            grid.clear();
            grid.ingest_xyz(&f.xyz_m)
                .map_err(|e| CliError::Sim(format!("ingest: {e}")))?;
            let map = MapLayers::from_grid(grid, [0.0; 3]);
            ranges.push(effective_range_m(&map, Forward::PosX, [0.0, 0.0]).unwrap_or(0.0));
            last = Some(map);
        }
        ranges.sort_by(f64::total_cmp);
        let median = ranges.get(ranges.len() / 2).copied().filter(|r| *r > 0.0);
        let map =
            last.ok_or_else(|| CliError::Sim("the simulated camera delivered no frame".into()))?;
        Ok((median, map))
    })
}

/// Valid cells' RI, sorted.
fn valid_ri(map: &MapLayers) -> Vec<f64> {
    let mut v: Vec<f64> = map
        .cells
        .iter()
        .filter(|c| c.kind == CellKind::Valid)
        .map(|c| c.ri)
        .collect();
    v.sort_by(f64::total_cmp);
    v
}

fn quantile(sorted: &[f64], q: f64) -> Option<f64> {
    if sorted.is_empty() {
        return None;
    }
    let k = ((q * sorted.len() as f64).ceil() as usize).clamp(1, sorted.len());
    Some(sorted[k - 1])
}

/// 8-connected components of the cells for which `keep` holds: a label per cell
/// (`usize::MAX` for the others) and the number of components.
fn components(map: &MapLayers, keep: impl Fn(u32, u32) -> bool) -> (Vec<usize>, usize) {
    let (cols, rows) = (map.cols, map.rows);
    let mut label = vec![usize::MAX; cols as usize * rows as usize];
    let mut n = 0;
    for start in 0..label.len() {
        let (c0, r0) = (
            (start % cols as usize) as u32,
            (start / cols as usize) as u32,
        );
        if label[start] != usize::MAX || !keep(c0, r0) {
            continue;
        }
        let mut stack = vec![(c0, r0)];
        label[start] = n;
        while let Some((c, r)) = stack.pop() {
            for dr in -1i64..=1 {
                for dc in -1i64..=1 {
                    let (cc, rr) = (i64::from(c) + dc, i64::from(r) + dr);
                    if cc < 0 || rr < 0 || cc >= i64::from(cols) || rr >= i64::from(rows) {
                        continue;
                    }
                    let (cc, rr) = (cc as u32, rr as u32);
                    let k = rr as usize * cols as usize + cc as usize;
                    if label[k] == usize::MAX && keep(cc, rr) {
                        label[k] = n;
                        stack.push((cc, rr));
                    }
                }
            }
        }
        n += 1;
    }
    (label, n)
}

fn is_rough(map: &MapLayers, col: u32, row: u32) -> bool {
    map.cell(col, row)
        .is_some_and(|c| c.kind == CellKind::Valid && c.ri >= ROUGH_RI)
}

/// How the trunks appear at one cell size.
struct Appearance {
    cell_m: f64,
    /// Trunks (ground truth) with a rough valid cell within reach.
    trunks_seen: usize,
    /// Rough areas (8-connected rough valid cells) holding at least one seen trunk.
    areas: usize,
    /// Seen trunks that share their area with another trunk.
    lumped: usize,
    /// Seen trunks in the largest area.
    largest: usize,
    /// Lowest RI of a valid cell.
    min_ri: Option<f64>,
    valid_cells: usize,
    /// Valid cells with RI below 0.2.
    below_0_2: usize,
}

impl Appearance {
    fn lumped_share(&self) -> f64 {
        if self.trunks_seen == 0 {
            0.0
        } else {
            self.lumped as f64 / self.trunks_seen as f64
        }
    }
}

fn appearance(map: &MapLayers, terrain: &Terrain) -> Appearance {
    let s = map.cell_size_m;
    let (x0, y0) = (map.corner_m[0], map.corner_m[1]);
    let trunks = terrain.trunks_in(
        (x0 as f32, (x0 + f64::from(map.cols) * s) as f32),
        (y0 as f32, (y0 + f64::from(map.rows) * s) as f32),
    );
    let (label, _) = components(map, |c, r| is_rough(map, c, r));
    // Each trunk goes to the area of the nearest rough cell whose centre lies within
    // the trunk's radius plus one cell: the cells its sides fall in.
    let mut area_of_trunk = Vec::new();
    for &[tx, ty, tr] in &trunks {
        let reach = f64::from(tr) + s;
        let (tx, ty) = (f64::from(tx), f64::from(ty));
        let c_lo = ((tx - reach - x0) / s).floor().max(0.0) as u32;
        let c_hi = (((tx + reach - x0) / s).ceil() as u32).min(map.cols);
        let r_lo = ((ty - reach - y0) / s).floor().max(0.0) as u32;
        let r_hi = (((ty + reach - y0) / s).ceil() as u32).min(map.rows);
        let mut best: Option<(f64, usize)> = None;
        for r in r_lo..r_hi {
            for c in c_lo..c_hi {
                let l = label[r as usize * map.cols as usize + c as usize];
                if l == usize::MAX {
                    continue;
                }
                let [cx, cy] = map.cell_center_m(c, r);
                let d = ((cx - tx).powi(2) + (cy - ty).powi(2)).sqrt();
                if d <= reach && best.is_none_or(|(bd, _)| d < bd) {
                    best = Some((d, l));
                }
            }
        }
        if let Some((_, l)) = best {
            area_of_trunk.push(l);
        }
    }
    let mut per_area = std::collections::BTreeMap::<usize, usize>::new();
    for &l in &area_of_trunk {
        *per_area.entry(l).or_default() += 1;
    }
    let ri = valid_ri(map);
    Appearance {
        cell_m: s,
        trunks_seen: area_of_trunk.len(),
        areas: per_area.len(),
        lumped: per_area.values().filter(|&&n| n > 1).sum(),
        largest: per_area.values().copied().max().unwrap_or(0),
        min_ri: ri.first().copied(),
        valid_cells: ri.len(),
        below_0_2: ri.iter().filter(|&&r| r < 0.2).count(),
    }
}

/// One terrain's drive at the reference setting.
struct TerrainRun {
    terrain: TerrainKind,
    map: MapLayers,
    median: Option<f64>,
    p95: Option<f64>,
    max: Option<f64>,
    per_frame: Duration,
    points_per_frame: f64,
}

fn terrain_run(drive: &Drive, terrain: TerrainKind) -> Result<TerrainRun, CliError> {
    let (map, per_frame) = world_map(drive, 0.2)?;
    let ri = valid_ri(&map);
    let points: usize = drive.frames.iter().map(|f| f.xyz_m.len() / 3).sum();
    Ok(TerrainRun {
        terrain,
        median: quantile(&ri, 0.5),
        p95: quantile(&ri, 0.95),
        max: ri.last().copied(),
        map,
        per_frame,
        points_per_frame: points as f64 / drive.frames.len().max(1) as f64,
    })
}

/// Cells with RI ≥ 0.5 (what a burst of spurious pixels leaves in a map): how many,
/// in how many 8-connected groups, and the largest group's size.
fn spikes(map: &MapLayers) -> (usize, usize, usize) {
    let high = |c: u32, r: u32| {
        map.cell(c, r)
            .is_some_and(|c| c.kind == CellKind::Valid && c.ri >= 0.5)
    };
    let (label, groups) = components(map, high);
    let mut size = vec![0usize; groups];
    for &l in &label {
        if l != usize::MAX {
            size[l] += 1;
        }
    }
    (
        size.iter().sum(),
        groups,
        size.iter().copied().max().unwrap_or(0),
    )
}

fn join<T>(h: std::thread::ScopedJoinHandle<'_, Result<T, CliError>>) -> Result<T, CliError> {
    h.join()
        .unwrap_or_else(|_| Err(CliError::Sim("simulation thread panicked".into())))
}

fn drive(terrain: TerrainKind, seed: u64, frames: u32, bursts: bool) -> Result<Drive, CliError> {
    let mut cfg = MountArgs::PAPER.config(terrain, seed)?;
    cfg.speed_mps = SPEED_MPS as f32;
    cfg.frame_rate_hz = FPS as f32;
    if bursts {
        cfg.faults.burst_probability = BURST_PROBABILITY;
        cfg.faults.burst_radius_px = BURST_RADIUS_PX;
    }
    simulate_config(cfg, f64::from(frames) / FPS)
}

/// The paper's words for the effective range of a cell size.
fn paper_range(cell_m: f64) -> &'static str {
    match cell_m {
        c if c < 0.07 => "1–1.5 m",
        c if c < 0.15 => "1.5–2 m",
        c if c < 0.3 => "2.5–3 m",
        c if c < 0.7 => "about 4.5 m",
        _ => "about 5 m",
    }
}

fn f2(v: Option<f64>) -> String {
    v.map_or_else(|| "–".to_owned(), |v| format!("{v:.2}"))
}

fn f3(v: Option<f64>) -> String {
    v.map_or_else(|| "–".to_owned(), |v| format!("{v:.3}"))
}

fn png_err(out: &std::path::Path) -> impl Fn(ri_io::WriteError) -> CliError + '_ {
    move |e| CliError::Write {
        path: out.to_path_buf(),
        detail: e.to_string(),
    }
}

/// Runs `ri paper`.
pub fn run(args: &PaperArgs) -> Result<(), CliError> {
    if !(4..=200).contains(&args.frames) {
        return Err(CliError::Usage("--frames must be in 4..=200".into()));
    }
    ensure_dir(&args.out)?;
    let started = Instant::now();
    let seed = args.seed;
    let n = args.frames;

    // Independent drives on two threads (the machine the paper's results are checked
    // on has few cores; simulating the camera dominates).
    let terrains = [
        TerrainKind::Pavement,
        TerrainKind::Gravel,
        TerrainKind::Grass,
        TerrainKind::Roots,
    ];
    let (trees, drives, burst, vehicle) = std::thread::scope(|s| {
        let trees = s.spawn(move || drive(TerrainKind::Trees, seed, n, false));
        let vehicle = s.spawn(move || {
            let mut cfg = MountArgs::default().config(TerrainKind::Trees, seed)?;
            cfg.speed_mps = SPEED_MPS as f32;
            cfg.frame_rate_hz = FPS as f32;
            simulate_config(cfg, f64::from(n.min(10)) / FPS)
        });
        let burst = s.spawn(move || drive(TerrainKind::Gravel, seed, n, true));
        let drives: Vec<_> = terrains
            .iter()
            .map(|&t| s.spawn(move || drive(t, seed, n, false)))
            .collect();
        let drives: Result<Vec<Drive>, CliError> = drives.into_iter().map(join).collect();
        (join(trees), drives, join(burst), join(vehicle))
    });
    let (trees, drives, burst, vehicle) = (trees?, drives?, burst?, vehicle?);
    // The RI work, timed here on one thread once the simulations are done, so that the
    // timing is not shared with the camera's.
    let runs = terrains
        .iter()
        .zip(&drives)
        .map(|(&t, d)| terrain_run(d, t))
        .collect::<Result<Vec<_>, _>>()?;
    let worked = worked_example(seed)?;

    let mut verdicts = Vec::new();
    // 1. The worked example.
    verdicts.push(Verdict {
        result: "worked example: mean elevation".into(),
        paper: "0.079 m".into(),
        ours: format!(
            "{:.4} m (f64 two-pass {:.4} m; exact 0.075 m; 95 % of 1000 further draws {:.4}–{:.4} m)",
            worked.mean_m, worked.reference_mean_m, worked.mean_spread_m.0, worked.mean_spread_m.1
        ),
        // 200 random points: the sample mean scatters by ±0.009 m (2σ) about the exact
        // 0.075 m. The paper's 0.079 m is one such draw; ours agrees if the paper's
        // value lies within the spread of ours and ri-core matches the f64 reference.
        pass: Some(
            (worked.mean_spread_m.0..=worked.mean_spread_m.1).contains(&0.079)
                && (worked.mean_m - worked.reference_mean_m).abs() < 1e-5,
        ),
    });
    verdicts.push(Verdict {
        result: "worked example: RI (h = 0.1 m, 200 points)".into(),
        paper: "0.66".into(),
        ours: format!(
            "{:.3} (f64 two-pass {:.3}; 95 % of 1000 further draws {:.3}–{:.3})",
            worked.ri, worked.reference_ri, worked.spread.0, worked.spread.1
        ),
        pass: Some(
            (0.62..=0.70).contains(&worked.ri) && (worked.ri - worked.reference_ri).abs() < 1e-4,
        ),
    });

    // 2. The grid-size study: single-frame ranges, then the trees' appearance.
    let terrain_trees = Terrain::new(TerrainKind::Trees, seed);
    let mut ranges = Vec::new();
    let mut frame_maps = Vec::new();
    let mut looks = Vec::new();
    let mut world_maps = Vec::new();
    for &(cell, lo, hi) in &GRID_SIZES {
        let (range, frame_map) = frame_range(&trees, cell)?;
        let (vehicle_range, _) = frame_range(&vehicle, cell)?;
        let (map, _) = world_map(&trees, cell)?;
        looks.push(appearance(&map, &terrain_trees));
        ranges.push((cell, lo, hi, range, vehicle_range));
        frame_maps.push(frame_map);
        world_maps.push(map);
        verdicts.push(Verdict {
            result: format!("effective range, {cell} m cells (trees)"),
            paper: paper_range(cell).to_owned(),
            ours: format!(
                "{} m (vehicle mount 0.9 m: {} m)",
                f2(range),
                f2(vehicle_range)
            ),
            pass: Some(range.is_some_and(|r| r >= lo - 1e-9 && r <= hi + 1e-9)),
        });
    }
    let look = |cell: f64| looks.iter().find(|a| (a.cell_m - cell).abs() < 1e-9);
    let fine_ok = [0.05, 0.1]
        .iter()
        .all(|&c| look(c).is_some_and(|a| a.trunks_seen >= 3 && a.lumped_share() <= 0.25));
    verdicts.push(Verdict {
        result: "trees at 0.05 and 0.1 m cells".into(),
        paper: "individual trunks".into(),
        ours: [0.05, 0.1]
            .iter()
            .filter_map(|&c| look(c))
            .map(|a| {
                format!(
                    "{} m: {} trunks in {} areas",
                    a.cell_m, a.trunks_seen, a.areas
                )
            })
            .collect::<Vec<_>>()
            .join("; "),
        pass: Some(fine_ok),
    });
    let share = |c: f64| look(c).map_or(0.0, Appearance::lumped_share);
    verdicts.push(Verdict {
        result: "trees at 0.2 m cells".into(),
        paper: "trunks begin to lump".into(),
        ours: look(0.2).map_or_else(String::new, |a| {
            format!(
                "{} trunks in {} areas, {:.0} % share an area (0.1 m: {:.0} %)",
                a.trunks_seen,
                a.areas,
                100.0 * a.lumped_share(),
                100.0 * share(0.1)
            )
        }),
        pass: Some(share(0.2) > share(0.1) && share(0.2) < share(0.5)),
    });
    verdicts.push(Verdict {
        result: "trees at 0.5 m cells".into(),
        paper: "trunks merge into one area".into(),
        ours: look(0.5).map_or_else(String::new, |a| {
            format!(
                "{} trunks in {} areas, {:.0} % share an area, the largest holds {}",
                a.trunks_seen,
                a.areas,
                100.0 * a.lumped_share(),
                a.largest
            )
        }),
        pass: Some(share(0.5) >= 0.75),
    });
    let coarse = look(1.0);
    verdicts.push(Verdict {
        result: "trees at 1.0 m cells".into(),
        paper: "no valid cell with RI below 0.2".into(),
        ours: coarse.map_or_else(String::new, |a| {
            format!(
                "lowest RI {}; {} of {} valid cells below 0.2",
                f3(a.min_ri),
                a.below_0_2,
                a.valid_cells
            )
        }),
        pass: Some(coarse.is_some_and(|a| a.valid_cells > 0 && a.min_ri.is_some_and(|m| m >= 0.2))),
    });

    // 3. The terrains at the reference setting.
    let med = |t: TerrainKind| {
        runs.iter()
            .find(|r| r.terrain == t)
            .and_then(|r| r.median)
            .unwrap_or(f64::NAN)
    };
    let (pav, grav, grass, roots) = (
        med(TerrainKind::Pavement),
        med(TerrainKind::Gravel),
        med(TerrainKind::Grass),
        med(TerrainKind::Roots),
    );
    verdicts.push(Verdict {
        result: "terrain ordering (median RI, 0.2 m, h = 0.09 m, 1.5 m/s)".into(),
        paper: "roots > grass > gravel ≈ pavement".into(),
        ours: format!("roots {roots:.3} > grass {grass:.3} > gravel {grav:.3}, pavement {pav:.3}"),
        pass: Some(roots > grass && grass > grav.max(pav)),
    });
    verdicts.push(Verdict {
        result: "pavement and gravel".into(),
        paper: "nearly identical".into(),
        ours: format!(
            "medians differ by {:.3} (gravel {:.1}× pavement), both below 0.1",
            (pav - grav).abs(),
            grav / pav
        ),
        // "Nearly identical" on the RI scale (0 smooth, 1 rough): both smooth (below
        // 0.1) and within 0.05 of each other. docs/paper.md says why ours differ by
        // more in proportion than the paper's.
        pass: Some((pav - grav).abs() < 0.05 && pav.max(grav) < 0.1),
    });
    let grass_run = runs.iter().find(|r| r.terrain == TerrainKind::Grass);
    let grass_p95 = grass_run.and_then(|r| r.p95);
    verdicts.push(Verdict {
        result: "grass".into(),
        paper: "moderate; RI ≈ 0.5 in places (blade tops)".into(),
        ours: format!(
            "median {grass:.3}, 95th percentile {}, max {}",
            f3(grass_p95),
            f3(grass_run.and_then(|r| r.max))
        ),
        pass: Some(grass_p95.is_some_and(|p| (0.35..=0.8).contains(&p))),
    });
    let (burst_map, _) = world_map(&burst, 0.2)?;
    let (high, groups, largest) = spikes(&burst_map);
    let burst_valid = valid_ri(&burst_map).len();
    let (clean_high, _, _) = runs
        .iter()
        .find(|r| r.terrain == TerrainKind::Gravel)
        .map_or((usize::MAX, 0, 0), |r| spikes(&r.map));
    verdicts.push(Verdict {
        result: "gravel with street-light bursts".into(),
        paper: "isolated high-RI cells".into(),
        ours: format!(
            "{high} of {burst_valid} valid cells with RI ≥ 0.5, in {groups} groups of at most {largest}; {clean_high} without bursts"
        ),
        // Isolated: high cells in small groups (no group larger than 2 × 2 cells, what
        // one burst's scattered points reach), none on the same drive without them.
        pass: Some(high >= 1 && largest <= MAX_BURST_GROUP && clean_high == 0),
    });

    // 4. Processing time: ri-core's time per frame against the camera's frame period.
    let per_frame_s =
        runs.iter().map(|r| r.per_frame.as_secs_f64()).sum::<f64>() / runs.len().max(1) as f64;
    let points = runs.iter().map(|r| r.points_per_frame).sum::<f64>() / runs.len().max(1) as f64;
    let share_of_drive = per_frame_s / CAMERA_FRAME_PERIOD_S;
    let debug = cfg!(debug_assertions);
    verdicts.push(Verdict {
        result: "processing time as a share of the drive".into(),
        paper: "about 1/5".into(),
        ours: format!(
            "{:.1} % ({:.2} ms per frame of {:.0} points, 50 fps){}",
            100.0 * share_of_drive,
            1e3 * per_frame_s,
            points,
            if debug { "; debug build" } else { "" }
        ),
        // A timing is a property of the machine and the build: judged only on an
        // optimised build, as "at most the paper's share".
        pass: (!debug).then_some(share_of_drive <= 0.2),
    });

    // Figures.
    let out = &args.out;
    let mut files = Vec::new();
    let labels: Vec<String> = GRID_SIZES
        .iter()
        .map(|(c, _, _)| format!("CELL {c} m"))
        .collect();
    let panel = |maps: &[MapLayers], title: String, columns: Option<usize>, tile_px: u32| {
        let refs: Vec<(&MapLayers, &str)> = maps
            .iter()
            .zip(&labels)
            .map(|(m, l)| (m, l.as_str()))
            .collect();
        ri_io::render_panel(
            &refs,
            &PngOptions {
                ri_max: Some(1.0),
                tile_px,
                title: Some(title),
                columns,
            },
        )
    };
    files.push((
        out.join("gridsize-map.png"),
        panel(
            &world_maps,
            format!("TREES  {n} FRAMES  PAPER MOUNT  h {CLEARANCE_M} m"),
            Some(5),
            260,
        )
        .map_err(png_err(out))?,
    ));
    files.push((
        out.join("gridsize-frame.png"),
        panel(
            &frame_maps,
            "TREES  ONE FRAME  PAPER MOUNT".into(),
            Some(5),
            220,
        )
        .map_err(png_err(out))?,
    ));
    let terrain_labels: Vec<String> = runs
        .iter()
        .map(|r| r.terrain.name().to_uppercase())
        .chain(std::iter::once("GRAVEL + STREET LIGHTS".to_owned()))
        .collect();
    let mut terrain_maps: Vec<(&MapLayers, &str)> = runs
        .iter()
        .zip(&terrain_labels)
        .map(|(r, l)| (&r.map, l.as_str()))
        .collect();
    terrain_maps.push((&burst_map, terrain_labels[4].as_str()));
    files.push((
        out.join("terrains.png"),
        ri_io::render_panel(
            &terrain_maps,
            &PngOptions {
                ri_max: Some(1.0),
                tile_px: 300,
                title: Some(format!(
                    "PAPER MOUNT  {SPEED_MPS} m/s  CELL 0.2 m  h {CLEARANCE_M} m"
                )),
                columns: Some(5),
            },
        )
        .map_err(png_err(out))?,
    ));

    // The report and the numbers.
    let failed = verdicts.iter().filter(|v| v.pass == Some(false)).count();
    let mut md = String::new();
    let _ = writeln!(
        md,
        "# ri paper: the paper's results, reproduced\n\n`ri paper --seed {seed} --frames {n}` \
         (ri {}). Simulated SR4000 on the paper mount (0.3 m up, 21° down, points to \
         4.99 m), h = {CLEARANCE_M} m, {MIN_POINTS} points per valid cell, {SPEED_MPS} m/s, \
         {FPS} frames kept per second.\n",
        env!("CARGO_PKG_VERSION")
    );
    let _ = writeln!(md, "| result | paper | ri | verdict |\n|---|---|---|---|");
    for v in &verdicts {
        let _ = writeln!(
            md,
            "| {} | {} | {} | {} |",
            v.result,
            v.paper,
            v.ours,
            v.mark()
        );
    }
    let _ = writeln!(
        md,
        "\n## Grid size\n\n| cell m | range m | paper m | vehicle mount m | trunks seen | areas | sharing % | lowest RI | valid cells |\n|---|---|---|---|---|---|---|---|---|"
    );
    for ((cell, _, _, r, vr), a) in ranges.iter().zip(&looks) {
        let _ = writeln!(
            md,
            "| {cell} | {} | {} | {} | {} | {} | {:.0} | {} | {} |",
            f2(*r),
            paper_range(*cell),
            f2(*vr),
            a.trunks_seen,
            a.areas,
            100.0 * a.lumped_share(),
            f3(a.min_ri),
            a.valid_cells
        );
    }
    let _ = writeln!(
        md,
        "\n![grid size, whole drive](gridsize-map.png)\n\n![grid size, one frame](gridsize-frame.png)\n\n## Terrains\n\n| terrain | median RI | p95 RI | max RI |\n|---|---|---|---|"
    );
    for r in &runs {
        let _ = writeln!(
            md,
            "| {} | {} | {} | {} |",
            r.terrain,
            f3(r.median),
            f3(r.p95),
            f3(r.max)
        );
    }
    let _ = writeln!(md, "\n![terrains](terrains.png)\n");
    let _ = writeln!(
        md,
        "{} of {} results agree with the paper{}.",
        verdicts.iter().filter(|v| v.pass == Some(true)).count(),
        verdicts.len(),
        if debug {
            " (timings not judged: debug build)"
        } else {
            ""
        }
    );
    files.push((out.join("report.md"), md.into_bytes()));
    files.push((
        out.join("results.json"),
        results_json(
            &worked,
            &ranges,
            &looks,
            &runs,
            (high, groups, largest, clean_high, burst_valid),
            share_of_drive,
            &verdicts,
        )
        .into_bytes(),
    ));
    write_all_atomic(&files)?;

    println!("ri paper: the paper's results with the simulated SR4000 (seed {seed}, {n} frames per drive)");
    println!();
    let w = verdicts
        .iter()
        .map(|v| v.result.chars().count())
        .max()
        .unwrap_or(10);
    let wp = verdicts
        .iter()
        .map(|v| v.paper.chars().count())
        .max()
        .unwrap_or(10);
    for v in &verdicts {
        println!(
            "{:<w$}  paper: {:<wp$}  ri: {}  [{}]",
            v.result,
            v.paper,
            v.ours,
            v.mark()
        );
    }
    println!();
    for (p, _) in &files {
        println!("wrote {}", p.display());
    }
    println!("total {:.1} s", started.elapsed().as_secs_f64());
    // Differences are results, not failures of the command: they are reported (and
    // explained in docs/paper.md); cli/tests/paper.rs holds the numbers to account.
    println!(
        "{} of {} results agree with the paper, {failed} differ (docs/paper.md says why)",
        verdicts.iter().filter(|v| v.pass == Some(true)).count(),
        verdicts.len()
    );
    Ok(())
}

/// The numbers as JSON, for tests and scripts (written by hand: flat, few fields).
fn results_json(
    w: &Worked,
    ranges: &[RangeRow],
    looks: &[Appearance],
    runs: &[TerrainRun],
    bursts: (usize, usize, usize, usize, usize),
    share_of_drive: f64,
    verdicts: &[Verdict],
) -> String {
    let num = |v: Option<f64>| {
        v.filter(|v| v.is_finite())
            .map_or("null".to_owned(), |v| format!("{v}"))
    };
    let mut s = String::from("{\n");
    let _ = writeln!(
        s,
        "  \"worked_example\": {{\"mean_m\": {}, \"ri\": {}, \"reference_mean_m\": {}, \"reference_ri\": {}, \"ri_2_5\": {}, \"ri_97_5\": {}, \"mean_2_5_m\": {}, \"mean_97_5_m\": {}}},",
        w.mean_m, w.ri, w.reference_mean_m, w.reference_ri, w.spread.0, w.spread.1, w.mean_spread_m.0, w.mean_spread_m.1
    );
    let grid: Vec<String> = ranges
        .iter()
        .zip(looks)
        .map(|((c, lo, hi, r, vr), a)| {
            format!(
                "    {{\"cell_m\": {c}, \"range_m\": {}, \"paper_lo_m\": {lo}, \"paper_hi_m\": {hi}, \"vehicle_mount_range_m\": {}, \"trunks_seen\": {}, \"areas\": {}, \"lumped\": {}, \"largest_area_trunks\": {}, \"min_ri\": {}, \"valid_cells\": {}, \"below_0_2\": {}}}",
                num(*r),
                num(*vr),
                a.trunks_seen,
                a.areas,
                a.lumped,
                a.largest,
                num(a.min_ri),
                a.valid_cells,
                a.below_0_2
            )
        })
        .collect();
    let _ = writeln!(s, "  \"grid_size\": [\n{}\n  ],", grid.join(",\n"));
    let terr: Vec<String> = runs
        .iter()
        .map(|r| {
            format!(
                "    {{\"terrain\": \"{}\", \"median_ri\": {}, \"p95_ri\": {}, \"max_ri\": {}}}",
                r.terrain,
                num(r.median),
                num(r.p95),
                num(r.max)
            )
        })
        .collect();
    let _ = writeln!(s, "  \"terrains\": [\n{}\n  ],", terr.join(",\n"));
    let _ = writeln!(
        s,
        "  \"bursts\": {{\"high_cells\": {}, \"groups\": {}, \"largest_group\": {}, \"high_cells_without_bursts\": {}, \"valid_cells\": {}}},",
        bursts.0, bursts.1, bursts.2, bursts.3, bursts.4
    );
    let _ = writeln!(s, "  \"processing_share_of_drive\": {share_of_drive},");
    let v: Vec<String> = verdicts
        .iter()
        .map(|v| {
            format!(
                "    {{\"result\": \"{}\", \"verdict\": \"{}\"}}",
                v.result.replace('"', "'"),
                v.mark()
            )
        })
        .collect();
    let _ = writeln!(s, "  \"verdicts\": [\n{}\n  ]\n}}", v.join(",\n"));
    s
}
