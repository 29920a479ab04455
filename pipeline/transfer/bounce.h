// Interreflected transfer: bounce passes over the final mesh.
//
// Pass k adds, at every vertex p, the light that reaches it after k diffuse reflections:
//   t^k_p = (rho_p / pi) * integral over blocked w of max(0, n_p.w) t^(k-1)(q(w)) dw,
// where q(w) is the nearest surface point along w and t^(k-1)(q) is the previous pass's transfer
// interpolated across q's triangle at the hit's barycentrics (t^0 is the shadowed transfer). The
// total is the sum of the passes, t^0 + ... + t^N, and stays linear in the light: L_p = l . t_p.
// Over the same shared direction set as the direct transfer, with the same contact-robust ray
// origins (transfer.h), so a direction the direct pass found blocked is the one that gathers here.
//  - Colour: channel c of t^(k-1) is scaled by rho_p's channel c, so coloured walls bleed into
//    their neighbours; a grey scene keeps one channel.
//  - Back faces: a ray that reaches the back of a surface (its interpolated normal faces away
//    from the ray's origin) gathers nothing. The transfer was computed for the front side, which
//    is all a one-sided diffuse surface reflects; an open surface seen from behind, or the outside
//    of a closed one, blocks the light and adds none.
//  - Misses: light from the environment is the direct transfer's; a miss adds nothing here.
//  - Memory: each pass keeps the previous pass and the next (two more transfer-sized arrays);
//    hits are traced again per pass rather than stored, so memory does not grow with rays.
#pragma once

#include <span>
#include <string>
#include <vector>

#include "pipeline/core/scene.h"
#include "pipeline/transfer/transfer.h"

namespace prt {

// The bounce passes a bake accepts.
inline constexpr int kMaxBounces = int(kMaxBounceCount);  // what a file records (FORMAT.md, BNCE)

struct BounceStats {
  std::vector<size_t> rays;        // per pass
  std::vector<double> seconds;     // per pass
  std::vector<double> mean_added;  // per pass: the mean over vertices of channel 0's t_0 added
};

// The gather's step for one ray, shared by BouncePass, PointGather and the total transfer: adds to
// sum[stride] the source's transfer `through` at `hit` (interpolated at its barycentrics), weighted
// by `cosine` (n_p . w at the gathering point), unless the ray missed or reached the back of a
// surface. With `reflectance`, each corner's channels are also scaled by its albedo: `through`
// then leaves the albedo out (a textured scene's), and the light it reflects is the albedo's share.
// Returns whether it added anything (the ray met a front face).
bool GatherHit(const GatherSource& source, const Hit& hit, const float dir[3], float cosine, double* sum,
               bool reflectance);

// The gather's end: out = (rho / pi) (4 pi / N) sum, channel c scaled by albedo[c] (1 where the
// context leaves the receiver's albedo out).
void ScaleGathered(const TransferContext& ctx, const float albedo[3], const double* sum, float* out);

// One pass into next[stride per vertex]: the light gathered at `scene`'s vertices from `prev`
// (t^(k-1), per vertex) over one more reflection, t^k, tracing against `final_rays` (a RayScene
// over exactly `scene`'s triangles) from the vertices' `sectors` (VertexSectors), through the
// packet driver. Returns the rays cast. The same for any thread count.
size_t BouncePass(const TransferContext& ctx, const RayScene& final_rays, const Scene& scene,
                  const PointSectors& sectors, const Transfer& prev, std::vector<float>& next,
                  const StageCall& call = {.label = "bounce"});

// BouncePass at one point (position, unit normal, albedo; `sectors` as for RayOrigin) with single
// rays: out[stride] is the light gathered from `source.through` over one reflection, tracing
// against `source.rays` (ctx.rays is not used). `sum` is caller-owned scratch of stride doubles.
// Returns the rays cast. At a vertex of the source's scene, with its VertexSectors, it gives
// BouncePass's bits (tested).
size_t PointGather(const TransferContext& ctx, const GatherSource& source, const float position[3],
                   const float normal[3], const float albedo[3], float* out, std::span<double> sum,
                   SectorView sectors = {});

// Adds `bounces` passes to `transfer`, the shadowed transfer of `scene`'s vertices traced with
// `ctx`, which must hold no bounces yet (each pass gathers from the previous pass alone, which is
// not kept afterwards); fails otherwise. `through`, when given, receives the total before the last
// pass, T^(N-1) (the direct transfer for N <= 1): a GatherSource for points off the vertices.
// Each pass runs as `call` says, labelled "bounce K".
Result<BounceStats> AddBounces(const TransferContext& ctx, const RayScene& final_rays, const Scene& scene,
                               int bounces, Transfer& transfer, const StageCall& call = {},
                               Transfer* through = nullptr);

}  // namespace prt
