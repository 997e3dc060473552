// W-ROMA haptic unit (Bluno Nano, ATmega328P): receives framed motor commands from the phone
// over the Bluno's BLE-serial bridge (Serial, 115200 baud) and drives six vibration motors
// (paper section III). A diagonal arrives as two lateral motors at once. A pattern lasts the
// frame's duration (the phone sends 1000 ms); a corrupt, truncated, stale or repeated frame is
// never acted on (decoder: wroma_haptic_decoder.c, byte layout: docs/haptic_protocol.md).
#include "wroma_haptic_decoder.h"

// PWM-capable pins of the Nano; each drives a motor through a transistor (motor + flyback diode).
static const uint8_t kMotorPins[6] = {3, 5, 6, 9, 10, 11};  // up, down, left, right, forward, backward
static const uint8_t kMotorBits[6] = {WROMA_MOTOR_UP,    WROMA_MOTOR_DOWN,    WROMA_MOTOR_LEFT,
                                      WROMA_MOTOR_RIGHT, WROMA_MOTOR_FORWARD, WROMA_MOTOR_BACKWARD};
static const uint8_t kMotorDuty = 200;           // 0..255; about 78% of the supply
static const uint32_t kInterByteTimeoutMs = 50;  // a frame is 8 bytes: < 1 ms at 115200 baud

static wroma_decoder decoder;
static uint8_t active_motors = 0;
static uint32_t pattern_start_ms = 0;
static uint16_t pattern_duration_ms = 0;

static void applyMotors(uint8_t motors) {
  for (uint8_t i = 0; i < 6; ++i) analogWrite(kMotorPins[i], (motors & kMotorBits[i]) ? kMotorDuty : 0);
  active_motors = motors;
}

void setup() {
  for (uint8_t i = 0; i < 6; ++i) {
    pinMode(kMotorPins[i], OUTPUT);
    digitalWrite(kMotorPins[i], LOW);
  }
  Serial.begin(115200);
  wroma_decoder_init(&decoder, kInterByteTimeoutMs);
}

void loop() {
  while (Serial.available() > 0) {
    wroma_haptic_frame frame;
    const uint8_t byte = (uint8_t)Serial.read();
    if (wroma_decoder_push(&decoder, byte, millis(), &frame) == WROMA_DECODE_FRAME) {
      applyMotors(frame.motors);
      pattern_start_ms = millis();
      pattern_duration_ms = frame.duration_ms;
    }
  }
  // Read the clock after the frames: a start time later than `now` would wrap the difference.
  // Unsigned subtraction stays right across the 49-day wrap of millis().
  const uint32_t now = millis();
  if (active_motors != 0 && (uint32_t)(now - pattern_start_ms) >= pattern_duration_ms) applyMotors(0);
}
