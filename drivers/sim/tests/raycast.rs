//! The fast ray caster against the brute-force march it replaced.
//!
//! `old_cast_ray` is the simulator's original caster, copied here verbatim (on the
//! public terrain functions) so that neither caster in the library can drift from it
//! unnoticed. The fast caster is designed to visit the same sample points and only skip
//! surface evaluations it can prove would say "above", so the hits must agree bit for
//! bit — far inside the tolerance of its bisection (step / 1024).

use ri_sim::camera::{pixel_ray, MAX_TRACE_M};
use ri_sim::raycast::{cast_ray_reference, RayCaster};
use ri_sim::rng::SimRng;
use ri_sim::terrain::SurfaceCache;
use ri_sim::{Frame, SimConfig, Sr4000Sim, Terrain, TerrainKind, COLS, ROWS};

type Vec3 = [f32; 3];

/// The pre-speed-up `cast_ray` of `sim.rs`, unchanged but for the height look-up.
fn old_cast_ray(terrain: &Terrain, origin: Vec3, dir: Vec3) -> Option<f32> {
    let (zmin, zmax) = terrain.height_bounds_m();
    if dir[2] >= -1e-6 {
        return None;
    }
    let down = -dir[2];
    let t0 = ((origin[2] - zmax) / down).max(0.0);
    let t1 = ((origin[2] - zmin) / down).min(MAX_TRACE_M);
    if t0 >= t1 {
        return None;
    }
    let horizontal = (dir[0] * dir[0] + dir[1] * dir[1]).sqrt();
    let dt = (terrain.march_step_m() / horizontal.max(1e-6)).min(0.05);
    let above = |t: f32| {
        let p = add(origin, scale(dir, t));
        p[2] - terrain.surface_height_m(p[0], p[1])
    };
    let mut ta = t0;
    if above(ta) <= 0.0 {
        return Some(ta);
    }
    loop {
        let tb = (ta + dt).min(t1);
        if above(tb) <= 0.0 {
            let (mut lo, mut hi) = (ta, tb);
            for _ in 0..10 {
                let mid = 0.5 * (lo + hi);
                if above(mid) > 0.0 {
                    lo = mid;
                } else {
                    hi = mid;
                }
            }
            return Some(0.5 * (lo + hi));
        }
        if tb >= t1 {
            return None;
        }
        ta = tb;
    }
}

fn add(a: Vec3, b: Vec3) -> Vec3 {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}

fn scale(a: Vec3, s: f32) -> Vec3 {
    [a[0] * s, a[1] * s, a[2] * s]
}

fn unit(v: Vec3) -> Vec3 {
    let n = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
    scale(v, 1.0 / n)
}

/// Rays of every kind the camera casts, and the awkward ones: aimed a hair above,
/// at and a hair below sampled surface points (grazing root tops and blade tips, so the
/// answer hinges on occlusion by a thin feature), shallow rays from a low origin that
/// skim many roots, steep rays, and rays that miss.
fn rays(terrain: &Terrain, seed: u64) -> Vec<(Vec3, Vec3)> {
    let mut rng = SimRng::new(seed, 99);
    let mut out = Vec::new();
    // The camera's own pixels, from its default mount (0.9 m, 30° down) at a few places.
    let (s, c) = (30.0f32).to_radians().sin_cos();
    for k in 0..4 {
        let origin = [0.7 * k as f32, 0.1 * k as f32, 0.9];
        for row in (0..ROWS).step_by(7) {
            for col in (0..COLS).step_by(11) {
                let r = pixel_ray(col, row);
                // Camera x (left) → map y, camera y (up) and z (axis) pitched down.
                out.push((origin, [s * r[1] + c * r[2], r[0], c * r[1] - s * r[2]]));
            }
        }
    }
    for _ in 0..3000 {
        let origin = [
            rng.uniform_in(-1.0, 1.0),
            rng.uniform_in(-1.0, 1.0),
            rng.uniform_in(0.3, 1.2),
        ];
        let target_xy = [
            origin[0] + rng.uniform_in(0.5, 4.0),
            origin[1] + rng.uniform_in(-1.5, 1.5),
        ];
        let h = terrain.surface_height_m(target_xy[0], target_xy[1]);
        for dz in [2e-3f32, 1e-4, 0.0, -1e-4] {
            let target = [target_xy[0], target_xy[1], h + dz];
            out.push((origin, unit(add(target, scale(origin, -1.0)))));
        }
    }
    for _ in 0..1000 {
        let origin = [rng.uniform_in(-1.0, 1.0), 0.0, rng.uniform_in(0.25, 0.4)];
        let yaw = rng.uniform_in(-1.0, 1.0);
        let dz = -rng.uniform_in(0.02, 0.12);
        out.push((origin, unit([yaw.cos(), yaw.sin(), dz])));
        out.push((
            origin,
            unit([yaw.cos(), yaw.sin(), -rng.uniform_in(0.5, 3.0)]),
        ));
    }
    out.push(([0.0, 0.0, 0.9], [1.0, 0.0, 0.0]));
    out.push(([0.0, 0.0, 0.9], unit([1.0, 0.0, -1e-3])));
    out
}

