// Sensing cost per frame: cutting an ellipsoid mesh with the probe's image plane and measuring the
// section (moments, features, interaction matrix), against CGAL's Polygon_mesh_slicer.
//
//   BM_SliceFull/<faces>             MeshSlicer::slice (AABB-seeded full cut)
//   BM_SliceTracked/<faces>          MeshSlicer::slice_near from the previous frame's cut
//   BM_MomentsAndL/<faces>           servo::measure_section on a precomputed section
//   BM_FullSensing/<faces>           slice_near + measure_section: one servo frame
//   BM_ImageSensing/<faces>          what the loop does per image plane: slice_near, the check for
//                                    another component in view, the components in view, measure_section
//   BM_TriplaneSensing/<faces>       the same for a triplane probe's three planes (probe.planes)
//   BM_PolarSensing/<faces>          slice_near + 360-ray polar sampling + moments and L of the
//                                    sampled polygon: the model-free frame without its estimator
//   BM_CgalPolygonMeshSlicer/<faces> CGAL::Polygon_mesh_slicer (own AABB tree, built once)
//   BM_VtkPlaneCutter/<faces>        vtkPlaneCutter, only when VTK's headers are found
//   BM_LoadAndIndex/<faces>          a binary STL of a kidney read, welded, validated, and its
//                                    face tree built: the start-up a CT-sized mesh costs, by stage
//
// usvs's own benchmarks run up to 2 million faces (a CT-sized organ); the library comparisons
// stop at 500k, to keep the run short.
//
// Every cutting benchmark runs through the same closed trajectory of kPoses probe poses around a
// realistic, off-centre and tilted probe pose; consecutive poses differ by a small body twist
// (about 0.2 mm and 0.005 rad, reported as step_mm / step_mrad), as between two servo frames.
// Meshes, slicers and CGAL structures are built once per size, lazily, outside the timed loops.
#include <benchmark/benchmark.h>

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Polygon_mesh_slicer.h>
#include <CGAL/Surface_mesh.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <iterator>
#include <map>
#include <memory>
#include <numbers>
#include <utility>
#include <vector>

#include "servo/measurement.h"
#include "servo/polar_contour.h"
#include "servo/se3.h"
#include "sim/mesh/mesh.h"
#include "sim/mesh/mesh_io.h"
#include "sim/mesh/mesh_shapes.h"
#include "sim/imaging/section_components.h"
#include "sim/imaging/slicer.h"

#ifdef USVS_HAVE_VTK  // set by CMake when find_package(VTK) succeeds
#include <vtkCellArray.h>
#include <vtkNew.h>
#include <vtkPlane.h>
#include <vtkPlaneCutter.h>
#include <vtkPoints.h>
#include <vtkPolyData.h>
#include <vtkSmartPointer.h>
#endif

namespace {

using usvs::servo::Vector6d;
using usvs::sim::MeshSlicer;
using usvs::sim::PlaneSection;
using usvs::sim::SlicingMesh;

constexpr int kPoses = 200;

// The nominal probe pose: rotation vector (0.2, 0.3, 0.1); the object centre lies at
// (3, 60, 4) mm in the probe frame, i.e. 6 cm down the image and 4 mm off the image plane.
Eigen::Isometry3d nominal_pose() {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear() = usvs::servo::rotation_from_vector(Eigen::Vector3d(0.2, 0.3, 0.1));
  X.translation() = -X.linear() * Eigen::Vector3d(0.003, 0.06, 0.004);
  return X;
}

// A smooth closed loop X_k = X0 exp(xi(theta_k)) of `count` poses: a few millimetres and ~0.1 rad
// around X0; at kPoses, consecutive poses are ~0.2 mm and ~0.005 rad apart and pose kPoses-1 -> 0
// is one more step.
std::vector<Eigen::Isometry3d> trajectory(int count = kPoses) {
  const Eigen::Isometry3d X0 = nominal_pose();
  std::vector<Eigen::Isometry3d> poses;
  for (int k = 0; k < count; ++k) {
    const double th = 2 * std::numbers::pi * k / count;
    Vector6d xi;
    xi << 0.005 * std::cos(th), 0.005 * std::sin(th), 0.003 * std::sin(2 * th),  //
        0.1 * std::sin(th), 0.1 * std::cos(th), 0.08 * std::sin(2 * th);
    poses.push_back(X0 * usvs::servo::twist_exp(xi, 1.0));
  }
  return poses;
}

using Kernel = CGAL::Exact_predicates_inexact_constructions_kernel;
using CgalMesh = CGAL::Surface_mesh<Kernel::Point_3>;
using CgalSlicer = CGAL::Polygon_mesh_slicer<CgalMesh, Kernel>;
using Polylines = std::vector<std::vector<Kernel::Point_3>>;

struct CgalModel {
  CgalMesh mesh;
  std::unique_ptr<CgalSlicer> slicer;
  std::vector<Kernel::Plane_3> planes;
};

struct Model {
  SlicingMesh mesh;
  MeshSlicer slicer;
  std::vector<Eigen::Isometry3d> poses;
  PlaneSection section;  // the full cut at poses[0]
  double step_mm = 0, step_mrad = 0;  // mean distance between consecutive poses
  int tracked_mismatches = 0;  // poses where the tracked cut differs from the full one
  std::unique_ptr<CgalModel> cgal;  // built on first use

