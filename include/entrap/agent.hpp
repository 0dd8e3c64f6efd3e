// The AGENT controller (Wang et al. 2022): braking curve, target approach,
// repulsion, virtual agents for walls and obstacles, and the Seq decision.
// Units: metres, steps; speeds in m/step, accelerations in m/step^2.
#pragma once

#include "entrap/export.hpp"

#include <cmath>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "entrap/controller.hpp"
#include "entrap/geometry.hpp"
#include "entrap/scene.hpp"

ENTRAP_PUBLIC_BEGIN

namespace entrap {

class NavigationGraph;
namespace agent_detail {
struct SeqWeights;   // (private: src/controllers/agent/seq.hpp)
struct NetworkPlan;  // (private: src/controllers/agent/network.hpp)
}  // namespace agent_detail

// Eq. 1: the braking curve D(r, a, p), in m/step. r in metres (distance to
// the stopping point), a the preferred acceleration (m/step^2), p the gain
// (1/step). 0 for r <= 0, linear r*p up to a/p, then sqrt(2ar - a^2/p^2).
double braking_curve(double r, double a, double p);

// The smallest distance r (metres) at which braking_curve(r, a, p) reaches v.
double braking_distance(double v, double a, double p);

// Eq. 1 for one pair (a, p), with the constants of its branches computed
// once (the same results as braking_curve and braking_distance, bit for bit).
struct BrakingCurve {
  double a = 1.0, p = 1.0;
  double knee = 1.0;    // a / p, m/step: where the linear part ends
  double offset = 1.0;  // a^2 / p^2
  BrakingCurve() = default;
  BrakingCurve(double a_, double p_) : a(a_), p(p_), knee(a_ / p_), offset(a_ * a_ / (p_ * p_)) {}
  // D(r), m/step, for r metres.
  double operator()(double r) const {
    if (r <= 0.0) return 0.0;
    if (r * p <= knee) return r * p;
    return std::sqrt(2.0 * a * r - offset);
  }
  // The distance in metres at which D reaches v (m/step).
  double distance(double v) const {
    if (v <= 0.0) return 0.0;
    if (v <= knee) return v / p;
    return (v * v + offset) / (2.0 * a);
  }
};

// How the virtual-agent term of Eq. 6 is switched on.
enum class WallForm {
  vasarhelyi,  // whenever the velocity difference exceeds the braking curve (preset paper)
  literal,     // only when r_id < r_wall, as the paper writes it
  // No added term: the command's speed toward each boundary within reach is
  // limited to the braking curve D(gap - r_wall) of the gap between the
  // body's surface and the boundary; motion along the boundary is free
  // (preset entrap; docs/reference/agent.md, "Walls and obstacles").
  braking,
};

// Parameters of one virtual-agent interaction (walls, or obstacles).
struct VirtualAgentParams {
  double r_wall = 8.0;   // safe distance r_wall, metres
  double C = 3.0;        // C^d, dimensionless
  double a = 0.8;        // a^d, m/step^2
  double p = 0.4;        // p^d, 1/step
  double v_shill = 4.0;  // speed of the virtual agent, m/step
};

// How N_itn, the number of agents around target n, is counted.
enum class CountMode {
  committed,  // other agents whose broadcast choice is n
  radius,     // other agents within count_radius of n (default)
};

// How the target approach (Eq. 2) and the Seq decision's distance r_itn
// (Eq. 9) see the way to a target (docs/guides/navigation.md).
enum class Navigation {
  direct,    // the straight line (the paper)
  geodesic,  // the shortest collision-free path (agent_navigation(scene))
};

// How the Seq decision scores a target (decision.model).
enum class DecisionModel {
  linear,  // Eq. 10: the weighted sum of the factors (the paper)
  mlp,     // a small network over the normalised factors (SeqNetwork)
};

// The factors a SeqNetwork can take, per target n, each divided by its
// scale (docs/reference/agent.md, "A learned decision"):
//   distance  r_itn, metres (the path length with geodesic navigation) / count_radius
//   count     N_itn, the other agents counted at n (count_mode) / 8
//   deficit   what n needs (share_needs) minus the other agents committed to it / 8
//   priority  -P_n / 1
//   own       1 for the agent's own target, else 0
const std::vector<std::string>& seq_network_factors();

// A multilayer perceptron from the factors of one target to its score (the
// agent commits to the lowest, as to the lowest Seq). Layers: the factors,
// each hidden layer (activation relu or tanh), one linear output.
struct SeqNetwork {
  std::vector<std::string> factors;  // inputs, in order (names of seq_network_factors())
  std::vector<int> hidden;           // hidden layer widths, 1 to max_width each, at most max_layers
  bool tanh = false;                 // activation: false relu, true tanh
  // Layer after layer: the weight matrix (outputs x inputs, row by row),
  // then the biases (outputs).
  std::vector<double> weights;
  static constexpr int max_width = 64, max_layers = 4;
  // The number of weights the shape needs: sum of (in x out + out).
  std::size_t size() const;
};

struct AgentParams {
  // Eq. 2: target approach.
  double v_f = 1.0;        // constant inward speed, m/step
  double C_t = 1.0;        // C^t
  double a_t = 0.5;        // a^t, m/step^2
  double p_t = 0.2;        // p^t, 1/step
  double R_entrap = 16.0;  // stopping distance from the target, metres
  // Clip the approach term at v_limit before the sum (not in the paper: far
  // from a target D grows like sqrt(2 a r) and would drown the wall terms).
  bool clip_approach = true;
  // Eq. 3: agent-agent repulsion.
  double r_arep = 22.0;  // metres
  double p_arep = 0.5;   // 1/step
  // Eq. 4: agent-target repulsion (every target).
  double r_trep = 20.0;  // metres
  double p_trep = 0.5;   // 1/step
  // Eq. 6: walls and obstacles.
  WallForm wall_form = WallForm::vasarhelyi;
  VirtualAgentParams wall;
  VirtualAgentParams obstacle;
  // Eq. 8: speed limit, m/step (the agent model's v_limit).
  double v_limit = 4.0;
  // The agents' body radius in metres (agents.radius), from which the
  // braking form measures its gaps.
  double body_radius = 0.0;
  // Queues at obstacles (Eq. 5 changed; preset entrap): an agent on its
  // way (farther than R_entrap + r_arep from its target) whose body is
  // within the obstacles' reach (virtual_agent_range of the obstacle
  // block) of an obstacle is not repelled by the neighbours that are
  // farther than itself from its target (ties: the higher id is farther);
  // they queue behind it, it still pushes them. false: the paper's
  // symmetric repulsion everywhere.
  bool queue = false;
  // Eqs. 9, 10: the Seq decision, a weighted sum over named factors.
  double w_distance = 1.0;  // a: weight per metre of r_itn
  double w_count = 20.0;    // b: weight per agent of N_itn
  double w_priority = 0.0;  // c: weight of the priority factor (-P_n)
  CountMode count_mode = CountMode::radius;
  double count_radius = 32.0;  // metres, for CountMode::radius
  double hysteresis = 0.0;     // keep the current target unless another is better by this much (0: paper)
  // The probability that a committed agent reconsiders its target in a
  // step (1: every step, the paper). Below 1 the agents' decisions are
  // spread over the steps instead of all being taken at once (the draw:
  // reconsiders() in src/controllers/agent/seq.hpp).
  double redecide = 1.0;
  // The share rule (decision.allocation share), beside the Seq decision:
  // each target needs a share of the swarm (share_needs below). An agent
  // committed to a target with no more agents than it needs keeps it; one at a target with k too many leaves with probability share_rate
  // x k / committed in a step, for the nearest target that is short (or,
  // when none is, to decide by Seq); an agent without a target decides by
  // Seq. false (allocation seq, the default under both presets for now):
  // the paper's rule alone.
  bool share = false;
  double share_rate = 0.5;  // (0, 1]
  // > 0: a needed agent is not held but keeps its target unless another
  // beats it by the Seq of this many agents (share_hold x |w_count|: a
  // hysteresis for needed agents only); 0: held.
  double share_hold = 0.0;  // agents
  // Damped switching (> 0): an agent whose Seq choice leaves its target
  // switches with probability min(1, damping x gain / committed), the gain
  // in agents of Seq (damped() in src/controllers/agent/seq.hpp); 0: every
  // such choice is taken (the paper).
  double damping = 0.0;
  // The decision's model: the linear Eq. 10 (the weights above), or a
  // network (then the weights above score nothing but the damping's gain
  // is still in count-weight units).
  DecisionModel model = DecisionModel::linear;
  SeqNetwork network;
  // Navigation: direct (the paper) or geodesic; the geodesic paths' nodes
  // sit navigation_clearance metres off the obstacles' convex corners.
  Navigation navigation = Navigation::direct;
  double navigation_clearance = 5.0;  // metres
};

// Eq. 2: approach velocity toward target at `target` for an agent at `pos`.
Vec2 target_approach(const AgentParams& P, Vec2 pos, Vec2 target, int agent_id);
// Eq. 3: repulsion of agent i (at pi) from agent j (at pj); ids break the tie
// of two agents at the same point (they are pushed apart, never NaN).
Vec2 agent_repulsion(const AgentParams& P, Vec2 pi, Vec2 pj, int i, int j);
// Eq. 4: repulsion of an agent at `pos` from a target at `target`.
Vec2 target_repulsion(const AgentParams& P, Vec2 pos, Vec2 target, int agent_id);
// Eq. 6: the term of one virtual agent at boundary point `b` for an agent
// with velocity `v`. Zero when inactive.
Vec2 virtual_agent_term(const VirtualAgentParams& V, WallForm form, const BoundaryPoint& b, Vec2 v);
// Beyond this distance (metres) a virtual agent's term is always zero for
// agents no faster than v_limit.
double virtual_agent_range(const VirtualAgentParams& V, WallForm form, double v_limit, double body_radius = 0.0);
// The braking form's limit (WallForm::braking): the velocity `v` (m/step)
// of an agent whose body of `body_radius` metres is near boundary point
// `b`, with its component toward the boundary cut to the braking curve
// D(b.distance - body_radius - V.r_wall) of V's a_d and p_d; v unchanged
// when it is within that (or moves away).
Vec2 brake_toward_boundary(const VirtualAgentParams& V, const BoundaryPoint& b, double body_radius, Vec2 v);

// One factor of the Seq decision for target n, as the agent sees it.
struct SeqFactor {
  std::string name;
  // Value of the factor for `target` (units: metres for distance, agents for count).
  double (*value)(const AgentParams& P, const Observation& obs, const TargetView& target);
};
// The factors known to the decision, in the order of Eq. 10: distance, count, priority.
const std::vector<SeqFactor>& seq_factors();

// Eq. 9/10: Seq_n for every target, into `out` (size = targets).
void seq_values(const AgentParams& P, const Observation& obs, std::span<double> out);
// The Seq decision: the target with the smallest Seq (lowest id on ties),
// kept when within the hysteresis margin. -1 when there are no targets.
int seq_decision(const AgentParams& P, const Observation& obs);

// What AGENT keeps per scene (AgentController::prepare_scene, kept in
// Scene::controller_data): the shortest paths among the obstacles that
// geodesic navigation follows, and the share rule's needs.
struct AgentSceneData final : ControllerSceneData {
  std::shared_ptr<const NavigationGraph> navigation;  // null without geodesic navigation
  std::vector<int> share_need;                        // share_needs by target id; empty without the share rule or a network
};

// The share rule's needs (AgentParams::share) by target id: an even share,
// floor(N / T) of the N = agents.count agents for each of the T targets,
// when N >= sectors x T (sectors: metrics.sectors); else `sectors` each for
// as many targets as N fills, in the order of priority (then id), the rest
// for the next and none for the others. Fixed for a scene.
std::vector<int> share_needs(const Scene& scene);
// The share rule's needs of `scene`, also what a network's deficit factor
// reads (empty when its controller is not AGENT with the share rule or
// decision.model mlp).
std::span<const int> agent_share_needs(const Scene& scene);

// The navigation graph of `scene` when its controller is AGENT with
// geodesic navigation, else null.
const NavigationGraph* agent_navigation(const Scene& scene);

class AgentController final : public Controller {
 public:
  // `corner_bound`: at least the number of nodes of the scene's navigation
  // graph (its polygons' vertices + 8 per circle), for the step values'
  // size; only read with Navigation::geodesic.
  explicit AgentController(AgentParams params, int corner_bound = 0);
  std::string_view name() const override { return "agent"; }
  // AGENT's neighbour radius is r_arep, the reach of the agents' repulsion
  // (Eq. 5): no agent farther away changes a command. The simulation sizes
  // its neighbour grid by it (cells one radius high).
  double sensing_range() const override { return params_.r_arep; }
  double count_radius() const override { return params_.count_mode == CountMode::radius ? params_.count_radius : 0.0; }
  Command command(const Observation& obs, std::span<double> next_memory) const override;
  void commands(std::span<const Observation> batch, std::span<double> next_memory, std::span<Command> out) const override;
  // Per target (four arrays indexed by target id, padded to whole blocks):
  // its x and y, and the constant part of Seq (count and priority terms)
  // without and with the agent itself counted.
  std::size_t step_values_size(int targets) const override;
  void prepare_step(const Scene& scene, std::span<const TargetView> targets, std::span<double> values) const override;
  const AgentParams& params() const { return params_; }
  // Metres beyond which an obstacle cannot affect the command.
  double obstacle_range() const override { return obstacle_range_; }
  // Geodesic navigation: the scene's navigation graph (AgentSceneData), and
  // the paths along it.
  std::shared_ptr<const ControllerSceneData> prepare_scene(const Scene& scene) const override;
  bool plans_paths(const Scene& scene) const override { return agent_navigation(scene) != nullptr; }
  std::vector<Vec2> path(const Scene& scene, Vec2 from, Vec2 to) const override;

