/* Step/direction motion (motion.h): a trapezoidal speed profile per joint, in integer steps.
 *
 * Every tick each moving joint adds |v| to a phase accumulator and steps when it passes CYL_TICK_HZ, so it makes
 * |v| steps a second. CYL_PLAN_HZ times a second its speed is re-planned: away from the target or too fast to
 * stop in the steps left (v^2 > 2 a d), slow down by a / CYL_PLAN_HZ; otherwise speed up toward the limit. A
 * joint never steps beyond its limits, and below its stopping speed it never steps past its target.
 *
 * Homing takes one joint at a time, in CYL_HOME_ORDER, through three phases: toward its switch from a standstill,
 * speeding up at its acceleration limit to CYL_HOME_SPEED, until the switch closes (FAST); away from it at
 * CYL_HOME_SLOW until it opens, and CYL_HOME_BACKOFF_STEPS beyond (BACK); toward it again at CYL_HOME_SLOW, and
 * where it closes is home (SLOW: the slow touch is the repeatable one). Each phase has a travel budget: FAST the
 * joint's whole range plus CYL_HOME_MARGIN_STEPS, BACK and SLOW four back-offs. A phase over its budget ends
 * homing, and motion_home_failure() says which joint and which phase.
 */
#include "motion.h"
#include "../config.h"

#ifdef __AVR__
#include <util/atomic.h>
#define CRITICAL ATOMIC_BLOCK(ATOMIC_RESTORESTATE)
#else
#define CRITICAL
#endif

#define TICKS_PER_PLAN (CYL_TICK_HZ / CYL_PLAN_HZ)

typedef struct {
    int32_t pos;     /* steps */
    int32_t target;  /* steps */
    int32_t v;       /* steps per second, signed */
    uint16_t phase;  /* accumulated steps * CYL_TICK_HZ */
    int32_t travel;  /* steps made in this homing phase */
} axis_t;

enum { HOME_NONE, HOME_FAST, HOME_BACK, HOME_SLOW };

static volatile axis_t axis[4];
static volatile uint8_t homed, dir_mask;
static volatile uint8_t home_step;   /* how many joints of CYL_HOME_ORDER are done; 4: homing over */
static volatile uint8_t home_phase;  /* HOME_NONE when not homing */
static volatile uint8_t home_failure;
static volatile int32_t past_open;   /* BACK: steps since the switch opened (-1: still closed) */
static uint8_t plan_count;

static const int32_t units[4] = CYL_UNITS_PER_STEP;
static const int32_t wire_lo[4] = CYL_LIMIT_LO;
static const int32_t wire_hi[4] = CYL_LIMIT_HI;
static const int32_t wire_speed[4] = CYL_MAX_SPEED;
static const int32_t accel[4] = CYL_ACCEL_STEPS;
static const int32_t home_wire[4] = CYL_HOME;
static const int32_t home_speed[4] = CYL_HOME_SPEED;
static const int32_t home_slow[4] = CYL_HOME_SLOW;
static const uint8_t home_order[4] = CYL_HOME_ORDER;

static int32_t lo[4], hi[4], vmax[4], dv[4], vstop[4];

/* floor(a / b) and the nearest step, for b > 0 and either sign of a */
static int32_t div_floor(int32_t a, int32_t b)
{
    int32_t q = a / b;
    return (a % b != 0 && a < 0) ? q - 1 : q;
}

static int32_t to_steps(int32_t wire, uint8_t j)
{
    return div_floor(wire + units[j] / 2, units[j]);
}

void motion_init(void)
{
    for (uint8_t j = 0; j < 4; j++) {
        lo[j] = -div_floor(-wire_lo[j], units[j]); /* ceil: the lowest step inside the limits */
        hi[j] = div_floor(wire_hi[j], units[j]);
        vmax[j] = wire_speed[j] / units[j];
        if (vmax[j] > CYL_TICK_HZ / 2)
            vmax[j] = CYL_TICK_HZ / 2;
        dv[j] = accel[j] / CYL_PLAN_HZ;
        if (dv[j] < 1)
            dv[j] = 1;
        int32_t s = 1; /* the speed that stops within one step: sqrt(2 a) */
        while ((s + 1) * (s + 1) <= 2 * accel[j])
            s++;
        vstop[j] = s;
        axis[j].pos = axis[j].target = lo[j];
        axis[j].v = 0;
        axis[j].phase = 0;
    }
    homed = dir_mask = 0;
    home_step = 4;
    home_phase = HOME_NONE;
    home_failure = 0;
    plan_count = 0;
}

