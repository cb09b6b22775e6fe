/*
 * Throughput of ri_grid_ingest from C, for SR4000-sized frames (176 x 144 points) in
 * the three layouts, against a plain C reference loop doing the same work (rigid
 * transform, binning, float Welford update) in the same run. `make bench-ffi`.
 */
#define _POSIX_C_SOURCE 200112L
#include "ri.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#define W 176
#define H 144
#define N (W * H)
#define COLS 25
#define ROWS 20

typedef struct { float x, y, z, pad; } pcl_point;
typedef struct { unsigned n; float shift, mean, m2; } ref_cell;

static double now_s(void)
{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

/* The reference: what ri does per point, written plainly in C. */
static void ref_ingest(ref_cell *cells, const float m[12], const float *x, const float *y,
                       const float *z, size_t n, size_t stride)
{
    size_t i;
    for (i = 0; i < n; i++) {
        float px, py, pz, mx, my, mz, fx, fy, d;
        ref_cell *c;
        memcpy(&px, (const char *)x + i * stride, 4);
        memcpy(&py, (const char *)y + i * stride, 4);
        memcpy(&pz, (const char *)z + i * stride, 4);
        if (!(isfinite(px) && isfinite(py) && isfinite(pz))) continue;
        mx = m[0] * px + m[1] * py + m[2] * pz + m[3];
        my = m[4] * px + m[5] * py + m[6] * pz + m[7];
        mz = m[8] * px + m[9] * py + m[10] * pz + m[11];
        fx = mx / 0.2f;
        fy = (my + 2.0f) / 0.2f;
        if (!(fx >= 0.0f && fy >= 0.0f && fx < COLS && fy < ROWS)) continue;
        c = &cells[(unsigned)fy * COLS + (unsigned)fx];
        if (c->n == 0) c->shift = mz;
        c->n++;
        d = (mz - c->shift) - c->mean;
        c->mean += d / (float)c->n;
        c->m2 += d * ((mz - c->shift) - c->mean);
    }
}

int main(int argc, char **argv)
{
    int frames = argc > 1 ? atoi(argv[1]) : 400, f, k;
    float *planar = malloc(3 * N * sizeof(float)), *xyz = malloc(3 * N * sizeof(float));
    pcl_point *pcl = malloc(N * sizeof(pcl_point));
    ref_cell *ref = calloc(COLS * ROWS, sizeof(ref_cell));
    ri_config cfg = ri_config_default();
    ri_grid *g = NULL;
    ri_ingest_stats st;
    /* SR4000 camera frame (x left, y up, z forward) -> vehicle (x forward, y left, z up),
     * mounted 0.1 m forward and 0.6 m up. */
    const float mount[16] = {0, 0, 1, 0.1f, 1, 0, 0, 0, 0, 1, 0, 0.6f, 0, 0, 0, 1};
    float m12[12];
    const char *names[4] = {"ri planar (stride 4)", "ri interleaved (stride 12)",
                            "ri pcl PointXYZ (stride 16)", "plain C reference (stride 12)"};
    int i;
    unsigned long long accepted = 0;
    if (!planar || !xyz || !pcl || !ref) return 1;
    memcpy(m12, mount, sizeof m12);
    /* Rows of camera points on ground 0.6 m below, 0.5-5 m ahead, with a ~1 cm ripple. */
    for (i = 0; i < N; i++) {
        float u = (float)(i % W) / W - 0.5f, v = (float)(i / W) / H;
        float zc = 0.5f + 4.5f * v, xc = 3.0f * u, yc = -0.6f + 0.01f * sinf(37.0f * (float)i);
        planar[i] = xc; planar[N + i] = yc; planar[2 * N + i] = zc;
        xyz[3 * i] = xc; xyz[3 * i + 1] = yc; xyz[3 * i + 2] = zc;
        pcl[i].x = xc; pcl[i].y = yc; pcl[i].z = zc; pcl[i].pad = 0;
    }
    if (ri_grid_new(COLS, ROWS, &cfg, 0.0f, -2.0f, &g) != RI_STATUS_OK) return 1;
    if (ri_grid_set_extrinsics_matrix(g, mount) != RI_STATUS_OK) return 1;
    printf("bench-ffi: %d frames of %d points (SR4000 176 x 144), %d x %d grid of 0.2 m\n",
           frames, N, COLS, ROWS);
    for (k = 0; k < 4; k++) {
        double t0, dt;
        ri_grid_clear(g);
        memset(ref, 0, COLS * ROWS * sizeof *ref);
        t0 = now_s();
        for (f = 0; f < frames; f++) {
            if (k == 0) ri_grid_ingest(g, planar, planar + N, planar + 2 * N, N, 4, &st);
            else if (k == 1) ri_grid_ingest(g, xyz, xyz + 1, xyz + 2, N, 12, &st);
            else if (k == 2) ri_grid_ingest(g, &pcl[0].x, &pcl[0].y, &pcl[0].z, N, 16, &st);
            else ref_ingest(ref, m12, xyz, xyz + 1, xyz + 2, N, 12);
            if (k < 3) accepted += st.accepted;
        }
        dt = now_s() - t0;
        printf("  %-30s %7.2f ns/point  %6.1f Mpoints/s  %7.1f frames/s\n", names[k],
               1e9 * dt / ((double)frames * N), (double)frames * N / dt / 1e6, frames / dt);
    }
    printf("  (accepted per frame: %llu)\n", accepted / (3ULL * (unsigned long long)frames));
    ri_grid_free(g);
    free(planar); free(xyz); free(pcl); free(ref);
    return 0;
}
