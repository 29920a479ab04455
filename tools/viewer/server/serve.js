#!/usr/bin/env node
// Serves the viewer page and one .prts file on the loopback address (what `prts view` runs).
//
// Only these are served: the page (page/), the reader (src/), the parts of three, draco3d and fzstd the
// page imports, the named .prts as /file.prts, and the lights made at start-up by `prts light`
// (SH as JSON, the map as an EXR) under /lights/. Everything else is 404: `..`, absolute and
// percent-encoded paths are refused before any file is looked at, and a file whose real path
// (symlinks resolved) leaves its folder is not served. No directory is ever listed. Range
// requests are answered with 206; --throttle B sends the .prts at B bytes/s in chunked encoding,
// as a slow download would arrive.
//
// A server a user leaves running survives any request: only origin-form targets ("/path") are
// answered (absolute-form, authority-form and malformed ones get 400), and whatever fails inside a
// handler (a file moved away, an unreadable one) becomes a 4xx/5xx response. The temporary folder
// of the lights goes away however the server ends: closed, interrupted, terminated or failing.
import { createServer } from "node:http";
import { execFile } from "node:child_process";
import { mkdtempSync, realpathSync, rmSync, statSync, createReadStream, openSync, readSync, closeSync } from "node:fs";
import { tmpdir } from "node:os";
import path from "node:path";
import { fileURLToPath } from "node:url";
import { promisify } from "node:util";

const here = path.dirname(fileURLToPath(import.meta.url));
const viewer = path.resolve(here, "..");
const repo = path.resolve(viewer, "../..");

const USAGE = `usage: serve.js FILE.prts [--port P] [--host H] [--prts PATH] [--env NAME=SPEC]... [--throttle BYTES_PER_S]
Serves the prtbake viewer and FILE.prts on http://H:P/ (default 127.0.0.1, port 8750; 0 picks a free one).
  --prts PATH        the prts tool, which projects the lights (default: build/bin/prts of this checkout)
  --env NAME=SPEC    one more light to choose from: sky | constant:V | MAP.exr (repeatable)
  --throttle B       send the .prts at B bytes per second, chunked (to watch a slow download stream in)
  --host H           the address to bind (default 127.0.0.1: this machine only)`;

function parseArgs(argv) {
  const a = { port: 8750, host: "127.0.0.1", prts: path.join(repo, "build/bin/prts"), envs: [], throttle: 0 };
  for (let i = 0; i < argv.length; ++i) {
    const flag = argv[i];
    const value = () => {
      if (i + 1 >= argv.length) throw new Error(`${flag} needs a value`);
      return argv[++i];
    };
    if (flag === "--help" || flag === "-h") {
      console.log(USAGE);
      process.exit(0);
    } else if (flag === "--port") a.port = Number(value());
    else if (flag === "--host") a.host = value();
    else if (flag === "--prts") a.prts = value();
    else if (flag === "--throttle") a.throttle = Number(value());
    else if (flag === "--env") {
      const v = value();
      const eq = v.indexOf("=");
      if (eq <= 0 || !/^[A-Za-z0-9_-]+$/.test(v.slice(0, eq))) throw new Error(`--env ${v}: expected NAME=SPEC`);
      a.envs.push({ name: v.slice(0, eq), spec: v.slice(eq + 1) });
    } else if (flag.startsWith("-")) throw new Error(`unknown option ${flag}`);
    else if (a.file) throw new Error(`one .prts file only (also got ${flag})`);
    else a.file = flag;
  }
  if (!a.file) throw new Error("no .prts file named");
  if (!Number.isInteger(a.port) || a.port < 0 || a.port > 65535) throw new Error(`--port ${a.port}: 0 to 65535`);
  if (!(a.throttle >= 0)) throw new Error(`--throttle ${a.throttle}: bytes per second, at least 0`);
  return a;
}

