/* A stand-in for InterSense's isense shared library, for tests: the same C API and structure
 * layouts (isense.h 4.237 with -DSTANDIN_LAYOUT=4, the 2002 header with -DSTANDIN_LAYOUT=3),
 * producing a synthetic InertiaCube3 at 180 Hz, so imubench's ctypes binding runs for real.
 *
 * Motion (degrees, t in seconds since ISD_OpenTracker, on CLOCK_MONOTONIC):
 *   yaw = 40 sin(2 pi 0.2 t), pitch = 20 sin(2 pi 0.3 t), roll = 10 sin(2 pi 0.5 t)
 * Environment knobs: ISENSE_STANDIN_SILENT_AFTER_S and ISENSE_STANDIN_SILENT_FOR_S (no
 * samples in that window), ISENSE_STANDIN_LOST_EVERY (every Nth sample has tracking lost).
 * ISD_OpenTracker on port 99 fails, as with no tracker attached.
 * standin_offsets() lists sizeof and offsetof of every structure field, for the layout test.
 */
#include <math.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#ifndef STANDIN_LAYOUT
#define STANDIN_LAYOUT 4
#endif
#ifndef STANDIN_VERSION
#define STANDIN_VERSION 4.237f
#endif

typedef unsigned int DWORD;
typedef int LONG;
typedef int Bool;
typedef unsigned short WORD;
typedef unsigned char BYTE;
typedef void *Hwnd;
typedef int ISD_TRACKER_HANDLE;

#define ISD_MAX_STATIONS 8
#define ISD_MAX_BUTTONS 8
#define ISD_MAX_CHANNELS 10
#define ISD_MAX_AUX_INPUTS 4
#define ISD_ICUBE3 11

typedef struct {
    float LibVersion; DWORD TrackerType; DWORD TrackerModel; DWORD Port; DWORD RecordsPerSec; float KBitsPerSec;
    DWORD SyncState; float SyncRate; DWORD SyncPhase; DWORD Interface; DWORD UltTimeout; DWORD UltVolume;
    DWORD dwReserved4; float FirmwareRev; float fReserved2; float fReserved3; float fReserved4;
    Bool LedEnable; Bool bReserved2; Bool bReserved3; Bool bReserved4;
} ISD_TRACKER_INFO_TYPE;

typedef struct {
    DWORD ID; Bool State; Bool Compass; LONG InertiaCube; DWORD Enhancement; DWORD Sensitivity; DWORD Prediction;
    DWORD AngleFormat; Bool TimeStamped; Bool GetInputs; Bool GetEncoderData; BYTE CompassCompensation;
    BYTE ImuShockSuppression; BYTE UrmRejectionFactor; BYTE bReserved2; DWORD CoordFrame; DWORD AccelSensitivity;
#if STANDIN_LAYOUT == 4
    float fReserved1; float fReserved2; float TipOffset[3]; float fReserved3;
    Bool GetCameraData; Bool GetAuxInputs; Bool GetCovarianceData; Bool GetExtendedData;
#else
    DWORD dwReserved3; DWORD dwReserved4; float TipOffset[3]; float fReserved4;
    Bool GetCameraData; Bool GetAuxInputs; Bool GetCovarianceData; Bool bReserved4;
#endif
} ISD_STATION_INFO_TYPE;

typedef struct {
    BYTE TrackingStatus; BYTE NewData; BYTE CommIntegrity; BYTE BatteryState;
    float Euler[3]; float Quaternion[4]; float Position[3]; float TimeStamp; float StillTime; float BatteryLevel;
    float CompassYaw; Bool ButtonState[ISD_MAX_BUTTONS]; short AnalogData[ISD_MAX_CHANNELS];
    BYTE AuxInputs[ISD_MAX_AUX_INPUTS]; float AngularVelBodyFrame[3]; float AngularVelNavFrame[3];
    float AccelBodyFrame[3]; float AccelNavFrame[3]; float VelocityNavFrame[3]; float AngularVelRaw[3];
#if STANDIN_LAYOUT == 4
    BYTE MeasQuality; BYTE bReserved2; BYTE bReserved3; BYTE bReserved4;
    DWORD TimeStampSeconds; DWORD TimeStampMicroSec; DWORD OSTimeStampSeconds; DWORD OSTimeStampMicroSec;
    float Reserved[56]; float MagBodyFrame[3];
#else
    DWORD Reserved[64];
#endif
} ISD_STATION_DATA_TYPE;

