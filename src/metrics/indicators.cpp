#include "entrap/indicators.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <fstream>
#include <limits>
#include <numbers>
#include <numeric>
#include <stdexcept>

#include "entrap/run_folder.hpp"

namespace entrap {

Indicators::Indicators(IndicatorParams params, int agents, int targets)
    : params_(params),
      agents_(agents),
      targets_(targets),
      prev_vx_(agents),
      prev_vy_(agents),
      prev_x_(agents),
      prev_y_(agents),
      prev_target_(agents, -1),
      travelled_(agents, 0.0),
      corr_(agents, 1.0),
      first_each_(targets),
      sum_near_(targets),
      sum_committed_(targets),
      sum_occupancy_(targets),
      steps_entrapped_(targets),
      overall_min_distance_(std::numeric_limits<double>::infinity()),
      failed_step_(agents, -1) {
  last_.near.resize(targets);
  last_.committed.resize(targets);
  last_.near_committed.resize(targets);
  last_.occupied.resize(targets);
}

namespace {

// Smallest pairwise distance and the number of pairs closer than `touch`,
// by a sweep over x (exact).
std::pair<double, int> closest_pairs(std::vector<Vec2>& p, double touch) {
  std::sort(p.begin(), p.end(), [](Vec2 a, Vec2 b) { return a.x < b.x || (a.x == b.x && a.y < b.y); });
  double best = std::numeric_limits<double>::infinity();
  int touching = 0;
  for (size_t i = 0; i < p.size(); ++i)
    for (size_t j = i + 1; j < p.size(); ++j) {
      const double dx = p[j].x - p[i].x;
      if (dx >= std::max(best, touch)) break;
      const double d = norm(p[j] - p[i]);
      best = std::min(best, d);
      touching += d < touch;
    }
  return {best, touching};
}

}  // namespace

void Indicators::add(const State& s) {
  StepIndicators& r = last_;
  r.step = s.step;
  const int S = params_.sectors;
  const double sector = 2.0 * std::numbers::pi / S;
  const double cr2 = params_.count_radius * params_.count_radius;
  const double sr2 = params_.sector_radius * params_.sector_radius;
  bool all = targets_ > 0;
  bool any = false;
  std::vector<char> occupied(S);
  // Only working agents count (failures: the state says who has failed).
  int working = agents_;
  std::vector<char> works;
  if (!s.failed_at.empty()) {
    works.resize(agents_);
    working = 0;
    for (int i = 0; i < agents_; ++i) {
      works[i] = s.working(i);
      working += works[i];
      if (!works[i] && failed_step_[i] < 0) failed_step_[i] = s.step;
    }
  }
  auto counted = [&](int i) { return works.empty() || works[i]; };
  r.working = working;
  for (int k = 0; k < targets_; ++k) {
    const Vec2 t = s.targets[k].position;
    int near = 0, committed = 0, both = 0;
    std::fill(occupied.begin(), occupied.end(), 0);
    for (int i = 0; i < agents_; ++i) {
      if (!counted(i)) continue;
      const Vec2 d = s.position_of(i) - t;
      const double d2 = norm2(d);
      const bool is_near = d2 < cr2, is_committed = s.target_of(i) == k;
      near += is_near;
      committed += is_committed;
      both += is_near && is_committed;
      if (d2 < sr2 && d2 > 0.0) {
        double a = std::atan2(d.y, d.x);
        if (a < 0.0) a += 2.0 * std::numbers::pi;
        occupied[std::min(S - 1, static_cast<int>(a / sector))] = 1;
      }
    }
    r.near[k] = near;
    r.committed[k] = committed;
    r.near_committed[k] = both;
    r.occupied[k] = static_cast<int>(std::count(occupied.begin(), occupied.end(), 1));
    const bool entrapped = r.occupied[k] == S;
    all = all && entrapped;
    any = any || entrapped;
    if (entrapped && !first_each_[k]) first_each_[k] = s.step;
    sum_near_[k] += near;
    sum_committed_[k] += committed;
    sum_occupancy_[k] += static_cast<double>(r.occupied[k]) / S;
    steps_entrapped_[k] += entrapped;
  }
  // Path lengths, velocity correlation and decision switches (from step 1).
  double corr_sum = 0.0;
  for (int i = 0; i < agents_; ++i) {
    const Vec2 p = s.position_of(i), v = s.velocity_of(i);
    const int target = s.target_of(i);
    if (steps_seen_ > 0) travelled_[i] += norm(p - Vec2{prev_x_[i], prev_y_[i]});
    if (steps_seen_ > 0 && counted(i)) {
      const Vec2 u{prev_vx_[i], prev_vy_[i]};
      const double a = norm(v), b = norm(u);
      corr_[i] = (a == 0.0 && b == 0.0) ? 1.0 : (a == 0.0 || b == 0.0) ? 0.0 : std::clamp(dot(v, u) / (a * b), -1.0, 1.0);
      corr_sum += corr_[i];
      switches_ += prev_target_[i] >= 0 && target != prev_target_[i];
    }
    prev_x_[i] = p.x;
    prev_y_[i] = p.y;
    prev_vx_[i] = v.x;
    prev_vy_[i] = v.y;
    prev_target_[i] = target;
  }
  r.mean_velocity_correlation = steps_seen_ > 0 && working > 0 ? corr_sum / working : 1.0;
  if (steps_seen_ > 0) {
    sum_corr_ += corr_sum;
    corr_count_ += working;
    working_steps_ += working;
  }
  steps_all_entrapped_ += all;
  // Grouping imbalance: mean |agents near target k - agents / targets|.
  if (targets_ > 0) {
    double dev = 0.0;
    for (int k = 0; k < targets_; ++k) dev += std::abs(r.near[k] - static_cast<double>(working) / targets_);
    sum_imbalance_ += dev / targets_;
  }
  if (any && !first_one_) first_one_ = s.step;
  if (all && !first_all_) {
    first_all_ = s.step;
    distance_to_entrap_ = agents_ > 0 ? std::accumulate(travelled_.begin(), travelled_.end(), 0.0) / agents_ : 0.0;
  }
  // Safety: the closest pair and collisions.
  std::vector<Vec2> pos;
  pos.reserve(agents_);
  for (int i = 0; i < agents_; ++i)
    if (counted(i)) pos.push_back(s.position_of(i));
  const auto [closest, touching] = closest_pairs(pos, 2.0 * params_.body_radius);
  r.min_distance = closest;
  r.collisions = touching;
  overall_min_distance_ = std::min(overall_min_distance_, closest);
  total_collisions_ += touching;
  ++steps_seen_;
}

std::optional<std::int64_t> Indicators::first_all_each() const {
  std::int64_t latest = 0;
  for (const auto& f : first_each_) {
    if (!f) return std::nullopt;
    latest = std::max(latest, *f);
  }
  return first_each_.empty() ? std::nullopt : std::optional<std::int64_t>(latest);
}

namespace {
Json step_or_never(const std::optional<std::int64_t>& s) { return s ? Json(*s) : Json("never"); }
}  // namespace

Json Indicators::summary() const {
  Json j;
  j["params"] = {{"count_radius", params_.count_radius},
                 {"sectors", params_.sectors},
                 {"sector_radius", params_.sector_radius},
                 {"body_radius", params_.body_radius}};
  j["steps"] = steps_seen_ > 0 ? steps_seen_ - 1 : 0;
  j["first_step_one_target_entrapped"] = step_or_never(first_one_);
  j["first_step_all_targets_entrapped_at_once"] = step_or_never(first_all_);
  j["first_step_every_target_entrapped_at_least_once"] = step_or_never(first_all_each());
  if (params_.seconds_per_step > 0.0) {
    // The same moments in seconds, for comparison with real-robot times.
    const double dt = params_.seconds_per_step;
    auto seconds = [dt](std::optional<std::int64_t> s) { return s ? Json(static_cast<double>(*s) * dt) : Json("never"); };
    j["params"]["seconds_per_step"] = dt;
    j["first_time_one_target_entrapped_s"] = seconds(first_one_);
    j["first_time_all_targets_entrapped_at_once_s"] = seconds(first_all_);
    j["first_time_every_target_entrapped_at_least_once_s"] = seconds(first_all_each());
  }
  j["mean_distance_to_entrap_all_m"] = distance_to_entrap_ ? Json(*distance_to_entrap_) : Json("never");
  j["min_inter_agent_distance_m"] = std::isfinite(overall_min_distance_) ? Json(overall_min_distance_) : Json(nullptr);
  j["collision_pair_steps"] = total_collisions_;
  j["mean_velocity_correlation"] = corr_count_ > 0 ? Json(sum_corr_ / corr_count_) : Json(nullptr);
  // Per working agent-step (every agent-step without failures).
  const double agent_steps = params_.failures ? static_cast<double>(std::max<std::int64_t>(1, working_steps_))
                                              : static_cast<double>(agents_) * std::max<std::int64_t>(1, steps_seen_ - 1);
  j["decision_switches_per_agent_per_100_steps"] = 100.0 * switches_ / agent_steps;
  const double n = static_cast<double>(std::max<std::int64_t>(1, steps_seen_));
  j["fraction_of_steps_all_targets_entrapped"] = steps_all_entrapped_ / n;
  j["mean_grouping_imbalance"] = sum_imbalance_ / n;
  double occupancy = 0.0;
  for (int k = 0; k < targets_; ++k) occupancy += sum_occupancy_[k] / n;
  j["mean_sector_occupancy"] = targets_ > 0 ? occupancy / targets_ : 0.0;
  if (params_.failures) {
    // Who failed, and when (in id order).
    j["failures"] = Json::array();
    std::int64_t failed = 0;
    for (int i = 0; i < agents_; ++i)
      if (failed_step_[i] >= 0) {
        ++failed;
        j["failures"].push_back({{"id", i}, {"step", failed_step_[i]}});
      }
    j["agents_failed"] = failed;
    j["mean_working_agents"] = steps_seen_ > 1 ? Json(static_cast<double>(working_steps_) / (steps_seen_ - 1)) : Json(agents_);
  }
  j["targets"] = Json::array();
  for (int k = 0; k < targets_; ++k)
    j["targets"].push_back({{"id", k},
                            {"first_step_entrapped", step_or_never(first_each_[k])},
                            {"fraction_of_steps_entrapped", steps_entrapped_[k] / n},
                            {"mean_agents_near", sum_near_[k] / n},
                            {"mean_agents_committed", sum_committed_[k] / n},
                            {"mean_sector_occupancy", sum_occupancy_[k] / n}});
  return j;
}

std::string Indicators::csv_header() const {
  std::string h = "step,min_distance,collisions,mean_velocity_correlation";
  if (params_.failures) h += ",working";
  for (int k = 0; k < targets_; ++k) {
    const std::string t = std::to_string(k);
    for (const char* name : {",near_", ",committed_", ",near_committed_", ",occupied_"}) h.append(name).append(t);
  }
  h += '\n';
  return h;
}

std::string Indicators::csv_row() const {
  std::string row = std::to_string(last_.step);
  row += ',';
  append_number(row, last_.min_distance);
  row += ',';
  row.append(std::to_string(last_.collisions));
  row += ',';
  append_number(row, last_.mean_velocity_correlation);
  if (params_.failures) {
    row += ',';
    row.append(std::to_string(last_.working));
  }
  for (int k = 0; k < targets_; ++k)
    for (const int v : {last_.near[k], last_.committed[k], last_.near_committed[k], last_.occupied[k]}) {
      row += ',';
      row.append(std::to_string(v));
    }
  row += '\n';
  return row;
}

}  // namespace entrap
