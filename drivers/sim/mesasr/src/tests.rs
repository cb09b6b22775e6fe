use super::*;
use std::ffi::CString;
use std::ptr;

// The registry is process-wide: serialise the tests that use it.
static SERIAL: Mutex<()> = Mutex::new(());

fn lock() -> MutexGuard<'static, ()> {
    SERIAL.lock().unwrap_or_else(|e| e.into_inner())
}

#[test]
fn null_and_unknown_handles_are_errors() {
    let _g = lock();
    unsafe {
        assert_eq!(SR_OpenUSB(ptr::null_mut(), 0), FAIL);
        assert_eq!(SR_OpenETH(ptr::null_mut(), ptr::null()), FAIL);
        let bogus = 0x1234usize as SrCam;
        assert_eq!(SR_Acquire(bogus), FAIL);
        assert_eq!(SR_Acquire(ptr::null_mut()), FAIL);
        assert_eq!(SR_Close(bogus), FAIL);
        assert_eq!(SR_GetRows(bogus), 0);
        let mut list = ptr::null_mut();
        assert_eq!(SR_GetImageList(bogus, &mut list), FAIL);
        assert!(list.is_null());
        let mut buf = vec![0.0f32; PIXELS];
        let p = buf.as_mut_ptr();
        assert_eq!(SR_CoordTrfFlt(bogus, p, p, p, 4, 4, 4), FAIL);
        SR_SetTimeout(bogus, 10);
    }
}

#[test]
fn open_acquire_transform_close() {
    let _g = lock();
    unsafe {
        let spec = CString::new("terrain=gravel seed=5").unwrap();
        assert_eq!(RiSim_Configure(spec.as_ptr()), 0);
        let mut cam: SrCam = ptr::null_mut();
        assert_eq!(SR_OpenUSB(&mut cam, 0), 1);
        assert_eq!((SR_GetRows(cam), SR_GetCols(cam)), (144, 176));
        assert_eq!(SR_SetMode(cam, mode::DEFAULT as c_int), 0);
        assert_eq!(SR_GetMode(cam), mode::DEFAULT as c_int);
        assert_eq!(
            SR_SetModulationFrequency(cam, 0),
            FAIL,
            "40 MHz is SR3000 only"
        );
        assert_eq!(SR_SetModulationFrequency(cam, 1), 0);
        assert_eq!(SR_Acquire(cam), (3 * PIXELS * 2) as c_int);
        let mut list: *mut ImgEntry = ptr::null_mut();
        assert_eq!(SR_GetImageList(cam, &mut list), 3);
        let entries = std::slice::from_raw_parts(list, 3);
        assert_eq!(entries[0].img_type, IT_DISTANCE);
        assert_eq!(entries[2].img_type, IT_CONF_MAP);
        let dist = std::slice::from_raw_parts(entries[0].data as *const u16, PIXELS);
        // Interleaved output (pitch 12) matches planar output (pitch 4).
        let mut xyz = vec![0.0f32; 3 * PIXELS];
        let (mut x, mut y, mut z) = (
            vec![0.0f32; PIXELS],
            vec![0.0f32; PIXELS],
            vec![0.0f32; PIXELS],
        );
        let b = xyz.as_mut_ptr();
        assert_eq!(SR_CoordTrfFlt(cam, b, b.add(1), b.add(2), 12, 12, 12), 0);
        assert_eq!(
            SR_CoordTrfFlt(cam, x.as_mut_ptr(), y.as_mut_ptr(), z.as_mut_ptr(), 4, 4, 4),
            0
        );
        assert_eq!(
            SR_CoordTrfFlt(cam, x.as_mut_ptr(), y.as_mut_ptr(), z.as_mut_ptr(), 2, 4, 4),
            FAIL
        );
        let mut valid = 0;
        for i in 0..PIXELS {
            assert_eq!(
                [xyz[3 * i], xyz[3 * i + 1], xyz[3 * i + 2]],
                [x[i], y[i], z[i]]
            );
            if dist[i] != 0 {
                valid += 1;
                let r = (x[i] * x[i] + y[i] * y[i] + z[i] * z[i]).sqrt();
                let want = f32::from(dist[i] & !3) / 65536.0
                    * ModulationFrequency::Mhz30.unambiguous_range_m();
                assert!((r - want).abs() < 1e-3);
            }
        }
        assert!(valid > 20_000);
        // Without AM_CONF_MAP the confidence image disappears from the list.
        assert_eq!(
            SR_SetMode(cam, (mode::COR_FIX_PTRN | mode::DENOISE_ANF) as c_int),
            0
        );
        assert_eq!(SR_Acquire(cam), (2 * PIXELS * 2) as c_int);
        assert_eq!(SR_GetImageList(cam, &mut list), 2);
        let mut pose = [0.0f32; 16];
        assert_eq!(RiSim_GetPose(cam, pose.as_mut_ptr()), 0);
        assert!((pose[3] - 1.5 / 50.0).abs() < 1e-6, "second frame 3 cm on");
        assert_eq!(SR_Close(cam), 0);
        assert_eq!(SR_Close(cam), FAIL, "double close is rejected");
        assert_eq!(SR_Acquire(cam), FAIL);
        RiSim_Reset();
    }
}

