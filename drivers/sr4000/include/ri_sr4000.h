/*
 * ri_sr4000.h - MESA SwissRanger SR4000 -> ri driver shim (C99).
 *
 * Acquires frames through libmesasr (MESA's real libmesasr.so, or the simulated one
 * in drivers/sim/mesasr), filters the pixels that are not trustworthy, and feeds the
 * rest to an ri grid with the camera's mount as the grid's extrinsics:
 *
 *   SR_Acquire -> SR_CoordTrfFlt (planar float buffers, 176 x 144)
 *     -> reject: distance 0, flag bits, low confidence, out of range, non-finite
 *     -> ri_grid_set_extrinsics_matrix (camera -> vehicle) -> ri_grid_ingest (one call)
 *
 * Conventions (as include/ri.h): every function returns a status and writes its
 * outputs only on success (frame statistics are written on every return, so a caller
 * can count failures); every pointer is checked; nothing is allocated in the frame
 * loop (the device's buffers are sized 176 x 144 once, in caller memory or by
 * ri_sr4000_create). A device is not thread-safe: use one thread per device.
 *
 * Frames: camera (SR_CoordTrfFlt) z along the optical axis, y up, x left; vehicle
 * x forward, y left, z up. The mount (position, roll, pitch positive nose-down, yaw)
 * says where the camera sits on the vehicle. The vehicle -> map pose is the grid's:
 * set it with ri_grid_set_pose_* before each ingest (identity = an ego grid in the
 * vehicle frame).
 *
 * SPDX-License-Identifier: MIT OR Apache-2.0
 */
#ifndef RI_SR4000_H
#define RI_SR4000_H

#include <stddef.h>
#include <stdint.h>

#include "libMesaSR.h"
#include "ri.h"

