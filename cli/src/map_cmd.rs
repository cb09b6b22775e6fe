//! `ri map FILE`: an RI map of a recorded point cloud.

use crate::error::CliError;
use crate::gridding::{config, grid_cloud, parse_bounds, place_grid};
use crate::output::{check_writable, write_all_atomic};
use crate::progress::Progress;
use clap::Args;
use ri_core::{PlaneFit, Welford};
use ri_io::{ClassSet, Format, MapSummary, PngOptions, PointCloud, ReadOptions, UpAxis};
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Options shared by every command that reads a point-cloud file.
#[derive(Debug, Clone, Args)]
pub struct InputArgs {
    /// Which input axis points up (becomes the elevation): x, y or z.
    #[arg(long, default_value = "z", value_name = "AXIS")]
    pub up_axis: UpAxis,
    /// Only cells inside xmin,ymin,xmax,ymax (input coordinates, after --up-axis).
    #[arg(long, value_name = "XMIN,YMIN,XMAX,YMAX", value_parser = parse_bounds, allow_hyphen_values = true)]
    pub bounds: Option<[f64; 4]>,
    /// LAS/LAZ: keep only these classification codes, comma-separated (2 = ground;
    /// surveys also classify trees and roofs, whose spread is not terrain roughness).
    #[arg(long, value_delimiter = ',', value_name = "CODES")]
    pub class: Vec<u8>,
    /// Input format, when neither the content nor the extension tells
    /// (las, laz, pcd, ply, xyz).
    #[arg(long, value_parser = parse_format)]
    pub format: Option<Format>,
    /// No progress bar.
    #[arg(long, short)]
    pub quiet: bool,
}

fn parse_format(s: &str) -> Result<Format, String> {
    Format::from_extension(s)
        .ok_or_else(|| format!("unknown format {s:?} (las, laz, pcd, ply, xyz)"))
}

/// `ri map` options.
#[derive(Debug, Clone, Args)]
pub struct MapArgs {
    /// Point cloud: LAS/LAZ, PCD (ascii/binary), PLY (ascii/binary), XYZ/CSV text.
    pub file: PathBuf,
    /// Cell edge length in metres.
    #[arg(long, default_value_t = 0.2, value_name = "M")]
    pub cell: f64,
    /// Vehicle ground clearance h in metres (RI = σ / h).
    #[arg(long, default_value_t = 0.09, value_name = "M")]
    pub clearance: f64,
    /// Points a cell needs for a valid RI.
    #[arg(long, default_value_t = 30, value_name = "N")]
    pub min_points: u32,
    /// Roughness about each cell's least-squares plane instead of about its mean
    /// elevation (σ of the residuals, n − 3 dof): slopes stop counting as rough. The
    /// paper's RI is without this; use it on hillside surveys.
    #[arg(long)]
    pub detrend: bool,
    #[command(flatten)]
    pub input: InputArgs,
    /// Write a PNG heatmap here.
    #[arg(long, value_name = "PATH")]
    pub png: Option<PathBuf>,
    /// Write the per-cell table here (col,row,x_m,y_m,count,mean_m,std_m,ri,state).
    #[arg(long, value_name = "PATH")]
    pub csv: Option<PathBuf>,
    /// Write a GeoTIFF here (bands: RI, count, state).
    #[arg(long, value_name = "PATH")]
    pub geotiff: Option<PathBuf>,
    /// Write a JSON summary here.
    #[arg(long, value_name = "PATH")]
    pub json: Option<PathBuf>,
    /// Top of the PNG colour scale (default: 1, or higher when the map is rougher).
    #[arg(long, value_name = "RI")]
    pub ri_max: Option<f32>,
}

/// Reads and parses a point-cloud file, with a progress bar for big ones.
pub fn load(
    path: &Path,
    input: &InputArgs,
    progress: &Progress,
) -> Result<(PointCloud, Format), CliError> {
    let bytes = std::fs::read(path).map_err(|source| CliError::Open {
        path: path.to_owned(),
        source,
    })?;
    let name = path.file_name().and_then(|n| n.to_str());
    let parse_err = |source| CliError::Parse {
        path: path.to_owned(),
        source,
    };
    let format = match input.format {
        Some(f) => f,
        None => Format::detect(name, &bytes).map_err(parse_err)?,
    };
    progress.stage("reading");
    let options = ReadOptions {
        up_axis: input.up_axis,
        las_classes: (!input.class.is_empty()).then(|| ClassSet::from_codes(&input.class)),
    };
    let cloud = ri_io::read_cloud_with_progress(&bytes, format, &options, &mut |d, t| {
        progress.update(d, t)
    })
    .map_err(parse_err)?;
    Ok((cloud, format))
}

