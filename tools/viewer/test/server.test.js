// The viewer's server: what it serves, what it refuses (traversal in every spelling, symlinks out
// of its folders, directories, other hosts), range requests and a throttled, chunked download.
import { test, after } from "node:test";
import assert from "node:assert/strict";
import { spawn, spawnSync } from "node:child_process";
import { cpSync, existsSync, mkdirSync, readFileSync, readdirSync, renameSync, symlinkSync, writeFileSync } from "node:fs";
import net from "node:net";
import path from "node:path";
import { fileURLToPath } from "node:url";
import { startServer } from "../server/serve.js";
import { BAKES, PRTS, bake, scratch } from "./helpers.js";

const viewer = path.resolve(path.dirname(fileURLToPath(import.meta.url)), "..");
const dir = scratch();
const file = bake(dir, "grey", BAKES.grey);

// A copy of the viewer's served folders with a planted secret beside them and symlinks that
// point at it from inside.
const root = path.join(dir, "viewer");
cpSync(path.join(viewer, "page"), path.join(root, "page"), { recursive: true });
cpSync(path.join(viewer, "src"), path.join(root, "src"), { recursive: true });
mkdirSync(path.join(root, "node_modules"));
symlinkSync(path.join(viewer, "node_modules/three"), path.join(root, "node_modules/three"));
symlinkSync(path.join(viewer, "node_modules/draco3d"), path.join(root, "node_modules/draco3d"));
writeFileSync(path.join(root, "secret.txt"), "secret\n");
symlinkSync(path.join(root, "secret.txt"), path.join(root, "page/link-out.txt"));
symlinkSync(root, path.join(root, "src/up"));
symlinkSync("/etc/passwd", path.join(root, "page/passwd"));

const server = await startServer({ file: file.path, port: 0, host: "127.0.0.1", prts: PRTS, envs: [], throttle: 0, root });
const { port } = server.address();
after(() => server.close());

// One raw HTTP/1.1 request, the path sent exactly as given (fetch() would normalize `..`).
function raw(requestPath, { method = "GET", headers = {} } = {}) {
  return new Promise((resolve, reject) => {
    const socket = net.connect(port, "127.0.0.1");
    const lines = [`${method} ${requestPath} HTTP/1.1`, `Host: ${headers.Host ?? `127.0.0.1:${port}`}`, "Connection: close"];
    for (const [k, v] of Object.entries(headers)) if (k !== "Host") lines.push(`${k}: ${v}`);
    socket.write(lines.join("\r\n") + "\r\n\r\n");
    const chunks = [];
    socket.on("data", (c) => chunks.push(c));
    socket.on("error", reject);
    socket.on("end", () => {
      const all = Buffer.concat(chunks);
      const split = all.indexOf("\r\n\r\n");
      const head = all.subarray(0, split).toString("latin1").split("\r\n");
      const status = Number(head[0].split(" ")[1]);
      const fields = Object.fromEntries(head.slice(1).map((l) => [l.slice(0, l.indexOf(":")).toLowerCase(), l.slice(l.indexOf(":") + 1).trim()]));
      resolve({ status, headers: fields, body: all.subarray(split + 4) });
    });
  });
}

test("it serves the page, the reader, three, draco3d and the named file", async () => {
  for (const p of ["/", "/page/viewer.js", "/src/prts.js", "/three/build/three.module.js", "/three/jsm/loaders/EXRLoader.js", "/draco3d/draco_decoder.wasm"])
    assert.equal((await raw(p)).status, 200, p);
  const r = await raw("/file.prts");
  assert.equal(r.status, 200);
  assert.equal(Number(r.headers["content-length"]), file.bytes.length);
  assert.deepEqual(new Uint8Array(r.body), file.bytes);
  assert.equal((await raw("/draco3d/draco_decoder.wasm")).headers["content-type"], "application/wasm");
});

test("the lights come from prts light, at the file's lmax, with their maps", async () => {
  const r = await raw("/lights.json");
  const { lights } = JSON.parse(r.body);
  assert.deepEqual(lights.map((l) => l.name), ["sky", "studio", "forest", "white"]);
  const sky = JSON.parse(spawnSync(PRTS, ["light", "sky", "--lmax", "3", "--json"]).stdout);
  assert.deepEqual(lights[0].r, sky.r);
  const map = await raw(lights[0].map);
  assert.equal(map.status, 200);
  assert.deepEqual([...map.body.subarray(0, 4)], [0x76, 0x2f, 0x31, 0x01]); // OpenEXR magic
});

