/* Runs the real ATmega2560 firmware (the ELF avr-gcc built) on simavr, with its world around it:
 *
 * - UART0 is a pseudo-terminal (see open_pty): the line "pty /dev/pts/N" on stdout says which;
 * - the pins are a RAMPS 1.4 shield's, from its published pin map (ramps14_pins.h), not from config.h: the
 *   STEP, DIR and ENABLE pins of each joint are watched, and every rising STEP edge while the driver is enabled
 *   (ENABLE an output, low) is one step in the direction DIR shows (DIR settled before the edge);
 * - each joint's home switch is a switch at its home position (config.h's CYL_HOME, the arm's mechanics):
 *   closed while the joint is at or below home, so the firmware's homing ends where the joint really is;
 *   --never-closes J makes joint J's switch (1-4) never close, as a broken wire would;
 * - the bytes the firmware transmits are watched too: the pulse count when it starts each EST reply is kept;
 *   when nobody reads the pty and it is full, a byte is dropped, as a UART sends into an unplugged cable.
 *
 * The simulation keeps to the wall clock (it sleeps when it is ahead): the firmware's time is a real board's,
 * and an idle board costs the machine little. On a busy machine it may fall behind, never run ahead.
 *
 * stdin takes commands, one a line: "dump" prints the state (see report()). End of file on stdin ends it.
 * Usage: cylplan-sim FIRMWARE.elf [START_OFFSET_STEPS] [--never-closes J]
 *        (each joint starts START_OFFSET_STEPS above home; default 40)
 */
#define _GNU_SOURCE
#include <errno.h>
#include <fcntl.h>
#include <poll.h>
#include <pty.h>
#include <termios.h>
#include <time.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "sim_avr.h"
#include "sim_elf.h"
#include "avr_ioport.h"
#include "avr_uart.h"
#include "avr_extint.h"

#include "../config.h" /* the arm: units, limits, home; not its pins */
#include "ramps14_pins.h"

#define STR_(x) #x
#define LETTER(p) (STR_(p)[0])

static avr_t *avr;

static const int32_t units[4] = CYL_UNITS_PER_STEP;
static const int32_t home_wire[4] = CYL_HOME;
static const int32_t wire_lo[4] = CYL_LIMIT_LO;
static const int32_t wire_hi[4] = CYL_LIMIT_HI;
/* a joint's signals as ATmega2560 port letters and bits, from the RAMPS and Mega maps */
enum { STEP, DIR, ENABLE, HOME };
static char port_of[4][4];
static int bit_of[4][4];

static int mega_pin(int pin, char *port, int *bit)
{
    for (size_t k = 0; k < sizeof MEGA_PINS / sizeof MEGA_PINS[0]; k++)
        if (MEGA_PINS[k].pin == pin) {
            *port = MEGA_PINS[k].port;
            *bit = MEGA_PINS[k].bit;
            return 0;
        }
    return -1;
}

static int driver_enabled(int j)
{
    avr_ioport_state_t st;
    if (avr_ioctl(avr, AVR_IOCTL_IOPORT_GETSTATE(port_of[j][ENABLE]), &st) != 0)
        return 0;
    int b = bit_of[j][ENABLE];
    return ((st.ddr >> b) & 1) && !((st.port >> b) & 1); /* an output, driven low: A4988 ENABLE is active low */
}

static int32_t home_steps[4], pos[4], lowest[4], highest[4];
static int step_level[4], dir_level[4], switch_level[4];
static long pulses[4], total, est_replies, at_first_est = -1, disabled_steps;
static int never_closes = -1;
/* homing, seen from outside: when each joint first and last stepped (dumped before anything else moves, that is
 * its homing), how often it reversed, the cycles between its first two pulses and the fewest between any two */
static unsigned long long first_cycle[4], last_cycle[4], prev_cycle[4], start_gap[4], min_gap[4];
static long reversals[4];
static int last_up[4] = {-1, -1, -1, -1};
static avr_irq_t *switch_irq[4];

/* the firmware's transmitted line, to see its EST replies */
static char tx[128];
static size_t tx_len;
static long at_line_start;
static long rx_bytes, tx_bytes, tx_unread;
static int pty_master = -1;

