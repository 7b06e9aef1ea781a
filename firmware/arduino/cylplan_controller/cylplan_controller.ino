// cylplan controller as an Arduino sketch (Arduino Mega 2560): the same program as the avr-libc build
// (firmware/avr/main_avr.c), compiled by the Arduino IDE.
//
// Open this folder in the Arduino IDE (File > Open > cylplan_controller.ino), choose the board "Arduino Mega
// or Mega 2560" and its port, and Upload: the IDE compiles the sources in src/ with it, no make needed. src/
// holds copies of firmware/config.h, core/ and avr/: edit the arm's settings in src/config.h (or in
// firmware/config.h and run `make -C firmware sketch` to copy them here again). See firmware/README.md.
//
// The sketch does not use the Arduino core's Serial: controller_run() drives USART0 itself, with interrupts
// both ways and the EST recogniser in front of its receive buffer, so an e-stop is never lost after a burst,
// exactly as in the avr-libc build. (Opening the Serial Monitor resets the board, as any port opening does.)
#include "src/avr/controller_avr.h"

void setup() {
  controller_run();  // homes one joint at a time, then serves the port; never returns
}

void loop() {}