typedef struct { ISD_STATION_DATA_TYPE Station[ISD_MAX_STATIONS]; } ISD_TRACKING_DATA_TYPE;

/* ---- one tracker ---- */
#define RATE_HZ 180.0
static int g_open = 0;
static double g_t0 = 0.0;
static long g_generated = 0;          /* samples produced so far */
static ISD_STATION_DATA_TYPE g_last;  /* the newest sample */
static int g_last_read = -1;          /* index of the newest sample returned without the ring buffer */
static ISD_STATION_DATA_TYPE *g_ring = NULL;
static DWORD g_cap = 0, g_head = 0, g_tail = 0, g_count = 0;
static int g_ring_on = 0;
static ISD_STATION_INFO_TYPE g_station;

static double now_s(void) {
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return ts.tv_sec + ts.tv_nsec * 1e-9;
}

static double env_or(const char *name, double fallback) {
    const char *v = getenv(name);
    return v ? atof(v) : fallback;
}

static void rotate_t(const double q[4], const double v[3], float out[3]) { /* R(q)^T v: earth -> body */
    double w = q[0], x = q[1], y = q[2], z = q[3];
    double r[3][3] = {{1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)},
                      {2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)},
                      {2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)}};
    for (int i = 0; i < 3; i++) out[i] = (float)(r[0][i] * v[0] + r[1][i] * v[1] + r[2][i] * v[2]);
}

static void make_sample(long k, ISD_STATION_DATA_TYPE *s) {
    double t = k / RATE_HZ, d2r = M_PI / 180.0;
    double yaw = 40 * sin(2 * M_PI * 0.2 * t), pitch = 20 * sin(2 * M_PI * 0.3 * t), roll = 10 * sin(2 * M_PI * 0.5 * t);
    double cy = cos(yaw * d2r / 2), sy = sin(yaw * d2r / 2), cp = cos(pitch * d2r / 2), sp = sin(pitch * d2r / 2);
    double cr = cos(roll * d2r / 2), sr = sin(roll * d2r / 2);
    double q[4] = {cy * cp * cr + sy * sp * sr, cy * cp * sr - sy * sp * cr, cy * sp * cr + sy * cp * sr, sy * cp * cr - cy * sp * sr};
    double g[3] = {0, 0, -9.80665};
    long lost_every = (long)env_or("ISENSE_STANDIN_LOST_EVERY", 0);
    memset(s, 0, sizeof(*s));
    s->TrackingStatus = (lost_every > 0 && k % lost_every == lost_every - 1) ? 0 : 255;
    s->CommIntegrity = 100;
    s->Euler[0] = (float)yaw; s->Euler[1] = (float)pitch; s->Euler[2] = (float)roll;
    for (int i = 0; i < 4; i++) s->Quaternion[i] = (float)q[i];
    s->TimeStamp = (float)t;
    rotate_t(q, g, s->AccelBodyFrame);
#if STANDIN_LAYOUT == 4
    s->TimeStampSeconds = (DWORD)(k / 180);
    s->TimeStampMicroSec = (DWORD)llround((t - (double)(k / 180)) * 1e6);
    double b[3] = {0.2, 0.0, 0.4}; /* gauss, NED */
    rotate_t(q, b, s->MagBodyFrame);
#endif
}