  explicit Model(int faces)
      : mesh(usvs::sim::make_ellipsoid_with_faces(0.01, 0.025, 0.04, faces), "ellipsoid"),
        slicer(mesh),
        poses(trajectory()) {
    section = slicer.slice(poses[0]);
    for (int k = 0; k < kPoses; ++k) {
      const Vector6d step =
          usvs::servo::twist_log(poses[k].inverse() * poses[(k + 1) % kPoses]);
      step_mm += 1e3 * step.head<3>().norm() / kPoses;
      step_mrad += 1e3 * step.tail<3>().norm() / kPoses;
    }
    // Two laps of tracking against a full cut of every pose: same contours, same segments.
    PlaneSection previous = section;
    for (int k = 1; k <= 2 * kPoses; ++k) {
      const auto& X = poses[k % kPoses];
      PlaneSection tracked = slicer.slice_near(X, previous.faces);
      const PlaneSection full = slicer.slice(X);
      if (tracked.contours.size() != full.contours.size() ||
          tracked.segment_count() != full.segment_count())
        ++tracked_mismatches;
      previous = std::move(tracked);
    }
  }

  CgalModel& cgal_model() {
    if (cgal) return *cgal;
    cgal = std::make_unique<CgalModel>();
    std::vector<CgalMesh::Vertex_index> vi;
    vi.reserve(mesh.vertices().size());
    for (const auto& p : mesh.vertices())
      vi.push_back(cgal->mesh.add_vertex(Kernel::Point_3(p.x(), p.y(), p.z())));
    for (const auto& f : mesh.faces()) cgal->mesh.add_face(vi[f[0]], vi[f[1]], vi[f[2]]);
    cgal->slicer = std::make_unique<CgalSlicer>(cgal->mesh);
    for (const auto& X : poses) {
      const Eigen::Vector3d o = X.translation(), n = X.linear().col(2);
      cgal->planes.emplace_back(Kernel::Point_3(o.x(), o.y(), o.z()),
                                Kernel::Vector_3(n.x(), n.y(), n.z()));
    }
    Polylines warm;  // the AABB tree is built lazily, on the first query
    (*cgal->slicer)(cgal->planes[0], std::back_inserter(warm));
    return *cgal;
  }
};

Model& model(int faces) {
  static std::map<int, std::unique_ptr<Model>> models;
  auto& m = models[faces];
  if (!m) m = std::make_unique<Model>(faces);
  return *m;
}

void common_counters(benchmark::State& state, const Model& m, double segments, double contours) {
  state.SetItemsProcessed(state.iterations());
  state.counters["faces"] = m.mesh.face_count();
  state.counters["segments"] = benchmark::Counter(segments, benchmark::Counter::kAvgIterations);
  state.counters["contours"] = benchmark::Counter(contours, benchmark::Counter::kAvgIterations);
}

void BM_SliceFull(benchmark::State& state) {
  Model& m = model(static_cast<int>(state.range(0)));
  double segments = 0, contours = 0;
  int k = 0;
  for (auto _ : state) {
    const PlaneSection s = m.slicer.slice(m.poses[k]);
    segments += s.segment_count();
    contours += static_cast<double>(s.contours.size());
    benchmark::DoNotOptimize(s.contours.data());
    k = (k + 1) % kPoses;
  }
  common_counters(state, m, segments, contours);
}

// Runs the closed trajectory frame by frame, each frame's cut tracked from the previous one,
// calling measure(section) on every cut; counts the segments and contours seen.
template <class Measure>
void track_trajectory(benchmark::State& state, Model& m, Measure measure) {
  double segments = 0, contours = 0;
  PlaneSection previous = m.section;
  int k = 1;
  for (auto _ : state) {
    PlaneSection s = m.slicer.slice_near(m.poses[k], previous.faces);
    measure(s);
    segments += s.segment_count();
    contours += static_cast<double>(s.contours.size());
    previous = std::move(s);
    benchmark::DoNotOptimize(previous.contours.data());
    k = (k + 1) % kPoses;
  }
  common_counters(state, m, segments, contours);
}

void BM_SliceTracked(benchmark::State& state) {
  Model& m = model(static_cast<int>(state.range(0)));
  track_trajectory(state, m, [](const PlaneSection&) {});
  state.counters["step_mm"] = m.step_mm;
  state.counters["step_mrad"] = m.step_mrad;
  state.counters["mismatch"] = m.tracked_mismatches;
}

void BM_MomentsAndL(benchmark::State& state) {
  Model& m = model(static_cast<int>(state.range(0)));
  for (auto _ : state) {
    const auto measurement = usvs::servo::measure_section(m.section.contours);
    benchmark::DoNotOptimize(measurement.L.data());
  }
  common_counters(state, m, static_cast<double>(m.section.segment_count()) * state.iterations(),
                  static_cast<double>(m.section.contours.size()) * state.iterations());
}

void BM_FullSensing(benchmark::State& state) {
  track_trajectory(state, model(static_cast<int>(state.range(0))), [](const PlaneSection& s) {
    const auto measurement = usvs::servo::measure_section(s.contours);
    benchmark::DoNotOptimize(measurement.L.data());
  });
}

// One image plane's sensing as SectionTracker does it, for each plane of `planes` (in the probe frame).
void sense_planes(benchmark::State& state, const std::vector<Eigen::Isometry3d>& planes) {
  Model& m = model(static_cast<int>(state.range(0)));
  const usvs::sim::ProbeGeometry probe;
  std::vector<PlaneSection> previous;
  for (const auto& X_SP : planes) previous.push_back(m.slicer.slice(m.poses[0] * X_SP));
  std::vector<usvs::sim::NearbyFaces> nearby(planes.size());
  double segments = 0, contours = 0;
  int k = 1;
  for (auto _ : state) {
    for (size_t p = 0; p < planes.size(); ++p) {
      const Eigen::Isometry3d X = m.poses[k] * planes[p];
      PlaneSection s = m.slicer.slice_near(X, previous[p].faces);
      if (m.slicer.crosses_elsewhere_in_view(X, s, probe, nearby[p])) s = m.slicer.slice(X);
      s = usvs::sim::components_in_view(std::move(s), probe);
      const auto measurement = usvs::servo::measure_section(s.contours);
      benchmark::DoNotOptimize(measurement.L.data());
      segments += s.segment_count();
      contours += static_cast<double>(s.contours.size());
      previous[p] = std::move(s);
    }
    k = (k + 1) % kPoses;
  }
  common_counters(state, m, segments, contours);
}

void BM_ImageSensing(benchmark::State& state) { sense_planes(state, {Eigen::Isometry3d::Identity()}); }

// The look for another component in view alone, image after image along the trajectory run
// range(1) times slower (range(1) times as many poses between the same ends), each against that
// pose's own section: from the face tree every time, or through a NearbyFaces (from the faces it
// gathered while the probe moves slowly, else from the tree).
struct SplitLookRun {
  std::vector<Eigen::Isometry3d> poses;
  std::vector<PlaneSection> sections;  // their faces only: the look reads nothing else
};
const SplitLookRun& split_look_run(Model& m, int slowdown) {
  static std::map<std::pair<const Model*, int>, SplitLookRun> runs;
  SplitLookRun& run = runs[{&m, slowdown}];
  if (!run.poses.empty()) return run;
  run.poses = trajectory(kPoses * slowdown);
  for (const auto& X : run.poses) run.sections.push_back({{}, m.slicer.slice(X).faces});
  return run;
}
template <class Look>
void split_look(benchmark::State& state, Look look) {
  Model& m = model(static_cast<int>(state.range(0)));
  const SplitLookRun& run = split_look_run(m, static_cast<int>(state.range(1)));
  const usvs::sim::ProbeGeometry probe;
  std::size_t k = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(look(m.slicer, run.poses[k], run.sections[k], probe));
    k = (k + 1) % run.poses.size();
  }
  state.counters["faces"] = m.mesh.face_count();
}
void BM_SplitLookTree(benchmark::State& state) {
  split_look(state, [](const MeshSlicer& slicer, const Eigen::Isometry3d& X, const PlaneSection& s,
                       const usvs::sim::ProbeGeometry& probe) { return slicer.crosses_elsewhere_in_view(X, s, probe); });
}
void BM_SplitLookNearby(benchmark::State& state) {
  usvs::sim::NearbyFaces nearby;
  split_look(state, [&](const MeshSlicer& slicer, const Eigen::Isometry3d& X, const PlaneSection& s,
                        const usvs::sim::ProbeGeometry& probe) { return slicer.crosses_elsewhere_in_view(X, s, probe, nearby); });
  state.counters["held"] = static_cast<double>(nearby.size());
  state.counters["from_faces"] = static_cast<double>(nearby.images_from_faces()) /
                                 static_cast<double>(nearby.images_from_faces() + nearby.images_from_tree());
  state.counters["images_per_gather"] =
      static_cast<double>(nearby.images_from_faces()) / static_cast<double>(std::max(1L, nearby.gathers()));
}

