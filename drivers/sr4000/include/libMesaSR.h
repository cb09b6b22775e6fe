/*
 * libMesaSR.h - the subset of MESA Imaging's libmesasr API (version 1.0.14) that the
 * ri SR4000 driver uses, declared by the ri project from the published API.
 *
 * It is written to be link-compatible with MESA's libmesasr.so (same names, argument
 * and return types, enum values and ImgEntry layout), so the driver builds unchanged
 * against the real library (RI_MESASR_DIR, see docs/sr4000.md) or against the
 * simulated one in drivers/sim/mesasr. Only what the driver needs is declared.
 *
 * SPDX-License-Identifier: MIT OR Apache-2.0
 */
#ifndef RI_LIBMESASR_SUBSET_H
#define RI_LIBMESASR_SUBSET_H

#ifdef __cplusplus
extern "C" {
#endif

/** Modulation frequency (SR_SetModulationFrequency). SR4000: 30 MHz -> 5 m, 15 MHz -> 10 m. */
enum ModulationFrq {
    MF_40MHz = 0, /**< SR3000 only: 3.75 m */
    MF_30MHz,     /**< 5 m (SR4000 default) */
    MF_21MHz,     /**< SR3000 only */
    MF_20MHz,     /**< SR3000 only */
    MF_19MHz,     /**< SR3000 only */
    MF_60MHz,     /**< internal */
    MF_15MHz,     /**< 10 m */
    MF_10MHz,     /**< internal */
    MF_29MHz,     /**< 5.17 m */
    MF_31MHz,     /**< 4.84 m */
    MF_14_5MHz,   /**< 10.34 m */
    MF_15_5MHz,   /**< 9.68 m */
    MF_LAST
};
typedef enum ModulationFrq ModulationFrq;

/** Acquire-mode flags (SR_SetMode), ORed. */
enum AcquireMode {
    AM_COR_FIX_PTRN = 0x01,  /**< fixed-pattern-noise correction (always recommended) */
    AM_MEDIAN = 0x04,        /**< 3x3 median filter */
    AM_CONV_GRAY = 0x10,     /**< amplitude scaled by distance^2 */
    AM_CONF_MAP = 0x100,     /**< produce the confidence map (IT_CONF_MAP) */
    AM_SW_TRIGGER = 0x400,   /**< light source on only when an image is requested */
    AM_DENOISE_ANF = 0x800   /**< 5x5 hardware adaptive neighbourhood filter */
};

/** Image types in the list from SR_GetImageList. */
enum ImgType {
    IT_DISTANCE = 0,  /**< 0..0xFFFF = 0..unambiguous range; 2 low bits are flags; 0 = rejected */
    IT_AMPLITUDE = 1,
    IT_INTENSITY = 2,
    IT_TAP0 = 3,
    IT_TAP1 = 4,
    IT_TAP2 = 5,
    IT_TAP3 = 6,
    IT_SUM_DIFF = 7,
    IT_CONF_MAP = 8,  /**< 0xFFFF = highest confidence */
    IT_UNDEFINED = 9,
    IT_LAST = 10
};

/** Pixel data types of an image. */
enum DataType {
    DT_NONE = 0,
    DT_UCHAR,
    DT_CHAR,
    DT_USHORT,  /**< distance, amplitude and confidence are unsigned short */
    DT_SHORT,
    DT_UINT,
    DT_INT,
    DT_FLOAT,
    DT_DOUBLE
};

/** One entry of the image list (SR_GetImageList). */
typedef struct _ImgEntry {
    enum ImgType imgType;
    enum DataType dataType;
    void *data;            /**< owned by the library; valid until the next SR_Acquire / SR_Close */
    unsigned short width;
    unsigned short height;
} ImgEntry;

struct _CMesaDevice;
/** Camera handle. */
typedef struct _CMesaDevice *SRCAM;

/** Opens a USB camera (serial 0 = the first found). Returns the number of cameras opened; <= 0 on failure. */
int SR_OpenUSB(SRCAM *srCam, unsigned int serialNumber);
/** Opens an Ethernet camera by address, e.g. "192.168.1.42". Returns the number opened; <= 0 on failure. */
int SR_OpenETH(SRCAM *srCam, const char *addr);
/** Closes a camera. Negative on error. */
int SR_Close(SRCAM srCam);
/** Sets the acquire mode (ORed AcquireMode flags). Negative on error. */
int SR_SetMode(SRCAM srCam, int mode);
/** The current acquire mode. */
int SR_GetMode(SRCAM srCam);
/** Acquires a frame. Returns the bytes transferred; <= 0 on failure. */
int SR_Acquire(SRCAM srCam);
/** Rows of the images (144 on the SR4000). */
unsigned int SR_GetRows(SRCAM srCam);
/** Columns of the images (176 on the SR4000). */
unsigned int SR_GetCols(SRCAM srCam);
/** Number of images and a pointer to the library-owned list. */
int SR_GetImageList(SRCAM srCam, ImgEntry **imgEntryArray);
/**
 * Cartesian coordinates (metres, camera frame: z optical axis, y up, x left) of every
 * pixel of the last frame into x, y, z; the pitches are byte steps between consecutive
 * values (4 = planar float arrays, 12 = interleaved xyz).
 */
int SR_CoordTrfFlt(SRCAM srCam, float *x, float *y, float *z, int pitchX, int pitchY, int pitchZ);
/** Integration time 0..255 (SR4000: 0.3 ms + 0.1 ms per step). Negative on error. */
int SR_SetIntegrationTime(SRCAM srCam, unsigned char intTime);
/** Pixels with a lower amplitude get distance 0. Negative on error. */
int SR_SetAmplitudeThreshold(SRCAM srCam, unsigned short val);
/** Sets the modulation frequency (hence the unambiguous range). Negative on error. */
int SR_SetModulationFrequency(SRCAM srCam, enum ModulationFrq modFrq);
/** Timeout (ms) for every communication with the camera. */
void SR_SetTimeout(SRCAM srCam, int ms);

#ifdef __cplusplus
}
#endif

#endif /* RI_LIBMESASR_SUBSET_H */
