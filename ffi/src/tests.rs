//! Calls the exports the way C does, NULLs and all, and checks the golden vectors
//! (tests/golden/vectors.json, the file the C, C++ and core tests read too).

use super::*;
use core::ffi::CStr;
use core::ptr::{null, null_mut};

/// Aligned scratch memory for `ri_grid_init` (a `Vec` of 16-byte blocks).
#[repr(C, align(16))]
#[derive(Clone, Copy)]
struct Block([u8; 16]);

fn scratch(bytes: usize) -> Vec<Block> {
    vec![Block([0xA5; 16]); bytes.div_ceil(16) + 1]
}

fn new_grid(cols: u32, rows: u32, config: &ri_config, origin: [f32; 2]) -> *mut ri_grid {
    let mut g = null_mut();
    let s = unsafe { ri_grid_new(cols, rows, config, origin[0], origin[1], &mut g) };
    assert_eq!(s, ri_status::Ok);
    assert!(!g.is_null());
    g
}

#[test]
fn version_and_status_strings() {
    let v = unsafe { CStr::from_ptr(ri_version()) };
    assert_eq!(v.to_str().unwrap(), env!("CARGO_PKG_VERSION"));
    let unknown = unsafe { CStr::from_ptr(ri_status_str(u32::MAX)) };
    assert_eq!(unknown.to_str().unwrap(), "unknown ri_status");
    let mut seen = std::collections::HashSet::new();
    for code in 0..=ri_status::Panic as u32 {
        let s = unsafe { CStr::from_ptr(ri_status_str(code)) }
            .to_str()
            .unwrap();
        assert!(!s.is_empty() && s != "unknown ri_status", "code {code}");
        assert!(seen.insert(s), "duplicate message for {code}");
    }
    assert_eq!(ri_status::Ok as u32, 0);
}

#[test]
fn config_default_and_validation() {
    let c = unsafe { ri_config_default() };
    assert_eq!(Config::from(c), Config::PAPER);
    assert_eq!(unsafe { ri_config_validate(&c) }, ri_status::Ok);
    assert_eq!(
        unsafe { ri_config_validate(null()) },
        ri_status::NullArgument
    );
    let cases = [
        (
            ri_config {
                cell_size_m: 0.0,
                ..c
            },
            ri_status::CellSize,
        ),
        (
            ri_config {
                cell_size_m: f32::NAN,
                ..c
            },
            ri_status::CellSize,
        ),
        (
            ri_config {
                clearance_m: -1.0,
                ..c
            },
            ri_status::Clearance,
        ),
        (
            ri_config {
                clearance_m: f32::INFINITY,
                ..c
            },
            ri_status::Clearance,
        ),
        (ri_config { min_points: 1, ..c }, ri_status::MinPoints),
    ];
    for (cfg, want) in cases {
        assert_eq!(unsafe { ri_config_validate(&cfg) }, want, "{cfg:?}");
    }
}

#[test]
fn storage_size_and_layout() {
    assert_eq!(unsafe { ri_grid_storage_size(0, 5) }, 0);
    assert_eq!(unsafe { ri_grid_storage_size(5, 0) }, 0);
    assert_eq!(unsafe { ri_grid_storage_size(1 << 16, 1 << 16) }, 0);
    let one = unsafe { ri_grid_storage_size(1, 1) };
    let two = unsafe { ri_grid_storage_size(2, 1) };
    assert_eq!(two - one, size_of::<Welford>());
    assert_eq!(one, CELLS_OFFSET + size_of::<Welford>());
    assert!(CELLS_OFFSET >= size_of::<ri_grid>());
    assert_eq!(RI_GRID_ALIGN, 16);
}