void BM_TriplaneSensing(benchmark::State& state) {
  std::vector<Eigen::Isometry3d> planes(3, Eigen::Isometry3d::Identity());
  for (int p = 1; p < 3; ++p)
    planes[p].linear() = Eigen::AngleAxisd(p * std::numbers::pi / 3, Eigen::Vector3d::UnitY()).toRotationMatrix();
  sense_planes(state, planes);
}

void BM_CgalPolygonMeshSlicer(benchmark::State& state) {
  Model& m = model(static_cast<int>(state.range(0)));
  CgalModel& c = m.cgal_model();
  double segments = 0, contours = 0;
  int k = 0;
  for (auto _ : state) {
    Polylines polylines;
    (*c.slicer)(c.planes[k], std::back_inserter(polylines));
    for (const auto& p : polylines) segments += static_cast<double>(p.size()) - 1;
    contours += static_cast<double>(polylines.size());
    benchmark::DoNotOptimize(polylines.data());
    k = (k + 1) % kPoses;
  }
  common_counters(state, m, segments, contours);
}

#ifdef USVS_HAVE_VTK
void BM_VtkPlaneCutter(benchmark::State& state) {
  Model& m = model(static_cast<int>(state.range(0)));
  vtkNew<vtkPoints> points;
  for (const auto& p : m.mesh.vertices()) points->InsertNextPoint(p.x(), p.y(), p.z());
  vtkNew<vtkCellArray> cells;
  for (const auto& f : m.mesh.faces()) {
    const vtkIdType ids[3] = {f[0], f[1], f[2]};
    cells->InsertNextCell(3, ids);
  }
  vtkNew<vtkPolyData> poly;
  poly->SetPoints(points);
  poly->SetPolys(cells);
  vtkNew<vtkPlane> plane;
  vtkNew<vtkPlaneCutter> cutter;
  cutter->SetInputData(poly);
  cutter->SetPlane(plane);
  cutter->BuildTreeOn();  // the plane-cutter's sphere tree is reused while the input is unchanged
  double segments = 0;
  int k = 0;
  auto set_plane = [&](int i) {
    const Eigen::Vector3d o = m.poses[i].translation(), n = m.poses[i].linear().col(2);
    plane->SetOrigin(o.x(), o.y(), o.z());
    plane->SetNormal(n.x(), n.y(), n.z());
  };
  set_plane(0);
  cutter->Update();  // builds the tree outside the timed loop
  for (auto _ : state) {
    set_plane(k);
    cutter->Update();
    segments += static_cast<double>(cutter->GetOutputDataObject(0)->GetNumberOfElements(1));
    k = (k + 1) % kPoses;
  }
  common_counters(state, m, segments, 0);
}
#endif

