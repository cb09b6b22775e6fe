/*
 * Fault soak of the SR4000 driver: N simulated frames (10 000 in `make soak`, fewer in
 * `make test`) with random faults — dropped frames, timeouts, disconnects with refused
 * reopens, street-light bursts, garbage distance words, NaN/inf coordinates, flagged
 * and rejected pixels — through ri_sr4000.c + the simulated libmesasr + libri.a.
 * Built and run under ASan/UBSan and under valgrind by mk/sr4000.mk.
 *
 *   soak_sr4000 FRAMES [SEED]
 *
 * Checked against independent references:
 *   - every call returns OK, NO_FRAME or DISCONNECTED, never anything else;
 *   - each delivered frame's filter counts are recomputed here from the raw images
 *     (distance, confidence) and the coordinates SR_CoordTrfFlt gives;
 *   - whole or nothing: after an OK call the grid (cleared before it) holds exactly the
 *     accepted points; after a failed call it holds none;
 *   - the totals equal the sums of the per-call stats, and agree with the simulator's
 *     ground-truth counters (frames, acquires, drops + timeouts + disconnects, opens,
 *     refused opens, non-finite pixels);
 *   - every reconnect wait is within [backoff_initial_ms, backoff_max_ms];
 *   - every fault kind happened at least once.
 * A leak or memory error is the sanitizers' and valgrind's to report.
 *
 * SPDX-License-Identifier: MIT OR Apache-2.0
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "ri.h"
#include "ri_sim_mesasr.h"
#include "ri_sr4000.h"

static unsigned long g_failed;

#define CHECK(cond)                                                                    \
    do {                                                                               \
        if (!(cond)) {                                                                 \
            if (g_failed < 20)                                                         \
                fprintf(stderr, "  %s:%d: check failed: %s\n", __FILE__, __LINE__, #cond); \
            g_failed++;                                                                \
        }                                                                              \
    } while (0)

typedef struct sleep_log {
    unsigned long calls, out_of_bounds;
    unsigned long long total_ms;
} sleep_log;

#define BACKOFF_MIN_MS 5u
#define BACKOFF_MAX_MS 40u

static void record_sleep(void *user, unsigned ms) {
    sleep_log *log = (sleep_log *)user;
    log->calls++;
    log->total_ms += ms;
    if (ms < BACKOFF_MIN_MS || ms > BACKOFF_MAX_MS) log->out_of_bounds++;
}

/* The driver's filter, recomputed from the raw images (see test_sr4000.c). */
typedef struct filter_counts {
    unsigned no_return, flagged, low_conf, non_finite, out_of_range, accepted;
} filter_counts;

static filter_counts reference_filter(const unsigned short *dist, const unsigned short *conf,
                                      const float *xyz, float min_r, float max_r) {
    filter_counts c = {0, 0, 0, 0, 0, 0};
    size_t i;
    for (i = 0; i < RI_SR4000_PIXELS; i++) {
        float x = xyz[3 * i], y = xyz[3 * i + 1], z = xyz[3 * i + 2], r2;
        if (dist[i] == 0) c.no_return++;
        else if ((dist[i] & 3u) != 0) c.flagged++;
        else if (conf != NULL && conf[i] < 0x8000u) c.low_conf++;
        else if (!isfinite(x) || !isfinite(y) || !isfinite(z)) c.non_finite++;
        else {
            r2 = x * x + y * y + z * z;
            if (!(r2 >= min_r * min_r && r2 <= max_r * max_r)) c.out_of_range++;
            else c.accepted++;
        }
    }
    return c;
}

