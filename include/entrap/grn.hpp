// The GRN baseline: a hierarchical gene regulatory network for entrapping
// (Jin, Guo, Meng 2012; multi-target with obstacles: Peng, Zhang, Lei 2016).
// Upper layer: the entrapping pattern, the zero level set of an implicit
// function s(x) fitted with the thin-plate radial basis to feature points.
// Lower layer: each robot's gene dynamics toward that curve.
// Units: metres, steps; speeds in m/step. See docs/reference/grn.md for what is
// published and what is reconstructed.
#pragma once

#include "entrap/export.hpp"

#include <span>
#include <vector>

#include "entrap/controller.hpp"

ENTRAP_PUBLIC_BEGIN

namespace entrap {

// A feature point of the pattern: position (m) and the value s must take there.
struct FeaturePoint {
  Vec2 c;
  double h;
};

// s(x) = sum_j w_j phi(|x - c_j|) + a0 + a1 x + a2 y with phi(r) = r^2 ln r^2,
// interpolating every feature point (the thin-plate spline, with its affine
// part). Coordinates are shifted and scaled internally for conditioning.
class ImplicitFunction {
 public:
  // Fits the points; returns false (and stays empty) when the system is singular.
  bool fit(const std::vector<FeaturePoint>& points);
  // s at x (dimensionless).
  double value(Vec2 x) const;
  // s and its gradient (1/m) at x.
  double value_and_gradient(Vec2 x, Vec2& gradient) const;
  bool empty() const { return centres_.empty(); }

  // Serialised form (for the step's shared values): [n, ox, oy, scale, a0, a1, a2, (cx, cy, w) * n].
  void write(std::span<double> out) const;
  static std::size_t size_for(std::size_t points) { return 7 + 3 * points; }
  // Evaluates a serialised function without copying it.
  static double value_and_gradient(std::span<const double> f, Vec2 x, Vec2& gradient);

 private:
  std::vector<Vec2> centres_;  // scaled
  std::vector<double> weights_;
  double a_[3] = {0, 0, 0};
  Vec2 origin_;
  double scale_ = 1.0;  // metres per internal unit
};

struct GrnParams {
  // Upper layer (pattern).
  double R_entrap = 20.0;         // entrapping radius, metres (boundary points, h = 0)
  int n_boundary = 16;            // boundary points per target
  double group_distance = 60.0;   // targets closer than this (linked) share one curve, metres
  double shape_h = -1.5;          // value at shape points between grouped targets
  double shape_offset = 10.0;     // metres beyond the waist of two grouped circles
  double obstacle_h = -1.0;       // value at obstacle points near a target
  double obstacle_margin = 10.0;  // obstacles within R_entrap + this of a target bend the curve, metres
  int max_obstacle_points = 8;    // per target
  double outer_radius = 2.0;      // outer points at this many R_entrap around each target (reconstruction)
  double outer_h = -1.0;          // value at the outer points
  int n_outer = 8;                // outer points per target
  // Lower layer (dynamics), published values (Peng et al.).
  double a = 8.5688;
  double m = 4.7916;
  double c = 77.8411;
  double k = 52.2443;
  double b = 39.0;
  double d = 39.0;
  double dt = 0.05;      // GRN time per simulation step
  double z_gain = 20.0;  // scale of z = z_gain grad(s^2), metres (reconstruction)
  double z_clip = 1.0;   // each component of z clipped to [-z_clip, z_clip]
  double d_n = 25.0;     // neighbours closer than this repel, metres (tuned, docs/reference/grn.md)
  double d_obs = 10.0;   // walls and obstacles closer than this repel, metres
  // Beyond outer_radius R_entrap from every target the fitted function is not
  // trusted (a thin-plate spline grows without bound): there z points away
  // from the nearest target with the full clip, so agents head for its curve.
  // Speed.
  bool constant_speed = true;  // the paper's comparison: heading from the GRN, fixed speed
  double speed = 3.6;          // m/step in constant-speed mode (the paper: 1.6 or 3.6)
  double velocity_gain = 1.0;  // m/step per unit of dx/dt in variable-speed mode
  double v_limit = 4.0;        // the agent model's, m/step
};

// The feature points of the pattern for these targets in this scene.
std::vector<FeaturePoint> grn_feature_points(const GrnParams& P, const Scene& scene, std::span<const TargetView> targets);

class GrnController final : public Controller {
 public:
  explicit GrnController(GrnParams params) : params_(params) {}
  std::string_view name() const override { return "grn"; }
  double sensing_range() const override { return params_.d_n; }
  double obstacle_range() const override { return params_.d_obs; }
  int memory_per_agent() const override { return 2; }  // the protein concentration P
  std::size_t step_values_size(int targets) const override;
  void prepare_step(const Scene& scene, std::span<const TargetView> targets, std::span<double> values) const override;
  Command command(const Observation& obs, std::span<double> next_memory) const override;
  const GrnParams& params() const { return params_; }

 private:
  GrnParams params_;
};

GrnParams read_grn_params(ParamReader& r, double v_limit);

// The registry's factory of "grn": the parameters read from `r`.
std::unique_ptr<Controller> make_grn_controller(ParamReader& r, const Scene& scene);

}  // namespace entrap

ENTRAP_PUBLIC_END
