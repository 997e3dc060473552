/* W-ROMA haptic frame decoder: see wroma_haptic_decoder.h and docs/haptic_protocol.md. */
#include "wroma_haptic_decoder.h"

#include <string.h>

uint8_t wroma_crc8(const uint8_t* data, uint8_t len) {
  uint8_t crc = 0x00u;
  uint8_t i;
  uint8_t bit;
  for (i = 0; i < len; ++i) {
    crc ^= data[i];
    for (bit = 0; bit < 8u; ++bit) {
      crc = (uint8_t)((crc & 0x80u) ? (uint8_t)((crc << 1) ^ 0x07u) : (uint8_t)(crc << 1));
    }
  }
  return crc;
}

void wroma_decoder_init(wroma_decoder* dec, uint32_t inter_byte_timeout_ms) {
  memset(dec, 0, sizeof(*dec));
  dec->inter_byte_timeout_ms = inter_byte_timeout_ms;
}

uint8_t wroma_sequence_is_newer(uint8_t seq, uint8_t last) {
  const uint8_t diff = (uint8_t)(seq - last);
  return (uint8_t)(diff >= 1u && diff <= 127u);
}

/* Drops buf[0] and everything up to the next start byte; keeps the rest (a frame may begin
 * inside bytes that belonged to a rejected one). */
static void resync(wroma_decoder* dec) {
  uint8_t i;
  for (i = 1; i < dec->len; ++i) {
    if (dec->buf[i] == WROMA_HAPTIC_START_BYTE) break;
  }
  dec->bytes_dropped = (uint16_t)(dec->bytes_dropped + i);
  memmove(dec->buf, dec->buf + i, (size_t)(dec->len - i));
  dec->len = (uint8_t)(dec->len - i);
}

static wroma_decode_result check_frame(wroma_decoder* dec, wroma_haptic_frame* out) {
  const uint8_t* b = dec->buf;
  uint8_t motors;
  if (wroma_crc8(b + 1, (uint8_t)(WROMA_HAPTIC_FRAME_SIZE - 2u)) != b[WROMA_HAPTIC_FRAME_SIZE - 1u]) {
    return WROMA_DECODE_BAD_CRC;
  }
  if (b[1] != WROMA_HAPTIC_VERSION) return WROMA_DECODE_BAD_VERSION;
  motors = b[3];
  if ((b[2] & (uint8_t)~WROMA_HAPTIC_FLAG_SESSION_START) != 0u || (motors & (uint8_t)~WROMA_MOTOR_ALL) != 0u) {
    return WROMA_DECODE_BAD_FIELD;
  }
  /* Opposite motors at once mean nothing to the user: a corrupted or buggy sender. */
  if ((motors & (WROMA_MOTOR_UP | WROMA_MOTOR_DOWN)) == (WROMA_MOTOR_UP | WROMA_MOTOR_DOWN) ||
      (motors & (WROMA_MOTOR_LEFT | WROMA_MOTOR_RIGHT)) == (WROMA_MOTOR_LEFT | WROMA_MOTOR_RIGHT) ||
      (motors & (WROMA_MOTOR_FORWARD | WROMA_MOTOR_BACKWARD)) == (WROMA_MOTOR_FORWARD | WROMA_MOTOR_BACKWARD)) {
    return WROMA_DECODE_BAD_FIELD;
  }
  /* A session-start frame opens a new sequence window (the phone restarted); only an exact
   * repeat of the last accepted number is refused. Any other frame must be newer. */
  if (dec->have_last_sequence) {
    if (b[2] & WROMA_HAPTIC_FLAG_SESSION_START) {
      if (b[6] == dec->last_sequence) return WROMA_DECODE_STALE;
    } else if (!wroma_sequence_is_newer(b[6], dec->last_sequence)) {
      return WROMA_DECODE_STALE;
    }
  }
  out->flags = b[2];
  out->motors = motors;
  out->duration_ms = (uint16_t)(b[4] | ((uint16_t)b[5] << 8));
  out->sequence = b[6];
  dec->have_last_sequence = 1u;
  dec->last_sequence = b[6];
  return WROMA_DECODE_FRAME;
}

wroma_decode_result wroma_decoder_push(wroma_decoder* dec, uint8_t byte, uint32_t now_ms, wroma_haptic_frame* out) {
  wroma_decode_result result = WROMA_DECODE_NEED_MORE;
  if (dec->len > 0u && dec->has_last_byte_time && dec->inter_byte_timeout_ms > 0u &&
      (uint32_t)(now_ms - dec->last_byte_ms) > dec->inter_byte_timeout_ms) {
    dec->bytes_dropped = (uint16_t)(dec->bytes_dropped + dec->len);
    dec->frames_rejected++;
    dec->len = 0u;
    result = WROMA_DECODE_TRUNCATED;
  }
  dec->last_byte_ms = now_ms;
  dec->has_last_byte_time = 1u;
  if (dec->len == 0u && byte != WROMA_HAPTIC_START_BYTE) {
    dec->bytes_dropped++;
    return result == WROMA_DECODE_TRUNCATED ? result : WROMA_DECODE_GARBAGE;
  }
  dec->buf[dec->len++] = byte;
  if (dec->len < WROMA_HAPTIC_FRAME_SIZE) return result;
  result = check_frame(dec, out);
  if (result == WROMA_DECODE_FRAME) {
    dec->frames_ok++;
    dec->len = 0u;
  } else if (result == WROMA_DECODE_BAD_CRC) {
    /* The boundary itself is in doubt: a frame may begin inside these bytes. */
    dec->frames_rejected++;
    resync(dec);
  } else {
    /* Intact but unacceptable (version, fields, sequence): drop the whole frame. */
    dec->frames_rejected++;
    dec->bytes_dropped = (uint16_t)(dec->bytes_dropped + dec->len);
    dec->len = 0u;
  }
  return result;
}
