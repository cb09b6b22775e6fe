/*
 * ri_sr4000.c - MESA SwissRanger SR4000 -> ri driver shim (C99). See ri_sr4000.h.
 *
 * SPDX-License-Identifier: MIT OR Apache-2.0
 */
#if !defined(_POSIX_C_SOURCE) && (defined(__unix__) || defined(__APPLE__))
#define _POSIX_C_SOURCE 200809L /* nanosleep */
#endif

#include "ri_sr4000.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#if defined(__unix__) || defined(__APPLE__)
#include <time.h>
#define RI_SR4000_HAVE_NANOSLEEP 1
#endif

/* Marks a live device, so a pointer to anything else is rejected rather than used. */
#define DEVICE_MAGIC 0x53523430u /* "SR40" */

struct ri_sr4000 {
    uint32_t magic;
    int heap;            /* from ri_sr4000_create: free on destroy */
    int wants_open;      /* the user opened it: reconnect when the camera drops out */
    int is_eth;
    unsigned serial;
    char address[RI_SR4000_MAX_ADDRESS + 1];
    SRCAM cam;           /* NULL while closed or disconnected */
    ri_sr4000_config cfg;
    float extrinsics[16];
    unsigned consecutive_failures;
    unsigned next_backoff_ms;
    size_t n_points;
    int fresh;                  /* a grabbed frame not yet ingested */
    ri_sr4000_frame_stats last; /* its pixel counts */
    ri_sr4000_totals totals;
    /* SR_CoordTrfFlt writes all pixels here; the filter then compacts the accepted
     * ones to the front in place (write index <= read index), so one set of buffers
     * serves both and nothing is allocated per frame. */
    float x[RI_SR4000_PIXELS];
    float y[RI_SR4000_PIXELS];
    float z[RI_SR4000_PIXELS];
};

const char *ri_sr4000_status_str(ri_sr4000_status status) {
    switch (status) {
    case RI_SR4000_OK: return "success";
    case RI_SR4000_ERR_NULL_ARGUMENT: return "a required pointer argument was NULL";
    case RI_SR4000_ERR_INVALID_CONFIG: return "a driver setting is out of range (see ri_sr4000_config_check)";
    case RI_SR4000_ERR_STORAGE: return "device storage too small, misaligned, or out of memory";
    case RI_SR4000_ERR_OPEN_FAILED: return "no SR4000 answered at that USB serial / Ethernet address";
    case RI_SR4000_ERR_CAMERA_SETUP: return "the camera rejected a setting (mode, modulation, integration time, threshold)";
    case RI_SR4000_ERR_IMAGE_SIZE: return "the camera does not deliver 176 x 144 images";
    case RI_SR4000_ERR_NOT_OPEN: return "the device is not open";
    case RI_SR4000_ERR_NO_FRAME: return "the acquire failed (frame dropped); call again";
    case RI_SR4000_ERR_DISCONNECTED: return "the camera is gone and reconnecting failed; call again to retry";
    case RI_SR4000_ERR_IMAGES: return "the image list lacks the distance or confidence image (is AM_CONF_MAP set?)";
    case RI_SR4000_ERR_TRANSFORM: return "SR_CoordTrfFlt failed (frame dropped)";
    case RI_SR4000_ERR_GRID: return "ri rejected the grid or the extrinsics (see ri_status in the frame stats)";
    case RI_SR4000_ERR_ALREADY_OPEN: return "the device is already open";
    }
    return "unknown ri_sr4000_status";
}

ri_sr4000_config ri_sr4000_config_default(void) {
    ri_sr4000_config c;
    memset(&c, 0, sizeof c);
    c.acquire_mode = AM_COR_FIX_PTRN | AM_CONF_MAP | AM_DENOISE_ANF;
    c.modulation = MF_30MHz;
    c.integration_time = 30;
    c.amplitude_threshold = 50;
    c.timeout_ms = 1000;
    c.min_confidence = 0x8000;
    c.min_range_m = 0.3f;
    c.max_range_m = 4.5f;
    c.mount_x_m = 0.0f;
    c.mount_y_m = 0.0f;
    c.mount_height_m = 0.9f;
    c.roll_rad = 0.0f;
    c.pitch_rad = 0.523598776f; /* 30 degrees: see "Mount" in docs/sr4000.md */
    c.yaw_rad = 0.0f;
    c.reconnect_after_failures = 3;
    c.max_reconnect_attempts = 5;
    c.backoff_initial_ms = 50;
    c.backoff_max_ms = 2000;
    c.sleep = NULL;
    c.sleep_user = NULL;
    return c;
}

