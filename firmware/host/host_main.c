/* The controller core compiled for the host: a process that speaks the protocol on a pseudo-terminal.
 *
 * The same protocol core (core/cylproto.c) and the same step motion (core/motion.c) as the AVR build, with the
 * timer interrupt replaced by the clock: motion_tick runs CYL_TICK_HZ times per second of monotonic time. There
 * are no switches: the joints start at the home position, as if homed. Prints "pty /dev/pts/N" and serves
 * until its stdin (a pipe from the process that started it) reaches end of file.
 */
#define _GNU_SOURCE
#include <errno.h>
#include <fcntl.h>
#include <poll.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <termios.h>
#include <time.h>
#include <unistd.h>

#include "../config.h"
#include "../core/cylproto.h"
#include "../core/motion.h"

static cyl_core_t core;

void cyl_board_measured(int32_t wire[4]) { motion_measured(wire); }
void cyl_board_target(const int32_t wire[4]) { motion_target(wire); }
void cyl_board_estop(void) { (void)motion_stop(); }
uint8_t cyl_board_resume(void) { return 1; } /* its joints are counted, never lost: nothing to home again */
uint8_t cyl_board_moving(void) { return motion_moving(); }

static int32_t tx_lost;
void cyl_board_counts(int32_t counts[3])
{
    counts[0] = 0; /* the pty holds what the host wrote until it is read */
    counts[1] = tx_lost;
    counts[2] = motion_homed();
}

static int64_t now_ticks(void)
{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (int64_t)t.tv_sec * CYL_TICK_HZ + (int64_t)t.tv_nsec / (1000000000L / CYL_TICK_HZ);
}

/* A reply to the pty, as a UART sends it: if the host does not read and the pty is full, what does not fit is
 * dropped and counted, and the controller goes on reading (a blocked write would stop it hearing an EST). */
static void send_reply(int fd, const char *data, size_t n)
{
    while (n) {
        ssize_t w = write(fd, data, n);
        if (w < 0 && errno == EINTR)
            continue;
        if (w <= 0) {
            tx_lost++;
            return;
        }
        data += w;
        n -= (size_t)w;
    }
}

int main(void)
{
    int master = posix_openpt(O_RDWR | O_NOCTTY);
    if (master < 0 || grantpt(master) || unlockpt(master)) {
        perror("cylplan-host: cannot open a pty");
        return 1;
    }
    const char *name = ptsname(master);
    int slave = open(name, O_RDWR | O_NOCTTY); /* kept open: the master never reads EIO between two hosts */
    struct termios tio;
    if (slave < 0 || tcgetattr(slave, &tio)) {
        perror("cylplan-host: cannot open the pty's slave");
        return 1;
    }
    cfmakeraw(&tio);
    tcsetattr(slave, TCSANOW, &tio);
    fcntl(master, F_SETFL, fcntl(master, F_GETFL) | O_NONBLOCK);
    printf("pty %s\n", name);
    fflush(stdout);

    static const int32_t home[4] = CYL_HOME;
    cyl_init(&core);
    motion_init();
    motion_assume(home);
    int64_t ticked = now_ticks();
    for (;;) {
        struct pollfd fds[2] = {{master, POLLIN, 0}, {0, POLLIN, 0}};
        int ready = poll(fds, 2, 1);
        if (ready < 0 && errno != EINTR)
            return 1;
        if (fds[1].revents) {
            char junk[64];
            if (read(0, junk, sizeof junk) <= 0)
                return 0; /* whoever started us is gone */
        }
        if (fds[0].revents & POLLIN) {
            uint8_t buf[256];
            ssize_t n = read(master, buf, sizeof buf);
            for (ssize_t i = 0; i < n; i++) {
                int64_t now = now_ticks(); /* the joints move while bytes arrive, as on the board */
                while (ticked < now) {
                    motion_tick(0);
                    ticked++;
                }
                uint8_t len = cyl_feed(&core, buf[i]);
                if (len)
                    send_reply(master, core.out, len);
            }
        }
        int64_t now = now_ticks();
        if (now - ticked > CYL_TICK_HZ) /* asleep for over a second (a stopped process): do not catch up */
            ticked = now - CYL_TICK_HZ;
        while (ticked < now) {
            motion_tick(0);
            ticked++;
        }
    }
}
