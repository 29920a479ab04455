// Lights between this format's SH convention and the ones engines use, for a runtime that gets its
// light from an engine (a light probe, an IBL) or hands the file's light to one. One colour
// channel of 9 coefficients (lmax 2, the bands every engine here keeps) per call.
//
// The format's light l holds radiance, L(w) = sum_k l_k Y_k(w), with SH convention 1
// (FORMAT.md): orthonormal, Condon-Shortley phase, polar axis z, in the file's right-handed,
// +y-up frame. With c0 = 0.282095, c1 = 0.488603, c2 = 1.092548, c3 = 0.315392, c4 = 0.546274:
//   Y = (c0, -c1 y, c1 z, -c1 x, c2 xy, -c2 yz, c3 (3z^2 - 1), -c2 xz, c4 (x^2 - y^2)).
//
// - three.js (SphericalHarmonics3, and LightProbe.sh, which holds radiance too: its shader
//   convolves): the same functions and frame without the phase, so coefficients 1, 3, 5 and 7
//   change sign.
// - Unity (SphericalHarmonicsL2, e.g. RenderSettings.ambientProbe): what its shader (ShadeSH9)
//   evaluates is the irradiance over pi, E(n) / pi, the value a Lambertian surface of albedo 1
//   shows. E is L convolved with the clamped cosine, band l scaled by A_l = (pi, 2 pi / 3, pi / 4),
//   and Unity stores each coefficient of E / pi premultiplied by its basis constant, without the
//   phase: u_k = A_l |c_k| e_k / pi with e the phase-free coefficients of E. Unity is left-handed:
//   an importer mirrors one axis of a right-handed asset (its FBX importer and glTFast negate x;
//   some glTF importers negate z), so the light is mirrored the same way.
// - Filament (IndirectLight::Builder::irradiance, cmgen --sh-shader): also E / pi premultiplied by
//   the basis constants, evaluated by its shader as
//     f0 + f1 y + f2 z + f3 x + f4 yx + f5 yz + f6 (3z^2 - 1) + f7 zx + f8 (x^2 - y^2),
//   in a right-handed +y-up frame (the file's). Unity's ShadeSH9 is the same polynomial in u
//   (its 3z^2 term and constant as u6 (3z^2 - 1)).
// The conversions to E / pi cannot be undone exactly for lmax > 2 (those bands are dropped) but
// are exact inverses of each other at lmax 2.
#pragma once

namespace prt {

// The axis a left-handed engine's importer negates.
enum class MirrorAxis { kX, kZ };

// three.js SphericalHarmonics3 coefficients (radiance) of the light `ours`, and back.
void LightToThreeJs(const float ours[9], float three[9]);
void LightFromThreeJs(const float three[9], float ours[9]);

// Unity SphericalHarmonicsL2 coefficients of one channel (sh[channel, 0..8]) of the light
// `ours`, for assets imported with `mirror` negated, and back.
void LightToUnity(const float ours[9], MirrorAxis mirror, float unity[9]);
void LightFromUnity(const float unity[9], MirrorAxis mirror, float ours[9]);

// Filament irradiance coefficients (cmgen's --sh-shader output) of the light `ours`, and back.
void LightToFilament(const float ours[9], float filament[9]);
void LightFromFilament(const float filament[9], float ours[9]);

}  // namespace prt
