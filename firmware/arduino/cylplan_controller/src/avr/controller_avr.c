/* The cylplan controller on an ATmega2560 (Arduino Mega): USART0 at CYL_BAUD, 8N1, the protocol core, the board.
 *
 * controller_run() is the whole program; main_avr.c (plain avr-libc) and the Arduino sketch both call it, so the
 * sketch has the same interrupt-driven port and the same EST recogniser (it does not use the Arduino Serial).
 *
 * At power-on the joints home, one at a time (motion.c), while the protocol core already answers: until homing
 * is over the controller is e-stopped with reason "homing" (DIA), so every SET is refused (NAK estop) but HEL,
 * LIM, STA, DIA and EST are answered. A homing that fails leaves it e-stopped with the joint and the phase as
 * its reason ("home_q3_never_closed") until RES, which homes again.
 *
 * Both directions are interrupt-driven, so nothing waits on the wire: received bytes go to a ring the main
 * loop reads; replies go to a transmit ring the UDRE interrupt empties. A reply that does not fit the transmit
 * ring whole is dropped and counted (a host sent a burst faster than the answers can leave): the receive path
 * never waits for the transmitter. Bytes lost to a full receive ring are counted too. DIA reports both. Between
 * bytes the CPU sleeps (idle mode: the step timer and the receiver wake it).
 */
#include <avr/interrupt.h>
#include <avr/io.h>
#include <avr/sleep.h>

#include "../config.h"
#include "../core/cylproto.h"
#include "../core/motion.h"
#include "board_avr.h"
#include "controller_avr.h"

#define RX_SIZE 256 /* two whole frames and more; uint8_t indices wrap at it by themselves */
static volatile uint8_t rx[RX_SIZE];
static volatile uint8_t rx_head, rx_tail;
static volatile uint8_t est_pending; /* an intact EST frame arrived: e-stop before anything else */
static volatile int32_t rx_lost, tx_lost;
#define TX_SIZE 256 /* a power of two: several replies */
static volatile uint8_t tx[TX_SIZE];
static volatile uint16_t tx_head, tx_tail;
static cyl_core_t core;

/* The EST sniffer: every byte the receiver gets passes here first, before the ring, so an EST is honoured
 * even when the ring is full (a burst longer than the ring while the main loop is busy answering and the
 * joints move) and its frame is lost from the ring. It recognises only an intact EST frame, "$<seq>,EST[,fields]*<CRC>\n" with its CRC right,
 * exactly what the core would act on; the host resends EST until answered, so the answer comes later. */
#define EST_MAX 32
static uint8_t est_buf[EST_MAX];
static uint8_t est_len;

static uint8_t is_est_frame(const uint8_t *f, uint8_t n) /* f[0] == '$', no newline */
{
    if (n < 10) /* the shortest: "$0,EST*HHHH" */
        return 0;
    uint8_t star = (uint8_t)(n - 5); /* "*HHHH" ends the frame */
    uint8_t i = 1, digits = 0;
    while (i < star && f[i] >= '0' && f[i] <= '9') {
        i++;
        digits++;
    }
    if (digits == 0 || digits > 5 || f[star] != '*' || (uint8_t)(i + 4) > star || f[i] != ',' ||
        f[i + 1] != 'E' || f[i + 2] != 'S' || f[i + 3] != 'T' || (f[i + 4] != '*' && f[i + 4] != ','))
        return 0; /* EST may carry fields ("EST,1,2"): the core ignores them, and so does this */
    uint16_t crc = 0;
    for (uint8_t k = 0; k < 4; k++) {
        uint8_t v = cyl_hex_value(f[star + 1 + k]);
        if (v == 0xFF)
            return 0;
        crc = (uint16_t)((crc << 4) | v);
    }
    return cyl_crc16(f + 1, (uint8_t)(star - 1)) == crc; /* the CRC covers what lies between '$' and '*' */
}

static void sniff_est(uint8_t byte)
{
    if (byte == '$') {
        est_buf[0] = byte;
        est_len = 1;
    } else if (est_len == 0) {
        return;
    } else if (byte == '\n') {
        if (is_est_frame(est_buf, est_len))
            est_pending = 1;
        est_len = 0;
    } else if (est_len < EST_MAX) {
        est_buf[est_len++] = byte;
    } else {
        est_len = 0; /* longer than any EST frame */
    }
}

static void honour_est(void)
{
    if (est_pending) {
        est_pending = 0;
        cyl_estop(&core);
    }
}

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
        sniff_est(byte);
        uint8_t next = (uint8_t)((rx_head + 1) & (RX_SIZE - 1));
        if (next != rx_tail) {
            rx[rx_head] = byte;
            rx_head = next;
        } else if (rx_lost < 0x7FFFFFFFL) { /* the line fails its CRC and the host sends it again */
            rx_lost++;
        }
    }
}

ISR(USART0_UDRE_vect)
{
    if (tx_tail == tx_head) {
        UCSR0B &= (uint8_t)~_BV(UDRIE0); /* nothing left to send */
        return;
    }
    UDR0 = tx[tx_tail];
    tx_tail = (uint16_t)((tx_tail + 1) & (TX_SIZE - 1));
}

static void uart_init(void)
{
    UCSR0A = _BV(U2X0);
    UBRR0 = (uint16_t)((F_CPU / 8 / CYL_BAUD) - 1);
    UCSR0C = _BV(UCSZ01) | _BV(UCSZ00);
    UCSR0B = _BV(RXEN0) | _BV(TXEN0) | _BV(RXCIE0);
}

/* A whole reply into the transmit ring, or none of it (counted): never waits. */
static void uart_send(const char *data, uint8_t n)
{
    uint16_t used = (uint16_t)((tx_head - tx_tail) & (TX_SIZE - 1)); /* tx_tail may only grow meanwhile */
    if (used + n > TX_SIZE - 1) {
        if (tx_lost < 0x7FFFFFFFL)
            tx_lost++;
        return;
    }
    uint16_t head = tx_head;
    while (n--) {
        tx[head] = (uint8_t)*data++;
        head = (uint16_t)((head + 1) & (TX_SIZE - 1));
    }
    cli();
    tx_head = head;
    UCSR0B |= _BV(UDRIE0);
    sei();
}

void cyl_board_counts(int32_t counts[3])
{
    cli();
    counts[0] = rx_lost;
    counts[1] = tx_lost;
    sei();
    counts[2] = motion_homed();
}

void controller_run(void)
{
    board_init();
    cyl_init(&core);
    uart_init();
    sei();
    board_start(&core);
    set_sleep_mode(SLEEP_MODE_IDLE);
    for (;;) {
        honour_est();
        board_poll(&core);
        cli();
        if (rx_head == rx_tail && !est_pending) {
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
            uart_send(core.out, n);
    }
}
