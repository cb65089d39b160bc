// Headless-Chromium test of a page written by `scope replay` (run by scripts/browser-test.sh).
//
//   node replay.test.mjs PAGE.html EXPECTED_DISTANCE_M [SCREENSHOT_DIR]
//
// Checks: the page loads offline with no console errors and no network request; the canvas is
// not blank; moving the time scrubber moves the robot (two canvas images differ); the distance the
// panel shows at the last frame of the first trial equals EXPECTED_DISTANCE_M (the simulator's
// fitness for that trial). Prints one line per check and a final line "N passed, M failed";
// exits non-zero if any check failed. Uses Debian's /usr/bin/chromium, never a downloaded browser.
import { chromium } from "playwright-core";
import { mkdtempSync, rmSync, writeFileSync } from "node:fs";
import { tmpdir } from "node:os";
import { join, resolve } from "node:path";
import { pathToFileURL } from "node:url";

const [pagePath, expectedArg, shotDir] = process.argv.slice(2);
if (!pagePath || expectedArg === undefined) {
  console.error("usage: node replay.test.mjs PAGE.html EXPECTED_DISTANCE_M [SCREENSHOT_DIR]");
  process.exit(2);
}
const expected = Number(expectedArg);
let passed = 0;
let failed = 0;
function check(name, ok, detail) {
  if (ok) passed++;
  else failed++;
  console.log(`${ok ? "ok  " : "FAIL"} - ${name}${detail ? `: ${detail}` : ""}`);
}

const userDataDir = mkdtempSync(join(tmpdir(), "scope-chromium-"));
let context;
try {
  context = await chromium.launchPersistentContext(userDataDir, {
    executablePath: process.env.CHROMIUM || "/usr/bin/chromium",
    headless: true,
    args: [
      "--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
      "--disable-component-update", "--disable-sync", "--no-first-run",
    ],
    viewport: { width: 1200, height: 700 },
    timeout: 60000,
  });
  const page = context.pages()[0] || (await context.newPage());
  const consoleErrors = [];
  const network = [];
  page.on("console", (m) => { if (m.type() === "error") consoleErrors.push(m.text()); });
  page.on("pageerror", (e) => consoleErrors.push(String(e)));
  // The page must be self-contained: refuse (and record) anything that is not the file itself.
  const url = pathToFileURL(resolve(pagePath)).href;
  await page.route("**/*", (route) => {
    const u = route.request().url();
    if (u === url || u.startsWith("data:")) return route.continue();
    network.push(u);
    return route.abort();
  });
  await page.goto(url, { waitUntil: "load" });
  await page.waitForFunction(() => window.scopeReplay && window.scopeReplay.frames > 0, null, { timeout: 10000 });
  // The page starts playing: after a moment of real time the frame has advanced.
  const f0 = await page.evaluate(() => window.scopeReplay.frame());
  await page.waitForTimeout(700);
  const f1 = await page.evaluate(() => window.scopeReplay.frame());
  check("playback advances", f1 > f0, `frame ${f0} -> ${f1} in 0.7 s`);
  check("page loads with no console errors", consoleErrors.length === 0, consoleErrors.join(" | "));
  check("page makes no network request", network.length === 0, network.join(" "));

  // Set the scrubber the way a user does: change its value and fire `input`.
  const scrubTo = async (frame) => {
    await page.evaluate((f) => {
      const s = document.getElementById("scrub");
      s.value = String(f);
      s.dispatchEvent(new Event("input", { bubbles: true }));
    }, frame);
    await page.evaluate(() => new Promise((r) => requestAnimationFrame(() => r())));
  };
  // Canvas pixels: the number of distinct colours, the share of pixels unlike the top-left one,
  // and a copy of the RGBA bytes (as a string) to compare two frames.
  const canvasStats = () => page.evaluate(() => {
    const c = document.getElementById("scene");
    const d = c.getContext("2d").getImageData(0, 0, c.width, c.height).data;
    const colours = new Set();
    let unlike = 0;
    for (let i = 0; i < d.length; i += 4) {
      colours.add((d[i] << 16) | (d[i + 1] << 8) | d[i + 2]);
      if (Math.abs(d[i] - d[0]) + Math.abs(d[i + 1] - d[1]) + Math.abs(d[i + 2] - d[2]) > 30) unlike++;
    }
    return { w: c.width, h: c.height, colours: colours.size, unlike: unlike / (d.length / 4), bytes: Array.from(d.filter((_, i) => i % 16 === 0)) };
  });

  const maxFrame = await page.evaluate(() => Number(document.getElementById("scrub").max));
  const a = Math.floor(maxFrame * 0.1);
  const b = Math.floor(maxFrame * 0.6);
  await scrubTo(a);
  const sa = await canvasStats();
  const shotA = await page.locator("#scene").screenshot();
  check("canvas is not blank", sa.w > 100 && sa.h > 100 && sa.colours > 50 && sa.unlike > 0.03,
    `${sa.w}x${sa.h}, ${sa.colours} colours, ${(100 * sa.unlike).toFixed(1)}% unlike the corner`);
  const robotA = await page.evaluate(() => window.scopeReplay.frame());
  await scrubTo(b);
  const sb = await canvasStats();
  const shotB = await page.locator("#scene").screenshot();
  let differ = 0;
  for (let i = 0; i < sa.bytes.length; i++) if (sa.bytes[i] !== sb.bytes[i]) differ++;
  const robotB = await page.evaluate(() => window.scopeReplay.frame());
  check("scrubber moves the robot (two screenshots differ)",
    robotA === a && robotB === b && !shotA.equals(shotB) && differ > 0.01 * sa.bytes.length,
    `frames ${robotA} -> ${robotB}, ${differ} of ${sa.bytes.length} sampled bytes differ`);

  // The end of the first trial: the distance shown must be the simulator's fitness.
  const end = await page.evaluate(() => {
    const D = JSON.parse(document.getElementById("scope-data").textContent);
    return D.trials[0].end - 1;
  });
  await scrubTo(end);
  const shown = await page.evaluate(() => {
    const e = document.getElementById("distance");
    return { text: e.textContent, value: e.dataset.distanceM, end: e.dataset.trialEnd };
  });
  const shownNumber = Number.parseFloat(shown.text);
  check("distance shown at the end of trial 0 equals the simulator's fitness",
    shown.end === "1" && Number(shown.value) === expected && Math.abs(shownNumber - expected) <= 0.0005 + 1e-12,
    `shown "${shown.text}" (data ${shown.value}), simulator ${expected}`);
  check("no console errors after interaction", consoleErrors.length === 0, consoleErrors.join(" | "));

  if (shotDir) {
    // The README's picture: a small viewport keeps the PNG under 200 kB.
    await page.setViewportSize({ width: 960, height: 540 });
    await scrubTo(Math.min(240, maxFrame));
    writeFileSync(join(shotDir, "replay.png"), await page.screenshot({ type: "png" }));
    console.log(`screenshot written to ${join(shotDir, "replay.png")}`);
  }
} catch (err) {
  check("browser session", false, String(err && err.message ? err.message.split("\n")[0] : err));
} finally {
  if (context) await context.close().catch(() => {});
  rmSync(userDataDir, { recursive: true, force: true });
}
console.log(`${passed} passed, ${failed} failed`);
process.exit(failed === 0 ? 0 : 1);
