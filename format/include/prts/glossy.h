// Glossy exit radiance at run time: a transfer matrix, a light and a BRDF give the radiance a vertex
// sends towards the eye. The one formula an engine ports (docs/METHOD.md, "Glossy transfer").
//
// A glossy vertex p stores a symmetric transfer matrix M_p in the world frame, the map from the
// light's SH vector l to the SH vector of the radiance that arrives at p, T_p = M_p l (the
// "transferred incident radiance" of Sloan, Kautz & Snyder 2002):
//   M_ij = integral over the sphere of Y_i(s) V'_p(s) Y_j(s) ds,
// with V' the visibility above p's horizon and, below it, the open share of the hemisphere (the
// bake's pipeline/transfer/matrix.h derives that choice). A bake with bounces adds the light its
// diffuse neighbours reflect onto p, which makes a full matrix per colour channel (MatrixForm;
// pipeline/transfer/bounce.h derives it); the formulas below take either form. The exit radiance towards the
// unit view direction v (from the surface to the eye) is
//   L_p(v) = integral T_p(s) K_v(s) ds = sum_i T_p,i k_i(n, v),
// where K_v(s) = f(v, s) max(0, n.s) is the BRDF's kernel and k its SH coefficients in the world
// frame. For a band-limited light this is exact at an open vertex (M = I) and at a closed one,
// whatever the kernel's own bands.
//
// The kernel is F0 * scale + bias per colour channel (Schlick's Fresnel is linear in F0), and
// - Lambert: scale = the clamped cosine over pi, zonal about n, bias = 0;
// - normalised Phong, K(s) = (N + 1) / (2 pi) max(0, r.s)^N about the mirror direction r of v (the
//   reflection-space lobe: it integrates to 1 over the sphere, so a white lobe returns the light it
//   receives; it is not clipped at the horizon, which matters within about 1/sqrt(N) of grazing);
// - GGX (glTF's metallic-roughness specular: Trowbridge-Reitz D with alpha = roughness^2, the
//   height-correlated Smith visibility, Schlick's Fresnel), tabulated over view elevation and
//   roughness in the local frame (Kautz, Sloan & Snyder 2002) and turned into the world frame about
//   n and the view's tangent direction (an isotropic BRDF needs no other frame, so no tangent field
//   and no singularity beyond v = n, where every azimuth gives the same kernel).
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "prts/format.h"

namespace prt {

enum class BrdfModel { kLambert, kPhong, kGgx };

struct Brdf {
  BrdfModel model = BrdfModel::kLambert;
  float exponent = 1;   // Phong's N >= 0
  float roughness = 1;  // GGX's perceptual roughness in [0, 1]
};

// The model a file's GLOS names.
constexpr BrdfModel ModelOf(FileBrdf brdf) {
  return brdf == FileBrdf::kPhong ? BrdfModel::kPhong : BrdfModel::kGgx;
}

// Where M_ij (i <= j) lives in a packed matrix of `k` rows.
constexpr size_t PackedIndex(size_t i, size_t j, size_t k) { return i * k - i * (i + 1) / 2 + j; }

// Lambda_l for l = 0..lmax of the normalised Phong lobe of exponent N (N = 1: the clamped cosine
// over pi): the factors by which convolving with the lobe scales band l (Funk-Hecke), so that
// integral L(s) K(a.s) ds = sum_lm Lambda_l L_lm Y_lm(a). Requires N >= 0.
std::vector<double> PhongZonal(double exponent, int lmax);

// The GGX kernel's local-frame SH coefficients: for normal z and view (sin t, 0, cos t), the
// coefficients with m >= 0 (those with m < 0 vanish by the kernel's mirror symmetry in y) of the
// kernel's F0-scale and bias, over a grid of roughness and view elevation, interpolated linearly.
class GgxTable {
 public:
  static constexpr int kRoughnessSteps = 33, kElevationSteps = 65;
  // Builds the table by stratified importance sampling of the half vector. Requires
  // 0 <= lmax <= kMaxLmax.
  explicit GgxTable(int lmax);
  int lmax() const { return lmax_; }
  // Local coefficients, full (lmax+1)^2 vectors with zeros for m < 0, at `roughness` in [0, 1] and
  // cos(t) = `cos_view` (clamped to [0, 1]).
  void Lookup(float roughness, float cos_view, float* scale, float* bias) const;
  // One of the table's cells, integrated: the local coefficients, full vectors as Lookup's, at
  // `roughness` in [0, 1] and the view elevation t = (pi / 2) elevation / (kElevationSteps - 1), for
  // 0 <= elevation < kElevationSteps.
  static void Integrate(int lmax, float roughness, int elevation, float* scale, float* bias);

