// prtbench: end-to-end benchmarks, each printing ratios measured in the same run.
//
//   prtbench throughput [--json]   our transfer stage against raw Embree rtcOccluded1 on the same rays,
//                                  and a bounce pass against rtcIntersect1 on them
//   prtbench scaling    [--json]   1 thread against 2 (and all) per stage
//   prtbench stages     [--json]   share of bake time per stage at 1024 rays per vertex
//   prtbench growth     [--json]   time and peak memory for 10k, 100k, 1M output triangles
//   prtbench loader     [--json]   .prts decode against Draco's decode of the same geometry
//   prtbench stream F   [--json]   a file fed to PrtsStreamReader in slices: first cluster, MB/s
//   prtbench convergence [--json]  error against the bake's converged answer per ray count, 1 thread
//
// Results and the machine they were measured on: docs/BENCHMARKS.md.
#include <draco/compression/decode.h>
#include <draco/compression/encode.h>
#include <draco/mesh/mesh.h>
#include <embree3/rtcore.h>
#include <spawn.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <tbb/global_control.h>
#include <tbb/info.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <CLI/CLI.hpp>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <optional>

#include "io/mesh_io.h"
#include "pipeline/bake.h"
#include "pipeline/compress/compress.h"
#include "pipeline/core/stopwatch.h"
#include "prts/reader.h"

extern char** environ;

namespace {

using namespace prt;
using nlohmann::ordered_json;
int ThreadCount() {
  return int(tbb::global_control::active_value(tbb::global_control::max_allowed_parallelism));
}

std::string DefaultMesh() {
  const std::filesystem::path bunny = std::filesystem::path(PRT_SOURCE_DIR) / "tests" / "data" / "bunny.obj";
  return std::filesystem::exists(bunny) ? bunny.string() : "builtin:sphere-on-plane";
}

// How a table names the scene.
std::string MeshName(const std::string& input, bool ground) { return ground ? input + " + ground" : input; }

Scene LoadOrDie(const std::string& input, bool ground) {
  Result<Scene> scene = LoadScene(input);
  if (!scene.ok()) {
    std::fprintf(stderr, "prtbench: %s\n", scene.status().message().c_str());
    std::exit(2);
  }
  if (ground) AddGroundPlane(scene.value());
  return std::move(scene).value();
}

void Emit(bool json, const ordered_json& j, const std::string& table) {
  if (json)
    std::printf("%s\n", j.dump(2).c_str());
  else
    std::printf("%s", table.c_str());
}

std::string Format(const char* fmt, auto... args) {
  char buf[512];
  std::snprintf(buf, sizeof buf, fmt, args...);
  return buf;
}

// ---- throughput ----------------------------------------------------------------------------------

// The rays the transfer stage casts, as a flat list: for every vertex, every direction of the set
// above its horizon, from the offset origin.
struct RayList {
  std::vector<float> org, dir;  // 3 floats per ray
  size_t size() const { return org.size() / 3; }
};

RayList TransferRays(const TransferContext& ctx, const Scene& scene) {
  RayList rays;
  const DirectionSet& d = ctx.directions;
  const PointSectors sectors = VertexSectors(scene, 0, ctx.ray_offset);
  for (size_t v = 0; v < scene.vertex_count(); ++v) {
    const float* p = &scene.positions[3 * v];
    const float* n = &scene.normals[3 * v];
    for (size_t j = 0; j < d.size(); ++j) {
      if (n[0] * d.x[j] + n[1] * d.y[j] + n[2] * d.z[j] <= 0) continue;
      float origin[3];
      RayOrigin(ctx, p, n, ViewOf(sectors, v), j, origin);
      rays.org.insert(rays.org.end(), origin, origin + 3);
      rays.dir.insert(rays.dir.end(), {d.x[j], d.y[j], d.z[j]});
    }
  }
  return rays;
}

// Raw Embree: its own device and scene with the flags RayScene uses, rtcOccluded1 per ray (or
// rtcIntersect1 when `nearest`, the query bounce passes make).
double RawEmbreeSeconds(const Scene& scene, const RayList& rays, bool nearest, size_t& hits) {
  RTCDevice device = rtcNewDevice("verbose=0");
  RTCScene rtc = rtcNewScene(device);
  rtcSetSceneFlags(rtc, RTC_SCENE_FLAG_ROBUST);
  rtcSetSceneBuildQuality(rtc, RTC_BUILD_QUALITY_HIGH);
  RTCGeometry geom = rtcNewGeometry(device, RTC_GEOMETRY_TYPE_TRIANGLE);
  auto* v = static_cast<float*>(
      rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, 12, scene.vertex_count()));
  auto* t = static_cast<uint32_t*>(
      rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, 12, scene.triangle_count()));
  std::copy(scene.positions.begin(), scene.positions.end(), v);
  std::copy(scene.triangles.begin(), scene.triangles.end(), t);
  rtcCommitGeometry(geom);
  rtcAttachGeometry(rtc, geom);
  rtcReleaseGeometry(geom);
  rtcCommitScene(rtc);
  std::atomic<size_t> occluded{0};
  Stopwatch clock;
  tbb::parallel_for(tbb::blocked_range<size_t>(0, rays.size(), 4096),
                    [&](const tbb::blocked_range<size_t>& r) {
                      RTCIntersectContext context;
                      rtcInitIntersectContext(&context);
                      size_t local = 0;
                      for (size_t i = r.begin(); i < r.end(); ++i) {
                        RTCRayHit rh;
                        RTCRay& ray = rh.ray;
                        ray.org_x = rays.org[3 * i];
                        ray.org_y = rays.org[3 * i + 1];
                        ray.org_z = rays.org[3 * i + 2];
                        ray.dir_x = rays.dir[3 * i];
                        ray.dir_y = rays.dir[3 * i + 1];
                        ray.dir_z = rays.dir[3 * i + 2];
                        ray.tnear = 0;
                        ray.tfar = INFINITY;
                        ray.time = 0;
                        ray.mask = UINT32_MAX;
                        ray.id = 0;
                        ray.flags = 0;
                        if (nearest) {
                          rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
                          rtcIntersect1(rtc, &context, &rh);
                          local += rh.hit.geomID != RTC_INVALID_GEOMETRY_ID;
                        } else {
                          rtcOccluded1(rtc, &context, &ray);
                          local += ray.tfar < 0;
                        }
                      }
                      occluded += local;
                    });
  const double seconds = clock.Seconds();
  hits = occluded;
  rtcReleaseScene(rtc);
  rtcReleaseDevice(device);
  return seconds;
}

