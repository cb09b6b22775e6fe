//! `ri cellsize`: the paper's grid-size study. Small cells show detail but hold
//! fewer than `min_points` points far from the sensor; the study finds how far ahead
//! each size still gives valid cells and picks the smallest that sees far enough to
//! stop.

use crate::drive::{simulate, MountArgs};
use crate::error::CliError;
use crate::gridding::{config, map_file};
use crate::map_cmd::{map_options, InputArgs};
use crate::output::{check_writable, write_all_atomic};
use crate::progress::Progress;
use clap::Args;
use ri_core::{GridView, Welford};
use ri_io::{CellKind, MapLayers, PngOptions};
use ri_sim::TerrainKind;
use std::path::PathBuf;

/// `ri cellsize` options.
#[derive(Debug, Clone, Args)]
#[command(group(clap::ArgGroup::new("source").required(true).args(["file", "sim"])))]
pub struct CellsizeArgs {
    /// Point cloud to study (or use --sim).
    pub file: Option<PathBuf>,
    /// Study a simulated SR4000 drive over this terrain instead of a file
    /// (pavement, gravel, grass, roots, trees, step, ramp).
    #[arg(long, value_name = "TERRAIN")]
    pub sim: Option<TerrainKind>,
    /// The simulated camera's mount (--sim only).
    #[command(flatten)]
    pub mount: MountArgs,
    /// Candidate cell sizes, metres, comma-separated.
    #[arg(
        long,
        value_delimiter = ',',
        default_value = "0.05,0.1,0.2,0.5,1.0",
        value_name = "M,M,.."
    )]
    pub sizes: Vec<f64>,
    /// Ground clearance h, m.
    #[arg(long, default_value_t = 0.09, value_name = "M")]
    pub clearance: f64,
    /// Points a cell needs for a valid RI.
    #[arg(long, default_value_t = 30, value_name = "N")]
    pub min_points: u32,
    /// Vehicle speed, m/s.
    #[arg(long, default_value_t = 1.5, value_name = "M/S")]
    pub speed: f64,
    /// Braking deceleration, m/s².
    #[arg(long, default_value_t = 1.0, value_name = "M/S2")]
    pub decel: f64,
    /// Reaction time (perception + actuation), s.
    #[arg(long, default_value_t = 0.5, value_name = "S")]
    pub reaction: f64,
    /// Forward direction for a file: x, y, -x or -y (a simulated drive goes along
    /// vehicle x).
    #[arg(long, default_value = "x", allow_hyphen_values = true, value_parser = parse_forward)]
    pub forward: Forward,
    /// Sensor position x,y for a file (default: the near edge of the data along
    /// --forward).
    #[arg(long, value_name = "X,Y", allow_hyphen_values = true, value_parser = parse_xy)]
    pub sensor: Option<[f64; 2]>,
    /// Simulated frames to average over (--sim).
    #[arg(long, default_value_t = 10, value_name = "N")]
    pub frames: u32,
    /// Seed for --sim.
    #[arg(long, default_value_t = 7)]
    pub seed: u64,
    /// Panel picture of the maps side by side.
    #[arg(long, default_value = "ri-cellsize.png", value_name = "PATH")]
    pub png: PathBuf,
    #[command(flatten)]
    pub input: InputArgs,
}

/// Which way is forward.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Forward {
    /// +x.
    PosX,
    /// −x.
    NegX,
    /// +y.
    PosY,
    /// −y.
    NegY,
}

fn parse_forward(s: &str) -> Result<Forward, String> {
    match s.trim().to_ascii_lowercase().as_str() {
        "x" | "+x" => Ok(Forward::PosX),
        "-x" => Ok(Forward::NegX),
        "y" | "+y" => Ok(Forward::PosY),
        "-y" => Ok(Forward::NegY),
        _ => Err(format!("expected x, y, -x or -y, got {s:?}")),
    }
}

fn parse_xy(s: &str) -> Result<[f64; 2], String> {
    let v: Vec<f64> = s
        .split(',')
        .map(|t| t.trim().parse::<f64>())
        .collect::<Result<_, _>>()
        .map_err(|_| format!("expected x,y, got {s:?}"))?;
    match v[..] {
        [x, y] if x.is_finite() && y.is_finite() => Ok([x, y]),
        _ => Err(format!("expected x,y, got {s:?}")),
    }
}

