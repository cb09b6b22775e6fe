/*
 * ri_sim_mesasr.h - controls of the simulated libmesasr (drivers/sim/mesasr).
 *
 * The simulated libmesasr.so exports the libmesasr API subset declared in
 * drivers/sr4000/include/libMesaSR.h, backed by a simulated SR4000 (crate ri-sim),
 * plus these RiSim_* functions that a test uses to set up the simulated world and
 * to read its ground truth. A program built against MESA's real library must not
 * call them (they do not exist there).
 *
 * How a simulated camera is configured, in increasing precedence:
 *   1. ri-sim's defaults (pavement, seed 1, 1.5 m/s, 50 fps, 0.9 m, 30 deg down);
 *   2. environment variables read when a camera is first opened:
 *      RI_SIM_TERRAIN (pavement|gravel|grass|roots|step|ramp), RI_SIM_SEED,
 *      RI_SIM_FAULTS and RI_SIM_CONFIG (both key=value lists, see below);
 *   3. the last RiSim_Configure() string.
 * key=value lists: terrain, seed, speed (m/s), fps, height (m), pitch (rad),
 * pitch_deg, mount_x, mount_y, start_x (m), modulation (MHz), integration,
 * amp_threshold, mode, drop, timeout, burst, garbage (random distance words in a
 * run of rows), nan (NaN/inf coordinates on pixels that pass the driver's other
 * checks) (probabilities per frame),
 * burst_radius (px), disconnect (frames after each open, 0 = never), refuse
 * (reopens refused after a disconnect), absent (1 = no camera answers).
 * Separators: comma, semicolon or white space.
 *
 * A simulated camera is created at its first open (one per USB serial / Ethernet
 * address) and lives on across SR_Close / SR_Open — as hardware does, so a
 * reconnect continues the same drive — until RiSim_Configure or RiSim_Reset.
 *
 * SPDX-License-Identifier: MIT OR Apache-2.0
 */
#ifndef RI_SIM_MESASR_H
#define RI_SIM_MESASR_H

#include "libMesaSR.h"

#ifdef __cplusplus
extern "C" {
#endif

/** Ground-truth counters of one simulated camera (since it was created). */
typedef struct RiSimCounters {
    unsigned long long acquires;        /**< SR_Acquire calls on an open handle */
    unsigned long long frames;          /**< of which delivered a frame */
    unsigned long long dropped;         /**< failed: frame lost in transfer */
    unsigned long long timeouts;        /**< failed: timed out */
    unsigned long long disconnected;    /**< failed: camera disconnected */
    unsigned long long opens;           /**< successful opens */
    unsigned long long opens_refused;   /**< refused opens */
    unsigned long long burst_frames;    /**< delivered frames with a spurious burst */
    unsigned long long burst_pixels;    /**< pixels overwritten by bursts */
    unsigned long long garbage_frames;  /**< delivered frames with garbage distance words */
    unsigned long long garbage_pixels;  /**< pixels overwritten by garbage */
    unsigned long long nan_pixels;      /**< pixels with a NaN/inf coordinate that pass the no-return, flag and confidence checks */
} RiSimCounters;

/**
 * Forgets every simulated camera and sets the configuration for cameras opened
 * from now on (NULL or "" = defaults and environment only). Returns 0, or -1 if
 * the string is invalid (then nothing changes; a message goes to stderr).
 */
int RiSim_Configure(const char *spec);

/** Forgets every simulated camera and the RiSim_Configure string. */
void RiSim_Reset(void);

/**
 * Vehicle -> map transform (row-major 4x4) when the handle's last frame was taken.
 * Returns 0, or -1 for a NULL / unknown handle or NULL out.
 */
int RiSim_GetPose(SRCAM cam, float out_row_major[16]);

/** Camera -> vehicle transform (row-major 4x4) of the simulated mount. 0 / -1. */
int RiSim_GetExtrinsics(SRCAM cam, float out_row_major[16]);

/**
 * Ground-truth counters of the camera that the handle, or the USB serial /
 * Ethernet address (when cam is NULL: "usb:<serial>" or "eth:<address>"), refers
 * to. The camera need not be open. 0 / -1.
 */
int RiSim_GetCounters(SRCAM cam, const char *address, RiSimCounters *out);

#ifdef __cplusplus
}
#endif

#endif /* RI_SIM_MESASR_H */