int Throughput(const std::string& input, int rays_per_vertex, int repeats, bool json) {
  const Scene scene = LoadOrDie(input, false);
  Result<std::unique_ptr<RayScene>> rs = RayScene::Build(scene.positions, scene.triangles);
  if (!rs.ok()) return 2;
  TransferOptions o;
  o.rays = rays_per_vertex;
  const TransferContext ctx = MakeTransferContext(o, scene, rs->get());
  const RayList rays = TransferRays(ctx, scene);
  double ours = INFINITY, raw = INFINITY, bounce = INFINITY, raw_nearest = INFINITY;
  size_t cast = 0, hits = 0, bounce_cast = 0, nearest_hits = 0;
  const PointSectors sectors = VertexSectors(scene, 0, ctx.ray_offset);
  for (int r = 0; r < repeats; ++r) {
    Transfer transfer;
    Stopwatch clock;
    cast = ComputeTransfer(ctx, scene, 0, transfer);
    ours = std::min(ours, clock.Seconds());
    raw = std::min(raw, RawEmbreeSeconds(scene, rays, false, hits));
    // One bounce pass from this transfer: the same rays, nearest hits, the gather included.
    std::vector<float> next;
    Stopwatch pass;
    bounce_cast = BouncePass(ctx, *rs.value(), scene, sectors, transfer, next);
    bounce = std::min(bounce, pass.Seconds());
    raw_nearest = std::min(raw_nearest, RawEmbreeSeconds(scene, rays, true, nearest_hits));
  }
  const double ours_rate = double(cast) / ours / 1e6, raw_rate = double(rays.size()) / raw / 1e6;
  const double bounce_rate = double(bounce_cast) / bounce / 1e6,
               raw_nearest_rate = double(rays.size()) / raw_nearest / 1e6;
  ordered_json j = {{"mesh", input},
                    {"vertices", scene.vertex_count()},
                    {"triangles", scene.triangle_count()},
                    {"rays_per_vertex", rays_per_vertex},
                    {"rays", cast},
                    {"raw_rays", rays.size()},
                    {"occluded_fraction", double(hits) / double(std::max<size_t>(rays.size(), 1))},
                    {"threads", ThreadCount()},
                    {"raw_mrays_per_s", raw_rate},
                    {"transfer_mrays_per_s", ours_rate},
                    {"ratio", ours_rate / raw_rate},
                    {"raw_intersect_mrays_per_s", raw_nearest_rate},
                    {"bounce_mrays_per_s", bounce_rate},
                    {"bounce_ratio", bounce_rate / raw_nearest_rate}};
  Emit(json, j,
       Format("throughput on %s (%zu vertices, %zu triangles, %d rays/vertex, %d threads, best of %d)\n"
              "  raw Embree rtcOccluded1 : %8.2f Mrays/s (%zu rays)\n"
              "  transfer stage          : %8.2f Mrays/s (%zu rays, SH projection included)\n"
              "  ratio                   : %8.3f\n"
              "  raw Embree rtcIntersect1: %8.2f Mrays/s (%zu rays)\n"
              "  bounce pass             : %8.2f Mrays/s (%zu rays, interpolation and gather included)\n"
              "  ratio                   : %8.3f\n",
              input.c_str(), scene.vertex_count(), scene.triangle_count(), rays_per_vertex, ThreadCount(),
              repeats, raw_rate, rays.size(), ours_rate, cast, ours_rate / raw_rate, raw_nearest_rate,
              rays.size(), bounce_rate, bounce_cast, bounce_rate / raw_nearest_rate));
  return 0;
}

