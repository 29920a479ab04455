// How to store the SH coefficients in a .prts file: bytes per vertex and quantization error of
// the options, against the interpolation error the mesh itself has. Prints a Markdown table.
//
//   build/bin/sh_storage [BUNNY.obj]
//
// Options, all at the same bit depth:
//  A  raw: our per-coefficient ranges, fixed-width integers in a chunk of their own (bytes computed).
//  B  ours (the format): the same integers as Draco integer attributes of the mesh's points,
//     so Draco's prediction and entropy coding apply and the binding to vertices is by construction
//     (bytes measured from the file the writer produces).
//  C  Draco's own quantization of a float attribute: one range for all components of an attribute
//     (the largest coefficient's), so small high-band coefficients get the DC term's step. Bytes
//     measured by encoding; error computed with Draco's quantizer formula.
#include <draco/compression/encode.h>
#include <draco/mesh/mesh.h>

#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "io/mesh_io.h"
#include "pipeline/bake.h"
#include "pipeline/compress/compress.h"
#include "pipeline/light.h"
#include "pipeline/measure.h"
#include "prts/codec.h"
#include "prts/reader.h"

namespace {

using namespace prt;

struct ErrorPair {
  double rms = 0, max = 0;
};

// RMS and max over vertices of |t' - t|_2, divided by the largest |t|: the normalisation of
// MeasureError's transfer error.
template <typename Dequantize>
ErrorPair QuantizationError(const Transfer& t, Dequantize dequantize) {
  const size_t stride = t.stride(), n = t.coeffs.size() / stride;
  double peak = 0, sum = 0, worst = 0;
  for (size_t v = 0; v < n; ++v) {
    double norm = 0, err = 0;
    for (size_t r = 0; r < stride; ++r) {
      const double x = t.vertex(v)[r];
      norm += x * x;
      err += (dequantize(r, float(x)) - x) * (dequantize(r, float(x)) - x);
    }
    peak = std::max(peak, std::sqrt(norm));
    sum += err;
    worst = std::max(worst, std::sqrt(err));
  }
  return {std::sqrt(sum / double(n)) / peak, worst / peak};
}

// Draco's float attribute quantization (AttributeQuantizationTransform): per-component minimum,
// one range (the largest component range) for all components of the attribute.
struct DracoQuantizer {
  std::vector<float> min;
  float range = 0;
  uint32_t max_q = 0;
  double Dequantize(size_t r, float x) const {
    if (range == 0) return min[r];
    const float delta = range / float(max_q);
    const int32_t q = int32_t(std::floor((x - min[r]) * (float(max_q) / range) + 0.5f));
    return double(float(q) * delta + min[r]);
  }
};

// Bytes Draco spends on the SH stored as one quantized float attribute per channel.
double DracoFloatShBytes(const Scene& s, const Transfer& t, const Quantization& quant, uint32_t bits) {
  const auto encode = [&](bool with_sh) {
    draco::Mesh mesh;
    const size_t n = s.vertex_count();
    mesh.set_num_points(uint32_t(n));
    for (size_t f = 0; f < s.triangle_count(); ++f) {
      draco::Mesh::Face face;
      for (int k = 0; k < 3; ++k) face[k] = draco::PointIndex(s.triangles[3 * f + k]);
      mesh.AddFace(face);
    }
    const auto add = [&](draco::GeometryAttribute::Type type, int comps, const float* data, size_t stride) {
      draco::GeometryAttribute ga;
      ga.Init(type, nullptr, int8_t(comps), draco::DT_FLOAT32, false, int64_t(4 * comps), 0);
      const int id = mesh.AddAttribute(ga, true, uint32_t(n));
      for (size_t v = 0; v < n; ++v)
        mesh.attribute(id)->SetAttributeValue(draco::AttributeValueIndex(uint32_t(v)), data + v * stride);
    };
    add(draco::GeometryAttribute::POSITION, 3, s.positions.data(), 3);
    add(draco::GeometryAttribute::NORMAL, 3, s.normals.data(), 3);
    if (with_sh)
      for (int c = 0; c < t.channels; ++c)
        add(draco::GeometryAttribute::GENERIC, t.coeff_count(), t.coeffs.data() + c * t.coeff_count(),
            t.stride());
    draco::Encoder encoder;
    encoder.SetAttributeExplicitQuantization(draco::GeometryAttribute::POSITION, int(quant.position_bits), 3,
                                             quant.position_origin, quant.position_range);
    encoder.SetAttributeQuantization(draco::GeometryAttribute::NORMAL, int(quant.normal_bits));
    encoder.SetAttributeQuantization(draco::GeometryAttribute::GENERIC, int(bits));
    draco::EncoderBuffer buffer;
    if (!encoder.EncodeMeshToBuffer(mesh, &buffer).ok()) return 0.0;
    return double(buffer.size());
  };
  return (encode(true) - encode(false)) / double(s.vertex_count());
}

void Row(const std::string& name, const BakeResult& bake, const ErrorStats& interp) {
  const Transfer& t = bake.transfer;
  for (uint32_t bits : {8u, 10u, 12u, 16u}) {
    CompressOptions options;
    options.sh_bits = bits;
    options.measure_sh_bytes = true;
    Result<std::vector<uint8_t>> bytes = WritePrtsToMemory(bake.scene, t, Metadata{}, options);
    if (!bytes.ok()) return;
    Result<PrtsFile> file = PrtsFile::FromMemory(std::move(bytes).value());
    if (!file.ok()) return;
    double payload = 0, sh = 0;
    for (size_t i = 0; i < file->info().clusters.size(); ++i) {
      payload += double(file->info().chunks[file->info().cluster_chunk[i]].size);
      sh += file->info().clusters[i].sh_bytes;
    }
    const double v = double(file->info().meta.vertex_count);
    const Quantization& q = file->info().quant;
    const ErrorPair ours = QuantizationError(t, [&](size_t r, float x) {
      return double(q.sh_min[r] + float(QuantizeSh(q, r, x)) * q.sh_step[r]);
    });
    DracoQuantizer dq;
    dq.max_q = (1u << bits) - 1;
    dq.min.resize(t.stride());
    for (size_t r = 0; r < t.stride(); ++r) {
      dq.min[r] = q.sh_min[r];
      // Draco's range is per attribute (= per channel here): the widest coefficient range in it.
      const size_t channel = r / size_t(t.coeff_count());
      for (int k = 0; k < t.coeff_count(); ++k)
        dq.range = std::max(dq.range, q.sh_step[channel * t.coeff_count() + k] * float(dq.max_q));
    }
    const ErrorPair draco = QuantizationError(t, [&](size_t r, float x) { return dq.Dequantize(r, x); });
    const double raw_fixed = double(t.stride()) * (bits <= 8 ? 1 : 2);
    std::printf("| %s | %u | %.2f | %.2f | %.2f | %.1f / %.1f | %.2f | %.2e / %.2e | %.2e / %.2e | %.2e |\n",
                name.c_str(), bits, double(file->info().file_size) / v, (payload - sh) / v, sh / v, raw_fixed,
                double(t.stride()) * bits / 8, DracoFloatShBytes(bake.scene, t, q, bits), ours.rms, ours.max,
                draco.rms, draco.max, interp.transfer_rms);
  }
}

}  // namespace

