#include "entrap/render/render.hpp"

#include <cairo.h>

#include <gtest/gtest.h>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "entrap/run_folder.hpp"
#include "entrap/scenario.hpp"

using namespace entrap;
namespace fs = std::filesystem;

namespace {

// A hand-built run folder: a 100 m arena with a square obstacle, one target
// at (30, 30), agent 0 committed to it at (50, 20), agent 1 uncommitted.
// Each test gets its own folder: ctest runs tests in parallel.
fs::path hand_built_run(const std::string& name) {
  const fs::path dir = fs::path(::testing::TempDir()) / ("entrap_render_" + name);
  fs::remove_all(dir);
  fs::create_directories(dir);
  const LoadedScenario l = parse_scenario(
      "arena: {width: 100, height: 100}\n"
      "obstacles: [{polygon: [[60, 60], [80, 60], [80, 80], [60, 80]]}]\n"
      "agents: {positions: [[50, 20], [10, 90]]}\n"
      "targets: {positions: [[30, 30]], motion: stationary}\n",
      "hand.yaml");
  std::ofstream(dir / "run.json") << Json{{"scenario", l.resolved}}.dump();
  std::ofstream trace(dir / "trace.csv");
  TraceWriter w(trace);
  State s = initial_state(*l.scene, 1);
  w.write(s);
  s.step = 1;
  s.target = {0, -1};
  w.write(s);
  return dir;
}

struct Pixels {
  cairo_surface_t* surface;
  explicit Pixels(const fs::path& png) : surface(cairo_image_surface_create_from_png(png.string().c_str())) {}
  ~Pixels() { cairo_surface_destroy(surface); }
  Rgb at(Vec2 p) const {
    cairo_surface_flush(surface);
    const unsigned char* data = cairo_image_surface_get_data(surface);
    const int stride = cairo_image_surface_get_stride(surface);
    const auto* px = reinterpret_cast<const std::uint32_t*>(data + static_cast<int>(p.y) * stride) + static_cast<int>(p.x);
    return {((*px >> 16) & 0xff) / 255.0, ((*px >> 8) & 0xff) / 255.0, (*px & 0xff) / 255.0};
  }
};

void expect_colour(Rgb got, Rgb want, const char* what) {
  EXPECT_NEAR(got.r, want.r, 0.02) << what;
  EXPECT_NEAR(got.g, want.g, 0.02) << what;
  EXPECT_NEAR(got.b, want.b, 0.02) << what;
}

}  // namespace

TEST(Render, PixelsAtKnownPlaces) {
  const fs::path dir = hand_built_run("pixels");
  const RunRecord run = load_run(dir);
  ASSERT_EQ(run.states.size(), 2u);
  const RenderOptions o;  // the last step, 600 px
  render_png(run, o, dir / "s.png");
  const Pixels img(dir / "s.png");
  ASSERT_EQ(cairo_surface_status(img.surface), CAIRO_STATUS_SUCCESS);
  const auto [w, h] = picture_size(run, o);
  EXPECT_EQ(cairo_image_surface_get_width(img.surface), w);
  EXPECT_EQ(cairo_image_surface_get_height(img.surface), h);
  // The committed agent wears its target's colour; the other is grey.
  expect_colour(img.at(world_to_pixel(run, o, 0, {50, 20})), target_colour(0), "agent 0");
  expect_colour(img.at(world_to_pixel(run, o, 0, {10, 90})), target_colour(-1), "agent 1");
  // The obstacle is filled grey; far from everything the arena is white.
  expect_colour(img.at(world_to_pixel(run, o, 0, {70, 70})), {0.6, 0.6, 0.6}, "obstacle");
  expect_colour(img.at(world_to_pixel(run, o, 0, {92, 8})), {1, 1, 1}, "background");
  // The target itself.
  expect_colour(img.at(world_to_pixel(run, o, 0, {30, 30})), target_colour(0), "target");
}

TEST(Render, SvgIsValidXmlWithOneShapePerAgentAndPanel) {
  const fs::path dir = hand_built_run("svg");
  const RunRecord run = load_run(dir);
  RenderOptions o;
  o.steps = {0, 1};
  render_svg(run, o, dir / "s.svg");
  std::ifstream in(dir / "s.svg");
  std::stringstream ss;
  ss << in.rdbuf();
  const std::string svg = ss.str();
  size_t agents = 0;
  for (size_t pos = 0; (pos = svg.find("class=\"agent\"", pos)) != std::string::npos; ++pos) ++agents;
  EXPECT_EQ(agents, 2u * 2u);
  EXPECT_NE(svg.find("class=\"obstacle\""), std::string::npos);
  EXPECT_NE(svg.find(">step 1</text>"), std::string::npos);
  // Well-formed XML (Python's parser, from the standard library).
  const std::string check =
      "/usr/bin/python3 -c \"import xml.dom.minidom,sys; xml.dom.minidom.parse(sys.argv[1])\" " + (dir / "s.svg").string();
  EXPECT_EQ(std::system(check.c_str()), 0);
}

TEST(Render, ErrorsNameTheProblem) {
  const fs::path dir = hand_built_run("errors");
  const RunRecord run = load_run(dir);
  RenderOptions o;
  o.steps = {5};
  try {
    render_png(run, o, dir / "x.png");
    FAIL();
  } catch (const std::runtime_error& e) {
    EXPECT_STREQ(e.what(), "step 5 is not in the run (steps 0 to 1)");
  }
  EXPECT_THROW(load_run(dir / "nope"), std::runtime_error);
}
