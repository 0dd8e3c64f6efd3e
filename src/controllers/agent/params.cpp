// AGENT's parameters: read from the scenario's controller.agent block
// (docs/reference/scenarios.md lists the keys), and the controller built from them.
#include <algorithm>
#include <cmath>

#include "entrap/agent.hpp"
#include "entrap/navigation.hpp"
#include "entrap/params.hpp"
#include "entrap/scene.hpp"

namespace entrap {

AgentController::AgentController(AgentParams params, int corner_bound)
    : params_(params),
      approach_curve_(params.a_t, params.p_t),
      wall_curve_(params.wall.a, params.wall.p),
      obstacle_curve_(params.obstacle.a, params.obstacle.p),
      wall_range_(virtual_agent_range(params.wall, params.wall_form, params.v_limit, params.body_radius)),
      obstacle_range_(virtual_agent_range(params.obstacle, params.wall_form, params.v_limit, params.body_radius)) {
  corner_bound_ = params.navigation == Navigation::geodesic ? std::max(0, corner_bound) : 0;
}

namespace {

// The entrap preset's safe distance from a body's surface, metres
// (docs/reference/agent.md).
constexpr double entrap_r_wall = 1.0;

VirtualAgentParams read_virtual(ParamReader r, const VirtualAgentParams& d) {
  VirtualAgentParams v;
  v.r_wall = r.number("r_wall", d.r_wall, Range::non_negative());
  v.C = r.number("C_d", d.C, Range::non_negative());
  v.a = r.number("a_d", d.a, Range::positive());
  v.p = r.number("p_d", d.p, Range::positive());
  v.v_shill = r.number("v_shill", d.v_shill, Range::non_negative());
  r.finish();
  return v;
}

// decision.mlp: the network's factors, hidden widths, activation and
// weights, checked against each other.
SeqNetwork read_network(ParamReader m, const SeqNetwork& d) {
  SeqNetwork net = d;
  const auto& names = seq_network_factors();
  if (m.has("factors")) net.factors = m.words("factors", names);
  if (net.factors.empty()) net.factors = names;
  for (size_t i = 0; i < net.factors.size(); ++i)
    for (size_t j = 0; j < i; ++j)
      if (net.factors[i] == net.factors[j]) m.fail("factors", "the factor '" + net.factors[i] + "' is given twice; give each once");
  if (m.has("hidden")) {
    net.hidden.clear();
    for (const double h : m.numbers("hidden", Range{1.0, static_cast<double>(SeqNetwork::max_width)}))
      if (h != std::floor(h))
        m.fail("hidden", "expected whole numbers of neurons, got " + std::to_string(h));
      else
        net.hidden.push_back(static_cast<int>(h));
  }
  if (net.hidden.size() > static_cast<size_t>(SeqNetwork::max_layers))
    m.fail("hidden", "at most " + std::to_string(SeqNetwork::max_layers) + " hidden layers, got " + std::to_string(net.hidden.size()));
  net.tanh = m.choice("activation", net.tanh ? "tanh" : "relu", {"relu", "tanh"}) == "tanh";
  if (!m.has("weights") && net.weights.empty()) m.fail("weights", "is required: the network's weights, layer after layer");
  if (m.has("weights")) net.weights = m.numbers("weights", Range::any());
  if (net.weights.size() != net.size()) {
    std::string shape = std::to_string(net.factors.size());
    for (const int h : net.hidden) shape += " -> " + std::to_string(h);
    m.fail("weights", "expected " + std::to_string(net.size()) + " weights for the layers " + shape +
                          " -> 1 (each layer: inputs x outputs, then outputs biases), got " + std::to_string(net.weights.size()));
  }
  m.finish();
  return net;
}

}  // namespace

// The entrap preset's safe distance from a body's surface, metres, and the
// navigation paths' margin beyond it (docs/reference/agent.md).

AgentParams agent_defaults(Preset preset, double v_limit, double body_radius) {
  AgentParams P;
  P.v_limit = v_limit;
  P.body_radius = body_radius;
  if (preset == Preset::paper) return P;
  P.wall_form = WallForm::braking;
  P.queue = true;
  // The share rule, needed agents kept within 2.5 agents' worth of Seq
  // (docs/reference/agent.md, "The share rule": chosen by a tune across
  // scenes and the paper scene's intervals); damped switching in count mode
  // committed only (the sentinel, resolved once count_mode is read).
  P.share = true;
  P.share_rate = 0.5;
  P.share_hold = 2.5;
  P.damping = -1.0;
  P.wall.r_wall = P.obstacle.r_wall = entrap_r_wall;
  P.navigation = Navigation::geodesic;
  P.navigation_clearance = 0.0;  // from the body and the obstacles' r_wall, once read
  return P;
}

std::unique_ptr<Controller> make_agent_controller(ParamReader& params, const Scene& scene) {
  // The graph is built once per scene, in O(nodes^3): keep it to scenes it
  // suits (a default of geodesic is direct beyond them; asked for, it is
  // an error).
  const int bound = navigation_corner_bound(scene);
  AgentParams defaults = agent_defaults(scene.preset, scene.agent.v_limit, scene.agent.radius);
  if (bound > max_navigation_corners) defaults.navigation = Navigation::direct;
  const AgentParams P = read_agent_params(params, defaults);
  if (P.navigation == Navigation::geodesic && bound > max_navigation_corners)
    params.fail("navigation", "geodesic navigation handles scenes of up to " + std::to_string(max_navigation_corners) +
                                  " obstacle corners (polygon vertices + 8 per circle); this one has " + std::to_string(bound) +
                                  " (use navigation: direct)");
  return std::make_unique<AgentController>(P, bound);
}

AgentParams read_agent_params(ParamReader& r, double v_limit) { return read_agent_params(r, agent_defaults(Preset::paper, v_limit, 0.0)); }

AgentParams read_agent_params(ParamReader& r, const AgentParams& defaults) {
  AgentParams P = defaults;
  P.v_f = r.number("v_f", P.v_f, Range::non_negative());
  P.C_t = r.number("C_t", P.C_t, Range::non_negative());
  P.a_t = r.number("a_t", P.a_t, Range::positive());
  P.p_t = r.number("p_t", P.p_t, Range::positive());
  P.R_entrap = r.number("R_entrap", P.R_entrap, Range::non_negative());
  P.clip_approach = r.boolean("clip_approach", P.clip_approach);
  P.r_arep = r.number("r_arep", P.r_arep, Range::non_negative());
  P.p_arep = r.number("p_arep", P.p_arep, Range::non_negative());
  P.r_trep = r.number("r_trep", P.r_trep, Range::non_negative());
  P.queue = r.boolean("queue", P.queue);
  P.p_trep = r.number("p_trep", P.p_trep, Range::non_negative());
  {
    const char* forms[] = {"vasarhelyi", "literal", "braking"};
    const std::string form = r.choice("wall_form", forms[static_cast<int>(P.wall_form)], {"vasarhelyi", "literal", "braking"});
    P.wall_form = form == "literal" ? WallForm::literal : form == "braking" ? WallForm::braking : WallForm::vasarhelyi;
  }
  P.wall = read_virtual(r.child("wall"), P.wall);
  // (The obstacles take the walls' values unless set.)
  P.obstacle = read_virtual(r.child("obstacle"), P.wall);
  ParamReader d = r.child("decision");
  ParamReader w = d.child("weights");
  P.w_distance = w.number("distance", P.w_distance, Range::any());
  P.w_count = w.number("count", P.w_count, Range::any());
  P.w_priority = w.number("priority", P.w_priority, Range::any());
  w.finish();
  P.count_mode = d.choice("count_mode", P.count_mode == CountMode::radius ? "radius" : "committed", {"committed", "radius"}) == "radius"
                     ? CountMode::radius
                     : CountMode::committed;
  P.count_radius = d.number("count_radius", P.count_radius, Range::positive());
  P.hysteresis = d.number("hysteresis", P.hysteresis, Range::non_negative());
  P.redecide = d.number("redecide", P.redecide, Range{0.0, 1.0, true, false});
  // (-1 in the defaults: 0.5 with committed counts, whose herds it damps; 0 with radius counts, which do not flip-flop.)
  if (P.damping < 0.0) P.damping = P.count_mode == CountMode::committed ? 0.5 : 0.0;
  P.damping = d.number("damping", P.damping, Range::non_negative());
  P.share = d.choice("allocation", P.share ? "share" : "seq", {"seq", "share"}) == "share";
  if (P.share) {
    P.share_rate = d.number("share_rate", P.share_rate, Range{0.0, 1.0, true, false});
    P.share_hold = d.number("share_hold", P.share_hold, Range::non_negative());
  } else
    for (const char* key : {"share_rate", "share_hold"})
      if (d.has(key)) d.fail(key, "applies to allocation: share only");
  P.model = d.choice("model", P.model == DecisionModel::mlp ? "mlp" : "linear", {"linear", "mlp"}) == "mlp" ? DecisionModel::mlp
                                                                                                            : DecisionModel::linear;
  if (P.model == DecisionModel::mlp)
    P.network = read_network(d.child("mlp"), P.network);
  else if (d.has("mlp"))
    d.fail("mlp", "applies to model: mlp only");
  d.finish();
  P.navigation = r.choice("navigation", P.navigation == Navigation::geodesic ? "geodesic" : "direct", {"direct", "geodesic"}) == "geodesic"
                     ? Navigation::geodesic
                     : Navigation::direct;
  // (0 in the defaults: the body's radius, the obstacles' r_wall and a margin of one radius.)
  // (A body's radius of margin: 2 m for the 0.5 m agents, 0.166 m for E-puck2 robots.)
  if (P.navigation_clearance == 0.0) P.navigation_clearance = 2.0 * P.body_radius + P.obstacle.r_wall;
  if (P.navigation == Navigation::geodesic)
    // (> 0: with 0 the nodes sit on the corners, touch the obstacles and are dropped.)
    P.navigation_clearance = r.number("navigation_clearance", P.navigation_clearance, Range::positive());
  else if (r.has("navigation_clearance"))
    r.fail("navigation_clearance", "applies to navigation: geodesic only");
  r.finish();
  return P;
}

}  // namespace entrap