static int finite_f(float v) { return isfinite(v) ? 1 : 0; }

static int sr4000_frequency(enum ModulationFrq m) {
    return m == MF_30MHz || m == MF_15MHz || m == MF_29MHz || m == MF_31MHz || m == MF_14_5MHz ||
           m == MF_15_5MHz;
}

ri_sr4000_status ri_sr4000_config_check(const ri_sr4000_config *c, const char **out_field) {
    const char *bad = NULL;
    if (c == NULL) return RI_SR4000_ERR_NULL_ARGUMENT;
    if (!sr4000_frequency(c->modulation)) bad = "modulation (not an SR4000 frequency)";
    else if (c->timeout_ms <= 0) bad = "timeout_ms (must be > 0)";
    else if (c->min_confidence > 0 && (c->acquire_mode & AM_CONF_MAP) == 0)
        bad = "min_confidence (needs AM_CONF_MAP in acquire_mode, or set it to 0)";
    else if (!finite_f(c->min_range_m) || c->min_range_m < 0.0f) bad = "min_range_m (finite, >= 0)";
    else if (!finite_f(c->max_range_m) || !(c->max_range_m > c->min_range_m))
        bad = "max_range_m (finite, > min_range_m)";
    else if (!finite_f(c->mount_x_m) || !finite_f(c->mount_y_m) || !finite_f(c->mount_height_m))
        bad = "mount_x_m / mount_y_m / mount_height_m (finite)";
    else if (!finite_f(c->roll_rad) || !finite_f(c->pitch_rad) || !finite_f(c->yaw_rad) ||
             fabsf(c->roll_rad) > 6.3f || fabsf(c->pitch_rad) > 6.3f || fabsf(c->yaw_rad) > 6.3f)
        bad = "roll_rad / pitch_rad / yaw_rad (finite, within +-2 pi)";
    else if (c->reconnect_after_failures < 1) bad = "reconnect_after_failures (>= 1)";
    else if (c->max_reconnect_attempts < 1) bad = "max_reconnect_attempts (>= 1)";
    /* A zero first wait doubles to zero forever: every reopen would hit a dead link at
     * once. Refused rather than silently raised, so the caller's number is never changed. */
    else if (c->backoff_initial_ms < 1) bad = "backoff_initial_ms (>= 1: a zero wait never grows)";
    else if (c->backoff_initial_ms > c->backoff_max_ms) bad = "backoff_initial_ms (<= backoff_max_ms)";
    if (bad != NULL) {
        if (out_field != NULL) *out_field = bad;
        return RI_SR4000_ERR_INVALID_CONFIG;
    }
    return RI_SR4000_OK;
}

/* Camera -> vehicle: R = Rz(yaw) Ry(pitch) Rx(roll) M, t = mount, where M is the axis
 * change from the SR4000 frame (x left, y up, z forward) to the vehicle frame
 * (x forward, y left, z up): vehicle x = camera z, y = camera x, z = camera y.
 * Computed in double so the matrix ri checks for rigidity is orthonormal to float
 * precision. */
static void mount_matrix(const ri_sr4000_config *c, float m[16]) {
    static const double axes[3][3] = {{0, 0, 1}, {1, 0, 0}, {0, 1, 0}};
    double cr = cos(c->roll_rad), sr = sin(c->roll_rad);
    double cp = cos(c->pitch_rad), sp = sin(c->pitch_rad);
    double cy = cos(c->yaw_rad), sy = sin(c->yaw_rad);
    double rpy[3][3];
    int i, j, k;
    rpy[0][0] = cy * cp;
    rpy[0][1] = cy * sp * sr - sy * cr;
    rpy[0][2] = cy * sp * cr + sy * sr;
    rpy[1][0] = sy * cp;
    rpy[1][1] = sy * sp * sr + cy * cr;
    rpy[1][2] = sy * sp * cr - cy * sr;
    rpy[2][0] = -sp;
    rpy[2][1] = cp * sr;
    rpy[2][2] = cp * cr;
    for (i = 0; i < 3; i++) {
        for (j = 0; j < 3; j++) {
            double v = 0.0;
            for (k = 0; k < 3; k++) v += rpy[i][k] * axes[k][j];
            m[4 * i + j] = (float)v;
        }
    }
    m[3] = c->mount_x_m;
    m[7] = c->mount_y_m;
    m[11] = c->mount_height_m;
    m[12] = 0.0f;
    m[13] = 0.0f;
    m[14] = 0.0f;
    m[15] = 1.0f;
}

