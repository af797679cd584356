// A static file server with HTTP range requests and no folder listings (like an object
// store or a dataset hub): the web bundle at /, the shared LeRobot datasets at /data/.
// It counts what it serves (in all and per path), so the browser test can check that reads
// were ranged and which files were read.
import http from "node:http";
import fs from "node:fs";
import path from "node:path";

const TYPES = { ".html": "text/html", ".js": "text/javascript", ".wasm": "application/wasm", ".mp4": "video/mp4", ".json": "application/json" };

export function serve(mounts, port = 0) {
  const stats = { requests: 0, ranged: 0, bytes: 0, notFound: 0, paths: {} };
  const server = http.createServer((req, res) => {
    stats.requests++;
    const url = new URL(req.url, "http://x");
    const pathname = decodeURIComponent(url.pathname);
    const mount = Object.keys(mounts).filter((m) => pathname.startsWith(m)).sort((a, b) => b.length - a.length)[0];
    let file = mount !== undefined ? path.join(mounts[mount], pathname.slice(mount.length)) : null;
    if (file && pathname.endsWith("/")) file = path.join(file, "index.html");
    if (!file || !file.startsWith(mounts[mount]) || !fs.existsSync(file) || !fs.statSync(file).isFile()) {
      stats.notFound++;
      res.writeHead(404, { "content-type": "text/plain" });
      return res.end("not found");
    }
    const size = fs.statSync(file).size;
    const headers = { "content-type": TYPES[path.extname(file)] || "application/octet-stream", "accept-ranges": "bytes" };
    const m = /^bytes=(\d*)-(\d*)$/.exec(req.headers.range || "");
    let start = 0, end = size - 1, status = 200;
    if (m) {
      if (m[1] === "") { start = Math.max(0, size - Number(m[2])); } else { start = Number(m[1]); if (m[2] !== "") end = Math.min(Number(m[2]), size - 1); }
      if (start >= size) {
        res.writeHead(416, { ...headers, "content-range": `bytes */${size}` });
        return res.end();
      }
      status = 206;
      headers["content-range"] = `bytes ${start}-${end}/${size}`;
      stats.ranged++;
    }
    headers["content-length"] = end - start + 1;
    res.writeHead(status, headers);
    stats.bytes += end - start + 1;
    stats.paths[pathname] = (stats.paths[pathname] || 0) + end - start + 1;
    if (req.method === "HEAD") return res.end();
    fs.createReadStream(file, { start, end }).pipe(res);
  });
  return new Promise((ok) => server.listen(port, "127.0.0.1", () => ok({ server, stats, port: server.address().port })));
}

// `node serve.mjs DIST DATA [PORT]`: serve by hand.
if (process.argv[1] && process.argv[1].endsWith("serve.mjs")) {
  const [dist, data, port] = process.argv.slice(2);
  const { port: p } = await serve({ "/": path.resolve(dist), "/data/": path.resolve(data) }, Number(port || 8080));
  console.log(`serving ${dist} at http://127.0.0.1:${p}/ and ${data} at /data/`);
}