// ---- a full bake with timings ---------------------------------------------------------------------

struct TimedBake {
  std::map<std::string, double> seconds;
  std::vector<StageSpan> timeline;
  double wall = 0;  // the graph, from the first node's start to the last node's end
  size_t rays = 0, vertices = 0, triangles = 0, bytes = 0;
};

// The bake as prtbake runs it: the task graph with the .prts file written by its compression node
// (into a temporary file); exits on failure.
BakeResult BakeIntoTemporary(const Scene& input, BakeOptions o) {
  o.final_rays = false;
  std::unique_ptr<std::FILE, int (*)(std::FILE*)> file(std::tmpfile(), &std::fclose);
  o.output = file.get();
  Result<BakeResult> bake = RunBake(input, o);
  if (!bake.ok()) {
    std::fprintf(stderr, "prtbench: %s\n", bake.status().message().c_str());
    std::exit(2);
  }
  return std::move(bake).value();
}

TimedBake BakeAndWrite(const Scene& input, int rays, size_t budget) {
  const BakeResult bake = BakeIntoTemporary(input, DefaultBakeOptions(rays, budget));
  TimedBake out;
  out.seconds = bake.seconds;
  out.timeline = bake.timeline;
  out.wall = bake.wall_seconds;
  out.rays = bake.rays_cast;
  out.vertices = bake.scene.vertex_count();
  out.triangles = bake.scene.triangle_count();
  const CompressStats& compressed = bake.written;
  out.bytes = compressed.file_bytes;
  out.seconds["compress_prepare"] = compressed.seconds_prepare;
  out.seconds["compress_encoding_cpu"] = compressed.seconds_encoding;
  out.seconds["compress_writing"] = compressed.seconds_writing;
  return out;
}

double Get(const std::map<std::string, double>& m, const char* key) {
  const auto it = m.find(key);
  return it == m.end() ? 0.0 : it->second;
}

// Node durations and, inside refine and compress, their parts. Nodes can overlap, so these need not
// add up to the wall time; compress_encoding_cpu is summed over the workers that encode in parallel.
const char* kStages[] = {
    "bvh",   "connectivity", "transfer",         "refine_transfer",       "scoring",         "splitting",
    "queue", "compress",     "compress_prepare", "compress_encoding_cpu", "compress_writing"};

