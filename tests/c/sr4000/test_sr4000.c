/*
 * End-to-end tests of the SR4000 driver: ri_sr4000.c + the simulated libmesasr.so
 * (-lmesasr) + libri.a. Run by `make test-sr4000` (mk/sr4000.mk), once under
 * ASan/UBSan and once (`--quick`, fewer frames) under valgrind.
 *
 * References are independent of the code under test: the filter is recomputed here
 * from the raw images; the mount matrix is checked against the simulator's own (Rust)
 * and against hand-derived axes; map elevations against the ramp's closed form;
 * counters against the simulator's ground-truth counters.
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "ri.h"
#include "ri_sim_mesasr.h"
#include "ri_sr4000.h"

static int g_failed_checks;
static int g_quick;

#define CHECK(cond)                                                                  \
    do {                                                                             \
        if (!(cond)) {                                                               \
            fprintf(stderr, "  %s:%d: check failed: %s\n", __FILE__, __LINE__, #cond); \
            g_failed_checks++;                                                       \
        }                                                                            \
    } while (0)

#define CHECK_OK(expr)                                                                    \
    do {                                                                                  \
        ri_sr4000_status st_ = (expr);                                                    \
        if (st_ != RI_SR4000_OK) {                                                        \
            fprintf(stderr, "  %s:%d: %s -> %s\n", __FILE__, __LINE__, #expr,             \
                    ri_sr4000_status_str(st_));                                           \
            g_failed_checks++;                                                            \
        }                                                                                 \
    } while (0)

static const float PI_F = 3.14159265358979f;

/* A sleep hook that records instead of sleeping, so the tests run fast and can check
 * the backoff schedule. */
typedef struct sleep_log {
    unsigned calls;
    unsigned ms[64];
    unsigned long total_ms;
} sleep_log;

static void record_sleep(void *user, unsigned ms) {
    sleep_log *log = (sleep_log *)user;
    if (log->calls < 64) log->ms[log->calls] = ms;
    log->calls++;
    log->total_ms += ms;
}

static ri_sr4000_config sim_config(sleep_log *log) {
    ri_sr4000_config c = ri_sr4000_config_default();
    /* The simulator's default mount: 0.9 m up, 30 degrees down. */
    c.mount_height_m = 0.9f;
    c.pitch_rad = 30.0f * PI_F / 180.0f;
    c.sleep = record_sleep;
    c.sleep_user = log;
    return c;
}

static int configure(const char *spec) {
    int rc = RiSim_Configure(spec);
    if (rc != 0) fprintf(stderr, "  RiSim_Configure(\"%s\") failed\n", spec);
    return rc;
}

/* ---------------------------------------------------------------------------- */

