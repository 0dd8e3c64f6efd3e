// Tuning's pieces: parameters and their scales, statistics over runs,
// objectives and constraints as text, and one evaluation.
#include "entrap/tuning.hpp"

#include <gtest/gtest.h>
#include <cmath>

#include "entrap/statistics.hpp"

using namespace entrap;

TEST(TuneParameter, ParsesBoundsScalesAndFlags) {
  TuneParameter p = parse_tune_parameter("controller.agent.v_f=0.5:2");
  EXPECT_EQ(p.key, "controller.agent.v_f");
  EXPECT_EQ(p.lo, 0.5);
  EXPECT_EQ(p.hi, 2.0);
  EXPECT_FALSE(p.log);
  EXPECT_FALSE(p.integer);
  EXPECT_EQ(p.value(1.25), 1.25);
  EXPECT_EQ(p.value(7.0), 2.0);  // clamped into the bounds
  p = parse_tune_parameter("a.b=0.01:100:log");
  EXPECT_TRUE(p.log);
  EXPECT_NEAR(p.coordinate_lo(), std::log(0.01), 1e-15);
  EXPECT_NEAR(p.value(0.5 * (p.coordinate_lo() + p.coordinate_hi())), 1.0, 1e-12);  // the geometric middle
  p = parse_tune_parameter("agents.count=6.5:96:int");
  EXPECT_TRUE(p.integer);
  EXPECT_EQ(p.value(6.6), 7.0);  // the nearest integer inside the bounds
  EXPECT_EQ(p.value(40.4), 40.0);
  EXPECT_EQ(p.text(40.0), "40");
  p = parse_tune_parameter("x=1:1000:int:log");
  EXPECT_TRUE(p.integer && p.log);
  // The written value reads back exactly.
  const TuneParameter q = parse_tune_parameter("k=0:1");
  const double v = 0.1 + 0.2;
  EXPECT_EQ(std::stod(q.text(v)), v);
}

TEST(TuneParameter, RejectsWhatCannotBeSearched) {
  for (const char* bad : {"x", "=1:2", "x=1", "x=2:1", "x=1:1", "x=0:1:log", "x=-1:1:log", "x=a:1", "x=1:b", "x=1:2:log:log", "x=1:2:cubic",
                          "x=1.2:1.8:int", "a..b=1:2", "obstacles.3.radius=1:2", "x=nan:1", "x=1:inf"})
    EXPECT_THROW(parse_tune_parameter(bad), ScenarioError) << bad;
}

TEST(RunStatistic, ParsesAndComputes) {
  const auto known = tunable_indicators();
  const std::vector<double> v = {4, 1, 3, 2, 10};
  RunStatistic s = parse_run_statistic("mean(mean_sector_occupancy)", known, "--minimize");
  EXPECT_EQ(s.indicator, "mean_sector_occupancy");
  EXPECT_EQ(s.of(v), 4.0);
  s = parse_run_statistic(" median( collision_pair_steps ) ", known, "--minimize");
  EXPECT_EQ(s.indicator, "collision_pair_steps");
  EXPECT_EQ(s.of(v), 3.0);
  s = parse_run_statistic("p90(contacts)", known, "--minimize");
  EXPECT_EQ(s.kind, RunStatistic::Kind::quantile);
  EXPECT_DOUBLE_EQ(s.of(v), 4 + 0.6 * 6);  // type 7: h = 0.9 * 4 = 3.6 between 4 and 10
  EXPECT_EQ(parse_run_statistic("min(contacts)", known, "x").of(v), 1.0);
  EXPECT_EQ(parse_run_statistic("max(contacts)", known, "x").of(v), 10.0);
  EXPECT_EQ(parse_run_statistic("p0(contacts)", known, "x").of(v), 1.0);
  EXPECT_EQ(parse_run_statistic("p100(contacts)", known, "x").of(v), 10.0);
  EXPECT_EQ(parse_run_statistic("p50(contacts)", known, "x").of(v), median(v));
  for (const char* bad : {"mean(nope)", "avg(contacts)", "mean contacts", "p101(contacts)", "p(contacts)", "mean(contacts", ""})
    EXPECT_THROW(parse_run_statistic(bad, known, "--minimize"), ScenarioError) << bad;
}