size_t ri_sr4000_storage_size(void) { return sizeof(struct ri_sr4000); }

static ri_sr4000_status place(void *storage, const ri_sr4000_config *config, int heap, ri_sr4000 **out) {
    struct ri_sr4000 *d = (struct ri_sr4000 *)storage;
    ri_sr4000_status st = ri_sr4000_config_check(config, NULL);
    if (st != RI_SR4000_OK) return st;
    /* Only the header: the buffers are written before they are read. */
    memset(d, 0, offsetof(struct ri_sr4000, x));
    d->magic = DEVICE_MAGIC;
    d->heap = heap;
    d->cfg = *config;
    d->next_backoff_ms = config->backoff_initial_ms;
    mount_matrix(config, d->extrinsics);
    *out = d;
    return RI_SR4000_OK;
}

ri_sr4000_status ri_sr4000_init(void *storage, size_t storage_size, const ri_sr4000_config *config,
                                ri_sr4000 **out_device) {
    if (storage == NULL || config == NULL || out_device == NULL) return RI_SR4000_ERR_NULL_ARGUMENT;
    if (storage_size < sizeof(struct ri_sr4000) || ((uintptr_t)storage % RI_SR4000_ALIGN) != 0)
        return RI_SR4000_ERR_STORAGE;
    return place(storage, config, 0, out_device);
}

ri_sr4000_status ri_sr4000_create(const ri_sr4000_config *config, ri_sr4000 **out_device) {
    void *mem;
    ri_sr4000_status st;
    if (config == NULL || out_device == NULL) return RI_SR4000_ERR_NULL_ARGUMENT;
    st = ri_sr4000_config_check(config, NULL);
    if (st != RI_SR4000_OK) return st;
    mem = malloc(sizeof(struct ri_sr4000));
    if (mem == NULL) return RI_SR4000_ERR_STORAGE;
    st = place(mem, config, 1, out_device);
    if (st != RI_SR4000_OK) free(mem);
    return st;
}

static int live(const ri_sr4000 *d) { return d != NULL && d->magic == DEVICE_MAGIC; }

static void close_camera(ri_sr4000 *d) {
    if (d->cam != NULL) {
        (void)SR_Close(d->cam);
        d->cam = NULL;
    }
}

void ri_sr4000_destroy(ri_sr4000 *device) {
    if (!live(device)) return;
    close_camera(device);
    device->wants_open = 0;
    device->magic = 0;
    if (device->heap) free(device);
}

/* Opens the remembered address and sends every setting; closes again on failure. */
static ri_sr4000_status open_and_configure(ri_sr4000 *d) {
    SRCAM cam = NULL;
    const ri_sr4000_config *c = &d->cfg;
    int n = d->is_eth ? SR_OpenETH(&cam, d->address) : SR_OpenUSB(&cam, d->serial);
    if (n <= 0 || cam == NULL) return RI_SR4000_ERR_OPEN_FAILED;
    if (SR_GetRows(cam) != RI_SR4000_ROWS || SR_GetCols(cam) != RI_SR4000_COLS) {
        (void)SR_Close(cam);
        return RI_SR4000_ERR_IMAGE_SIZE;
    }
    SR_SetTimeout(cam, c->timeout_ms);
    if (SR_SetMode(cam, c->acquire_mode) < 0 || SR_SetModulationFrequency(cam, c->modulation) < 0 ||
        SR_SetIntegrationTime(cam, c->integration_time) < 0 ||
        SR_SetAmplitudeThreshold(cam, c->amplitude_threshold) < 0) {
        (void)SR_Close(cam);
        return RI_SR4000_ERR_CAMERA_SETUP;
    }
    d->cam = cam;
    d->consecutive_failures = 0;
    return RI_SR4000_OK;
}

static ri_sr4000_status open_common(ri_sr4000 *d) {
    ri_sr4000_status st = open_and_configure(d);
    if (st == RI_SR4000_OK) {
        d->wants_open = 1;
        d->next_backoff_ms = d->cfg.backoff_initial_ms;
    }
    return st;
}