static void test_config_and_arguments(void) {
    ri_sr4000_config c = ri_sr4000_config_default();
    const char *field = NULL;
    ri_sr4000 *dev = NULL;
    ri_sr4000_frame_stats s;
    ri_sr4000_totals t;
    float m[16];
    const float *px, *py, *pz;
    size_t n;
    void *mem;

    CHECK(ri_sr4000_config_check(&c, &field) == RI_SR4000_OK);
    CHECK(c.acquire_mode == (AM_COR_FIX_PTRN | AM_CONF_MAP | AM_DENOISE_ANF));
    CHECK(c.modulation == MF_30MHz && c.min_confidence == 0x8000);

    c.min_range_m = 5.0f; /* above max */
    CHECK(ri_sr4000_config_check(&c, &field) == RI_SR4000_ERR_INVALID_CONFIG);
    CHECK(field != NULL && strncmp(field, "max_range_m", 11) == 0);
    c = ri_sr4000_config_default();
    c.acquire_mode = AM_COR_FIX_PTRN; /* a confidence threshold without a confidence map */
    CHECK(ri_sr4000_config_check(&c, &field) == RI_SR4000_ERR_INVALID_CONFIG);
    CHECK(strncmp(field, "min_confidence", 14) == 0);
    c = ri_sr4000_config_default();
    c.modulation = MF_40MHz; /* SR3000 only */
    CHECK(ri_sr4000_config_check(&c, NULL) == RI_SR4000_ERR_INVALID_CONFIG);
    c = ri_sr4000_config_default();
    c.pitch_rad = (float)NAN;
    CHECK(ri_sr4000_create(&c, &dev) == RI_SR4000_ERR_INVALID_CONFIG && dev == NULL);
    c = ri_sr4000_config_default();
    c.reconnect_after_failures = 0;
    CHECK(ri_sr4000_config_check(&c, NULL) == RI_SR4000_ERR_INVALID_CONFIG);
    /* Issue #12: a zero first backoff doubled to zero, so reopens never waited. */
    c = ri_sr4000_config_default();
    c.backoff_initial_ms = 0;
    CHECK(ri_sr4000_config_check(&c, &field) == RI_SR4000_ERR_INVALID_CONFIG);
    CHECK(strncmp(field, "backoff_initial_ms (>= 1", 24) == 0);
    c.backoff_max_ms = 0;
    CHECK(ri_sr4000_create(&c, &dev) == RI_SR4000_ERR_INVALID_CONFIG && dev == NULL);
    c.backoff_initial_ms = 1;
    c.backoff_max_ms = 1;
    CHECK(ri_sr4000_config_check(&c, NULL) == RI_SR4000_OK);

    /* NULLs are errors, never crashes. */
    c = ri_sr4000_config_default();
    CHECK(ri_sr4000_config_check(NULL, NULL) == RI_SR4000_ERR_NULL_ARGUMENT);
    CHECK(ri_sr4000_create(NULL, &dev) == RI_SR4000_ERR_NULL_ARGUMENT);
    CHECK(ri_sr4000_create(&c, NULL) == RI_SR4000_ERR_NULL_ARGUMENT);
    CHECK(ri_sr4000_open_usb(NULL, 0) == RI_SR4000_ERR_NULL_ARGUMENT);
    CHECK(ri_sr4000_open_eth(NULL, "1.2.3.4") == RI_SR4000_ERR_NULL_ARGUMENT);
    CHECK(ri_sr4000_grab(NULL, &s) == RI_SR4000_ERR_NULL_ARGUMENT && s.pixels == 0);
    CHECK(ri_sr4000_ingest(NULL, NULL, NULL) == RI_SR4000_ERR_NULL_ARGUMENT);
    CHECK(ri_sr4000_close(NULL) == RI_SR4000_ERR_NULL_ARGUMENT);
    CHECK(ri_sr4000_totals_get(NULL, &t) == RI_SR4000_ERR_NULL_ARGUMENT);
    CHECK(ri_sr4000_extrinsics(NULL, m) == RI_SR4000_ERR_NULL_ARGUMENT);
    CHECK(ri_sr4000_points(NULL, &px, &py, &pz, &n) == RI_SR4000_ERR_NULL_ARGUMENT);
    CHECK(ri_sr4000_camera(NULL) == NULL);
    ri_sr4000_destroy(NULL);
    CHECK(strcmp(ri_sr4000_status_str((ri_sr4000_status)999), "unknown ri_sr4000_status") == 0);

    /* Caller storage: too small and misaligned are refused; the right size works. */
    mem = malloc(ri_sr4000_storage_size() + RI_SR4000_ALIGN);
    CHECK(mem != NULL);
    if (mem != NULL) {
        CHECK(ri_sr4000_init(mem, 64, &c, &dev) == RI_SR4000_ERR_STORAGE);
        CHECK(ri_sr4000_init((char *)mem + 4, ri_sr4000_storage_size(), &c, &dev) == RI_SR4000_ERR_STORAGE);
        CHECK_OK(ri_sr4000_init(mem, ri_sr4000_storage_size() + RI_SR4000_ALIGN, &c, &dev));
        CHECK(ri_sr4000_grab(dev, &s) == RI_SR4000_ERR_NOT_OPEN);
        CHECK(ri_sr4000_camera(dev) == NULL);
        CHECK_OK(ri_sr4000_close(dev)); /* closing a closed device is fine */
        ri_sr4000_destroy(dev);         /* caller memory: not freed by the driver */
        CHECK(ri_sr4000_grab(dev, &s) == RI_SR4000_ERR_STORAGE); /* a destroyed device is rejected */
        free(mem);
    }
}