TEST(TuneConstraint, ParsesBothDirectionsAndMeasuresViolation) {
  const auto known = tunable_indicators();
  const TuneConstraint lo = parse_tune_constraint("mean(min_inter_agent_distance_m) >= 2", known);
  EXPECT_TRUE(lo.at_least);
  EXPECT_EQ(lo.bound, 2.0);
  EXPECT_TRUE(lo.holds(2.0));
  EXPECT_FALSE(lo.holds(1.5));
  EXPECT_EQ(lo.violation(1.5), 0.5);
  const TuneConstraint hi = parse_tune_constraint("p90(collision_pair_steps)<=0", known);
  EXPECT_FALSE(hi.at_least);
  EXPECT_TRUE(hi.holds(0.0));
  EXPECT_EQ(hi.violation(3.0), 3.0);
  for (const char* bad : {"mean(contacts) > 2", "mean(contacts) >= x", "mean(contacts) == 1", ">= 2"})
    EXPECT_THROW(parse_tune_constraint(bad, known), ScenarioError) << bad;
}

TEST(TuneProblem, EvaluatesOverTheSeedsAsRunManyDoes) {
  TuneSpec spec;
  spec.scenario = "paper-two-targets";
  spec.sets = {"steps=80"};
  spec.parameters = {parse_tune_parameter("controller.agent.v_f=0.5:2")};
  const auto known = tunable_indicators();
  spec.objectives = {{parse_run_statistic("mean(mean_sector_occupancy)", known, "x"), true},
                     {parse_run_statistic("max(first_step_all_targets_entrapped_at_once)", known, "x"), false}};
  spec.constraints = {parse_tune_constraint("min(min_inter_agent_distance_m) >= 1000", known)};
  spec.seeds = 3;
  const TuneProblem problem(spec);
  const auto e = problem.evaluate({1.5}, 4, 3);
  ASSERT_TRUE(e);
  ASSERT_EQ(e->runs.size(), 3u);
  // The same runs as run_many of the scenario with the value set.
  const LoadedScenario l = load_scenario("paper-two-targets", {"steps=80", "controller.agent.v_f=1.5"});
  const auto runs = run_many({l}, 4, 3);
  ASSERT_TRUE(runs);
  std::vector<double> occ;
  for (const auto& r : *runs) occ.push_back(r["mean_sector_occupancy"].get<double>());
  EXPECT_EQ(e->objectives[0], mean(occ));
  // Never entrapping all at once in 80 steps counts as steps + 1.
  // (Both at once within 80 steps is rare: at least one run never gets there.)
  bool never = false;
  double latest = 0.0;
  for (const auto& r : e->runs) {
    const auto& v = r["first_step_all_targets_entrapped_at_once"];
    never = never || !v.is_number();
    latest = std::max(latest, v.is_number() ? v.get<double>() : 81.0);
  }
  EXPECT_TRUE(never);
  EXPECT_EQ(e->objectives[1], latest);
  EXPECT_EQ(e->objectives[1], 81.0);
  EXPECT_FALSE(e->feasible);  // no run keeps agents 1 km apart
  EXPECT_EQ(problem.never_value("first_step_one_target_entrapped", *l.scene), 81.0);
  EXPECT_THROW(problem.never_value("mean_sector_occupancy", *l.scene), std::runtime_error);
  // A stated --never value is used instead.
  TuneSpec with_never = spec;
  with_never.never["first_step_all_targets_entrapped_at_once"] = 5000;
  EXPECT_EQ(TuneProblem(with_never).never_value("first_step_all_targets_entrapped_at_once", *l.scene), 5000.0);
}