ri_sr4000_status ri_sr4000_open_usb(ri_sr4000 *device, unsigned serial) {
    if (device == NULL) return RI_SR4000_ERR_NULL_ARGUMENT;
    if (!live(device)) return RI_SR4000_ERR_STORAGE;
    if (device->wants_open) return RI_SR4000_ERR_ALREADY_OPEN;
    device->is_eth = 0;
    device->serial = serial;
    device->address[0] = '\0';
    return open_common(device);
}

ri_sr4000_status ri_sr4000_open_eth(ri_sr4000 *device, const char *address) {
    size_t len;
    if (device == NULL || address == NULL) return RI_SR4000_ERR_NULL_ARGUMENT;
    if (!live(device)) return RI_SR4000_ERR_STORAGE;
    if (device->wants_open) return RI_SR4000_ERR_ALREADY_OPEN;
    len = strlen(address);
    if (len == 0 || len > RI_SR4000_MAX_ADDRESS) return RI_SR4000_ERR_INVALID_CONFIG;
    memcpy(device->address, address, len + 1);
    device->is_eth = 1;
    device->serial = 0;
    return open_common(device);
}

ri_sr4000_status ri_sr4000_close(ri_sr4000 *device) {
    if (device == NULL) return RI_SR4000_ERR_NULL_ARGUMENT;
    if (!live(device)) return RI_SR4000_ERR_STORAGE;
    close_camera(device);
    device->wants_open = 0;
    device->n_points = 0;
    device->fresh = 0;
    return RI_SR4000_OK;
}

static void platform_sleep(unsigned ms) {
#ifdef RI_SR4000_HAVE_NANOSLEEP
    struct timespec ts;
    ts.tv_sec = (time_t)(ms / 1000u);
    ts.tv_nsec = (long)(ms % 1000u) * 1000000L;
    while (nanosleep(&ts, &ts) != 0) {
        /* interrupted by a signal: sleep the rest */
    }
#else
    (void)ms; /* no portable sleep in C99: give a sleep hook in the config */
#endif
}

/* Close, then up to max_reconnect_attempts reopen attempts, each after a wait that
 * doubles from backoff_initial_ms up to backoff_max_ms. The wait carries over between
 * calls while the camera stays away, so a vehicle loop does not hammer a dead link. */
static ri_sr4000_status reconnect(ri_sr4000 *d, ri_sr4000_frame_stats *s) {
    unsigned attempt;
    close_camera(d);
    for (attempt = 0; attempt < d->cfg.max_reconnect_attempts; attempt++) {
        unsigned wait = d->next_backoff_ms;
        ri_sr4000_status st;
        if (wait > 0) {
            if (d->cfg.sleep != NULL) d->cfg.sleep(d->cfg.sleep_user, wait);
            else platform_sleep(wait);
            d->totals.backoff_ms += wait;
        }
        d->next_backoff_ms = wait > d->cfg.backoff_max_ms / 2u ? d->cfg.backoff_max_ms : 2u * wait;
        st = open_and_configure(d);
        if (st == RI_SR4000_OK) {
            s->reconnects++;
            d->totals.reconnects++;
            d->next_backoff_ms = d->cfg.backoff_initial_ms;
            return RI_SR4000_OK;
        }
        s->reconnect_failures++;
        d->totals.reconnect_failures++;
    }
    return RI_SR4000_ERR_DISCONNECTED;
}

static void count_drop(ri_sr4000 *d, ri_sr4000_frame_stats *s) {
    s->frames_dropped++;
    d->totals.frames_dropped++;
    d->consecutive_failures++;
}

static const unsigned short *find_image(ImgEntry *list, int n, enum ImgType type) {
    int k;
    for (k = 0; k < n; k++) {
        if (list[k].imgType == type && list[k].dataType == DT_USHORT && list[k].data != NULL &&
            (size_t)list[k].width * list[k].height == RI_SR4000_PIXELS)
            return (const unsigned short *)list[k].data;
    }
    return NULL;
}

