// The order a ray stage groups its points into packets: neighbours in space together, so that
// one direction for a packet's points is a bundle of nearly parallel rays from nearby origins,
// which Embree traverses faster than the same rays one at a time.
#pragma once

#include <cstdint>
#include <span>
#include <vector>

namespace prt {

// The points [0, count) of `positions` (3 floats each) in an order that keeps neighbours in space
// together: by the Morton code of their position on a 1024^3 grid over their bounds, ties by
// index. Packets of consecutive points in this order are coherent whatever order a batch arrives in.
std::vector<uint32_t> SpatialOrder(std::span<const float> positions);

// 0, 1, ..., count - 1: the order of a distributed stage, whose blocks are index ranges of its
// results.
std::vector<uint32_t> IdentityOrder(size_t count);

}  // namespace prt
