/* Synchronised joint moves: every joint starts and arrives together. */
#ifndef BB_MOTION_H
#define BB_MOTION_H

#include <stdint.h>

#include "config.h"

extern int16_t motion_pos[NSERVO]; /* commanded centidegrees right now */
extern uint8_t motion_moving;
extern uint8_t motion_held;
extern uint16_t motion_seq; /* sequence number of the running move (0: internal) */
extern uint16_t motion_last_done; /* last completed host move */
extern uint16_t motion_idle_since; /* frame the last move ended */

void motion_init(const int16_t *boot);
void motion_start(const int16_t *target, uint16_t speed10, uint16_t seq);
/* Advance one frame; returns the sequence number of a host move that just finished, else 0. */
uint16_t motion_frame(void);

#endif
