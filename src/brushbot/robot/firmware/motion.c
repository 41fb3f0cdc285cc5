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
uint16_t motion_last_accepted;
uint16_t motion_idle_since;

static int16_t start[NSERVO], target[NSERVO];
static uint16_t frames, frame;

struct queued_move {
    int16_t to[NSERVO];
    uint16_t speed10, seq;
};
static struct queued_move queue[MOTION_QUEUE];
static uint8_t q_head;
uint8_t motion_queued;
#define RECENT 8
static uint16_t recent[RECENT]; /* numbers of the last completed host moves */
static uint8_t recent_i;

void motion_init(const int16_t *boot)
{
    for (uint8_t i = 0; i < NSERVO; i++)
        motion_pos[i] = boot[i];
    motion_moving = 0;
    motion_held = 0;
    motion_last_done = 0;
    motion_last_accepted = 0;
    motion_queued = 0;
    for (uint8_t i = 0; i < RECENT; i++)
        recent[i] = 0;
}

uint8_t motion_push(const int16_t *to, uint16_t speed10, uint16_t seq)
{
    if (motion_queued >= MOTION_QUEUE)
        return 0;
    struct queued_move *m = &queue[(uint8_t)(q_head + motion_queued) % MOTION_QUEUE];
    for (uint8_t i = 0; i < NSERVO; i++)
        m->to[i] = to[i];
    m->speed10 = speed10;
    m->seq = seq;
    motion_queued++;
    motion_last_accepted = seq;
    return 1;
}

uint8_t motion_pending(uint16_t seq)
{
    if (motion_moving && motion_seq == seq)
        return 1;
    for (uint8_t k = 0; k < motion_queued; k++)
        if (queue[(uint8_t)(q_head + k) % MOTION_QUEUE].seq == seq)
            return 1;
    return 0;
}

uint8_t motion_recent(uint16_t seq)
{
    for (uint8_t i = 0; i < RECENT; i++)
        if (recent[i] == seq)
            return 1;
    return 0;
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
    if (!motion_moving) {
        if (!motion_queued || motion_held)
            return 0;
        struct queued_move *m = &queue[q_head];
        q_head = (uint8_t)((q_head + 1) % MOTION_QUEUE);
        motion_queued--;
        motion_start(m->to, m->speed10, m->seq); /* and take its first step in this frame */
    }
    if (motion_held && motion_seq != 0)
        return 0;
    frame++;
    for (uint8_t i = 0; i < NSERVO; i++)
        motion_pos[i] = (int16_t)(start[i] + (int32_t)(target[i] - start[i]) * frame / frames);
    servo_write(motion_pos);
    if (frame < frames)
        return 0;
    motion_moving = 0;
    motion_idle_since = servo_frames;
    if (motion_seq != 0) {
        motion_last_done = motion_seq;
        recent[recent_i] = motion_seq;
        recent_i = (uint8_t)((recent_i + 1) % RECENT);
    }
    return motion_seq;
}
