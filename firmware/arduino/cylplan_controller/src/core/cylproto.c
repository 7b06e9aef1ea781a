/* The cylplan controller protocol, version 1 (PROTOCOL.md): framing, checks, messages, states.
 *
 * The order of checks is the document's: a line longer than 120 bytes, without '$' or without a readable
 * sequence number gets no answer; a frame that does not parse gets NAK checksum; then unknown types, EST
 * (always), field syntax and count (NAK format), then the message itself. Exactly once: SET index last+1 is
 * accepted, index last is acknowledged again without moving, anything else is NAK gap.
 */
#include "cylproto.h"
#include "../config.h"

#ifdef __AVR__
#include <util/crc16.h>
#endif

static const int32_t limit_lo[4] = CYL_LIMIT_LO;
static const int32_t limit_hi[4] = CYL_LIMIT_HI;
static const int32_t max_speed[4] = CYL_MAX_SPEED;

#define MAX_FIELDS 5
#define INT32_MAX_ ((int32_t)0x7FFFFFFFL)

uint16_t cyl_crc16(const uint8_t *data, uint8_t len)
{
    uint16_t crc = 0xFFFF;
    while (len--) {
#ifdef __AVR__
        crc = _crc_xmodem_update(crc, *data++); /* avr-libc's: the same polynomial, in a few cycles a byte */
#else
        crc ^= (uint16_t)(*data++) << 8;
        for (uint8_t i = 0; i < 8; i++)
            crc = (crc & 0x8000) ? (uint16_t)((crc << 1) ^ 0x1021) : (uint16_t)(crc << 1);
#endif
    }
    return crc;
}

void cyl_init(cyl_core_t *core)
{
    core->len = 0;
    core->discarding = 0;
    core->estopped = 0;
    core->last = -1;
    core->reason = "none";
}

void cyl_estop_because(cyl_core_t *core, const char *reason)
{
    core->estopped = 1;
    core->reason = reason;
    cyl_board_estop();
}

void cyl_estop(cyl_core_t *core) { cyl_estop_because(core, "est"); }

void cyl_release(cyl_core_t *core)
{
    core->estopped = 0;
    core->reason = "none";
}

/* ------------------------------------------------------------------ parsing */

/* A sequence number: 0 or [1-9][0-9]{0,4}, at most 65535. Returns -1 if not. */
static int32_t parse_seq(const uint8_t *s, uint8_t n)
{
    if (n == 0 || n > 5 || (s[0] == '0' && n > 1))
        return -1;
    int32_t v = 0;
    for (uint8_t i = 0; i < n; i++) {
        if (s[i] < '0' || s[i] > '9')
            return -1;
        v = v * 10 + (s[i] - '0');
    }
    return v > 65535L ? -1 : v;
}

/* An integer field: 0 or -?[1-9][0-9]{0,9} within 32 bits. Returns 1 and sets *out, or 0. */
static uint8_t parse_int(const uint8_t *s, uint8_t n, int32_t *out)
{
    uint8_t neg = 0;
    if (n && s[0] == '-') {
        neg = 1;
        s++;
        n--;
    }
    if (n == 0 || n > 10 || (s[0] == '0' && (n > 1 || neg)))
        return 0;
    uint32_t v = 0;
    for (uint8_t i = 0; i < n; i++) {
        uint8_t d = (uint8_t)(s[i] - '0');
        if (d > 9)
            return 0;
        if (v > 429496729UL || (v == 429496729UL && d > 5))
            return 0; /* beyond 2^32: certainly outside 32 bits */
        v = v * 10 + d;
    }
    if (neg ? v > 2147483648UL : v > 2147483647UL)
        return 0;
    *out = neg ? (int32_t)(0 - v) : (int32_t)v;
    return 1;
}

/* The sequence number of a line that does not parse, for its NAK: between the first '$' and the next ','. */
static int32_t seq_of(const uint8_t *line, uint8_t n)
{
    uint8_t i = 0;
    while (i < n && line[i] != '$')
        i++;
    if (i == n)
        return -1;
    uint8_t start = ++i;
    while (i < n && line[i] != ',')
        i++;
    if (i == n)
        return -1;
    return parse_seq(line + start, (uint8_t)(i - start));
}

uint8_t cyl_hex_value(uint8_t c)
{
    if (c >= '0' && c <= '9')
        return (uint8_t)(c - '0');
    if (c >= 'A' && c <= 'F')
        return (uint8_t)(c - 'A' + 10);
    return 0xFF;
}

/* ------------------------------------------------------------------ replies */

typedef struct {
    char *buf;
    uint8_t len;
} writer_t;

static void put_char(writer_t *w, char c)
{
    if (w->len < CYL_MAX_FRAME - 6) /* room for "*CCCC\n"; our replies are far shorter */
        w->buf[w->len++] = c;
}

static void put_text(writer_t *w, const char *s)
{
    while (*s)
        put_char(w, *s++);
}

/* Decimal by subtracting powers of ten: an 8-bit board has no divider, and a 32-bit division costs hundreds
 * of cycles a digit (a reply has up to 40 digits; the board must keep up with a burst while the joints move). */
