// Load time and frame cost of a replay page in headless Chromium.
// Usage: node scripts/replay_fps.mjs /absolute/path/to/replay.html
import { chromium } from "../tests/browser/node_modules/playwright-core/index.mjs";
const browser = await chromium.launch({ executablePath: "/usr/bin/chromium", headless: true,
  args: ["--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run", "--disable-background-networking", "--disable-component-update", "--disable-sync"] });
const page = await browser.newPage();
const t0 = Date.now();
await page.goto("file://" + process.argv[2] + "");
await page.waitForFunction(() => window.entrap !== undefined);
const loaded = Date.now() - t0;
const r = await page.evaluate(async () => {
  const times = [];
  for (const trails of [true, false]) {
    document.getElementById("trails").checked = trails;
    const t = performance.now();
    for (let k = 100; k < 200; ++k) entrap.setStep(k);
    times.push((performance.now() - t) / 100);
  }
  // Real playback: frames drawn per second at the fastest speed.
  document.getElementById("trails").checked = true;
  document.getElementById("speed").value = "60";
  entrap.setStep(0); const s0 = entrap.step; const t1 = performance.now();
  entrap.play(); await new Promise((res) => setTimeout(res, 3000)); entrap.pause();
  return { ms_with_trails: times[0], ms_without: times[1], steps_played_per_s: (entrap.step - s0) / ((performance.now() - t1) / 1000) };
});
console.log(JSON.stringify({ load_ms: loaded, ...r }));
await browser.close();
