#include "prts/sh_convention.h"

#include <cmath>
#include <numbers>

namespace prt {
namespace {

constexpr double kPi = std::numbers::pi;

// Per coefficient k = l(l+1)+m of lmax 2: the Condon-Shortley phase (-1)^m, the magnitude of the
// basis constant, and the clamped cosine's band factor A_l.
constexpr int kPhase[9] = {1, -1, 1, -1, 1, -1, 1, -1, 1};
const double kRootPi = std::sqrt(kPi);
const double kBasis[9] = {0.5 / kRootPi,
                          std::sqrt(3.0) / (2 * kRootPi),
                          std::sqrt(3.0) / (2 * kRootPi),
                          std::sqrt(3.0) / (2 * kRootPi),
                          std::sqrt(15.0) / (2 * kRootPi),
                          std::sqrt(15.0) / (2 * kRootPi),
                          std::sqrt(5.0) / (4 * kRootPi),
                          std::sqrt(15.0) / (2 * kRootPi),
                          std::sqrt(15.0) / (4 * kRootPi)};
constexpr double kBand[9] = {kPi,     2 * kPi / 3, 2 * kPi / 3, 2 * kPi / 3, kPi / 4,
                             kPi / 4, kPi / 4,     kPi / 4,     kPi / 4};

// The sign each phase-free function takes when its argument's `mirror` axis is negated: x appears
// in Y_1,1 (x), Y_2,-2 (xy), Y_2,1 (xz); z in Y_1,0 (z), Y_2,-1 (yz), Y_2,1 (xz).
int MirrorSign(MirrorAxis mirror, int k) {
  if (mirror == MirrorAxis::kX) return k == 3 || k == 4 || k == 7 ? -1 : 1;
  return k == 2 || k == 5 || k == 7 ? -1 : 1;
}

// E / pi in premultiplied, phase-free form: the factor A_l |c_k| (-1)^m / pi on l_k.
double IrradianceScale(int k) { return kBand[k] * kBasis[k] * kPhase[k] / kPi; }

}  // namespace

void LightToThreeJs(const float ours[9], float three[9]) {
  for (int k = 0; k < 9; ++k) three[k] = kPhase[k] < 0 ? -ours[k] : ours[k];
}

void LightFromThreeJs(const float three[9], float ours[9]) { LightToThreeJs(three, ours); }

void LightToUnity(const float ours[9], MirrorAxis mirror, float unity[9]) {
  for (int k = 0; k < 9; ++k) unity[k] = float(IrradianceScale(k) * MirrorSign(mirror, k) * ours[k]);
}

void LightFromUnity(const float unity[9], MirrorAxis mirror, float ours[9]) {
  for (int k = 0; k < 9; ++k) ours[k] = float(unity[k] / (IrradianceScale(k) * MirrorSign(mirror, k)));
}

void LightToFilament(const float ours[9], float filament[9]) {
  for (int k = 0; k < 9; ++k) filament[k] = float(IrradianceScale(k) * ours[k]);
}

void LightFromFilament(const float filament[9], float ours[9]) {
  for (int k = 0; k < 9; ++k) ours[k] = float(filament[k] / IrradianceScale(k));
}

}  // namespace prt
