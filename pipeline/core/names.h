// Parsing a value by its name in the one table of names a concept has (estimators, transfer modes,
// queue orders, vertex values): the same lookup and the same message for every such table.
#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <string_view>

#include "prts/status.h"

namespace prt {

// The index of `name` in `names`; otherwise an error naming the quantity, the value and the choices,
// e.g. "estimator 'x': expected one of relative, absolute, curvature, sampled".
inline Result<uint32_t> ParseName(std::span<const char* const> names, std::string_view quantity,
                                  std::string_view name) {
  std::string choices;
  for (uint32_t i = 0; i < names.size(); ++i) {
    if (name == names[i]) return i;
    choices += (i ? ", " : "") + std::string(names[i]);
  }
  return InvalidInput(std::string(quantity) + " '" + std::string(name) + "': expected one of " + choices);
}

}  // namespace prt
