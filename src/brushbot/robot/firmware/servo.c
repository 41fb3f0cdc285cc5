/* Servo pulses, Arduino Servo-library style but with 0.5 us resolution.
 *
 * Timer1 runs in CTC mode at F_CPU/8. The compare interrupt raises one servo pin, schedules its
 * fall after the pulse width, then moves to the next servo; after the sixth a gap fills the
 * 20 ms frame. Pulse widths are copied at the start of each frame, so a frame never mixes old
 * and new widths. Pins (Braccio shield): base D11, shoulder D10, elbow D9, wrist D6,
 * wrist rotation D5, gripper D3.
 */
#include <avr/interrupt.h>
#include <avr/io.h>
#include <util/atomic.h>

#include "config.h"
#include "servo.h"

#define TICK0 1088u /* 544 us */
#define TICK_SPAN 3712u /* (2400 - 544) us * 2 */
/* Ticks between a pulse's falling edge and the next one's rising edge inside the ISR (measured
 * in simavr, tests/test_robot_firmware.py): the period is stretched by it so widths are exact. */
#define RISE_LAG 4
/* Servo 0 follows the frame gap, whose ISR path to the rising edge is shorter. */
#define CH0_LEAD 2

static volatile uint8_t *const servo_port[NSERVO] = {&PORTB, &PORTB, &PORTB, &PORTD, &PORTD, &PORTD};
static const uint8_t servo_mask[NSERVO] = {_BV(3), _BV(2), _BV(1), _BV(6), _BV(5), _BV(3)};

static volatile uint16_t pending[NSERVO];
static uint16_t live[NSERVO];
static uint8_t channel = NSERVO;
volatile uint16_t servo_frames;

uint16_t servo_cdeg_to_ticks(int16_t cdeg)
{
    /* Same integer rounding as brushbot/robot/servo.py: (cdeg * 3712 + 9000) / 18000. */
    return TICK0 + (uint16_t)(((int32_t)cdeg * TICK_SPAN + 9000) / 18000);
}

ISR(TIMER1_COMPA_vect)
{
    /* Pin edges come first so every pulse starts and ends at the same offset into the ISR. */
    uint8_t ch = channel;
    if (ch < NSERVO)
        *servo_port[ch] &= (uint8_t)~servo_mask[ch];
    if (++ch > NSERVO) {
        ch = 0;
        live[0] = pending[0];
    }
    if (ch < NSERVO) {
        *servo_port[ch] |= servo_mask[ch];
        OCR1A = live[ch] - 1 + RISE_LAG - (ch == 0 ? CH0_LEAD : 0);
    } else {
        uint16_t used = 0;
        for (uint8_t i = 0; i < NSERVO; i++)
            used += live[i];
        OCR1A = FRAME_TICKS - used - 1;
    }
    channel = ch;
    if (ch == 0) {
        for (uint8_t i = 1; i < NSERVO; i++)
            live[i] = pending[i];
        servo_frames++;
    }
}

void servo_write(const int16_t *cdeg)
{
    uint16_t t[NSERVO];
    for (uint8_t i = 0; i < NSERVO; i++)
        t[i] = servo_cdeg_to_ticks(cdeg[i]);
    ATOMIC_BLOCK(ATOMIC_RESTORESTATE) {
        for (uint8_t i = 0; i < NSERVO; i++)
            pending[i] = t[i];
    }
}

uint16_t servo_now(void)
{
    uint16_t f;
    ATOMIC_BLOCK(ATOMIC_RESTORESTATE) { f = servo_frames; }
    return f;
}

void servo_init(const int16_t *cdeg)
{
    servo_write(cdeg);
    DDRB |= _BV(1) | _BV(2) | _BV(3);
    DDRD |= _BV(3) | _BV(5) | _BV(6);
    TCCR1A = 0;
    TCCR1B = _BV(WGM12) | _BV(CS11); /* CTC on OCR1A, clk/8 */
    OCR1A = 1000;
    TIMSK1 = _BV(OCIE1A);
}
