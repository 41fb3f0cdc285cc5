/* brushbot Braccio firmware: pins, versions and limits shared by every file. */
#ifndef BB_CONFIG_H
#define BB_CONFIG_H

#include <stdint.h>

#define FW_VERSION "1.1.0"
#define PROTO_VERSION "2"

#define NSERVO 6
/* Timer1 at F_CPU/8: one tick is 0.5 us; a servo frame is 20 ms. */
#define FRAME_TICKS 40000u
#define FRAME_MS 20u

/* Error codes (mirrored in brushbot/robot/protocol.py). */
#define ERR_SYNTAX 1
#define ERR_UNKNOWN 2
#define ERR_RANGE 3
#define ERR_HELD 4
#define ERR_BUSY 5
#define ERR_TOOLONG 6
#define ERR_ORDER 7

#define MAX_LINE 96
#define DEFAULT_WATCHDOG_MS 5000u
#define LIFT_SPEED10 300 /* tenths of deg/s for the watchdog's brush lift */
/* Largest change of the leading joint's step from one frame to the next, cdeg per frame per frame
 * (24 is 600 deg/s^2); also the largest jump of any joint's speed at a corner between moves. */
#define MAX_ACCEL 24

/* Joint limits in centidegrees: base, shoulder, elbow, wrist, wrist rotation, gripper. */
extern const int16_t joint_lo[NSERVO];
extern const int16_t joint_hi[NSERVO];

#endif
