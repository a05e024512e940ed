#include "sim/render/renderer.h"

#include "sim/render/edge_antialias.h"

#include <algorithm>
#include <cmath>
#include <string>

#ifdef USVS_HAS_OSMESA
#include <GL/osmesa.h>
#include <mujoco/mujoco.h>
#endif

namespace usvs::sim {
namespace {

constexpr int kMinSize = 16, kMaxSize = 8192;
// Scene geoms reserved for the model (arm, tank, object, sites) and the overlay.
[[maybe_unused]] constexpr int kModelGeomReserve = 500, kOverlayGeomReserve = 4000;

void check_size(int width, int height) {
  if (width < kMinSize || height < kMinSize || width > kMaxSize || height > kMaxSize) {
    throw std::invalid_argument("SceneRenderer: size " + std::to_string(width) + "x" +
                                std::to_string(height) + " outside [16, 8192]");
  }
}

#ifdef USVS_HAS_OSMESA
// The background where nothing was drawn: a vertical gradient, light grey-blue at the top.
Rgb background(int y, int height) {
  const double s = height > 1 ? static_cast<double>(y) / (height - 1) : 0.0;
  auto lerp = [s](double top, double bottom) { return static_cast<std::uint8_t>(std::lround(top + s * (bottom - top))); };
  return {lerp(182, 72), lerp(196, 80), lerp(214, 92)};
}
#endif

}  // namespace

int SceneOverlay::geom_count() const {
  int n = static_cast<int>(quads.size() + spheres.size());
  for (const Polyline& p : polylines) {
    const int k = static_cast<int>(p.points.size());
    n += k < 2 ? 0 : (p.closed ? k : k - 1);
  }
  return n;
}

CameraView frame_points(const std::vector<Eigen::Vector3d>& points, double fovy_deg, double aspect,
                        double azimuth_deg, double elevation_deg, double margin, double min_radius) {
  CameraView view;
  view.azimuth_deg = azimuth_deg;
  view.elevation_deg = elevation_deg;
  Eigen::Vector3d lower = Eigen::Vector3d::Constant(1e300), upper = Eigen::Vector3d::Constant(-1e300);
  for (const Eigen::Vector3d& p : points) {
    if (!p.allFinite()) continue;
    lower = lower.cwiseMin(p);
    upper = upper.cwiseMax(p);
  }
  if (!(lower.array() <= upper.array()).all()) lower = upper = Eigen::Vector3d::Zero();
  view.lookat = 0.5 * (lower + upper);
  const double half_y = 0.5 * fovy_deg * M_PI / 180.0;
  const double tan_y = std::tan(half_y) / margin, tan_x = std::max(1e-3, aspect) * std::tan(half_y) / margin;
  // The camera's axes: forward f (MuJoCo's free camera), right and up without roll.
  const double az = azimuth_deg * M_PI / 180.0, el = elevation_deg * M_PI / 180.0;
  const Eigen::Vector3d f(std::cos(el) * std::cos(az), std::cos(el) * std::sin(az), std::sin(el));
  Eigen::Vector3d right = f.cross(Eigen::Vector3d::UnitZ());
  right = right.norm() > 1e-9 ? right.normalized() : Eigen::Vector3d::UnitX();
  const Eigen::Vector3d up = right.cross(f);
  // Point q (from the look-at point) lies at depth d + q.f from the eye at distance d: it is in
  // view when |q.right| <= tan_x (d + q.f) and |q.up| <= tan_y (d + q.f).
  double distance = min_radius / std::sin(std::min(std::atan(tan_x), std::atan(tan_y)));
  for (const Eigen::Vector3d& p : points) {
    if (!p.allFinite()) continue;
    const Eigen::Vector3d q = p - view.lookat;
    distance = std::max({distance, std::abs(q.dot(right)) / tan_x - q.dot(f), std::abs(q.dot(up)) / tan_y - q.dot(f),
                         q.norm() * 1.05});  // and never inside the points' sphere
  }
  view.distance = distance;
  return view;
}

bool rendering_available() {
#ifdef USVS_HAS_OSMESA
  return true;
#else
  return false;
#endif
}

#ifdef USVS_HAS_OSMESA

struct SceneRenderer::Impl {
  int width = 0, height = 0;
  RenderQuality quality;
  OSMesaContext gl = nullptr;
  std::vector<unsigned char> gl_buffer;  // OSMesa's default framebuffer (MuJoCo draws off-screen)
  mjModel* m = nullptr;
  mjData* d = nullptr;
  mjvScene scene;
  mjvOption option;
  mjvCamera camera;
  mjrContext context;
  bool scene_made = false, context_made = false;
  std::vector<unsigned char> rgb;
  std::vector<float> depth;