 private:
  // The geodesic mode's decision and approach for one agent.
  void geodesic_choice(const NavigationGraph& g, const agent_detail::SeqWeights& W, const agent_detail::NetworkPlan* network,
                       std::span<const int> network_need, std::span<const int> share_need, const Observation& obs, int& chosen,
                       Vec2& approach, Vec2& toward) const;
  int corner_bound_ = 0;
  void batch_commands(std::span<const Observation> batch, std::span<Command> out) const;
  AgentParams params_;
  BrakingCurve approach_curve_, wall_curve_, obstacle_curve_;
  double wall_range_;
  double obstacle_range_;
};

// Reads AgentParams from the scenario block `controller.agent`, the unset
// keys taking preset paper's defaults (agents of v_limit m/step, radius 0).
AgentParams read_agent_params(ParamReader& r, double v_limit);
// The same, the unset keys taking `defaults` (agent_defaults).
AgentParams read_agent_params(ParamReader& r, const AgentParams& defaults);
// AGENT's defaults under a preset, for agents of v_limit m/step and
// body_radius metres: paper, the published form (AgentParams{}); entrap,
// the braking form with r_wall 1 m from the body's surface and geodesic
// navigation whose paths keep the body, r_wall and one more radius off every
// corner (docs/reference/agent.md).
AgentParams agent_defaults(Preset preset, double v_limit, double body_radius);

// The registry's factory of "agent": the parameters read from `r`, checked
// against `scene` (geodesic navigation needs at most max_navigation_corners
// obstacle corners).
std::unique_ptr<Controller> make_agent_controller(ParamReader& r, const Scene& scene);

}  // namespace entrap

ENTRAP_PUBLIC_END