static void update_switch(int j)
{
    int closed = pos[j] <= home_steps[j] && j != never_closes;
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
    if (level && !step_level[j] && !driver_enabled(j))
        disabled_steps++;
    else if (level && !step_level[j]) {
        int up = dir_level[j] ^ ((CYL_DIR_INVERT >> j) & 1);
        unsigned long long now = avr->cycle;
        if (pulses[j] == 0)
            first_cycle[j] = now;
        else {
            unsigned long long gap = now - prev_cycle[j];
            if (pulses[j] == 1)
                start_gap[j] = gap;
            if (up == last_up[j] && (min_gap[j] == 0 || gap < min_gap[j]))
                min_gap[j] = gap;
        }
        if (last_up[j] >= 0 && up != last_up[j])
            reversals[j]++;
        last_up[j] = up;
        prev_cycle[j] = now;
        last_cycle[j] = now;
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
    if (write(pty_master, &c, 1) < 0)
        tx_unread++; /* nobody reads the pty and it is full: the byte is gone, as on a wire */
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
    (void)param;
    (void)value;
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
    printf(" rx=%ld tx=%ld tx_unread=%ld est_replies=%ld after_first_est=%ld disabled_steps=%ld cycles=%llu",
           rx_bytes, tx_bytes, tx_unread, est_replies, at_first_est < 0 ? -1L : total - at_first_est, disabled_steps,
           (unsigned long long)avr->cycle);
    printf(" homing_first=%llu,%llu,%llu,%llu homing_last=%llu,%llu,%llu,%llu", first_cycle[0], first_cycle[1],
           first_cycle[2], first_cycle[3], last_cycle[0], last_cycle[1], last_cycle[2], last_cycle[3]);
    printf(" start_gap=%llu,%llu,%llu,%llu min_gap=%llu,%llu,%llu,%llu", start_gap[0], start_gap[1], start_gap[2],
           start_gap[3], min_gap[0], min_gap[1], min_gap[2], min_gap[3]);
    printf(" reversals=%ld,%ld,%ld,%ld\n", reversals[0], reversals[1], reversals[2], reversals[3]);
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
        fprintf(stderr, "usage: %s FIRMWARE.elf [START_OFFSET_STEPS] [--never-closes J]\n", argv[0]);
        return 2;
    }
    long offset = 40;
    for (int a = 2; a < argc; a++) {
        if (strcmp(argv[a], "--never-closes") == 0 && a + 1 < argc) {
            never_closes = atoi(argv[++a]) - 1;
            if (never_closes < 0 || never_closes > 3) {
                fprintf(stderr, "cylplan-sim: --never-closes takes a joint, 1-4\n");
                return 2;
            }
        } else {
            offset = strtol(argv[a], NULL, 10);
        }
    }
    for (int j = 0; j < 4; j++)
        for (int k = 0; k < 4; k++)
            if (mega_pin(JOINT_PINS[j][k], &port_of[j][k], &bit_of[j][k]) != 0) {
                fprintf(stderr, "cylplan-sim: Arduino pin %d is not in the Mega map\n", JOINT_PINS[j][k]);
                return 2;
            }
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
    /* Home switches close to ground on INT3, INT4 and INT5's pins (D18, D2, D3). simavr's default ("strict")
     * level trigger polls such a pin every cycle while it is low, whether or not its interrupt is enabled,
     * which kept the simulation at a quarter of real time and a whole CPU busy. The firmware uses no
     * external interrupt; a low level then only raises its flag, as on the chip. */
    for (uint8_t n = 0; n < EXTINT_COUNT; n++)
        avr_extint_set_strict_lvl_trig(avr, n, 0);
    for (int j = 0; j < 4; j++) {
        int32_t u = units[j];
        home_steps[j] = (home_wire[j] >= 0 ? home_wire[j] + u / 2 : home_wire[j] - u / 2) / u;
        pos[j] = lowest[j] = highest[j] = home_steps[j] + (int32_t)offset;
        avr_irq_register_notify(avr_io_getirq(avr, AVR_IOCTL_IOPORT_GETIRQ(port_of[j][STEP]), bit_of[j][STEP]),
                                on_step, (void *)(intptr_t)j);
        avr_irq_register_notify(avr_io_getirq(avr, AVR_IOCTL_IOPORT_GETIRQ(port_of[j][DIR]), bit_of[j][DIR]), on_dir,
                                (void *)(intptr_t)j);
        switch_irq[j] = avr_io_getirq(avr, AVR_IOCTL_IOPORT_GETIRQ(port_of[j][HOME]), bit_of[j][HOME]);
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
    struct timespec began;
    clock_gettime(CLOCK_MONOTONIC, &began);
    for (long k = 0;; k++) {
        if ((k & 4095) == 0) { /* never ahead of the wall clock: a real board's time, and no CPU burnt for nothing */
            struct timespec now;
            clock_gettime(CLOCK_MONOTONIC, &now);
            double wall = (double)(now.tv_sec - began.tv_sec) + 1e-9 * (double)(now.tv_nsec - began.tv_nsec);
            double ahead = (double)avr->cycle / (double)avr->frequency - wall;
            if (ahead > 0.002)
                usleep((useconds_t)(ahead > 0.02 ? 20000 : ahead * 1e6));
        }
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
