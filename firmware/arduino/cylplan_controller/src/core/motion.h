/* Step/direction motion for four joints, portable C: each joint moves toward its target in whole steps, its
 * speed limited to CYL_MAX_SPEED and its acceleration to CYL_ACCEL_STEPS; homing drives a joint toward its
 * switch until it closes. Call motion_tick() CYL_TICK_HZ times a second (a timer interrupt on a board, the
 * clock on the host); it returns which joints step now, in the direction motion_dir_mask() gave before it.
 */
#ifndef CYLPLAN_MOTION_H
#define CYLPLAN_MOTION_H

#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

void motion_init(void);
/* Home every joint, one at a time in CYL_HOME_ORDER (motion.c says how); returns at once. */
void motion_home(void);
/* Nonzero while homing. */
uint8_t motion_homing(void);
/* Joints homed so far (bit j). */
uint8_t motion_homed(void);
/* Why homing gave up: 0 (it did not), else the joint (1-4) in the low nibble and the phase in the high one:
 * 1 the switch never closed, 2 it never opened on the back-off, 3 it never closed on the slow touch. */
uint8_t motion_home_failure(void);
/* Set the position of every joint without moving (a board without switches, the host build): wire units. */
void motion_assume(const int32_t wire[4]);
/* A new target, wire units (rounded to the nearest step, kept inside the limits). */
void motion_target(const int32_t wire[4]);
/* Stop at once: speeds zero, targets dropped (target = where each joint is), homing abandoned. Returns 1 if a
 * joint was faster than it can stop within one step (a stepper may then have lost steps). */
uint8_t motion_stop(void);
/* Nonzero while a joint moves, has not reached its target, or homes. */
uint8_t motion_moving(void);
/* Where the joints are, wire units (step count times units per step). */
void motion_measured(int32_t wire[4]);
/* One tick: the home switches pressed now (bit j); returns the joints that step (bit j). */
uint8_t motion_tick(uint8_t pressed);
/* The direction of each joint's next steps (bit j set: toward +). */
uint8_t motion_dir_mask(void);
/* Where a joint is, in steps (for tests and the board). */
int32_t motion_steps(uint8_t j);

#ifdef __cplusplus
}
#endif

#endif
