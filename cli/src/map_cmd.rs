//! `ri map FILE`: an RI map of a recorded point cloud.

use crate::error::CliError;
use crate::gridding::{map_file, parse_bounds, parse_positive_m, parse_z_range, threads};
use crate::output::{check_outputs, write_all_atomic};
use crate::progress::Progress;
use clap::Args;
use ri_io::{Format, MapOptions, MapSummary, PngOptions, SurveyMap, UpAxis};
use std::path::PathBuf;
use std::time::Instant;

/// Options shared by every command that reads a point-cloud file.
#[derive(Debug, Clone, Args)]
pub struct InputArgs {
    /// Which input axis points up (becomes the elevation): x, y or z.
    #[arg(long, default_value = "z", value_name = "AXIS")]
    pub up_axis: UpAxis,
    /// Only points in the window [xmin, xmax) × [ymin, ymax) (input coordinates, after
    /// --up-axis); the map's cells are the window snapped outward to whole cells.
    #[arg(long, value_name = "XMIN,YMIN,XMAX,YMAX", value_parser = parse_bounds, allow_hyphen_values = true)]
    pub bounds: Option<[f64; 4]>,
    /// Elevations accepted, metres in the input's own coordinates (inclusive). Points
    /// outside are counted and dropped: nodata values (-9999, -3.4e38) and outliers.
    #[arg(long, value_name = "MIN,MAX", value_parser = parse_z_range, allow_hyphen_values = true,
          default_value = "-10000,10000")]
    pub z_range: [f64; 2],
    /// Worker threads for binning (0 = every core). LAZ decompression also uses every
    /// core.
    #[arg(long, default_value_t = 0, value_name = "N")]
    pub threads: usize,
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
    /// Cell edge length in metres; cells are [k·M, (k+1)·M) in the input's coordinates.
    #[arg(long, default_value_t = 0.2, value_name = "M", value_parser = parse_positive_m,
          allow_hyphen_values = true)]
    pub cell: f64,
    /// Vehicle ground clearance h in metres (RI = σ / h).
    #[arg(long, default_value_t = 0.09, value_name = "M", value_parser = parse_positive_m,
          allow_hyphen_values = true)]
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
    #[arg(long, value_name = "RI", value_parser = parse_ri_max, allow_hyphen_values = true)]
    pub ri_max: Option<f32>,
}

fn parse_ri_max(s: &str) -> Result<f32, String> {
    match s.trim().parse::<f32>() {
        Ok(v) if v.is_finite() && v > 0.0 => Ok(v),
        Ok(v) => Err(format!("must be a finite RI > 0, got {v}")),
        Err(_) => Err(format!("expected a number, got {s:?}")),
    }
}

/// The survey-map settings `ri map` and `ri cellsize` share.
pub fn map_options(
    input: &InputArgs,
    cell_m: f64,
    clearance_m: f64,
    min_points: u32,
) -> MapOptions {
    MapOptions {
        cell_size_m: cell_m,
        clearance_m,
        min_points,
        bounds_m: input.bounds,
        z_range_m: input.z_range,
        detrend: false,
        threads: threads(input.threads),
        max_cells: crate::gridding::MAX_CELLS,
    }
}

/// Runs `ri map`.
pub fn run(args: &MapArgs) -> Result<(), CliError> {
    let started = Instant::now();
    let outputs: Vec<&PathBuf> = [&args.png, &args.csv, &args.geotiff, &args.json]
        .into_iter()
        .flatten()
        .collect();
    // Before the (possibly long) read: folders exist, no two outputs share a path,
    // none is the input.
    check_outputs(&outputs, &args.file)?;
    let options = MapOptions {
        detrend: args.detrend,
        ..map_options(&args.input, args.cell, args.clearance, args.min_points)
    };
    let size = std::fs::metadata(&args.file).map(|m| m.len()).unwrap_or(0);
    let progress = Progress::new(size, !args.input.quiet);
    let mapped = map_file(&args.file, &args.input, &options, &progress);
    progress.finish();
    let (survey, format) = mapped?;
    let map = &survey.layers;
    let elapsed_s = started.elapsed().as_secs_f64();

    let mut summary = MapSummary::from_map(map);
    summary.input = args.file.display().to_string();
    summary.format = format.name().to_owned();
    let c = survey.counts;
    summary.points_read = c.points_in + survey.filtered;
    summary.class_filtered = survey.filtered;
    summary.non_finite = c.non_finite;
    summary.elevation_out_of_range = c.elevation_out_of_range;
    summary.out_of_grid = c.outside_bounds;
    summary.cell_full = c.cell_full;
    summary.accepted = c.accepted;
    summary.threads = survey.threads;
    summary.epsg = survey.info.geo_keys.as_ref().and_then(|k| k.epsg());
    summary.elapsed_s = elapsed_s;
    summary.peak_rss_bytes = crate::output::peak_rss_bytes();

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
        let bytes = ri_io::render_png(map, &opts).map_err(|e| CliError::Write {
            path: p.clone(),
            detail: e.to_string(),
        })?;
        files.push((p.clone(), bytes));
    }
    if let Some(p) = &args.csv {
        files.push((p.clone(), ri_io::write_csv(map)));
    }
    if let Some(p) = &args.geotiff {
        let bytes = ri_io::write_geotiff(map, survey.info.geo_keys.as_ref()).map_err(|e| {
            CliError::Write {
                path: p.clone(),
                detail: e.to_string(),
            }
        })?;
        files.push((p.clone(), bytes));
    }
    if let Some(p) = &args.json {
        files.push((p.clone(), ri_io::summary_json(&summary)));
    }
    write_all_atomic(&files)?;

    print_summary(&summary, &survey);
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

fn print_summary(s: &MapSummary, survey: &SurveyMap) {
    let map = &survey.layers;
    println!(
        "input      {} ({}, {} points)",
        s.input, s.format, s.points_read
    );
    println!(
        "grid       {} × {} cells of {} m from ({}, {}), {} thread{}",
        s.cols,
        s.rows,
        s.cell_size_m,
        s.corner_m[0],
        s.corner_m[1],
        s.threads,
        if s.threads == 1 { "" } else { "s" }
    );
    let rejected = survey.counts.rejected_words(survey.filtered);
    println!(
        "points     {} accepted{}{}",
        s.accepted,
        if rejected.is_empty() {
            ""
        } else {
            ", rejected: "
        },
        rejected.join(", ")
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
    match s.peak_rss_bytes {
        Some(b) => println!(
            "time       {:.2} s, peak memory {:.0} MB",
            s.elapsed_s,
            b as f64 / 1e6
        ),
        None => println!("time       {:.2} s", s.elapsed_s),
    }
}
