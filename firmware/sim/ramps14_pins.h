/* The board the simulator wires the firmware into, written from the published pin maps, not from config.h:
 *
 * - RAMPS 1.4 (reprap.org/wiki/RAMPS_1.4, the pin list every RAMPS firmware uses): its stepper sockets and
 *   end-stop headers, as Arduino Mega pin numbers;
 * - the Arduino Mega 2560's pin mapping (docs.arduino.cc, "Mega 2560 pin mapping"): each Arduino pin number's
 *   ATmega2560 port and bit.
 *
 * The wiring is the one the firmware README documents: q1, q2, q3, q4 on the X, Y, Z, E0 sockets, their home
 * switches on X-min, Y-min, Z-min and X-max. If config.h names a wrong pin, the simulated joint does not move
 * (or its switch is never seen) and the firmware tests fail.
 */
#ifndef CYLPLAN_RAMPS14_PINS_H
#define CYLPLAN_RAMPS14_PINS_H

/* RAMPS 1.4: Arduino Mega pin numbers */
#define RAMPS_X_STEP 54  /* A0 */
#define RAMPS_X_DIR 55   /* A1 */
#define RAMPS_X_ENABLE 38
#define RAMPS_X_MIN 3
#define RAMPS_X_MAX 2
#define RAMPS_Y_STEP 60  /* A6 */
#define RAMPS_Y_DIR 61   /* A7 */
#define RAMPS_Y_ENABLE 56 /* A2 */
#define RAMPS_Y_MIN 14
#define RAMPS_Z_STEP 46
#define RAMPS_Z_DIR 48
#define RAMPS_Z_ENABLE 62 /* A8 */
#define RAMPS_Z_MIN 18
#define RAMPS_E0_STEP 26
#define RAMPS_E0_DIR 28
#define RAMPS_E0_ENABLE 24

/* The Mega 2560's pins that the RAMPS signals above use: {Arduino pin, port letter, bit}. */
static const struct { int pin; char port; int bit; } MEGA_PINS[] = {
    {2, 'E', 4},  {3, 'E', 5},  {14, 'J', 1}, {18, 'D', 3}, {24, 'A', 2}, {26, 'A', 4}, {28, 'A', 6},
    {38, 'D', 7}, {46, 'L', 3}, {48, 'L', 1}, {54, 'F', 0}, {55, 'F', 1}, {56, 'F', 2}, {60, 'F', 6},
    {61, 'F', 7}, {62, 'K', 0},
};

/* Each joint's signals: step, dir, enable, home switch (Arduino pins). */
static const int JOINT_PINS[4][4] = {
    {RAMPS_X_STEP, RAMPS_X_DIR, RAMPS_X_ENABLE, RAMPS_X_MIN},
    {RAMPS_Y_STEP, RAMPS_Y_DIR, RAMPS_Y_ENABLE, RAMPS_Y_MIN},
    {RAMPS_Z_STEP, RAMPS_Z_DIR, RAMPS_Z_ENABLE, RAMPS_Z_MIN},
    {RAMPS_E0_STEP, RAMPS_E0_DIR, RAMPS_E0_ENABLE, RAMPS_X_MAX},
};

#endif
