/* Interrupt-driven UART receive, polled transmit, 115200 baud 8N1. */
#ifndef BB_UART_H
#define BB_UART_H

#include <stdint.h>

extern volatile uint16_t uart_last_rx; /* frame of the last received byte (host activity) */

void uart_init(void);
int16_t uart_getc(void); /* -1 when nothing waits */
void uart_putc(char c);
void uart_puts(const char *s);
void uart_putu(uint16_t v);
void uart_putcdeg(int16_t cdeg);

#endif