#[test]
fn init_checks_every_argument_and_writes_only_on_success() {
    let c = unsafe { ri_config_default() };
    let size = unsafe { ri_grid_storage_size(4, 3) };
    let mut mem = scratch(size);
    let base = mem.as_mut_ptr().cast::<u8>();
    let sentinel = 0x1234 as *mut ri_grid;
    let mut g = sentinel;
    let init = |p: *mut u8, size: usize, cols, cfg: *const ri_config, out: *mut *mut ri_grid| unsafe {
        ri_grid_init(p.cast(), size, cols, 3, cfg, 0.0, -0.3, out)
    };
    assert_eq!(
        init(null_mut(), size, 4, &c, &mut g),
        ri_status::NullArgument
    );
    assert_eq!(init(base, size, 4, null(), &mut g), ri_status::NullArgument);
    assert_eq!(init(base, size, 4, &c, null_mut()), ri_status::NullArgument);
    assert_eq!(
        init(base, size - 1, 4, &c, &mut g),
        ri_status::StorageTooSmall
    );
    for offset in [1, 2, 4, 8] {
        let p = unsafe { base.add(offset) };
        assert_eq!(init(p, size, 4, &c, &mut g), ri_status::StorageMisaligned);
    }
    assert_eq!(init(base, size, 0, &c, &mut g), ri_status::Dimensions);
    let bad = ri_config { min_points: 0, ..c };
    assert_eq!(init(base, size, 4, &bad, &mut g), ri_status::MinPoints);
    assert_eq!(g, sentinel);
    assert_eq!(init(base, size, 4, &c, &mut g), ri_status::Ok);
    assert_eq!(g.cast::<u8>(), base);
    let mut sum = ri_summary {
        empty: 0,
        too_few: 0,
        valid: 0,
        max_ri: 0.0,
        mean_ri: 0.0,
    };
    assert_eq!(unsafe { ri_grid_summary(g, &mut sum) }, ri_status::Ok);
    assert_eq!((sum.empty, sum.valid), (12, 0));
    assert!(sum.max_ri.is_nan());
    // Freeing a grid in caller memory does nothing; it stays usable.
    unsafe { ri_grid_free(g) };
    assert_eq!(unsafe { ri_grid_clear(g) }, ri_status::Ok);
}

#[test]
fn handles_that_are_not_grids_are_refused() {
    let mut zero = scratch(256);
    zero.iter_mut().for_each(|b| b.0 = [0; 16]);
    let p = zero.as_mut_ptr().cast::<ri_grid>();
    assert_eq!(unsafe { ri_grid_clear(p) }, ri_status::InvalidGrid);
    let misaligned = unsafe { p.cast::<u8>().add(4) }.cast::<ri_grid>();
    assert_eq!(unsafe { ri_grid_clear(misaligned) }, ri_status::InvalidGrid);
    assert_eq!(
        unsafe { ri_grid_clear(null_mut()) },
        ri_status::NullArgument
    );
    // Freeing something that is not a live grid is ignored rather than trusted.
    unsafe { ri_grid_free(p) };
    unsafe { ri_grid_free(null_mut()) };
}

