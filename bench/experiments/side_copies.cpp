// The per-side copies experiment (docs/RESULTS.md, "Contacts and vertex values"): where a vertex's
// one-sided limits disagree (a floor vertex on the edge of a box's footprint: dark under it, lit
// outside), is it worth splitting the vertex into one copy per side, as hard edges are split?
//
// Bakes a scene (refined as asked), then for every vertex traces the limit from each of its faces
// alone and joins faces that share an edge at the vertex and whose limits agree within
// --threshold of the scene's largest |t|. A vertex with more than one group gets a copy per extra
// group (same position, normal and albedo), and the copies are traced from their own faces. Writes
// both bakes as .prts files (point values, or least squares over each mesh) for `prts render
// --view error`, and prints what the copies cost as JSON.
//
//   build/bin/side_copies builtin:box-on-plane --budget 3000 -o build/contacts/box
#include <CLI/CLI.hpp>
#include <cstdio>
#include <nlohmann/json.hpp>
#include <numeric>
#include <vector>

#include "io/atomic_file.h"
#include "io/mesh_io.h"
#include "pipeline/bake.h"
#include "pipeline/describe.h"

namespace {

using namespace prt;

int Find(std::vector<int>& parent, int i) {
  while (parent[i] != i) i = parent[i] = parent[parent[i]];
  return i;
}

// Splits every vertex whose faces fall into more than one group of agreeing one-sided limits.
// Returns the number of copies made.
size_t SplitDisagreeingVertices(const TransferContext& ctx, const Transfer& transfer, double threshold,
                                Scene& scene) {
  double t_max = 0;
  for (size_t v = 0; v < scene.vertex_count(); ++v)
    t_max = std::max(t_max, Norm(transfer.vertex(v), transfer.stride()));
  const size_t vertices = scene.vertex_count(), stride = transfer.stride();
  std::vector<std::vector<uint32_t>> corners(vertices);  // per vertex: 3 * triangle + k
  for (size_t i = 0; i < scene.triangles.size(); ++i) corners[scene.triangles[i]].push_back(uint32_t(i));
  std::vector<float> weights(ctx.directions.size()), limit;
  size_t copies = 0;
  for (size_t v = 0; v < vertices; ++v) {
    const std::vector<uint32_t>& c = corners[v];
    if (c.size() < 2) continue;
    limit.assign(c.size() * stride, 0.0f);
    const float* p = &scene.positions[3 * v];
    for (size_t f = 0; f < c.size(); ++f) {
      const size_t t = c[f] / 3;
      const int k = int(c[f] % 3);
      PointSectors one;
      AddCornerSector(p, &scene.positions[3 * size_t(scene.triangles[3 * t + (k + 1) % 3])],
                      &scene.positions[3 * size_t(scene.triangles[3 * t + (k + 2) % 3])], ctx.ray_offset,
                      one);
      one.EndPoint();
      PointTransfer(ctx, p, &scene.normals[3 * v], &scene.albedo[3 * v], &limit[f * stride], weights,
                    ViewOf(one, 0));
    }
    std::vector<int> parent(c.size());
    std::iota(parent.begin(), parent.end(), 0);
    for (size_t f = 0; f < c.size(); ++f)
      for (size_t g = f + 1; g < c.size(); ++g) {
        // Neighbours around v share their other corner.
        const uint32_t *tf = &scene.triangles[3 * (c[f] / 3)], *tg = &scene.triangles[3 * (c[g] / 3)];
        bool adjacent = false;
        for (int a = 0; a < 3; ++a)
          for (int b = 0; b < 3; ++b) adjacent |= tf[a] != v && tf[a] == tg[b];
        if (!adjacent) continue;
        double d = 0;
        for (size_t i = 0; i < stride; ++i) {
          const double e = double(limit[f * stride + i]) - limit[g * stride + i];
          d += e * e;
        }
        if (std::sqrt(d) <= threshold * t_max) parent[Find(parent, int(f))] = Find(parent, int(g));
      }
    std::vector<int> copy_of_root(c.size(), -1);
    const int keep = Find(parent, 0);
    for (size_t f = 0; f < c.size(); ++f) {
      const int root = Find(parent, int(f));
      if (root == keep) continue;
      if (copy_of_root[root] < 0) {
        copy_of_root[root] = int(scene.vertex_count());
        for (std::vector<float>* a : {&scene.positions, &scene.normals, &scene.albedo})
          for (int x = 0; x < 3; ++x) a->push_back((*a)[3 * v + x]);
        scene.object_id.push_back(scene.object_id[v]);
        ++copies;
      }
      scene.triangles[c[f]] = uint32_t(copy_of_root[root]);
    }
  }
  return copies;
}

Status Write(const std::string& path, const BakeOptions& options, const BakeResult& bake) {
  PRT_ASSIGN_OR_RETURN(std::vector<uint8_t> bytes, WriteBakeToMemory(options, bake, options.compress));
  return WriteFileAtomically(path, std::string(bytes.begin(), bytes.end()));
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"side_copies: is splitting vertices whose one-sided limits disagree worth it?"};
  std::string input = "builtin:box-on-plane", output = "side-copies", env = "sky", values = "least-squares";
  size_t budget = 0;
  int rays = 1024;
  double threshold = 0.05;
  bool ground = false;
  app.add_option("input", input, "mesh or builtin:NAME")->capture_default_str();
  app.add_option("--budget", budget, "refine to this many triangles first (0: unrefined)");
  app.add_option("--rays", rays, "rays per vertex")->capture_default_str();
  app.add_option("--threshold", threshold, "limits closer than this (of the largest |t|) are one side")
      ->capture_default_str();
  app.add_option("--vertex-values", values, "point | least-squares, for both meshes")->capture_default_str();
  app.add_flag("--ground", ground, "add a ground plane");
  app.add_option("-o,--output", output, "writes OUTPUT-plain.prts and OUTPUT-copies.prts")
      ->capture_default_str();
  CLI11_PARSE(app, argc, argv);
  Result<Scene> scene = LoadScene(input);
  if (!scene.ok()) return std::fprintf(stderr, "side_copies: %s\n", scene.status().message().c_str()), 2;
  if (ground) AddGroundPlane(scene.value());
  BakeOptions options = DefaultBakeOptions(rays, budget);
  options.vertex_values = VertexValues::kPoint;
  options.source.input = input;
  Result<BakeResult> refined = RunBake(scene.value(), options);
  if (!refined.ok()) return std::fprintf(stderr, "side_copies: %s\n", refined.status().message().c_str()), 2;
  // The refined mesh as it is and split where its vertices' sides disagree, both traced again from
  // scratch, so that the copies are the only difference.
  Scene split = refined->scene;
  const size_t copies = SplitDisagreeingVertices(refined->context, refined->transfer, threshold, split);
  BakeOptions again = options;
  again.refine.reset();
  Result<BakeResult> plain = RunBake(refined->scene, again);
  if (!plain.ok()) return std::fprintf(stderr, "side_copies: %s\n", plain.status().message().c_str()), 2;
  Result<BakeResult> with_copies = RunBake(split, again);
  if (!with_copies.ok())
    return std::fprintf(stderr, "side_copies: %s\n", with_copies.status().message().c_str()), 2;
  Result<VertexValues> fit = ParseVertexValues(values);
  if (!fit.ok()) return std::fprintf(stderr, "side_copies: %s\n", fit.status().message().c_str()), 2;
  if (fit.value() == VertexValues::kLeastSquares)
    for (BakeResult* b : {&plain.value(), &with_copies.value()})
      FitVertexValues(b->context, b->scene, b->transfer, options.least_squares);
  for (const auto& [name, bake] :
       {std::pair{"plain", &plain.value()}, std::pair{"copies", &with_copies.value()}})
    if (Status s = Write(output + "-" + name + ".prts", options, *bake); !s.ok())
      return std::fprintf(stderr, "side_copies: %s\n", s.message().c_str()), 2;
  std::printf("%s\n", nlohmann::ordered_json{{"input", input},
                                             {"triangles", plain->scene.triangle_count()},
                                             {"vertices", plain->scene.vertex_count()},
                                             {"copies", copies},
                                             {"vertex_values", values},
                                             {"threshold", threshold}}
                          .dump()
                          .c_str());
  return 0;
}