test("traversal, absolute, encoded and backslashed paths are 404", async () => {
  const attempts = [
    "/../package.json", "/page/../../package.json", "/page/../server/serve.js", "/src/%2e%2e/package.json",
    "/src/%2e%2e%2f%2e%2e%2fpackage.json", "/page/..%2fsecret.txt", "/page/%2e%2e%2fsecret.txt", "/page/%252e%252e/secret.txt",
    "//etc/passwd", "/etc/passwd", "/%2Fetc%2Fpasswd", "/page/%2Fetc%2Fpasswd", "/page/..\\secret.txt", "/page/%5c..%5csecret.txt",
    "/three/build/../../../../package.json", "/three/jsm/../../package.json", "/draco3d/../three/package.json",
    "/src/%00", "/page/viewer.js%00.html", "/page/%zz", "/secret.txt", "/package.json", "/test/helpers.js", "/server/serve.js",
    "http://127.0.0.1/../secret.txt", "/page/./viewer.js",
  ];
  for (const p of attempts) {
    const r = await raw(p);
    // 400 for targets that are not origin-form ("//etc/passwd", "http://..."), 404 for the rest.
    assert.ok([400, 404].includes(r.status), `${p}: ${r.status}`);
    assert.ok(!r.body.includes("secret") && !r.body.includes("root:"), p);
  }
});

// Request lines that once ended the server (GET // threw in URL parsing, before the Host check):
// each is answered, and the server answers the next request as before.
test("malformed, absolute-form and authority-form targets are 400 and the server goes on", async () => {
  const cases = [
    ["GET", "//", 400], ["GET", "//file.prts", 400], ["GET", "http://127.0.0.1/file.prts", 400],
    ["GET", "http://attacker.example/file.prts", 400], ["GET", "127.0.0.1:80", 400], ["CONNECT", "127.0.0.1:80", 405],
    ["OPTIONS", "*", 400], ["GET", "file.prts", 400], ["GET", "/%", 404], ["GET", "/?", 200],
  ];
  for (const [method, target, status] of cases) {
    const r = await raw(target, { method });
    assert.equal(r.status, status, `${method} ${target}`);
    assert.equal((await raw("/")).status, 200, `after ${method} ${target}`);
  }
});

// A bounded property: 400 request targets of random bytes from an alphabet of the characters
// that matter to URL parsing; every one gets an HTTP status (or, for what Node's parser refuses,
// a closed connection) and the server still serves the page afterwards.
test("random request targets never end the server", async () => {
  let seed = 12345;
  const next = () => (seed = (seed * 1103515245 + 12345) % 2147483648) / 2147483648;
  const alphabet = ["/", "/", "%", "2e", "2f", "5c", "00", ".", "..", ":", "?", "#", "@", "[", "]", "\\", "a", "file.prts", "http:", "~", "%zz"];
  for (let i = 0; i < 400; ++i) {
    let target = next() < 0.8 ? "/" : "";
    const n = 1 + Math.floor(next() * 8);
    for (let k = 0; k < n; ++k) target += alphabet[Math.floor(next() * alphabet.length)];
    const r = await raw(target).catch(() => ({ status: 0 }));
    assert.ok(r.status === 0 || (r.status >= 200 && r.status < 600) || Number.isNaN(r.status), `${target}: ${r.status}`);
  }
  assert.equal((await raw("/")).status, 200);
});

test("a served file moved away is 404, and the server goes on", async () => {
  const moving = bake(dir, "moving", BAKES.grey);
  const s = await startServer({ file: moving.path, port: 0, host: "127.0.0.1", prts: PRTS, envs: [], throttle: 0 });
  try {
    const at = (p) => fetch(`http://127.0.0.1:${s.address().port}${p}`);
    assert.equal((await at("/file.prts")).status, 200);
    renameSync(moving.path, moving.path + ".moved");
    assert.equal((await at("/file.prts")).status, 404);
    assert.equal((await at("/")).status, 200);
  } finally {
    s.close();
  }
});

test("the lights' temporary folder goes away however the server ends", async () => {
  // Each server gets a temporary directory of its own, so servers of tests running beside this one
  // (their folders come and go too) are not counted.
  const tmp = path.join(dir, "tmp");
  mkdirSync(tmp, { recursive: true });
  const folders = () => readdirSync(tmp).filter((f) => f.startsWith("prts-view-"));
  for (const signal of ["SIGTERM", "SIGINT", "SIGHUP"]) {
    const child = spawn("node", [path.join(viewer, "server/serve.js"), file.path, "--port", "0", "--prts", PRTS], {
      env: { ...process.env, TMPDIR: tmp },
    });
    const line = await new Promise((resolve) => child.stdout.once("data", (d) => resolve(d.toString())));
    const url = /at (http:\/\/127\.0\.0\.1:\d+\/)/.exec(line)[1];
    const made = folders();
    assert.equal(made.length, 1, `${signal}: one folder made`);
    // A request that once killed it, then the signal: it stops cleanly and removes its folder.
    await fetch(url + "lights.json");
    child.kill(signal);
    assert.equal(await new Promise((resolve) => child.on("exit", resolve)), 0, signal);
    assert.deepEqual(folders(), [], `${signal}: ${made[0]} is left behind`);
  }
  // A server closed from its own process removes it too.
  const s = await startServer({ file: file.path, port: 0, host: "127.0.0.1", prts: PRTS, envs: [], throttle: 0 });
  assert.ok(existsSync(s.cacheDir));
  await new Promise((resolve) => s.close(resolve));
  assert.ok(!existsSync(s.cacheDir), `${s.cacheDir} is left behind`);
});

