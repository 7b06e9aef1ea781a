/* cylplan controller for an ATmega2560 (Arduino Mega) in plain avr-libc: the program is controller_run()
 * (controller_avr.c), which the Arduino sketch runs too. */
#include "controller_avr.h"

int main(void)
{
    controller_run();
}
