#include "entrap/render/render.hpp"

#include "entrap/navigation.hpp"

#include <cairo.h>

#include <cmath>
#include <fstream>
#include <numbers>
#include <sstream>
#include <stdexcept>

#include "entrap/run_folder.hpp"
#include "entrap/scenario.hpp"

namespace entrap {

namespace {

// The first key path of `full` (the scenario as re-resolved) that `given`
// (run.json's scenario) lacks, or "".
std::string missing_key(const Json& full, const Json& given, const std::string& path) {
  if (!full.is_object()) return "";
  for (auto it = full.begin(); it != full.end(); ++it) {
    const std::string p = path.empty() ? it.key() : path + "." + it.key();
    if (!given.is_object() || !given.contains(it.key())) return p;
    if (std::string m = missing_key(it.value(), given[it.key()], p); !m.empty()) return m;
  }
  return "";
}

}  // namespace

RunRecord load_run(const std::filesystem::path& dir) {
  RunRecord r;
  const std::string run_json = (dir / "run.json").string(), trace = (dir / "trace.csv").string();
  const Json run = read_run_json(dir);
  const LoadedScenario l = read_run_scenario(dir);
  // run.json holds every key resolved: one missing means an edited or cut file,
  // and a default put in its place could draw a different scene.
  if (const std::string m = missing_key(l.resolved, run["scenario"], ""); !m.empty())
    throw std::runtime_error(run_json + ": scenario." + m + " is missing (run.json holds every key resolved; this one was edited or cut)");
  r.scene = l.scene;
  r.indicators = l.indicators;
  read_trace(trace, l.scene->agent_count(), l.scene->target_count(), [&](const State& s) { r.states.push_back(s); });
  if (r.states.empty()) throw std::runtime_error(trace + ": no steps");
  // The trace must be this run's: as many steps as run.json says, and (for
  // a simulated run) the scenario's own placement at step 0.
  if (run.contains("steps") && run["steps"].is_number_integer() && r.states.back().step != run["steps"].get<std::int64_t>())
    throw std::runtime_error(trace + ": ends at step " + std::to_string(r.states.back().step) + " but run.json says the run had " +
                             std::to_string(run["steps"].get<std::int64_t>()) + " (a cut trace?)");
  if (run.value("kind", std::string()) != "robots" && run.contains("seed") && run["seed"].is_number_unsigned()) {
    const State start = initial_state(*l.scene, run["seed"].get<std::uint64_t>());
    const State& first = r.states.front();
    bool same = first.step == 0 && first.agent_count() == start.agent_count() && first.targets.size() == start.targets.size();
    for (int id = 0; same && id < start.agent_count(); ++id) {
      const int a = first.slot[id], b = start.slot[id];
      same = first.x[a] == start.x[b] && first.y[a] == start.y[b];
    }
    for (size_t k = 0; same && k < start.targets.size(); ++k) same = first.targets[k].position == start.targets[k].position;
    if (!same) throw std::runtime_error(trace + ": step 0 is not the placement of run.json's scenario and seed (a trace of another run?)");
  }
  return r;
}

Rgb target_colour(int k) {
  static const Rgb palette[] = {{0.85, 0.15, 0.15}, {0.10, 0.60, 0.20}, {0.15, 0.35, 0.85}, {0.90, 0.55, 0.10},
                                {0.55, 0.20, 0.70}, {0.10, 0.65, 0.70}, {0.75, 0.45, 0.30}, {0.85, 0.30, 0.60}};
  if (k < 0) return {0.55, 0.55, 0.55};
  return palette[k % 8];
}

namespace {

constexpr double margin = 12.0;  // pixels around the arena

double scale_of(const RunRecord& run, const RenderOptions& o) { return (o.panel_width - 2 * margin) / run.scene->arena.width; }

std::vector<std::int64_t> moments(const RunRecord& run, const RenderOptions& o) {
  std::vector<std::int64_t> m = o.steps;
  if (m.empty()) m.push_back(run.states.back().step);
  for (const auto k : m)
    if (k < run.states.front().step || k > run.states.back().step)
      throw std::runtime_error("step " + std::to_string(k) + " is not in the run (steps " + std::to_string(run.states.front().step) +
                               " to " + std::to_string(run.states.back().step) + ")");
  return m;
}

// The few shapes the pictures need, in pixels.
class Canvas {
 public:
  virtual ~Canvas() = default;
  virtual void rect(Vec2 lo, Vec2 hi, Rgb fill) = 0;
  virtual void circle(Vec2 c, double r, const Rgb* fill, const Rgb* stroke, double width, bool dashed, const char* cls) = 0;
  virtual void polygon(const std::vector<Vec2>& p, Rgb fill, Rgb stroke, const char* cls) = 0;
  virtual void polyline(const std::vector<Vec2>& p, Rgb stroke, double width, double alpha, const char* cls) = 0;
  virtual void text(Vec2 at, const std::string& s, double size) = 0;
  // Everything drawn between these is clipped to the box [lo, hi].
  virtual void begin_panel(Vec2 lo, Vec2 hi) = 0;
  virtual void end_panel() = 0;
};

void draw_panel(Canvas& c, const RunRecord& run, const RenderOptions& o, int panel, std::int64_t step) {
  const Scene& scene = *run.scene;
  const double sc = scale_of(run, o);
  auto px = [&](Vec2 p) { return world_to_pixel(run, o, panel, p); };
  // (A record may start after step 0, as a live simulation's last state.)
  const std::int64_t first = run.states.front().step;
  const State& s = run.states[step - first];
  c.begin_panel({panel * static_cast<double>(o.panel_width), 0},
                {(panel + 1) * static_cast<double>(o.panel_width), static_cast<double>(picture_size(run, o).second)});
  // Arena and obstacles.
  c.rect(px({0, scene.arena.height}), px({scene.arena.width, 0}), {1, 1, 1});
  c.polyline({px({0, 0}), px({scene.arena.width, 0}), px({scene.arena.width, scene.arena.height}), px({0, scene.arena.height}), px({0, 0})},
             {0, 0, 0}, 2.0, 1.0, "arena");
  const Rgb grey{0.6, 0.6, 0.6}, dark{0.35, 0.35, 0.35};
  for (const Obstacle& ob : scene.obstacles) {
    if (const auto* circ = std::get_if<Circle>(&ob.shape)) {
      c.circle(px(circ->center), circ->radius * sc, &grey, &dark, 1.0, false, "obstacle");
    } else {
      std::vector<Vec2> pts;
      for (const Vec2 v : std::get<Polygon>(ob.shape).vertices) pts.push_back(px(v));
      c.polygon(pts, grey, dark, "obstacle");
    }
  }
  // Targets: the sector circle and lines, then the target itself.
  const int S = run.indicators.sectors;
  const double R = run.indicators.sector_radius;
  for (size_t k = 0; k < s.targets.size(); ++k) {
    const Rgb col = target_colour(static_cast<int>(k));
    const Vec2 t = s.targets[k].position;
    c.circle(px(t), R * sc, nullptr, &col, 1.0, true, "sector-circle");
    for (int j = 0; j < S; ++j) {
      const double a = 2.0 * std::numbers::pi * j / S;
      c.polyline({px(t), px(t + Vec2{std::cos(a), std::sin(a)} * R)}, col, 0.6, 0.5, "sector-line");
    }
  }
  // Trails of the last `trail` steps, then the agents on top.
  const std::int64_t from = std::max<std::int64_t>(first, step - o.trail);
  const bool vanish = scene.failures.mode == FailureMode::vanish;
  for (int i = 0; i < s.agent_count(); ++i) {
    if (vanish && !s.working(i)) continue;  // gone from the run
    std::vector<Vec2> trail;
    for (std::int64_t k = from; k <= step; ++k) trail.push_back(px(run.states[k - first].position_of(i)));
    if (trail.size() > 1) c.polyline(trail, target_colour(s.target_of(i)), 1.2, 0.45, "trail");
  }
  // The agents' ways to their targets (geodesic navigation).
  if (o.paths && scene.controller && scene.controller->plans_paths(scene))
    for (int i = 0; i < s.agent_count(); ++i) {
      const int t = s.target_of(i);
      if (t < 0 || !s.working(i)) continue;
      std::vector<Vec2> way;
      for (const Vec2 q : scene.controller->path(scene, s.position_of(i), s.targets[t].position)) way.push_back(px(q));
      if (way.size() > 1) c.polyline(way, target_colour(t), 0.9, 0.8, "path");
    }
  // Agents drawn no smaller than 0.6 % of the arena (1.5 m in a 250 m arena) or 3 px.
  const double r_agent = std::max(3.0, std::max(scene.agent.radius, 0.006 * std::max(scene.arena.width, scene.arena.height)) * sc);
  const Rgb black{0, 0, 0};
  const Rgb white{1, 1, 1};
  for (int i = 0; i < s.agent_count(); ++i) {
    if (!s.working(i)) {
      // A stopped agent: a white disc with a cross; a vanished one is not drawn.
      if (vanish) continue;
      const Vec2 a = px(s.position_of(i));
      c.circle(a, r_agent, &white, &black, 0.6, false, "failed-agent");
      c.polyline({a - Vec2{r_agent, r_agent} * 0.7, a + Vec2{r_agent, r_agent} * 0.7}, black, 0.8, 1.0, "failed-agent");
      c.polyline({a + Vec2{-r_agent, r_agent} * 0.7, a + Vec2{r_agent, -r_agent} * 0.7}, black, 0.8, 1.0, "failed-agent");
      continue;
    }
    const Rgb col = target_colour(s.target_of(i));
    c.circle(px(s.position_of(i)), r_agent, &col, &black, 0.6, false, "agent");
  }
  for (size_t k = 0; k < s.targets.size(); ++k) {
    const Rgb col = target_colour(static_cast<int>(k));
    c.circle(px(s.targets[k].position), r_agent * 1.6, &col, &black, 1.5, false, "target");
  }
  // Step number and a scale bar of a round length near a fifth of the arena.
  c.text(px({0, scene.arena.height}) + Vec2{8, 20}, "step " + std::to_string(step), 14);
  const double raw = scene.arena.width / 5;
  const double unit = std::pow(10.0, std::floor(std::log10(raw)));
  const double bar = raw / unit >= 5 ? 5 * unit : raw / unit >= 2 ? 2 * unit : unit;
  const Vec2 b0 = px({0, 0}) + Vec2{10, -12};
  c.polyline({b0, b0 + Vec2{bar * sc, 0}}, black, 3.0, 1.0, "scale-bar");
  std::ostringstream label;
  label << bar << " m";
  c.text(b0 + Vec2{0, -6}, label.str(), 12);
  c.end_panel();
}

class CairoCanvas final : public Canvas {
 public:
  explicit CairoCanvas(cairo_t* cr) : cr_(cr) {}
  void rect(Vec2 lo, Vec2 hi, Rgb fill) override {
    cairo_set_source_rgb(cr_, fill.r, fill.g, fill.b);
    cairo_rectangle(cr_, lo.x, lo.y, hi.x - lo.x, hi.y - lo.y);
    cairo_fill(cr_);
  }
  void circle(Vec2 c, double r, const Rgb* fill, const Rgb* stroke, double width, bool dashed, const char*) override {
    cairo_new_path(cr_);
    cairo_arc(cr_, c.x, c.y, r, 0, 2 * std::numbers::pi);
    finish(fill, stroke, width, dashed, 1.0);
  }
  void polygon(const std::vector<Vec2>& p, Rgb fill, Rgb stroke, const char*) override {
    cairo_new_path(cr_);
    for (size_t i = 0; i < p.size(); ++i) (i ? cairo_line_to : cairo_move_to)(cr_, p[i].x, p[i].y);
    cairo_close_path(cr_);
    finish(&fill, &stroke, 1.0, false, 1.0);
  }
  void polyline(const std::vector<Vec2>& p, Rgb stroke, double width, double alpha, const char*) override {
    cairo_new_path(cr_);
    for (size_t i = 0; i < p.size(); ++i) (i ? cairo_line_to : cairo_move_to)(cr_, p[i].x, p[i].y);
    finish(nullptr, &stroke, width, false, alpha);
  }
  void begin_panel(Vec2 lo, Vec2 hi) override {
    cairo_save(cr_);
    cairo_rectangle(cr_, lo.x, lo.y, hi.x - lo.x, hi.y - lo.y);
    cairo_clip(cr_);
  }
  void end_panel() override { cairo_restore(cr_); }
  void text(Vec2 at, const std::string& s, double size) override {
    cairo_set_source_rgb(cr_, 0, 0, 0);
    cairo_select_font_face(cr_, "sans-serif", CAIRO_FONT_SLANT_NORMAL, CAIRO_FONT_WEIGHT_NORMAL);
    cairo_set_font_size(cr_, size);
    cairo_move_to(cr_, at.x, at.y);
    cairo_show_text(cr_, s.c_str());
  }