static int soak(unsigned long frames, unsigned long seed) {
    char spec[256];
    sleep_log log;
    ri_sr4000_config c = ri_sr4000_config_default();
    ri_sr4000 *dev = NULL;
    ri_grid *grid = NULL;
    ri_config rc = ri_config_default();
    ri_sr4000_frame_stats s;
    ri_sr4000_totals t;
    RiSimCounters sim;
    float *xyz = (float *)malloc(3 * sizeof(float) * RI_SR4000_PIXELS);
    uint32_t *counts = NULL;
    size_t cells = 0, needed = 0;
    unsigned long disconnect_every, i, ok = 0, no_frame = 0, disconnected = 0, filter_mismatch = 0;
    unsigned long long sum_pixels = 0, sum_accepted = 0, sum_dropped = 0, sum_reconnects = 0;
    unsigned long long sum_refused = 0, sum_non_finite = 0, sum_ingested = 0;
    memset(&log, 0, sizeof log);
    if (xyz == NULL) return 1;

    c.mount_height_m = 0.9f;
    c.pitch_rad = 30.0f * 3.14159265f / 180.0f;
    c.min_range_m = 0.5f;
    c.max_range_m = 4.0f;
    c.reconnect_after_failures = 2;
    c.max_reconnect_attempts = 3;
    c.backoff_initial_ms = BACKOFF_MIN_MS;
    c.backoff_max_ms = BACKOFF_MAX_MS;
    c.sleep = record_sleep;
    c.sleep_user = &log;
    /* Fault rates per frame slot; a disconnect every 150 frames after each open (fewer in
     * short runs), with two refused reopens, so reconnects both fail and succeed. */
    /* Short runs (valgrind) disconnect more often, so every fault kind still happens. */
    disconnect_every = frames / 15 < 5 ? 5 : frames / 15 > 150 ? 150 : frames / 15;
    snprintf(spec, sizeof spec,
             "terrain=roots seed=%lu drop=0.05 timeout=0.03 disconnect=%lu refuse=2 burst=0.1 "
             "burst_radius=12 garbage=0.05 nan=0.1",
             seed, disconnect_every);
    if (RiSim_Configure(spec) != 0) {
        free(xyz);
        return 1;
    }
    CHECK(ri_grid_new(24, 24, &rc, 0.5f, -3.0f, &grid) == RI_STATUS_OK);
    CHECK(ri_sr4000_create(&c, &dev) == RI_SR4000_OK);
    cells = 24 * 24;
    counts = (uint32_t *)malloc(cells * sizeof *counts);
    if (dev == NULL || grid == NULL || counts == NULL) {
        free(xyz);
        free(counts);
        ri_grid_free(grid);
        ri_sr4000_destroy(dev);
        return 1;
    }
    CHECK(ri_sr4000_open_usb(dev, 0) == RI_SR4000_OK);

    for (i = 0; i < frames; i++) {
        ri_sr4000_status st;
        unsigned long long in_grid = 0;
        size_t k;
        CHECK(ri_grid_clear(grid) == RI_STATUS_OK);
        st = ri_sr4000_ingest(dev, grid, &s);
        CHECK(ri_grid_copy_counts(grid, counts, cells, &needed) == RI_STATUS_OK);
        for (k = 0; k < cells; k++) in_grid += counts[k];
        CHECK(s.pixels == s.accepted + s.rejected_no_return + s.rejected_flagged + s.rejected_low_confidence +
                              s.rejected_out_of_range + s.rejected_non_finite);
        if (st == RI_SR4000_OK) {
            ImgEntry *list = NULL;
            const unsigned short *dist = NULL, *conf = NULL;
            int images, j;
            filter_counts ref;
            ok++;
            CHECK(s.pixels == RI_SR4000_PIXELS);
            CHECK(s.ingest.points_in == s.accepted);
            CHECK(s.ingest.points_in == s.ingest.non_finite + s.ingest.out_of_grid + s.ingest.cell_full +
                                            s.ingest.accepted);
            CHECK(in_grid == s.ingest.accepted); /* the whole frame, once */
            sum_ingested += s.ingest.accepted;
            images = SR_GetImageList(ri_sr4000_camera(dev), &list);
            for (j = 0; j < images; j++) {
                if (list[j].imgType == IT_DISTANCE) dist = (const unsigned short *)list[j].data;
                if (list[j].imgType == IT_CONF_MAP) conf = (const unsigned short *)list[j].data;
            }
            CHECK(dist != NULL && conf != NULL);
            CHECK(SR_CoordTrfFlt(ri_sr4000_camera(dev), xyz, xyz + 1, xyz + 2, 12, 12, 12) == 0);
            if (dist != NULL && conf != NULL) {
                ref = reference_filter(dist, conf, xyz, c.min_range_m, c.max_range_m);
                if (ref.no_return != s.rejected_no_return || ref.flagged != s.rejected_flagged ||
                    ref.low_conf != s.rejected_low_confidence || ref.non_finite != s.rejected_non_finite ||
                    ref.out_of_range != s.rejected_out_of_range || ref.accepted != s.accepted)
                    filter_mismatch++;
            }
        } else if (st == RI_SR4000_ERR_NO_FRAME || st == RI_SR4000_ERR_DISCONNECTED) {
            if (st == RI_SR4000_ERR_NO_FRAME) no_frame++;
            else disconnected++;
            CHECK(s.pixels == 0 && s.accepted == 0 && s.ingest.points_in == 0);
            CHECK(in_grid == 0); /* nothing half-ingested */
        } else {
            fprintf(stderr, "  frame %lu: unexpected status %s\n", i, ri_sr4000_status_str(st));
            g_failed++;
        }
        sum_pixels += s.pixels;
        sum_accepted += s.accepted;
        sum_non_finite += s.rejected_non_finite;
        sum_dropped += s.frames_dropped;
        sum_reconnects += s.reconnects;
        sum_refused += s.reconnect_failures;
    }

    CHECK(ri_sr4000_totals_get(dev, &t) == RI_SR4000_OK);
    CHECK(RiSim_GetCounters(NULL, "usb:0", &sim) == 0);
    CHECK(filter_mismatch == 0);
    /* Totals are the sums of the per-call stats. */
    CHECK(t.pixels_acquired == sum_pixels && t.accepted == sum_accepted);
    CHECK(t.rejected_non_finite == sum_non_finite);
    CHECK(t.frames_acquired == ok && t.frames_ingested == ok);
    CHECK(t.frames_dropped == sum_dropped && t.reconnects == sum_reconnects && t.reconnect_failures == sum_refused);
    CHECK(t.pixels_acquired == t.accepted + t.rejected_no_return + t.rejected_flagged + t.rejected_low_confidence +
                                   t.rejected_out_of_range + t.rejected_non_finite);
    /* ... and agree with the simulator's ground truth. */
    CHECK(sim.frames == t.frames_acquired);
    CHECK(sim.acquires == t.frames_acquired + t.frames_dropped);
    CHECK(sim.dropped + sim.timeouts + sim.disconnected == t.frames_dropped);
    CHECK(sim.opens == 1 + t.reconnects);
    CHECK(sim.opens_refused == t.reconnect_failures);
    CHECK(sim.nan_pixels == t.rejected_non_finite);
    /* Bounded backoff: every wait in range, and the total is what the driver reports. */
    CHECK(log.out_of_bounds == 0);
    CHECK(log.calls == t.reconnects + t.reconnect_failures);
    CHECK(log.total_ms == t.backoff_ms);
    /* Every fault kind happened (or this soak proves little). A short run (the one
     * under valgrind, which checks memory and the identities) may miss a rare kind. */
    if (frames >= 500) {
        CHECK(sim.dropped > 0 && sim.timeouts > 0 && sim.disconnected > 0);
        CHECK(sim.burst_frames > 0 && sim.garbage_frames > 0 && sim.nan_pixels > 0);
        CHECK(t.reconnects > 0 && t.reconnect_failures > 0 && no_frame > 0);
        CHECK(t.rejected_flagged > 0 && t.rejected_no_return > 0 && t.rejected_low_confidence > 0);
    }

    printf("soak: %lu calls -> %lu frames ingested whole, %lu no frame, %lu disconnected; sim: %llu dropped, "
           "%llu timeouts, %llu while disconnected, %llu opens (%llu refused), %llu burst frames, %llu garbage "
           "frames (%llu px), %llu NaN/inf px; driver: %llu reconnects, %llu refused, %llu ms backoff; "
           "%llu accepted, %llu in grids, %llu non-finite, %llu flagged, %llu no return, %llu low confidence, "
           "%llu out of range\n",
           frames, ok, no_frame, disconnected, (unsigned long long)sim.dropped, (unsigned long long)sim.timeouts,
           (unsigned long long)sim.disconnected, (unsigned long long)sim.opens,
           (unsigned long long)sim.opens_refused, (unsigned long long)sim.burst_frames,
           (unsigned long long)sim.garbage_frames, (unsigned long long)sim.garbage_pixels,
           (unsigned long long)sim.nan_pixels, (unsigned long long)t.reconnects,
           (unsigned long long)t.reconnect_failures, (unsigned long long)t.backoff_ms,
           (unsigned long long)t.accepted, sum_ingested, (unsigned long long)t.rejected_non_finite,
           (unsigned long long)t.rejected_flagged, (unsigned long long)t.rejected_no_return,
           (unsigned long long)t.rejected_low_confidence, (unsigned long long)t.rejected_out_of_range);
    free(xyz);
    free(counts);
    ri_grid_free(grid);
    ri_sr4000_destroy(dev);
    RiSim_Reset();
    return g_failed == 0 ? 0 : 1;
}

int main(int argc, char **argv) {
    unsigned long frames = argc > 1 ? strtoul(argv[1], NULL, 10) : 1000;
    unsigned long seed = argc > 2 ? strtoul(argv[2], NULL, 10) : 11;
    int rc;
    if (frames == 0) {
        fprintf(stderr, "usage: soak_sr4000 FRAMES [SEED]\n");
        return 2;
    }
    rc = soak(frames, seed);
    printf("soak: %s (%lu failed checks)\n", rc == 0 ? "1 passed, 0 failed" : "0 passed, 1 failed", g_failed);
    return rc;
}
