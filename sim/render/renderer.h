// Off-screen 3-D view of the arm scene: MuJoCo's renderer on an OSMesa (software OpenGL)
// context, no display needed. OSMesa and MuJoCo types stay inside renderer.cc; callers pass plain
// data (joint positions, a camera, decorations in world coordinates) and get RGB pixels back.
//
// Facts this adapter relies on (MuJoCo 2.2.2, Mesa llvmpipe): the OSMesa context must be current
// before mjr_makeContext (MuJoCo finds OSMesaGetProcAddress among the loaded libraries), and no
// libEGL may be loaded in the process; the off-screen buffer takes its size from the model's
// <visual><global offwidth offheight>, so the renderer works on its own copy of the mjModel with
// that size (and the multisampling) set to what was asked.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "sim/arm/arm.h"
#include "sim/render/frame_canvas.h"

namespace usvs::sim {

// Rendering cannot work here: usvs was built without OSMesa, or OSMesa / MuJoCo's GL loader
// failed at run time. The message says which, on one line.
class RenderUnavailable : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// True when usvs was built with OSMesa (USVS_HAS_OSMESA).
bool rendering_available();

// Shadows cost a full pass of the scene per shadow-casting light and a shadow-map lookup per
// fragment, which on llvmpipe dominate the frame time; by default only the model's first light
// (the key light) casts them. Anti-aliasing is a CPU pass over the finished view by default
// (sim/render/edge_antialias.h), not multisampling: llvmpipe shades every sample, and 4x
// multisampling measured 10 s of CPU per 280 frames at 960x540 (about half the frame time)
// against 0.6 s for the edge pass.
struct RenderQuality {
  bool shadows = true;
  bool reflections = true;
  int samples = 0;           // multisamples of the off-screen buffer (0: none)
  bool edge_antialias = true;  // the CPU edge-blend pass on the rendered view
  int shadow_size = 2048;    // shadow map texture size
  int shadow_lights = 1;     // how many of the model's lights (in order) cast shadows
  // Width of the overlay's lines in pixels; 0: height / 250 (at least 1). MuJoCo 2.2.2 draws every
  // line geom with the model's <visual><global linewidth> (about 3 pixels per unit), so it is one
  // width for all lines, set on the renderer's copy of the model.
  double line_width_px = 0;
};

struct Rgba {
  float r = 1, g = 1, b = 1, a = 1;
};

// Decorations drawn with the model, world frame, metres.
struct SceneOverlay {
  // The rectangle [x0, x1] x [y0, y1] of the z = 0 plane of `pose` (e.g. an image plane).
  struct Quad {
    Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
    double x0 = 0, x1 = 0, y0 = 0, y1 = 0;
    Rgba color;
  };
  // GL lines between consecutive points (and back to the first when closed), RenderQuality's
  // line width: unlit and cheap, where capsules would add thousands of triangles per frame.
  struct Polyline {
    std::vector<Eigen::Vector3d> points;
    bool closed = false;
    Rgba color;
  };
  struct Sphere {
    Eigen::Vector3d centre = Eigen::Vector3d::Zero();
    double radius = 1e-3;
    Rgba color;
  };
  std::vector<Quad> quads;
  std::vector<Polyline> polylines;
  std::vector<Sphere> spheres;
  int geom_count() const;  // what the overlay adds to the scene
};

// A free camera looking at `lookat` from `distance`, azimuth and elevation in degrees as MuJoCo's
// mjvCamera (azimuth about world z, elevation < 0 looks down).
struct CameraView {
  Eigen::Vector3d lookat = Eigen::Vector3d::Zero();
  double distance = 1;
  double azimuth_deg = 135;
  double elevation_deg = -25;
};

// The camera at the given azimuth and elevation that frames every point: it looks at the centre
// of their bounding box from the shortest distance at which every point projects inside the
// view of vertical field of view `fovy_deg` and aspect width/height, shrunk by `margin`, and a
// sphere of `min_radius` about the centre fits.
CameraView frame_points(const std::vector<Eigen::Vector3d>& points, double fovy_deg, double aspect,
                        double azimuth_deg, double elevation_deg, double margin = 1.1,
                        double min_radius = 0.05);

// One OpenGL context and a private copy of the model. Not thread-safe; the context is made
// current on the calling thread at every call, so several renderers may take turns on one thread.
class SceneRenderer {
 public:
  // Throws RenderUnavailable (no OSMesa, or the GL context failed) and std::invalid_argument for a
  // size outside [16, 8192].
  SceneRenderer(const ArmModel& arm, int width, int height, const RenderQuality& quality = {});
  ~SceneRenderer();
  SceneRenderer(const SceneRenderer&) = delete;
  SceneRenderer& operator=(const SceneRenderer&) = delete;

  int width() const;
  int height() const;
  double vertical_fov_deg() const;  // the model's free-camera field of view

  // The arm at joint positions q (the trace's q1..q6), seen from `camera`, with `overlay`.
  // Throws std::invalid_argument for a wrong joint count or non-finite values.
  RgbImage render(const Eigen::VectorXd& q, const CameraView& camera, const SceneOverlay& overlay = {});
  // Places the MJCF body "object" at X_WO for the frames that follow (a moving organ); the
  // model's own pose until called. Ignored when the model has no body "object".
  void set_object_pose(const Eigen::Isometry3d& X_WO);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace usvs::sim
