/* One command per line: "<seq> <op> [args]". Every command is answered once it is done:
 * "ok <seq> [payload]" or "err <seq> <code> <text>". Numbers are parsed in integers (no float
 * library): angles as centidegrees, speeds as tenths of a degree per second. */
#include "protocol.h"

#include "config.h"
#include "motion.h"
#include "uart.h"

const int16_t joint_lo[NSERVO] = {0, 1500, 0, 0, 0, 1000};
const int16_t joint_hi[NSERVO] = {18000, 16500, 18000, 18000, 18000, 7300};

uint16_t watchdog_frames = DEFAULT_WATCHDOG_MS / FRAME_MS;
int16_t lift[NSERVO];

void reply_ok(uint16_t seq)
{
    uart_puts("ok ");
    uart_putu(seq);
    uart_putc('\n');
}

void reply_err(uint16_t seq, uint8_t code, const char *text)
{
    uart_puts("err ");
    uart_putu(seq);
    uart_putc(' ');
    uart_putu(code);
    uart_putc(' ');
    uart_puts(text);
    uart_putc('\n');
}

static char *token(char **s)
{
    while (**s == ' ')
        (*s)++;
    if (!**s)
        return 0;
    char *t = *s;
    while (**s && **s != ' ')
        (*s)++;
    if (**s)
        *(*s)++ = 0;
    return t;
}

/* Unsigned decimal up to 65535; returns 0 on anything else. */
static uint8_t parse_u16(const char *t, uint16_t *out)
{
    uint32_t v = 0;
    if (!t || !*t)
        return 0;
    for (; *t; t++) {
        if (*t < '0' || *t > '9')
            return 0;
        v = v * 10 + (uint32_t)(*t - '0');
        if (v > 65535u)
            return 0;
    }
    *out = (uint16_t)v;
    return 1;
}

/* [-]ddddd[.dd] → hundredths (brushbot/robot/sim/device.py::_cdeg is the same parser). */
static uint8_t parse_cdeg(const char *t, int16_t *out)
{
    uint8_t neg = 0, whole = 0, frac = 0;
    int32_t v = 0;
    if (!t)
        return 0;
    if (*t == '-') {
        neg = 1;
        t++;
    }
    for (; *t >= '0' && *t <= '9'; t++, whole++)
        v = v * 10 + (*t - '0');
    if (!whole || whole > 5)
        return 0;
    v *= 100;
    if (*t == '.') {
        t++;
        if (*t >= '0' && *t <= '9') {
            v += 10 * (*t++ - '0');
            frac++;
        }
        if (*t >= '0' && *t <= '9') {
            v += *t++ - '0';
            frac++;
        }
    }
    if (*t || v > 32767)
        return 0;
    *out = (int16_t)(neg ? -v : v);
    return 1;
}

static void status(uint16_t seq)
{
    uart_puts("ok ");
    uart_putu(seq);
    uart_puts(motion_held ? " hold" : (motion_moving || motion_queued ? " move" : " idle"));
    for (uint8_t i = 0; i < NSERVO; i++) {
        uart_putc(' ');
        uart_putcdeg(motion_pos[i]);
    }
    uart_putc(' ');
    uart_putu(motion_last_done);
    uart_putc('\n');
}

static uint8_t parse_six(char **s, int16_t *v)
{
    for (uint8_t i = 0; i < NSERVO; i++)
        if (!parse_cdeg(token(s), &v[i]))
            return 0;
    return 1;
}

static void move(uint16_t seq, char *s)
{
    int16_t to[NSERVO], speed;
    uint16_t prev = 0;
    char *after;
    if (!parse_six(&s, to) || !parse_cdeg(token(&s), &speed) || ((after = token(&s)) && !parse_u16(after, &prev))
        || token(&s)) {
        reply_err(seq, ERR_SYNTAX, "bad number");
        return;
    }
    if (seq == motion_last_done || motion_recent(seq)) { /* a retransmission of a finished move */
        reply_ok(seq);
        return;
    }
    if (motion_pending(seq)) /* still running or queued: its ok comes when it is done */
        return;
    if (prev && prev != motion_last_accepted) { /* the move it follows never arrived: resend both */
        reply_err(seq, ERR_ORDER, "out of order");
        return;
    }
    if (motion_held) {
        reply_err(seq, ERR_HELD, "held");
        return;
    }
    for (uint8_t i = 0; i < NSERVO; i++) {
        if (to[i] < joint_lo[i] || to[i] > joint_hi[i]) {
            reply_err(seq, ERR_RANGE, "joint out of range");
            return;
        }
    }
    speed /= 10; /* tenths of deg/s */
    if (speed < 10 || speed > 3600) {
        reply_err(seq, ERR_RANGE, "speed 1..360");
        return;
    }
    if (!motion_push(to, (uint16_t)speed, seq))
        reply_err(seq, ERR_BUSY, "queue full");
}

void protocol_line(char *line)
{
    char *s = line;
    uint16_t seq;
    char *t = token(&s);
    if (!t)
        return;
    if (!parse_u16(t, &seq) || seq == 0) {
        reply_err(0, ERR_SYNTAX, "syntax");
        return;
    }
    char *op = token(&s);
    if (!op || op[1]) {
        reply_err(seq, op ? ERR_UNKNOWN : ERR_SYNTAX, op ? "unknown command" : "syntax");
        return;
    }
    switch (op[0]) {
    case 'V':
        uart_puts("ok ");
        uart_putu(seq);
        uart_puts(" brushbot-braccio fw=" FW_VERSION " proto=" PROTO_VERSION "\n");
        break;
    case '?':
        status(seq);
        break;
    case 'M':
        move(seq, s);
        break;
    case 'H':
        motion_held = 1;
        reply_ok(seq);
        break;
    case 'R':
        motion_held = 0;
        reply_ok(seq);
        break;
    case 'W': {
        uint16_t ms;
        if (!parse_u16(token(&s), &ms) || token(&s)) {
            reply_err(seq, ERR_SYNTAX, "bad number");
        } else if (ms != 0 && (ms < 50 || ms > 60000u)) {
            reply_err(seq, ERR_RANGE, "watchdog 0 or 50..60000 ms");
        } else {
            watchdog_frames = ms / FRAME_MS;
            reply_ok(seq);
        }
        break;
    }
    case 'L': {
        int16_t v[NSERVO];
        if (!parse_six(&s, v) || token(&s)) {
            reply_err(seq, ERR_SYNTAX, "bad number");
            break;
        }
        for (uint8_t i = 0; i < NSERVO; i++) {
            if (v[i] > 9000 || v[i] < -9000) {
                reply_err(seq, ERR_RANGE, "lift over 90 deg");
                return;
            }
        }
        for (uint8_t i = 0; i < NSERVO; i++)
            lift[i] = v[i];
        reply_ok(seq);
        break;
    }
    default:
        reply_err(seq, ERR_UNKNOWN, "unknown command");
    }
}
