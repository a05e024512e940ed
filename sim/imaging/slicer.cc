#include "sim/imaging/slicer.h"

#include <array>
#include <cassert>
#include <algorithm>
#include <cmath>

namespace usvs::sim {

// The image plane as a change of frame: p_S = R^T (p_O - t); height above the plane = p_S.z.
// The height is one expression, used by to_probe too, so that a vertex is above or below the
// plane by the same bits wherever it is classified (a mat-vec product could round differently).
struct MeshSlicer::Plane {
  Eigen::Matrix3d R_SO;  // R^T
  Eigen::Vector3d t_OS;  // probe origin in the object frame
  double height(const Eigen::Vector3d& p_O) const { return R_SO.row(2).dot(p_O - t_OS); }
  Eigen::Vector3d to_probe(const Eigen::Vector3d& p_O) const {
    const Eigen::Vector3d d = p_O - t_OS;
    return {R_SO.row(0).dot(d), R_SO.row(1).dot(d), height(p_O)};
  }
};

namespace {

// Crossing of the edge from `above` (height >= 0) to `below` (height < 0), interpolated from the
// upper end so that both faces sharing the edge compute the same point bit for bit.
Eigen::Vector2d crossing(const Eigen::Vector3d& above, const Eigen::Vector3d& below) {
  const double t = above.z() / (above.z() - below.z());
  return (above + t * (below - above)).head<2>();
}

// Room reserved for a contour of unknown length (a tracked one reserves its last length).
constexpr size_t kTypicalSegments = 256;

}  // namespace

int PlaneSection::segment_count() const {
  int n = 0;
  for (const auto& c : contours) n += static_cast<int>(c.points.size());
  return n;
}

MeshSlicer::MeshSlicer(const SlicingMesh& mesh) : mesh_(mesh), tree_(mesh) {}

bool MeshSlicer::straddles(const Plane& plane, int face) const {
  const auto& f = mesh_.faces()[face];
  const auto& v = mesh_.vertices();
  const bool a = plane.height(v[f[0]]) >= 0, b = plane.height(v[f[1]]) >= 0,
             c = plane.height(v[f[2]]) >= 0;
  return !(a == b && b == c);
}

void MeshSlicer::walk_contour(const Plane& plane, int seed, size_t expected_segments,
                              PlaneSection& out) const {
  servo::Contour contour;
  std::vector<int> faces;
  contour.points.reserve(expected_segments);
  contour.normals.reserve(expected_segments);
  faces.reserve(expected_segments);
  const auto& v = mesh_.vertices();

  // The entry edge of the current face, from its vertex `up` (height >= 0) to `down`. Consecutive
  // faces share it, so each step transforms only the face's third vertex.
  const auto& s = mesh_.faces()[seed];
  const std::array<Eigen::Vector3d, 3> p = {plane.to_probe(v[s[0]]), plane.to_probe(v[s[1]]),
                                            plane.to_probe(v[s[2]])};
  int entry = 0;  // exists: the seed straddles the plane by the same height test
  while (entry < 2 && !(p[entry].z() >= 0 && p[(entry + 1) % 3].z() < 0)) ++entry;
  int down = s[(entry + 1) % 3];
  Eigen::Vector3d p_up = p[entry], p_down = p[(entry + 1) % 3];

  int face = seed;
  // A closed 2-manifold bounds the walk; the cap only guards against a corrupted mesh.
  for (int steps = 0; steps <= mesh_.face_count(); ++steps) {
    contour.points.push_back(crossing(p_up, p_down));
    contour.normals.push_back(plane.R_SO * mesh_.face_normal(face));
    faces.push_back(face);
    // Counter-clockwise, the face runs up -> down -> third. It leaves through down -> third
    // when the third vertex is above the plane, else through third -> up; the next face enters
    // through the same edge the other way round.
    const auto& f = mesh_.faces()[face];
    const int k = f[0] == down ? 0 : f[1] == down ? 1 : 2;
    const int third = f[(k + 1) % 3];
    const Eigen::Vector3d p_third = plane.to_probe(v[third]);
    int exit = k;
    if (p_third.z() >= 0) {
      p_up = p_third;
    } else {
      exit = (k + 1) % 3;
      down = third;
      p_down = p_third;
    }
    face = mesh_.neighbor(face, exit);
    if (face == seed) break;
  }
  out.contours.push_back(std::move(contour));
  out.faces.push_back(std::move(faces));
}

PlaneSection MeshSlicer::slice(const Eigen::Isometry3d& X_OS) const {
  const Plane plane{X_OS.linear().transpose(), X_OS.translation()};
  const std::vector<int> candidates =
      tree_.faces_meeting_plane(X_OS.translation(), X_OS.linear().col(2));
  std::vector<char> walked(candidates.size(), 0);
  PlaneSection out;
  for (size_t k = 0; k < candidates.size(); ++k) {
    if (walked[k] || !straddles(plane, candidates[k])) continue;
    walk_contour(plane, candidates[k], kTypicalSegments, out);
    // Every straddling face lies on exactly one contour: mark this contour's faces as done.
    for (int face : out.faces.back()) {
      const auto it = std::lower_bound(candidates.begin(), candidates.end(), face);
      if (it != candidates.end() && *it == face) walked[it - candidates.begin()] = 1;
    }
  }
  return out;
}

int MeshSlicer::descend_to_plane(const Plane& plane, int face) const {
  const auto& v = mesh_.vertices();
  // Distance of a face to the plane, ordered by its closest vertex, then by the sum over its
  // vertices: the second key breaks the ties within the fan of faces around one closest vertex,
  // and a strictly decreasing key can never cycle.
  auto key = [&](int fi) {
    const auto& f = mesh_.faces()[fi];
    const double a = std::abs(plane.height(v[f[0]])), b = std::abs(plane.height(v[f[1]])),
                 c = std::abs(plane.height(v[f[2]]));
    return std::pair{std::min({a, b, c}), a + b + c};
  };
  for (auto here = key(face); !straddles(plane, face);) {
    int best = -1;
    auto best_key = here;
    for (int k = 0; k < 3; ++k) {
      const int n = mesh_.neighbor(face, k);
      if (straddles(plane, n)) return n;
      const auto n_key = key(n);
      if (n_key < best_key) best = n, best_key = n_key;
    }
    // No neighbour is closer: a local extremum of the height; the caller slices afresh.
    if (best < 0) return -1;
    face = best;
    here = best_key;
  }
  return face;
}

PlaneSection MeshSlicer::slice_near(const Eigen::Isometry3d& X_OS,
                                    const ContourFaces& previous) const {
  if (previous.empty()) return slice(X_OS);
  const Plane plane{X_OS.linear().transpose(), X_OS.translation()};
  PlaneSection out;
  for (const auto& faces : previous) {
    const int seed = descend_to_plane(plane, faces.front());
    if (seed < 0) return slice(X_OS);
    // Two previous contours may have merged into one: skip a seed already on a walked contour.
    bool seen = false;
    for (const auto& walked : out.faces)
      if (std::find(walked.begin(), walked.end(), seed) != walked.end()) seen = true;
    if (!seen) walk_contour(plane, seed, faces.size() + faces.size() / 8 + 8, out);
  }
  return out;
}

bool MeshSlicer::crosses_elsewhere_in_view(const Eigen::Isometry3d& X_OS, const PlaneSection& section,
                                           const ProbeGeometry& probe) const {
  const Plane plane{X_OS.linear().transpose(), X_OS.translation()};
  // The section's faces marked in a per-thread table of one byte per face, set here and cleared on
  // the way out: a lookup is one load, where a sorted list cost a sort and a binary search per
  // straddling face (most of this call on a whole-section window). The slicer stays shared and
  // read-only; each thread has its own table.
  thread_local std::vector<char> on_section;
  if (on_section.size() < mesh_.faces().size()) on_section.assign(mesh_.faces().size(), 0);
  for (const auto& faces : section.faces)
    for (int face : faces) {
      assert(face >= 0 && static_cast<std::size_t>(face) < on_section.size());
      on_section[face] = 1;
    }
  struct Unmark {
    const PlaneSection& section;
    std::vector<char>& marks;
    ~Unmark() {
      for (const auto& faces : section.faces)
        for (int face : faces) marks[face] = 0;
    }
  } unmark{section, on_section};
  const FaceTree::PlaneWindow window{X_OS.translation(), X_OS.linear().col(2), X_OS.linear().col(0),
                                     X_OS.linear().col(1), -0.5 * probe.width, 0.5 * probe.width, 0, probe.depth};
  const auto& v = mesh_.vertices();
  return tree_.find_face_near_window(window, [&](int face) {
    if (on_section[face] || !straddles(plane, face)) return false;
    // The face's crossing: the two points where its edges from above (height >= 0) to below meet
    // the plane, computed as walk_contour computes them.
    const auto& f = mesh_.faces()[face];
    const std::array<Eigen::Vector3d, 3> p = {plane.to_probe(v[f[0]]), plane.to_probe(v[f[1]]), plane.to_probe(v[f[2]])};
    std::array<Eigen::Vector2d, 2> ends;
    int found = 0;
    for (int k = 0; k < 3 && found < 2; ++k) {
      const Eigen::Vector3d &a = p[k], &b = p[(k + 1) % 3];
      if ((a.z() >= 0) != (b.z() >= 0)) ends[found++] = a.z() >= 0 ? crossing(a, b) : crossing(b, a);
    }
    return found == 2 && segment_meets_view(ends[0], ends[1], probe);
  });
}

}  // namespace usvs::sim
