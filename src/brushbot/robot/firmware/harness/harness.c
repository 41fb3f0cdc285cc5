/* simavr harness: runs the real firmware ELF and bridges its UART to stdin/stdout.
 *
 * Bytes from stdin reach the UART at the pace of a 115200-baud line; UART output goes to stdout.
 * Lines starting with '!' are for the harness itself:
 *   !pulses  print "#pulses t0 … t5": the last measured pulse width of each servo pin, in 0.5 us
 *   !pin12   print "#pin12 <level> <edges>": the soft-start pin's level and edge count
 *   !soft    print "#soft <end_us> <n1> <high1> <low1> <n2> <high2> <low2>": when pin 12 went high
 *            for good (from its first rise), and the pulse count and mean high/low widths (us)
 *            of its PWM in the first 2 s and from 2 s on
 *   !reset   reset the MCU (a board reset mid-job)
 *   !stamps  toggle starting every UART line with "@<us> ": the MCU time it began (timing tests)
 * Used by tests/test_robot_firmware.py; built with `make harness`.
 */
#include <poll.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include <simavr/avr_ioport.h>
#include <simavr/avr_uart.h>
#include <simavr/sim_avr.h>
#include <simavr/sim_elf.h>
#include <simavr/sim_irq.h>

static avr_t *avr;
static int xoff;
static char pending[8192];
static size_t pend_len, pend_pos;
static char cmd[128];
static size_t cmd_len;
static int in_cmd, line_start = 1;

static const char ch_port[6] = {'B', 'B', 'B', 'D', 'D', 'D'};
static const int ch_bit[6] = {3, 2, 1, 6, 5, 3};
static uint64_t rise[6];
static uint64_t width[6];
static int pin12_level, pin12_edges;
static int stamps, out_line_start = 1;
static uint64_t p12_first, p12_rise, p12_fall, p12_n[2], p12_high[2], p12_low[2];

static void uart_out(struct avr_irq_t *irq, uint32_t value, void *param)
{
    (void)irq;
    (void)param;
    if (stamps && out_line_start)
        printf("@%llu ", (unsigned long long)(avr->cycle / 16));
    putchar((int)value);
    out_line_start = value == '\n';
    if (value == '\n')
        fflush(stdout);
}

static void on_xon(struct avr_irq_t *irq, uint32_t value, void *param)
{
    (void)irq, (void)value, (void)param;
    xoff = 0;
}

static void on_xoff(struct avr_irq_t *irq, uint32_t value, void *param)
{
    (void)irq, (void)value, (void)param;
    xoff = 1;
}

static void on_pin(struct avr_irq_t *irq, uint32_t value, void *param)
{
    (void)irq;
    int ch = (int)(intptr_t)param;
    if (value)
        rise[ch] = avr->cycle;
    else if (rise[ch])
        width[ch] = avr->cycle - rise[ch];
}

static void on_pin12(struct avr_irq_t *irq, uint32_t value, void *param)
{
    (void)irq, (void)param;
    if ((int)value == pin12_level)
        return;
    pin12_edges++;
    pin12_level = (int)value;
    uint64_t now = avr->cycle;
    if (value) {
        if (!p12_first)
            p12_first = now;
        else if (p12_fall > p12_rise) { /* a whole period: high rise..fall, low fall..now */
            int w = p12_rise - p12_first >= 2 * 16000000ull;
            p12_n[w]++;
            p12_high[w] += p12_fall - p12_rise;
            p12_low[w] += now - p12_fall;
        }
        p12_rise = now;
    } else {
        p12_fall = now;
    }
}

static void harness_command(const char *line)
{
    if (!strcmp(line, "!pulses")) {
        printf("#pulses");
        for (int i = 0; i < 6; i++)
            printf(" %llu", (unsigned long long)(width[i] / 8)); /* 16 MHz cycles → 0.5 us ticks */
        printf("\n");
    } else if (!strcmp(line, "!pin12")) {
        printf("#pin12 %d %d\n", pin12_level, pin12_edges);
    } else if (!strcmp(line, "!soft")) {
        printf("#soft %llu", (unsigned long long)((p12_rise - p12_first) / 16));
        for (int w = 0; w < 2; w++) {
            uint64_t n = p12_n[w] ? p12_n[w] : 1;
            printf(" %llu %.1f %.1f", (unsigned long long)p12_n[w], p12_high[w] / 16.0 / n, p12_low[w] / 16.0 / n);
        }
        printf("\n");
    } else if (!strcmp(line, "!stamps")) {
        stamps = !stamps;
    } else if (!strcmp(line, "!reset")) {
        avr_reset(avr);
        pend_len = pend_pos = 0;
    }
    fflush(stdout);
}

