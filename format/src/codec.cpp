#include "prts/codec.h"

#include <draco/compression/encode.h>

#include <algorithm>
#include <cmath>
#include <memory>

#include "bounded_draco.h"
#include "ranges.h"

namespace prt {
namespace {

draco::DataType ShType(const Quantization& quant) {
  return quant.sh_bits <= 8 ? draco::DT_UINT8 : draco::DT_UINT16;
}

uint32_t MaxQuantized(uint32_t bits) { return (1u << bits) - 1; }

constexpr double kAlbedoScale = 65535.0;

int AddAttribute(draco::Mesh& mesh, draco::GeometryAttribute::Type type, int components,
                 draco::DataType data_type, size_t count) {
  draco::GeometryAttribute ga;
  ga.Init(type, nullptr, int8_t(components), data_type, false,
          int64_t(components) * int64_t(draco::DataTypeLength(data_type)), 0);
  return mesh.AddAttribute(ga, true, uint32_t(count));
}

}  // namespace

namespace {

using ranges::FitRanges;
using ranges::QuantizeOnRange;

// Glossy weights and specular are 16-bit codes.
constexpr uint32_t kGlossyCodeMax = 65535;

}  // namespace

uint32_t QuantizeSh(const Quantization& quant, size_t range, float value) {
  return QuantizeOnRange(quant.sh_min[range], quant.sh_step[range], MaxQuantized(quant.sh_bits), value);
}

uint32_t QuantizeGlossyWeight(const GlossyTable& table, uint32_t k, float weight) {
  return QuantizeOnRange(table.weight_min[k], table.weight_step[k], kGlossyCodeMax, weight);
}

void FitGlossyWeights(std::span<const float> weights, GlossyTable& table) {
  FitRanges(weights, table.basis, kGlossyCodeMax, table.weight_min, table.weight_step);
}

void FitShQuantization(std::span<const float> sh, uint32_t stride, uint32_t bits, Quantization& quant) {
  quant.sh_bits = bits;
  FitRanges(sh, stride, MaxQuantized(bits), quant.sh_min, quant.sh_step);
}

namespace {

// The cluster as a Draco mesh with identity point-to-value maps; with or without the SH.
std::unique_ptr<draco::Mesh> BuildMesh(const ClusterGeometry& cluster, const Metadata& meta,
                                       const Quantization& quant, bool with_sh,
                                       ClusterExtensions extensions) {
  const size_t n = cluster.positions.size() / 3;
  const uint32_t coeffs = meta.coeff_count(), stride = meta.sh_stride();
  auto mesh = std::make_unique<draco::Mesh>();
  mesh->set_num_points(uint32_t(n));
  const size_t faces = cluster.triangles.size() / 3;
  mesh->SetNumFaces(faces);
  for (size_t f = 0; f < faces; ++f) {
    draco::Mesh::Face face;
    for (int k = 0; k < 3; ++k) face[k] = draco::PointIndex(cluster.triangles[3 * f + k]);
    mesh->SetFace(draco::FaceIndex(uint32_t(f)), face);
  }
  const int position = AddAttribute(*mesh, draco::GeometryAttribute::POSITION, 3, draco::DT_FLOAT32, n);
  const int normal = AddAttribute(*mesh, draco::GeometryAttribute::NORMAL, 3, draco::DT_FLOAT32, n);
  const int colour = AddAttribute(*mesh, draco::GeometryAttribute::COLOR, 3, draco::DT_UINT16, n);
  for (size_t v = 0; v < n; ++v) {
    const draco::AttributeValueIndex vi{uint32_t(v)};
    mesh->attribute(position)->SetAttributeValue(vi, &cluster.positions[3 * v]);
    mesh->attribute(normal)->SetAttributeValue(vi, &cluster.normals[3 * v]);
    uint16_t rgb[3];
    for (int k = 0; k < 3; ++k)
      rgb[k] = uint16_t(std::lround(std::clamp(double(cluster.albedo[3 * v + k]), 0.0, 1.0) * kAlbedoScale));
    mesh->attribute(colour)->SetAttributeValue(vi, rgb);
  }
  std::vector<uint16_t> q16(coeffs);
  std::vector<uint8_t> q8(coeffs);
  for (uint32_t c = 0; c < meta.channels && with_sh; ++c) {
    const int sh = AddAttribute(*mesh, draco::GeometryAttribute::GENERIC, int(coeffs), ShType(quant), n);
    for (size_t v = 0; v < n; ++v) {
      for (uint32_t k = 0; k < coeffs; ++k) {
        const uint32_t q = QuantizeSh(quant, c * coeffs + k, cluster.sh[v * stride + c * coeffs + k]);
        q16[k] = uint16_t(q);
        q8[k] = uint8_t(q);
      }
      const void* value = ShType(quant) == draco::DT_UINT8 ? static_cast<const void*>(q8.data()) : q16.data();
      mesh->attribute(sh)->SetAttributeValue(draco::AttributeValueIndex(uint32_t(v)), value);
    }
  }
  if (extensions.materials) {
    // A textured bake's: after the SH, the texture coordinate and the material of every vertex.
    const int uv = AddAttribute(*mesh, draco::GeometryAttribute::TEX_COORD, 2, draco::DT_FLOAT32, n);
    const int material = AddAttribute(*mesh, draco::GeometryAttribute::GENERIC, 1, draco::DT_UINT16, n);
    for (size_t v = 0; v < n; ++v) {
      const draco::AttributeValueIndex vi{uint32_t(v)};
      mesh->attribute(uv)->SetAttributeValue(vi, &cluster.uv[2 * v]);
      const uint16_t m = uint16_t(cluster.material[v]);
      mesh->attribute(material)->SetAttributeValue(vi, &m);
    }
  }
  if (const GlossyTable* glossy = extensions.glossy) {
    // A glossy bake's: the CPCA cluster, the weights' codes and the specular of every vertex.
    const uint32_t basis = glossy->basis;
    const int id = AddAttribute(*mesh, draco::GeometryAttribute::GENERIC, 1, draco::DT_UINT16, n);
    const int weights =
        AddAttribute(*mesh, draco::GeometryAttribute::GENERIC, int(basis), draco::DT_UINT16, n);
    const int specular = AddAttribute(*mesh, draco::GeometryAttribute::GENERIC, 4, draco::DT_UINT16, n);
    std::vector<uint16_t> codes(basis);
    for (size_t v = 0; v < n; ++v) {
      const draco::AttributeValueIndex vi{uint32_t(v)};
      const uint16_t c = uint16_t(cluster.glossy_cluster[v]);
      mesh->attribute(id)->SetAttributeValue(vi, &c);
      for (uint32_t k = 0; k < basis; ++k)
        codes[k] = uint16_t(QuantizeGlossyWeight(*glossy, k, cluster.glossy_weights[basis * v + k]));
      mesh->attribute(weights)->SetAttributeValue(vi, codes.data());
      uint16_t spec[4];
      for (int k = 0; k < 3; ++k)
        spec[k] = uint16_t(
            std::lround(std::clamp(double(cluster.specular[4 * v + size_t(k)]), 0.0, 1.0) * kGlossyCodeMax));
      const double scale = glossy->parameter_scale;
      spec[3] = uint16_t(
          scale > 0 ? std::lround(std::clamp(cluster.specular[4 * v + 3] / scale, 0.0, 1.0) * kGlossyCodeMax)
                    : 0);
      mesh->attribute(specular)->SetAttributeValue(vi, spec);
    }
  }
  if (extensions.lightmap) {
    // A texel bake's: the lightmap coordinates of every vertex, 16-bit codes.
    const int st = AddAttribute(*mesh, draco::GeometryAttribute::GENERIC, 2, draco::DT_UINT16, n);
    for (size_t v = 0; v < n; ++v) {
      uint16_t codes[2];
      for (int k = 0; k < 2; ++k)
        codes[k] = uint16_t(std::lround(std::clamp(double(cluster.lightmap_uv[2 * v + size_t(k)]), 0.0, 1.0) *
                                        kLightmapCodeMax));
      mesh->attribute(st)->SetAttributeValue(draco::AttributeValueIndex(uint32_t(v)), codes);
    }
  }
  return mesh;
}

// Empty if `pc` has exactly this format's attributes: 3-component positions and normals, 16-bit
// albedo, and per channel one generic attribute of coeff_count components in quant's SH type.
// With `materials`, also one 2-component float texture coordinate and, after the SH, one 16-bit
// generic attribute of one component: the material.
std::string AttributeProblem(const draco::PointCloud& pc, const Metadata& meta, const Quantization& quant,
                             ClusterExtensions extensions) {
  const MaterialTable* materials = extensions.materials;
  const auto one = [&](draco::GeometryAttribute::Type type, draco::DataType data_type, int components) {
    const draco::PointAttribute* a = pc.GetNamedAttribute(type);
    return pc.NumNamedAttributes(type) == 1 && a->num_components() == components &&
           (data_type == draco::DT_INVALID || a->data_type() == data_type);
  };
  const int32_t textured = materials ? 1 : 0, glossy = extensions.glossy ? 3 : 0;
  const int32_t lightmap = extensions.lightmap ? 1 : 0;
  const int32_t generic = int32_t(meta.channels) + textured + glossy + lightmap;
  if (materials && (!one(draco::GeometryAttribute::TEX_COORD, draco::DT_INVALID, 2) ||
                    pc.NumNamedAttributes(draco::GeometryAttribute::GENERIC) != generic))
    return "Draco mesh of a textured bake lacks a 2-component texture coordinate or its material";
  if (extensions.glossy) {
    if (pc.NumNamedAttributes(draco::GeometryAttribute::GENERIC) != generic)
      return "Draco mesh of a glossy bake lacks its CPCA cluster, weights or specular";
    const int first = int(meta.channels) + textured;
    const int components[3] = {1, int(extensions.glossy->basis), 4};
    const char* names[3] = {"CPCA cluster", "CPCA weights", "specular"};
    for (int i = 0; i < 3; ++i) {
      const draco::PointAttribute* a = pc.GetNamedAttribute(draco::GeometryAttribute::GENERIC, first + i);
      if (a->num_components() != components[i] || a->data_type() != draco::DT_UINT16)
        return std::string("the ") + names[i] + " attribute is not " + std::to_string(components[i]) +
               " 16-bit components";
    }
  }
  if (lightmap) {
    if (pc.NumNamedAttributes(draco::GeometryAttribute::GENERIC) != generic)
      return "Draco mesh of a texel bake lacks its lightmap coordinates";
    const draco::PointAttribute* a = pc.GetNamedAttribute(draco::GeometryAttribute::GENERIC, generic - 1);
    if (a->num_components() != 2 || a->data_type() != draco::DT_UINT16)
      return "the lightmap coordinate attribute is not 2 16-bit components";
  }
  if (materials) {
    const draco::PointAttribute* m =
        pc.GetNamedAttribute(draco::GeometryAttribute::GENERIC, int(meta.channels));
    if (m->num_components() != 1 || m->data_type() != draco::DT_UINT16)
      return "the material attribute is not one 16-bit component";
  }
  if (pc.num_attributes() != int32_t(3 + meta.channels) + 2 * textured + glossy + lightmap ||
      !one(draco::GeometryAttribute::POSITION, draco::DT_INVALID, 3) ||
      !one(draco::GeometryAttribute::NORMAL, draco::DT_INVALID, 3) ||
      !one(draco::GeometryAttribute::COLOR, draco::DT_UINT16, 3))
    return "Draco mesh lacks 3-component positions, normals or 16-bit albedo, or has other attributes";
  if (pc.NumNamedAttributes(draco::GeometryAttribute::GENERIC) != generic)
    return "expected " + std::to_string(meta.channels) + " SH attributes";
  for (uint32_t c = 0; c < meta.channels; ++c) {
    const draco::PointAttribute* sh = pc.GetNamedAttribute(draco::GeometryAttribute::GENERIC, int(c));
    if (sh->num_components() != int(meta.coeff_count()) || sh->data_type() != ShType(quant))
      return "SH attribute " + std::to_string(c) + " has the wrong component count or type";
  }
  return {};
}

}  // namespace

Result<EncodedCluster> EncodeCluster(const ClusterGeometry& cluster, const Metadata& meta,
                                     const Quantization& quant, bool measure_sh_bytes,
                                     ClusterExtensions extensions) {
  const MaterialTable* materials = extensions.materials;
  const GlossyTable* glossy = extensions.glossy;
  const size_t n = cluster.positions.size() / 3;
  if (n > kMaxClusterVertices || cluster.normals.size() != 3 * n || cluster.albedo.size() != 3 * n ||
      cluster.sh.size() != n * meta.sh_stride() ||
      (materials && (cluster.uv.size() != 2 * n || cluster.material.size() != n)) ||
      (glossy && (cluster.glossy_cluster.size() != n || cluster.glossy_weights.size() != n * glossy->basis ||
                  cluster.specular.size() != 4 * n)) ||
      (extensions.lightmap && cluster.lightmap_uv.size() != 2 * n))
    return Internal("EncodeCluster: inconsistent cluster arrays");
  const std::unique_ptr<draco::Mesh> geometry =
      measure_sh_bytes ? BuildMesh(cluster, meta, quant, false, extensions) : nullptr;
  const std::unique_ptr<draco::Mesh> full = BuildMesh(cluster, meta, quant, true, extensions);
  // Edgebreaker compresses best but splits non-manifold vertices, which can push a cluster past
  // 65535 vertices; the sequential method keeps the points as given and is the fallback.
  for (const int method : {draco::MESH_EDGEBREAKER_ENCODING, draco::MESH_SEQUENTIAL_ENCODING}) {
    draco::Encoder encoder;
    encoder.SetAttributeExplicitQuantization(draco::GeometryAttribute::POSITION, int(quant.position_bits), 3,
                                             quant.position_origin, quant.position_range);
    encoder.SetAttributeQuantization(draco::GeometryAttribute::NORMAL, int(quant.normal_bits));
    if (materials)
      encoder.SetAttributeExplicitQuantization(draco::GeometryAttribute::TEX_COORD, int(materials->uv_bits),
                                               2, materials->uv_origin, materials->uv_range);
    encoder.SetEncodingMethod(method);
    draco::EncoderBuffer buffer;
    // Geometry alone first, to measure what the SH attributes add.
    size_t geometry_only = 0;
    if (geometry) {
      if (const draco::Status s = encoder.EncodeMeshToBuffer(*geometry, &buffer); !s.ok())
        return Internal(std::string("Draco encoding failed: ") + s.error_msg());
      geometry_only = buffer.size();
      buffer.Clear();
    }
    if (const draco::Status s = encoder.EncodeMeshToBuffer(*full, &buffer); !s.ok())
      return Internal(std::string("Draco encoding failed: ") + s.error_msg());
    // The table row a reader will check against is what Draco decodes.
    draco::DecoderBuffer in;
    in.Init(buffer.data(), buffer.size());
    draco::Decoder decoder;
    auto decoded = decoder.DecodeMeshFromBuffer(&in);
    if (!decoded.ok())
      return Internal(std::string("Draco cannot decode its own output: ") + decoded.status().error_msg());
    const draco::Mesh& back = *decoded.value();
    if (back.num_points() > kMaxClusterVertices) continue;
    EncodedCluster out;
    out.bytes.assign(reinterpret_cast<const uint8_t*>(buffer.data()),
                     reinterpret_cast<const uint8_t*>(buffer.data()) + buffer.size());
    out.info.vertex_count = back.num_points();
    out.info.triangle_count = back.num_faces();
    out.info.sh_bytes = geometry ? uint32_t(buffer.size() - std::min(buffer.size(), geometry_only)) : 0;
    const draco::PointAttribute* pos = back.GetNamedAttribute(draco::GeometryAttribute::POSITION);
    std::fill_n(out.info.bounds_lo, 3, INFINITY);
    std::fill_n(out.info.bounds_hi, 3, -INFINITY);
    for (uint32_t p = 0; p < back.num_points(); ++p) {
      float xyz[3];
      pos->ConvertValue<float>(pos->mapped_index(draco::PointIndex(p)), 3, xyz);
      for (int k = 0; k < 3; ++k) {
        out.info.bounds_lo[k] = std::min(out.info.bounds_lo[k], xyz[k]);
        out.info.bounds_hi[k] = std::max(out.info.bounds_hi[k], xyz[k]);
      }
    }
    return out;
  }
  return Internal("Draco decodes the cluster with more than 65535 vertices by either method");
}

Result<DecodedCluster> DecodeCluster(std::span<const uint8_t> payload, const Metadata& meta,
                                     const Quantization& quant, const ClusterInfo& info, uint32_t index,
                                     const std::string& where, ClusterExtensions extensions) {
  const MaterialTable* materials = extensions.materials;
  const GlossyTable* glossy = extensions.glossy;
  const auto bad = [&](const std::string& what) { return InvalidInput(where + what); };
  // The cluster table's counts are bounded (65535 vertices, 4 triangles per vertex) and add up to
  // META's totals, so they may size Draco's buffers.
  draco_bounds::Limits limits;
  limits.faces = info.triangle_count;
  limits.points = info.vertex_count;
  limits.promised_by = "the cluster table";
  limits.attribute_connectivities = 2 + meta.channels + (materials ? 2 : 0) + (glossy ? 3 : 0) +
                                    (extensions.lightmap ? 1 : 0);  // one per attribute but positions
  limits.attributes = [&](const draco::PointCloud& pc) {
    return AttributeProblem(pc, meta, quant, extensions);
  };
  Result<std::unique_ptr<draco::Mesh>> decoded = draco_bounds::DecodeMesh(payload, limits);
  if (!decoded.ok()) return bad(decoded.status().message());
  const draco::Mesh& mesh = *decoded.value();
  if (mesh.num_points() != info.vertex_count || mesh.num_faces() != info.triangle_count)
    return bad("Draco mesh has " + std::to_string(mesh.num_points()) + " vertices and " +
               std::to_string(mesh.num_faces()) + " triangles; the cluster table says " +
               std::to_string(info.vertex_count) + " and " + std::to_string(info.triangle_count));
  const uint32_t n = mesh.num_points(), coeffs = meta.coeff_count(), stride = meta.sh_stride();
  // AttributeProblem found these with the right shapes.
  const draco::PointAttribute* pos = mesh.GetNamedAttribute(draco::GeometryAttribute::POSITION);
  const draco::PointAttribute* nrm = mesh.GetNamedAttribute(draco::GeometryAttribute::NORMAL);
  const draco::PointAttribute* col = mesh.GetNamedAttribute(draco::GeometryAttribute::COLOR);
  std::vector<const draco::PointAttribute*> sh(meta.channels);
  for (uint32_t c = 0; c < meta.channels; ++c)
    sh[c] = mesh.GetNamedAttribute(draco::GeometryAttribute::GENERIC, int(c));
  const draco::PointAttribute* tex =
      materials ? mesh.GetNamedAttribute(draco::GeometryAttribute::TEX_COORD) : nullptr;
  const draco::PointAttribute* mat =
      materials ? mesh.GetNamedAttribute(draco::GeometryAttribute::GENERIC, int(meta.channels)) : nullptr;
  const int first_glossy = int(meta.channels) + (materials ? 1 : 0);
  const draco::PointAttribute* glossy_attributes[3] = {};
  for (int i = 0; i < 3 && glossy; ++i)
    glossy_attributes[i] = mesh.GetNamedAttribute(draco::GeometryAttribute::GENERIC, first_glossy + i);
  const draco::PointAttribute* lightmap =
      extensions.lightmap
          ? mesh.GetNamedAttribute(draco::GeometryAttribute::GENERIC, first_glossy + (glossy ? 3 : 0))
          : nullptr;
  // ConvertValue does not bound-check its index; the point-to-value maps come from the payload.
  const auto mapped = [&](const draco::PointAttribute* a, uint32_t p, draco::AttributeValueIndex& out) {
    out = a->mapped_index(draco::PointIndex(p));
    return out.value() < a->size();
  };

  DecodedCluster out;
  out.index = index;
  out.positions.resize(3 * size_t(n));
  out.normals.resize(3 * size_t(n));
  out.albedo.resize(3 * size_t(n));
  out.sh.resize(size_t(n) * stride);
  if (materials) out.uv.resize(2 * size_t(n)), out.material.resize(n);
  if (lightmap) out.lightmap_uv.resize(2 * size_t(n));
  const uint32_t basis = glossy ? glossy->basis : 0;
  if (glossy)
    out.glossy_cluster.resize(n), out.glossy_weights.resize(size_t(n) * basis),
        out.specular.resize(4 * size_t(n));
  std::vector<uint16_t> codes(basis);
  // Decoded positions lie on the grid; a value off the cube means a damaged or foreign stream.
  const double slack = quant.position_step();
  std::vector<uint16_t> q(coeffs);
  const uint32_t max_q = MaxQuantized(quant.sh_bits);
  for (uint32_t p = 0; p < n; ++p) {
    draco::AttributeValueIndex vi;
    if (!mapped(pos, p, vi) || !pos->ConvertValue<float>(vi, 3, &out.positions[3 * size_t(p)]))
      return bad("vertex " + std::to_string(p) + ": bad position");
    for (int k = 0; k < 3; ++k) {
      const float x = out.positions[3 * size_t(p) + k];
      if (!std::isfinite(x) || x < quant.position_origin[k] - slack ||
          x > double(quant.position_origin[k]) + quant.position_range + slack)
        return bad("vertex " + std::to_string(p) + ": position outside the quantization cube");
    }
    if (!mapped(nrm, p, vi) || !nrm->ConvertValue<float>(vi, 3, &out.normals[3 * size_t(p)]))
      return bad("vertex " + std::to_string(p) + ": bad normal");
    for (int k = 0; k < 3; ++k)
      if (!std::isfinite(out.normals[3 * size_t(p) + k]))
        return bad("vertex " + std::to_string(p) + ": bad normal");
    uint16_t rgb[3];
    if (!mapped(col, p, vi) || !col->ConvertValue<uint16_t>(vi, 3, rgb))
      return bad("vertex " + std::to_string(p) + ": bad albedo");
    for (int k = 0; k < 3; ++k) out.albedo[3 * size_t(p) + k] = float(rgb[k] / kAlbedoScale);
    for (uint32_t c = 0; c < meta.channels; ++c) {
      if (!mapped(sh[c], p, vi) || !sh[c]->ConvertValue<uint16_t>(vi, int8_t(coeffs), q.data()))
        return bad("vertex " + std::to_string(p) + ": bad SH attribute");
      for (uint32_t k = 0; k < coeffs; ++k) {
        if (q[k] > max_q)
          return bad("vertex " + std::to_string(p) + ": SH value above the quantization range");
        const size_t r = c * coeffs + k;
        out.sh[size_t(p) * stride + r] = quant.sh_min[r] + float(q[k]) * quant.sh_step[r];
      }
    }
    if (glossy) {
      uint16_t id = 0, spec[4];
      if (!mapped(glossy_attributes[0], p, vi) || !glossy_attributes[0]->ConvertValue<uint16_t>(vi, 1, &id) ||
          id >= glossy->clusters)
        return bad("vertex " + std::to_string(p) + ": CPCA cluster " + std::to_string(id) +
                   " is not in the glossy table (" + std::to_string(glossy->clusters) + ")");
      out.glossy_cluster[p] = id;
      if (!mapped(glossy_attributes[1], p, vi) ||
          !glossy_attributes[1]->ConvertValue<uint16_t>(vi, int8_t(basis), codes.data()))
        return bad("vertex " + std::to_string(p) + ": bad CPCA weights");
      for (uint32_t k = 0; k < basis; ++k)
        out.glossy_weights[size_t(p) * basis + k] =
            glossy->weight_min[k] + float(codes[k]) * glossy->weight_step[k];
      if (!mapped(glossy_attributes[2], p, vi) || !glossy_attributes[2]->ConvertValue<uint16_t>(vi, 4, spec))
        return bad("vertex " + std::to_string(p) + ": bad specular");
      for (int k = 0; k < 3; ++k)
        out.specular[4 * size_t(p) + size_t(k)] = float(spec[k] / double(kGlossyCodeMax));
      out.specular[4 * size_t(p) + 3] = float(spec[3] / double(kGlossyCodeMax) * glossy->parameter_scale);
    }
    if (lightmap) {
      uint16_t st[2];
      if (!mapped(lightmap, p, vi) || !lightmap->ConvertValue<uint16_t>(vi, 2, st))
        return bad("vertex " + std::to_string(p) + ": bad lightmap coordinates");
      for (int k = 0; k < 2; ++k)
        out.lightmap_uv[2 * size_t(p) + size_t(k)] = float(st[k] / kLightmapCodeMax);
    }
    if (!materials) continue;
    // Texture coordinates lie on the table's grid, materials below its count.
    const double uv_slack = materials->uv_step();
    if (!mapped(tex, p, vi) || !tex->ConvertValue<float>(vi, 2, &out.uv[2 * size_t(p)]))
      return bad("vertex " + std::to_string(p) + ": bad texture coordinate");
    for (int k = 0; k < 2; ++k) {
      const float x = out.uv[2 * size_t(p) + k];
      if (!std::isfinite(x) || x < materials->uv_origin[k] - uv_slack ||
          x > double(materials->uv_origin[k]) + materials->uv_range + uv_slack)
        return bad("vertex " + std::to_string(p) + ": texture coordinate outside the material table's grid");
    }
    uint16_t m = 0;
    if (!mapped(mat, p, vi) || !mat->ConvertValue<uint16_t>(vi, 1, &m) || m >= materials->materials.size())
      return bad("vertex " + std::to_string(p) + ": material " + std::to_string(m) +
                 " is not in the table (" + std::to_string(materials->materials.size()) + ")");
    out.material[p] = m;
  }
  out.triangles.resize(3 * size_t(mesh.num_faces()));
  for (uint32_t f = 0; f < mesh.num_faces(); ++f) {
    const auto& face = mesh.face(draco::FaceIndex(f));
    for (int k = 0; k < 3; ++k) {
      if (face[k].value() >= n) return bad("triangle " + std::to_string(f) + ": vertex index out of range");
      out.triangles[3 * size_t(f) + k] = face[k].value();
    }
  }
  return out;
}

}  // namespace prt