static void begin_phase(uint8_t phase)
{
    uint8_t j = home_order[home_step];
    home_phase = phase;
    axis[j].travel = 0;
    axis[j].phase = 0;
    past_open = -1;
    if (phase == HOME_FAST) {
        axis[j].v = -vstop[j]; /* from a standstill: a speed it could stop from within one step */
        dir_mask &= (uint8_t)~(1 << j);
    } else if (phase == HOME_BACK) {
        axis[j].v = home_slow[j];
        dir_mask |= (uint8_t)(1 << j);
    } else {
        axis[j].v = -home_slow[j];
        dir_mask &= (uint8_t)~(1 << j);
    }
}

void motion_home(void)
{
    CRITICAL {
        for (uint8_t j = 0; j < 4; j++) {
            axis[j].v = 0;
            axis[j].target = axis[j].pos;
        }
        homed = 0;
        home_failure = 0;
        home_step = 0;
        begin_phase(HOME_FAST);
    }
}

uint8_t motion_homing(void) { return home_phase != HOME_NONE; }
uint8_t motion_homed(void) { return homed; }
uint8_t motion_home_failure(void) { return home_failure; }

void motion_assume(const int32_t wire[4])
{
    CRITICAL {
        for (uint8_t j = 0; j < 4; j++) {
            axis[j].pos = axis[j].target = to_steps(wire[j], j);
            axis[j].v = 0;
        }
        homed = 0x0F;
        home_phase = HOME_NONE;
        home_step = 4;
    }
}

void motion_target(const int32_t wire[4])
{
    for (uint8_t j = 0; j < 4; j++) {
        int32_t t = to_steps(wire[j], j);
        if (t < lo[j])
            t = lo[j];
        if (t > hi[j])
            t = hi[j];
        CRITICAL { axis[j].target = t; }
    }
}

uint8_t motion_stop(void)
{
    uint8_t fast = 0;
    CRITICAL {
        for (uint8_t j = 0; j < 4; j++) {
            int32_t v = axis[j].v;
            if ((v < 0 ? -v : v) > vstop[j])
                fast = 1;
            axis[j].v = 0;
            axis[j].phase = 0;
            axis[j].target = axis[j].pos;
        }
        home_phase = HOME_NONE; /* an interrupted homing leaves the joints not yet homed unhomed */
        home_step = 4;
    }
    return fast;
}

uint8_t motion_moving(void)
{
    uint8_t moving = home_phase != HOME_NONE;
    CRITICAL {
        for (uint8_t j = 0; j < 4; j++)
            if (axis[j].v != 0 || axis[j].pos != axis[j].target)
                moving = 1;
    }
    return moving;
}

void motion_measured(int32_t wire[4])
{
    for (uint8_t j = 0; j < 4; j++) {
        int32_t p;
        CRITICAL { p = axis[j].pos; }
        wire[j] = p * units[j];
    }
}

int32_t motion_steps(uint8_t j)
{
    int32_t p;
    CRITICAL { p = axis[j].pos; }
    return p;
}

uint8_t motion_dir_mask(void) { return dir_mask; }

