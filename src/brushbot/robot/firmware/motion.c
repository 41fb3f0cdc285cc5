/* Moves are interpolated once per 20 ms frame in integers: pos = start + delta * k / n, where
 * n is set by the joint that moves most at the requested speed (brushbot/robot/servo.py mirrors
 * this exactly, so the simulator paints what this firmware would move). */
#include "motion.h"
#include "servo.h"

int16_t motion_pos[NSERVO];
uint8_t motion_moving;
uint8_t motion_held;
uint16_t motion_seq;
uint16_t motion_last_done;
uint16_t motion_idle_since;

static int16_t start[NSERVO], target[NSERVO];
static uint16_t frames, frame;

void motion_init(const int16_t *boot)
{
    for (uint8_t i = 0; i < NSERVO; i++)
        motion_pos[i] = boot[i];
    motion_moving = 0;
    motion_held = 0;
    motion_last_done = 0;
}

void motion_start(const int16_t *to, uint16_t speed10, uint16_t seq)
{
    uint16_t per_frame = (uint16_t)((speed10 + 2) / 5); /* cdeg per frame: speed * 100 * 0.02 */
    uint16_t delta = 0;
    if (per_frame < 1)
        per_frame = 1;
    for (uint8_t i = 0; i < NSERVO; i++) {
        int16_t d = (int16_t)(to[i] - motion_pos[i]);
        uint16_t a = (uint16_t)(d < 0 ? -d : d);
        if (a > delta)
            delta = a;
        start[i] = motion_pos[i];
        target[i] = to[i];
    }
    frames = (uint16_t)((delta + per_frame - 1) / per_frame);
    if (frames < 1)
        frames = 1;
    frame = 0;
    motion_seq = seq;
    motion_moving = 1;
}

uint16_t motion_frame(void)
{
    if (!motion_moving || (motion_held && motion_seq != 0))
        return 0;
    frame++;
    for (uint8_t i = 0; i < NSERVO; i++)
        motion_pos[i] = (int16_t)(start[i] + (int32_t)(target[i] - start[i]) * frame / frames);
    servo_write(motion_pos);
    if (frame < frames)
        return 0;
    motion_moving = 0;
    motion_idle_since = servo_frames;
    if (motion_seq != 0)
        motion_last_done = motion_seq;
    return motion_seq;
}
