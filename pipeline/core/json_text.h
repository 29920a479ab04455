// JSON text of values that may hold byte strings which are not UTF-8 (paths, names read from a
// file): nlohmann's dump() throws on those, so every tool prints through here.
#pragma once

#include <string>

#include "pipeline/core/utf8.h"

namespace prt {

// `j` with every string and object key passed through EscapeInvalidUtf8.
template <class Json>
Json WithValidUtf8(const Json& j) {
  if (j.is_string()) return EscapeInvalidUtf8(j.template get_ref<const typename Json::string_t&>());
  if (j.is_array()) {
    Json out = Json::array();
    for (const Json& e : j) out.push_back(WithValidUtf8(e));
    return out;
  }
  if (j.is_object()) {
    Json out = Json::object();
    for (auto it = j.begin(); it != j.end(); ++it)
      out[EscapeInvalidUtf8(it.key())] = WithValidUtf8(it.value());
    return out;
  }
  return j;
}

// j.dump(indent), with names that are not UTF-8 escaped losslessly (EscapeInvalidUtf8) instead of
// ending the program.
template <class Json>
std::string DumpJson(const Json& j, int indent = -1) {
  return WithValidUtf8(j).dump(indent);
}

}  // namespace prt