static void plan(uint8_t j)
{
    volatile axis_t *a = &axis[j];
    if (home_phase != HOME_NONE) {
        if (j == home_order[home_step] && home_phase == HOME_FAST) { /* the homing ramp */
            int32_t av = -a->v + dv[j];
            a->v = av > home_speed[j] ? -home_speed[j] : -av;
        }
        return; /* while homing, nothing else moves */
    }
    if (a->v == 0 && a->target == a->pos)
        return; /* at rest where it should be: the common case, kept cheap (this runs in the step interrupt) */
    int32_t err = a->target - a->pos;
    int32_t v = a->v;
    int32_t av = v < 0 ? -v : v;
    int8_t want = err > 0 ? 1 : (err < 0 ? -1 : 0);
    if (want == 0 && av <= vstop[j]) {
        v = 0; /* arrived: a stop from below the one-step stopping speed */
    } else if (v != 0 && (want == 0 || (v > 0) != (want > 0))) {
        av = av > dv[j] ? av - dv[j] : 0; /* wrong way (or overshot): slow down first */
        v = v > 0 ? av : -av;
    } else {
        uint32_t left = (uint32_t)(err < 0 ? -err : err);
        if (left > 60000UL)
            left = 60000UL;
        if ((uint32_t)av * (uint32_t)av > 2UL * (uint32_t)accel[j] * left) {
            av = av > dv[j] ? av - dv[j] : dv[j]; /* brake for the target */
            if (av < dv[j])
                av = dv[j];
        } else {
            av += dv[j];
            if (av > vmax[j])
                av = vmax[j];
        }
        v = want > 0 ? av : -av;
    }
    a->v = v;
    if (v > 0)
        dir_mask |= (uint8_t)(1 << j);
    else if (v < 0)
        dir_mask &= (uint8_t)~(1 << j);
}

/* One homing tick of the joint being homed: the switch, the phase's budget, and its step (bit j), or 0. */
static uint8_t home_tick(uint8_t pressed)
{
    uint8_t j = home_order[home_step];
    volatile axis_t *a = &axis[j];
    uint8_t closed = (pressed >> j) & 1;
    int32_t budget = home_phase == HOME_FAST ? hi[j] - lo[j] + CYL_HOME_MARGIN_STEPS : 4L * CYL_HOME_BACKOFF_STEPS;
    if (home_phase == HOME_FAST && closed) {
        begin_phase(HOME_BACK);
        return 0;
    }
    if (home_phase == HOME_BACK && !closed && past_open < 0)
        past_open = 0;
    if (home_phase == HOME_BACK && past_open >= CYL_HOME_BACKOFF_STEPS) {
        begin_phase(HOME_SLOW);
        return 0;
    }
    if (home_phase == HOME_SLOW && closed) { /* this is home */
        a->pos = a->target = to_steps(home_wire[j], j);
        a->v = 0;
        homed |= (uint8_t)(1 << j);
        if (++home_step < 4)
            begin_phase(HOME_FAST);
        else
            home_phase = HOME_NONE;
        return 0;
    }
    if (a->travel > budget) { /* the switch never closed (FAST, SLOW) or never opened (BACK) */
        a->v = 0;
        home_failure = (uint8_t)((j + 1) | (home_phase << 4));
        home_phase = HOME_NONE;
        home_step = 4;
        return 0;
    }
    int32_t v = a->v;
    a->phase += (uint16_t)(v < 0 ? -v : v);
    if (a->phase < CYL_TICK_HZ)
        return 0;
    a->phase -= CYL_TICK_HZ;
    a->pos += v > 0 ? 1 : -1;
    a->travel++;
    if (past_open >= 0)
        past_open++;
    return (uint8_t)(1 << j);
}

uint8_t motion_tick(uint8_t pressed)
{
    uint8_t steps = 0;
    if (home_phase != HOME_NONE) {
        steps = home_tick(pressed);
    } else {
        for (uint8_t j = 0; j < 4; j++) {
            volatile axis_t *a = &axis[j];
            uint8_t bit = (uint8_t)(1 << j);
            int32_t v = a->v;
            if (v == 0)
                continue;
            a->phase += (uint16_t)(v < 0 ? -v : v);
            if (a->phase < CYL_TICK_HZ)
                continue;
            a->phase -= CYL_TICK_HZ;
            uint8_t slow = (v < 0 ? -v : v) <= vstop[j];
            if (v > 0) {
                if (a->pos < hi[j] && !(slow && a->pos >= a->target)) {
                    a->pos++;
                    steps |= bit;
                }
            } else if (a->pos > lo[j] && !(slow && a->pos <= a->target)) {
                a->pos--;
                steps |= bit;
            }
        }
    }
    if (++plan_count >= TICKS_PER_PLAN) {
        plan_count = 0;
        for (uint8_t j = 0; j < 4; j++)
            plan(j);
    }
    return steps;
}
