/* cylplan controller: everything a maker sets for an arm, in one header.
 *
 * Units on the wire (PROTOCOL.md): q1, q4 in millidegrees; q2, q3 in micrometres; speeds in the same units per
 * second. The limits below are reported to the host by LIM and enforced by the controller on every SET (NAK
 * limits); the host plans inside the intersection of these and its own.
 *
 * Pins: the default mapping is a RAMPS 1.4 shield on an Arduino Mega 2560 (X, Y, Z, E0 stepper sockets for q1,
 * q2, q3, q4; X-min, Y-min, Z-min and X-max end-stop headers for the home switches). A pin is a port letter and
 * a bit: Arduino pin A0 is port F bit 0 (the Mega's pin map lists them all).
 */
#ifndef CYLPLAN_CONFIG_H
#define CYLPLAN_CONFIG_H

/* The name the controller gives in HEL (1-32 of A-Z a-z 0-9 _ . -). */
#ifndef CYL_NAME
#define CYL_NAME "cylplan-avr"
#endif
#define CYL_BAUD 115200UL

/* ---- joint limits, wire units: {q1 mdeg, q2 um, q3 um, q4 mdeg} (the cylplan default arm) ---- */
#define CYL_LIMIT_LO {0L, 0L, 0L, -180000L}
#define CYL_LIMIT_HI {190000L, 431800L, 584200L, 180000L}
/* Largest joint speeds, wire units per second (LIM reports them; the host streams within them). */
#define CYL_MAX_SPEED {90000L, 100000L, 100000L, 180000L}

/* ---- the drive: how far one step moves each joint, wire units (a whole number: no floating point) ----
 * q1: 50 mdeg/step (200-step motor, 1/4 microstepping, 1:9 belt = 7200 steps per turn).
 * q2, q3: 25 um/step (5 mm lead screw, 200-step motor, full steps: 40 steps per mm).
 * q4: 100 mdeg/step (200-step motor, 1/2 microstepping, 1:9).                                                  */
#define CYL_UNITS_PER_STEP {50L, 25L, 25L, 100L}
/* Acceleration limits, steps per second squared (at least CYL_PLAN_HZ). */
#define CYL_ACCEL_STEPS {7200L, 16000L, 16000L, 3600L}
/* Step pulses are timed by a CYL_TICK_HZ interrupt: no joint may need more than CYL_TICK_HZ / 2 steps/s. */
#define CYL_TICK_HZ 10000L
/* Speeds are re-planned CYL_PLAN_HZ times a second (CYL_TICK_HZ must be a multiple of it). */
#define CYL_PLAN_HZ 1000L

/* ---- homing (motion.c): one joint at a time, in this order (0 = q1): q3 first (the arm pulls in, away from
 * the obstacles), then q2 (down), q1, q4. Each joint drives toward its switch from a standstill, speeding up at
 * its acceleration limit to CYL_HOME_SPEED; backs off at CYL_HOME_SLOW until the switch opens and
 * CYL_HOME_BACKOFF_STEPS beyond; touches it again at CYL_HOME_SLOW: that is home. ---- */
#define CYL_HOME_ORDER {2, 1, 0, 3}
/* The home position of each joint, wire units (where its switch closes: here the low limit). */
#define CYL_HOME {0L, 0L, 0L, -180000L}
/* Homing speeds, steps per second: q1 36 deg/s, q2 and q3 25 mm/s, q4 72 deg/s; the slow touch half of that.
 * The back-off: 2 deg on q1, 1 mm on q2 and q3, 4 deg on q4. */
#define CYL_HOME_SPEED {720L, 1000L, 1000L, 720L}
#define CYL_HOME_SLOW {360L, 500L, 500L, 360L}
#define CYL_HOME_BACKOFF_STEPS 40L
/* Homing gives up, e-stopped with the joint as its reason, after the joint's whole range plus this many steps
 * without its switch (at CYL_HOME_SPEED that is the longest homing takes: q3's 23,768 steps in 24 s). */
#define CYL_HOME_MARGIN_STEPS 400L

/* ---- pins (RAMPS 1.4 on a Mega 2560). STEP pulses high; DIR high moves the joint toward +. ---- */
#define Q1_STEP_PORT F
#define Q1_STEP_BIT 0   /* A0 (X step) */
#define Q1_DIR_PORT F
#define Q1_DIR_BIT 1    /* A1 (X dir) */
#define Q1_EN_PORT D
#define Q1_EN_BIT 7     /* D38 (X enable, low = on) */
#define Q1_HOME_PORT E
#define Q1_HOME_BIT 5   /* D3 (X min) */

#define Q2_STEP_PORT F
#define Q2_STEP_BIT 6   /* A6 (Y step) */
#define Q2_DIR_PORT F
#define Q2_DIR_BIT 7    /* A7 (Y dir) */
#define Q2_EN_PORT F
#define Q2_EN_BIT 2     /* A2 (Y enable) */
#define Q2_HOME_PORT J
#define Q2_HOME_BIT 1   /* D14 (Y min) */

#define Q3_STEP_PORT L
#define Q3_STEP_BIT 3   /* D46 (Z step) */
#define Q3_DIR_PORT L
#define Q3_DIR_BIT 1    /* D48 (Z dir) */
#define Q3_EN_PORT K
#define Q3_EN_BIT 0     /* A8 (Z enable) */
#define Q3_HOME_PORT D
#define Q3_HOME_BIT 3   /* D18 (Z min) */

#define Q4_STEP_PORT A
#define Q4_STEP_BIT 4   /* D26 (E0 step) */
#define Q4_DIR_PORT A
#define Q4_DIR_BIT 6    /* D28 (E0 dir) */
#define Q4_EN_PORT A
#define Q4_EN_BIT 2     /* D24 (E0 enable) */
#define Q4_HOME_PORT E
#define Q4_HOME_BIT 4   /* D2 (X max) */

/* Reverse a motor without rewiring: bit j set inverts joint j+1's DIR pin. */
#define CYL_DIR_INVERT 0x00
/* Home switches close to ground (the pin's pull-up is on): 0 = pressed. Set to 1 for switches that pull high. */
#define CYL_HOME_ACTIVE_LEVEL 0

#endif