int Scaling(const std::string& input, bool ground, int rays, size_t budget, bool json) {
  const Scene scene = LoadOrDie(input, ground);
  const std::string mesh = MeshName(input, ground);
  const int all = tbb::info::default_concurrency();
  std::vector<int> counts = {1, 2};
  if (all > 2) counts.push_back(all);
  std::vector<TimedBake> runs;
  for (int threads : counts) {
    tbb::task_arena arena(threads);
    arena.execute([&] { runs.push_back(BakeAndWrite(scene, rays, budget)); });
  }
  ordered_json j = {{"mesh", mesh}, {"rays_per_vertex", rays}, {"budget", budget}};
  std::string table = Format("thread scaling: %s, %d rays/vertex, refined to %zu triangles\n  %-22s",
                             mesh.c_str(), rays, budget, "stage");
  for (int t : counts) table += Format("%9d thr", t);
  table += Format("  speedup (1 -> %d)\n", counts[1]);
  const auto row = [&](const std::string& name, auto value) {
    table += Format("  %-22s", name.c_str());
    ordered_json r;
    for (size_t i = 0; i < runs.size(); ++i) {
      table += Format("%11.3fs", value(runs[i]));
      r[std::to_string(counts[i]) + "_threads_s"] = value(runs[i]);
    }
    const double speedup = value(runs[1]) > 0 ? value(runs[0]) / value(runs[1]) : 0.0;
    r["speedup_2"] = speedup;
    table += Format("  %6.2fx\n", speedup);
    j["stages"][name] = r;
  };
  for (const char* stage : kStages) row(stage, [&](const TimedBake& b) { return Get(b.seconds, stage); });
  row("total (wall)", [&](const TimedBake& b) { return b.wall; });
  Emit(json, j, table);
  return 0;
}

int Stages(const std::string& input, bool ground, int rays, size_t budget, bool json) {
  const Scene scene = LoadOrDie(input, ground);
  const std::string mesh = MeshName(input, ground);
  const TimedBake b = BakeAndWrite(scene, rays, budget);
  const double tracing = Get(b.seconds, "transfer") + Get(b.seconds, "refine_transfer");
  const double total = b.wall;
  ordered_json j = {{"mesh", mesh},     {"rays_per_vertex", rays},
                    {"budget", budget}, {"triangles", b.triangles},
                    {"rays", b.rays},   {"total_s", total}};
  std::string table = Format("stage breakdown: %s refined to %zu triangles, %d rays/vertex, %d threads\n",
                             mesh.c_str(), b.triangles, rays, ThreadCount());
  for (const char* stage : kStages) {
    const double s = Get(b.seconds, stage);
    j["share"][stage] = s / total;
    table += Format("  %-22s %8.3f s  %5.1f%%\n", stage, s, 100 * s / total);
  }
  j["not_ray_casting_share"] = 1 - tracing / total;
  table += Format("  everything but ray casting: %.1f%% of %.3f s (the graph's wall time)\n",
                  100 * (1 - tracing / total), total);
  // The graph's nodes on one time line: which ran concurrently.
  double busy = 0;
  table += "  task graph (seconds since the bake began):\n";
  for (const StageSpan& span : b.timeline) {
    busy += span.end - span.start;
    j["timeline"].push_back({{"node", span.stage}, {"start_s", span.start}, {"end_s", span.end}});
    table += Format("    %-14s %8.3f -> %8.3f\n", span.stage.c_str(), span.start, span.end);
  }
  j["node_seconds_over_wall"] = busy / total;
  table += Format("  node time / wall time: %.3f (above 1: nodes overlapped)\n", busy / total);
  Emit(json, j, table);
  return 0;
}

// ---- convergence: error against the bake's own converged answer, per ray count -----------------

