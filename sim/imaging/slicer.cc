#include "sim/imaging/slicer.h"

#include <array>
#include <atomic>
#include <cassert>
#include <algorithm>
#include <cmath>
#include <cstdint>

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

double mean_edge_length(const SlicingMesh& mesh) {
  const auto& v = mesh.vertices();
  double sum = 0;
  for (const auto& f : mesh.faces()) sum += (v[f[1]] - v[f[0]]).norm() + (v[f[2]] - v[f[1]]).norm() + (v[f[0]] - v[f[2]]).norm();
  return mesh.face_count() > 0 ? sum / (3.0 * mesh.face_count()) : 0;
}

std::uint64_t next_slicer_id() {
  static std::atomic<std::uint64_t> last{0};
  return ++last;
}

}  // namespace

int PlaneSection::segment_count() const {
  int n = 0;
  for (const auto& c : contours) n += static_cast<int>(c.points.size());
  return n;
}

MeshSlicer::MeshSlicer(const SlicingMesh& mesh) : mesh_(mesh), tree_(mesh), mean_edge_(mean_edge_length(mesh)), id_(next_slicer_id()) {}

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

namespace {

// The section's faces marked in a per-thread table of one byte per face, set on construction and
// cleared on destruction: a lookup is one load, where a sorted list cost a sort and a binary
// search per candidate face. The slicer stays shared and read-only; each thread has its own table.
class SectionMarks {
 public:
  SectionMarks(const PlaneSection& section, std::size_t face_count) : section_(section), marks_(table()) {
    if (marks_.size() < face_count) marks_.assign(face_count, 0);
    for (const auto& faces : section_.faces)
      for (int face : faces) {
        assert(face >= 0 && static_cast<std::size_t>(face) < marks_.size());
        marks_[face] = 1;
      }
  }
  ~SectionMarks() {
    for (const auto& faces : section_.faces)
      for (int face : faces) marks_[face] = 0;
  }
  SectionMarks(const SectionMarks&) = delete;
  SectionMarks& operator=(const SectionMarks&) = delete;
  bool operator[](int face) const { return marks_[face]; }

 private:
  static std::vector<char>& table() {
    thread_local std::vector<char> marks;
    return marks;
  }
  const PlaneSection& section_;
  std::vector<char>& marks_;
};

// The field of view of X_OS as a window of its plane, grown by `margin` in the plane and out of it.
FaceTree::PlaneWindow view_window(const Eigen::Isometry3d& X_OS, const ProbeGeometry& probe, double margin) {
  return {X_OS.translation(), X_OS.linear().col(2), X_OS.linear().col(0), X_OS.linear().col(1),
          -0.5 * probe.width - margin, 0.5 * probe.width + margin, -margin, probe.depth + margin, margin};
}

// The field of view's corners in the probe frame.
std::array<Eigen::Vector3d, 4> view_corners(const ProbeGeometry& probe) {
  return {Eigen::Vector3d(-0.5 * probe.width, 0, 0), Eigen::Vector3d(0.5 * probe.width, 0, 0),
          Eigen::Vector3d(-0.5 * probe.width, probe.depth, 0), Eigen::Vector3d(0.5 * probe.width, probe.depth, 0)};
}

// NearbyFaces' bands 1 .. kBands - 1 hold clearances in [(b - 1) w, b w), the last one up to
// the reach.
double nearby_band_width(double reach) { return reach / (NearbyFaces::kBands - 1); }

// The gathered vertices' places in NearbyFaces::points_: a per-thread table of one int per mesh
// vertex, -1 where not gathered, set for one gather and reset by the destructor.
class PointPlaces {
 public:
  explicit PointPlaces(std::size_t vertex_count) : places_(table()) {
    if (places_.size() < vertex_count) places_.assign(vertex_count, -1);
  }
  ~PointPlaces() {
    for (int vertex : set_) places_[vertex] = -1;
  }
  PointPlaces(const PointPlaces&) = delete;
  PointPlaces& operator=(const PointPlaces&) = delete;
  // The vertex's place, or -1; place() records a new one.
  int operator[](int vertex) const { return places_[vertex]; }
  void place(int vertex, int at) {
    places_[vertex] = at;
    set_.push_back(vertex);
  }

