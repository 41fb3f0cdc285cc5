/* UART: a 128-byte receive ring filled by the RX interrupt, so moves never lose input. */
#include <avr/interrupt.h>
#include <avr/io.h>

#include "servo.h"
#include "uart.h"

#define RX_SIZE 128u
static volatile uint8_t rx_buf[RX_SIZE];
static volatile uint8_t rx_head, rx_tail;
volatile uint16_t uart_last_rx;

ISR(USART_RX_vect)
{
    uint8_t c = UDR0;
    uint8_t next = (uint8_t)((rx_head + 1) % RX_SIZE);
    if (next != rx_tail) {
        rx_buf[rx_head] = c;
        rx_head = next;
    }
    uart_last_rx = servo_frames;
}

void uart_init(void)
{
    UCSR0A = _BV(U2X0);
    UBRR0 = 16; /* 115200 baud at 16 MHz with U2X (2.1 % error, as the Arduino core does) */
    UCSR0B = _BV(RXEN0) | _BV(TXEN0) | _BV(RXCIE0);
    UCSR0C = _BV(UCSZ01) | _BV(UCSZ00);
}

int16_t uart_getc(void)
{
    if (rx_head == rx_tail)
        return -1;
    uint8_t c = rx_buf[rx_tail];
    rx_tail = (uint8_t)((rx_tail + 1) % RX_SIZE);
    return c;
}

void uart_putc(char c)
{
    while (!(UCSR0A & _BV(UDRE0)))
        ;
    UDR0 = (uint8_t)c;
}

void uart_puts(const char *s)
{
    while (*s)
        uart_putc(*s++);
}

void uart_putu(uint16_t v)
{
    char b[6];
    uint8_t n = 0;
    do {
        b[n++] = (char)('0' + v % 10);
        v /= 10;
    } while (v);
    while (n)
        uart_putc(b[--n]);
}

void uart_putcdeg(int16_t cdeg)
{
    if (cdeg < 0) {
        uart_putc('-');
        cdeg = (int16_t)-cdeg;
    }
    uart_putu((uint16_t)cdeg / 100);
    uart_putc('.');
    uint8_t f = (uint8_t)((uint16_t)cdeg % 100);
    uart_putc((char)('0' + f / 10));
    uart_putc((char)('0' + f % 10));
}