static void test_open_failures(void) {
    sleep_log log;
    ri_sr4000_config c;
    ri_sr4000 *dev = NULL;
    char long_address[100];
    memset(&log, 0, sizeof log);
    c = sim_config(&log);
    if (configure("absent=1") != 0) return;
    CHECK_OK(ri_sr4000_create(&c, &dev));
    if (dev == NULL) return;
    CHECK(ri_sr4000_open_usb(dev, 0) == RI_SR4000_ERR_OPEN_FAILED);
    CHECK(ri_sr4000_open_eth(dev, "192.168.1.42") == RI_SR4000_ERR_OPEN_FAILED);
    memset(long_address, 'a', sizeof long_address - 1);
    long_address[sizeof long_address - 1] = '\0';
    CHECK(ri_sr4000_open_eth(dev, long_address) == RI_SR4000_ERR_INVALID_CONFIG);
    CHECK(ri_sr4000_grab(dev, NULL) == RI_SR4000_ERR_NOT_OPEN);
    CHECK(configure("") == 0);
    CHECK_OK(ri_sr4000_open_eth(dev, "192.168.1.42"));
    CHECK(ri_sr4000_open_usb(dev, 0) == RI_SR4000_ERR_ALREADY_OPEN);
    CHECK(ri_sr4000_camera(dev) != NULL);
    CHECK_OK(ri_sr4000_close(dev));
    CHECK(ri_sr4000_camera(dev) == NULL);
    ri_sr4000_destroy(dev);
    CHECK(log.calls == 0);
}

static void test_extrinsics(void) {
    sleep_log log;
    ri_sr4000_config c;
    ri_sr4000 *dev = NULL;
    float m[16], truth[16];
    int i;
    const float p = 30.0f * PI_F / 180.0f;
    memset(&log, 0, sizeof log);
    c = sim_config(&log);
    c.mount_x_m = 0.4f;
    c.mount_y_m = -0.1f;
    if (configure("mount_x=0.4 mount_y=-0.1") != 0) return;
    CHECK_OK(ri_sr4000_create(&c, &dev));
    if (dev == NULL) return;
    CHECK_OK(ri_sr4000_open_usb(dev, 0));
    CHECK_OK(ri_sr4000_extrinsics(dev, m));
    /* The simulator's mount (written independently, in Rust). */
    CHECK(RiSim_GetExtrinsics(ri_sr4000_camera(dev), truth) == 0);
    for (i = 0; i < 16; i++) CHECK(fabsf(m[i] - truth[i]) < 1e-6f);
    /* By hand: the optical axis (camera z) points forward and 30 degrees down; camera
     * x (left) is vehicle y; camera y (up) leans forward. Column j = camera axis j. */
    CHECK(fabsf(m[2] - cosf(p)) < 1e-6f && fabsf(m[6]) < 1e-6f && fabsf(m[10] + sinf(p)) < 1e-6f);
    CHECK(fabsf(m[0]) < 1e-6f && fabsf(m[4] - 1.0f) < 1e-6f && fabsf(m[8]) < 1e-6f);
    CHECK(fabsf(m[1] - sinf(p)) < 1e-6f && fabsf(m[5]) < 1e-6f && fabsf(m[9] - cosf(p)) < 1e-6f);
    CHECK(m[3] == 0.4f && m[7] == -0.1f && m[11] == 0.9f && m[15] == 1.0f);
    ri_sr4000_destroy(dev);
}

