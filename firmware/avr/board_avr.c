/* The ATmega2560 board layer (board_avr.h): pins from config.h, Timer1 compare interrupt at CYL_TICK_HZ.
 *
 * The timer runs only while a joint moves or homes (it stops itself when none does). Each tick reads the home
 * switches (while homing), asks motion_tick which joints step, raises their STEP pins, holds them
 * high for at least 2 us and lowers them; then it sets the DIR pins for the next steps, so a direction always
 * settles a whole tick (100 us) before the step it governs. Enable pins are driven low (drivers on).
 */
#include <avr/interrupt.h>
#include <avr/io.h>
#include <string.h>
#include <util/atomic.h>
#include <util/delay.h>

#include "../config.h"
#include "../core/cylproto.h"
#include "../core/motion.h"
#include "board_avr.h"

#define CAT_(a, b) a##b
#define CAT(a, b) CAT_(a, b)
#define OUT_PIN(n, what) (CAT(DDR, CAT(n, CAT(_, CAT(what, _PORT)))) |= _BV(CAT(n, CAT(_, CAT(what, _BIT)))))
#define SET_PIN(n, what) (CAT(PORT, CAT(n, CAT(_, CAT(what, _PORT)))) |= _BV(CAT(n, CAT(_, CAT(what, _BIT)))))
#define CLR_PIN(n, what) (CAT(PORT, CAT(n, CAT(_, CAT(what, _PORT)))) &= (uint8_t)~_BV(CAT(n, CAT(_, CAT(what, _BIT)))))
#define READ_PIN(n, what) ((CAT(PIN, CAT(n, CAT(_, CAT(what, _PORT)))) >> CAT(n, CAT(_, CAT(what, _BIT)))) & 1)
#define INPUT_PULLUP(n, what) do { \
        CAT(DDR, CAT(n, CAT(_, CAT(what, _PORT)))) &= (uint8_t)~_BV(CAT(n, CAT(_, CAT(what, _BIT)))); \
        SET_PIN(n, what); } while (0)

void board_init(void)
{
    OUT_PIN(Q1, STEP); OUT_PIN(Q1, DIR); OUT_PIN(Q1, EN); CLR_PIN(Q1, EN);
    OUT_PIN(Q2, STEP); OUT_PIN(Q2, DIR); OUT_PIN(Q2, EN); CLR_PIN(Q2, EN);
    OUT_PIN(Q3, STEP); OUT_PIN(Q3, DIR); OUT_PIN(Q3, EN); CLR_PIN(Q3, EN);
    OUT_PIN(Q4, STEP); OUT_PIN(Q4, DIR); OUT_PIN(Q4, EN); CLR_PIN(Q4, EN);
    INPUT_PULLUP(Q1, HOME); INPUT_PULLUP(Q2, HOME); INPUT_PULLUP(Q3, HOME); INPUT_PULLUP(Q4, HOME);
    motion_init();
    /* Timer1, CTC mode, prescaler 8: F_CPU / 8 / CYL_TICK_HZ counts per tick */
    TCCR1A = 0;
    TCCR1B = _BV(WGM12) | _BV(CS11);
    OCR1A = (uint16_t)(F_CPU / 8 / CYL_TICK_HZ - 1);
    TIMSK1 = _BV(OCIE1A);
}

static uint8_t switches(void)
{
    uint8_t level = (uint8_t)(READ_PIN(Q1, HOME) | READ_PIN(Q2, HOME) << 1 | READ_PIN(Q3, HOME) << 2 |
                              READ_PIN(Q4, HOME) << 3);
    return CYL_HOME_ACTIVE_LEVEL ? level : (uint8_t)(~level & 0x0F);
}

static uint8_t dir_pins = 0xFF; /* what the DIR pins show now (0xFF: not yet set) */

