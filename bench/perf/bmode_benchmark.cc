// One B-mode frame of the default probe (80 x 120 mm at 0.3 mm pixels: 400 x 267 pixels; speckle,
// PSF, attenuation, 3 elevational cuts) and the polar snake on it, on one core: the issue-14
// target is >= 200 frames/s for both together. Counters give the split per frame (ms):
// labels (rasterising the cuts), speckle (the scatterer field), convolution (boundaries,
// attenuation, PSF), compression (envelope, noise, log), and the snake.
//
//   BM_BmodeFrame      the image alone, the kidney at the soft-tissue target
//   BM_BmodeFrameInTissue  the kidney in fat, alone (0) or with a rib and a vessel in the image (1)
//   BM_BmodeAndSnake   the image and the snake tracked from the previous frame's contour (seeded
//                      once, on the first frame, from the true outline)
//   BM_BmodeAndSnakeInTissue  the kidney in fat and anatomy-bmode's likelihood-ratio snake, seeded
//                      once by a click (a point and a rough radius), then tracked
//   BM_IntensityLaw    the intensity-based law on a frame in fat, without rendering it: smoothing,
//                      the features and the command with a fixed L (argument: the blur in mm; the
//                      default stride 2), the law's share of a servo image beside the frame's.
//                      Its L's out-of-plane column is two frames' noise: the cost is the same.
// Argument 0: the linear array; 1: the convex one (60 deg, 50 mm radius), acquired on its beam
// grid (400 samples x 384 beams) and scan-converted (then "compression" includes the conversion);
// 2: the linear array compounding 5 angles over +-10 deg (five frames, four of them steered and
// scan-converted; "compression" includes the compounding). BM_BmodeAndSnake's argument 1 is the
// snake's edge locator: 0 step, 1 likelihood (soft-tissue-bmode's), 2 likelihood with the specular
// line in its model.
#include <benchmark/benchmark.h>

#include <chrono>
#include <array>
#include <cstdint>
#include <memory>
#include <numbers>
#include <optional>

#include "bench/scene/bundled_data.h"
#include "servo/intensity/intensity_features.h"
#include "servo/intensity/intensity_law.h"
#include "servo/moments.h"
#include "servo/polar_contour.h"
#include "servo/segmentation/polar_snake.h"
#include "servo/se3.h"
#include "sim/imaging/bmode.h"
#include "sim/imaging/slicer.h"
#include "sim/mesh/mesh_io.h"
#include "sim/mesh/mesh_shapes.h"

