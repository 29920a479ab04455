// Least-squares vertex values (Kavan, Bargteil and Sloan, "Least Squares Vertex Baking", EGSR 2011),
// after refinement and before compression.
//
// A runtime shows t~(x) = sum_i x_i phi_i(x), the vertex values x_i blended by the hat functions
// phi_i (barycentric weights). Point values, x_i = t(v_i), make t~ exact at the vertices only; the
// values that make the picture closest to the truth over the whole surface minimise
//
//   E(x) = integral_S |t~(x) - t(x)|^2 dA + lambda * sum_edges W_e (x_a - x_b)^2.
//
// The integral is a quadrature over samples s with area weights w_s: per triangle of area A, its
// three edge midpoints and n >= 1 interior points (n grows with A), each weighted A / (3 + n). With
// the midpoints alone this is the midpoint rule, exact for quadratics, so every triangle's local
// matrix is its mass matrix and the system is well posed without the regulariser; the interior
// points see what changes inside a triangle (a shadow edge crossing it). The small regulariser
// (lambda W_e, W_e the edge's own quadrature weight) keeps sliver triangles from pulling vertices
// apart. Setting the gradient to zero gives
//
//   (M + lambda L) x = b,   M_ij = sum_s w_s phi_i(s) phi_j(s),   b_i = sum_s w_s phi_i(s) t(s),
//
// one sparse symmetric positive-definite matrix with the mesh's vertex adjacency, the same for
// every coefficient and channel: each of the (lmax+1)^2 x channels columns is solved by conjugate
// gradient with a diagonal preconditioner, started from the point values. Hard-edge copies are
// separate vertices, so separate unknowns, tied only to their own faces' samples.
//
// Samples are traced like vertices (contact-robust origins: an edge midpoint starts its rays in
// the faces on either side of the edge, transfer.h). A midpoint that refinement already traced
// (the sampled estimator's cache) is reused. Memory: the right-hand sides (8 bytes per unknown and
// column), the matrix (12 bytes per nonzero), the edge list (16 bytes per half-edge), and samples
// traced in chunks, never all at once.
//
// Samples where interpolation fails. Tracing every sample can cost more rays than the rest of the
// bake. With a ray share, the samples of the triangles where the point values change most along an
// edge (a shadow's border, a contact) are traced, as many as the share pays for, in that order; any
// other sample takes the value t~ of the point values themselves. The unknowns are then the
// vertices a traced (or reused) sample reaches; every other vertex holds its point value (all its
// samples are the point values' own interpolation, so only its moved neighbours could pull it).
// So the fit moves vertices only where the picture between them was wrong, costs a chosen share of
// the bake's rays, and its system spans only the vertices it moves.

#pragma once

#include <cstdint>
#include <functional>
#include <string_view>
#include <vector>

#include "pipeline/transfer/transfer.h"

namespace prt {

// How vertex values are chosen: the traced value at the vertex (its limit from its own faces) or
// the least-squares fit over the surface.
enum class VertexValues : uint32_t { kPoint = 0, kLeastSquares = 1 };
inline constexpr const char* kVertexValuesNames[] = {"point", "least-squares"};
// The choice called `name` (a kVertexValuesNames spelling); fails naming the choices.
Result<VertexValues> ParseVertexValues(std::string_view name);
const char* VertexValuesName(VertexValues values);

struct LeastSquaresOptions {
  // Interior samples per triangle of the mean area; a triangle of area A gets
  // max(1, round(density * A / mean area)), at most 64.
  double density = 1;
  // A coarse mesh's triangles are few and large, and a handful of samples each misjudges them
  // (measured: 240 triangles at density 1 fit worse than point values): the density rises to give
  // at least this many interior samples in all, which costs little on a mesh that small.
  size_t min_interior_samples = 1 << 14;
  // The fit casts about this share of the rays the bake cast before it, counting --rays per
  // traced sample (0: it traces every sample). Samples are traced where interpolating the point values fails
  // most, on the triangles whose edges join the most different values; the others take that interpolation,
  // which holds their vertices near their point values (see "Samples where interpolation fails" above).
  double ray_share = 0;
  double smoothness = 1e-3;  // lambda, relative to the quadrature's own weights
  double tolerance = 1e-6;   // conjugate gradient: |residual| / |b| per column
  int max_iterations = 1000;
};

struct LeastSquaresStats {
  size_t samples = 0;               // edge midpoints and interior points in the quadrature
  size_t reused_samples = 0;        // midpoints refinement had traced
  size_t interpolated_samples = 0;  // samples given the point values' interpolation (ray_share)
  size_t rays_cast = 0;             // for the samples traced here
  size_t iterations = 0;            // the most any column took
  double residual = 0;              // the largest final relative residual of any column
  double seconds_tracing = 0, seconds_solving = 0;
};

// The transfer refinement already traced at the midpoint of vertices a and b (for the same
// attributes MidpointAttributes gives), or null.
using MidpointSamples = std::function<const float*(uint32_t a, uint32_t b)>;

// Fails, naming the quantity, when an option is out of range.
Status CheckLeastSquaresOptions(const LeastSquaresOptions& options);

// The fit's linear system before the solve: the sparse symmetric matrix M + lambda L with one row
// per unknown, vertex[r] being row r's vertex (CSR: row r's columns, ascending, are
// column[row_start[r] .. row_start[r + 1]) and their values), and the right-hand sides b, `stride`
// columns per row. Every vertex is an unknown when every sample is traced; under a ray share only
// those a traced sample reaches are, the others holding their point values (their terms are on the
// right). An unknown no triangle of positive area reaches has the row of the identity and its point
// value on the right, so that it keeps it.
struct FitSystem {
  std::vector<uint32_t> vertex;
  std::vector<int> row_start, column;
  std::vector<double> value;
  std::vector<double> rhs;
  size_t stride = 0;
  size_t vertices() const { return vertex.size(); }
};

// The quadrature's samples traced (or reused, or interpolated) and summed into the system for
// `scene`, whose vertices hold the point values `transfer`; `prior_rays` is what the bake cast
// before the fit (the base of options.ray_share). Once it has copied the midpoints `reuse` gives
// for the mesh's edges, and before it allocates its system, it calls `release_reuse` (if any), so
// that their owner can free them. Fills the sample and ray counts and the tracing time of `stats`.
FitSystem AssembleFit(const TransferContext& ctx, const Scene& scene, const Transfer& transfer,
                      const LeastSquaresOptions& options, const MidpointSamples& reuse, const StageCall& call,
                      LeastSquaresStats& stats, size_t prior_rays = 0,
                      const std::function<void()>& release_reuse = {});

// Solves `system` column by column (conjugate gradient with a diagonal preconditioner, started from
// `transfer`'s values) into `transfer`. Fills the iterations, residual and solving time of `stats`.
void SolveFit(const FitSystem& system, Transfer& transfer, const LeastSquaresOptions& options,
              LeastSquaresStats& stats);

// Replaces every vertex value of `transfer` (which holds the point values) by the least-squares
// fit above over `scene`, tracing the samples with `ctx` as `call` says and reusing `reuse`'s.
// Deterministic: the same values for any thread or process count.
LeastSquaresStats FitVertexValues(const TransferContext& ctx, const Scene& scene, Transfer& transfer,
                                  const LeastSquaresOptions& options, const MidpointSamples& reuse = {},
                                  const StageCall& call = {}, size_t prior_rays = 0,
                                  const std::function<void()>& release_reuse = {});

}  // namespace prt
