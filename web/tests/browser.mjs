// The web bundle in headless Chromium (Debian's, driven by playwright-core; WebGL2 via
// SwiftShader): deep links into the built-in demo and into LeRobot-written datasets
// served over HTTP range requests. Screenshots land in web/test-output/.
//
// `node web/tests/browser.mjs [DIST]` after `web/build.sh`; exits non-zero on a failure.
import { chromium } from "playwright-core";
import { execFileSync } from "node:child_process";
import fs from "node:fs";
import path from "node:path";
import { fileURLToPath } from "node:url";
import { serve } from "./serve.mjs";

const here = path.dirname(fileURLToPath(import.meta.url));
const repo = path.resolve(here, "../..");
const dist = path.resolve(process.argv[2] || path.join(repo, "web/dist"));
const data = path.resolve(repo, "../shared/data/lerobot");
const outDir = path.join(repo, "web/test-output");
fs.mkdirSync(outDir, { recursive: true });

let failures = 0;
function check(ok, what) {
  console.log(`${ok ? "ok  " : "FAIL"} ${what}`);
  if (!ok) failures++;
}

const haveData = fs.existsSync(data);
if (!haveData) console.log(`skipping the LeRobot checks: ${data} is absent`);
// A zipped dataset to drop (written by Info-ZIP, an independent writer).
const zips = fs.mkdtempSync(path.join(outDir, "zips-"));
// A mixture TOML beside (links to) the two datasets, as a curator would publish it.
const mix = fs.mkdtempSync(path.join(outDir, "mix-"));
if (haveData) {
  execFileSync("zip", ["-q", "-r", path.join(zips, "v30.zip"), "synthetic_bimanual_v30"], { cwd: data });
  for (const v of ["v21", "v30"]) fs.symlinkSync(path.join(data, `synthetic_bimanual_${v}`), path.join(mix, v));
  fs.writeFileSync(path.join(mix, "mixture.toml"), ["v30", "v21"].map((v) =>
    `[[source]]\nname = "${v}"\nkind = "robot"\npath = "${v}"\n`).join("\n"));
}
// The same mixture under another address, with its statistics table published beside it
// (`acego-view scan`; $ACEGO_VIEW names the binary, CI sets it).
const acegoView = process.env.ACEGO_VIEW;
const published = fs.mkdtempSync(path.join(outDir, "published-"));
if (haveData && acegoView) {
  for (const f of ["v21", "v30", "mixture.toml"]) fs.symlinkSync(path.join(mix, f), path.join(published, f));
  execFileSync(acegoView, ["scan", path.join(published, "mixture.toml")], { stdio: "ignore" });
} else console.log("skipping the published-table check: set ACEGO_VIEW to the acego-view binary");
// A hand-pose source with AV1 video three steps behind its data, written by the LeRobot
// library (tests/lerobot/video_source.py; CI makes it): the doctor's frames come through the
// browser's decoder.
const doctorData = process.env.ACEGO_DOCTOR_DATA;
if (!doctorData) console.log("skipping the doctor check: set ACEGO_DOCTOR_DATA to a lagging AV1 source");
const { server, stats, port } = await serve({ "/": dist, "/data/": haveData ? data : zips, "/zips/": zips, "/mix/": mix, "/published/": published, "/doctor/": doctorData || zips });
const base = `http://127.0.0.1:${port}`;
const FLAGS = ["--headless", "--no-sandbox", "--disable-background-networking", "--disable-component-update",
  "--disable-sync", "--no-first-run", "--disable-quic", "--enable-unsafe-swiftshader", "--use-angle=swiftshader"];
// WebGL2 (wgpu's GL backend) on SwiftShader; a second run below gets WebGPU on SwiftShader's Vulkan.
const WEBGL = [...FLAGS, "--disable-gpu"];
const WEBGPU = [...FLAGS, "--enable-unsafe-webgpu", "--enable-features=Vulkan", "--use-vulkan=swiftshader",
  "--use-webgpu-adapter=swiftshader"];
