#include "pipeline/core/utf8.h"

#include <cstdint>

namespace prt {
namespace {

// The length of the valid UTF-8 sequence at the start of `s` (RFC 3629: no overlong forms, no
// surrogates, nothing past U+10FFFF), or 0.
size_t ValidSequence(std::string_view s) {
  uint32_t code;
  const auto byte = [&](size_t i) { return uint8_t(s[i]); };
  const uint8_t lead = byte(0);
  if (lead < 0x80) return 1;
  size_t n;
  uint32_t lowest;
  if (lead >= 0xc2 && lead <= 0xdf) {
    n = 2, code = lead & 0x1fu, lowest = 0x80;
  } else if (lead >= 0xe0 && lead <= 0xef) {
    n = 3, code = lead & 0x0fu, lowest = 0x800;
  } else if (lead >= 0xf0 && lead <= 0xf4) {
    n = 4, code = lead & 0x07u, lowest = 0x10000;
  } else {
    return 0;
  }
  if (s.size() < n) return 0;
  for (size_t i = 1; i < n; ++i) {
    if ((byte(i) & 0xc0) != 0x80) return 0;
    code = (code << 6) | (byte(i) & 0x3fu);
  }
  if (code < lowest || code > 0x10ffff || (code >= 0xd800 && code <= 0xdfff)) return 0;
  return n;
}

constexpr uint32_t kEscapeBase = 0x10ff00;

void AppendEscaped(std::string& out, uint8_t b) {
  const uint32_t c = kEscapeBase + b;
  out += char(0xf0 | (c >> 18));
  out += char(0x80 | ((c >> 12) & 0x3f));
  out += char(0x80 | ((c >> 6) & 0x3f));
  out += char(0x80 | (c & 0x3f));
}

}  // namespace

std::string EscapeInvalidUtf8(std::string_view bytes) {
  std::string out;
  out.reserve(bytes.size());
  while (!bytes.empty()) {
    if (const size_t n = ValidSequence(bytes); n > 0) {
      out.append(bytes.substr(0, n));
      bytes.remove_prefix(n);
    } else {
      AppendEscaped(out, uint8_t(bytes[0]));
      bytes.remove_prefix(1);
    }
  }
  return out;
}

}  // namespace prt