void BM_PolarSensing(benchmark::State& state) {
  const usvs::servo::PolarRays rays(360);
  track_trajectory(state, model(static_cast<int>(state.range(0))), [&](const PlaneSection& s) {
    const usvs::servo::PolarContour polar = usvs::servo::sample_polar(s.contours, rays);
    const auto measurement = usvs::servo::measure_section(usvs::servo::section_of(polar.polygon()));
    benchmark::DoNotOptimize(measurement.L.data());
  });
}

// The kidney at `faces` faces as a binary STL in the temporary directory, written once.
std::string kidney_file(int faces) {
  const std::string file =
      (std::filesystem::temp_directory_path() / ("usvs_bench_kidney_" + std::to_string(faces) + ".stl")).string();
  if (!std::filesystem::exists(file)) usvs::sim::save_mesh(usvs::sim::make_kidney_with_faces(faces), file);
  return file;
}

void BM_LoadAndIndex(benchmark::State& state) {
  const std::string file = kidney_file(static_cast<int>(state.range(0)));
  using Clock = std::chrono::steady_clock;
  const auto since = [](Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); };
  double read = 0, validate = 0, index = 0, bytes = 0, faces = 0;
  for (auto _ : state) {
    auto t = Clock::now();
    usvs::sim::TriangleMesh loaded = usvs::sim::load_mesh(file);
    read += since(t);
    t = Clock::now();
    const usvs::sim::SlicingMesh mesh(std::move(loaded), file);
    validate += since(t);
    t = Clock::now();
    const MeshSlicer slicer(mesh);
    index += since(t);
    bytes = static_cast<double>(mesh.memory_bytes() + slicer.tree().memory_bytes());
    faces = mesh.face_count();
  }
  const auto per_run = [&](double total) { return benchmark::Counter(total, benchmark::Counter::kAvgIterations); };
  state.counters["faces"] = faces;
  state.counters["read_weld_s"] = per_run(read);
  state.counters["validate_adjacency_s"] = per_run(validate);
  state.counters["index_s"] = per_run(index);
  state.counters["bytes_per_face"] = bytes / faces;
}