const launch = (args) => chromium.launch({ executablePath: process.env.CHROMIUM || "/usr/bin/chromium", args });
const browser = await launch(WEBGL);
const context = await browser.newContext({ viewport: { width: 1480, height: 920 }, permissions: ["clipboard-read", "clipboard-write"] });
async function newPage() {
  const p = await context.newPage();
  p.on("console", (m) => { if (m.type() === "error") console.log(`  [page] ${m.text()}`); });
  p.on("pageerror", (e) => console.log(`  [page error] ${e}`));
  return p;
}
let page = await newPage();

/** A page that stopped answering. */
class Hung extends Error {}
/** `p.evaluate(fn, arg)`, or `Hung` after `ms`: once in CI a page's renderer stopped
 *  answering (idle, waiting on Chromium's GPU process) and the run hung with it. */
async function answer(p, fn, arg, ms = 60000) {
  let timer;
  const limit = new Promise((_, reject) => { timer = setTimeout(() => reject(new Hung(`the page did not answer for ${ms / 1000} s`)), ms); });
  try {
    return await Promise.race([p.evaluate(fn, arg), limit]);
  } finally {
    clearTimeout(timer);
  }
}
/** Run a part of the checks; when its page hangs, say so and run it once more on a new
 *  page (a second hang fails the run). */
async function part(name, body) {
  try {
    await body();
  } catch (e) {
    if (!(e instanceof Hung)) throw e;
    console.log(`  [hung] ${name}: ${e.message}; once more on a new page`);
    page.close({ runBeforeUnload: false }).catch(() => {});
    page = await newPage();
    await body();
  }
}

const state = () => answer(page, () => (window.acegoState ? JSON.parse(window.acegoState) : null));
/** Wait until the app shows `episode` of `source` at `frame`, its picture decoded. */
async function shows(source, episode, frame, timeoutMs = 120000) {
  const t0 = Date.now();
  let s = null;
  while (Date.now() - t0 < timeoutMs) {
    s = await state();
    const shown = s && s.shown;
    if (shown && s.frame === frame && shown.row === frame && shown.episode === episode && (!source || shown.source === source)) return s;
    if (await answer(page, () => window.acegoError)) break;
    await page.waitForTimeout(100);
  }
  console.log(`  last state: ${JSON.stringify(s)}`);
  return null;
}

/** Wait until the page has scanned every episode (it shows the first ones before). */
async function settled(timeoutMs = 120000) {
  const t0 = Date.now();
  let s = null;
  while (Date.now() - t0 < timeoutMs) {
    s = await state();
    if (s && !s.opening) return s;
    await page.waitForTimeout(100);
  }
  console.log(`  still opening: ${JSON.stringify(s)}`);
  return null;
}

/** Pixels of a PNG for which the JS expression `test` (over r, g, b) holds: their count
 *  and mean x. Decoded in the page, so no PNG library is needed here. */
function countPixels(p, png, test) {
  return answer(p, async ({ b64, test }) => {
    const img = new Image();
    img.src = "data:image/png;base64," + b64;
    await img.decode();
    const c = document.createElement("canvas");
    c.width = img.width; c.height = img.height;
    const g = c.getContext("2d");
    g.drawImage(img, 0, 0);
    const d = g.getImageData(0, 0, c.width, c.height).data;
    const f = new Function("r", "g", "b", `return ${test};`);
    let n = 0, sx = 0;
    for (let i = 0; i < d.length; i += 4) {
      if (f(d[i], d[i + 1], d[i + 2])) { n++; sx += (i / 4) % c.width; }
    }
    return { n, meanX: n ? sx / n : NaN };
  }, { b64: png.toString("base64"), test });
}

