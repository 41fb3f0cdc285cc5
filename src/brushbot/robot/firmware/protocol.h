/* Protocol command handling (its version: PROTO_VERSION in config.h; docs/ROBOT.md). */
#ifndef BB_PROTOCOL_H
#define BB_PROTOCOL_H

#include <stdint.h>

extern uint16_t watchdog_frames;
extern int16_t lift[6];

void protocol_line(char *line);
void reply_ok(uint16_t seq);
void reply_err(uint16_t seq, uint8_t code, const char *text);

#endif