// e = RMS over vertices of |t_N - t_ref|_2 (every coefficient and channel) / RMS over vertices of
// |t_ref|'s constant terms; on one thread, the bake's transfer node timed apart from the fixed
// cost (loading, the BVH, the light's projection, compression and writing).
int Convergence(const std::string& input, int reference_rays, bool json) {
  tbb::task_arena one(1);
  one.execute([&] {
    const Stopwatch loading;
    const Scene scene = LoadOrDie(input, false);
    const double load_s = loading.Seconds();
    const auto bake = [&](int rays) {
      BakeOptions o = DefaultBakeOptions(rays);
      o.vertex_values = VertexValues::kPoint;
      o.environment = ProceduralSky();
      return BakeIntoTemporary(scene, o);
    };
    std::fprintf(stderr, "convergence: the reference at %d rays per vertex...\n", reference_rays);
    const BakeResult ref = bake(reference_rays);
    const size_t stride = ref.transfer.stride(), n = ref.scene.vertex_count();
    double dc = 0;
    for (size_t v = 0; v < n; ++v)
      for (int c = 0; c < ref.transfer.channels; ++c) {
        const double t0 = ref.transfer.vertex(v)[size_t(c) * size_t(ref.transfer.coeff_count())];
        dc += t0 * t0;
      }
    dc = std::sqrt(dc / double(n));
    ordered_json j = {{"mesh", input},
                      {"vertices", n},
                      {"lmax", ref.transfer.lmax},
                      {"reference_rays", reference_rays},
                      {"threads", 1},
                      {"rows", ordered_json::array()}};
    std::string table = Format(
        "convergence on %s (%zu vertices, lmax %d, shadowed, 1 thread; reference %d rays)\n"
        "  %6s %9s %10s %10s %10s\n",
        input.c_str(), n, ref.transfer.lmax, reference_rays, "rays", "e", "transfer s", "fixed s", "total s");
    std::vector<std::pair<double, double>> curve;  // (total s, e)
    for (int rays = 64; rays <= 4096; rays *= 2) {
      const BakeResult b = bake(rays);
      double sum = 0;
      for (size_t i = 0; i < n * stride; ++i) {
        const double d = double(b.transfer.coeffs[i]) - ref.transfer.coeffs[i];
        sum += d * d;
      }
      const double e = std::sqrt(sum / double(n)) / dc;
      const double transfer_s = Get(b.seconds, "transfer"), total_s = b.wall_seconds + load_s;
      curve.push_back({total_s, e});
      j["rows"].push_back({{"rays", rays},
                           {"e", e},
                           {"transfer_s", transfer_s},
                           {"fixed_s", total_s - transfer_s},
                           {"total_s", total_s}});
      table += Format("  %6d %8.3f%% %10.3f %10.3f %10.3f\n", rays, 100 * e, transfer_s, total_s - transfer_s,
                      total_s);
    }
    // CPU time to reach an error: log-log interpolation between the measured rows.
    for (const double target : {0.02, 0.01}) {
      double at = NAN;
      for (size_t i = 1; i < curve.size(); ++i)
        if (curve[i - 1].second >= target && curve[i].second <= target) {
          const double f =
              std::log(curve[i - 1].second / target) / std::log(curve[i - 1].second / curve[i].second);
          at = std::exp(std::log(curve[i - 1].first) + f * std::log(curve[i].first / curve[i - 1].first));
          break;
        }
      j[target == 0.02 ? "seconds_to_2_percent" : "seconds_to_1_percent"] = at;
      table += Format("  time to e = %.0f%%: %.3f s\n", 100 * target, at);
    }
    Emit(json, j, table);
  });
  return 0;
}

// ---- growth: each size in a child process, for its own peak memory -------------------------------

int GrowthOne(const std::string& input, int rays, size_t budget) {
  const Scene scene = LoadOrDie(input, true);
  Stopwatch clock;
  const TimedBake b = BakeAndWrite(scene, rays, budget);
  std::printf("%s\n", ordered_json{{"seconds", clock.Seconds()},
                                   {"triangles", b.triangles},
                                   {"vertices", b.vertices},
                                   {"bytes", b.bytes},
                                   {"rays", b.rays}}
                          .dump()
                          .c_str());
  return 0;
}

int Growth(const char* self, const std::string& input, int rays, bool json) {
  ordered_json j = {
      {"mesh", input + " + ground"}, {"rays_per_vertex", rays}, {"runs", ordered_json::array()}};
  std::string table = Format(
      "growth: %s + ground refined to N triangles, %d rays/vertex, one process per size\n"
      "  %10s %10s %9s %10s %14s %16s\n",
      input.c_str(), rays, "triangles", "vertices", "seconds", "peak MiB", "bytes/vertex",
      "s / (n log2 n) ns");
  for (size_t budget : {size_t(10000), size_t(100000), size_t(1000000)}) {
    int fds[2];
    if (pipe(fds) != 0) return 1;
    posix_spawn_file_actions_t actions;
    posix_spawn_file_actions_init(&actions);
    posix_spawn_file_actions_adddup2(&actions, fds[1], 1);
    posix_spawn_file_actions_addclose(&actions, fds[0]);
    const std::string b = std::to_string(budget), r = std::to_string(rays);
    const char* argv[] = {self,      "growth-one", "--mesh",  input.c_str(), "--rays",
                          r.c_str(), "--budget",   b.c_str(), nullptr};
    pid_t pid;
    if (posix_spawn(&pid, "/proc/self/exe", &actions, nullptr, const_cast<char**>(argv), environ) != 0)
      return 1;
    close(fds[1]);
    std::string out;
    char buf[4096];
    for (ssize_t n; (n = read(fds[0], buf, sizeof buf)) > 0;) out.append(buf, size_t(n));
    close(fds[0]);
    int status = 0;
    struct rusage usage {};
    wait4(pid, &status, 0, &usage);
    posix_spawn_file_actions_destroy(&actions);
    ordered_json run = ordered_json::parse(out, nullptr, false);
    if (run.is_discarded() || !WIFEXITED(status) || WEXITSTATUS(status) != 0) return 1;
    const double peak = double(usage.ru_maxrss) * 1024;  // KiB
    const double n = run["triangles"].get<double>();
    run["peak_bytes"] = peak;
    run["peak_bytes_per_vertex"] = peak / run["vertices"].get<double>();
    run["seconds_per_n_log_n_ns"] = run["seconds"].get<double>() / (n * std::log2(n)) * 1e9;
    table += Format("  %10.0f %10.0f %9.2f %10.1f %14.0f %16.3f\n", n, run["vertices"].get<double>(),
                    run["seconds"].get<double>(), peak / 1048576, run["peak_bytes_per_vertex"].get<double>(),
                    run["seconds_per_n_log_n_ns"].get<double>());
    j["runs"].push_back(run);
  }
  Emit(json, j, table);
  return 0;
}

