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
extern uint16_t motion_last_accepted; /* last host move queued, running or done */
extern uint16_t motion_idle_since; /* frame the last move ended */

/* Host moves wait in a small queue (like grbl's planner buffer): the next starts in the frame
 * after the previous one ends, so a stroke's waypoints follow each other without a dwell. */
#define MOTION_QUEUE 4

void motion_init(const int16_t *boot);
void motion_start(const int16_t *target, uint16_t speed10, uint16_t seq);
/* Queue a host move; 0 when the queue is full. */
uint8_t motion_push(const int16_t *target, uint16_t speed10, uint16_t seq);
/* Whether a move with this number is running or waiting (its ok comes when it is done). */
uint8_t motion_pending(uint16_t seq);
/* Whether it finished recently (a retransmission: acknowledge again, never move again). */
uint8_t motion_recent(uint16_t seq);
extern uint8_t motion_queued; /* moves waiting behind the running one */
/* Advance one frame; returns the sequence number of a host move that just finished, else 0. */
uint16_t motion_frame(void);

#endif