 private:
  static std::vector<int>& table() {
    thread_local std::vector<int> places;
    return places;
  }
  std::vector<int>& places_;
  std::vector<int> set_;
};

}  // namespace

bool MeshSlicer::crosses_in_view(const Plane& plane, int face, const ProbeGeometry& probe) const {
  if (!straddles(plane, face)) return false;
  // The face's crossing: the two points where its edges from above (height >= 0) to below meet
  // the plane, computed as walk_contour computes them.
  const auto& v = mesh_.vertices();
  const auto& f = mesh_.faces()[face];
  const std::array<Eigen::Vector3d, 3> p = {plane.to_probe(v[f[0]]), plane.to_probe(v[f[1]]), plane.to_probe(v[f[2]])};
  std::array<Eigen::Vector2d, 2> ends;
  int found = 0;
  for (int k = 0; k < 3 && found < 2; ++k) {
    const Eigen::Vector3d &a = p[k], &b = p[(k + 1) % 3];
    if ((a.z() >= 0) != (b.z() >= 0)) ends[found++] = a.z() >= 0 ? crossing(a, b) : crossing(b, a);
  }
  return found == 2 && segment_meets_view(ends[0], ends[1], probe);
}

bool MeshSlicer::crosses_elsewhere_in_view(const Eigen::Isometry3d& X_OS, const PlaneSection& section,
                                           const ProbeGeometry& probe) const {
  const Plane plane{X_OS.linear().transpose(), X_OS.translation()};
  const SectionMarks on_section(section, mesh_.faces().size());
  return tree_.find_face_near_window(view_window(X_OS, probe, 0), [&](int face) {
    return !on_section[face] && crosses_in_view(plane, face, probe);
  });
}

void MeshSlicer::gather_nearby(const Eigen::Isometry3d& X_OS, const ProbeGeometry& probe, NearbyFaces& nearby) const {
  const double reach = nearby_reach();
  const Plane plane{X_OS.linear().transpose(), X_OS.translation()};
  const auto& v = mesh_.vertices();
  struct Found {
    int face, band;
  };
  std::vector<Found> found;
  std::array<int, NearbyFaces::kBands + 1> band_begin{};
  tree_.find_face_near_window(view_window(X_OS, probe, reach), [&](int face) {
    const auto& f = mesh_.faces()[face];
    const double a = plane.height(v[f[0]]), b = plane.height(v[f[1]]), c = plane.height(v[f[2]]);
    const double low = std::min({a, b, c}), high = std::max({a, b, c});
    const double clearance = low > 0 ? low : high < 0 ? -high : 0.0;
    // A face wholly farther than the reach from the plane misses the region (with a relative
    // 1e-9 to spare: the region's test of a corner at the reach rounds too).
    if (clearance > reach * (1 + 1e-9)) return false;
    const int band =
        clearance == 0 ? 0 : std::min(NearbyFaces::kBands - 1, 1 + static_cast<int>(clearance / nearby_band_width(reach)));
    found.push_back({face, band});
    ++band_begin[band + 1];
    return false;
  });
  // Faces by band (a stable counting sort), their vertices numbered in the same order, so that
  // the bands a call reads use a prefix of the points.
  for (int b = 1; b <= NearbyFaces::kBands; ++b) band_begin[b] += band_begin[b - 1];
  nearby.band_begin_ = band_begin;
  nearby.faces_.resize(found.size());
  for (const Found& f : found) nearby.faces_[band_begin[f.band]++].index = f.face;
  nearby.points_.clear();
  double radius = 0;
  PointPlaces places(v.size());
  for (int b = 0; b < NearbyFaces::kBands; ++b) {
    for (int i = nearby.band_begin_[b]; i < nearby.band_begin_[b + 1]; ++i) {
      NearbyFaces::Face& held = nearby.faces_[i];
      for (int k = 0; k < 3; ++k) {
        const int vertex = mesh_.faces()[held.index][k];
        if (places[vertex] < 0) {
          places.place(vertex, static_cast<int>(nearby.points_.size()));
          nearby.points_.push_back((v[vertex] - X_OS.translation()).cast<float>());
          radius = std::max(radius, (v[vertex] - X_OS.translation()).norm());
        }
        held.corners[k] = places[vertex];
      }
    }
    nearby.band_points_end_[b] = static_cast<int>(nearby.points_.size());
  }
  nearby.radius_ = radius;
  nearby.heights_.resize(nearby.points_.size());
  nearby.slicer_id_ = id_;
  nearby.X_OS_ = X_OS;
  nearby.probe_ = probe;
  ++nearby.gathers_;
}