// ---- loader ---------------------------------------------------------------------------------------

int Loader(const std::string& input, size_t budget, int repeats, bool json) {
  const Scene scene = LoadOrDie(input, true);
  Result<BakeResult> bake = RunBake(scene, DefaultBakeOptions(64, budget));
  if (!bake.ok()) return 2;
  Result<std::vector<uint8_t>> written =
      WritePrtsToMemory(bake->scene, bake->transfer, Metadata{}, CompressOptions{});
  if (!written.ok()) return 2;
  std::vector<uint8_t> bytes = std::move(written).value();
  Result<PrtsFile> file = PrtsFile::FromBorrowed(bytes);
  if (!file.ok()) return 2;
  const PrtsInfo& info = file->info();
  // Draco alone on the same payloads (geometry and SH), and on the geometry alone (the same
  // clusters re-encoded without the SH attributes).
  std::vector<std::vector<char>> geometry_only;
  for (uint32_t c = 0; c < info.clusters.size(); ++c) {
    Result<DecodedCluster> d = file->DecodeCluster(c);
    if (!d.ok()) return 2;
    draco::Mesh mesh;
    mesh.set_num_points(uint32_t(d->vertex_count()));
    for (size_t t = 0; t < d->triangle_count(); ++t)
      mesh.AddFace({draco::PointIndex(d->triangles[3 * t]), draco::PointIndex(d->triangles[3 * t + 1]),
                    draco::PointIndex(d->triangles[3 * t + 2])});
    for (auto [type, data] : {std::pair{draco::GeometryAttribute::POSITION, &d->positions},
                              std::pair{draco::GeometryAttribute::NORMAL, &d->normals}}) {
      draco::GeometryAttribute ga;
      ga.Init(type, nullptr, 3, draco::DT_FLOAT32, false, 12, 0);
      const int id = mesh.AddAttribute(ga, true, uint32_t(d->vertex_count()));
      for (size_t v = 0; v < d->vertex_count(); ++v)
        mesh.attribute(id)->SetAttributeValue(draco::AttributeValueIndex(uint32_t(v)), &(*data)[3 * v]);
    }
    draco::Encoder encoder;
    encoder.SetAttributeExplicitQuantization(draco::GeometryAttribute::POSITION,
                                             int(info.quant.position_bits), 3, info.quant.position_origin,
                                             info.quant.position_range);
    encoder.SetAttributeQuantization(draco::GeometryAttribute::NORMAL, int(info.quant.normal_bits));
    draco::EncoderBuffer buffer;
    if (!encoder.EncodeMeshToBuffer(mesh, &buffer).ok()) return 2;
    geometry_only.emplace_back(buffer.data(), buffer.data() + buffer.size());
  }
  const auto draco_decode = [&](const auto& payload) {
    draco::DecoderBuffer in;
    in.Init(reinterpret_cast<const char*>(payload.data()), payload.size());
    draco::Decoder decoder;
    return decoder.DecodeMeshFromBuffer(&in).ok();
  };
  double ours = INFINITY, draco_full = INFINITY, draco_geometry = INFINITY;
  for (int rep = 0; rep < repeats; ++rep) {
    Stopwatch clock;
    if (!file->DecodeAll(1).ok()) return 2;
    ours = std::min(ours, clock.Seconds());
    clock.Restart();
    for (size_t c = 0; c < info.clusters.size(); ++c)
      if (!draco_decode(file->Payload(info.cluster_chunk[c]))) return 2;
    draco_full = std::min(draco_full, clock.Seconds());
    clock.Restart();
    for (const auto& g : geometry_only)
      if (!draco_decode(g)) return 2;
    draco_geometry = std::min(draco_geometry, clock.Seconds());
  }
  const double v = double(info.meta.vertex_count);
  ordered_json j = {{"mesh", input + " + ground"},
                    {"vertices", info.meta.vertex_count},
                    {"clusters", info.clusters.size()},
                    {"file_bytes", bytes.size()},
                    {"prts_vertices_per_s", v / ours},
                    {"draco_same_payload_vertices_per_s", v / draco_full},
                    {"draco_geometry_only_vertices_per_s", v / draco_geometry},
                    {"overhead_vs_draco_same_payload", ours / draco_full - 1},
                    {"ratio_vs_draco_geometry_only", ours / draco_geometry}};
  Emit(json, j,
       Format(
           "loader: %s + ground refined to %zu triangles, %.0f vertices in %zu clusters, one thread, best of "
           "%d\n"
           "  prts (CRC, validation, Draco, dequantization): %6.2f Mvertices/s\n"
           "  Draco alone, same payloads (geometry + SH)   : %6.2f Mvertices/s -> the format adds %.1f%%\n"
           "  Draco alone, geometry without SH             : %6.2f Mvertices/s -> prts takes %.2fx as long\n",
           input.c_str(), budget, v, info.clusters.size(), repeats, v / ours / 1e6, v / draco_full / 1e6,
           100 * (ours / draco_full - 1), v / draco_geometry / 1e6, ours / draco_geometry));
  return 0;
}