/// Runs `ri map`.
pub fn run(args: &MapArgs) -> Result<(), CliError> {
    let started = Instant::now();
    let cfg = config(args.cell, args.clearance, args.min_points)?;
    let outputs: Vec<&PathBuf> = [&args.png, &args.csv, &args.geotiff, &args.json]
        .into_iter()
        .flatten()
        .collect();
    // Check the output folders before the (possibly long) read.
    for p in &outputs {
        check_writable(p)?;
    }
    let size = std::fs::metadata(&args.file).map(|m| m.len()).unwrap_or(0);
    let progress = Progress::new(size, !args.input.quiet);
    let loaded = load(&args.file, &args.input, &progress);
    let (cloud, format) = match loaded {
        Ok(v) => v,
        Err(e) => {
            progress.finish();
            return Err(e);
        }
    };
    let place = place_grid(&cloud, args.cell, args.input.bounds)?;
    progress.stage("gridding");
    let mut on_progress = |d, t| progress.update(d, t);
    let (map, ingest) = if args.detrend {
        grid_cloud::<PlaneFit>(&cloud, cfg, place, &mut on_progress)?
    } else {
        grid_cloud::<Welford>(&cloud, cfg, place, &mut on_progress)?
    };
    progress.finish();
    let elapsed_s = started.elapsed().as_secs_f64();

    let mut summary = MapSummary::from_map(&map);
    summary.input = args.file.display().to_string();
    summary.format = format.name().to_owned();
    summary.points_read = cloud.len() as u64 + cloud.non_finite;
    summary.non_finite = cloud.non_finite + ingest.non_finite;
    summary.out_of_grid = ingest.out_of_grid;
    summary.accepted = ingest.accepted;
    summary.epsg = cloud.geo_keys.as_ref().and_then(|k| k.epsg());
    summary.elapsed_s = elapsed_s;

    let mut files = Vec::new();
    if let Some(p) = &args.png {
        let title = format!(
            "{}  CELL {} m  h {} m{}",
            args.file
                .file_name()
                .map_or_else(String::new, |n| n.to_string_lossy().to_uppercase()),
            args.cell,
            args.clearance,
            if args.detrend { "  DETRENDED" } else { "" }
        );
        let opts = PngOptions {
            ri_max: args.ri_max,
            title: Some(title),
            ..PngOptions::default()
        };
        let bytes = ri_io::render_png(&map, &opts).map_err(|e| CliError::Write {
            path: p.clone(),
            detail: e.to_string(),
        })?;
        files.push((p.clone(), bytes));
    }
    if let Some(p) = &args.csv {
        files.push((p.clone(), ri_io::write_csv(&map)));
    }
    if let Some(p) = &args.geotiff {
        let bytes =
            ri_io::write_geotiff(&map, cloud.geo_keys.as_ref()).map_err(|e| CliError::Write {
                path: p.clone(),
                detail: e.to_string(),
            })?;
        files.push((p.clone(), bytes));
    }
    if let Some(p) = &args.json {
        files.push((p.clone(), ri_io::summary_json(&summary)));
    }
    write_all_atomic(&files)?;

    print_summary(&summary, &map, &cloud);
    for (p, _) in &files {
        println!("wrote {}", p.display());
    }
    if files.is_empty() {
        println!("(no output requested: add --png, --csv, --geotiff or --json)");
    }
    Ok(())
}

fn opt(v: Option<f64>) -> String {
    v.map_or_else(|| "-".to_owned(), |v| format!("{v:.3}"))
}

fn print_summary(s: &MapSummary, map: &ri_io::MapLayers, cloud: &PointCloud) {
    println!(
        "input      {} ({}, {} points)",
        s.input, s.format, s.points_read
    );
    println!(
        "extent     x {:.3} .. {:.3}  y {:.3} .. {:.3}  z {:.3} .. {:.3} m",
        cloud.min_m[0],
        cloud.max_m[0],
        cloud.min_m[1],
        cloud.max_m[1],
        cloud.min_m[2],
        cloud.max_m[2]
    );
    println!(
        "grid       {} × {} cells of {} m from ({:.3}, {:.3})",
        s.cols, s.rows, s.cell_size_m, s.corner_m[0], s.corner_m[1]
    );
    println!(
        "points     {} accepted, {} outside the grid, {} non-finite",
        s.accepted, s.out_of_grid, s.non_finite
    );
    let st = &s.stats;
    println!(
        "cells      {} valid, {} with < {} points, {} empty",
        st.valid_cells, st.too_few_cells, map.min_points, st.empty_cells
    );
    println!(
        "RI         mean {}  p95 {}  max {}  (h = {} m)",
        opt(st.ri_mean),
        opt(st.ri_p95),
        opt(st.ri_max),
        s.clearance_m
    );
    if st.valid_cells == 0 {
        if let Some(m) = st.median_points_per_occupied_cell {
            // The usual cause on airborne surveys: ~1 point per m², so 0.2 m cells
            // never reach 30 points.
            let suggest = s.cell_size_m * (f64::from(map.min_points) / f64::from(m.max(1))).sqrt();
            println!(
                "hint       no cell reached {} points (median {m} per occupied cell); \
                 try --cell {:.2} or larger",
                map.min_points,
                suggest.max(s.cell_size_m * 1.5)
            );
        }
    }
    println!("time       {:.2} s", s.elapsed_s);
}