/// Cells that received points and valid cells, over the whole map.
pub fn received_and_valid(map: &MapLayers) -> (u64, u64) {
    let received = map.cells.iter().filter(|c| c.count > 0).count() as u64;
    let valid = map
        .cells
        .iter()
        .filter(|c| c.kind == CellKind::Valid)
        .count() as u64;
    (received, valid)
}

/// The effective range: distance from `sensor_m` (along `forward`) to the far edge of
/// the farthest band of cells across the forward direction in which at least half of
/// the cells that received points are valid. `None` if no band qualifies.
pub fn effective_range_m(map: &MapLayers, forward: Forward, sensor_m: [f64; 2]) -> Option<f64> {
    let (bands, across, along_x) = match forward {
        Forward::PosX | Forward::NegX => (map.cols, map.rows, true),
        Forward::PosY | Forward::NegY => (map.rows, map.cols, false),
    };
    let s = map.cell_size_m;
    let mut best: Option<f64> = None;
    for b in 0..bands {
        let (mut received, mut valid) = (0u32, 0u32);
        for a in 0..across {
            let (col, row) = if along_x { (b, a) } else { (a, b) };
            if let Some(c) = map.cell(col, row) {
                if c.count > 0 {
                    received += 1;
                }
                if c.kind == CellKind::Valid {
                    valid += 1;
                }
            }
        }
        if received == 0 || 2 * valid < received {
            continue;
        }
        let near = if along_x {
            map.corner_m[0]
        } else {
            map.corner_m[1]
        } + f64::from(b) * s;
        let d = match forward {
            Forward::PosX => near + s - sensor_m[0],
            Forward::PosY => near + s - sensor_m[1],
            Forward::NegX => sensor_m[0] - near,
            Forward::NegY => sensor_m[1] - near,
        };
        if d > 0.0 {
            best = Some(best.map_or(d, |m: f64| m.max(d)));
        }
    }
    best
}

/// Stopping plus reaction distance: v²/2a + v·t.
pub fn required_look_ahead_m(speed_mps: f64, decel_mps2: f64, reaction_s: f64) -> f64 {
    speed_mps * speed_mps / (2.0 * decel_mps2) + speed_mps * reaction_s
}

/// The fastest speed whose look-ahead fits in `range_m` (inverse of the above).
fn max_speed_mps(range_m: f64, decel_mps2: f64, reaction_s: f64) -> f64 {
    let a = decel_mps2;
    a * (-reaction_s + (reaction_s * reaction_s + 2.0 * range_m / a).sqrt())
}

/// One candidate's numbers.
struct Row {
    cell_m: f64,
    received: u64,
    valid: u64,
    range_m: Option<f64>,
    map: MapLayers,
}

fn study_file(args: &CellsizeArgs, path: &PathBuf) -> Result<Vec<Row>, CliError> {
    let size = std::fs::metadata(path).map(|m| m.len()).unwrap_or(0);
    let progress = Progress::new(size, !args.input.quiet);
    let mut rows = Vec::new();
    // One streamed pass per cell size: memory stays that of one map.
    for &cell in &args.sizes {
        config(cell, args.clearance, args.min_points)?;
        let options = map_options(&args.input, cell, args.clearance, args.min_points);
        let mapped = map_file(path, &args.input, &options, &progress);
        let (survey, _) = match mapped {
            Ok(m) => m,
            Err(e) => {
                progress.finish();
                return Err(e);
            }
        };
        let map = survey.layers;
        let [w, h] = map.extent_m();
        let sensor = args.sensor.unwrap_or(match args.forward {
            Forward::PosX => [map.corner_m[0], 0.0],
            Forward::NegX => [map.corner_m[0] + w, 0.0],
            Forward::PosY => [0.0, map.corner_m[1]],
            Forward::NegY => [0.0, map.corner_m[1] + h],
        });
        let (received, valid) = received_and_valid(&map);
        rows.push(Row {
            cell_m: cell,
            received,
            valid,
            range_m: effective_range_m(&map, args.forward, sensor),
            map,
        });
    }
    progress.finish();
    Ok(rows)
}

