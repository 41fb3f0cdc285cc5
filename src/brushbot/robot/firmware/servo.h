/* Six servo pulses from one timer: fractional degrees as 0.5 us ticks. */
#ifndef BB_SERVO_H
#define BB_SERVO_H

#include <stdint.h>

extern volatile uint16_t servo_frames; /* counts 20 ms frames since boot */

void servo_init(const int16_t *cdeg);
void servo_write(const int16_t *cdeg);
uint16_t servo_cdeg_to_ticks(int16_t cdeg);
uint16_t servo_now(void);

#endif
