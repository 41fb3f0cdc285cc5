// brushbot firmware for the TinkerKit Braccio — this file only lets the Arduino IDE open the
// folder as a sketch. The firmware is plain avr-libc C in the .c files next to it (main() is in
// main.c and replaces the Arduino core's, so setup()/loop() are not used). Upload from the IDE
// as an Arduino Uno, or from a shell: make upload PORT=/dev/ttyACM0
