#include "io/ply_export.h"

#include <cstring>

#include "io/atomic_file.h"

namespace prt {

Status WriteBakedPly(const std::string& path, const Scene& scene, const Transfer& transfer,
                     const std::vector<uint8_t>& colours, const std::vector<float>& matrices,
                     const MatrixForm& form, const std::vector<float>& specular) {
  const size_t vertices = scene.vertex_count(), k = size_t(transfer.coeff_count());
  const size_t packed = matrices.empty() ? 0 : form.floats();
  if (matrices.size() != packed * vertices || specular.size() != (packed ? 4 * vertices : 0))
    return Internal("WriteBakedPly: the glossy arrays do not match the mesh");
  std::string header =
      "ply\nformat binary_little_endian 1.0\ncomment prtbake exit transfer, " +
      std::to_string(transfer.channels) + " channel(s), lmax " + std::to_string(transfer.lmax) +
      (packed && form.per_channel ? "\ncomment m: a full matrix per channel, row-major" : "") +
      "\nelement vertex " + std::to_string(vertices) +
      "\nproperty float x\nproperty float y\nproperty float z\n"
      "property float nx\nproperty float ny\nproperty float nz\n"
      "property uchar red\nproperty uchar green\nproperty uchar blue\n";
  const char* prefix[3] = {"t_r", "t_g", "t_b"};
  for (int c = 0; c < transfer.channels; ++c)
    for (size_t i = 0; i < k; ++i)
      header += "property float " + std::string(transfer.channels == 1 ? "t" : prefix[c]) +
                std::to_string(i) + "\n";
  for (size_t i = 0; i < packed; ++i) header += "property float m" + std::to_string(i) + "\n";
  if (packed)
    header +=
        "property float f0_r\nproperty float f0_g\nproperty float f0_b\nproperty float brdf_parameter\n";
  header += "element face " + std::to_string(scene.triangle_count()) +
            "\nproperty list uchar uint vertex_indices\nend_header\n";
  std::string body;
  const size_t row = 6 * 4 + 3 + transfer.stride() * 4 + (packed ? 4 * (packed + 4) : 0);
  body.reserve(vertices * row + scene.triangle_count() * 13);
  const auto put = [&](const void* p, size_t n) { body.append(static_cast<const char*>(p), n); };
  for (size_t v = 0; v < vertices; ++v) {
    put(&scene.positions[3 * v], 12);
    put(&scene.normals[3 * v], 12);
    put(&colours[3 * v], 3);
    put(transfer.vertex(v), transfer.stride() * 4);
    if (!packed) continue;
    put(&matrices[packed * v], 4 * packed);
    put(&specular[4 * v], 16);
  }
  for (size_t t = 0; t < scene.triangle_count(); ++t) {
    const uint8_t three = 3;
    put(&three, 1);
    put(&scene.triangles[3 * t], 12);
  }
  return WriteFileAtomically(path, header + body);
}

}  // namespace prt
