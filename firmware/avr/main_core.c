/* The protocol core alone on an ATmega328P (Arduino Uno): USART0 and the core, no motors.
 *
 * It answers every message; a set "arrives" at once (measured = the last accepted target, starting at home).
 * It is the measure of what the protocol costs a small board (make size), and a loop-back for a first
 * serial test before motors are wired.
 */
#include <avr/interrupt.h>
#include <avr/io.h>

#include "../config.h"
#include "../core/cylproto.h"

static cyl_core_t core;
static int32_t at[4] = CYL_HOME;

void cyl_board_measured(int32_t wire[4])
{
    for (uint8_t j = 0; j < 4; j++)
        wire[j] = at[j];
}
void cyl_board_target(const int32_t wire[4])
{
    for (uint8_t j = 0; j < 4; j++)
        at[j] = wire[j];
}
void cyl_board_estop(void) {}
uint8_t cyl_board_resume(void) { return 1; }
void cyl_board_counts(int32_t counts[3])
{
    counts[0] = counts[1] = 0; /* it waits on the wire both ways: nothing is lost, and an EST can wait */
    counts[2] = 0x0F;
}
uint8_t cyl_board_moving(void) { return 0; }

int main(void)
{
    UCSR0A = _BV(U2X0);
    UBRR0 = (uint16_t)((F_CPU / 8 / CYL_BAUD) - 1);
    UCSR0C = _BV(UCSZ01) | _BV(UCSZ00);
    UCSR0B = _BV(RXEN0) | _BV(TXEN0);
    cyl_init(&core);
    for (;;) {
        while (!(UCSR0A & _BV(RXC0)))
            ;
        uint8_t n = cyl_feed(&core, UDR0);
        for (uint8_t i = 0; i < n; i++) {
            while (!(UCSR0A & _BV(UDRE0)))
                ;
            UDR0 = (uint8_t)core.out[i];
        }
    }
}