static void generate(void) { /* produce every sample due by now */
    long due = (long)floor((now_s() - g_t0) * RATE_HZ) + 1;
    double after = env_or("ISENSE_STANDIN_SILENT_AFTER_S", -1), len = env_or("ISENSE_STANDIN_SILENT_FOR_S", 0);
    for (; g_generated < due; g_generated++) {
        double t = g_generated / RATE_HZ;
        if (after >= 0 && t >= after && t < after + len) continue;
        make_sample(g_generated, &g_last);
        if (g_ring_on && g_cap > 0) {
            g_ring[g_head] = g_last;
            g_head = (g_head + 1) % g_cap;
            if (g_count == g_cap) g_tail = (g_tail + 1) % g_cap; else g_count++;
        }
    }
}

ISD_TRACKER_HANDLE ISD_OpenTracker(Hwnd hParent, DWORD commPort, Bool infoScreen, Bool verbose) {
    (void)hParent; (void)infoScreen; (void)verbose;
    if (commPort == 99 || g_open) return -1;
    g_open = 1; g_t0 = now_s(); g_generated = 0; g_last_read = -1; g_ring_on = 0; g_count = g_head = g_tail = 0;
    memset(&g_last, 0, sizeof(g_last));
    memset(&g_station, 0, sizeof(g_station));
    g_station.ID = 1; g_station.State = 1; g_station.AngleFormat = 1;
    return 1;
}

Bool ISD_CloseTracker(ISD_TRACKER_HANDLE h) { if (h != 1 || !g_open) return 0; g_open = 0; g_ring_on = 0; return 1; }

Bool ISD_GetTrackerConfig(ISD_TRACKER_HANDLE h, ISD_TRACKER_INFO_TYPE *info, Bool verbose) {
    (void)verbose;
    if (h != 1 || !g_open) return 0;
    memset(info, 0, sizeof(*info));
    info->LibVersion = (float)env_or("ISENSE_STANDIN_VERSION", STANDIN_VERSION);
    info->TrackerType = 1; info->TrackerModel = ISD_ICUBE3; info->RecordsPerSec = 180;
    return 1;
}

Bool ISD_GetStationConfig(ISD_TRACKER_HANDLE h, ISD_STATION_INFO_TYPE *st, WORD id, Bool verbose) {
    (void)verbose;
    if (h != 1 || !g_open || id != 1) return 0;
    *st = g_station;
    return 1;
}

Bool ISD_SetStationConfig(ISD_TRACKER_HANDLE h, ISD_STATION_INFO_TYPE *st, WORD id, Bool verbose) {
    (void)verbose;
    if (h != 1 || !g_open || id != 1 || st->AngleFormat != 1) return 0;
    g_station = *st;
    return 1;
}

Bool ISD_RingBufferSetup(ISD_TRACKER_HANDLE h, WORD id, ISD_STATION_DATA_TYPE *buf, DWORD samples) {
    if (h != 1 || !g_open || id != 1 || samples == 0) return 0;
    g_ring = buf; g_cap = samples; g_head = g_tail = g_count = 0;
    return 1;
}

Bool ISD_RingBufferStart(ISD_TRACKER_HANDLE h, WORD id) {
    if (h != 1 || !g_open || id != 1 || !g_ring) return 0;
    generate();
    g_ring_on = 1;
    return 1;
}

Bool ISD_RingBufferStop(ISD_TRACKER_HANDLE h, WORD id) {
    if (h != 1 || !g_open || id != 1) return 0;
    g_ring_on = 0;
    return 1;
}

Bool ISD_RingBufferQuery(ISD_TRACKER_HANDLE h, WORD id, ISD_STATION_DATA_TYPE *current, DWORD *head, DWORD *tail) {
    if (h != 1 || !g_open || id != 1) return 0;
    generate();
    if (current) *current = g_last;
    *head = g_head; *tail = g_tail;
    return 1;
}