TEST(TuneProblem, ChecksEveryParameterAtBothBounds) {
  TuneSpec spec;
  spec.objectives = {{parse_run_statistic("mean(mean_sector_occupancy)", tunable_indicators(), "x"), true}};
  spec.parameters = {parse_tune_parameter("agents.count=2:200000000:int")};  // above agents.count's range at the top
  EXPECT_THROW(TuneProblem{spec}, ScenarioError);
  spec.parameters = {parse_tune_parameter("controller.agent.nope=1:2")};
  try {
    TuneProblem p{spec};
    FAIL();
  } catch (const ScenarioError& e) {
    EXPECT_EQ(e.file(), "--param controller.agent.nope");
  }
  spec.parameters = {parse_tune_parameter("agents.count=4:12:int")};
  EXPECT_NO_THROW(TuneProblem{spec});
}

// Across scenarios: each statistic is taken per scenario, over its own
// seeds, then their mean or the worst of them (by the objective's or the
// constraint's direction); one scenario gives its statistic itself.
TEST(TuneProblem, AggregatesAcrossScenarios) {
  const auto known = tunable_indicators();
  TuneSpec one;
  one.sets = {"steps=120"};
  one.parameters = {parse_tune_parameter("controller.agent.v_f=0.5:2")};
  one.objectives = {{parse_run_statistic("mean(mean_sector_occupancy)", known, "x"), true},
                    {parse_run_statistic("mean(mean_grouping_imbalance)", known, "x"), false}};
  one.constraints = {parse_tune_constraint("min(min_inter_agent_distance_m) >= 0.5", known),
                     parse_tune_constraint("mean(mean_grouping_imbalance) <= 100", known)};
  one.seeds = 3;
  TuneSpec other = one;
  other.scenario = "open-arena";
  TuneSpec both = one;
  both.more_scenarios = {"open-arena"};
  const auto a = TuneProblem(one).evaluate({1.2}, 1, 3), b = TuneProblem(other).evaluate({1.2}, 1, 3);
  const auto m = TuneProblem(both).evaluate({1.2}, 1, 3);
  ASSERT_TRUE(a && b && m);
  ASSERT_EQ(m->runs.size(), 6u);  // scenario by scenario
  EXPECT_EQ(m->runs[0].dump(), a->runs[0].dump());
  EXPECT_EQ(m->runs[3].dump(), b->runs[0].dump());
  for (size_t i = 0; i < 2; ++i) EXPECT_EQ(m->objectives[i], (a->objectives[i] + b->objectives[i]) / 2.0) << i;
  for (size_t i = 0; i < 2; ++i) EXPECT_EQ(m->constraints[i], (a->constraints[i] + b->constraints[i]) / 2.0) << i;
  both.across = TuneSpec::Across::worst;
  const auto w = TuneProblem(both).evaluate({1.2}, 1, 3);
  ASSERT_TRUE(w);
  EXPECT_EQ(w->objectives[0], std::min(a->objectives[0], b->objectives[0]));    // maximised: the lower is worse
  EXPECT_EQ(w->objectives[1], std::max(a->objectives[1], b->objectives[1]));    // minimised: the higher is worse
  EXPECT_EQ(w->constraints[0], std::min(a->constraints[0], b->constraints[0]));  // >=: the lower is worse
  EXPECT_EQ(w->constraints[1], std::max(a->constraints[1], b->constraints[1]));  // <=: the higher is worse
  EXPECT_NE(a->objectives[0], b->objectives[0]);  // (the two scenes differ, so the aggregate is tested)
  // A scenario where a tuned key cannot go is an error before anything runs.
  TuneSpec bad = both;
  bad.more_scenarios = {"no-such-scenario"};
  EXPECT_THROW(TuneProblem{bad}, ScenarioError);
}