/** Screenshot pixels near `rgb` (±tol per channel). */
async function colourPixels(file, rgb, tol = 14) {
  const png = await page.screenshot({ path: path.join(outDir, file) });
  const [r, g, b] = rgb;
  return countPixels(page, png, `Math.abs(r - ${r}) <= ${tol} && Math.abs(g - ${g}) <= ${tol} && Math.abs(b - ${b}) <= ${tol}`);
}

/** Where the layout drew `view` (the page publishes each visible view's rectangle). */
async function viewClip(p, view) {
  const s = await answer(p, () => (window.acegoState ? JSON.parse(window.acegoState) : null));
  const r = s && s.views && s.views[view];
  return r ? { x: r[0], y: r[1], width: r[2], height: r[3] } : { x: 0, y: 0, width: 1, height: 1 };
}

/** Grey pixels (the robot's meshes) of the 3D view, and their fraction of the view (pages
 *  may lay the view out at different sizes: egui keeps panel widths per browser). */
async function scenePixels(p, file) {
  const clip = await viewClip(p, "3d");
  const png = await p.screenshot({ path: path.join(outDir, file), clip });
  const n = (await countPixels(p, png, "Math.abs(r - g) < 10 && Math.abs(g - b) < 10 && r > 70 && r < 210")).n;
  return { n, fraction: n / (clip.width * clip.height) };
}

/** Frame `n` of a video decoded by ffmpeg (the reference decoder), box-averaged into the
 *  16 x 12 grid the page publishes (same cells, integer means). */
function referenceThumb(file, n) {
  const probe = execFileSync("ffprobe", ["-v", "error", "-select_streams", "v:0", "-show_entries", "stream=width,height",
    "-of", "csv=p=0", file]).toString().trim().split(",").map(Number);
  const [w, h] = probe, cols = 16, rows = 12;
  const raw = execFileSync("ffmpeg", ["-v", "error", "-i", file, "-vf", `select=eq(n\\,${n})`, "-frames:v", "1",
    "-f", "rawvideo", "-pix_fmt", "rgb24", "-"], { maxBuffer: 1 << 26 });
  const sum = new Array(cols * rows * 4).fill(0);
  for (let i = 0; i < w * h; i++) {
    const cell = Math.floor(Math.floor(i / w) * rows / h) * cols + Math.floor((i % w) * cols / w);
    for (let k = 0; k < 3; k++) sum[cell * 4 + k] += raw[i * 3 + k];
    sum[cell * 4 + 3]++;
  }
  const out = [];
  for (let c = 0; c < cols * rows; c++) for (let k = 0; k < 3; k++) out.push(Math.floor(sum[c * 4 + k] / sum[c * 4 + 3]));
  return out;
}
const mae = (a, b) => a.reduce((s, v, i) => s + Math.abs(v - b[i]), 0) / a.length;