namespace {

using namespace usvs;

enum Array : int { kLinear = 0, kConvex = 1, kCompound5 = 2 };

sim::BmodeParameters parameters_of(int array) {
  sim::BmodeParameters p;
  if (array == kConvex) p.array = sim::ProbeArray::convex;
  if (array == kCompound5) p.compound_angles = 5, p.compound_max_deg = 10;
  return p;
}

struct Fixture {
  explicit Fixture(int array) : simulator(parameters_of(array), probe, 1) {}
  sim::SlicingMesh mesh{sim::load_slicing_mesh(bench::bundled_mesh_file("kidney.stl"))};
  sim::MeshSlicer slicer{mesh};
  sim::ProbeGeometry probe;
  sim::BmodeSimulator simulator;
  // A transverse cut 4 cm below the probe, tilted a little (the soft-tissue scene's neighbourhood).
  Eigen::Isometry3d X_OS = servo::pose_from_vector((servo::Vector6d() << 0, -0.04, 0.003, 0.05, -0.04, 0.02).finished());
  std::vector<servo::Section> cuts = sim::elevation_cuts(slicer, X_OS, simulator.cut_offsets());
};

Fixture& fixture(std::int64_t array) {
  static Fixture linear(kLinear), fan(kConvex), compound(kCompound5);
  return array == kConvex ? fan : array == kCompound5 ? compound : linear;
}

void add_split(benchmark::State& state, double labels, double speckle, double convolution, double compression) {
  const auto per_frame_ms = [&](double total) {
    return benchmark::Counter(1e3 * total, benchmark::Counter::kAvgIterations);
  };
  state.counters["labels_ms"] = per_frame_ms(labels);
  state.counters["speckle_ms"] = per_frame_ms(speckle);
  state.counters["convolution_ms"] = per_frame_ms(convolution);
  state.counters["compression_ms"] = per_frame_ms(compression);
}

void BM_BmodeFrame(benchmark::State& state) {
  Fixture& f = fixture(state.range(0));
  double labels = 0, speckle = 0, convolution = 0, compression = 0;
  std::uint64_t frame = 0;
  for (auto _ : state) {
    const sim::BmodeFrame out = f.simulator.render(f.cuts, f.X_OS, frame++);
    benchmark::DoNotOptimize(out.image.pixels.data());
    labels += out.time_labels_s, speckle += out.time_speckle_s;
    convolution += out.time_convolution_s, compression += out.time_compression_s;
  }
  state.SetItemsProcessed(state.iterations());
  add_split(state, labels, speckle, convolution, compression);
}

// The kidney in fat (speckle 6 dB brighter than the organ's, soft-tissue TGC: every pixel holds
// speckle), alone (argument 0) or with a rib above its side and a vessel beside it (1: two
// structures, bone and blood, each cut three times a frame; their cuts are made outside the loop
// like the kidney's).
struct TissueFixture {
  explicit TissueFixture(bool structures) : simulator(parameters(structures), probe, 1) {
    if (!structures) {
      cuts.object = sim::elevation_cuts(kidney.slicer, kidney.X_OS, simulator.cut_offsets());
      return;
    }
    // Along the object's z (the probe's elevation): the rib 15 mm deep and 25 mm to the side, the vessel 30 mm to the other.
    for (const auto& [x, y, a, b] : {std::array<double, 4>{-0.025, -0.025, 0.007, 0.005}, {0.03, 0.0, 0.004, 0.004}}) {
      sim::TriangleMesh m = sim::make_elliptic_cylinder(a, b, 0.16, 96, 32);
      for (Eigen::Vector3d& v : m.vertices) v += Eigen::Vector3d(x, y, 0);
      meshes.emplace_back(std::make_unique<sim::SlicingMesh>(std::move(m), "structure"));
      slicers.emplace_back(std::make_unique<sim::MeshSlicer>(*meshes.back()));
    }
    cuts = sim::bmode_cuts<sim::MeshSlicer>(kidney.slicer, {slicers[0].get(), slicers[1].get()}, kidney.X_OS,
                                            simulator.cut_offsets());
  }
  static sim::BmodeParameters parameters(bool structures) {
    sim::BmodeParameters p;
    p.medium = {2.0, 0.5, 1.38};
    p.tgc_db_cm_mhz = 0.5;
    if (structures) p.structures = {*sim::tissue_preset("bone"), *sim::tissue_preset("blood")};
    return p;
  }
  Fixture& kidney = fixture(kLinear);
  sim::ProbeGeometry probe;
  sim::BmodeSimulator simulator;
  std::vector<std::unique_ptr<sim::SlicingMesh>> meshes;
  std::vector<std::unique_ptr<sim::MeshSlicer>> slicers;
  sim::BmodeCuts cuts;
};

void BM_BmodeFrameInTissue(benchmark::State& state) {
  static TissueFixture alone(false), beside(true);
  TissueFixture& f = state.range(0) ? beside : alone;
  double labels = 0, speckle = 0, convolution = 0, compression = 0;
  std::uint64_t frame = 0;
  for (auto _ : state) {
    const sim::BmodeFrame out = f.simulator.render(f.cuts, f.kidney.X_OS, frame++);
    benchmark::DoNotOptimize(out.image.pixels.data());
    labels += out.time_labels_s, speckle += out.time_speckle_s;
    convolution += out.time_convolution_s, compression += out.time_compression_s;
  }
  state.SetItemsProcessed(state.iterations());
  add_split(state, labels, speckle, convolution, compression);
}

// The snake as the loop runs it: seeded once, on the first frame, then started on every frame from
// the previous frame's contour (the probe held still, so at the same centre; each frame has new
// electronic noise). A lost contour is sought again from the seed.
struct TrackedSnake {
  const servo::PolarRays& rays;
  Eigen::Vector2d centre;
  std::vector<double> seed;  // the first frame's initial radii (empty: a search from min to max radius)
  std::optional<servo::PolarContour> previous;
  servo::SnakeResult fit(const servo::GrayImage& image, const servo::PolarSnakeSettings& tracking,
                         const servo::PolarSnakeSettings& first_search) {
    servo::SnakeResult result = previous
                                    ? servo::fit_polar_snake(image, rays, centre, servo::radii_from(*previous, rays, centre), tracking)
                                    : servo::fit_polar_snake(image, rays, centre, seed, first_search);
    if (result.status == servo::SnakeStatus::ok) previous = result.contour;
    else previous.reset();
    return result;
  }
};

// Frames `render(first_frame)`, `render(first_frame + 1)`, ... and the tracked snake on each: the
// frame's split, the snake's time and the frames whose contour was lost.
template <class Render>
void time_frames_and_snake(benchmark::State& state, Render&& render, TrackedSnake& snake,
                           const servo::PolarSnakeSettings& tracking, const servo::PolarSnakeSettings& first_search,
                           std::uint64_t first_frame) {
  double labels = 0, speckle = 0, convolution = 0, compression = 0, snake_s = 0;
  int lost = 0;
  std::uint64_t frame = first_frame;
  for (auto _ : state) {
    const sim::BmodeFrame out = render(frame++);
    const auto start = std::chrono::steady_clock::now();
    const servo::SnakeResult fit = snake.fit(out.image, tracking, first_search);
    snake_s += std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    lost += fit.status != servo::SnakeStatus::ok;
    benchmark::DoNotOptimize(fit.area);
    labels += out.time_labels_s, speckle += out.time_speckle_s;
    convolution += out.time_convolution_s, compression += out.time_compression_s;
  }
  state.SetItemsProcessed(state.iterations());
  add_split(state, labels, speckle, convolution, compression);
  state.counters["snake_ms"] = benchmark::Counter(1e3 * snake_s, benchmark::Counter::kAvgIterations);
  state.counters["lost_frames"] = lost;
}

void BM_BmodeAndSnake(benchmark::State& state) {
  Fixture& f = fixture(state.range(0));
  const servo::PolarRays rays(360);
  const Eigen::Vector3d m = servo::area_moments(f.cuts[f.cuts.size() / 2]);
  const Eigen::Vector2d centre(m[1] / m[0], m[2] / m[0]);
  servo::PolarSnakeSettings settings;
  settings.edge_locator = state.range(1) ? servo::EdgeLocator::likelihood : servo::EdgeLocator::step;
  settings.likelihood_line = state.range(1) == 2;
  // The first frame from the true outline (sensing.snake.seed = outline, the phantom scenes').
  TrackedSnake snake{rays, centre, servo::radii_from(servo::sample_polar(f.cuts[f.cuts.size() / 2], rays, centre), rays, centre), {}};
  time_frames_and_snake(state, [&](std::uint64_t frame) { return f.simulator.render(f.cuts, f.X_OS, frame); }, snake,
                        settings, settings, 0);
}

// The kidney in fat with anatomy-bmode's segmentation: the likelihood-ratio snake, its two means
// learned from the first frame around a click (a point inside the section and its rough radius,
// sensing.snake.seed = point), the first contour sought from half to twice that radius, then
// tracked from frame to frame.
void BM_BmodeAndSnakeInTissue(benchmark::State& state) {
  static TissueFixture f(false);
  const servo::PolarRays rays(360);
  const servo::Section& section = f.cuts.object[f.cuts.object.size() / 2];
  const Eigen::Vector3d m = servo::area_moments(section);
  const Eigen::Vector2d centre(m[1] / m[0], m[2] / m[0]);
  const double rough_radius = std::sqrt(std::abs(m[0]) / std::numbers::pi);
  servo::PolarSnakeSettings tracking;
  tracking.region = servo::RegionModel::likelihood_ratio;
  const servo::RegionMeans means =
      servo::learn_region_means(f.simulator.render(f.cuts, f.kidney.X_OS, 0).image, centre, rough_radius, tracking);
  tracking.inside_intensity = means.inside, tracking.outside_intensity = means.outside;
  servo::PolarSnakeSettings first_search = tracking;
  first_search.min_radius = std::max(tracking.min_radius, 0.5 * rough_radius);
  first_search.max_radius = std::max(first_search.min_radius + 2 * tracking.radial_step, 2 * rough_radius);
  TrackedSnake snake{rays, centre, {}, {}};
  // Frame 0 taught the means: the timed frames start at 1.
  time_frames_and_snake(state, [&](std::uint64_t frame) { return f.simulator.render(f.cuts, f.kidney.X_OS, frame); },
                        snake, tracking, first_search, 1);
}

void BM_IntensityLaw(benchmark::State& state) {
  static TissueFixture f(false);
  const sim::BmodeFrame target = f.simulator.render(f.cuts, f.kidney.X_OS, 0);
  const sim::BmodeFrame now = f.simulator.render(f.cuts, f.kidney.X_OS, 1);
  const servo::IntensitySampling sampling{.blur_pixels = 1e-3 * static_cast<double>(state.range(0)) / target.image.pixel_size,
                                          .stride = 2};
  servo::ViewMask view(target.image.rows(), target.image.cols());
  for (int r = 0; r < view.rows(); ++r)
    for (int c = 0; c < view.cols(); ++c)
      view(r, c) = f.simulator.shows(Eigen::Vector2d(target.image.x0 + (c + 0.5) * target.image.pixel_size,
                                                     target.image.y0 + (r + 0.5) * target.image.pixel_size));
  const servo::IntensityGrid grid(view, sampling);
  const servo::IntensityField at = servo::smoothed_intensity(target.image, sampling.blur_pixels);
  servo::IntensityLaw law({}, servo::InteractionChoice::desired);
  law.set_target(grid.intensities(at), grid.interaction(at, at, servo::smoothed_intensity(now.image, sampling.blur_pixels), 5e-4));
  double smoothing = 0;
  for (auto _ : state) {
    const auto start = std::chrono::steady_clock::now();
    const servo::IntensityField field = servo::smoothed_intensity(now.image, sampling.blur_pixels);
    smoothing += std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    law.observe(grid.intensities(field));
    benchmark::DoNotOptimize(law.command().velocity.data());
  }
  state.SetItemsProcessed(state.iterations());
  state.counters["features"] = grid.size();
  state.counters["smoothing_ms"] = benchmark::Counter(1e3 * smoothing, benchmark::Counter::kAvgIterations);
}

BENCHMARK(BM_BmodeFrame)->Arg(kLinear)->Arg(kConvex)->Arg(kCompound5)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_BmodeFrameInTissue)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_BmodeAndSnake)
    ->Args({kLinear, 0})
    ->Args({kLinear, 1})
    ->Args({kLinear, 2})
    ->Args({kConvex, 0})
    ->Args({kCompound5, 0})
    ->Unit(benchmark::kMillisecond);
BENCHMARK(BM_BmodeAndSnakeInTissue)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_IntensityLaw)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
