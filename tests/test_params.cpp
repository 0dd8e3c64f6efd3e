#include "entrap/params.hpp"
#include "internal/param_front.hpp"

#include <gtest/gtest.h>

using namespace entrap;

namespace {
struct Doc {
  YAML::Node root;
  std::shared_ptr<SourceInfo> src = std::make_shared<SourceInfo>();
  Json out;
  explicit Doc(const std::string& text) : root(YAML::Load(text)) { src->file = "f.yaml"; }
  ParamReader reader() { return yaml_reader(root, "", src, &out); }
};

std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const ScenarioError& e) {
    return e.what();
  }
  return "no error";
}
}  // namespace

TEST(ParamReader, DefaultsAreRecorded) {
  Doc d("a: 2\n");
  auto r = d.reader();
  EXPECT_EQ(r.number("a", 1.0, Range::positive()), 2.0);
  EXPECT_EQ(r.number("b", 7.0, Range::positive()), 7.0);
  EXPECT_EQ(r.integer("n", 3, 1, 10), 3);
  EXPECT_EQ(r.choice("mode", "x", {"x", "y"}), "x");
  r.finish();
  EXPECT_EQ(d.out.dump(), R"({"a":2.0,"b":7.0,"n":3,"mode":"x"})");
}

TEST(ParamReader, ErrorsNameLineColumnPathAndAllowed) {
  Doc d("agents:\n  count: 0\n  speed: -1\n  name: [1]\n  v: .nan\n  w: abc\n");
  auto top = d.reader();
  auto a = top.child("agents");
  EXPECT_EQ(error_of([&] { a.integer("count", 1, 1, 100); }), "f.yaml:2:10: agents.count: must be an integer in [1, 100], got 0");
  EXPECT_EQ(error_of([&] { a.number("speed", 1, Range::non_negative()); }), "f.yaml:3:10: agents.speed: must be >= 0, got -1");
  EXPECT_EQ(error_of([&] { a.text("name", ""); }), "f.yaml:4:9: agents.name: expected a text, got a list");
  EXPECT_EQ(error_of([&] { a.number("v", 1, Range::positive()); }), "f.yaml:5:6: agents.v: must be a finite number > 0, got .nan");
  EXPECT_EQ(error_of([&] { a.number("w", 1, Range::closed(0, 1)); }), "f.yaml:6:6: agents.w: expected a number in [0, 1], got 'abc'");
}

TEST(ParamReader, UnknownKeySuggestsClosest) {
  Doc d("cuont: 3\n");
  auto r = d.reader();
  r.integer("count", 1, 1, 10);
  r.number("radius", 1, Range::positive());
  EXPECT_EQ(error_of([&] { r.finish(); }), "f.yaml:1:1: cuont: unknown key; did you mean 'count'? (allowed here: count, radius)");
}

TEST(ParamReader, ChoiceSuggests) {
  Doc d("motion: levvy\n");
  auto r = d.reader();
  EXPECT_EQ(error_of([&] {
              r.choice("motion", "levy", {"levy", "stationary"});
            }),
            "f.yaml:1:9: motion: unknown value 'levvy'; did you mean 'levy'? (allowed: levy, stationary)");
}

TEST(ParamReader, PointsAndOverrides) {
  Doc d("p: [1, 2]\nq: [[0, 0], [1]]\n");
  d.src->overridden.insert("p");
  auto r = d.reader();
  EXPECT_EQ(r.point("p"), (Vec2{1, 2}));
  EXPECT_EQ(error_of([&] { r.points("q"); }), "f.yaml:2:13: q[1]: expected a point [x, y] in metres, got a list");
  // A value that came from --set is reported at the option, not at a line.
  EXPECT_EQ(error_of([&] { r.fail("p", "bad"); }), "--set: p: bad");
}

TEST(ClosestWord, FindsNearAndRejectsFar) {
  EXPECT_EQ(closest_word("raduis", {"radius", "count"}), "radius");
  EXPECT_EQ(closest_word("zzzzzz", {"radius", "count"}), "");
}

// One key.path=value, as --set, --vary and --param read it.
TEST(KeyAssignment, PathKeysAndValue) {
  const KeyAssignment a = parse_key_assignment("--set", "controller.agent.r_arep=25", "value", "agents.count=20");
  EXPECT_EQ(a.path, "controller.agent.r_arep");
  EXPECT_EQ(a.keys, (std::vector<std::string>{"controller", "agent", "r_arep"}));
  EXPECT_EQ(a.value, "25");
  // The value is everything after the first '=' (a YAML map may hold more).
  const KeyAssignment b = parse_key_assignment("--set", "agents.failures={mode: stop, at_step: 5}", "value", "x=1");
  EXPECT_EQ(b.keys, (std::vector<std::string>{"agents", "failures"}));
  EXPECT_EQ(b.value, "{mode: stop, at_step: 5}");
  EXPECT_EQ(parse_key_assignment("--vary", "seed=", "V1,V2,...", "x=1").value, "");
  auto message = [](const std::string& spec) {
    try {
      parse_key_assignment("--set", spec, "value", "agents.count=20");
    } catch (const ScenarioError& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  EXPECT_EQ(message("novalue"), "--set novalue: expected key.path=value (for example agents.count=20)");
  EXPECT_EQ(message("=3"), "--set =3: expected key.path=value (for example agents.count=20)");
  EXPECT_EQ(message("a..b=3"), "--set a..b: a..b: empty key in the path");
  EXPECT_EQ(message(".a=3"), "--set .a: .a: empty key in the path");
  EXPECT_EQ(message("a.=3"), "--set a.: a.: empty key in the path");
}
