# brushbot Braccio firmware: plain avr-libc (Debian's Arduino core does not build with its avr-gcc).
#   make            build build/brushbot-braccio.elf and .hex, print the size
#   make upload     flash an Uno with avrdude (PORT=/dev/ttyACM0)
#   make harness    build the simavr test harness (needs libsimavr-dev)
#   make release    copy the .hex next to the sources: the prebuilt firmware the package ships
#                   (brushbot robot flash writes it; tests/test_robot_flash.py checks it is current)
MCU ?= atmega328p
F_CPU ?= 16000000UL
PORT ?= /dev/ttyACM0
CC := avr-gcc
OBJCOPY := avr-objcopy
SIZE := avr-size
BUILD ?= build
SRC := main.c servo.c uart.c motion.c protocol.c
OBJ := $(SRC:%.c=$(BUILD)/%.o)
CFLAGS := -mmcu=$(MCU) -DF_CPU=$(F_CPU) -Os -std=gnu11 -Wall -Wextra -Werror -ffunction-sections -fdata-sections
LDFLAGS := -mmcu=$(MCU) -Wl,--gc-sections
ELF := $(BUILD)/brushbot-braccio.elf

.PHONY: all upload harness clean size release
all: $(BUILD)/brushbot-braccio.hex size

$(BUILD)/%.o: %.c config.h servo.h uart.h motion.h protocol.h | $(BUILD)
	$(CC) $(CFLAGS) -c $< -o $@

$(ELF): $(OBJ)
	$(CC) $(LDFLAGS) $^ -o $@

$(BUILD)/brushbot-braccio.hex: $(ELF)
	$(OBJCOPY) -O ihex -R .eeprom $< $@

size: $(ELF)
	@$(SIZE) $<

$(BUILD):
	mkdir -p $(BUILD)

upload: $(BUILD)/brushbot-braccio.hex
	avrdude -p $(MCU) -c arduino -P $(PORT) -b 115200 -U flash:w:$<:i

release: $(BUILD)/brushbot-braccio.hex
	cp $< brushbot-braccio.hex

harness: $(BUILD)/harness

$(BUILD)/harness: harness/harness.c | $(BUILD)
	cc -O2 -Wall -I/usr/include/simavr $< -o $@ -lsimavr

clean:
	rm -rf $(BUILD)
