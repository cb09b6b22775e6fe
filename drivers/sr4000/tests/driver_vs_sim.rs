//! The C driver's filter against ri-sim's own filter (`Frame::extract_points`,
//! written separately in Rust) on the same simulated frame.

use std::ffi::CString;

use ri_sim::{CloudFilter, Frame, SimConfig, Sr4000Sim, TerrainKind};
use ri_sr4000::{Config, Sr4000, Status};

#[test]
fn c_driver_and_rust_filter_agree_and_faults_count() {
    // One test: the simulated cameras are process-wide.
    let spec = CString::new("terrain=gravel seed=77 amp_threshold=50").unwrap();
    assert_eq!(unsafe { mesasr::RiSim_Configure(spec.as_ptr()) }, 0);
    let mut cam = Sr4000::new(&Config::default()).unwrap();
    cam.open_usb(0).unwrap();
    let stats = cam.grab().unwrap();

    let mut cfg = SimConfig::new(TerrainKind::Gravel, 77);
    cfg.amplitude_threshold = 50;
    let mut sim = Sr4000Sim::new(cfg).unwrap();
    let mut frame = Frame::new();
    sim.next_frame(&mut frame).unwrap();
    let mut pts = Vec::new();
    let rs = frame.extract_points(&CloudFilter::DEFAULT, &mut pts);

    assert_eq!(stats.pixels, rs.pixels);
    assert_eq!(stats.rejected_no_return, rs.no_return);
    assert_eq!(stats.rejected_flagged, rs.flagged);
    assert_eq!(stats.rejected_low_confidence, rs.low_confidence);
    assert_eq!(stats.rejected_out_of_range, rs.out_of_range);
    assert_eq!(stats.accepted, rs.accepted);
    let (x, y, z) = cam.points();
    assert_eq!(x.len(), pts.len());
    for (i, p) in pts.iter().enumerate() {
        assert_eq!([x[i], y[i], z[i]], *p);
    }
    assert_eq!(cam.extrinsics_row_major(), sim.extrinsics_row_major());

    // A camera that goes away: the driver reports it and keeps counting.
    let spec = CString::new("disconnect=1 refuse=100").unwrap();
    assert_eq!(unsafe { mesasr::RiSim_Configure(spec.as_ptr()) }, 0);
    let c = Config {
        // The smallest waits the driver accepts (0 never grows and is refused).
        backoff_initial_ms: 1,
        backoff_max_ms: 2,
        reconnect_after_failures: 1,
        max_reconnect_attempts: 2,
        ..Config::default()
    };
    let mut cam = Sr4000::new(&c).unwrap();
    cam.open_eth("192.168.1.42").unwrap();
    cam.grab().unwrap();
    let (st, s) = cam.grab().unwrap_err();
    assert_eq!(st, Status::DISCONNECTED);
    assert_eq!((s.frames_dropped, s.reconnect_failures), (1, 2));
    let t = cam.totals();
    assert_eq!((t.frames_acquired, t.frames_dropped), (1, 1));
    assert!(st.to_string().contains("reconnecting failed"));
    unsafe { mesasr::RiSim_Reset() };
}
