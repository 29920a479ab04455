// BuildScene's phases (mesh_io.h), each a function of its own so that it can be tested alone:
// check the soup, drop degenerate faces, compute the normals a file does not give (creases kept),
// then weld corners into vertices.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "io/mesh_io.h"

namespace prt {

// Fails, naming `source`, unless every position, normal and colour is finite and every corner's
// position and normal index is in range.
Status CheckRawMesh(const RawMesh& mesh, const std::string& source);

// The faces worth keeping: not repeating an index, and with an area not negligible against their
// longest edge (twice the area > 1e-12 times its squared length). face[i] is the raw face id of
// kept face i; normal[3 i ..] its unnormalised normal, whose length is twice its area.
struct KeptFaces {
  std::vector<uint32_t> face;
  std::vector<double> normal;
  size_t size() const { return face.size(); }
};
KeptFaces KeepNondegenerateFaces(const RawMesh& mesh);

// Every corner's unit normal. A file's own normal is kept as given (normalised). Where the file
// gives none (or a zero one), the corner's normal is the area-weighted sum of the kept faces
// around its position that lie within `crease_degrees` of the corner's face: smooth across gentle
// edges, split at sharp ones, in time linear in the valence for smooth positions (all faces
// within half the crease angle of their mean: every corner there gets the sum of all of them).
class CornerNormals {
 public:
  CornerNormals(const RawMesh& mesh, const KeptFaces& kept, float crease_degrees);
  // The unit normal of corner k (0..2) of kept face i.
  void Normal(size_t i, int k, float out[3]) const;

 private:
  const RawMesh& mesh_;
  const KeptFaces& kept_;
  const bool computed_;
  const double crease_cos_;
  std::vector<uint32_t> start_, incident_;  // kept faces around each position (CSR)
  std::vector<uint8_t> smooth_;             // per position: all its faces within half the crease angle
  std::vector<double> smooth_sum_;          // per position: the sum of its faces' normals
};

// One vertex per distinct (position, normal, albedo, object, and kept texture coordinate and
// material), numbered in order of first use, fed corner by corner (compared with ==, so +0 and -0
// merge; only corners at one position can merge, so each position keeps a short chain of its
// vertices).
class VertexWelder {
 public:
  VertexWelder(const RawMesh& mesh, Scene& scene);
  // Appends to scene.triangles the vertex of a corner at raw position `position` with
  // `attributes` (nx ny nz r g b) of object `object`, made if it is new.
  // `specular` (4 floats, or null) joins the vertex's identity when the scene has one, and so do
  // `lightmap` coordinates (2 floats, or null).
  void AddCorner(uint32_t position, const float attributes[6], uint32_t object, const float* uv = nullptr,
                 uint32_t material = 0, const float* specular = nullptr, const float* lightmap = nullptr);

 private:
  const RawMesh& mesh_;
  Scene& scene_;
  std::vector<uint32_t> first_vertex_, next_vertex_;
};

// Keeps only the materials some vertex uses and the images those use, numbered in order of first
// use, and renumbers the vertices' materials: a bake carries no material no surface shows.
void DropUnusedMaterials(Scene& scene);

}  // namespace prt