bool MeshSlicer::crosses_elsewhere_in_view(const Eigen::Isometry3d& X_OS, const PlaneSection& section,
                                           const ProbeGeometry& probe, NearbyFaces& nearby) const {
  const std::array<Eigen::Vector3d, 4> corners = view_corners(probe);
  // The field of view inside the gathered region: its four corners in the box of the region.
  const auto view_inside_region = [&] {
    const Eigen::Isometry3d X_S0S = nearby.X_OS_.inverse() * X_OS;
    const double reach = nearby_reach(), half_width = 0.5 * nearby.probe_.width;
    for (const Eigen::Vector3d& corner : corners) {
      const Eigen::Vector3d p = X_S0S * corner;
      if (std::abs(p.x()) > half_width + reach || p.y() < -reach || p.y() > nearby.probe_.depth + reach ||
          std::abs(p.z()) > reach)
        return false;
    }
    return true;
  };
  // How far a corner of the field of view moved since the last call.
  double motion = 0;
  for (const Eigen::Vector3d& corner : corners) motion = std::max(motion, (X_OS * corner - nearby.X_previous_ * corner).norm());
  const bool slow = nearby.seen_ && motion * NearbyFaces::kImagesPerGather <= nearby_reach();
  nearby.seen_ = true;
  nearby.X_previous_ = X_OS;
  if (nearby.slicer_id_ != id_ || !view_inside_region()) {
    if (!slow) {
      nearby.slicer_id_ = 0;
      ++nearby.images_from_tree_;
      return crosses_elsewhere_in_view(X_OS, section, probe);
    }
    gather_nearby(X_OS, probe, nearby);
  }
  ++nearby.images_from_faces_;
  // The bands whose clearance can be within the drift (outwards, past its double rounding).
  const Eigen::Vector3d n = X_OS.linear().col(2);
  const double offset = n.dot(nearby.X_OS_.translation() - X_OS.translation());
  const double drift = (std::abs(offset) + (n - nearby.X_OS_.linear().col(2)).norm() * nearby.radius_) * (1 + 1e-9) + 1e-12;
  const double band_width = nearby_band_width(nearby_reach());
  int scanned_bands = 1;  // band b >= 1 holds clearances from (b - 1) band_width
  while (scanned_bands < NearbyFaces::kBands && (scanned_bands - 1) * band_width <= drift) ++scanned_bands;
  if (scanned_bands < NearbyFaces::kBands) ++nearby.images_pruned_;
  // Heights in float, n . (p - o0) + n . (o0 - o): each off the double height by a few float
  // roundings (a relative 6e-8 each) of terms up to |p - o0| + |o0 - o|, at most 5e-7 of that in
  // all; `slack` is eight times that bound, so that a face the double test finds straddling is
  // never skipped.
  const Eigen::Vector3f n_f = n.cast<float>();
  const float offset_f = static_cast<float>(offset);
  const float slack = 4e-6f * static_cast<float>(nearby.radius_ + std::abs(offset)) + 1e-9f;
  float* heights = nearby.heights_.data();
  const int point_count = nearby.band_points_end_[scanned_bands - 1];
  for (int k = 0; k < point_count; ++k) heights[k] = n_f.dot(nearby.points_[k]) + offset_f;
  const Plane plane{X_OS.linear().transpose(), X_OS.translation()};
  const SectionMarks on_section(section, mesh_.faces().size());
  const int face_count = nearby.band_begin_[scanned_bands];
  for (int i = 0; i < face_count; ++i) {
    const NearbyFaces::Face& face = nearby.faces_[i];
    const float a = heights[face.corners[0]], b = heights[face.corners[1]], c = heights[face.corners[2]];
    if (std::min({a, b, c}) > slack || std::max({a, b, c}) < -slack) continue;
    if (!on_section[face.index] && crosses_in_view(plane, face.index, probe)) return true;
  }
  return false;
}

}  // namespace usvs::sim