  void make_current() {
    if (!OSMesaMakeCurrent(gl, gl_buffer.data(), GL_UNSIGNED_BYTE, width, height)) {
      throw RenderUnavailable("OSMesa: could not make the off-screen GL context current");
    }
  }

  ~Impl() {
    if (gl) OSMesaMakeCurrent(gl, gl_buffer.data(), GL_UNSIGNED_BYTE, width, height);
    if (context_made) mjr_freeContext(&context);
    if (scene_made) mjv_freeScene(&scene);
    if (d) mj_deleteData(d);
    if (m) mj_deleteModel(m);
    if (gl) OSMesaDestroyContext(gl);
  }

  mjvGeom* add_geom() {
    if (scene.ngeom >= scene.maxgeom) return nullptr;  // full: the rest of the overlay is dropped
    return scene.geoms + scene.ngeom++;
  }

  static void decorate(mjvGeom* g, const Rgba& c) {
    g->category = mjCAT_DECOR;
    g->objtype = mjOBJ_UNKNOWN;
    g->objid = -1;
    g->segid = -1;
    g->rgba[0] = c.r, g->rgba[1] = c.g, g->rgba[2] = c.b, g->rgba[3] = c.a;
    g->emission = 0.3f;
    g->specular = 0.2f;
  }

  void add_overlay(const SceneOverlay& overlay) {
    const float white[4] = {1, 1, 1, 1};
    for (const SceneOverlay::Quad& q : overlay.quads) {
      mjvGeom* g = add_geom();
      if (!g) return;
      const Eigen::Vector3d centre = q.pose * Eigen::Vector3d(0.5 * (q.x0 + q.x1), 0.5 * (q.y0 + q.y1), 0);
      const mjtNum size[3] = {0.5 * std::abs(q.x1 - q.x0), 0.5 * std::abs(q.y1 - q.y0), 1e-4};
      const mjtNum pos[3] = {centre.x(), centre.y(), centre.z()};
      Eigen::Matrix<double, 3, 3, Eigen::RowMajor> R = q.pose.linear();
      mjv_initGeom(g, mjGEOM_BOX, size, pos, R.data(), white);
      decorate(g, q.color);
    }
    for (const SceneOverlay::Polyline& line : overlay.polylines) {
      const std::size_t n = line.points.size();
      if (n < 2) continue;
      for (std::size_t k = 0; k < (line.closed ? n : n - 1); ++k) {
        const Eigen::Vector3d& a = line.points[k];
        const Eigen::Vector3d& b = line.points[(k + 1) % n];
        if (!a.allFinite() || !b.allFinite() || (b - a).norm() < 1e-9) continue;
        mjvGeom* g = add_geom();
        if (!g) return;
        mjv_initGeom(g, mjGEOM_LINE, nullptr, nullptr, nullptr, white);
        mjv_makeConnector(g, mjGEOM_LINE, 1, a.x(), a.y(), a.z(), b.x(), b.y(), b.z());
        decorate(g, line.color);
      }
    }
    for (const SceneOverlay::Sphere& s : overlay.spheres) {
      mjvGeom* g = add_geom();
      if (!g) return;
      const mjtNum size[3] = {s.radius, s.radius, s.radius};
      const mjtNum pos[3] = {s.centre.x(), s.centre.y(), s.centre.z()};
      mjv_initGeom(g, mjGEOM_SPHERE, size, pos, nullptr, white);
      decorate(g, s.color);
    }
  }
};

SceneRenderer::SceneRenderer(const ArmModel& arm, int width, int height, const RenderQuality& quality)
    : impl_(std::make_unique<Impl>()) {
  check_size(width, height);
  Impl& r = *impl_;
  r.width = width;
  r.height = height;
  r.quality = quality;
  const auto* source = static_cast<const mjModel*>(arm.mujoco_model());
  r.m = mj_copyModel(nullptr, source);
  if (!r.m) throw RenderUnavailable("MuJoCo: could not copy the model for rendering");
  r.m->vis.global.offwidth = width;
  r.m->vis.global.offheight = height;
  r.m->vis.quality.offsamples = std::max(0, quality.samples);
  r.m->vis.quality.shadowsize = std::max(64, quality.shadow_size);
  const double line_px = quality.line_width_px > 0 ? quality.line_width_px : std::max(1.0, height / 250.0);
  r.m->vis.global.linewidth = static_cast<float>(line_px / 3.0);
  for (int i = 0; i < r.m->nlight; ++i) {
    if (i >= quality.shadow_lights) r.m->light_castshadow[i] = 0;
  }
  r.d = mj_makeData(r.m);

  r.gl = OSMesaCreateContextExt(OSMESA_RGBA, 24, 8, 0, nullptr);
  if (!r.gl) throw RenderUnavailable("OSMesa: could not create an off-screen GL context");
  r.gl_buffer.assign(static_cast<std::size_t>(width) * height * 4, 0);
  r.make_current();

  mjv_defaultScene(&r.scene);
  mjv_defaultOption(&r.option);
  mjv_defaultCamera(&r.camera);
  mjr_defaultContext(&r.context);
  try {
    mjv_makeScene(r.m, &r.scene, r.m->ngeom + kModelGeomReserve + kOverlayGeomReserve);
    r.scene_made = true;
    mjr_makeContext(r.m, &r.context, mjFONTSCALE_100);
    r.context_made = true;
  } catch (const std::exception& e) {
    // sim/arm/arm.cc turns mju_error into exceptions; gladLoadGL failing lands here.
    throw RenderUnavailable(std::string("MuJoCo could not start OpenGL on OSMesa: ") + e.what());
  }
  mjr_setBuffer(mjFB_OFFSCREEN, &r.context);
  if (r.context.currentBuffer != mjFB_OFFSCREEN || r.context.offWidth < width ||
      r.context.offHeight < height) {
    throw RenderUnavailable("MuJoCo: no off-screen buffer of " + std::to_string(width) + "x" +
                            std::to_string(height));
  }
  r.rgb.resize(static_cast<std::size_t>(width) * height * 3);
  r.depth.resize(static_cast<std::size_t>(width) * height);
}

SceneRenderer::~SceneRenderer() = default;

int SceneRenderer::width() const { return impl_->width; }
int SceneRenderer::height() const { return impl_->height; }
double SceneRenderer::vertical_fov_deg() const { return impl_->m->vis.global.fovy; }

void SceneRenderer::set_object_pose(const Eigen::Isometry3d& X_WO) {
  Impl& r = *impl_;
  const int body = mj_name2id(r.m, mjOBJ_BODY, "object");
  if (body <= 0) return;
  // A body without joints sits at body_pos / body_quat in its parent's frame: the world's here
  // (sim/arm fixes the object in the world), so this is X_WO itself.
  const Eigen::Quaterniond q(X_WO.linear());
  for (int i = 0; i < 3; ++i) r.m->body_pos[3 * body + i] = X_WO.translation()[i];
  r.m->body_quat[4 * body] = q.w();
  r.m->body_quat[4 * body + 1] = q.x();
  r.m->body_quat[4 * body + 2] = q.y();
  r.m->body_quat[4 * body + 3] = q.z();
}

RgbImage SceneRenderer::render(const Eigen::VectorXd& q, const CameraView& view, const SceneOverlay& overlay) {
  Impl& r = *impl_;
  if (q.size() != r.m->nq) {
    throw std::invalid_argument("SceneRenderer::render: " + std::to_string(q.size()) +
                                " joint positions for a model with nq = " + std::to_string(r.m->nq));
  }
  if (!q.allFinite() || !view.lookat.allFinite() || !std::isfinite(view.distance) ||
      !(view.distance > 0)) {
    throw std::invalid_argument("SceneRenderer::render: non-finite joints or camera");
  }
  r.make_current();
  for (int i = 0; i < r.m->nq; ++i) r.d->qpos[i] = q[i];
  mj_kinematics(r.m, r.d);
  mj_camlight(r.m, r.d);  // the light frames mjv_updateScene reads

  r.camera.type = mjCAMERA_FREE;
  for (int i = 0; i < 3; ++i) r.camera.lookat[i] = view.lookat[i];
  r.camera.distance = view.distance;
  r.camera.azimuth = view.azimuth_deg;
  r.camera.elevation = view.elevation_deg;
  mjv_updateScene(r.m, r.d, &r.option, nullptr, &r.camera, mjCAT_ALL, &r.scene);
  r.scene.flags[mjRND_SHADOW] = r.quality.shadows;
  r.scene.flags[mjRND_REFLECTION] = r.quality.reflections;
  r.add_overlay(overlay);

  const mjrRect viewport = {0, 0, r.width, r.height};
  mjr_render(viewport, &r.scene, &r.context);
  mjr_readPixels(r.rgb.data(), r.depth.data(), viewport, &r.context);

  // MuJoCo's rows run bottom-up; the image's top-down. Untouched pixels (depth 1) get the
  // background gradient.
  RgbImage image(r.width, r.height);
  for (int y = 0; y < r.height; ++y) {
    const int source_row = r.height - 1 - y;
    const unsigned char* from = r.rgb.data() + static_cast<std::size_t>(source_row) * r.width * 3;
    const float* z = r.depth.data() + static_cast<std::size_t>(source_row) * r.width;
    std::uint8_t* to = image.pixels.data() + static_cast<std::size_t>(y) * r.width * 3;
    const Rgb sky = background(y, r.height);
    for (int x = 0; x < r.width; ++x) {
      if (z[x] >= 1.0f) {
        to[3 * x] = sky.r, to[3 * x + 1] = sky.g, to[3 * x + 2] = sky.b;
      } else {
        to[3 * x] = from[3 * x], to[3 * x + 1] = from[3 * x + 1], to[3 * x + 2] = from[3 * x + 2];
      }
    }
  }
  if (r.quality.edge_antialias) antialias_edges(image);
  return image;
}

#else  // no OSMesa

struct SceneRenderer::Impl {
  int width = 0, height = 0;
};

SceneRenderer::SceneRenderer(const ArmModel&, int width, int height, const RenderQuality&) {
  check_size(width, height);
  throw RenderUnavailable(
      "video rendering needs OSMesa, and usvs was built without it (install libosmesa6-dev, "
      "then re-run cmake and rebuild)");
}

SceneRenderer::~SceneRenderer() = default;
int SceneRenderer::width() const { return impl_->width; }
int SceneRenderer::height() const { return impl_->height; }
double SceneRenderer::vertical_fov_deg() const { return 45; }
RgbImage SceneRenderer::render(const Eigen::VectorXd&, const CameraView&, const SceneOverlay&) {
  throw RenderUnavailable("video rendering needs OSMesa, and usvs was built without it");
}
void SceneRenderer::set_object_pose(const Eigen::Isometry3d&) {}

#endif

}  // namespace usvs::sim
