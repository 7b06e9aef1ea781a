# cylplan controller firmware: `make` builds everything the tools here allow, into $(BUILD) (not in git).
#   make avr      ATmega2560 (Arduino Mega) firmware: build/mega2560/cylplan.elf and .hex
#   make core328  the protocol core alone for an ATmega328P (Arduino Uno), to show it fits
#   make host     the core as a host process on a pty (tests)
#   make sim      the simavr harness that runs the AVR build with counted step pulses (tests)
#   make size     flash and RAM of both AVR builds
#   make flash PORT=/dev/ttyACM0   upload the Mega build with avrdude
BUILD ?= build
HOST_CC ?= cc
AVR_CC ?= avr-gcc
AVR_OBJCOPY ?= avr-objcopy
AVR_SIZE ?= avr-size
AVRDUDE ?= avrdude
PORT ?= /dev/ttyACM0
F_CPU ?= 16000000UL

CORE := core/cylproto.c
MOTION := core/motion.c
HEADERS := config.h core/cylproto.h core/motion.h
AVR_FLAGS := -std=gnu99 -Os -Wall -Wextra -Werror -ffunction-sections -fdata-sections -DF_CPU=$(F_CPU)
AVR_LINK := -Wl,--gc-sections

.PHONY: all avr core328 host sim size flash clean
all: avr core328 host sim

avr: $(BUILD)/mega2560/cylplan.elf $(BUILD)/mega2560/cylplan.hex
core328: $(BUILD)/core328/cylplan-core.elf
host: $(BUILD)/host/cylplan-host
sim: $(BUILD)/sim/cylplan-sim

$(BUILD)/mega2560/cylplan.elf: avr/main_avr.c avr/controller_avr.c avr/controller_avr.h avr/board_avr.c avr/board_avr.h \
		$(CORE) $(MOTION) $(HEADERS)
	@mkdir -p $(@D)
	$(AVR_CC) -mmcu=atmega2560 $(AVR_FLAGS) -o $@ avr/main_avr.c avr/controller_avr.c avr/board_avr.c $(CORE) $(MOTION) \
	  $(AVR_LINK)

$(BUILD)/mega2560/cylplan.hex: $(BUILD)/mega2560/cylplan.elf
	$(AVR_OBJCOPY) -O ihex -R .eeprom -R .mmcu $< $@

$(BUILD)/core328/cylplan-core.elf: avr/main_core.c $(CORE) $(HEADERS)
	@mkdir -p $(@D)
	$(AVR_CC) -mmcu=atmega328p $(AVR_FLAGS) -DCYL_NAME='"cylplan-core"' -o $@ avr/main_core.c $(CORE) $(AVR_LINK)

$(BUILD)/host/cylplan-host: host/host_main.c $(CORE) $(MOTION) $(HEADERS)
	@mkdir -p $(@D)
	$(HOST_CC) -std=gnu99 -O2 -Wall -Wextra -Werror -DCYL_NAME='"cylplan-host"' -o $@ host/host_main.c $(CORE) $(MOTION)

$(BUILD)/sim/cylplan-sim: sim/cylplan_sim.c sim/ramps14_pins.h config.h
	@mkdir -p $(@D)
	$(HOST_CC) -std=gnu99 -O2 -Wall -Wextra -o $@ sim/cylplan_sim.c \
	  $$(pkg-config --cflags simavr) -lsimavr -lelf -lutil

size: avr core328
	$(AVR_SIZE) --format=avr --mcu=atmega2560 $(BUILD)/mega2560/cylplan.elf
	$(AVR_SIZE) --format=avr --mcu=atmega328p $(BUILD)/core328/cylplan-core.elf

flash: $(BUILD)/mega2560/cylplan.hex
	$(AVRDUDE) -p atmega2560 -c wiring -P $(PORT) -b 115200 -D -U flash:w:$<:i

clean:
	rm -rf $(BUILD)

# The Arduino sketch's copy of the sources (firmware/arduino/cylplan_controller/src, committed so that the sketch
# opens in the Arduino IDE as it is; tests/test_firmware.py checks the copies match). Run after editing them here.
.PHONY: sketch
sketch:
	$(MAKE) -C arduino/cylplan_controller sketch-sources
