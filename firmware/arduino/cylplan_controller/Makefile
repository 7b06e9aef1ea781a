# Compile-check the sketch with Debian's arduino-mk (apt-get install arduino-mk arduino-core-avr):
#   make sketch-sources && make
ARDUINO_DIR ?= /usr/share/arduino
BOARD_TAG ?= mega
BOARD_SUB ?= atmega2560
ARDUINO_LIBS :=
OBJDIR ?= ../../build/arduino
SRC := ../..
LOCAL_C_SRCS := src/core/cylproto.c src/core/motion.c src/avr/board_avr.c src/avr/controller_avr.c
LOCAL_CPP_SRCS :=
LOCAL_INO_SRCS := cylplan_controller.ino
# Debian's Arduino core (WString.cpp) uses DECIMAL_DIG, which Debian's avr-libc float.h does not define.
CPPFLAGS := -DDECIMAL_DIG=17

sketch-sources:
	@mkdir -p src/core src/avr
	@cp $(SRC)/config.h src/config.h
	@cp $(SRC)/core/cylproto.c $(SRC)/core/cylproto.h $(SRC)/core/motion.c $(SRC)/core/motion.h src/core/
	@cp $(SRC)/avr/board_avr.c $(SRC)/avr/board_avr.h $(SRC)/avr/controller_avr.c $(SRC)/avr/controller_avr.h src/avr/

include /usr/share/arduino/Arduino.mk
.DEFAULT_GOAL := all