#[test]
fn fast_caster_hits_exactly_where_the_brute_force_march_does() {
    let mut caster = RayCaster::new();
    for kind in TerrainKind::ALL {
        for seed in [21u64, 5] {
            let terrain = Terrain::new(kind, seed);
            let (mut hits, mut total) = (0, 0);
            for (origin, dir) in rays(&terrain, seed) {
                let want = old_cast_ray(&terrain, origin, dir);
                let reference = cast_ray_reference(&terrain, origin, dir);
                let fast = caster.cast(&terrain, origin, dir);
                let bits = |t: Option<f32>| t.map(f32::to_bits);
                assert_eq!(bits(reference), bits(want), "{kind} {origin:?} {dir:?}");
                assert_eq!(bits(fast), bits(want), "{kind} {origin:?} {dir:?}");
                hits += usize::from(want.is_some());
                total += 1;
            }
            assert!(hits > total / 2, "{kind}: only {hits} of {total} rays hit");
        }
    }
}

#[test]
fn grazing_rays_are_occluded_by_thin_features_as_before() {
    // Rays aimed just over a root top or blade tip: the brute-force march decides
    // whether the feature occludes what lies behind it; the fast caster must agree.
    let mut caster = RayCaster::new();
    for kind in [TerrainKind::Roots, TerrainKind::Grass] {
        let terrain = Terrain::new(kind, 21);
        let mut rng = SimRng::new(3, 7);
        let (mut occluded, mut passed) = (0, 0);
        for _ in 0..4000 {
            let origin = [0.0, 0.0, 0.9];
            let xy = [rng.uniform_in(1.0, 3.5), rng.uniform_in(-1.0, 1.0)];
            let h = terrain.surface_height_m(xy[0], xy[1]);
            if h < terrain.height_bounds_m().1 * 0.4 {
                continue; // not a tall root or blade
            }
            let dir = unit([xy[0], xy[1], h + 5e-4 - origin[2]]);
            let want = old_cast_ray(&terrain, origin, dir);
            let fast = caster.cast(&terrain, origin, dir);
            assert_eq!(
                fast.map(f32::to_bits),
                want.map(f32::to_bits),
                "{kind} {dir:?}"
            );
            // Did the ray stop at the feature (within its own step) or pass it?
            let t_feature = (xy[0] * xy[0] + xy[1] * xy[1] + (h - 0.9).powi(2)).sqrt();
            match want {
                Some(t) if t < t_feature + 0.01 => occluded += 1,
                _ => passed += 1,
            }
        }
        assert!(
            occluded > 50 && passed > 50,
            "{kind}: {occluded} / {passed}"
        );
    }
}

#[test]
fn frames_are_the_same_with_either_caster() {
    for kind in TerrainKind::ALL {
        let mut fast = Sr4000Sim::new(SimConfig::new(kind, 21)).unwrap();
        let mut slow = Sr4000Sim::new(SimConfig::new(kind, 21)).unwrap();
        slow.set_reference_caster(true);
        let (mut a, mut b) = (Frame::new(), Frame::new());
        for _ in 0..2 {
            fast.next_frame(&mut a).unwrap();
            slow.next_frame(&mut b).unwrap();
            assert!(a == b, "{kind}: frames differ");
        }
    }
}

#[test]
fn surface_cache_returns_the_plain_heights_across_terrains() {
    let mut cache = SurfaceCache::default();
    let mut rng = SimRng::new(1, 1);
    for _ in 0..3 {
        for kind in TerrainKind::ALL {
            let terrain = Terrain::new(kind, 9);
            for k in 0..6000 {
                // Anywhere near the drive; in one small patch (the same cells again and
                // again); and far out, where x / scale passes 2^24 and the caches must
                // not trust the cell they saw last.
                let (x, y) = match k % 5 {
                    0 => (rng.uniform_in(-3.0, 6.0), rng.uniform_in(-3.0, 3.0)),
                    1 | 3 => (
                        0.5 + rng.uniform_in(0.0, 0.01),
                        0.3 + rng.uniform_in(0.0, 0.01),
                    ),
                    _ => (1.0e6 + rng.uniform_in(0.0, 5.0), rng.uniform_in(-1e6, 1e6)),
                };
                assert_eq!(
                    terrain.surface_height_cached_m(&mut cache, x, y).to_bits(),
                    terrain.surface_height_m(x, y).to_bits(),
                    "{kind} ({x}, {y})"
                );
            }
        }
    }
}