 private:
  int lmax_;
  size_t zonal_count_;       // coefficients with m >= 0
  std::vector<float> data_;  // [roughness][elevation][scale m>=0..., bias m>=0...]
};

// The kernel's world-frame coefficients `scale` and `bias` ((lmax+1)^2 each) of `brdf` at unit
// normal n and unit view v. `ggx` is needed for kGgx only and must have the same lmax. A view below
// the horizon (n.v < 0, as interpolated normals give) is taken as grazing.
void BrdfKernel(const Brdf& brdf, const GgxTable* ggx, int lmax, const float normal[3], const float view[3],
                float* scale, float* bias);

// T = M l for a packed symmetric matrix of lmax and one channel of light.
void ApplyPackedMatrix(const float* matrix, const float* light, int lmax, float* out);

// T = M l for the matrix of `form` and channel `channel` of the light (0, 1 or 2; a per-channel
// matrix of one channel, a grey bake's, serves all three).
void ApplyMatrix(const MatrixForm& form, const float* matrix, int channel, const float* light, float* out);

// The exit radiance of one channel from its transferred radiance T: sum_i T_i (f0 * scale_i + bias_i).
float TransferredExit(const float* transferred, int lmax, const float* scale, const float* bias, float f0);

// TransferredExit of T = M l for channel `channel`. This is the loader's glossy formula: BrdfKernel
// once per vertex and view, then this per channel.
float GlossyExit(const MatrixForm& form, const float* matrix, int channel, const float* light,
                 const float* scale, const float* bias, float f0);

// Matrices compressed by clustered PCA (the bake's pipeline/compress/cpca.h) as a runtime holds
// them: per cluster a mean and `basis` basis matrices of `form`, per vertex its cluster and `basis`
// weights, M_p = mean_c + sum_k w_pk basis_ck.
struct CpcaMatrices {
  MatrixForm form;
  int basis = 0;
  std::span<const float> means, bases,
      weights;                        // clusters x floats, clusters x basis x floats, vertices x basis
  std::span<const uint32_t> cluster;  // per vertex, below the cluster count
};

// The table of a file's GLOS chunk with META's lmax and channels and per-vertex clusters and weights,
// as CpcaMatrices.
CpcaMatrices CpcaOf(const GlossyTable& table, const Metadata& meta, std::span<const uint32_t> cluster,
                    std::span<const float> weights);

// Vertex `vertex`'s matrix M_p = mean_c + sum_k w_pk basis_ck into out[cpca.form.floats()].
void CpcaMatrix(const CpcaMatrices& cpca, size_t vertex, float* out);

// The per-light work (Sloan et al. 2003): for every cluster, the transferred radiance of the mean
// and of each basis matrix under channel `channel` of the light, into out ((basis + 1) x (lmax+1)^2
// floats per cluster; resized).
void CpcaClusterLight(const CpcaMatrices& cpca, const float* light, int channel, std::vector<float>& out);

// The per-vertex work: T_p = (mean_c l) + sum_k w_pk (basis_ck l) from CpcaClusterLight's result,
// into out[(lmax+1)^2]; equal to ApplyMatrix of the reconstructed M_p, by linearity.
void CpcaTransferred(const CpcaMatrices& cpca, const std::vector<float>& cluster_light, size_t vertex,
                     float* out);

}  // namespace prt