#[test]
fn every_export_refuses_null() {
    let c = unsafe { ri_config_default() };
    let g = new_grid(4, 3, &c, [0.0, -0.3]);
    let f = [0.0_f32; 16];
    let mut n = 0usize;
    let mut out_f = [0.0_f32; 12];
    let mut out_u = [0_u32; 12];
    let mut out_b = [0_u8; 12];
    let mut stats = ri_ingest_stats::default();
    let mut cell = ri_cell::from(CellState::Empty);
    let mut i = 0_i32;
    let mut u = 0_u32;
    let mut x = 0.0_f32;
    let nul = ri_status::NullArgument;
    unsafe {
        let mut cfg = c;
        let mut geo = ri_geometry {
            cols: 0,
            rows: 0,
            cell_size_m: 0.0,
            origin_m: [0.0; 2],
        };
        let mut sum = ri_summary {
            empty: 0,
            too_few: 0,
            valid: 0,
            max_ri: 0.0,
            mean_ri: 0.0,
        };
        let mut out = null_mut();
        assert_eq!(ri_grid_new(4, 3, null(), 0.0, 0.0, &mut out), nul);
        assert_eq!(ri_grid_new(4, 3, &c, 0.0, 0.0, null_mut()), nul);
        assert_eq!(
            ri_grid_set_extrinsics_rpy(null_mut(), 0., 0., 0., 0., 0., 0.),
            nul
        );
        assert_eq!(
            ri_grid_set_pose_rpy(null_mut(), 0., 0., 0., 0., 0., 0.),
            nul
        );
        assert_eq!(ri_grid_set_extrinsics_matrix(g, null()), nul);
        assert_eq!(ri_grid_set_extrinsics_matrix(null_mut(), f.as_ptr()), nul);
        assert_eq!(ri_grid_set_pose_matrix(g, null()), nul);
        assert_eq!(ri_grid_set_pose_matrix(null_mut(), f.as_ptr()), nul);
        let p = f.as_ptr();
        assert_eq!(ri_grid_ingest(null_mut(), p, p, p, 1, 4, &mut stats), nul);
        assert_eq!(ri_grid_ingest(g, null(), p, p, 1, 4, &mut stats), nul);
        assert_eq!(ri_grid_ingest(g, p, null(), p, 1, 4, &mut stats), nul);
        assert_eq!(ri_grid_ingest(g, p, p, null(), 1, 4, &mut stats), nul);
        assert_eq!(ri_grid_ingest(g, p, p, p, 1, 4, null_mut()), nul);
        assert_eq!(ri_grid_clear(null_mut()), nul);
        assert_eq!(ri_grid_cell(null(), 0, 0, &mut cell), nul);
        assert_eq!(ri_grid_cell(g, 0, 0, null_mut()), nul);
        assert_eq!(ri_grid_copy_ri(null(), out_f.as_mut_ptr(), 12, &mut n), nul);
        assert_eq!(ri_grid_copy_ri(g, null_mut(), 12, &mut n), nul);
        assert_eq!(ri_grid_copy_ri(g, out_f.as_mut_ptr(), 12, null_mut()), nul);
        assert_eq!(ri_grid_copy_counts(g, null_mut(), 12, &mut n), nul);
        assert_eq!(
            ri_grid_copy_counts(g, out_u.as_mut_ptr(), 12, null_mut()),
            nul
        );
        assert_eq!(ri_grid_copy_mean_m(g, null_mut(), 12, &mut n), nul);
        assert_eq!(ri_grid_copy_std_m(g, null_mut(), 12, &mut n), nul);
        assert_eq!(ri_grid_copy_states(g, null_mut(), 12, &mut n), nul);
        assert_eq!(
            ri_grid_copy_states(null(), out_b.as_mut_ptr(), 12, &mut n),
            nul
        );
        assert_eq!(ri_grid_step_height_m(null(), 0, 0, 0.95, &mut x), nul);
        assert_eq!(ri_grid_step_height_m(g, 0, 0, 0.95, null_mut()), nul);
        assert_eq!(ri_grid_ri_upper_bound(null(), 0, 0, 0.95, &mut x), nul);
        assert_eq!(ri_grid_ri_upper_bound(g, 0, 0, 0.95, null_mut()), nul);
        assert_eq!(ri_grid_summary(null(), &mut sum), nul);
        assert_eq!(ri_grid_summary(g, null_mut()), nul);
        assert_eq!(ri_grid_geometry(null(), &mut geo), nul);
        assert_eq!(ri_grid_geometry(g, null_mut()), nul);
        assert_eq!(ri_grid_get_config(null(), &mut cfg), nul);
        assert_eq!(ri_grid_get_config(g, null_mut()), nul);
        assert_eq!(ri_grid_set_config(null_mut(), &c), nul);
        assert_eq!(ri_grid_set_config(g, null()), nul);
        assert_eq!(ri_grid_scroll(null_mut(), 1, 1), nul);
        assert_eq!(ri_grid_follow(null_mut(), 0.0, 0.0, &mut i, &mut i), nul);
        assert_eq!(ri_grid_follow(g, 0.0, 0.0, null_mut(), &mut i), nul);
        assert_eq!(ri_grid_follow(g, 0.0, 0.0, &mut i, null_mut()), nul);
        assert_eq!(ri_grid_merge(null_mut(), g, &mut u), nul);
        assert_eq!(ri_grid_merge(g, null(), &mut u), nul);
        assert_eq!(ri_grid_merge(g, g, null_mut()), nul);
        assert_eq!(ri_grid_merge(g, g, &mut u), ri_status::SameGrid);
        ri_grid_free(g);
    }
}