/* The filter, recomputed from the raw images by the documented rules. */
static void test_filter_against_raw_images(void) {
    sleep_log log;
    ri_sr4000_config c;
    ri_sr4000 *dev = NULL;
    ri_sr4000_frame_stats s;
    ImgEntry *list = NULL;
    const unsigned short *dist = NULL, *conf = NULL;
    float *xyz;
    const float *px, *py, *pz;
    size_t n, i, k = 0;
    int images, j, mismatches = 0;
    unsigned counts[5] = {0, 0, 0, 0, 0}; /* no return, flagged, low conf, range, accepted */
    memset(&log, 0, sizeof log);
    c = sim_config(&log);
    c.integration_time = 200; /* long exposure: the near gravel saturates (flag bits) */
    c.min_range_m = 1.2f;     /* so the range filter has work too */
    c.max_range_m = 3.5f;
    if (configure("terrain=gravel seed=3 burst=1 burst_radius=10") != 0) return;
    xyz = (float *)malloc(3 * sizeof(float) * RI_SR4000_PIXELS);
    CHECK_OK(ri_sr4000_create(&c, &dev));
    if (dev == NULL || xyz == NULL) {
        free(xyz);
        ri_sr4000_destroy(dev);
        return;
    }
    CHECK_OK(ri_sr4000_open_usb(dev, 0));
    CHECK_OK(ri_sr4000_grab(dev, &s));
    images = SR_GetImageList(ri_sr4000_camera(dev), &list);
    for (j = 0; j < images; j++) {
        if (list[j].imgType == IT_DISTANCE) dist = (const unsigned short *)list[j].data;
        if (list[j].imgType == IT_CONF_MAP) conf = (const unsigned short *)list[j].data;
    }
    CHECK(images == 3 && dist != NULL && conf != NULL);
    /* Interleaved this time (pitch 12), planar inside the driver. */
    CHECK(SR_CoordTrfFlt(ri_sr4000_camera(dev), xyz, xyz + 1, xyz + 2, 12, 12, 12) == 0);
    CHECK_OK(ri_sr4000_points(dev, &px, &py, &pz, &n));
    if (dist != NULL && conf != NULL) {
        for (i = 0; i < RI_SR4000_PIXELS; i++) {
            double x = xyz[3 * i], y = xyz[3 * i + 1], z = xyz[3 * i + 2];
            double r = sqrt(x * x + y * y + z * z);
            if (dist[i] == 0) counts[0]++;
            else if (dist[i] % 4 != 0) counts[1]++;
            else if (conf[i] < 32768) counts[2]++;
            else if (r < 1.2 || r > 3.5) counts[3]++;
            else {
                if (k >= n || px[k] != (float)x || py[k] != (float)y || pz[k] != (float)z) mismatches++;
                counts[4]++;
                k++;
            }
        }
    }
    CHECK(s.pixels == RI_SR4000_PIXELS);
    CHECK(s.rejected_no_return == counts[0]);
    CHECK(s.rejected_flagged == counts[1]);
    CHECK(s.rejected_low_confidence == counts[2]);
    CHECK(s.rejected_out_of_range == counts[3]);
    CHECK(s.accepted == counts[4] && n == counts[4]);
    CHECK(mismatches == 0);
    CHECK(s.rejected_non_finite == 0);
    /* Every filter had something to do, or this test proves little. */
    CHECK(counts[0] > 0 && counts[1] > 0 && counts[2] > 0 && counts[3] > 0 && counts[4] > 5000);
    printf("  filter: %u no return, %u flagged, %u low confidence, %u out of range, %u accepted\n",
           counts[0], counts[1], counts[2], counts[3], counts[4]);
    free(xyz);
    ri_sr4000_destroy(dev);
}

static int cmp_float(const void *a, const void *b) {
    float fa = *(const float *)a, fb = *(const float *)b;
    return (fa > fb) - (fa < fb);
}

#define EGO_COLS 20
#define EGO_ROWS 20

/* Drives over a terrain with an ego grid (vehicle frame, cleared each frame); returns
 * the median RI over all valid cells of all frames, and their mean elevation. */
static double drive_median_ri(const char *terrain, int frames, double *out_mean_elevation_m) {
    sleep_log log;
    ri_sr4000_config c;
    ri_sr4000 *dev = NULL;
    ri_grid *grid = NULL;
    ri_config rc = ri_config_default(); /* 0.2 m cells, h = 0.09 m, 30 points */
    ri_sr4000_frame_stats s;
    char spec[128];
    float ri[EGO_COLS * EGO_ROWS], mean[EGO_COLS * EGO_ROWS];
    float *all;
    size_t needed, n_all = 0, cell;
    double median = NAN, elev_sum = 0.0;
    int f;
    memset(&log, 0, sizeof log);
    c = sim_config(&log);
    sprintf(spec, "terrain=%s seed=21 speed=1.5 fps=50", terrain);
    if (configure(spec) != 0) return NAN;
    all = (float *)malloc(sizeof(float) * EGO_COLS * EGO_ROWS * (size_t)frames);
    CHECK(rc.cell_size_m == 0.2f && rc.clearance_m == 0.09f && rc.min_points == 30);
    /* Ahead of the vehicle: x 0.8 .. 4.8 m, y -2 .. 2 m. */
    CHECK(ri_grid_new(EGO_COLS, EGO_ROWS, &rc, 0.8f, -2.0f, &grid) == RI_STATUS_OK);
    CHECK_OK(ri_sr4000_create(&c, &dev));
    if (dev != NULL && grid != NULL && all != NULL) {
        CHECK_OK(ri_sr4000_open_usb(dev, 0));
        for (f = 0; f < frames; f++) {
            CHECK(ri_grid_clear(grid) == RI_STATUS_OK);
            CHECK_OK(ri_sr4000_ingest(dev, grid, &s));
            CHECK(s.ingest.points_in == s.accepted);
            CHECK(ri_grid_copy_ri(grid, ri, EGO_COLS * EGO_ROWS, &needed) == RI_STATUS_OK);
            CHECK(ri_grid_copy_mean_m(grid, mean, EGO_COLS * EGO_ROWS, &needed) == RI_STATUS_OK);
            for (cell = 0; cell < EGO_COLS * EGO_ROWS; cell++) {
                if (!isnan(ri[cell])) {
                    all[n_all++] = ri[cell];
                    elev_sum += mean[cell];
                }
            }
        }
        if (n_all > 0) {
            qsort(all, n_all, sizeof(float), cmp_float);
            median = all[n_all / 2];
            *out_mean_elevation_m = elev_sum / (double)n_all;
        }
        printf("  %-8s median RI %.3f over %lu valid cells in %d frames\n", terrain, median,
               (unsigned long)n_all, frames);
    }
    free(all);
    ri_grid_free(grid);
    ri_sr4000_destroy(dev);
    return median;
}

