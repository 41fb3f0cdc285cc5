/* brushbot firmware for the TinkerKit Braccio on an Arduino Uno (ATmega328P, 16 MHz).
 *
 * Boot: servo pulses start at the boot pose, the shield's soft start (pin 12) brings servo power
 * up gently for 6 s, then the banner "brushbot-braccio fw=<x.y.z> proto=<n>" is sent. The main loop reads
 * command lines into a small move queue and advances motion once per 20 ms servo frame. Watchdog: if the host is silent
 * while the arm is idle for the watchdog time, the brush is lifted by the host-set lift offsets
 * and motion is held until the host sends R.
 */
#include <avr/interrupt.h>
#include <avr/io.h>
#include <util/atomic.h>
#include <util/delay.h>

#include "config.h"
#include "motion.h"
#include "protocol.h"
#include "servo.h"
#include "uart.h"

/* Upright, gripper closed on the brush (brushbot/robot/servo.py BOOT_CDEG). */
static const int16_t boot_pose[NSERVO] = {9000, 9000, 9000, 9000, 9000, 7300};

/* Software PWM on pin 12 with constant widths (the delays must be compile-time constants). */
#define SOFT_PWM(high_us, low_us)                                                                 \
    do {                                                                                          \
        PORTB |= _BV(4);                                                                          \
        _delay_us(high_us);                                                                       \
        PORTB &= (uint8_t)~_BV(4);                                                                \
        _delay_us(low_us);                                                                        \
    } while (0)

static void soft_start(void)
{
    /* The Braccio shield switches servo power with pin 12 (PB4). As the official library's
     * _softStart does: 80 us high / 450 us low until 2 s, then 75 / 430 us until 6 s, then high,
     * so the servos' inrush stays low while they settle into the boot pose. Timed by the servo
     * frame counter (20 ms frames, running already). */
    DDRB |= _BV(4);
    uint16_t t0 = servo_now();
    while ((uint16_t)(servo_now() - t0) < 2000 / FRAME_MS)
        SOFT_PWM(80, 450);
    while ((uint16_t)(servo_now() - t0) < 6000 / FRAME_MS)
        SOFT_PWM(75, 430);
    PORTB |= _BV(4);
}

static void watchdog(void)
{
    /* Armed while idle and not held; the host's R (resume) re-arms it after it fired. */
    if (motion_moving || motion_queued || motion_held || !watchdog_frames)
        return;
    uint16_t now = servo_now();
    uint16_t last;
    ATOMIC_BLOCK(ATOMIC_RESTORESTATE) { last = uart_last_rx; }
    if ((uint16_t)(now - motion_idle_since) < (uint16_t)(now - last))
        last = motion_idle_since;
    if ((uint16_t)(now - last) <= watchdog_frames)
        return;
    int16_t to[NSERVO];
    for (uint8_t i = 0; i < NSERVO; i++) {
        int16_t v = (int16_t)(motion_pos[i] + lift[i]);
        to[i] = v < joint_lo[i] ? joint_lo[i] : (v > joint_hi[i] ? joint_hi[i] : v);
    }
    uart_puts("# watchdog: host silent, brush up, hold\n");
    motion_held = 1;
    motion_start(to, LIFT_SPEED10, 0);
}

int main(void)
{
    static char line[MAX_LINE + 1];
    uint8_t len = 0, overflow = 0;
    uint16_t frame_seen;

    motion_init(boot_pose);
    servo_init(boot_pose);
    uart_init();
    sei();
    soft_start();
    /* Lines that arrived while booting were meant for the board before it reset: a move queued
     * then would start from the boot pose. Drop them; the host resends after the banner. */
    while (uart_getc() >= 0)
        ;
    uart_puts("brushbot-braccio fw=" FW_VERSION " proto=" PROTO_VERSION "\n");
    frame_seen = servo_now();
    uart_last_rx = frame_seen;
    motion_idle_since = frame_seen;

    for (;;) {
        int16_t c;
        while ((c = uart_getc()) >= 0) {
            if (c == '\n') {
                line[len] = 0;
                if (overflow)
                    reply_err(0, ERR_TOOLONG, "line too long");
                else
                    protocol_line(line);
                len = 0;
                overflow = 0;
            } else if (c != '\r') {
                if (len < MAX_LINE)
                    line[len++] = (char)c;
                else
                    overflow = 1;
            }
        }
        uint16_t now = servo_now();
        while (frame_seen != now) {
            frame_seen++;
            uint16_t done = motion_frame();
            if (done)
                reply_ok(done);
        }
        watchdog();
    }
}
