/* W-ROMA haptic frame decoder (receiver side, phone -> Bluno Nano), plain C99 so that the same
 * file compiles in the Arduino sketch (avr-gcc) and on the host (the tests check it against
 * the C++ encoder in examples/wearable/device). Byte layout: docs/haptic_protocol.md.
 *
 *   byte 0  start      0xA5
 *   byte 1  version    0x01
 *   byte 2  flags      bit 0: session start (accept any sequence number); bits 1-7 zero
 *   byte 3  motors     bit 0 up, 1 down, 2 left, 3 right, 4 forward, 5 backward; bits 6-7 zero
 *   byte 4  duration   milliseconds, low byte   (0 = all motors off now)
 *   byte 5  duration   milliseconds, high byte
 *   byte 6  sequence   0..255, wraps; a frame is fresh when (seq - last) mod 256 is in 1..127
 *   byte 7  crc        CRC-8 (polynomial 0x07, initial value 0x00, no reflection, no final
 *                      xor) over bytes 1..6
 */
#ifndef WROMA_HAPTIC_DECODER_H
#define WROMA_HAPTIC_DECODER_H

#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

#define WROMA_HAPTIC_START_BYTE 0xA5u
#define WROMA_HAPTIC_VERSION 0x01u
#define WROMA_HAPTIC_FRAME_SIZE 8u

#define WROMA_HAPTIC_FLAG_SESSION_START 0x01u

#define WROMA_MOTOR_UP 0x01u
#define WROMA_MOTOR_DOWN 0x02u
#define WROMA_MOTOR_LEFT 0x04u
#define WROMA_MOTOR_RIGHT 0x08u
#define WROMA_MOTOR_FORWARD 0x10u
#define WROMA_MOTOR_BACKWARD 0x20u
#define WROMA_MOTOR_ALL 0x3Fu

/* What one call of wroma_decoder_push() produced. */
typedef enum {
  WROMA_DECODE_NEED_MORE = 0,   /* byte consumed, no complete frame yet */
  WROMA_DECODE_FRAME = 1,       /* a valid, fresh frame is in *out: act on it */
  WROMA_DECODE_GARBAGE = 2,     /* byte outside a frame (not a start byte): dropped */
  WROMA_DECODE_BAD_CRC = 3,     /* frame rejected: checksum mismatch */
  WROMA_DECODE_BAD_VERSION = 4, /* frame rejected: unknown protocol version */
  WROMA_DECODE_BAD_FIELD = 5,   /* frame rejected: reserved bits set, or opposite motors */
  WROMA_DECODE_STALE = 6,       /* frame rejected: sequence number not newer (or repeated) */
  WROMA_DECODE_TRUNCATED = 7    /* partial frame dropped: inter-byte gap exceeded the timeout */
} wroma_decode_result;

typedef struct {
  uint8_t flags;
  uint8_t motors;
  uint16_t duration_ms;
  uint8_t sequence;
} wroma_haptic_frame;

typedef struct {
  uint8_t buf[WROMA_HAPTIC_FRAME_SIZE];
  uint8_t len;
  uint8_t have_last_sequence;
  uint8_t last_sequence;
  uint8_t has_last_byte_time;
  uint32_t last_byte_ms;
  uint32_t inter_byte_timeout_ms; /* 0: no timeout */
  /* counters, for diagnostics */
  uint16_t frames_ok;
  uint16_t frames_rejected;
  uint16_t bytes_dropped;
} wroma_decoder;

/* CRC-8, polynomial x^8 + x^2 + x + 1 (0x07), initial value 0, MSB first. */
uint8_t wroma_crc8(const uint8_t* data, uint8_t len);

void wroma_decoder_init(wroma_decoder* dec, uint32_t inter_byte_timeout_ms);

/* Feeds one received byte at time now_ms (any monotonic millisecond clock; wrap-around is
 * handled by unsigned subtraction). On WROMA_DECODE_FRAME, *out holds the frame. A rejected
 * frame is never reported as a frame; the decoder resynchronises on the next start byte,
 * including one found inside the rejected bytes. */
wroma_decode_result wroma_decoder_push(wroma_decoder* dec, uint8_t byte, uint32_t now_ms, wroma_haptic_frame* out);

/* 1 when `seq` is newer than `last` modulo 256 (difference 1..127), else 0. */
uint8_t wroma_sequence_is_newer(uint8_t seq, uint8_t last);

#ifdef __cplusplus
}
#endif

#endif /* WROMA_HAPTIC_DECODER_H */
