/* Runs the real ATmega2560 firmware (the ELF avr-gcc built) on simavr, with its world around it:
 *
 * - UART0 is a pseudo-terminal (see open_pty): the line "pty /dev/pts/N" on stdout says which;
 * - the STEP and DIR pins of each joint (config.h) are watched: every rising STEP edge is one step in the
 *   direction its DIR pin shows, and the harness integrates them into the joint's position, in steps;
 * - each joint's home switch (config.h) is a switch at its home position: closed while the joint is at or
 *   below home, so the firmware's homing completes where the joint really is;
 * - the bytes the firmware transmits are watched too: the pulse count when it starts each EST reply is kept.
 *
 * stdin takes commands, one a line: "dump" prints the state (see report()). End of file on stdin ends it.
 * Usage: cylplan-sim FIRMWARE.elf [START_OFFSET_STEPS]   (each joint starts that far above home; default 200)
 */
#define _GNU_SOURCE
#include <errno.h>
#include <fcntl.h>
#include <poll.h>
#include <pty.h>
#include <termios.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "sim_avr.h"
#include "sim_elf.h"
#include "avr_ioport.h"
#include "avr_uart.h"

#include "../config.h"

#define STR_(x) #x
#define LETTER(p) (STR_(p)[0])

static avr_t *avr;

static const int32_t units[4] = CYL_UNITS_PER_STEP;
static const int32_t home_wire[4] = CYL_HOME;
static const int32_t wire_lo[4] = CYL_LIMIT_LO;
static const int32_t wire_hi[4] = CYL_LIMIT_HI;
static const char step_port[4] = {LETTER(Q1_STEP_PORT), LETTER(Q2_STEP_PORT), LETTER(Q3_STEP_PORT), LETTER(Q4_STEP_PORT)};
static const int step_bit[4] = {Q1_STEP_BIT, Q2_STEP_BIT, Q3_STEP_BIT, Q4_STEP_BIT};
static const char dir_port[4] = {LETTER(Q1_DIR_PORT), LETTER(Q2_DIR_PORT), LETTER(Q3_DIR_PORT), LETTER(Q4_DIR_PORT)};
static const int dir_bit[4] = {Q1_DIR_BIT, Q2_DIR_BIT, Q3_DIR_BIT, Q4_DIR_BIT};
static const char home_port[4] = {LETTER(Q1_HOME_PORT), LETTER(Q2_HOME_PORT), LETTER(Q3_HOME_PORT), LETTER(Q4_HOME_PORT)};
static const int home_bit[4] = {Q1_HOME_BIT, Q2_HOME_BIT, Q3_HOME_BIT, Q4_HOME_BIT};

static int32_t home_steps[4], pos[4], lowest[4], highest[4];
static int step_level[4], dir_level[4], switch_level[4];
static long pulses[4], total, est_replies, at_first_est = -1;
static avr_irq_t *switch_irq[4];

/* the firmware's transmitted line, to see its EST replies */
static char tx[128];
static size_t tx_len;
static long at_line_start;
static long rx_bytes, tx_bytes;
static int pty_master = -1;

static void update_switch(int j)
{
    int closed = pos[j] <= home_steps[j];
    int level = closed ? CYL_HOME_ACTIVE_LEVEL : !CYL_HOME_ACTIVE_LEVEL;
    if (level != switch_level[j]) {
        switch_level[j] = level;
        avr_raise_irq(switch_irq[j], (uint32_t)level);
    }
}

static void on_dir(struct avr_irq_t *irq, uint32_t value, void *param)
{
    (void)irq;
    dir_level[(intptr_t)param] = value != 0;
}

static void on_step(struct avr_irq_t *irq, uint32_t value, void *param)
{
    (void)irq;
    int j = (int)(intptr_t)param;
    int level = value != 0;
    if (level && !step_level[j]) {
        int up = dir_level[j] ^ ((CYL_DIR_INVERT >> j) & 1);
        pos[j] += up ? 1 : -1;
        if (pos[j] < lowest[j])
            lowest[j] = pos[j];
        if (pos[j] > highest[j])
            highest[j] = pos[j];
        pulses[j]++;
        total++;
        update_switch(j);
    }
    step_level[j] = level;
}

