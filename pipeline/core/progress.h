// How stages report progress: the CLI supplies the callback; stages call it from any thread with
// the work done so far out of the total, so it must be thread-safe and cheap.
#pragma once

#include <cstddef>
#include <functional>
#include <string_view>

namespace prt {
using ProgressFn = std::function<void(std::string_view stage, size_t done, size_t total)>;
}
