// Names are bytes: a path or a light's source may be any byte string, but JSON text must be UTF-8.
#pragma once

#include <string>
#include <string_view>

namespace prt {

// `bytes` as valid UTF-8: valid UTF-8 passes unchanged, and each byte of an invalid sequence
// becomes the code point U+10FF00 + byte (U+10FF80 to U+10FFFF, the end of the last private-use
// plane; Python's surrogateescape does the same at U+DC00, which UTF-8 cannot hold). Escaping
// escaped text changes nothing, and the original bytes come back by mapping those 128 code points
// back to bytes (a name that held them as characters already is the one ambiguity).
std::string EscapeInvalidUtf8(std::string_view bytes);

}  // namespace prt