Bool ISD_GetTrackingData(ISD_TRACKER_HANDLE h, ISD_TRACKING_DATA_TYPE *data) {
    if (h != 1 || !g_open) return 0;
    generate();
    memset(data, 0, sizeof(*data));
    if (g_ring_on) {
        if (g_count > 0) {
            data->Station[0] = g_ring[g_tail];
            data->Station[0].NewData = 1;
            g_tail = (g_tail + 1) % g_cap; g_count--;
        } else {
            data->Station[0] = g_last;
            data->Station[0].NewData = 0;
        }
    } else {
        data->Station[0] = g_last;
        data->Station[0].NewData = g_last_read != (int)g_generated;
        g_last_read = (int)g_generated;
    }
    return 1;
}

float ISD_GetTime(void) { return (float)(now_s() - g_t0); }

/* sizeof and offsetof of every field: "Struct.field=offset;" ... (for the layout test only) */
#define F(T, name, f) n += snprintf(buf + n, sizeof(buf) - n, name "." #f "=%zu;", offsetof(T, f))
const char *standin_offsets(void) {
    static char buf[8192];
    int n = 0;
    n += snprintf(buf + n, sizeof(buf) - n, "TrackerInfo=%zu;StationInfo=%zu;StationData=%zu;TrackingData=%zu;",
                  sizeof(ISD_TRACKER_INFO_TYPE), sizeof(ISD_STATION_INFO_TYPE), sizeof(ISD_STATION_DATA_TYPE),
                  sizeof(ISD_TRACKING_DATA_TYPE));
    F(ISD_TRACKER_INFO_TYPE, "TrackerInfo", LibVersion); F(ISD_TRACKER_INFO_TYPE, "TrackerInfo", KBitsPerSec);
    F(ISD_TRACKER_INFO_TYPE, "TrackerInfo", FirmwareRev); F(ISD_TRACKER_INFO_TYPE, "TrackerInfo", bReserved4);
    F(ISD_STATION_INFO_TYPE, "StationInfo", AngleFormat); F(ISD_STATION_INFO_TYPE, "StationInfo", TimeStamped);
    F(ISD_STATION_INFO_TYPE, "StationInfo", CompassCompensation); F(ISD_STATION_INFO_TYPE, "StationInfo", CoordFrame);
    F(ISD_STATION_INFO_TYPE, "StationInfo", TipOffset); F(ISD_STATION_INFO_TYPE, "StationInfo", GetCovarianceData);
    F(ISD_STATION_DATA_TYPE, "StationData", NewData); F(ISD_STATION_DATA_TYPE, "StationData", Euler);
    F(ISD_STATION_DATA_TYPE, "StationData", Quaternion); F(ISD_STATION_DATA_TYPE, "StationData", TimeStamp);
    F(ISD_STATION_DATA_TYPE, "StationData", ButtonState); F(ISD_STATION_DATA_TYPE, "StationData", AnalogData);
    F(ISD_STATION_DATA_TYPE, "StationData", AuxInputs); F(ISD_STATION_DATA_TYPE, "StationData", AngularVelBodyFrame);
    F(ISD_STATION_DATA_TYPE, "StationData", AccelBodyFrame); F(ISD_STATION_DATA_TYPE, "StationData", AngularVelRaw);
    F(ISD_STATION_DATA_TYPE, "StationData", Reserved);
#if STANDIN_LAYOUT == 4
    F(ISD_STATION_INFO_TYPE, "StationInfo", GetExtendedData);
    F(ISD_STATION_DATA_TYPE, "StationData", MeasQuality); F(ISD_STATION_DATA_TYPE, "StationData", TimeStampSeconds);
    F(ISD_STATION_DATA_TYPE, "StationData", TimeStampMicroSec); F(ISD_STATION_DATA_TYPE, "StationData", OSTimeStampMicroSec);
    F(ISD_STATION_DATA_TYPE, "StationData", MagBodyFrame);
#endif
    return buf;
}
