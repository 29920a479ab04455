// glTF 2.0 validated before any library indexes with it: Draco's reader (and the tinygltf inside
// it) trusts the file's indices, offsets and node links, and crashes when they lie.
#pragma once

#include <string>

#include "prts/status.h"

namespace prt {

// Fails, naming what and where, unless the .gltf or .glb file at `path` is consistent: buffers as
// long as they claim (external ones regular files, no network uris), buffer views inside their
// buffers, accessors inside their views with a valid type, primitives naming existing accessors with
// equal counts and indices below their vertex count, nodes forming a forest no deeper than 256,
// scenes naming existing nodes. Sparse accessors are unsupported.
Status CheckGltf(const std::string& path);

}  // namespace prt
