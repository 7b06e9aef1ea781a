/* The cylplan controller protocol (cylplan/hardware/PROTOCOL.md), version 1: a portable C core.
 *
 * No dynamic memory, no floating point, no stdio: one static struct of about 260 bytes. Feed it the received
 * bytes one at a time; when a byte completes a line that deserves an answer, cyl_feed returns the length of
 * the reply it wrote to core->out (0: nothing to send). The board supplies the five cyl_board_* functions.
 */
#ifndef CYLPLAN_CYLPROTO_H
#define CYLPLAN_CYLPROTO_H

#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

#define CYL_VERSION 1
/* The longest line, counting everything up to and including its '\n'. */
#define CYL_MAX_FRAME 120

typedef struct {
    uint8_t line[CYL_MAX_FRAME];  /* the line being received, without its '\n' */
    uint8_t len;
    uint8_t discarding;           /* inside a line already too long: drop it up to its '\n' */
    uint8_t estopped;
    int32_t last;                 /* the last accepted set index, -1 none */
    const char *reason;           /* why it is e-stopped (DIA): "none", "est", "homing", "home_q1_open", ... */
    char out[CYL_MAX_FRAME];      /* the reply, '\n' included */
} cyl_core_t;

void cyl_init(cyl_core_t *core);
/* One received byte; returns the length of the reply now in core->out, or 0. */
uint8_t cyl_feed(cyl_core_t *core, uint8_t byte);
/* Enter the e-stop state as if EST had been received (reason "est"). */
void cyl_estop(cyl_core_t *core);
/* Enter the e-stop state for a reason of the board's own (a text field: 1-32 of A-Z a-z 0-9 _ . -). */
void cyl_estop_because(cyl_core_t *core, const char *reason);
/* The board's homing after RES is done: motion is allowed again. */
void cyl_release(cyl_core_t *core);
/* CRC-16/CCITT-FALSE: polynomial 0x1021, initial 0xFFFF, no reflection, no final XOR. */
uint16_t cyl_crc16(const uint8_t *data, uint8_t len);
/* The value of an upper-case hex digit, or 0xFF for any other byte. */
uint8_t cyl_hex_value(uint8_t c);

/* ---- what the board provides ---- */
/* The joints measured now (step counts or encoders), wire units. */
void cyl_board_measured(int32_t wire[4]);
/* A new accepted target, wire units, already inside the limits. */
void cyl_board_target(const int32_t wire[4]);
/* Stop at once and drop the target. */
void cyl_board_estop(void);
/* RES: 1 if motion may start at once (toward no new target until the next SET); 0 if the board homes first
 * (its joints may have lost steps): the core then stays e-stopped, reason "homing", forgets the stream
 * (RES answers -1) and the board calls cyl_release when homed (or cyl_estop_because if homing fails). */
uint8_t cyl_board_resume(void);
/* What DIA reports: bytes the receiver lost, replies the transmitter dropped, the joints homed (bit j). */
void cyl_board_counts(int32_t counts[3]);
/* Nonzero while any joint is still moving (or homing). */
uint8_t cyl_board_moving(void);

#ifdef __cplusplus
}
#endif

#endif