test("symlinks out of a served folder and directories are 404, never listed", async () => {
  for (const p of ["/page/link-out.txt", "/page/passwd", "/src/up/secret.txt", "/src/up/page/viewer.js", "/page/", "/src/", "/three/build/", "/draco3d/", "/three/jsm/loaders", "/page"])
    assert.equal((await raw(p)).status, 404, p);
});

test("another host name and other methods are refused", async () => {
  assert.equal((await raw("/file.prts", { headers: { Host: "attacker.example" } })).status, 403);
  assert.equal((await raw("/file.prts", { headers: { Host: "localhost:1" } })).status, 200);
  assert.equal((await raw("/file.prts", { method: "POST" })).status, 405);
  assert.equal((await raw("/file.prts", { method: "DELETE" })).status, 405);
});

test("range requests get 206 with exactly the bytes asked for", async () => {
  const n = file.bytes.length;
  const cases = [["bytes=0-47", 0, 47], ["bytes=100-", 100, n - 1], ["bytes=-16", n - 16, n - 1], [`bytes=${n - 5}-${n + 100}`, n - 5, n - 1]];
  for (const [range, start, end] of cases) {
    const r = await raw("/file.prts", { headers: { Range: range } });
    assert.equal(r.status, 206, range);
    assert.equal(r.headers["content-range"], `bytes ${start}-${end}/${n}`);
    assert.deepEqual(new Uint8Array(r.body), file.bytes.subarray(start, end + 1));
  }
  const beyond = await raw("/file.prts", { headers: { Range: `bytes=${n}-` } });
  assert.equal(beyond.status, 416);
  assert.equal(beyond.headers["content-range"], `bytes */${n}`);
  // A header it does not understand is ignored: the whole file.
  assert.equal((await raw("/file.prts", { headers: { Range: "bytes=0-1,5-9" } })).status, 200);
  const head = await raw("/file.prts", { method: "HEAD" });
  assert.equal(Number(head.headers["content-length"]), n);
  assert.equal(head.body.length, 0);
});

test("a throttled server sends the file chunked, slowly, and completely", async () => {
  const slow = await startServer({ file: file.path, port: 0, host: "127.0.0.1", prts: PRTS, envs: [], throttle: 20000 });
  try {
    const start = performance.now();
    const r = await fetch(`http://127.0.0.1:${slow.address().port}/file.prts`);
    assert.equal(r.headers.get("transfer-encoding"), "chunked");
    assert.equal(r.headers.get("content-length"), null);
    const reader = r.body.getReader();
    const arrivals = [];
    let bytes = 0;
    for (;;) {
      const { value, done } = await reader.read();
      if (done) break;
      bytes += value.length;
      arrivals.push(performance.now() - start);
    }
    assert.equal(bytes, file.bytes.length);
    const seconds = file.bytes.length / 20000;
    assert.ok(arrivals[0] < 500, `first bytes after ${arrivals[0]} ms`);
    assert.ok(arrivals.at(-1) > 0.8 * seconds * 1000, `all bytes after ${arrivals.at(-1)} ms`);
  } finally {
    slow.close();
  }
});

test("the command line: --help, a missing file and bad options exit as a tool should", () => {
  const serve = path.join(viewer, "server/serve.js");
  const help = spawnSync("node", [serve, "--help"]);
  assert.equal(help.status, 0);
  assert.match(help.stdout.toString(), /usage: serve.js FILE.prts/);
  for (const args of [[], ["x.prts", "--port", "70000"], ["x.prts", "--bogus"], [path.join(dir, "missing.prts"), "--port", "0"]]) {
    const r = spawnSync("node", [serve, ...args]);
    assert.equal(r.status, 2, args.join(" "));
    assert.match(r.stderr.toString(), /prts view: error: /);
  }
});

test("started from the command line it prints where it serves and stops on SIGTERM", async () => {
  const child = spawn("node", [path.join(viewer, "server/serve.js"), file.path, "--port", "0", "--prts", PRTS]);
  const line = await new Promise((resolve) => child.stdout.once("data", (d) => resolve(d.toString())));
  const url = /at (http:\/\/127\.0\.0\.1:\d+\/)/.exec(line)[1];
  assert.equal((await fetch(url + "file.prts")).status, 200);
  child.kill("SIGTERM");
  assert.equal(await new Promise((resolve) => child.on("exit", resolve)), 0);
});

test("prts view runs this server on the file and prints its address", async () => {
  const child = spawn(PRTS, ["view", file.path, "--port", "0"]);
  const line = await new Promise((resolve) => child.stdout.once("data", (d) => resolve(d.toString())));
  const url = /at (http:\/\/127\.0\.0\.1:\d+\/)/.exec(line)[1];
  const body = new Uint8Array(await (await fetch(url + "file.prts")).arrayBuffer());
  assert.deepEqual(body, file.bytes);
  assert.equal((await fetch(url + "lights.json").then((r) => r.json())).lights.length, 4);
  child.kill("SIGTERM");
  assert.equal(await new Promise((resolve) => child.on("exit", resolve)), 0);
  const missing = spawnSync(PRTS, ["view", path.join(dir, "missing.prts")]);
  assert.equal(missing.status, 2);
  assert.match(missing.stderr.toString(), /prts view: error: .*missing\.prts/);
});