 private:
  void finish(const Rgb* fill, const Rgb* stroke, double width, bool dashed, double alpha) {
    if (fill) {
      cairo_set_source_rgba(cr_, fill->r, fill->g, fill->b, alpha);
      stroke ? cairo_fill_preserve(cr_) : cairo_fill(cr_);
    }
    if (stroke) {
      const double dash[] = {4.0, 3.0};
      cairo_set_dash(cr_, dash, dashed ? 2 : 0, 0);
      cairo_set_line_width(cr_, width);
      cairo_set_source_rgba(cr_, stroke->r, stroke->g, stroke->b, alpha);
      cairo_stroke(cr_);
      cairo_set_dash(cr_, nullptr, 0, 0);
    }
  }
  cairo_t* cr_;
};

std::string rgb(Rgb c) {
  std::ostringstream os;
  os << "rgb(" << std::lround(255 * c.r) << "," << std::lround(255 * c.g) << "," << std::lround(255 * c.b) << ")";
  return os.str();
}

class SvgCanvas final : public Canvas {
 public:
  std::ostringstream out;
  SvgCanvas() { out.precision(6); }
  void rect(Vec2 lo, Vec2 hi, Rgb fill) override {
    out << "<rect x=\"" << lo.x << "\" y=\"" << lo.y << "\" width=\"" << hi.x - lo.x << "\" height=\"" << hi.y - lo.y << "\" fill=\""
        << rgb(fill) << "\"/>\n";
  }
  void circle(Vec2 c, double r, const Rgb* fill, const Rgb* stroke, double width, bool dashed, const char* cls) override {
    out << "<circle class=\"" << cls << "\" cx=\"" << c.x << "\" cy=\"" << c.y << "\" r=\"" << r << "\" fill=\""
        << (fill ? rgb(*fill) : "none") << "\"";
    if (stroke) out << " stroke=\"" << rgb(*stroke) << "\" stroke-width=\"" << width << "\"" << (dashed ? " stroke-dasharray=\"4 3\"" : "");
    out << "/>\n";
  }
  void polygon(const std::vector<Vec2>& p, Rgb fill, Rgb stroke, const char* cls) override {
    out << "<polygon class=\"" << cls << "\" points=\"" << points(p) << "\" fill=\"" << rgb(fill) << "\" stroke=\"" << rgb(stroke)
        << "\"/>\n";
  }
  void polyline(const std::vector<Vec2>& p, Rgb stroke, double width, double alpha, const char* cls) override {
    out << "<polyline class=\"" << cls << "\" points=\"" << points(p) << "\" fill=\"none\" stroke=\"" << rgb(stroke) << "\" stroke-width=\""
        << width << "\" stroke-opacity=\"" << alpha << "\"/>\n";
  }
  void begin_panel(Vec2 lo, Vec2 hi) override {
    // A nested <svg> with the same user coordinates clips to its box.
    const double w = hi.x - lo.x, h = hi.y - lo.y;
    out << "<svg class=\"panel\" x=\"" << lo.x << "\" y=\"" << lo.y << "\" width=\"" << w << "\" height=\"" << h << "\" viewBox=\"" << lo.x
        << " " << lo.y << " " << w << " " << h << "\">\n";
  }
  void end_panel() override { out << "</svg>\n"; }
  void text(Vec2 at, const std::string& s, double size) override {
    // Only digits, letters, spaces and '.' reach here: nothing to escape.
    out << "<text x=\"" << at.x << "\" y=\"" << at.y << "\" font-family=\"sans-serif\" font-size=\"" << size << "\">" << s << "</text>\n";
  }