#[test]
fn disconnect_persists_across_reopen_and_counts() {
    let _g = lock();
    unsafe {
        let spec = CString::new("disconnect=3 refuse=2").unwrap();
        assert_eq!(RiSim_Configure(spec.as_ptr()), 0);
        let addr = CString::new("10.0.0.9").unwrap();
        let mut cam: SrCam = ptr::null_mut();
        assert_eq!(SR_OpenETH(&mut cam, addr.as_ptr()), 1);
        for _ in 0..3 {
            assert!(SR_Acquire(cam) > 0);
        }
        assert_eq!(SR_Acquire(cam), -3);
        assert_eq!(SR_Acquire(cam), -3);
        assert_eq!(SR_Close(cam), 0);
        assert_eq!(SR_OpenETH(&mut cam, addr.as_ptr()), FAIL);
        assert_eq!(SR_OpenETH(&mut cam, addr.as_ptr()), FAIL);
        assert_eq!(SR_OpenETH(&mut cam, addr.as_ptr()), 1);
        assert!(SR_Acquire(cam) > 0);
        let mut c = RiSimCounters::default();
        let key = CString::new("eth:10.0.0.9").unwrap();
        assert_eq!(RiSim_GetCounters(ptr::null_mut(), key.as_ptr(), &mut c), 0);
        assert_eq!(
            c,
            RiSimCounters {
                acquires: 6,
                frames: 4,
                disconnected: 2,
                opens: 2,
                opens_refused: 2,
                ..Default::default()
            }
        );
        assert_eq!(SR_Close(cam), 0);
        let bad = CString::new("drop=3").unwrap();
        assert_eq!(RiSim_Configure(bad.as_ptr()), FAIL);
        let absent = CString::new("absent=1").unwrap();
        assert_eq!(RiSim_Configure(absent.as_ptr()), 0);
        assert_eq!(SR_OpenUSB(&mut cam, 7), FAIL);
        RiSim_Reset();
    }
}

#[test]
fn spec_mount_presets_and_the_folding_rule() {
    let _g = lock();
    // The paper's mount by name; a folding mount refused with the reason; a range key
    // that the driver's own filter owns here refused rather than ignored.
    let cfg = camera_config(Some("terrain=trees preset=paper"))
        .expect("valid spec")
        .expect("a camera");
    assert_eq!(cfg, SimConfig::paper(ri_sim::TerrainKind::Trees, cfg.seed));
    let e = camera_config(Some("pitch_deg=20")).unwrap_err();
    assert!(
        e.contains("RiSim_Configure") && e.contains("fold back"),
        "{e}"
    );
    let e = camera_config(Some("max_range=4")).unwrap_err();
    assert!(e.contains("ri_sr4000_config.max_range_m"), "{e}");
}