/* Keeps the trustworthy pixels, compacting them to the front of x, y, z. */
static void filter_frame(ri_sr4000 *d, const unsigned short *dist, const unsigned short *conf,
                         ri_sr4000_frame_stats *s) {
    const float min2 = d->cfg.min_range_m * d->cfg.min_range_m;
    const float max2 = d->cfg.max_range_m * d->cfg.max_range_m;
    const unsigned short min_conf = d->cfg.min_confidence;
    size_t i, k = 0;
    for (i = 0; i < RI_SR4000_PIXELS; i++) {
        unsigned short w = dist[i];
        float px, py, pz, r2;
        if (w == 0) { /* the camera's own rejection (amplitude threshold, no return) */
            s->rejected_no_return++;
            continue;
        }
        if ((w & 0x3u) != 0) { /* flag bits: saturation / ambient light overload */
            s->rejected_flagged++;
            continue;
        }
        if (conf != NULL && conf[i] < min_conf) { /* weak return: noisy, or folded back */
            s->rejected_low_confidence++;
            continue;
        }
        px = d->x[i];
        py = d->y[i];
        pz = d->z[i];
        if (!finite_f(px) || !finite_f(py) || !finite_f(pz)) {
            s->rejected_non_finite++;
            continue;
        }
        r2 = px * px + py * py + pz * pz;
        if (!(r2 >= min2 && r2 <= max2)) {
            s->rejected_out_of_range++;
            continue;
        }
        d->x[k] = px;
        d->y[k] = py;
        d->z[k] = pz;
        k++;
    }
    s->accepted = (uint32_t)k;
    s->pixels = RI_SR4000_PIXELS;
    d->n_points = k;
}

static ri_sr4000_status grab(ri_sr4000 *d, ri_sr4000_frame_stats *s) {
    ImgEntry *list = NULL;
    const unsigned short *dist, *conf = NULL;
    int n, rc;
    ri_sr4000_status st;
    d->n_points = 0;
    d->fresh = 0;
    if (!d->wants_open) return RI_SR4000_ERR_NOT_OPEN;
    if (d->cam == NULL) { /* disconnected earlier and not back yet */
        st = reconnect(d, s);
        if (st != RI_SR4000_OK) return st;
    }
    rc = SR_Acquire(d->cam);
    if (rc <= 0) {
        count_drop(d, s);
        if (d->consecutive_failures < d->cfg.reconnect_after_failures) return RI_SR4000_ERR_NO_FRAME;
        st = reconnect(d, s);
        if (st != RI_SR4000_OK) return st;
        rc = SR_Acquire(d->cam);
        if (rc <= 0) {
            count_drop(d, s);
            return RI_SR4000_ERR_NO_FRAME;
        }
    }
    n = SR_GetImageList(d->cam, &list);
    dist = (n > 0 && list != NULL) ? find_image(list, n, IT_DISTANCE) : NULL;
    if (dist != NULL && d->cfg.min_confidence > 0) conf = find_image(list, n, IT_CONF_MAP);
    if (dist == NULL || (d->cfg.min_confidence > 0 && conf == NULL)) {
        count_drop(d, s);
        return RI_SR4000_ERR_IMAGES;
    }
    if (SR_CoordTrfFlt(d->cam, d->x, d->y, d->z, (int)sizeof(float), (int)sizeof(float),
                       (int)sizeof(float)) < 0) {
        count_drop(d, s);
        return RI_SR4000_ERR_TRANSFORM;
    }
    d->consecutive_failures = 0;
    filter_frame(d, dist, conf, s);
    d->totals.frames_acquired++;
    d->totals.pixels_acquired += s->pixels;
    d->totals.rejected_no_return += s->rejected_no_return;
    d->totals.rejected_flagged += s->rejected_flagged;
    d->totals.rejected_low_confidence += s->rejected_low_confidence;
    d->totals.rejected_out_of_range += s->rejected_out_of_range;
    d->totals.rejected_non_finite += s->rejected_non_finite;
    d->totals.accepted += s->accepted;
    d->last = *s;
    d->fresh = 1;
    return RI_SR4000_OK;
}

/* Extrinsics, then the whole frame in one ri_grid_ingest call: ri ingests all of it
 * or, on error, nothing, so a frame is never half in the grid. */
/* The caller has handed the grid the mount (ri_grid_set_extrinsics_matrix) already. */
static ri_sr4000_status ingest_fresh(ri_sr4000 *d, ri_grid *grid, ri_sr4000_frame_stats *s) {
    s->ri_status = (uint32_t)ri_grid_ingest(grid, d->x, d->y, d->z, d->n_points, sizeof(float), &s->ingest);
    if (s->ri_status != RI_STATUS_OK) return RI_SR4000_ERR_GRID;
    d->fresh = 0;
    d->totals.frames_ingested++;
    return RI_SR4000_OK;
}

