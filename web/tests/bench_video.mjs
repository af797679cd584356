// How fast the browser decodes the LeRobot-written AV1 videos the way the web app reads
// them (seek a hidden <video> to each frame, draw it into a canvas, read the pixels back),
// in headless Chromium; prints frames per second. `node web/tests/bench_video.mjs`.
import { chromium } from "playwright-core";
import path from "node:path";
import { fileURLToPath } from "node:url";
import { serve } from "./serve.mjs";

const here = path.dirname(fileURLToPath(import.meta.url));
const data = path.resolve(here, "../../../shared/data/lerobot");
const { server, port } = await serve({ "/data/": data });
const browser = await chromium.launch({
  executablePath: process.env.CHROMIUM || "/usr/bin/chromium",
  args: ["--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking", "--no-first-run"],
});
const page = await browser.newPage();
await page.goto(`http://127.0.0.1:${port}/data/`).catch(() => {});
for (const file of ["synthetic_bimanual_v30/videos/observation.images.cam_high/chunk-000/file-000.mp4"]) {
  const r = await page.evaluate(async (url) => {
    const v = document.createElement("video");
    v.muted = true; v.preload = "auto"; v.src = url;
    await new Promise((ok, err) => { v.onloadeddata = ok; v.onerror = () => err(String(v.error && v.error.message)); });
    const c = document.createElement("canvas");
    c.width = v.videoWidth; c.height = v.videoHeight;
    const g = c.getContext("2d", { willReadFrequently: true });
    const frames = Math.floor(v.duration * 30) - 1;
    const t0 = performance.now();
    for (let i = 0; i < frames; i++) {
      v.currentTime = (i + 0.45) / 30;
      await new Promise((ok) => { v.onseeked = ok; });
      g.drawImage(v, 0, 0);
      g.getImageData(0, 0, c.width, c.height);
    }
    const webcodecs = typeof VideoDecoder !== "undefined" && (await VideoDecoder.isConfigSupported({ codec: "av01.0.05M.08" })).supported;
    return { frames, size: `${v.videoWidth}x${v.videoHeight}`, fps: frames / ((performance.now() - t0) / 1000), webcodecs };
  }, `/data/${file}`);
  console.log(`${file}: ${r.frames} frames ${r.size} AV1, sequential seek + draw + read-back ${r.fps.toFixed(0)} frames/s (WebCodecs AV1 available: ${r.webcodecs})`);
}
await browser.close();
server.close();