static void test_terrain_ordering(void) {
    int frames = g_quick ? 1 : 25;
    double elev_pav = NAN, elev_other = NAN;
    double pav = drive_median_ri("pavement", frames, &elev_pav);
    double gra = drive_median_ri("gravel", frames, &elev_other);
    double grs = g_quick ? NAN : drive_median_ri("grass", frames, &elev_other);
    double roo = g_quick ? NAN : drive_median_ri("roots", frames, &elev_other);
    /* The mount puts flat ground at elevation 0 (a wrong extrinsic would not). */
    CHECK(fabs(elev_pav) < 0.005);
    CHECK(pav > 0.0 && pav < 0.15 && gra > 0.0 && gra < 0.15);
    CHECK(fabs(pav - gra) < 0.5 * (pav < gra ? pav : gra)); /* pavement ~ gravel */
    if (!g_quick) {
        double smooth = pav > gra ? pav : gra;
        CHECK(grs > 1.5 * smooth); /* grass between */
        CHECK(roo > 1.3 * grs);    /* roots clearly the roughest */
        printf("  RI (h = 0.09 m, 0.2 m cells, 1.5 m/s): pavement %.3f, gravel %.3f, grass %.3f, roots %.3f\n",
               pav, gra, grs, roo);
    }
}

/* A world-fixed map with the simulator's ground-truth pose: cell mean elevations follow
 * the ramp's closed form z = 0.3 s(t), s = 3t^2 - 2t^3, t = (x - 2.5) / 3 clamped. */
static void test_map_follows_ramp(void) {
    enum { COLS = 40, ROWS = 10 };
    sleep_log log;
    ri_sr4000_config c;
    ri_sr4000 *dev = NULL;
    ri_grid *grid = NULL;
    ri_config rc = ri_config_default();
    ri_sr4000_frame_stats s;
    float pose[16], mean[COLS * ROWS];
    size_t needed;
    int f, col, row, checked = 0, bad = 0;
    int frames = g_quick ? 2 : 60;
    memset(&log, 0, sizeof log);
    c = sim_config(&log);
    if (configure("terrain=ramp seed=2 speed=1.5") != 0) return;
    CHECK(ri_grid_new(COLS, ROWS, &rc, 0.0f, -1.0f, &grid) == RI_STATUS_OK);
    CHECK_OK(ri_sr4000_create(&c, &dev));
    if (dev == NULL || grid == NULL) {
        ri_grid_free(grid);
        ri_sr4000_destroy(dev);
        return;
    }
    CHECK_OK(ri_sr4000_open_usb(dev, 0));
    for (f = 0; f < frames; f++) {
        /* Acquire, look up the pose of that frame (here the simulator's ground truth;
         * on a vehicle, odometry at the frame's time), then ingest it. */
        CHECK_OK(ri_sr4000_grab(dev, &s));
        CHECK(RiSim_GetPose(ri_sr4000_camera(dev), pose) == 0);
        CHECK(ri_grid_set_pose_matrix(grid, pose) == RI_STATUS_OK);
        CHECK_OK(ri_sr4000_ingest_grabbed(dev, grid, &s));
        CHECK(s.ingest.points_in == s.accepted && s.pixels == RI_SR4000_PIXELS);
        CHECK(ri_sr4000_ingest_grabbed(dev, grid, &s) == RI_SR4000_ERR_NO_FRAME); /* only once */
    }
    CHECK(ri_grid_copy_mean_m(grid, mean, COLS * ROWS, &needed) == RI_STATUS_OK);
    for (row = 0; row < ROWS; row++) {
        for (col = 0; col < COLS; col++) {
            float m = mean[row * COLS + col];
            double x = 0.2 * col + 0.1, t, want;
            if (isnan(m)) continue;
            t = (x - 2.5) / 3.0;
            t = t < 0.0 ? 0.0 : (t > 1.0 ? 1.0 : t);
            want = 0.3 * t * t * (3.0 - 2.0 * t);
            if (fabs(m - want) > 0.02) bad++;
            checked++;
        }
    }
    printf("  ramp map: %d valid cells, %d off the closed form by > 2 cm\n", checked, bad);
    CHECK(checked > 40);
    CHECK(bad * 20 <= checked); /* at most 5 % (cell edges straddling the curvature) */
    ri_grid_free(grid);
    ri_sr4000_destroy(dev);
}