static void put_number(writer_t *w, int32_t value)
{
    static const uint32_t tens[10] = {1000000000UL, 100000000UL, 10000000UL, 1000000UL, 100000UL,
                                      10000UL, 1000UL, 100UL, 10UL, 1UL};
    uint32_t v = value < 0 ? (uint32_t)0 - (uint32_t)value : (uint32_t)value;
    if (value < 0)
        put_char(w, '-');
    uint8_t started = 0;
    for (uint8_t k = 0; k < 10; k++) {
        char digit = '0';
        while (v >= tens[k]) {
            v -= tens[k];
            digit++;
        }
        if (digit != '0' || started || k == 9) {
            put_char(w, digit);
            started = 1;
        }
    }
}

static void put_int(writer_t *w, int32_t value)
{
    put_char(w, ',');
    put_number(w, value);
}

static void begin_reply(writer_t *w, cyl_core_t *core, int32_t seq, const char *type)
{
    w->buf = core->out;
    w->len = 0;
    put_char(w, '$');
    put_number(w, seq);
    put_char(w, ',');
    put_text(w, type);
}

static uint8_t end_reply(writer_t *w)
{
    static const char hex[] = "0123456789ABCDEF";
    uint16_t crc = cyl_crc16((const uint8_t *)w->buf + 1, (uint8_t)(w->len - 1));
    w->buf[w->len++] = '*';
    w->buf[w->len++] = hex[(crc >> 12) & 0xF];
    w->buf[w->len++] = hex[(crc >> 8) & 0xF];
    w->buf[w->len++] = hex[(crc >> 4) & 0xF];
    w->buf[w->len++] = hex[crc & 0xF];
    w->buf[w->len++] = '\n';
    return w->len;
}

static uint8_t nak(cyl_core_t *core, int32_t seq, int32_t about, const char *reason)
{
    writer_t w;
    begin_reply(&w, core, seq, "NAK");
    put_int(&w, about);
    put_char(&w, ',');
    put_text(&w, reason);
    return end_reply(&w);
}

static uint8_t with_last(cyl_core_t *core, int32_t seq, const char *type)
{
    writer_t w;
    begin_reply(&w, core, seq, type);
    put_int(&w, core->last);
    return end_reply(&w);
}

static uint8_t with_measured(cyl_core_t *core, int32_t seq, const char *type, int32_t first)
{
    int32_t m[4];
    writer_t w;
    cyl_board_measured(m);
    begin_reply(&w, core, seq, type);
    if (type[0] == 'S') { /* STA,<state>,<last>,... */
        put_int(&w, core->estopped ? 2 : (cyl_board_moving() ? 1 : 0));
        put_int(&w, core->last);
    } else {
        put_int(&w, first);
    }
    for (uint8_t j = 0; j < 4; j++)
        put_int(&w, m[j]);
    return end_reply(&w);
}

/* ---------------------------------------------------------------- messages */

#define TYPE_IS(t, a, b, c) ((t)[0] == (a) && (t)[1] == (b) && (t)[2] == (c))