#[test]
fn too_small_buffers_report_the_needed_length() {
    let c = unsafe { ri_config_default() };
    let g = new_grid(5, 4, &c, [0.0, 0.0]);
    let mut buf = [7.0_f32; 19];
    let mut needed = 0;
    let s = unsafe { ri_grid_copy_ri(g, buf.as_mut_ptr(), buf.len(), &mut needed) };
    assert_eq!((s, needed), (ri_status::BufferTooSmall, 20));
    assert!(buf.iter().all(|&v| v == 7.0));
    let mut big = [7.0_f32; 32];
    let s = unsafe { ri_grid_copy_ri(g, big.as_mut_ptr(), big.len(), &mut needed) };
    assert_eq!((s, needed), (ri_status::Ok, 20));
    assert!(big[..20].iter().all(|v| v.is_nan()));
    assert!(big[20..].iter().all(|&v| v == 7.0));
    unsafe { ri_grid_free(g) };
}

#[test]
fn ingest_strides_and_sizes() {
    let c = unsafe { ri_config_default() };
    let g = new_grid(4, 3, &c, [0.0, -0.3]);
    let xyz = [0.25_f32, 0.0, 0.0, 0.3, 0.05, 0.01];
    let p = xyz.as_ptr();
    let mut st = ri_ingest_stats::default();
    unsafe {
        for stride in 0..4 {
            assert_eq!(
                ri_grid_ingest(g, p, p, p, 2, stride, &mut st),
                ri_status::StrideTooSmall
            );
        }
        assert_eq!(
            ri_grid_ingest(g, p, p, p, usize::MAX, 16, &mut st),
            ri_status::InputTooLarge
        );
        assert_eq!(st, ri_ingest_stats::default());
        assert_eq!(
            ri_grid_ingest(g, p, p.add(1), p.add(2), 2, 12, &mut st),
            ri_status::Ok
        );
        assert_eq!((st.points_in, st.accepted), (2, 2));
        ri_grid_free(g);
    }
}

#[test]
fn a_panic_becomes_a_status() {
    let s = guard(|| -> Result<(), ri_status> { panic!("boom") });
    assert_eq!(s, ri_status::Panic);
    assert_eq!(guard(|| Ok(())), ri_status::Ok);
    assert_eq!(guard(|| Err(ri_status::Origin)), ri_status::Origin);
}

fn num(v: &serde_json::Value) -> f32 {
    match v {
        serde_json::Value::Null => f32::NAN,
        serde_json::Value::String(s) if s == "inf" => f32::INFINITY,
        serde_json::Value::String(s) if s == "-inf" => f32::NEG_INFINITY,
        other => other.as_f64().unwrap() as f32,
    }
}