void sizes(benchmark::internal::Benchmark* b) {
  b->Arg(5'000)->Arg(50'000)->Arg(500'000)->Arg(2'000'000)->Unit(benchmark::kMicrosecond);
}
void comparison_sizes(benchmark::internal::Benchmark* b) {
  b->Arg(5'000)->Arg(50'000)->Arg(500'000)->Unit(benchmark::kMicrosecond);
}

BENCHMARK(BM_SliceFull)->Apply(sizes);
BENCHMARK(BM_SliceTracked)->Apply(sizes);
BENCHMARK(BM_MomentsAndL)->Apply(sizes);
BENCHMARK(BM_FullSensing)->Apply(sizes);
BENCHMARK(BM_ImageSensing)->Apply(sizes);
BENCHMARK(BM_TriplaneSensing)->Apply(sizes);
BENCHMARK(BM_SplitLookTree)
    ->ArgsProduct({{5'000, 50'000, 500'000, 2'000'000}, {1, 10}})
    ->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_SplitLookNearby)
    ->ArgsProduct({{5'000, 50'000, 500'000, 2'000'000}, {1, 10}})
    ->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_PolarSensing)->Apply(sizes);
BENCHMARK(BM_CgalPolygonMeshSlicer)->Apply(comparison_sizes);
#ifdef USVS_HAVE_VTK
BENCHMARK(BM_VtkPlaneCutter)->Apply(comparison_sizes);
#endif
BENCHMARK(BM_LoadAndIndex)->Arg(500'000)->Arg(2'000'000)->Iterations(3)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