/* Move stdin bytes into the pending buffer; '!' lines are handled here, others go to the MCU. */
static int poll_stdin(void)
{
    struct pollfd p = {0, POLLIN, 0};
    if (poll(&p, 1, 0) <= 0)
        return 1;
    char buf[512];
    ssize_t n = read(0, buf, sizeof buf);
    if (n <= 0)
        return 0;
    for (ssize_t i = 0; i < n; i++) {
        char c = buf[i];
        if (line_start && c == '!')
            in_cmd = 1;
        line_start = c == '\n';
        if (in_cmd) {
            if (c == '\n') {
                cmd[cmd_len] = 0;
                harness_command(cmd);
                cmd_len = 0;
                in_cmd = 0;
            } else if (cmd_len < sizeof cmd - 1) {
                cmd[cmd_len++] = c;
            }
            continue;
        }
        if (pend_pos == pend_len)
            pend_pos = pend_len = 0;
        if (pend_len < sizeof pending)
            pending[pend_len++] = c;
    }
    return 1;
}

int main(int argc, char **argv)
{
    if (argc != 2) {
        fprintf(stderr, "usage: %s firmware.elf\n", argv[0]);
        return 2;
    }
    elf_firmware_t fw;
    memset(&fw, 0, sizeof fw);
    if (elf_read_firmware(argv[1], &fw)) {
        fprintf(stderr, "cannot read %s\n", argv[1]);
        return 1;
    }
    avr = avr_make_mcu_by_name("atmega328p");
    if (!avr)
        return 1;
    avr_init(avr);
    avr->frequency = 16000000;
    avr_load_firmware(avr, &fw);
    avr->log = 0;

    uint32_t flags = 0;
    avr_ioctl(avr, AVR_IOCTL_UART_SET_FLAGS('0'), &flags); /* no console echo, no poll sleep */
    avr_irq_register_notify(avr_io_getirq(avr, AVR_IOCTL_UART_GETIRQ('0'), UART_IRQ_OUTPUT), uart_out, 0);
    avr_irq_register_notify(avr_io_getirq(avr, AVR_IOCTL_UART_GETIRQ('0'), UART_IRQ_OUT_XON), on_xon, 0);
    avr_irq_register_notify(avr_io_getirq(avr, AVR_IOCTL_UART_GETIRQ('0'), UART_IRQ_OUT_XOFF), on_xoff, 0);
    for (int i = 0; i < 6; i++)
        avr_irq_register_notify(avr_io_getirq(avr, AVR_IOCTL_IOPORT_GETIRQ(ch_port[i]), ch_bit[i]), on_pin,
                                (void *)(intptr_t)i);
    avr_irq_register_notify(avr_io_getirq(avr, AVR_IOCTL_IOPORT_GETIRQ('B'), 4), on_pin12, 0);
    avr_irq_t *input = avr_io_getirq(avr, AVR_IOCTL_UART_GETIRQ('0'), UART_IRQ_INPUT);

    uint64_t next_poll = 0, next_byte = 0;
    for (;;) {
        int state = avr_run(avr);
        if (state == cpu_Done || state == cpu_Crashed) {
            fprintf(stderr, "mcu stopped (state %d)\n", state);
            return 1;
        }
        if (avr->cycle >= next_poll) {
            next_poll = avr->cycle + 4000; /* every 0.25 ms of MCU time */
            if (!poll_stdin())
                return 0;
        }
        if (pend_pos < pend_len && !xoff && avr->cycle >= next_byte) {
            avr_raise_irq(input, (uint8_t)pending[pend_pos++]);
            next_byte = avr->cycle + 1389; /* one 10-bit character at 115200 baud */
        }
    }
}