#[test]
fn golden_vectors_through_the_c_abi() {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../tests/golden/vectors.json");
    let doc: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
    let tol = &doc["tolerance"];
    let (ri_rel, std_rel, mean_abs) = (
        tol["ri_rel"].as_f64().unwrap(),
        tol["std_rel"].as_f64().unwrap(),
        tol["mean_abs_m"].as_f64().unwrap(),
    );
    let cases = doc["cases"].as_array().unwrap();
    assert!(!cases.is_empty());
    for case in cases {
        let name = case["name"].as_str().unwrap();
        let cfg = &case["config"];
        let config = ri_config {
            cell_size_m: num(&cfg["cell_size_m"]),
            clearance_m: num(&cfg["clearance_m"]),
            min_points: cfg["min_points"].as_u64().unwrap() as u32,
        };
        let cols = case["cols"].as_u64().unwrap() as u32;
        let rows = case["rows"].as_u64().unwrap() as u32;
        let origin = [num(&case["origin_m"][0]), num(&case["origin_m"][1])];
        let size = unsafe { ri_grid_storage_size(cols, rows) };
        let mut mem = scratch(size);
        let mut g = null_mut();
        let s = unsafe {
            ri_grid_init(
                mem.as_mut_ptr().cast(),
                size,
                cols,
                rows,
                &config,
                origin[0],
                origin[1],
                &mut g,
            )
        };
        assert_eq!(s, ri_status::Ok, "{name}");
        let t = |key: &str| {
            let t = &case[key];
            let tr = &t["translation_m"];
            [
                num(&tr[0]),
                num(&tr[1]),
                num(&tr[2]),
                num(&t["roll_rad"]),
                num(&t["pitch_rad"]),
                num(&t["yaw_rad"]),
            ]
        };
        let [ex, ey, ez, er, ep, eyaw] = t("extrinsics");
        let [px, py, pz, pr, pp, pyaw] = t("pose");
        unsafe {
            assert_eq!(
                ri_grid_set_extrinsics_rpy(g, ex, ey, ez, er, ep, eyaw),
                ri_status::Ok
            );
            assert_eq!(
                ri_grid_set_pose_rpy(g, px, py, pz, pr, pp, pyaw),
                ri_status::Ok
            );
        }
        let xyz: Vec<f32> = case["points_xyz_m"]
            .as_array()
            .unwrap()
            .iter()
            .map(num)
            .collect();
        let n = xyz.len() / 3;
        let p = xyz.as_ptr();
        let mut st = ri_ingest_stats::default();
        let s = unsafe { ri_grid_ingest(g, p, p.add(1), p.add(2), n, 12, &mut st) };
        assert_eq!(s, ri_status::Ok);
        let want = &case["stats"];
        assert_eq!(st.points_in, want["points_in"].as_u64().unwrap(), "{name}");
        assert_eq!(
            st.non_finite,
            want["non_finite"].as_u64().unwrap(),
            "{name}"
        );
        assert_eq!(
            st.out_of_grid,
            want["out_of_grid"].as_u64().unwrap(),
            "{name}"
        );
        assert_eq!(st.accepted, want["accepted"].as_u64().unwrap(), "{name}");
        for e in case["cells"].as_array().unwrap() {
            let (col, row) = (
                e["col"].as_u64().unwrap() as u32,
                e["row"].as_u64().unwrap() as u32,
            );
            let mut c = ri_cell::from(CellState::Empty);
            assert_eq!(unsafe { ri_grid_cell(g, col, row, &mut c) }, ri_status::Ok);
            assert_eq!(u64::from(c.count), e["count"].as_u64().unwrap());
            let state = match e["state"].as_str().unwrap() {
                "empty" => ri_cell_state::Empty,
                "too_few" => ri_cell_state::TooFew,
                _ => ri_cell_state::Valid,
            };
            assert_eq!(c.state, state, "{name} ({col}, {row})");
            if state == ri_cell_state::Valid {
                let (ri, sd, mean) = (
                    e["ri"].as_f64().unwrap(),
                    e["std_m"].as_f64().unwrap(),
                    e["mean_m"].as_f64().unwrap(),
                );
                assert!((f64::from(c.ri) - ri).abs() <= ri_rel * ri, "{name} ri");
                assert!(
                    (f64::from(c.std_m) - sd).abs() <= std_rel * sd,
                    "{name} std"
                );
                assert!(
                    (f64::from(c.mean_m) - mean).abs() <= mean_abs,
                    "{name} mean"
                );
            } else {
                assert!(c.ri.is_nan() && c.mean_m.is_nan() && c.std_m.is_nan());
            }
        }
    }
}
