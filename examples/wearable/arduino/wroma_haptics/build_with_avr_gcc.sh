#!/bin/sh
# Compiles the sketch for the Bluno Nano (ATmega328P, 16 MHz) with Debian's gcc-avr, avr-libc
# and arduino-core-avr, without the Arduino IDE, and prints the program size. Usage:
#   build_with_avr_gcc.sh OUT_DIR [ARDUINO_AVR_DIR]
# ARDUINO_AVR_DIR defaults to /usr/share/arduino/hardware/arduino/avr. Exit 0 when the ELF links.
set -eu
out=$1
avr=${2:-/usr/share/arduino/hardware/arduino/avr}
here=$(cd "$(dirname "$0")" && pwd)
core=$avr/cores/arduino
variant=$avr/variants/eightanaloginputs
flags="-mmcu=atmega328p -DF_CPU=16000000L -DARDUINO=10819 -DARDUINO_AVR_NANO -DARDUINO_ARCH_AVR -Os -ffunction-sections -fdata-sections -Wall -I$core -I$variant -I$here"
mkdir -p "$out/core"
# The core is third-party code built as the Arduino IDE builds it (-fpermissive, warnings off).
for f in "$core"/*.c; do avr-gcc $flags -w -std=gnu11 -c "$f" -o "$out/core/$(basename "$f").o"; done
# WString.cpp is left out: Debian's gcc-avr 5.4 rejects its float buffer sizes, and the sketch
# uses no String (unreferenced sections are dropped at link time).
for f in "$core"/*.cpp; do [ "$(basename "$f")" = WString.cpp ] && continue; avr-g++ $flags -w -std=gnu++11 -fpermissive -fno-exceptions -fno-threadsafe-statics -c "$f" -o "$out/core/$(basename "$f").o"; done
for f in "$core"/*.S; do avr-gcc $flags -w -x assembler-with-cpp -c "$f" -o "$out/core/$(basename "$f").o"; done
avr-gcc $flags -std=gnu11 -Wextra -Werror -c "$here/wroma_haptic_decoder.c" -o "$out/wroma_haptic_decoder.o"
avr-g++ $flags -std=gnu++11 -fno-exceptions -Werror -x c++ -include Arduino.h -c "$here/wroma_haptics.ino" -o "$out/wroma_haptics.o"
avr-gcc -mmcu=atmega328p -Os -Wl,--gc-sections -o "$out/wroma_haptics.elf" "$out/wroma_haptics.o" "$out/wroma_haptic_decoder.o" "$out"/core/*.o
avr-size "$out/wroma_haptics.elf"