ri_sr4000_status ri_sr4000_grab(ri_sr4000 *device, ri_sr4000_frame_stats *out_stats) {
    ri_sr4000_frame_stats s;
    ri_sr4000_status st;
    memset(&s, 0, sizeof s);
    if (device == NULL) st = RI_SR4000_ERR_NULL_ARGUMENT;
    else if (!live(device)) st = RI_SR4000_ERR_STORAGE;
    else st = grab(device, &s);
    if (out_stats != NULL) *out_stats = s;
    return st;
}

ri_sr4000_status ri_sr4000_ingest(ri_sr4000 *device, ri_grid *grid, ri_sr4000_frame_stats *out_stats) {
    ri_sr4000_frame_stats s;
    ri_sr4000_status st;
    memset(&s, 0, sizeof s);
    if (device == NULL || grid == NULL) {
        st = RI_SR4000_ERR_NULL_ARGUMENT;
    } else if (!live(device)) {
        st = RI_SR4000_ERR_STORAGE;
    } else {
        /* Check the grid first, so a frame is not spent on a grid that cannot take it. */
        s.ri_status = (uint32_t)ri_grid_set_extrinsics_matrix(grid, device->extrinsics);
        if (s.ri_status != RI_STATUS_OK) {
            st = RI_SR4000_ERR_GRID;
        } else {
            st = grab(device, &s);
            if (st == RI_SR4000_OK) st = ingest_fresh(device, grid, &s);
        }
    }
    if (out_stats != NULL) *out_stats = s;
    return st;
}

ri_sr4000_status ri_sr4000_ingest_grabbed(ri_sr4000 *device, ri_grid *grid, ri_sr4000_frame_stats *out_stats) {
    ri_sr4000_frame_stats s;
    ri_sr4000_status st;
    memset(&s, 0, sizeof s);
    if (device == NULL || grid == NULL) {
        st = RI_SR4000_ERR_NULL_ARGUMENT;
    } else if (!live(device)) {
        st = RI_SR4000_ERR_STORAGE;
    } else if (!device->fresh) {
        st = RI_SR4000_ERR_NO_FRAME;
    } else {
        s = device->last;
        s.frames_dropped = 0;
        s.reconnects = 0;
        s.reconnect_failures = 0;
        s.ri_status = (uint32_t)ri_grid_set_extrinsics_matrix(grid, device->extrinsics);
        st = s.ri_status == RI_STATUS_OK ? ingest_fresh(device, grid, &s) : RI_SR4000_ERR_GRID;
    }
    if (out_stats != NULL) *out_stats = s;
    return st;
}

ri_sr4000_status ri_sr4000_points(const ri_sr4000 *device, const float **out_x, const float **out_y,
                                  const float **out_z, size_t *out_n) {
    if (device == NULL || out_x == NULL || out_y == NULL || out_z == NULL || out_n == NULL)
        return RI_SR4000_ERR_NULL_ARGUMENT;
    if (!live(device)) return RI_SR4000_ERR_STORAGE;
    *out_x = device->x;
    *out_y = device->y;
    *out_z = device->z;
    *out_n = device->n_points;
    return RI_SR4000_OK;
}

ri_sr4000_status ri_sr4000_extrinsics(const ri_sr4000 *device, float out_row_major[16]) {
    if (device == NULL || out_row_major == NULL) return RI_SR4000_ERR_NULL_ARGUMENT;
    if (!live(device)) return RI_SR4000_ERR_STORAGE;
    memcpy(out_row_major, device->extrinsics, sizeof device->extrinsics);
    return RI_SR4000_OK;
}

ri_sr4000_status ri_sr4000_totals_get(const ri_sr4000 *device, ri_sr4000_totals *out) {
    if (device == NULL || out == NULL) return RI_SR4000_ERR_NULL_ARGUMENT;
    if (!live(device)) return RI_SR4000_ERR_STORAGE;
    *out = device->totals;
    return RI_SR4000_OK;
}

SRCAM ri_sr4000_camera(const ri_sr4000 *device) { return live(device) ? device->cam : NULL; }