static void on_tx(struct avr_irq_t *irq, uint32_t value, void *param)
{
    (void)irq;
    (void)param;
    char c = (char)value;
    tx_bytes++;
    while (write(pty_master, &c, 1) < 0 && errno == EAGAIN)
        usleep(100); /* nobody reads the pty: wait, as a UART with a full cable would */
    if (tx_len == 0)
        at_line_start = total;
    if (tx_len < sizeof tx - 1)
        tx[tx_len++] = c;
    if (c == '\n') {
        tx[tx_len] = 0;
        if (strstr(tx, ",EST,")) {
            est_replies++;
            if (at_first_est < 0)
                at_first_est = at_line_start;
        }
        tx_len = 0;
    }
}

static void on_rx(struct avr_irq_t *irq, uint32_t value, void *param)
{
    (void)irq;
    (void)value;
    (void)param;
    rx_bytes++;
}

/* UART0 <-> a pseudo-terminal, from the simulation's own thread. simavr's uart_pty part (Debian's 1.6) stalls
 * for good when its FIFO fills in the middle of a read from the pty and the firmware then sends nothing: it
 * moves the rest only after select() reports some fd, and it asks for none (a 500-byte line written at once
 * stops it). So the harness is its own wire: it reads the pty when the UART's receive FIFO has room, gives the
 * UART at most 32 bytes at a time (the UART times each byte at the baud rate), and writes what the UART sends. */
static avr_uart_t *uart0;
static avr_irq_t *uart0_in;

static char pty_name[128];

static int open_pty(void)
{
    int slave;
    if (openpty(&pty_master, &slave, pty_name, NULL, NULL) < 0)
        return -1;
    struct termios tio;
    tcgetattr(slave, &tio);
    cfmakeraw(&tio);
    tcsetattr(slave, TCSANOW, &tio); /* the slave stays open: the master never reads EIO between two hosts */
    fcntl(pty_master, F_SETFL, fcntl(pty_master, F_GETFL) | O_NONBLOCK);
    for (avr_io_t *io = avr->io_port; io; io = io->next)
        if (io->irq_ioctl_get == AVR_IOCTL_UART_GETIRQ('0'))
            uart0 = (avr_uart_t *)io;
    uart0_in = avr_io_getirq(avr, AVR_IOCTL_UART_GETIRQ('0'), UART_IRQ_INPUT);
    uint32_t flags = 0; /* no stdio echo of what the firmware sends */
    avr_ioctl(avr, AVR_IOCTL_UART_GET_FLAGS('0'), &flags);
    flags &= ~AVR_UART_FLAG_STDIO;
    avr_ioctl(avr, AVR_IOCTL_UART_SET_FLAGS('0'), &flags);
    return uart0 && uart0_in ? 0 : -1;
}

static void receive(void)
{
    unsigned waiting = (unsigned)(uart0->input.write - uart0->input.read) & 63u;
    if (waiting >= 16)
        return;
    uint8_t buf[32];
    ssize_t n = read(pty_master, buf, sizeof buf);
    for (ssize_t i = 0; i < n; i++)
        avr_raise_irq(uart0_in, buf[i]);
}

static void list(const char *name, const int32_t *v)
{
    printf(" %s=%ld,%ld,%ld,%ld", name, (long)v[0], (long)v[1], (long)v[2], (long)v[3]);
}

/* one line: where each joint is (steps), its extremes, its pulses, and pulses since the first EST reply began */
static void report(void)
{
    int32_t p[4] = {(int32_t)pulses[0], (int32_t)pulses[1], (int32_t)pulses[2], (int32_t)pulses[3]};
    printf("dump");
    list("pos", pos);
    list("lowest", lowest);
    list("highest", highest);
    list("pulses", p);
    printf(" rx=%ld tx=%ld est_replies=%ld after_first_est=%ld cycles=%llu\n", rx_bytes, tx_bytes, est_replies,
           at_first_est < 0 ? -1L : total - at_first_est, (unsigned long long)avr->cycle);
    fflush(stdout);
}

