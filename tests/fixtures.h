// What the tests share: scenes loaded and baked, and files written, as Results, so that a fixture
// that fails says why (ASSERT_TRUE(x.ok()) << x.status().message()) instead of dereferencing an
// error.
#pragma once

#include <string>
#include <utility>
#include <vector>

#include "io/mesh_io.h"
#include "pipeline/bake.h"
#include "pipeline/describe.h"

namespace prt::testing {

// The scene `source` names (a file or builtin:NAME) baked under `options`.
inline Result<BakeResult> LoadAndBake(const std::string& source, const BakeOptions& options) {
  PRT_ASSIGN_OR_RETURN(Scene scene, LoadScene(source));
  return RunBake(std::move(scene), options);
}

}  // namespace prt::testing