int main(int argc, char** argv) {
  const std::string bunny = argc > 1 ? argv[1] : PRT_SOURCE_DIR "/tests/data/bunny.obj";
  struct Case {
    std::string name, source;
    size_t budget;
    bool ground;
  };
  const Case cases[] = {{"box 3k", "builtin:box-on-plane", 3000, false},
                        {"box 30k", "builtin:box-on-plane", 30000, false},
                        {"bunny", bunny, 0, false},
                        {"bunny+ground 30k", bunny, 30000, true}};
  std::printf(
      "| scene | bits | file B/v | geometry B/v | SH B/v (B, ours) | SH B/v raw fixed / packed (A) | SH B/v "
      "Draco "
      "float (C) | quant. error rms / max (ours) | quant. error rms / max (C) | interpolation error rms |\n");
  std::printf("|---|---|---|---|---|---|---|---|---|---|\n");
  for (const Case& c : cases) {
    Result<Scene> scene = LoadScene(c.source);
    if (!scene.ok()) {
      std::fprintf(stderr, "sh_storage: %s\n", scene.status().message().c_str());
      return 2;
    }
    if (c.ground) AddGroundPlane(scene.value());
    BakeOptions options;
    options.transfer.rays = 256;
    if (c.budget) {
      RefineOptions r;
      r.budget = c.budget;
      options.refine = r;
    }
    Result<BakeResult> bake = RunBake(std::move(scene).value(), options);
    if (!bake.ok()) return 2;
    const ShLight light = ProjectEnvironment(ProceduralSky(), 3);
    const ErrorStats interp = MeasureError(bake->context, bake->scene, bake->transfer, light, 20000);
    Row(c.name, bake.value(), interp);
  }
  return 0;
}
