#include "entrap/render/replay.hpp"

#include <cmath>
#include <fstream>
#include <string>
#include <vector>

#include <stdexcept>
#include "entrap/navigation.hpp"
#include "entrap/params.hpp"

#include "entrap/run_folder.hpp"
#include "internal/format.hpp"

namespace entrap {

namespace {

// Positions rounded to centimetres and speeds to cm/step keep the page small.
void append_rounded(std::string& out, double v) { append_number(out, std::round(v * 100.0) / 100.0); }

const char* page_head = R"HTML(<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8"><title>entrap replay</title>
<style>
 body { font-family: sans-serif; margin: 12px; background: #f4f4f4; }
 #controls { margin: 6px 0; display: flex; gap: 8px; align-items: center; flex-wrap: wrap; }
 #controls input[type=range] { width: 420px; }
 canvas { background: #fff; border: 1px solid #999; display: block; }
 #tip { position: absolute; background: #ffe; border: 1px solid #aaa; padding: 2px 5px; font-size: 12px; display: none; pointer-events: none; }
</style></head><body>
<div id="controls">
 <button id="play">play</button><button id="back">&lt;</button><button id="fwd">&gt;</button>
 <input id="scrub" type="range" min="0" value="0">
 <span id="label">step 0</span>
 speed <select id="speed"><option>1</option><option selected>5</option><option>20</option><option>60</option></select> steps/s
 <label><input id="trails" type="checkbox" checked> trails</label>
 <label><input id="sectors" type="checkbox" checked> sectors</label>
 <label><input id="ids" type="checkbox"> ids</label>
 <label id="paths-box" style="display:none"><input id="paths" type="checkbox"> paths</label>
</div>
<div id="views"></div>
<div id="tip"></div>
<script>
const RUNS = )HTML";

const char* page_tail = R"HTML(;
const palette = ["#d92626", "#1a9933", "#2659d9", "#e68c1a", "#8c33b3", "#1aa6b3", "#bf734d", "#d94d99"];
const colour = (k) => k < 0 ? "#8c8c8c" : palette[k % palette.length];
const scrub = document.getElementById("scrub"), label = document.getElementById("label"), tip = document.getElementById("tip");
const margin = 10, W = RUNS.length > 1 ? 560 : 700;
const steps = Math.min(...RUNS.map((D) => D.steps));
if (RUNS.some((D) => D.paths)) document.getElementById("paths-box").style.display = "";
scrub.max = steps - 1;
// One view (arena and timeline canvases) per run, all on the same step.
const views = RUNS.map((D, r) => {
  const box = document.createElement("div");
  box.style.display = "inline-block"; box.style.marginRight = "12px"; box.style.verticalAlign = "top";
  if (D.title) { const h = document.createElement("div"); h.textContent = D.title; h.style.fontWeight = "bold"; box.appendChild(h); }
  const arena = document.createElement("canvas"), timeline = document.createElement("canvas");
  arena.id = r ? "arena" + r : "arena"; timeline.id = r ? "timeline" + r : "timeline";
  const scale = (W - 2 * margin) / D.width;
  arena.width = W; arena.height = Math.ceil(2 * margin + D.height * scale);
  timeline.width = W; timeline.height = 16 * D.targets + 10;
  box.appendChild(arena); box.appendChild(timeline);
  document.getElementById("views").appendChild(box);
  const px = (x, y) => [margin + x * scale, margin + (D.height - y) * scale];
  return { D, arena, timeline, ctx: arena.getContext("2d"), tctx: timeline.getContext("2d"), scale, px };
});
let step = 0, playing = false, last = 0;

function drawView(v) {
  const { D, ctx, px, scale, arena } = v;
  const at = (k, i) => (k * D.agents + i) * 2;
  ctx.clearRect(0, 0, arena.width, arena.height);
  ctx.strokeStyle = "#000"; ctx.lineWidth = 2;
  const [x0, y0] = px(0, D.height); ctx.strokeRect(x0, y0, D.width * scale, D.height * scale);
  ctx.fillStyle = "#999"; ctx.strokeStyle = "#595959"; ctx.lineWidth = 1;
  for (const o of D.obstacles) {
    ctx.beginPath();
    if (o.circle) { const [cx, cy] = px(o.circle[0], o.circle[1]); ctx.arc(cx, cy, o.circle[2] * scale, 0, 2 * Math.PI); }
    else o.polygon.forEach(([x, y], j) => { const [a, b] = px(x, y); j ? ctx.lineTo(a, b) : ctx.moveTo(a, b); });
    ctx.closePath(); ctx.fill(); ctx.stroke();
  }
  if (document.getElementById("sectors").checked)
    for (let t = 0; t < D.targets; ++t) {
      const [cx, cy] = px(D.tx[step * D.targets + t], D.ty[step * D.targets + t]);
      ctx.strokeStyle = colour(t); ctx.setLineDash([4, 3]); ctx.beginPath(); ctx.arc(cx, cy, D.sector_radius * scale, 0, 2 * Math.PI); ctx.stroke();
      ctx.setLineDash([]); ctx.globalAlpha = 0.5;
      for (let j = 0; j < D.sectors; ++j) {
        const a = 2 * Math.PI * j / D.sectors;
        ctx.beginPath(); ctx.moveTo(cx, cy); ctx.lineTo(cx + Math.cos(a) * D.sector_radius * scale, cy - Math.sin(a) * D.sector_radius * scale); ctx.stroke();
      }
      ctx.globalAlpha = 1;
    }
  if (document.getElementById("trails").checked) {
    ctx.globalAlpha = 0.45; ctx.lineWidth = 1.2;
    for (let i = 0; i < D.agents; ++i) {
      if (D.target[step * D.agents + i] === -3) continue;
      ctx.strokeStyle = colour(D.target[step * D.agents + i]); ctx.beginPath();
      for (let k = Math.max(0, step - 30); k <= step; ++k) { const [a, b] = px(D.pos[at(k, i)], D.pos[at(k, i) + 1]); k > Math.max(0, step - 30) ? ctx.lineTo(a, b) : ctx.moveTo(a, b); }
      ctx.stroke();
    }
    ctx.globalAlpha = 1;
  }
  if (D.paths && document.getElementById("paths").checked) {
    // Each agent's geodesic way to its committed target.
    ctx.lineWidth = 0.9; ctx.setLineDash([5, 3]);
    for (let i = 0; i < D.agents; ++i) {
      const way = D.paths[step][i], t = D.target[step * D.agents + i];
      if (!way || way.length < 4 || t < 0) continue;
      ctx.strokeStyle = colour(t); ctx.beginPath();
      for (let k = 0; k < way.length; k += 2) { const [a, b] = px(way[k], way[k + 1]); k ? ctx.lineTo(a, b) : ctx.moveTo(a, b); }
      ctx.stroke();
    }
    ctx.setLineDash([]);
  }
  const r = Math.max(3, Math.max(D.agent_radius, 0.006 * Math.max(D.width, D.height)) * scale), ids = document.getElementById("ids").checked;
  ctx.lineWidth = 0.6; ctx.strokeStyle = "#000"; ctx.font = "10px sans-serif";
  for (let i = 0; i < D.agents; ++i) {
    const [a, b] = px(D.pos[at(step, i)], D.pos[at(step, i) + 1]);
    const ti = D.target[step * D.agents + i];
    if (ti === -3) continue;  // vanished
    ctx.fillStyle = ti === -2 ? "#ffffff" : colour(ti); ctx.beginPath(); ctx.arc(a, b, r, 0, 2 * Math.PI); ctx.fill(); ctx.stroke();
    if (ti === -2) { ctx.beginPath(); ctx.moveTo(a - r, b - r); ctx.lineTo(a + r, b + r); ctx.moveTo(a - r, b + r); ctx.lineTo(a + r, b - r); ctx.stroke(); }
    if (ids) { ctx.fillStyle = "#000"; ctx.fillText(String(i), a + r + 1, b - r); }
  }
  ctx.lineWidth = 1.5;
  for (let t = 0; t < D.targets; ++t) {
    const [a, b] = px(D.tx[step * D.targets + t], D.ty[step * D.targets + t]);
    ctx.fillStyle = colour(t); ctx.beginPath(); ctx.arc(a, b, r * 1.6, 0, 2 * Math.PI); ctx.fill(); ctx.stroke();
  }
  drawTimeline(v);
}

function drawTimeline(v) {
  const { D, tctx, timeline } = v;
  tctx.clearRect(0, 0, timeline.width, timeline.height);
  const w = (timeline.width - 2 * margin) / Math.max(1, steps - 1);
  for (let t = 0; t < D.targets; ++t) {
    const y = 5 + 16 * t;
    for (let k = 0; k < steps; ++k) {
      const occ = D.occupied[k * D.targets + t] / D.sectors;
      tctx.globalAlpha = 0.15 + 0.85 * occ; tctx.fillStyle = colour(t);
      tctx.fillRect(margin + k * w, y, Math.max(1, w), 12);
      if (occ === 1) { tctx.globalAlpha = 1; tctx.fillStyle = "#000"; tctx.fillRect(margin + k * w, y + 10, Math.max(1, w), 2); }
    }
  }
  tctx.globalAlpha = 1; tctx.fillStyle = "#000";
  tctx.fillRect(margin + step * w - 1, 0, 2, timeline.height);
}

function draw() {
  views.forEach(drawView);
  label.textContent = "step " + step + " / " + (steps - 1);
  scrub.value = step;
}
function setStep(k) { step = Math.max(0, Math.min(steps - 1, Math.round(k))); draw(); }
// Advance by the time elapsed (not one step per frame), so the speed holds
// whatever the display's frame rate.
function frame(t) {
  if (!playing) return;
  const rate = Number(document.getElementById("speed").value);
  if (last === 0) last = t;
  const due = Math.floor((t - last) * rate / 1000);
  if (due > 0) {
    last += due * 1000 / rate;
    if (step >= steps - 1) { pause(); return; }
    setStep(step + due);
  }
  requestAnimationFrame(frame);
}
function play() { if (playing) return; playing = true; document.getElementById("play").textContent = "pause"; last = 0; requestAnimationFrame(frame); }
function pause() { playing = false; document.getElementById("play").textContent = "play"; }
document.getElementById("play").onclick = () => playing ? pause() : play();
document.getElementById("back").onclick = () => { pause(); setStep(step - 1); };
document.getElementById("fwd").onclick = () => { pause(); setStep(step + 1); };
scrub.oninput = () => { pause(); setStep(Number(scrub.value)); };
for (const id of ["trails", "sectors", "ids", "paths"]) document.getElementById(id).onchange = draw;
for (const v of views) {
  v.timeline.onclick = (e) => { pause(); setStep((e.offsetX - margin) / ((v.timeline.width - 2 * margin) / Math.max(1, steps - 1))); };
  v.arena.onmousemove = (e) => {
    const D = v.D;
    let best = -1, bd = 64;
    for (let i = 0; i < D.agents; ++i) {
      if (D.target[step * D.agents + i] === -3) continue;
      const [a, b] = v.px(D.pos[(step * D.agents + i) * 2], D.pos[(step * D.agents + i) * 2 + 1]);
      const d = (a - e.offsetX) ** 2 + (b - e.offsetY) ** 2;
      if (d < bd) { bd = d; best = i; }
    }
    if (best < 0) { tip.style.display = "none"; return; }
    const t = D.target[step * D.agents + best];
    tip.textContent = "agent " + best + (t === -2 ? ", failed (stopped)" : ", target " + (t < 0 ? "none" : t) + ", speed " + D.speed[step * D.agents + best] + " m/step");
    tip.style.left = (e.pageX + 12) + "px"; tip.style.top = (e.pageY + 12) + "px"; tip.style.display = "block";
  };
  v.arena.onmouseleave = () => { tip.style.display = "none"; };
}
window.entrap = { runs: RUNS, data: RUNS[0], get step() { return step; }, setStep, play, pause,
                  toPixel: views[0].px, toPixelIn: (r, x, y) => views[r].px(x, y), colour };
draw();
</script></body></html>
)HTML";

}  // namespace

namespace {

// The embedded data of one run (JSON text).
std::string run_data(const RunRecord& run, const std::string& title) {
  const Scene& scene = *run.scene;
  const int n = scene.agent_count(), nt = scene.target_count();
  std::string d = "{";
  auto key = [&](const char* k) { d.append("\"").append(k).append("\":"); };
  auto num = [&](const char* k, double v) {
    key(k);
    append_number(d, v);
    d += ',';
  };
  num("width", scene.arena.width);
  num("height", scene.arena.height);
  num("agents", n);
  num("targets", nt);
  num("steps", static_cast<double>(run.states.size()));
  num("sectors", run.indicators.sectors);
  num("sector_radius", run.indicators.sector_radius);
  num("agent_radius", scene.agent.radius);
  key("obstacles");
  d += '[';
  for (size_t k = 0; k < scene.obstacles.size(); ++k) {
    if (k) d += ',';
    if (const auto* c = std::get_if<Circle>(&scene.obstacles[k].shape)) {
      d += "{\"circle\":[";
      append_number(d, c->center.x);
      d += ',';
      append_number(d, c->center.y);
      d += ',';
      append_number(d, c->radius);
      d += "]}";
    } else {
      d += "{\"polygon\":[";
      const auto& v = std::get<Polygon>(scene.obstacles[k].shape).vertices;
      for (size_t j = 0; j < v.size(); ++j) {
        d += j ? ",[" : "[";
        append_number(d, v[j].x);
        d += ',';
        append_number(d, v[j].y);
        d += ']';
      }
      d += "]}";
    }
  }
  d += "],";
  // Per step: agents' positions, committed targets and speeds; targets'
  // positions; occupied sectors per target (as the indicators count them).
  auto series = [&](const char* k, auto&& each) {
    key(k);
    d += '[';
    bool first = true;
    for (const State& s : run.states) each(s, first);
    d += "],";
  };
  auto sep = [&](bool& first) {
    if (!first) d += ',';
    first = false;
  };
  series("pos", [&](const State& s, bool& first) {
    for (int i = 0; i < n; ++i) {
      sep(first);
      append_rounded(d, s.position_of(i).x);
      d += ',';
      append_rounded(d, s.position_of(i).y);
    }
  });
  // Committed targets; a failed agent is -2 (stopped) or -3 (vanished).
  const int failed_code = scene.failures.mode == FailureMode::vanish ? -3 : -2;
  series("target", [&](const State& s, bool& first) {
    for (int i = 0; i < n; ++i) {
      sep(first);
      d += std::to_string(s.working(i) ? s.target_of(i) : failed_code);
    }
  });
  series("speed", [&](const State& s, bool& first) {
    for (int i = 0; i < n; ++i) {
      sep(first);
      append_rounded(d, norm(s.velocity_of(i)));
    }
  });
  series("tx", [&](const State& s, bool& first) {
    for (const auto& t : s.targets) {
      sep(first);
      append_rounded(d, t.position.x);
    }
  });
  series("ty", [&](const State& s, bool& first) {
    for (const auto& t : s.targets) {
      sep(first);
      append_rounded(d, t.position.y);
    }
  });
  // Occupied sectors per target, exactly as the indicators count them.
  Indicators ind(run.indicators, n, nt);
  series("occupied", [&](const State& s, bool& first) {
    ind.add(s);
    for (int t = 0; t < nt; ++t) {
      sep(first);
      d += std::to_string(ind.last().occupied[t]);
    }
  });
  // Geodesic navigation: every agent's way to its target, each step (for
  // swarms small enough that the page stays light: up to 2 million agent-steps).
  if (scene.controller && scene.controller->plans_paths(scene) && static_cast<double>(n) * run.states.size() <= 2e6) {
    key("paths");
    d += '[';
    for (size_t k = 0; k < run.states.size(); ++k) {
      const State& s = run.states[k];
      d += k ? ",[" : "[";
      for (int i = 0; i < n; ++i) {
        d += i ? ",[" : "[";
        const int t = s.target_of(i);
        if (t >= 0 && s.working(i)) {
          bool first = true;
          for (const Vec2 q : scene.controller->path(scene, s.position_of(i), s.targets[t].position)) {
            if (!first) d += ',';
            first = false;
            append_rounded(d, q.x);
            d += ',';
            append_rounded(d, q.y);
          }
        }
        d += ']';
      }
      d += ']';
    }
    d += "],";
  }
  key("title");
  d.append(Json(title).dump());
  d += '}';
  return d;
}

}  // namespace

void write_replay(const std::vector<const RunRecord*>& runs, const std::vector<std::string>& titles, const std::filesystem::path& out) {
  if (runs.empty()) throw std::invalid_argument("write_replay: no run");
  std::string all = "[";
  for (size_t k = 0; k < runs.size(); ++k) {
    if (k) all += ',';
    all += run_data(*runs[k], k < titles.size() ? titles[k] : "");
  }
  all += ']';
  std::ofstream f(out, std::ios::binary);
  f << page_head << all << page_tail;
  if (!f) throw std::runtime_error(out.string() + ": cannot write the replay page");
}

void write_replay(const RunRecord& run, const std::filesystem::path& out) { write_replay({&run}, {""}, out); }

}  // namespace entrap
