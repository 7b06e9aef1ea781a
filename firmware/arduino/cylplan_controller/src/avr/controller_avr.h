/* The cylplan controller on an ATmega2560 (controller_avr.c): the port, the protocol core and the board. */
#ifndef CYLPLAN_CONTROLLER_AVR_H
#define CYLPLAN_CONTROLLER_AVR_H

#ifdef __cplusplus
extern "C" {
#endif

/* Set up the board, the port and the core, home, and serve the port for ever (never returns). */
void controller_run(void);

#ifdef __cplusplus
}
#endif

#endif