ISR(TIMER1_COMPA_vect)
{
    uint8_t step = motion_tick(motion_homing() ? switches() : 0);
    if (step & 1) SET_PIN(Q1, STEP);
    if (step & 2) SET_PIN(Q2, STEP);
    if (step & 4) SET_PIN(Q3, STEP);
    if (step & 8) SET_PIN(Q4, STEP);
    if (step) {
        _delay_us(2);
        CLR_PIN(Q1, STEP); CLR_PIN(Q2, STEP); CLR_PIN(Q3, STEP); CLR_PIN(Q4, STEP);
    }
    if (!step && !motion_moving()) {
        TCCR1B &= (uint8_t)~(_BV(CS12) | _BV(CS11) | _BV(CS10)); /* nothing to step: the timer stops until */
        return;                                                     /* there is (wake_steps) */
    }
    uint8_t dir = motion_dir_mask() ^ CYL_DIR_INVERT;
    if (dir == dir_pins)
        return;
    dir_pins = dir;
    if (dir & 1) SET_PIN(Q1, DIR); else CLR_PIN(Q1, DIR);
    if (dir & 2) SET_PIN(Q2, DIR); else CLR_PIN(Q2, DIR);
    if (dir & 4) SET_PIN(Q3, DIR); else CLR_PIN(Q3, DIR);
    if (dir & 8) SET_PIN(Q4, DIR); else CLR_PIN(Q4, DIR);
}

static volatile uint8_t unsure; /* an e-stop stopped a joint at speed: it may have lost steps */

/* The step timer runs only while something moves or homes: an idle board spends no time in it. */
static void wake_steps(void)
{
    ATOMIC_BLOCK(ATOMIC_RESTORESTATE) {
        if (!(TCCR1B & _BV(CS11))) {
            TCNT1 = 0;
            TCCR1B |= _BV(CS11); /* prescaler 8, as board_init set it */
        }
    }
}
static uint8_t homing_told;     /* the core has been told homing is on */

void board_start(cyl_core_t *core)
{
    cyl_estop_because(core, "homing");
    motion_home();
    wake_steps();
    homing_told = 1;
}

/* Why homing gave up (motion_home_failure): "home_q<j>_never_closed", "home_q<j>_never_opened" (stuck on the
 * back-off) or "home_q<j>_no_retouch" (the slow touch found no switch). */
static const char *home_reason(uint8_t failure)
{
    static const char *const why[] = {"never_closed", "never_opened", "no_retouch"};
    static char text[24] = "home_q0_";
    uint8_t phase = (uint8_t)((failure >> 4) - 1);
    text[6] = (char)('0' + (failure & 0x0F));
    uint8_t i = 8;
    for (const char *c = why[phase > 2 ? 0 : phase]; *c; c++)
        text[i++] = *c;
    text[i] = 0;
    return text;
}

void board_poll(cyl_core_t *core)
{
    if (!homing_told && motion_homing())
        homing_told = 1; /* RES started homing again (the core already says "homing") */
    if (!homing_told || motion_homing())
        return;
    homing_told = 0;
    uint8_t failure = motion_home_failure();
    if (failure)
        cyl_estop_because(core, home_reason(failure));
    else if (motion_homed() == 0x0F && strcmp(core->reason, "homing") == 0) /* no EST came meanwhile */
        cyl_release(core);
}

/* ---- what the protocol core asks of the board ---- */
void cyl_board_measured(int32_t wire[4]) { motion_measured(wire); }
void cyl_board_target(const int32_t wire[4])
{
    motion_target(wire);
    wake_steps();
}
void cyl_board_estop(void)
{
    if (motion_stop())
        unsure = 1;
}
uint8_t cyl_board_resume(void)
{
    if (motion_homed() == 0x0F && !unsure)
        return 1;
    unsure = 0; /* homing was interrupted or failed, or steps may have been lost: home before anything moves */
    motion_home();
    wake_steps();
    return 0;
}
uint8_t cyl_board_moving(void) { return motion_moving(); }