// ---- stream ---------------------------------------------------------------------------------------

// A file as a runtime receives it: fed to PrtsStreamReader in slices, each cluster taken as soon as
// it is decoded. Time to the first cluster and throughput, decoded on the feeding thread (as the
// web viewer's page decodes) and on one worker.
int Stream(const std::string& path, size_t slice, int repeats, bool json) {
  const auto fail = [](const Status& s) {
    std::fprintf(stderr, "prtbench stream: error: %s\n", s.message().c_str());
    return s.exit_code();
  };
  std::ifstream in(path, std::ios::binary);
  const std::vector<uint8_t> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (!in.good() && !in.eof()) return fail(IoError(path + ": cannot read"));
  ordered_json j = {
      {"file", path}, {"bytes", bytes.size()}, {"slice_bytes", slice}, {"runs", ordered_json::array()}};
  std::string table;
  uint64_t vertices = 0;
  for (const unsigned workers : {0u, 1u}) {
    double first = INFINITY, total = INFINITY;
    for (int rep = 0; rep < repeats; ++rep) {
      PrtsStreamReader reader(workers);
      Stopwatch clock;
      double first_at = -1;
      uint64_t seen = 0;
      const auto take = [&]() -> Status {
        for (;;) {
          PRT_ASSIGN_OR_RETURN(std::optional<DecodedCluster> c, reader.Poll());
          if (!c) return Status::Ok();
          if (first_at < 0) first_at = clock.Seconds();
          seen += c->vertex_count();
        }
      };
      for (size_t at = 0; at < bytes.size(); at += slice) {
        if (Status s = reader.Feed({bytes.data() + at, std::min(slice, bytes.size() - at)}); !s.ok())
          return fail(s);
        if (Status s = take(); !s.ok()) return fail(s);
      }
      if (Status s = reader.Finish(); !s.ok()) return fail(s);
      while (!reader.done()) {
        Result<std::optional<DecodedCluster>> c = reader.Next();
        if (!c.ok()) return fail(c.status());
        if (!c.value()) break;
        if (first_at < 0) first_at = clock.Seconds();
        seen += c.value()->vertex_count();
      }
      first = std::min(first, first_at);
      total = std::min(total, clock.Seconds());
      vertices = seen;
    }
    j["runs"].push_back({{"decode_workers", workers},
                         {"first_cluster_s", first},
                         {"total_s", total},
                         {"mb_per_s", double(bytes.size()) / total / 1e6},
                         {"vertices_per_s", double(vertices) / total}});
    table += Format("  %-28s first cluster %8.2f ms, all %8.1f ms: %7.1f MB/s, %6.2f Mvertices/s\n",
                    workers ? "1 decoding worker" : "decoded on the feeding thread", 1e3 * first, 1e3 * total,
                    double(bytes.size()) / total / 1e6, double(vertices) / total / 1e6);
  }
  j["vertices"] = vertices;
  Emit(json, j,
       Format("stream: %s, %zu bytes, %llu vertices, fed in %zu-byte slices, best of %d\n", path.c_str(),
              bytes.size(), static_cast<unsigned long long>(vertices), slice, repeats) +
           table);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"prtbench: end-to-end benchmarks of prtbake (results: docs/BENCHMARKS.md)"};
  app.require_subcommand(1);
  std::string mesh = DefaultMesh();
  int rays = 1024, repeats = 3, threads = 0;
  size_t budget = 30000;
  bool json = false, no_ground = false;
  // Defaults differ per subcommand; they are applied after parsing to the options not given.
  std::map<CLI::App*, std::pair<int, size_t>> defaults;
  const auto common = [&](CLI::App* c, int default_rays, size_t default_budget) {
    defaults[c] = {default_rays, default_budget};
    c->add_option("--mesh", mesh, "input mesh")->capture_default_str();
    c->add_option("--rays", rays, "rays per vertex (default " + std::to_string(default_rays) + ")");
    c->add_option("--budget", budget,
                  "refine to this many triangles (default " + std::to_string(default_budget) + ")");
    c->add_option("--threads", threads, "threads (0: all)");
    c->add_flag("--json", json, "print one JSON object");
  };
  CLI::App* throughput = app.add_subcommand("throughput", "transfer stage vs raw Embree on the same rays");
  common(throughput, 1024, 0);
  throughput->add_option("--repeats", repeats, "best of N")->capture_default_str();
  CLI::App* scaling = app.add_subcommand("scaling", "1 vs 2 (and all) threads, per stage");
  common(scaling, 1024, 30000);
  CLI::App* stages = app.add_subcommand("stages", "share of bake time per stage");
  common(stages, 1024, 30000);
  for (CLI::App* c : {scaling, stages})
    c->add_flag("--no-ground", no_ground, "bake the mesh as it is (default: with a ground plane under it)");
  CLI::App* growth = app.add_subcommand("growth", "time and peak memory for 10k, 100k, 1M triangles");
  common(growth, 64, 0);
  CLI::App* growth_one = app.add_subcommand("growth-one", "one growth run (used by growth)");
  common(growth_one, 64, 10000);
  growth_one->group("");
  CLI::App* convergence = app.add_subcommand(
      "convergence", "error against the bake's own converged answer, 64 to 4096 rays, 1 thread");
  int reference_rays = 32768;
  convergence->add_option("--mesh", mesh, "input mesh")->capture_default_str();
  convergence->add_option("--reference-rays", reference_rays, "the converged answer's rays per vertex")
      ->check(CLI::Range(4096, 1048576))
      ->capture_default_str();
  convergence->add_flag("--json", json, "print one JSON object");
  CLI::App* loader = app.add_subcommand("loader", ".prts decode vs Draco decode");
  common(loader, 64, 200000);
  loader->add_option("--repeats", repeats, "best of N")->capture_default_str();
  CLI::App* stream =
      app.add_subcommand("stream", "a .prts fed to PrtsStreamReader in slices: first cluster, MB/s");
  std::string stream_file;
  size_t slice = 65536;
  stream->add_option("file", stream_file, ".prts file")->required()->check(CLI::ExistingFile);
  stream->add_option("--slice", slice, "bytes per Feed")
      ->check(CLI::Range(size_t(1), size_t(1) << 30))
      ->capture_default_str();
  stream->add_option("--repeats", repeats, "best of N")->capture_default_str();
  stream->add_flag("--json", json, "print one JSON object");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? 0 : 2;
  }
  for (const auto& [cmd, d] : defaults)
    if (*cmd) {
      if (!cmd->count("--rays")) rays = d.first;
      if (!cmd->count("--budget")) budget = d.second;
    }
  tbb::global_control limit(tbb::global_control::max_allowed_parallelism,
                            threads > 0 ? size_t(threads) : size_t(tbb::info::default_concurrency()));
  if (*throughput) return Throughput(mesh, rays, repeats, json);
  if (*scaling) return Scaling(mesh, !no_ground, rays, budget, json);
  if (*stages) return Stages(mesh, !no_ground, rays, budget, json);
  if (*growth) return Growth(argv[0], mesh, rays, json);
  if (*growth_one) return GrowthOne(mesh, rays, budget);
  if (*convergence) return Convergence(mesh, reference_rays, json);
  if (*stream) return Stream(stream_file, slice, repeats, json);
  return Loader(mesh, budget, repeats, json);
}