// A built-in light's map: in the viewer's own lights/ (an installed viewer) or, in a checkout, the
// repository's test data it is copied from at install.
function builtInMap(name) {
  const own = path.join(viewer, "lights", name);
  try {
    if (statSync(own).isFile()) return own;
  } catch {}
  return path.join(repo, "tests/data", name);
}

// The lights to choose from: the file's own (read by the page from its LGHT chunk) and these,
// each projected by `prts light` at the file's lmax, with the map written beside it.
const BUILT_IN_LIGHTS = [
  { name: "sky", spec: "sky" },
  { name: "studio", spec: builtInMap("studio.exr") },
  { name: "forest", spec: builtInMap("forest.exr") },
  { name: "white", spec: "constant:1" },
];

// The .prts header's SH band count, read without the reader (the server trusts nothing it serves,
// and a bad file is the page's to report): META's lmax, or 3.
function lmaxOf(file) {
  try {
    const fd = openSync(file, "r");
    const b = Buffer.alloc(256);
    const n = readSync(fd, b, 0, 256, 0);
    closeSync(fd);
    const count = n >= 48 ? b.readUInt32LE(32) : 0;
    const meta = 48 + 32 + 32 * count + 32; // header, directory, META's chunk header
    if (meta + 12 <= n) return Math.min(7, b.readUInt32LE(meta + 8));
  } catch {}
  return 3;
}

async function makeLights(args, cache) {
  const run = promisify(execFile);
  const lmax = lmaxOf(args.file);
  const out = [];
  for (const { name, spec } of [...BUILT_IN_LIGHTS, ...args.envs]) {
    const image = path.join(cache, `${name}.exr`);
    try {
      const { stdout } = await run(args.prts, ["light", spec, "--lmax", String(lmax), "--json", "--image", image]);
      const sh = JSON.parse(stdout);
      const source = spec.startsWith(viewer) || spec.startsWith(repo) ? path.basename(spec) : spec;
      out.push({ name, source, lmax, r: sh.r, g: sh.g, b: sh.b, map: `/lights/${name}.exr` });
    } catch (e) {
      process.stderr.write(`prts view: light ${name} (${spec}) skipped: ${String(e.stderr || e.message).trim()}\n`);
    }
  }
  return out;
}

const TYPES = {
  ".html": "text/html; charset=utf-8",
  ".js": "text/javascript; charset=utf-8",
  ".mjs": "text/javascript; charset=utf-8",
  ".css": "text/css; charset=utf-8",
  ".json": "application/json",
  ".wasm": "application/wasm",
  ".png": "image/png",
};

// URL prefix -> folder under the viewer's root. Only files under these are served.
function servedFolders(root) {
  const three = path.join(root, "node_modules/three");
  return [
    ["/page/", path.join(root, "page")],
    ["/src/", path.join(root, "src")],
    ["/three/build/", path.join(three, "build")],
    ["/three/jsm/", path.join(three, "examples/jsm")],
    ["/draco3d/", path.join(root, "node_modules/draco3d")],
    ["/fzstd/", path.join(root, "node_modules/fzstd/esm")],
  ];
}

/** The file a request path names, or null (404). */
function resolveRequest(rawPath, folders) {
  if (rawPath.includes("\\") || rawPath.includes("\0")) return null;
  // Percent-encoded bytes are decoded once; what they spell must then pass the same checks, so
  // %2e%2e%2f is `../` and refused, and %252e stays a literal name that does not exist.
  let decoded;
  try {
    decoded = decodeURIComponent(rawPath);
  } catch {
    return null;
  }
  if (decoded.includes("\\") || decoded.includes("\0") || !decoded.startsWith("/")) return null;
  const segments = decoded.split("/");
  if (segments.some((s) => s === ".." || s === ".")) return null;
  for (const [prefix, folder] of folders) {
    if (!decoded.startsWith(prefix)) continue;
    const rest = decoded.slice(prefix.length);
    if (!rest || rest.startsWith("/")) return null;
    const candidate = path.join(folder, rest);
    let real, root;
    try {
      real = realpathSync(candidate);
      root = realpathSync(folder);
    } catch {
      return null;
    }
    if (!real.startsWith(root + path.sep)) return null; // a symlink out of the folder
    try {
      if (!statSync(real).isFile()) return null; // no directory listings
    } catch {
      return null;
    }
    return real;
  }
  return null;
}