/* Drops, timeouts, disconnects with refused reopens and street-light bursts: every
 * call returns, the counters add up, and they agree with the simulator's own. */
static void test_fault_counters(void) {
    sleep_log log;
    ri_sr4000_config c;
    ri_sr4000 *dev = NULL;
    ri_grid *grid = NULL;
    ri_config rc = ri_config_default();
    ri_sr4000_frame_stats s;
    ri_sr4000_totals t;
    RiSimCounters sim;
    uint64_t sum_pixels = 0, sum_rejected = 0, sum_accepted = 0, sum_dropped = 0, sum_reconnects = 0;
    uint64_t sum_refused = 0, ok = 0, no_frame = 0, disconnected = 0, ingested_points = 0;
    int calls = g_quick ? 12 : 120, i;
    unsigned k;
    memset(&log, 0, sizeof log);
    c = sim_config(&log);
    c.reconnect_after_failures = 2;
    c.max_reconnect_attempts = 2;
    c.backoff_initial_ms = 10;
    c.backoff_max_ms = 80;
    if (configure(g_quick ? "terrain=pavement seed=4 drop=0.2 timeout=0.1 disconnect=4 refuse=3 burst=0.5"
                          : "terrain=gravel seed=4 drop=0.1 timeout=0.05 disconnect=25 refuse=3 burst=0.3") != 0)
        return;
    CHECK(ri_grid_new(20, 20, &rc, 0.8f, -2.0f, &grid) == RI_STATUS_OK);
    CHECK_OK(ri_sr4000_create(&c, &dev));
    if (dev == NULL || grid == NULL) {
        ri_grid_free(grid);
        ri_sr4000_destroy(dev);
        return;
    }
    CHECK_OK(ri_sr4000_open_usb(dev, 0));
    for (i = 0; i < calls; i++) {
        ri_sr4000_status st;
        CHECK(ri_grid_clear(grid) == RI_STATUS_OK);
        st = ri_sr4000_ingest(dev, grid, &s);
        if (st == RI_SR4000_OK) {
            ok++;
            CHECK(s.pixels == RI_SR4000_PIXELS);
            CHECK(s.ingest.points_in == s.accepted);
            ingested_points += s.ingest.points_in;
        } else if (st == RI_SR4000_ERR_NO_FRAME) {
            no_frame++;
            CHECK(s.pixels == 0 && s.accepted == 0 && s.ingest.points_in == 0); /* nothing half-ingested */
        } else if (st == RI_SR4000_ERR_DISCONNECTED) {
            disconnected++;
            CHECK(s.pixels == 0 && s.ingest.points_in == 0);
        } else {
            fprintf(stderr, "  unexpected status %s\n", ri_sr4000_status_str(st));
            g_failed_checks++;
        }
        CHECK(s.pixels == s.accepted + s.rejected_no_return + s.rejected_flagged + s.rejected_low_confidence +
                              s.rejected_out_of_range + s.rejected_non_finite);
        sum_pixels += s.pixels;
        sum_accepted += s.accepted;
        sum_rejected += s.rejected_no_return + s.rejected_flagged + s.rejected_low_confidence +
                        s.rejected_out_of_range + s.rejected_non_finite;
        sum_dropped += s.frames_dropped;
        sum_reconnects += s.reconnects;
        sum_refused += s.reconnect_failures;
    }
    CHECK_OK(ri_sr4000_totals_get(dev, &t));
    CHECK(RiSim_GetCounters(NULL, "usb:0", &sim) == 0);
    /* Per-frame stats add up to the totals. */
    CHECK(t.pixels_acquired == sum_pixels && t.accepted == sum_accepted);
    CHECK(t.pixels_acquired == t.accepted + t.rejected_no_return + t.rejected_flagged + t.rejected_low_confidence +
                                   t.rejected_out_of_range + t.rejected_non_finite);
    CHECK(sum_accepted + sum_rejected == sum_pixels);
    CHECK(t.frames_acquired == ok && t.frames_ingested == ok);
    CHECK(t.pixels_acquired == ok * RI_SR4000_PIXELS);
    CHECK(t.frames_dropped == sum_dropped && t.reconnects == sum_reconnects && t.reconnect_failures == sum_refused);
    CHECK(ingested_points == t.accepted);
    /* ... and agree with the simulated camera's ground truth. */
    CHECK(sim.frames == t.frames_acquired);
    CHECK(sim.acquires == t.frames_acquired + t.frames_dropped);
    CHECK(sim.dropped + sim.timeouts + sim.disconnected == t.frames_dropped);
    CHECK(sim.opens == 1 + t.reconnects);
    CHECK(sim.opens_refused == t.reconnect_failures);
    /* Every fault kind happened. */
    CHECK(sim.dropped > 0 && sim.timeouts > 0 && sim.disconnected > 0 && sim.burst_frames > 0);
    CHECK(t.reconnects > 0 && t.reconnect_failures > 0 && no_frame > 0);
    /* Bounded backoff: each wait within [initial, max]; the total is what was slept. */
    CHECK(log.calls == t.reconnects + t.reconnect_failures);
    for (k = 0; k < log.calls && k < 64; k++) CHECK(log.ms[k] >= 10 && log.ms[k] <= 80);
    CHECK(log.total_ms == t.backoff_ms);
    printf("  faults: %lu calls -> %lu frames, %lu dropped (sim: %lu lost, %lu timeouts, %lu while "
           "disconnected), %lu reconnects, %lu refused, %lu burst frames; %lu accepted + %lu rejected = %lu "
           "pixels\n",
           (unsigned long)calls, (unsigned long)t.frames_acquired, (unsigned long)t.frames_dropped,
           (unsigned long)sim.dropped, (unsigned long)sim.timeouts, (unsigned long)sim.disconnected,
           (unsigned long)t.reconnects, (unsigned long)t.reconnect_failures, (unsigned long)sim.burst_frames,
           (unsigned long)t.accepted, (unsigned long)sum_rejected, (unsigned long)t.pixels_acquired);
    (void)disconnected;
    ri_grid_free(grid);
    ri_sr4000_destroy(dev);
}

