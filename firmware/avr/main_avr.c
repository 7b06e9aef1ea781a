/* cylplan controller for an ATmega2560 (Arduino Mega), plain avr-libc: USART0 at CYL_BAUD, 8N1.
 *
 * At power-on every joint homes (the serial port is not read meanwhile: the host's HEL is retried), then the
 * protocol core answers each line. A joint whose switch never closes leaves the controller e-stopped: every SET
 * is refused (NAK estop) until RES, which homes again. Between bytes the CPU sleeps (idle mode: the step timer
 * and the receiver wake it).
 */
#include <avr/interrupt.h>
#include <avr/io.h>
#include <avr/sleep.h>

#include "../config.h"
#include "../core/cylproto.h"
#include "board_avr.h"

#define RX_SIZE 128 /* a power of two: a whole frame, and more */
static volatile uint8_t rx[RX_SIZE];
static volatile uint8_t rx_head, rx_tail;
static cyl_core_t core;

ISR(USART0_RX_vect)
{
    /* Status first, as the datasheet orders it (its error flags belong to the byte in UDR0), and drain every
     * byte the receiver holds. The last read of UCSR0A, with the receiver empty, is also what keeps simavr's
     * receiver flowing: it gives more bytes only when the status is read with its buffer empty (simavr #144). */
    uint8_t status;
    while ((status = UCSR0A) & _BV(RXC0)) {
        uint8_t byte = UDR0;
        if (status & (_BV(FE0) | _BV(DOR0)))
            byte = 0xFF; /* a framing error or an overrun: not ASCII, so the line fails its checks */
        uint8_t next = (uint8_t)((rx_head + 1) & (RX_SIZE - 1));
        if (next != rx_tail) { /* full: the byte is lost, the line fails its CRC and the host sends it again */
            rx[rx_head] = byte;
            rx_head = next;
        }
    }
}

static void uart_init(void)
{
    UCSR0A = _BV(U2X0);
    UBRR0 = (uint16_t)((F_CPU / 8 / CYL_BAUD) - 1);
    UCSR0C = _BV(UCSZ01) | _BV(UCSZ00);
    UCSR0B = _BV(RXEN0) | _BV(TXEN0) | _BV(RXCIE0);
}

static void uart_write(const char *data, uint8_t n)
{
    while (n--) {
        while (!(UCSR0A & _BV(UDRE0)))
            ;
        UDR0 = (uint8_t)*data++;
    }
}

int main(void)
{
    board_init();
    cyl_init(&core);
    sei();
    uint8_t homed = board_home();
    uart_init();
    if (!homed)
        cyl_estop(&core);
    set_sleep_mode(SLEEP_MODE_IDLE);
    for (;;) {
        cli();
        if (rx_head == rx_tail) {
            sleep_enable();
            sei();
            sleep_cpu();
            sleep_disable();
            continue;
        }
        uint8_t byte = rx[rx_tail];
        rx_tail = (uint8_t)((rx_tail + 1) & (RX_SIZE - 1));
        sei();
        uint8_t n = cyl_feed(&core, byte);
        if (n)
            uart_write(core.out, n);
    }
}