static int commands(void)
{
    static char line[64];
    static size_t len;
    struct pollfd p = {0, POLLIN, 0};
    if (poll(&p, 1, 0) <= 0)
        return 1;
    char buf[64];
    ssize_t n = read(0, buf, sizeof buf);
    if (n <= 0)
        return 0;
    for (ssize_t i = 0; i < n; i++) {
        if (buf[i] == '\n') {
            line[len] = 0;
            if (strcmp(line, "dump") == 0)
                report();
            len = 0;
        } else if (len < sizeof line - 1) {
            line[len++] = buf[i];
        }
    }
    return 1;
}

int main(int argc, char **argv)
{
    if (argc < 2) {
        fprintf(stderr, "usage: %s FIRMWARE.elf [START_OFFSET_STEPS]\n", argv[0]);
        return 2;
    }
    long offset = argc > 2 ? strtol(argv[2], NULL, 10) : 200;
    elf_firmware_t f;
    memset(&f, 0, sizeof f);
    if (elf_read_firmware(argv[1], &f) != 0) {
        fprintf(stderr, "cylplan-sim: cannot read %s\n", argv[1]);
        return 2;
    }
    avr = avr_make_mcu_by_name("atmega2560");
    if (!avr || avr_init(avr) != 0) {
        fprintf(stderr, "cylplan-sim: no atmega2560 in this simavr\n");
        return 2;
    }
    avr_load_firmware(avr, &f);
    avr->frequency = 16000000;
    for (int j = 0; j < 4; j++) {
        int32_t u = units[j];
        home_steps[j] = (home_wire[j] >= 0 ? home_wire[j] + u / 2 : home_wire[j] - u / 2) / u;
        pos[j] = lowest[j] = highest[j] = home_steps[j] + (int32_t)offset;
        avr_irq_register_notify(avr_io_getirq(avr, AVR_IOCTL_IOPORT_GETIRQ(step_port[j]), step_bit[j]), on_step,
                                (void *)(intptr_t)j);
        avr_irq_register_notify(avr_io_getirq(avr, AVR_IOCTL_IOPORT_GETIRQ(dir_port[j]), dir_bit[j]), on_dir,
                                (void *)(intptr_t)j);
        switch_irq[j] = avr_io_getirq(avr, AVR_IOCTL_IOPORT_GETIRQ(home_port[j]), home_bit[j]);
        switch_level[j] = -1;
        update_switch(j);
    }
    if (open_pty() != 0) {
        fprintf(stderr, "cylplan-sim: cannot open a pty for UART0\n");
        return 2;
    }
    avr_irq_register_notify(avr_io_getirq(avr, AVR_IOCTL_UART_GETIRQ('0'), UART_IRQ_OUTPUT), on_tx, NULL);
    avr_irq_register_notify(avr_io_getirq(avr, AVR_IOCTL_UART_GETIRQ('0'), UART_IRQ_INPUT), on_rx, NULL);
    printf("config");
    list("units", units);
    list("home", home_steps);
    {
        int32_t lo[4], hi[4];
        for (int j = 0; j < 4; j++) {
            lo[j] = (wire_lo[j] + units[j] - 1 - (wire_lo[j] < 0 ? units[j] - 1 : 0)) / units[j];
            hi[j] = (wire_hi[j] - (wire_hi[j] < 0 ? units[j] - 1 : 0)) / units[j];
        }
        list("lo", lo);
        list("hi", hi);
    }
    printf("\npty %s\n", pty_name);
    fflush(stdout);
    for (long k = 0;; k++) {
        int state = avr_run(avr);
        if (state == cpu_Done || state == cpu_Crashed) {
            printf("crashed state=%d\n", state);
            fflush(stdout);
            return 1;
        }
        if ((k & 255) == 0)
            receive();
        if ((k & 1023) == 0 && !commands())
            return 0;
    }
}