/* A camera that never comes back: each call gives up after max_reconnect_attempts
 * with a doubling, capped wait, and the device stays usable. */
static void test_reconnect_gives_up(void) {
    sleep_log log;
    ri_sr4000_config c;
    ri_sr4000 *dev = NULL;
    ri_sr4000_frame_stats s;
    ri_sr4000_totals t;
    int i;
    memset(&log, 0, sizeof log);
    c = sim_config(&log);
    c.reconnect_after_failures = 3;
    c.max_reconnect_attempts = 2;
    c.backoff_initial_ms = 10;
    c.backoff_max_ms = 40;
    if (configure("terrain=pavement disconnect=2 refuse=1000000") != 0) return;
    CHECK_OK(ri_sr4000_create(&c, &dev));
    if (dev == NULL) return;
    CHECK_OK(ri_sr4000_open_eth(dev, "10.1.2.3"));
    CHECK_OK(ri_sr4000_grab(dev, &s));
    CHECK_OK(ri_sr4000_grab(dev, &s));
    CHECK(ri_sr4000_grab(dev, &s) == RI_SR4000_ERR_NO_FRAME && s.frames_dropped == 1);
    CHECK(ri_sr4000_grab(dev, &s) == RI_SR4000_ERR_NO_FRAME);
    CHECK(ri_sr4000_grab(dev, &s) == RI_SR4000_ERR_DISCONNECTED); /* 3rd failure: reconnect, refused twice */
    CHECK(s.frames_dropped == 1 && s.reconnect_failures == 2 && s.reconnects == 0);
    CHECK(ri_sr4000_camera(dev) == NULL);
    for (i = 0; i < 3; i++) {
        CHECK(ri_sr4000_grab(dev, &s) == RI_SR4000_ERR_DISCONNECTED); /* retries straight away */
        CHECK(s.frames_dropped == 0 && s.reconnect_failures == 2);
    }
    CHECK(log.calls == 8);
    CHECK(log.ms[0] == 10 && log.ms[1] == 20 && log.ms[2] == 40 && log.ms[3] == 40 && log.ms[7] == 40);
    CHECK_OK(ri_sr4000_totals_get(dev, &t));
    CHECK(t.frames_acquired == 2 && t.frames_dropped == 3 && t.reconnect_failures == 8);
    CHECK_OK(ri_sr4000_close(dev));
    CHECK(ri_sr4000_grab(dev, &s) == RI_SR4000_ERR_NOT_OPEN);
    /* The camera comes back (a new simulated world): open works again. */
    CHECK(configure("terrain=pavement") == 0);
    CHECK_OK(ri_sr4000_open_eth(dev, "10.1.2.3"));
    CHECK_OK(ri_sr4000_grab(dev, &s));
    ri_sr4000_destroy(dev);
}