// "bytes=a-b", "bytes=a-" or "bytes=-n" against a file of `size` bytes: {start, end} (inclusive),
// "unsatisfiable", or null for a header that is ignored (multiple ranges, malformed).
function parseRange(header, size) {
  const m = /^bytes=(\d*)-(\d*)$/.exec(header.trim());
  if (!m || (m[1] === "" && m[2] === "")) return null;
  let start, end;
  if (m[1] === "") {
    const n = Number(m[2]);
    if (n === 0) return "unsatisfiable";
    start = Math.max(0, size - n);
    end = size - 1;
  } else {
    start = Number(m[1]);
    end = m[2] === "" ? size - 1 : Math.min(Number(m[2]), size - 1);
    if (m[2] !== "" && Number(m[2]) < start) return null;
  }
  if (start >= size) return "unsatisfiable";
  return { start, end };
}

// The response to a request that cannot be answered as asked, unless one is already under way
// (then the connection is dropped).
function fail(res, status, text) {
  if (res.headersSent) return res.destroy();
  res.writeHead(status, { "Content-Type": "text/plain" });
  res.end(text + "\n");
}

function sendFile(req, res, file, type, throttle) {
  let size;
  try {
    size = statSync(file).size;
  } catch {
    return fail(res, 404, "not found");
  }
  const headers = { "Content-Type": type, "Accept-Ranges": "bytes", "Cache-Control": "no-store", "X-Content-Type-Options": "nosniff" };
  let start = 0;
  let end = size - 1;
  let status = 200;
  if (req.headers.range) {
    const r = parseRange(req.headers.range, size);
    if (r === "unsatisfiable") {
      res.writeHead(416, { "Content-Range": `bytes */${size}` });
      return res.end();
    }
    if (r) {
      ({ start, end } = r);
      status = 206;
      headers["Content-Range"] = `bytes ${start}-${end}/${size}`;
    }
  }
  if (!throttle) headers["Content-Length"] = String(end - start + 1);
  res.writeHead(status, headers);
  if (req.method === "HEAD" || size === 0) return res.end();
  if (!throttle) {
    const stream = createReadStream(file, { start, end });
    stream.on("error", () => res.destroy());
    return stream.pipe(res);
  }
  // Throttled: a tenth of the rate every 100 ms, each slice its own HTTP chunk.
  const slice = Math.max(1, Math.floor(throttle / 10));
  const stream = createReadStream(file, { start, end, highWaterMark: slice });
  stream.on("data", (bytes) => {
    stream.pause();
    res.write(bytes);
    setTimeout(() => stream.resume(), 100);
  });
  stream.on("end", () => res.end());
  stream.on("error", () => res.destroy());
  res.on("close", () => stream.destroy());
}

