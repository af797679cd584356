// Opening a large remote dataset in the web page: a synthetic `hand_pose` LeRobot v3.0
// dataset of N episodes (default 10,000 × 20 steps, written by
// `cargo run --release -p acego-loaders --example synthetic_dataset`) served over HTTP with
// range requests, opened by URL in headless Chromium. Prints the time until the page has
// listed every episode from metadata (its triage), the bytes fetched by then and which
// files they came from, then the time until the first episode shows (the page scans in
// steps and shows the table after each) and until every episode is scanned.
// `node web/tests/bench_open.mjs DIST [EPISODES]` (DIST: the bundle from web/build.sh);
// `ACEGO_BENCH_TRACE=1` also prints each request as it goes out and as its answer lands.
import { chromium } from "playwright-core";
import { execFileSync } from "node:child_process";
import fs from "node:fs";
import os from "node:os";
import path from "node:path";
import { fileURLToPath } from "node:url";
import { serve } from "./serve.mjs";

const here = path.dirname(fileURLToPath(import.meta.url));
const [dist, n = "10000"] = process.argv.slice(2);
if (!dist) throw new Error("usage: bench_open.mjs DIST [EPISODES]");
const root = fs.mkdtempSync(path.join(os.tmpdir(), "acego-bench-open-"));
const dataset = path.join(root, "synth");
execFileSync("cargo", ["run", "-q", "--release", "-p", "acego-loaders", "--example", "synthetic_dataset", "--", dataset, n, "20"],
  { cwd: path.resolve(here, "../.."), stdio: "inherit" });
const onDisk = (dir) => fs.readdirSync(dir, { withFileTypes: true })
  .reduce((s, e) => s + (e.isDirectory() ? onDisk(path.join(dir, e.name)) : fs.statSync(path.join(dir, e.name)).size), 0);
console.log(`dataset: ${n} episodes, ${onDisk(dataset)} bytes on disk`);

const { server, stats, port } = await serve({ "/": path.resolve(dist), "/data/": root });
const browser = await chromium.launch({
  executablePath: process.env.CHROMIUM || "/usr/bin/chromium",
  args: ["--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking", "--no-first-run",
    "--enable-unsafe-swiftshader", "--use-angle=swiftshader"],
});
const page = await browser.newPage({ viewport: { width: 1280, height: 800 } });
const state = () => page.evaluate(() => (window.acegoState ? JSON.parse(window.acegoState) : null));
const t0 = Date.now();
if (process.env.ACEGO_BENCH_TRACE) {
  // The request timeline: when each fetch went out and when its answer was in.
  const at = (r) => `${Date.now() - t0} ms ${r.url().replace(/^https?:\/\/[^/]+/, "")} ${r.headers().range || ""}`;
  page.on("request", (r) => console.log(`asked  ${at(r)}`));
  page.on("requestfinished", (r) => console.log(`landed ${at(r)}`));
}
await page.goto(`http://127.0.0.1:${port}/index.html?url=data/synth#episode=0`);
let s = null, listedMs = null, listedBytes = null, listedPaths = null, shownMs = null, shownBytes = null;
// Listing gets 10 minutes; showing the first episode and the whole scan 10 more.
const LIST_MS = 600000, SCAN_MS = 600000;
while (Date.now() - t0 < (listedMs === null ? LIST_MS : listedMs + SCAN_MS)) {
  s = await state();
  if (listedMs === null && s && s.triaged && s.triaged.episodes === Number(n)) {
    listedMs = Date.now() - t0;
    listedBytes = stats.bytes;
    listedPaths = { ...stats.paths };
  }
  // The dataset has no video: "shown" is the episode's data loaded into the views.
  if (shownMs === null && s && s.episode_loaded) {
    shownMs = Date.now() - t0;
    shownBytes = stats.bytes;
  }
  if (s && !s.opening && s.episodes !== null) break;
  if (await page.evaluate(() => window.acegoError)) break;
  await new Promise((ok) => setTimeout(ok, 20));
}
const scannedMs = Date.now() - t0;
const done = s && !s.opening && s.episodes === Number(n);
await browser.close();
server.close();
fs.rmSync(root, { recursive: true, force: true });
if (listedMs === null) throw new Error(`the page never listed ${n} episodes (last state: ${JSON.stringify(s).slice(0, 400)})`);
const data = Object.entries(listedPaths).filter(([p]) => p.startsWith("/data/"));
const fromData = data.filter(([p]) => p.includes("/data/synth/data/")).reduce((a, [, b]) => a + b, 0);
console.log(`listed ${n} episodes from metadata in ${listedMs} ms (page load included): ${data.reduce((a, [, b]) => a + b, 0)} bytes of the dataset fetched, ${fromData} of them data files`);
for (const [p, b] of data) console.log(`  ${p}: ${b} bytes`);
const pageBytes = Object.entries(stats.paths).filter(([p]) => !p.startsWith("/data/")).reduce((a, [, b]) => a + b, 0);
console.log(shownMs === null ? "the first episode was not shown" : `first episode shown after ${shownMs} ms, ${shownBytes - pageBytes} bytes of the dataset fetched by then`);
console.log(done ? `every episode scanned after ${scannedMs} ms, ${stats.bytes - pageBytes} bytes of the dataset fetched` : `the scan did not end within ${SCAN_MS / 1000} s of the listing (last state: ${JSON.stringify(s).slice(0, 300)})`);