/// The ego grid of the simulated study: vehicle frame, x forward from the vehicle
/// origin (under the camera) to past the 5 m range, y ±3 m.
const EGO_LENGTH_M: f64 = 6.0;
const EGO_HALF_WIDTH_M: f64 = 3.0;

fn study_sim(args: &CellsizeArgs, terrain: TerrainKind) -> Result<Vec<Row>, CliError> {
    if args.frames == 0 || args.frames > 500 {
        return Err(CliError::Usage("--frames must be in 1..=500".into()));
    }
    // Frames 0.2 s apart: distinct views, not 97 %-overlapping 50 fps neighbours.
    let fps = 5.0;
    let drive = simulate(
        terrain,
        args.seed,
        args.speed.max(0.0),
        f64::from(args.frames) / fps,
        fps,
        &args.mount,
    )?;
    let mut rows = Vec::new();
    for &cell in &args.sizes {
        let cfg = config(cell, args.clearance, args.min_points)?;
        let cols = (EGO_LENGTH_M / cell).ceil() as u32;
        let nrows = (2.0 * EGO_HALF_WIDTH_M / cell).ceil() as u32;
        let cells_n = u64::from(cols) * u64::from(nrows);
        if cells_n > crate::gridding::MAX_CELLS {
            return Err(CliError::Usage(format!(
                "--sizes {cell} m is too small for the study"
            )));
        }
        let mut cells = vec![Welford::EMPTY; cells_n as usize];
        let origin = [0.0, -(f64::from(nrows) * cell / 2.0) as f32];
        let mut grid = GridView::with_storage(&mut cells[..], cols, nrows, cfg, origin)
            .map_err(|e| CliError::Usage(format!("grid: {e}")))?;
        // Ego grid: the vehicle frame is the map frame, so the pose stays identity
        // and the grid is cleared every frame — what the vehicle sees in one look.
        grid.set_extrinsics(drive.extrinsics);
        let (mut received, mut valid) = (0u64, 0u64);
        let mut ranges = Vec::new();
        let mut last = None;
        for f in &drive.frames {
            grid.clear();
            grid.ingest_xyz(&f.xyz_m)
                .map_err(|e| CliError::Sim(format!("ingest: {e}")))?;
            let map = MapLayers::from_grid(&grid, [0.0; 3]);
            let (r, v) = received_and_valid(&map);
            received += r;
            valid += v;
            ranges.push(effective_range_m(&map, Forward::PosX, [0.0, 0.0]).unwrap_or(0.0));
            last = Some(map);
        }
        ranges.sort_by(f64::total_cmp);
        let median = ranges.get(ranges.len() / 2).copied().filter(|r| *r > 0.0);
        let Some(map) = last else {
            return Err(CliError::Sim(
                "the simulated camera delivered no frame".into(),
            ));
        };
        rows.push(Row {
            cell_m: cell,
            received,
            valid,
            range_m: median,
            map,
        });
    }
    Ok(rows)
}