let s = null;
try {
  await part("the demo", async () => {
    // 1. The demo (generated in the page), deep-linked to the spike episode one frame
    //    before a glitch, then the glitch frame through a typed fragment.
    const t0 = Date.now();
    await page.goto(`${base}/index.html#source=ego_demo&episode=7&frame=11&view=heatmap`);
    s = await shows("ego_demo", 7, 11);
    check(s !== null, `demo deep link opens ego_demo episode 7 at frame 11 (${Date.now() - t0} ms)`);
    check(s && s.episodes === 17, `the demo lists its 17 episodes (${s && s.episodes})`);
    console.log(`     (rendering through wgpu's ${s && s.renderer} backend)`);
    const hash = await answer(page, () => location.hash);
    check(hash === "#source=ego_demo&episode=7&frame=11&view=heatmap", `the address keeps the link (${hash})`);
    await page.waitForTimeout(300);
    const left = [60, 140, 255];
    const before = await colourPixels("demo_frame11.png", left);
    await answer(page, () => { location.hash = "#source=ego_demo&episode=7&frame=12&view=heatmap"; });
    s = await shows("ego_demo", 7, 12);
    check(s !== null, "a typed fragment moves to frame 12");
    await page.waitForTimeout(300);
    const glitch = await colourPixels("demo_frame12_spike.png", left);
    check(before.n > 40 && glitch.n > 40, `the left-hand overlay is drawn (${before.n}, ${glitch.n} pixels)`);
    check(glitch.meanX > before.meanX + 5, `at the spike the left-hand overlay jumps right (${before.meanX.toFixed(1)} → ${glitch.meanX.toFixed(1)} px)`);

    // 2. Stepping in the app rewrites the address.
    await page.mouse.click(740, 300);
    await page.keyboard.press("ArrowRight");
    s = await shows("ego_demo", 7, 13, 20000);
    check(s !== null, "ArrowRight steps to frame 13");
    const stepped = await answer(page, () => location.hash);
    check(stepped.includes("frame=13"), `the address follows the playhead (${stepped})`);
    // "Copy link" (second entry of the menu bar) puts that address on the clipboard.
    await page.mouse.click(80, 12);
    await page.waitForTimeout(500);
    const copied = await answer(page, () => navigator.clipboard.readText());
    check(copied === `${base}/index.html#source=ego_demo&episode=7&frame=13&view=heatmap`, `Copy link copies the deep link (${copied})`);
    // Review mode: K keeps the episode; the label lives in the browser and survives a reload.
    await page.mouse.click(740, 300);
    await page.keyboard.press("k");
    await page.waitForTimeout(1500);
    s = await state();
    const stored = await answer(page, () => Object.keys(localStorage).filter((k) => k.startsWith("acego-review:")).map((k) => localStorage.getItem(k)).join(""));
    check(s && s.reviews === 1 && stored.includes('"label":"keep"') && stored.includes('"episode_index":7'), `K labels the episode, kept in the browser (${s && s.reviews}; ${stored.trim().split("\n").length} line)`);
    await page.reload();
    s = await shows("ego_demo", 7, 13, 120000);
    check(s && s.reviews === 1, `after a reload the label is back (${s && s.reviews})`);
    await page.mouse.click(740, 300);
    await page.keyboard.press("c");
    await page.waitForTimeout(1000);
    s = await state();
    check(s && s.reviews === 0, `C clears it again (${s && s.reviews})`);
  });

  if (haveData) await part("LeRobot datasets over HTTP", async () => {
    // 3. LeRobot-written datasets over HTTP (range requests, no folder listings), AV1 video
    //    decoded by the browser; the picture matches ffmpeg's decode of the same frame.
    for (const [name, episode, frame, video, n] of [
      ["synthetic_bimanual_v30", 1, 40, "videos/observation.images.cam_high/chunk-000/file-000.mp4", 150 + 40],
      ["synthetic_bimanual_v21", 2, 10, "videos/chunk-000/observation.images.cam_high/episode_000002.mp4", 10],
    ]) {
      const ranged = stats.ranged;
      const t1 = Date.now();
      await page.goto(`${base}/index.html?url=data/${name}#episode=${episode}&frame=${frame}&view=plots`);
      s = await shows(name, episode, frame);
      check(s !== null, `${name}: ?url= + fragment opens episode ${episode} at frame ${frame} (${Date.now() - t1} ms)`);
      check(stats.ranged > ranged, `${name}: read with range requests (${stats.ranged - ranged})`);
      const t = s && s.triaged;
      check(t && t.episodes === 3 && t.rejected === 0, `${name}: its episodes were listed from metadata first, ${t && t.fetched_bytes} bytes fetched by then (${JSON.stringify(t)})`);
      if (s) {
        const file = path.join(data, name, video);
        const d = mae(s.shown.thumb, referenceThumb(file, n));
        const near = Math.min(mae(s.shown.thumb, referenceThumb(file, n - 2)), mae(s.shown.thumb, referenceThumb(file, n + 2)));
        check(d < 3 && d < near, `${name}: the picture is frame ${n} of the video (thumbnail off by ${d.toFixed(2)} per value; frames ${n}±2 by ${near.toFixed(2)})`);
      }
      await page.screenshot({ path: path.join(outDir, `${name}.png`) });
    }

    // A mixture TOML over HTTP: both sources, the link picks one.
    const dataBytes = (prefix) => Object.entries(stats.paths).filter(([p]) => p.startsWith(prefix) && p.includes("/data/")).reduce((n, [, b]) => n + b, 0);
    await page.goto(`${base}/index.html?url=mix/mixture.toml#source=v21&episode=1&frame=5`);
    s = await shows("v21", 1, 5);
    // Without a table the page scans in steps and shows each: the link's episode can be
    // shown before the last step.
    const midScan = s && s.scanned;
    s = s && (await settled());
    check(s !== null && s.episodes === 6 && s.shown.episode === 1,
      `?url= of a mixture TOML opens both sources (${s && s.episodes} episodes) at source v21 episode 1 frame 5 (shown with ${midScan ? midScan[0] + " of " + midScan[1] : "all"} episodes per source scanned)`);
    if (acegoView) {
      // With its published table the page scans nothing: of the data files it reads one
      // byte each (their sizes) and the rows of the episode it shows.
      const scanned = dataBytes("/mix/");
      await page.goto(`${base}/index.html?url=published/mixture.toml#source=v21&episode=1&frame=5`);
      s = await shows("v21", 1, 5);
      const read = dataBytes("/published/");
      const episodeFile = stats.paths["/published/v21/data/chunk-000/episode_000001.parquet"] || 0;
      check(s !== null && s.episodes === 6 && read - episodeFile <= 3 && !s.messages.some((m) => m.includes("stats.parquet")),
        `with its published statistics table the mixture opens reading ${read} bytes of data files (${episodeFile} of them the shown episode's), against ${scanned} without it`);
    }
    await page.goto(`${base}/index.html?url=data/synthetic_bimanual_v21#episode=2&frame=10&view=plots`);
    await shows("synthetic_bimanual_v21", 2, 10);

    // 4. Stepping through browser-decoded video: every step shows its own frame. The rate
    //    is printed (headless software rendering; not a pass/fail number).
    await page.mouse.click(740, 300);
    const t2 = Date.now();
    let steps = 0;
    for (let k = 1; k <= 10 && (await page.keyboard.press("ArrowRight"), await shows("synthetic_bimanual_v21", 2, 10 + k, 20000)); k++) steps = k;
    check(steps === 10, `ten ArrowRight steps each showed their decoded frame (${steps}; ${(steps * 1000 / (Date.now() - t2)).toFixed(1)} frames/s in headless Chromium)`);
    // Space plays (the decoder chases the playhead), Space again pauses on a decoded frame.
    await page.keyboard.press("Space");
    await page.waitForTimeout(3000);
    await page.keyboard.press("Space");
    const paused = (await state()).frame;
    s = await shows("synthetic_bimanual_v21", 2, paused, 20000);
    check(paused > 25 && s !== null, `playing the AV1 episode advanced to frame ${paused} and shows it when paused`);

    // A dataset that is not there: an error naming the file, and the page keeps working.
    await page.goto(`${base}/index.html?url=data/no_such_dataset#episode=0`);
    let missing = null;
    for (let i = 0; i < 200 && !missing; i++) {
      const st = await state();
      missing = st && st.messages.find((m) => m.includes("no_such_dataset/meta/info.json") && m.includes("not found"));
      if (!missing) await page.waitForTimeout(100);
    }
    check(Boolean(missing), `a missing dataset is reported with its file (${missing})`);
  });

  // 5. Drops: a .zip on the canvas (eframe's drop handler), then a folder's files as the
  //    page's folder walker hands them over; video of the zip plays from memory.
  if (haveData) await part("drops", async () => {
    await page.goto(`${base}/index.html#frame=0`);
    await shows("ego_demo", 0, 0);
    await answer(page, async () => {
      const bytes = await (await fetch("/zips/v30.zip")).arrayBuffer();
      const dt = new DataTransfer();
      dt.items.add(new File([bytes], "v30.zip", { type: "application/zip" }));
      document.getElementById("acego_canvas").dispatchEvent(new DragEvent("drop", { dataTransfer: dt, bubbles: true, cancelable: true }));
    });
    s = await shows("synthetic_bimanual_v30", 0, 0);
    check(s !== null, "a dropped .zip of a LeRobot v3.0 folder opens (episode 0, frame 0)");
    await answer(page, () => { location.hash = "#episode=2&frame=30"; });
    s = await shows("synthetic_bimanual_v30", 2, 30);
    if (s) {
      const file = path.join(data, "synthetic_bimanual_v30/videos/observation.images.cam_high/chunk-000/file-000.mp4");
      const d = mae(s.shown.thumb, referenceThumb(file, 150 + 157 + 30));
      check(d < 3, `the zip's AV1 video decodes from memory: episode 2 frame 30 (thumbnail off by ${d.toFixed(2)})`);
    } else check(false, "a link into the dropped zip moves to episode 2 frame 30");
    const v21 = path.join(data, "synthetic_bimanual_v21");
    const files = [];
    (function walk(d) { for (const e of fs.readdirSync(d, { withFileTypes: true })) { const p = path.join(d, e.name); e.isDirectory() ? walk(p) : files.push(path.relative(data, p)); } })(v21);
    await answer(page, async (files) => {
      const m = await import("/acego_web.js");
      const contents = await Promise.all(files.map(async (f) => new Uint8Array(await (await fetch("/data/" + f)).arrayBuffer())));
      m.openFiles(files, contents);
    }, files);
    s = await shows("synthetic_bimanual_v21", 0, 0);
    check(s !== null, `a dropped folder (${files.length} files) opens as its own source`);
    await page.screenshot({ path: path.join(outDir, "dropped_folder.png") });
  });

  // 6. The 3D view (this project's WGSL renderer) in the page: WebGL2 here, then WebGPU.
  await part("the 3D view", async () => {
    const link3d = `${base}/index.html?3d#source=robot_demo&episode=0&frame=10&view=3d`;
    await page.goto(link3d);
    s = await shows("robot_demo", 0, 10);
    await page.waitForTimeout(500);
    const webglGrey = await scenePixels(page, "scene3d_webgl.png");
    check(s && s.renderer === "Gl" && webglGrey.n > 2000, `3D view on WebGL2: the robot is drawn (${webglGrey.n} grey pixels; backend ${s && s.renderer})`);
    const gpuBrowser = await launch(WEBGPU);
    try {
      const gpuPage = await gpuBrowser.newPage({ viewport: { width: 1480, height: 920 } });
      await gpuPage.goto(link3d);
      let g = null;
      for (let i = 0; i < 600 && !(g && g.shown); i++) {
        g = await answer(gpuPage, () => (window.acegoState ? JSON.parse(window.acegoState) : null));
        await gpuPage.waitForTimeout(100);
      }
      await gpuPage.waitForTimeout(500);
      const gpuGrey = await scenePixels(gpuPage, "scene3d_webgpu.png");
      check(g && g.renderer === "BrowserWebGpu" && g.shown.row === 10 && Math.abs(gpuGrey.fraction - webglGrey.fraction) < 0.1 * webglGrey.fraction,
        `3D view on WebGPU: the same scene (${(100 * gpuGrey.fraction).toFixed(1)}% grey pixels vs ${(100 * webglGrey.fraction).toFixed(1)}%; backend ${g && g.renderer})`);
    } finally {
      await gpuBrowser.close();
    }
  });

  await part("compare", async () => {
    // 7. Compare: a deep link with a compare set, an alignment, a clock and a layout preset
    //    opens as linked (a human and a robot episode of the same task, both at φ = 0.5); the
    //    layout is kept in the browser's storage for the next visit.
    await page.goto(`${base}/index.html#view=compare&layout=compare&compare=ego_demo:0,robot_demo:0&align=phase&at=0.5`);
    let cmp = null;
    for (let t0 = Date.now(); Date.now() - t0 < 120000; await page.waitForTimeout(200)) {
      cmp = await state();
      if (cmp && cmp.compare && cmp.compare.length === 2 && cmp.compare.every((c) => c.step !== null) && cmp.views && cmp.views.compare) break;
    }
    const steps = cmp && cmp.compare ? cmp.compare.map((c) => `${c.source}#${c.episode_index}@${c.step}`).join(" ") : "";
    // φ = 0.5 → t = round(φ·L − H_d/2): 150 steps, H_d 60 → 45; 120 steps, H_d 40 → 40.
    check(cmp && cmp.layout === "compare" && steps === "ego_demo#0@45 robot_demo#0@40", `a compare link opens both episodes at φ = 0.5 (${steps}; layout ${cmp && cmp.layout})`);
    const linked = await answer(page, () => location.hash);
    check(linked.includes("layout=compare") && linked.includes("compare=ego_demo:0,robot_demo:0") && linked.includes("align=phase") && linked.includes("at=0.5"),
      `the address keeps the compare set (${linked})`);
    await page.waitForTimeout(1500);
    const clip = await viewClip(page, "compare");
    const half = { ...clip, width: Math.floor(clip.width / 2) };
    const blue = "Math.abs(r - 60) <= 20 && Math.abs(g - 140) <= 20 && Math.abs(b - 255) <= 20";
    const leftPane = await countPixels(page, await page.screenshot({ path: path.join(outDir, "compare.png"), clip }), blue);
    const robotPane = await countPixels(page, await page.screenshot({ clip: { ...half, x: clip.x + half.width } }), blue);
    const humanPane = await countPixels(page, await page.screenshot({ clip: half }), blue);
    check(humanPane.n > 200 && robotPane.n > 200, `both panes draw their episode's left hand / arm (${humanPane.n} and ${robotPane.n} blue pixels of ${leftPane.n})`);
    await page.waitForTimeout(2500);
    await page.goto(`${base}/index.html#frame=0`);
    let kept = null;
    for (let t0 = Date.now(); Date.now() - t0 < 60000 && !(kept && kept.episodes); await page.waitForTimeout(200)) kept = await state();
    check(kept && kept.layout === "compare", `the chosen layout is kept in the browser for the next visit (${kept && kept.layout})`);
  });

  // 8. The doctor tab on that source: it diagnoses by itself, decoding its frames with the
  //    browser's AV1 decoder, and names the video's lag.
  if (doctorData) await part("the doctor", async () => {
    const t1 = Date.now();
    await page.goto(`${base}/index.html?url=doctor#episode=0&frame=40&view=doctor`);
    let d = null;
    for (; Date.now() - t1 < 240000; await page.waitForTimeout(300)) {
      d = await state();
      if (d && d.doctor) break;
    }
    const doc = d && d.doctor;
    await page.screenshot({ path: path.join(outDir, "doctor.png") });
    check(doc && doc.best === "video lags the data by 3 steps" && doc.motion > 0.8 && doc.frames_decoded > 100,
      `the doctor names the video's +3 lag from frames the browser decoded (${JSON.stringify(doc)}, ${Date.now() - t1} ms)`);
  });
  else if (process.env.ACEGO_STRICT) {
    check(false, "ACEGO_DOCTOR_DATA is set in CI");
  }
} finally {
  fs.rmSync(zips, { recursive: true, force: true });
  fs.rmSync(mix, { recursive: true, force: true });
  fs.rmSync(published, { recursive: true, force: true });
  await browser.close();
  server.close();
}
console.log(failures ? `${failures} check(s) failed` : "all browser checks passed");
process.exit(failures ? 1 : 0);