 private:
  static std::string points(const std::vector<Vec2>& p) {
    std::ostringstream os;
    os.precision(6);
    for (size_t i = 0; i < p.size(); ++i) os << (i ? " " : "") << p[i].x << "," << p[i].y;
    return os.str();
  }
};

}  // namespace

Vec2 world_to_pixel(const RunRecord& run, const RenderOptions& o, int panel, Vec2 p) {
  const double sc = scale_of(run, o);
  return {panel * o.panel_width + margin + p.x * sc, margin + (run.scene->arena.height - p.y) * sc};
}

std::pair<int, int> picture_size(const RunRecord& run, const RenderOptions& o) {
  const int panels = static_cast<int>(std::max<size_t>(1, o.steps.size()));
  const double sc = scale_of(run, o);
  return {panels * o.panel_width, static_cast<int>(std::ceil(2 * margin + run.scene->arena.height * sc))};
}

// The picture drawn by cairo on a surface of its own (the caller destroys it).
static cairo_surface_t* draw_surface(const RunRecord& run, const RenderOptions& o) {
  const auto steps = moments(run, o);
  const auto [w, h] = picture_size(run, o);
  cairo_surface_t* surface = cairo_image_surface_create(CAIRO_FORMAT_RGB24, w, h);
  cairo_t* cr = cairo_create(surface);
  cairo_set_source_rgb(cr, 0.93, 0.93, 0.93);
  cairo_paint(cr);
  CairoCanvas canvas(cr);
  for (size_t k = 0; k < steps.size(); ++k) draw_panel(canvas, run, o, static_cast<int>(k), steps[k]);
  cairo_destroy(cr);
  cairo_surface_flush(surface);
  return surface;
}

void render_png(const RunRecord& run, const RenderOptions& o, const std::filesystem::path& out) {
  cairo_surface_t* surface = draw_surface(run, o);
  const cairo_status_t st = cairo_surface_write_to_png(surface, out.string().c_str());
  cairo_surface_destroy(surface);
  if (st != CAIRO_STATUS_SUCCESS) throw std::runtime_error(out.string() + ": cannot write PNG: " + cairo_status_to_string(st));
}

RgbImage render_rgb(const RunRecord& run, const RenderOptions& o) {
  cairo_surface_t* surface = draw_surface(run, o);
  const int w = cairo_image_surface_get_width(surface), h = cairo_image_surface_get_height(surface);
  RgbImage img;
  img.width = w;
  img.height = h;
  img.rgb.resize(static_cast<size_t>(w) * h * 3);
  // Cairo's RGB24: one native-endian 32-bit word per pixel, 0x00RRGGBB.
  const unsigned char* data = cairo_image_surface_get_data(surface);
  const int stride = cairo_image_surface_get_stride(surface);
  for (int y = 0; y < h; ++y) {
    const auto* row = reinterpret_cast<const std::uint32_t*>(data + static_cast<size_t>(y) * stride);
    std::uint8_t* out = img.rgb.data() + static_cast<size_t>(y) * w * 3;
    for (int x = 0; x < w; ++x) {
      out[3 * x] = static_cast<std::uint8_t>(row[x] >> 16);
      out[3 * x + 1] = static_cast<std::uint8_t>(row[x] >> 8);
      out[3 * x + 2] = static_cast<std::uint8_t>(row[x]);
    }
  }
  cairo_surface_destroy(surface);
  return img;
}

void render_svg(const RunRecord& run, const RenderOptions& o, const std::filesystem::path& out) {
  const auto steps = moments(run, o);
  const auto [w, h] = picture_size(run, o);
  SvgCanvas canvas;
  canvas.out << "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" << w << "\" height=\"" << h
             << "\" viewBox=\"0 0 " << w << " " << h << "\">\n";
  canvas.out << "<rect width=\"" << w << "\" height=\"" << h << "\" fill=\"rgb(237,237,237)\"/>\n";
  for (size_t k = 0; k < steps.size(); ++k) draw_panel(canvas, run, o, static_cast<int>(k), steps[k]);
  canvas.out << "</svg>\n";
  std::ofstream f(out, std::ios::binary);
  f << canvas.out.str();
  if (!f) throw std::runtime_error(out.string() + ": cannot write SVG");
}

}  // namespace entrap