/// Runs `ri cellsize`.
pub fn run(args: &CellsizeArgs) -> Result<(), CliError> {
    if args.sizes.is_empty() || args.sizes.iter().any(|s| !(s.is_finite() && *s > 0.0)) {
        return Err(CliError::Usage(
            "--sizes must be positive numbers of metres".into(),
        ));
    }
    for (name, v) in [
        ("--speed", args.speed),
        ("--decel", args.decel),
        ("--reaction", args.reaction),
    ] {
        if !(v.is_finite() && v >= 0.0) {
            return Err(CliError::Usage(format!(
                "{name} must be a non-negative number"
            )));
        }
    }
    if args.decel <= 0.0 {
        return Err(CliError::Usage("--decel must be greater than 0".into()));
    }
    check_writable(&args.png)?;
    let mut sizes = args.sizes.clone();
    sizes.sort_by(f64::total_cmp);
    sizes.dedup();
    let args = &CellsizeArgs {
        sizes,
        ..args.clone()
    };
    let (rows, source) = match (&args.file, args.sim) {
        (_, Some(t)) => (
            study_sim(args, t)?,
            format!("simulated SR4000 over {}", t.name()),
        ),
        (Some(p), None) => (study_file(args, p)?, p.display().to_string()),
        (None, None) => return Err(CliError::Usage("give a FILE or --sim TERRAIN".into())),
    };
    let need = required_look_ahead_m(args.speed, args.decel, args.reaction);

    println!(
        "cell-size study: {source}  (h = {} m, min {} points)",
        args.clearance, args.min_points
    );
    println!(
        "required look-ahead {need:.2} m = stopping {:.2} m ({} m/s, {} m/s²) + reaction {:.2} m ({} s)",
        args.speed * args.speed / (2.0 * args.decel),
        args.speed,
        args.decel,
        args.speed * args.reaction,
        args.reaction
    );
    println!();
    println!(
        "{:>7} {:>10} {:>9} {:>9} {:>8}",
        "cell m", "received", "valid %", "range m", "covers"
    );
    for r in &rows {
        let frac = if r.received > 0 {
            100.0 * r.valid as f64 / r.received as f64
        } else {
            0.0
        };
        println!(
            "{:>7} {:>10} {:>8.1}% {:>9} {:>8}",
            r.cell_m,
            r.received,
            frac,
            r.range_m
                .map_or_else(|| "-".to_owned(), |d| format!("{d:.2}")),
            if r.range_m.is_some_and(|d| d >= need) {
                "yes"
            } else {
                "no"
            }
        );
    }
    println!();
    match rows.iter().find(|r| r.range_m.is_some_and(|d| d >= need)) {
        Some(r) => println!(
            "recommended: {} m cells — the smallest whose effective range ({:.2} m) covers {need:.2} m",
            r.cell_m,
            r.range_m.unwrap_or(0.0)
        ),
        None => {
            let best = rows
                .iter()
                .filter_map(|r| r.range_m.map(|d| (d, r.cell_m)))
                .max_by(|a, b| a.0.total_cmp(&b.0));
            match best {
                Some((d, c)) => println!(
                    "no candidate covers {need:.2} m; the longest range is {d:.2} m with {c} m cells, \
                     enough for at most {:.2} m/s",
                    max_speed_mps(d, args.decel, args.reaction)
                ),
                None => println!("no candidate gives any valid cells; try larger --sizes or a smaller --min-points"),
            }
        }
    }

    let labels: Vec<String> = rows
        .iter()
        .map(|r| format!("CELL {} m", r.cell_m))
        .collect();
    let panel: Vec<(&MapLayers, &str)> = rows
        .iter()
        .zip(&labels)
        .map(|(r, l)| (&r.map, l.as_str()))
        .collect();
    let png = ri_io::render_panel(
        &panel,
        &PngOptions {
            tile_px: 300,
            title: Some(format!(
                "CELL-SIZE STUDY  h {} m  MIN {} POINTS",
                args.clearance, args.min_points
            )),
            ..PngOptions::default()
        },
    )
    .map_err(|e| CliError::Write {
        path: args.png.clone(),
        detail: e.to_string(),
    })?;
    write_all_atomic(&[(args.png.clone(), png)])?;
    println!("wrote {}", args.png.display());
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use ri_io::CellRecord;

    #[test]
    fn look_ahead_and_its_inverse() {
        let d = required_look_ahead_m(1.5, 1.0, 0.5);
        assert!((d - (1.125 + 0.75)).abs() < 1e-12);
        assert!((max_speed_mps(d, 1.0, 0.5) - 1.5).abs() < 1e-9);
    }

    #[test]
    fn range_is_the_farthest_half_valid_band() {
        // 5 bands along x of 1 m, 2 cells across. Band 3 has one of two received cells
        // valid (qualifies), band 4 none valid.
        let mut m = MapLayers::empty(5, 2, 1.0, [10.0, 0.0]);
        let valid = CellRecord {
            count: 40,
            ri: 0.1,
            kind: CellKind::Valid,
            ..CellRecord::default()
        };
        let few = CellRecord {
            count: 3,
            kind: CellKind::TooFew,
            ..CellRecord::default()
        };
        for col in 0..3 {
            m.cells[col] = valid;
        }
        m.cells[3] = valid;
        m.cells[5 + 3] = few;
        m.cells[4] = few;
        assert_eq!(effective_range_m(&m, Forward::PosX, [10.0, 0.0]), Some(4.0));
        // From the other side: band 0's near edge is 5 m behind a sensor at x = 15.
        assert_eq!(effective_range_m(&m, Forward::NegX, [15.0, 0.0]), Some(5.0));
    }
}