static uint8_t handle(cyl_core_t *core, const uint8_t *line, uint8_t n)
{
    /* the frame: after the first '$', up to a '*CCCC' at the end */
    if (n && line[n - 1] == '\r')
        n--;
    uint8_t start = 0;
    while (start < n && line[start] != '$')
        start++;
    if (start == n)
        return 0; /* no '$': no answer */
    const uint8_t *body = line + start + 1;
    uint8_t blen = (uint8_t)(n - start - 1);
    uint8_t ok = blen >= 6 && body[blen - 5] == '*';
    if (ok) {
        uint16_t given = 0;
        for (uint8_t i = (uint8_t)(blen - 4); i < blen; i++) {
            uint8_t h = cyl_hex_value(body[i]);
            if (h == 0xFF)
                ok = 0;
            given = (uint16_t)((given << 4) | (h & 0xF));
        }
        blen = (uint8_t)(blen - 5);
        ok = ok && cyl_crc16(body, blen) == given;
    }
    /* split the body on ',': sequence number, type, fields */
    uint8_t cut[2 + MAX_FIELDS + 1]; /* where each part starts; one more field than any request has */
    uint8_t end[2 + MAX_FIELDS + 1]; /* where it ends */
    uint8_t parts = 0;
    int32_t seq = -1;
    if (ok) {
        cut[0] = 0;
        parts = 1;
        for (uint8_t i = 0; i < blen; i++) {
            if (body[i] >= 0x80)
                ok = 0; /* not ASCII */
            if (body[i] == ',') {
                if (parts < sizeof cut) {
                    end[parts - 1] = i;
                    cut[parts] = (uint8_t)(i + 1);
                }
                if (parts < 255)
                    parts++;
            }
        }
        if (parts <= sizeof cut)
            end[parts - 1] = blen;
        else
            end[sizeof cut - 1] = blen; /* not read: too many fields is a format error */
    }
#define PART(k) (body + cut[k])
#define PART_LEN(k) ((uint8_t)(end[k] - cut[k]))
    if (ok) {
        if (parts < 2)
            ok = 0;
        else {
            seq = parse_seq(PART(0), PART_LEN(0));
            const uint8_t *ty = PART(1);
            if (seq < 0 || PART_LEN(1) != 3 || ty[0] < 'A' || ty[0] > 'Z' || ty[1] < 'A' || ty[1] > 'Z' ||
                ty[2] < 'A' || ty[2] > 'Z')
                ok = 0;
        }
    }
    if (!ok) {
        seq = seq_of(line, n);
        return seq < 0 ? 0 : nak(core, seq, seq, "checksum");
    }
    const uint8_t *t = PART(1);
    if (TYPE_IS(t, 'E', 'S', 'T')) { /* whatever its fields: stopping is always allowed */
        cyl_estop(core);
        return with_last(core, seq, "EST");
    }
    uint8_t expected;
    if (TYPE_IS(t, 'H', 'E', 'L'))
        expected = 1;
    else if (TYPE_IS(t, 'S', 'E', 'T'))
        expected = 5;
    else if (TYPE_IS(t, 'L', 'I', 'M') || TYPE_IS(t, 'B', 'E', 'G') || TYPE_IS(t, 'S', 'T', 'A') ||
             TYPE_IS(t, 'R', 'E', 'S') || TYPE_IS(t, 'D', 'I', 'A'))
        expected = 0;
    else
        return nak(core, seq, seq, "unknown");
    int32_t v[MAX_FIELDS + 1];
    uint8_t fields = (uint8_t)(parts - 2);
    if (fields > MAX_FIELDS)
        return nak(core, seq, seq, "format");
    for (uint8_t k = 0; k < fields; k++)
        if (!parse_int(PART(k + 2), PART_LEN(k + 2), &v[k]))
            return nak(core, seq, seq, "format");
    if (fields != expected)
        return nak(core, seq, seq, "format");

    if (TYPE_IS(t, 'H', 'E', 'L')) {
        writer_t w;
        begin_reply(&w, core, seq, "HEL");
        put_int(&w, CYL_VERSION);
        put_char(&w, ',');
        put_text(&w, CYL_NAME);
        return end_reply(&w);
    }
    if (TYPE_IS(t, 'L', 'I', 'M')) {
        writer_t w;
        begin_reply(&w, core, seq, "LIM");
        for (uint8_t j = 0; j < 4; j++) {
            put_int(&w, limit_lo[j]);
            put_int(&w, limit_hi[j]);
        }
        for (uint8_t j = 0; j < 4; j++)
            put_int(&w, max_speed[j]);
        return end_reply(&w);
    }
    if (TYPE_IS(t, 'S', 'T', 'A'))
        return with_measured(core, seq, "STA", 0);
    if (TYPE_IS(t, 'B', 'E', 'G')) {
        core->last = -1;
        return with_last(core, seq, "BEG");
    }
    if (TYPE_IS(t, 'R', 'E', 'S')) {
        if (cyl_board_resume()) {
            cyl_release(core);
        } else { /* the board homes first: the stream's sets no longer say where the joints are */
            core->estopped = 1;
            core->reason = "homing";
            core->last = -1;
        }
        return with_last(core, seq, "RES");
    }
    if (TYPE_IS(t, 'D', 'I', 'A')) { /* DIA,<rx lost>,<tx dropped>,<homed>,<reason> */
        int32_t c[3];
        writer_t w;
        cyl_board_counts(c);
        begin_reply(&w, core, seq, "DIA");
        for (uint8_t k = 0; k < 3; k++)
            put_int(&w, c[k]);
        put_char(&w, ',');
        put_text(&w, core->reason);
        return end_reply(&w);
    }
    /* SET,<index>,<q1>,<q2>,<q3>,<q4> */
    int32_t index = v[0];
    if (core->estopped)
        return nak(core, seq, index, "estop");
    if (index == core->last) /* the host missed our ACK: acknowledge again, move nothing */
        return with_measured(core, seq, "ACK", index);
    if (core->last == INT32_MAX_ || index != core->last + 1)
        return nak(core, seq, index, "gap");
    for (uint8_t j = 0; j < 4; j++)
        if (v[j + 1] < limit_lo[j] || v[j + 1] > limit_hi[j])
            return nak(core, seq, index, "limits");
    cyl_board_target(v + 1);
    core->last = index;
    return with_measured(core, seq, "ACK", index);
}

uint8_t cyl_feed(cyl_core_t *core, uint8_t byte)
{
    if (core->discarding) {
        if (byte == '\n')
            core->discarding = 0;
        return 0;
    }
    if (byte == '\n') {
        uint8_t n = core->len;
        core->len = 0;
        return handle(core, core->line, n);
    }
    core->line[core->len++] = byte;
    if (core->len >= CYL_MAX_FRAME) { /* with its '\n' it would exceed 120 bytes: drop it whole */
        core->len = 0;
        core->discarding = 1;
    }
    return 0;
}