/* A bad grid is refused before a frame is spent on it. */
static void test_bad_grid(void) {
    sleep_log log;
    ri_sr4000_config c;
    ri_sr4000 *dev = NULL;
    ri_sr4000_frame_stats s;
    RiSimCounters before, after;
    double fake_storage[64];
    memset(&log, 0, sizeof log);
    memset(fake_storage, 0, sizeof fake_storage);
    c = sim_config(&log);
    if (configure("terrain=pavement") != 0) return;
    CHECK_OK(ri_sr4000_create(&c, &dev));
    if (dev == NULL) return;
    CHECK_OK(ri_sr4000_open_usb(dev, 0));
    CHECK(RiSim_GetCounters(ri_sr4000_camera(dev), NULL, &before) == 0);
    CHECK(ri_sr4000_ingest(dev, (ri_grid *)(void *)fake_storage, &s) == RI_SR4000_ERR_GRID);
    CHECK(s.ri_status == RI_STATUS_INVALID_GRID && s.pixels == 0);
    CHECK(ri_sr4000_ingest(dev, NULL, &s) == RI_SR4000_ERR_NULL_ARGUMENT);
    CHECK(RiSim_GetCounters(ri_sr4000_camera(dev), NULL, &after) == 0);
    CHECK(after.acquires == before.acquires);
    CHECK(ri_sr4000_ingest_grabbed(dev, (ri_grid *)(void *)fake_storage, &s) == RI_SR4000_ERR_NO_FRAME);
    ri_sr4000_destroy(dev);
}

typedef struct test_case {
    const char *name;
    void (*run)(void);
} test_case;

int main(int argc, char **argv) {
    static const test_case tests[] = {
        {"config and NULL arguments", test_config_and_arguments},
        {"open failures", test_open_failures},
        {"mount extrinsics", test_extrinsics},
        {"filter against the raw images", test_filter_against_raw_images},
        {"terrain ordering (paper)", test_terrain_ordering},
        {"map follows the ramp with ground-truth pose", test_map_follows_ramp},
        {"fault injection counters", test_fault_counters},
        {"reconnect gives up, bounded", test_reconnect_gives_up},
        {"bad grid", test_bad_grid},
    };
    size_t i, n = sizeof tests / sizeof tests[0];
    int passed = 0, failed = 0;
    g_quick = argc > 1 && strcmp(argv[1], "--quick") == 0;
    for (i = 0; i < n; i++) {
        int before = g_failed_checks;
        printf("%s\n", tests[i].name);
        fflush(stdout);
        tests[i].run();
        if (g_failed_checks == before) {
            passed++;
        } else {
            failed++;
            printf("  FAILED: %s\n", tests[i].name);
        }
    }
    RiSim_Reset();
    printf("sr4000: %d passed, %d failed\n", passed, failed);
    return failed == 0 ? 0 : 1;
}
