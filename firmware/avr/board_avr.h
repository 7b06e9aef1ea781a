/* The ATmega2560 board layer in plain avr-libc C: step/direction pins, home switches, the step timer.
 * main_avr.c (a bare avr-libc program) and the Arduino sketch both use it.
 */
#ifndef CYLPLAN_BOARD_AVR_H
#define CYLPLAN_BOARD_AVR_H

#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

/* Pins, the step timer (Timer1 at CYL_TICK_HZ) and the motion state; call once with interrupts off. */
void board_init(void);
/* Home every joint (interrupts on); blocks until each switch closed or gave up. Returns 1 when all homed. */
uint8_t board_home(void);

#ifdef __cplusplus
}
#endif

#endif
