/* The ATmega2560 board layer in plain avr-libc C: step/direction pins, home switches, the step timer.
 * main_avr.c (a bare avr-libc program) and the Arduino sketch both use it.
 */
#ifndef CYLPLAN_BOARD_AVR_H
#define CYLPLAN_BOARD_AVR_H

#include <stdint.h>

#include "../core/cylproto.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Pins, the step timer (Timer1 at CYL_TICK_HZ) and the motion state; call once with interrupts off. */
void board_init(void);
/* Power-on: the core e-stopped with reason "homing", and every joint homing, one at a time (motion.c); returns
 * at once, with the interrupts on. */
void board_start(cyl_core_t *core);
/* Call from the main loop: when homing ends, tell the core (motion allowed, or e-stopped with the reason). */
void board_poll(cyl_core_t *core);

#ifdef __cplusplus
}
#endif

#endif
