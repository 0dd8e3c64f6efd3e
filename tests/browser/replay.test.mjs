// Headless Chromium test of the replay page (run by ctest; needs /usr/bin/chromium
// and playwright-core from this folder's package.json, no browser download).
import { test } from "node:test";
import assert from "node:assert/strict";
import { execFileSync } from "node:child_process";
import { mkdtempSync, readFileSync } from "node:fs";
import { tmpdir } from "node:os";
import { join } from "node:path";
import { chromium } from "playwright-core";

const entrap = process.env.ENTRAP_BIN;
const launch = () =>
  chromium.launch({
    executablePath: "/usr/bin/chromium",
    headless: true,
    args: ["--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run", "--disable-background-networking",
           "--disable-component-update", "--disable-sync"],
  });

// A page on `url`, collecting console errors and uncaught exceptions.
async function open(browser, url) {
  const page = await browser.newPage();
  const errors = [];
  page.on("console", (m) => { if (m.type() === "error") errors.push(m.text()); });
  page.on("pageerror", (e) => errors.push(String(e)));
  await page.goto(url);
  await page.waitForFunction(() => window.entrap !== undefined);
  return { page, errors };
}

// Agent rows of the trace for one step: [x, y, target] by id.
function agentsAt(tracePath, step) {
  return readFileSync(tracePath, "utf8").split("\n").slice(1).map((l) => l.split(","))
    .filter((f) => f[0] === String(step) && f[1] === "agent").map((f) => [Number(f[3]), Number(f[4]), Number(f[7])]);
}

test("the replay page loads, shows the trace, plays and scrubs", async () => {
  assert.ok(entrap, "ENTRAP_BIN must name the entrap program");
  const dir = mkdtempSync(join(tmpdir(), "entrap-replay-"));
  execFileSync(entrap, ["run", "paper-two-targets", "--steps", "80", "-q", "--out", join(dir, "run")]);
  const browser = await launch();
  try {
    const { page, errors } = await open(browser, "file://" + join(dir, "run", "replay.html"));
    assert.deepEqual(errors, []);

    // Step k: the pixel at every agent's trace position has its target's colour.
    const k = 60;
    const agents = agentsAt(join(dir, "run", "trace.csv"), k);
    assert.equal(agents.length, 12);
    const samples = await page.evaluate(([step, agents]) => {
      entrap.setStep(step);
      const ctx = document.getElementById("arena").getContext("2d");
      return agents.map(([x, y, t]) => {
        const [px, py] = entrap.toPixel(x, y);
        const d = ctx.getImageData(Math.round(px), Math.round(py), 1, 1).data;
        return { got: [d[0], d[1], d[2]], want: entrap.colour(t) };
      });
    }, [k, agents]);
    for (const { got, want } of samples) {
      const w = [1, 3, 5].map((i) => parseInt(want.slice(i, i + 2), 16));
      for (let c = 0; c < 3; ++c) assert.ok(Math.abs(got[c] - w[c]) <= 12, `pixel ${got} is not ${want}`);
    }

    // Play advances the step; the scrubber jumps.
    await page.evaluate(() => entrap.setStep(0));
    await page.click("#play");
    await page.waitForTimeout(700);
    assert.ok((await page.evaluate(() => entrap.step)) > 0, "play did not advance");
    await page.click("#play");  // pause
    await page.evaluate(() => { const s = document.getElementById("scrub"); s.value = 25; s.dispatchEvent(new Event("input")); });
    assert.equal(await page.evaluate(() => entrap.step), 25);
    assert.equal(await page.textContent("#label"), "step 25 / 80");

    // Hovering an agent shows its id, target and speed.
    const [x, y] = agentsAt(join(dir, "run", "trace.csv"), 25)[3];
    const box = await page.locator("#arena").boundingBox();
    const [px, py] = await page.evaluate(([x, y]) => entrap.toPixel(x, y), [x, y]);
    await page.mouse.move(box.x + px, box.y + py);
    assert.match(await page.textContent("#tip"), /^agent 3, target (\d|none), speed [\d.]+ m\/step$/);
    assert.deepEqual(errors, []);
  } finally {
    await browser.close();
  }
});

test("the compare page shows two runs side by side on one step", async () => {
  const dir = mkdtempSync(join(tmpdir(), "entrap-pair-"));
  execFileSync(entrap, ["compare", "paper-two-targets", "--seeds", "2", "--steps", "60", "-q",
                        "--set", "grn:agents.a_max=8", "--out", join(dir, "cmp")]);
  execFileSync(entrap, ["run", "paper-two-targets", "--seed", "1", "--steps", "60", "-q", "--out", join(dir, "run")]);
  const browser = await launch();
  try {
    const { page, errors } = await open(browser, "file://" + join(dir, "cmp", "replay-seed1.html"));
    assert.deepEqual(errors, []);
    assert.equal(await page.evaluate(() => entrap.runs.length), 2);
    assert.deepEqual(await page.evaluate(() => entrap.runs.map((r) => r.title)), ["agent, seed 1", "grn, seed 1"]);
    // The AGENT view is the same run as `entrap run --seed 1` (positions to the centimetre).
    const trace = agentsAt(join(dir, "run", "trace.csv"), 40);
    const embedded = await page.evaluate(() => { const D = entrap.runs[0]; return Array.from({ length: 12 }, (_, i) => [D.pos[(40 * 12 + i) * 2], D.pos[(40 * 12 + i) * 2 + 1]]); });
    trace.forEach(([x, y], i) => { assert.ok(Math.abs(embedded[i][0] - x) < 0.006 && Math.abs(embedded[i][1] - y) < 0.006, `agent ${i}`); });
    // One step drives both views: after setStep, each canvas shows its run's agents of that step.
    const ok = await page.evaluate(() => {
      entrap.setStep(40);
      return entrap.runs.every((D, r) => {
        const ctx = document.getElementById(r ? "arena" + r : "arena").getContext("2d");
        let good = 0;
        for (let i = 0; i < D.agents; ++i) {
          const [px, py] = entrap.toPixelIn(r, D.pos[(40 * D.agents + i) * 2], D.pos[(40 * D.agents + i) * 2 + 1]);
          const d = ctx.getImageData(Math.round(px), Math.round(py), 1, 1).data;
          const w = entrap.colour(D.target[40 * D.agents + i]);
          const want = [1, 3, 5].map((j) => parseInt(w.slice(j, j + 2), 16));
          if ([0, 1, 2].every((c) => Math.abs(d[c] - want[c]) <= 12)) ++good;
        }
        return good >= D.agents - 2;  // at most two hidden under a target marker or another agent
      });
    });
    assert.ok(ok, "a view does not show its agents at the shared step");
    await page.click("#play");
    await page.waitForTimeout(500);
    assert.ok((await page.evaluate(() => entrap.step)) > 40);
    assert.deepEqual(errors, []);
  } finally {
    await browser.close();
  }
});
