/* Moves are interpolated once per 20 ms frame in integers: pos = start + delta * done / dist,
 * where dist is the change of the joint that moves most and done how far it has gone. Its step
 * per frame ramps up and down by at most MAX_ACCEL (a trapezoid, as grbl's planner), and a move
 * whose successor is already queued when it starts leaves at the corner's speed instead of
 * stopping (brushbot/robot/servo.py mirrors this exactly, so the simulator paints what this
 * firmware would move). */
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
static uint16_t dist, done, top, leave;
static uint16_t step; /* the leading joint's step in the last frame: 0 when it stood still */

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

static uint16_t per_frame(uint16_t speed10)
{
    uint16_t v = (uint16_t)((speed10 + 2) / 5); /* cdeg per frame: speed * 100 * 0.02 */
    return v < 1 ? 1 : v;
}

/* Centidegrees the steps u, u - MAX_ACCEL, ... cover while still above the exit step. */
static uint32_t room(int16_t u, uint16_t exit)
{
    if (u <= (int16_t)exit)
        return 0;
    uint16_t k = (uint16_t)((u - exit + MAX_ACCEL - 1) / MAX_ACCEL);
    return (uint32_t)k * (uint16_t)u - (uint32_t)MAX_ACCEL * k * (k - 1) / 2;
}

/* The longest step (<= cap, <= left) after which the move can still slow to exit in time. */
static uint16_t max_step(uint16_t left, uint16_t exit, uint16_t cap)
{
    uint16_t lo = 1, hi = cap < left ? cap : left;
    if (hi < 1)
        hi = 1;
    while (lo < hi) {
        uint16_t mid = (uint16_t)((lo + hi + 1) / 2);
        if (mid + room((int16_t)(mid - MAX_ACCEL), exit) <= left)
            lo = mid;
        else
            hi = (uint16_t)(mid - 1);
    }
    return lo;
}

static uint16_t biggest(const int16_t *d)
{
    uint16_t m = 0;
    for (uint8_t i = 0; i < NSERVO; i++) {
        uint16_t a = (uint16_t)(d[i] < 0 ? -d[i] : d[i]);
        if (a > m)
            m = a;
    }
    return m;
}

/* The step the leading joint may carry into the next move: no joint's speed jumps by more than
 * MAX_ACCEL at the corner (grbl's junction deviation, in joint space), within both top speeds,
 * and no faster than the next move could stop from. */
static uint16_t corner(const int16_t *d_in, uint16_t speed10, const struct queued_move *next)
{
    int16_t d_out[NSERVO];
    for (uint8_t i = 0; i < NSERVO; i++)
        d_out[i] = (int16_t)(next->to[i] - target[i]);
    uint16_t da = biggest(d_in), db = biggest(d_out);
    if (!da || !db)
        return 0;
    uint32_t m = 0;
    for (uint8_t i = 0; i < NSERVO; i++) {
        int32_t x = (int32_t)d_out[i] * da - (int32_t)d_in[i] * db;
        uint32_t a = (uint32_t)(x < 0 ? -x : x);
        if (a > m)
            m = a;
    }
    uint16_t v = per_frame(speed10), nv = per_frame(next->speed10);
    if (nv < v)
        v = nv;
    if (m) {
        uint64_t j = (uint64_t)MAX_ACCEL * da * db / m;
        if (j < v)
            v = (uint16_t)j;
    }
    uint16_t stop = max_step(db, 0, nv);
    return stop < v ? stop : v;
}

void motion_start(const int16_t *to, uint16_t speed10, uint16_t seq)
{
    int16_t d[NSERVO];
    for (uint8_t i = 0; i < NSERVO; i++) {
        d[i] = (int16_t)(to[i] - motion_pos[i]);
        start[i] = motion_pos[i];
        target[i] = to[i];
    }
    dist = biggest(d);
    done = 0;
    top = per_frame(speed10);
    leave = motion_queued ? corner(d, speed10, &queue[q_head]) : 0;
    motion_seq = seq;
    motion_moving = 1;
}

uint16_t motion_frame(void)
{
    if (!motion_moving) {
        if (!motion_queued || motion_held) {
            step = 0;
            return 0;
        }
        struct queued_move *m = &queue[q_head];
        q_head = (uint8_t)((q_head + 1) % MOTION_QUEUE);
        motion_queued--;
        motion_start(m->to, m->speed10, m->seq); /* and take its first step in this frame */
    }
    if (motion_held && motion_seq != 0) {
        step = 0; /* a hold stops dead; the move ramps up again on resume */
        return 0;
    }
    if (dist) {
        uint16_t cap = (uint16_t)(step + MAX_ACCEL);
        step = max_step((uint16_t)(dist - done), leave, cap < top ? cap : top);
        done = (uint16_t)(done + step);
    } else {
        step = 0;
    }
    for (uint8_t i = 0; i < NSERVO; i++)
        motion_pos[i] = dist ? (int16_t)(start[i] + (int32_t)(target[i] - start[i]) * done / dist) : target[i];
    servo_write(motion_pos);
    if (done < dist)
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
