// Slices the bundled kidney and runs one episode of the bundled asymmetric scene through an
// installed usvs; prints the section's area and the episode's outcome. Exit 0 when the section
// is there and the episode recovered the pose, 1 otherwise (tests/install/install_test.sh).
#include <cstdio>
#include <string>

#include "bench/scene/bundled_data.h"
#include "bench/loop/episode.h"
#include "bench/scene/scene.h"
#include "servo/moments.h"
#include "sim/imaging/slicer.h"
#include "sim/mesh/mesh_io.h"

int main() {
  using namespace usvs;
  const std::string data = bench::bundled_data_directory();
  std::printf("data %s (package: %s)\n", data.c_str(), USVS_PACKAGE_DATA_DIR);

  const sim::SlicingMesh mesh = sim::load_slicing_mesh(bench::bundled_mesh_file("kidney.stl"));
  const sim::MeshSlicer slicer(mesh);
  const sim::PlaneSection section = slicer.slice(Eigen::Isometry3d::Identity());
  const double area = servo::compute_moments(section.contours)(0, 0);
  std::printf("area %.17g contours %zu\n", area, section.contours.size());

  const bench::SceneModel model(bench::load_scene("asymmetric"));
  const bench::EpisodeResult result = bench::run_episode(model, {.seed = 1, .record_trace = false});
  std::printf("outcome %s iterations %d position_error_mm %.6f\n", bench::outcome_label(result).c_str(),
              result.iterations, result.position_error_mm);
  const bool ok = !section.empty() && area > 0 && result.outcome == bench::Outcome::recovered;
  return ok ? 0 : 1;
}