export async function startServer(args) {
  const file = realpathSync(args.file);
  if (!statSync(file).isFile()) throw new Error(`${args.file}: not a regular file`);
  const cache = mkdtempSync(path.join(tmpdir(), "prts-view-"));
  const removeCache = () => rmSync(cache, { recursive: true, force: true });
  // Whatever ends the process (exit, an uncaught error, a signal handled below) removes it.
  process.once("exit", removeCache);
  let lights;
  try {
    lights = await makeLights({ ...args, file }, cache);
  } catch (e) {
    removeCache();
    throw e;
  }
  const root = args.root ?? viewer; // the tests serve a copy with planted symlinks
  const folders = servedFolders(root);
  const lightFiles = new Map(lights.map((l) => [l.map, path.join(cache, `${l.name}.exr`)]));
  const name = path.basename(args.file);
  const answer = (req, res) => {
    // Origin-form only: "/path?query". An absolute-form target (http://host/path) would bypass the
    // Host check below; authority-form (host:port) is CONNECT's; anything else is malformed.
    if (typeof req.url !== "string" || !req.url.startsWith("/") || req.url.startsWith("//"))
      return fail(res, 400, "bad request target");
    // A page elsewhere that points a DNS name at 127.0.0.1 must not read the file: on loopback
    // only loopback host names are answered.
    const host = (req.headers.host ?? "").replace(/:\d+$/, "");
    if (args.host === "127.0.0.1" && !["127.0.0.1", "localhost", "[::1]"].includes(host)) return fail(res, 403, "forbidden host");
    if (req.method !== "GET" && req.method !== "HEAD") {
      res.writeHead(405, { Allow: "GET, HEAD" });
      return res.end();
    }
    const p = req.url.split("?")[0];
    if (p === "/" || p === "/index.html") return sendFile(req, res, path.join(root, "page/index.html"), TYPES[".html"], 0);
    if (p === "/file.prts") return sendFile(req, res, file, "application/octet-stream", args.throttle);
    if (p === "/lights.json") {
      const body = JSON.stringify({ file: name, lights });
      res.writeHead(200, { "Content-Type": TYPES[".json"], "Cache-Control": "no-store", "Content-Length": Buffer.byteLength(body) });
      return res.end(body);
    }
    if (lightFiles.has(p)) return sendFile(req, res, lightFiles.get(p), "application/octet-stream", 0);
    const target = resolveRequest(p, folders);
    if (!target) return fail(res, 404, "not found");
    sendFile(req, res, target, TYPES[path.extname(target)] ?? "application/octet-stream", 0);
  };
  const server = createServer((req, res) => {
    try {
      answer(req, res);
    } catch (e) {
      fail(res, 500, `internal error: ${e.message}`);
    }
  });
  // CONNECT (authority-form) is no request for this server; Node hands it over apart.
  server.on("connect", (_, socket) => socket.end("HTTP/1.1 405 Method Not Allowed\r\nAllow: GET, HEAD\r\nConnection: close\r\n\r\n"));
  // A request Node's parser cannot read at all: 400 on that connection, the server goes on.
  server.on("clientError", (_, socket) => {
    if (socket.writable) socket.end("HTTP/1.1 400 Bad Request\r\nConnection: close\r\n\r\n");
    else socket.destroy();
  });
  try {
    await new Promise((resolve, reject) => {
      server.once("error", reject);
      server.listen(args.port, args.host, resolve);
    });
  } catch (e) {
    removeCache();
    throw e;
  }
  server.on("close", () => {
    removeCache();
    process.removeListener("exit", removeCache);
  });
  server.cacheDir = cache; // the lights' maps; removed when the server closes or the process ends
  return server;
}

if (process.argv[1] && realpathSync(process.argv[1]) === fileURLToPath(import.meta.url)) {
  let args;
  try {
    args = parseArgs(process.argv.slice(2));
  } catch (e) {
    process.stderr.write(`prts view: error: ${e.message}\n${USAGE}\n`);
    process.exit(2);
  }
  try {
    const server = await startServer(args);
    const { port } = server.address();
    const shown = args.host.includes(":") ? `[${args.host}]` : args.host;
    console.log(`prts view: serving ${args.file} at http://${shown}:${port}/`);
    // Open connections (a page still streaming) must not keep a stopped server alive.
    const stop = () => {
      server.close(() => process.exit(0));
      server.closeAllConnections?.();
    };
    process.on("SIGINT", stop);
    process.on("SIGTERM", stop);
    process.on("SIGHUP", stop);
  } catch (e) {
    process.stderr.write(`prts view: error: ${e.message}\n`);
    process.exit(2);
  }
}
