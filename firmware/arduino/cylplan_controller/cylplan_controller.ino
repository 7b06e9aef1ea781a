// cylplan controller as an Arduino sketch (Arduino Mega 2560): the same protocol core, motion and board layer
// as the avr-libc build (firmware/), with the Arduino core's Serial for the port.
//
// The sketch compiles the firmware's sources from src/: run `make -C firmware sketch` once (it copies
// config.h, core/ and avr/board_avr.* there), then open this folder in the Arduino IDE, choose
// "Arduino Mega or Mega 2560" and upload. Edit firmware/config.h (not the copy) and run the make again.
#include "src/config.h"
#include "src/core/cylproto.h"
#include "src/avr/board_avr.h"

static cyl_core_t core;

void setup() {
  noInterrupts();
  board_init();
  cyl_init(&core);
  interrupts();
  uint8_t homed = board_home();  // the port is not read while the joints home: the host's HEL is retried
  Serial.begin(CYL_BAUD);
  if (!homed) cyl_estop(&core);  // a switch never closed: refuse sets until RES homes again
}

void loop() {
  while (Serial.available() > 0) {
    uint8_t n = cyl_feed(&core, (uint8_t)Serial.read());
    if (n) Serial.write((const uint8_t *)core.out, n);
  }
}
