/* Step/direction motion (motion.h): a trapezoidal speed profile per joint, in integer steps.
 *
 * Every tick each moving joint adds |v| to a phase accumulator and steps when it passes CYL_TICK_HZ, so it makes
 * |v| steps a second. CYL_PLAN_HZ times a second its speed is re-planned: away from the target or too fast to
 * stop in the steps left (v^2 > 2 a d), slow down by a / CYL_PLAN_HZ; otherwise speed up toward the limit. A
 * joint never steps beyond its limits, and below its stopping speed it never steps past its target.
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
    int32_t travel;  /* steps made while homing */
} axis_t;

static volatile axis_t axis[4];
static volatile uint8_t homing, homed, home_failed, dir_mask;
static uint8_t plan_count;

static const int32_t units[4] = CYL_UNITS_PER_STEP;
static const int32_t wire_lo[4] = CYL_LIMIT_LO;
static const int32_t wire_hi[4] = CYL_LIMIT_HI;
static const int32_t wire_speed[4] = CYL_MAX_SPEED;
static const int32_t accel[4] = CYL_ACCEL_STEPS;
static const int32_t home_wire[4] = CYL_HOME;
static const int32_t home_speed[4] = CYL_HOME_SPEED;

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
    homing = homed = home_failed = dir_mask = 0;
    plan_count = 0;
}

void motion_home(uint8_t mask)
{
    CRITICAL {
        for (uint8_t j = 0; j < 4; j++)
            if (mask & (1 << j)) {
                axis[j].v = -home_speed[j];
                axis[j].travel = 0;
                axis[j].phase = 0;
            }
        homing |= mask;
        homed &= (uint8_t)~mask;
        home_failed &= (uint8_t)~mask;
        dir_mask &= (uint8_t)~mask;
    }
}

uint8_t motion_homed(void) { return homed; }
uint8_t motion_home_failed(void) { return home_failed; }

void motion_assume(const int32_t wire[4])
{
    CRITICAL {
        for (uint8_t j = 0; j < 4; j++) {
            axis[j].pos = axis[j].target = to_steps(wire[j], j);
            axis[j].v = 0;
        }
        homed = 0x0F;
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

void motion_stop(void)
{
    CRITICAL {
        for (uint8_t j = 0; j < 4; j++) {
            axis[j].v = 0;
            axis[j].phase = 0;
            axis[j].target = axis[j].pos;
        }
        homing = 0;
    }
}

uint8_t motion_moving(void)
{
    uint8_t moving = homing;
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
    if (homing & (1 << j))
        return;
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

uint8_t motion_tick(uint8_t pressed)
{
    uint8_t steps = 0;
    for (uint8_t j = 0; j < 4; j++) {
        volatile axis_t *a = &axis[j];
        uint8_t bit = (uint8_t)(1 << j);
        if (homing & bit) {
            if (pressed & bit) { /* the switch closed: this is home */
                a->pos = a->target = to_steps(home_wire[j], j);
                a->v = 0;
                homing &= (uint8_t)~bit;
                homed |= bit;
                continue;
            }
            if (a->travel > hi[j] - lo[j] + CYL_HOME_MARGIN_STEPS) { /* no switch over the whole range */
                a->v = 0;
                homing &= (uint8_t)~bit;
                home_failed |= bit;
                continue;
            }
        }
        int32_t v = a->v;
        if (v == 0)
            continue;
        a->phase += (uint16_t)(v < 0 ? -v : v);
        if (a->phase < CYL_TICK_HZ)
            continue;
        a->phase -= CYL_TICK_HZ;
        if (homing & bit) {
            a->pos--;
            a->travel++;
            steps |= bit;
            continue;
        }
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
    if (++plan_count >= TICKS_PER_PLAN) {
        plan_count = 0;
        for (uint8_t j = 0; j < 4; j++)
            plan(j);
    }
    return steps;
}