#ifdef __cplusplus
extern "C" {
#endif

#define RI_SR4000_COLS 176
#define RI_SR4000_ROWS 144
#define RI_SR4000_PIXELS (RI_SR4000_COLS * RI_SR4000_ROWS)
/** Longest Ethernet address accepted by ri_sr4000_open_eth (bytes, without the NUL). */
#define RI_SR4000_MAX_ADDRESS 63
/** Required alignment of the memory given to ri_sr4000_init. */
#define RI_SR4000_ALIGN 16

/** Result of every call. RI_SR4000_OK (0) is success. */
typedef enum ri_sr4000_status {
    RI_SR4000_OK = 0,
    RI_SR4000_ERR_NULL_ARGUMENT = 1,   /**< a required pointer was NULL; nothing changed */
    RI_SR4000_ERR_INVALID_CONFIG = 2,  /**< a configuration field is out of range (ri_sr4000_config_check says which) */
    RI_SR4000_ERR_STORAGE = 3,         /**< storage too small, misaligned, or allocation failed */
    RI_SR4000_ERR_OPEN_FAILED = 4,     /**< SR_OpenUSB / SR_OpenETH found no camera */
    RI_SR4000_ERR_CAMERA_SETUP = 5,    /**< the camera rejected a setting (mode, frequency, ...) */
    RI_SR4000_ERR_IMAGE_SIZE = 6,      /**< the camera is not 176 x 144 */
    RI_SR4000_ERR_NOT_OPEN = 7,        /**< the device is not open */
    RI_SR4000_ERR_NO_FRAME = 8,        /**< the acquire failed (counted as dropped); call again */
    RI_SR4000_ERR_DISCONNECTED = 9,    /**< reconnecting failed max_reconnect_attempts times; call again to retry */
    RI_SR4000_ERR_IMAGES = 10,         /**< the image list lacks the distance (or, with a confidence threshold, the confidence) image */
    RI_SR4000_ERR_TRANSFORM = 11,      /**< SR_CoordTrfFlt failed (counted as dropped) */
    RI_SR4000_ERR_GRID = 12,           /**< ri rejected the grid or extrinsics; see ri_status in the frame stats */
    RI_SR4000_ERR_ALREADY_OPEN = 13    /**< the device is open already: close it first */
} ri_sr4000_status;

/** A sentence for a status (static, never NULL). */
const char *ri_sr4000_status_str(ri_sr4000_status status);

/** Sleep hook for the reconnect backoff: sleep `ms` milliseconds. */
typedef void (*ri_sr4000_sleep_fn)(void *user, unsigned ms);

/** Driver settings. Start from ri_sr4000_config_default(). */
typedef struct ri_sr4000_config {
    /* Camera settings (sent on open and on every reconnect). */
    int acquire_mode;                   /**< AM_* flags; default AM_COR_FIX_PTRN | AM_CONF_MAP | AM_DENOISE_ANF */
    enum ModulationFrq modulation;      /**< default MF_30MHz (5 m unambiguous range); MF_15MHz for 10 m */
    unsigned char integration_time;     /**< 0..255, 0.3 ms + 0.1 ms per step; default 30 (3.3 ms) */
    unsigned short amplitude_threshold; /**< in-camera: pixels below get distance 0; default 50 */
    int timeout_ms;                     /**< SR_SetTimeout; default 1000 */
    /* Pixel filter. */
    unsigned short min_confidence;      /**< reject pixels below (0 = off; needs AM_CONF_MAP); default 0x8000 */
    float min_range_m;                  /**< reject closer points (radial); default 0.3 */
    float max_range_m;                  /**< reject farther points (radial); default 4.5 */
    /* Mount: camera -> vehicle. Vehicle x forward, y left, z up, origin on the ground. */
    float mount_x_m;                    /**< camera ahead of the vehicle origin; default 0 */
    float mount_y_m;                    /**< camera left of the vehicle origin; default 0 */
    float mount_height_m;               /**< camera above the ground; default 0.9 */
    float roll_rad;                     /**< about the optical axis, positive = right side down; default 0 */
    float pitch_rad;                    /**< positive looks down; default 30 deg (0.523599): the top row then meets flat ground within the 5 m unambiguous range */
    float yaw_rad;                      /**< positive looks left; default 0 */
    /* Reconnect policy. */
    unsigned reconnect_after_failures;  /**< consecutive failed acquires before a reconnect; default 3 (>= 1) */
    unsigned max_reconnect_attempts;    /**< reopen attempts per call before RI_SR4000_ERR_DISCONNECTED; default 5 (>= 1) */
    unsigned backoff_initial_ms;        /**< wait before the first reopen; doubles per attempt; default 50 (>= 1: 0 never grows and is refused) */
    unsigned backoff_max_ms;            /**< cap on one wait; default 2000 */
    ri_sr4000_sleep_fn sleep;           /**< NULL: the platform's sleep (POSIX nanosleep; none elsewhere) */
    void *sleep_user;                   /**< passed to sleep */
} ri_sr4000_config;

/** What one ri_sr4000_ingest / ri_sr4000_grab call did.
 *  pixels = accepted + rejected_no_return + rejected_flagged + rejected_low_confidence
 *           + rejected_out_of_range + rejected_non_finite (all 0 when no frame came). */
typedef struct ri_sr4000_frame_stats {
    uint32_t pixels;                  /**< pixels acquired (RI_SR4000_PIXELS, or 0) */
    uint32_t rejected_no_return;      /**< distance word 0 (below the amplitude threshold, no return) */
    uint32_t rejected_flagged;        /**< one of the 2 low flag bits of the distance word set */
    uint32_t rejected_low_confidence; /**< confidence below min_confidence */
    uint32_t rejected_out_of_range;   /**< radial range outside [min_range_m, max_range_m] */
    uint32_t rejected_non_finite;     /**< NaN / infinite coordinates */
    uint32_t accepted;                /**< handed to ri_grid_ingest */
    uint32_t frames_dropped;          /**< failed acquires / transforms in this call */
    uint32_t reconnects;              /**< successful reconnects in this call */
    uint32_t reconnect_failures;      /**< refused reopen attempts in this call */
    uint32_t ri_status;               /**< the ri_status of the last ri call (RI_STATUS_OK = 0) */
    ri_ingest_stats ingest;           /**< what the grid did with the accepted points */
} ri_sr4000_frame_stats;

/** Running totals since ri_sr4000_init / ri_sr4000_create. */
typedef struct ri_sr4000_totals {
    uint64_t frames_acquired;
    uint64_t frames_dropped;
    uint64_t frames_ingested;
    uint64_t pixels_acquired;         /**< = frames_acquired * RI_SR4000_PIXELS */
    uint64_t rejected_no_return;
    uint64_t rejected_flagged;
    uint64_t rejected_low_confidence;
    uint64_t rejected_out_of_range;
    uint64_t rejected_non_finite;
    uint64_t accepted;
    uint64_t reconnects;
    uint64_t reconnect_failures;
    uint64_t backoff_ms;              /**< total time asked of the sleep hook */
} ri_sr4000_totals;

/** An SR4000 device (opaque). */
typedef struct ri_sr4000 ri_sr4000;

/** The defaults documented in ri_sr4000_config. */
ri_sr4000_config ri_sr4000_config_default(void);

/** RI_SR4000_OK, or RI_SR4000_ERR_INVALID_CONFIG with *out_field (if not NULL) naming
 *  the first bad field (static string). */
ri_sr4000_status ri_sr4000_config_check(const ri_sr4000_config *config, const char **out_field);

/** Bytes of storage ri_sr4000_init needs (aligned to RI_SR4000_ALIGN). */
size_t ri_sr4000_storage_size(void);

/** Places a closed device in caller memory (nothing is allocated). */
ri_sr4000_status ri_sr4000_init(void *storage, size_t storage_size, const ri_sr4000_config *config,
                                ri_sr4000 **out_device);

/** Allocates a closed device (one malloc, here, never in the frame loop). */
ri_sr4000_status ri_sr4000_create(const ri_sr4000_config *config, ri_sr4000 **out_device);

/** Closes (if open) and frees a device from ri_sr4000_create. NULL is a no-op. */
void ri_sr4000_destroy(ri_sr4000 *device);

/** Opens a USB camera by serial number (0 = the first found) and configures it. */
ri_sr4000_status ri_sr4000_open_usb(ri_sr4000 *device, unsigned serial);

/** Opens an Ethernet camera by address (e.g. "192.168.1.42") and configures it. */
ri_sr4000_status ri_sr4000_open_eth(ri_sr4000 *device, const char *address);

/** Closes the camera (idempotent). */
ri_sr4000_status ri_sr4000_close(ri_sr4000 *device);

/** One frame: acquire (reconnecting as configured), transform and filter into the
 *  device's buffers, without touching any grid. *out_stats (if not NULL) is written
 *  on every return. */
ri_sr4000_status ri_sr4000_grab(ri_sr4000 *device, ri_sr4000_frame_stats *out_stats);

/** ri_sr4000_grab, then hands the grid the mount as extrinsics and ingests the
 *  accepted points in one ri_grid_ingest call (so a frame is ingested whole or not
 *  at all). The grid's pose is left as the caller set it. */
ri_sr4000_status ri_sr4000_ingest(ri_sr4000 *device, ri_grid *grid, ri_sr4000_frame_stats *out_stats);

/** Ingests the frame of the last successful ri_sr4000_grab, once (extrinsics, then
 *  one ri_grid_ingest): for a caller that looks up the vehicle pose of a frame after
 *  acquiring it (grab, ri_grid_set_pose_*, ingest_grabbed). *out_stats repeats the
 *  grab's pixel counts and adds the ingest's. RI_SR4000_ERR_NO_FRAME if there is no
 *  fresh frame (none grabbed, or already ingested). */
ri_sr4000_status ri_sr4000_ingest_grabbed(ri_sr4000 *device, ri_grid *grid, ri_sr4000_frame_stats *out_stats);

/** The accepted points of the last grabbed frame, camera frame, planar (stride 4):
 *  valid until the next grab / ingest / close. */
ri_sr4000_status ri_sr4000_points(const ri_sr4000 *device, const float **out_x, const float **out_y,
                                  const float **out_z, size_t *out_n);

/** Camera -> vehicle transform (row-major 4 x 4) the driver hands to ri. */
ri_sr4000_status ri_sr4000_extrinsics(const ri_sr4000 *device, float out_row_major[16]);

/** Running totals. */
ri_sr4000_status ri_sr4000_totals_get(const ri_sr4000 *device, ri_sr4000_totals *out);

/** The libmesasr handle while open (NULL when closed), e.g. to read more images. */
SRCAM ri_sr4000_camera(const ri_sr4000 *device);

#ifdef __cplusplus
}
#endif

#endif /* RI_SR4000_H */
