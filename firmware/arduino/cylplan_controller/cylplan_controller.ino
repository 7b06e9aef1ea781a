// cylplan controller as an Arduino sketch (Arduino Mega 2560): the same protocol core, motion and board layer
// as the avr-libc build (firmware/), with the Arduino core's Serial for the port.
//
// Open this folder in the Arduino IDE (File > Open > cylplan_controller.ino), choose the board "Arduino Mega
// or Mega 2560" and its port, and Upload: the IDE compiles the sources in src/ with it, no make needed. src/
// holds copies of firmware/config.h, core/ and avr/board_avr.*: edit the arm's settings in src/config.h (or in
// firmware/config.h and run `make -C firmware sketch` to copy them here again). See firmware/README.md.
//
// Unlike the avr-libc build, the Arduino core owns the receive interrupt: an EST is read from Serial like any
// line (its 64-byte receive buffer can lose bytes of a long burst, which the core does not count), so the
// avr-libc build is the one that never loses an e-stop; replies never wait for room to send (dropped, counted).
#include "src/config.h"
#include "src/core/cylproto.h"
#include "src/core/motion.h"
#include "src/avr/board_avr.h"

static cyl_core_t core;
static int32_t tx_lost;

void cyl_board_counts(int32_t counts[3]) {
  counts[0] = 0;  // the Arduino core does not count what its receive buffer dropped
  counts[1] = tx_lost;
  counts[2] = motion_homed();
}

void setup() {
  noInterrupts();
  board_init();
  cyl_init(&core);
  interrupts();
  Serial.begin(CYL_BAUD);
  board_start(&core);  // homes one joint at a time; meanwhile HEL, LIM, STA, DIA and EST are answered
}

void loop() {
  board_poll(&core);
  while (Serial.available() > 0) {
    uint8_t n = cyl_feed(&core, (uint8_t)Serial.read());
    if (!n) continue;
    if (Serial.availableForWrite() >= n)
      Serial.write((const uint8_t *)core.out, n);
    else
      tx_lost++;  // a burst outran the replies: drop this one rather than stop reading (an EST may follow)
  }
}
