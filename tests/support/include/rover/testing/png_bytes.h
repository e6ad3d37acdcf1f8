// Hand-made PNG bytes for the readers' tests: a chunk's CRC (PNG 1.2, section 5.4: CRC-32 of
// the chunk's type and data), so that a test can change a header field and still hand libpng
// a well-formed chunk, whose field is then what it reads.
#ifndef ROVER_TESTS_SUPPORT_PNG_BYTES_H_
#define ROVER_TESTS_SUPPORT_PNG_BYTES_H_

#include <cstddef>
#include <cstdint>
#include <string>

namespace rover::testing {

// CRC-32 (polynomial 0xEDB88320, reflected) of `n` bytes at `data`.
inline uint32_t Crc32(const char* data, size_t n) {
  uint32_t crc = 0xFFFFFFFFu;
  for (size_t k = 0; k < n; ++k) {
    crc ^= static_cast<unsigned char>(data[k]);
    for (int bit = 0; bit < 8; ++bit) crc = (crc >> 1) ^ (0xEDB88320u & (0u - (crc & 1u)));
  }
  return ~crc;
}

// Rewrites the CRC of the chunk whose length field starts at byte `chunk` of `png`.
inline void FixChunkCrc(std::string& png, size_t chunk) {
  const auto byte = [&](size_t at) { return static_cast<uint32_t>(static_cast<unsigned char>(png[at])); };
  const uint32_t length = byte(chunk) << 24 | byte(chunk + 1) << 16 | byte(chunk + 2) << 8 |
                          byte(chunk + 3);
  const uint32_t crc = Crc32(png.data() + chunk + 4, 4 + length);
  for (int k = 0; k < 4; ++k) png[chunk + 8 + length + k] = static_cast<char>(crc >> (24 - 8 * k));
}

}  // namespace rover::testing

#endif  // ROVER_TESTS_SUPPORT_PNG_BYTES_H_
