// Test support: a real paxsense-server on a free loopback port (self-signed TLS, temporary
// database) with a simulated fleet of real paxsense-agents, and a small HTTPS client for it.
// Everything started here is stopped by stop(); traffic stays on 127.0.0.1.
import { spawn } from "node:child_process";
import fs from "node:fs";
import https from "node:https";
import net from "node:net";
import os from "node:os";
import path from "node:path";

export async function freePort() {
  return new Promise((resolve, reject) => {
    const s = net.createServer();
    s.listen(0, "127.0.0.1", () => {
      const p = s.address().port;
      s.close(() => resolve(p));
    });
    s.on("error", reject);
  });
}

const sleep = (ms) => new Promise((r) => setTimeout(r, ms));

export class Fleet {
  constructor(buildDir, tag) {
    this.build = buildDir;
    this.dir = fs.mkdtempSync(path.join(os.tmpdir(), `paxsense-${tag}-`));
    this.procs = [];
  }

  async startServer(flags = []) {
    this.port = await freePort();
    this.url = `https://127.0.0.1:${this.port}`;
    const log = fs.openSync(path.join(this.dir, "server.log"), "a");
    this.server = spawn(path.join(this.build, "server/paxsense-server"), [
      "--listen", `127.0.0.1:${this.port}`, "--db", path.join(this.dir, "db.sqlite"), "--self-signed", path.join(this.dir, "tls"),
      "--admin-key-file", path.join(this.dir, "admin.key"), "--web-root", path.join(this.build, "web"), ...flags,
    ], { stdio: ["ignore", log, log] });
    this.procs.push(this.server);
    for (let i = 0; i < 200; ++i) {
      if (fs.existsSync(path.join(this.dir, "admin.key")) && fs.existsSync(path.join(this.dir, "tls/cert.pem"))) {
        try {
          this.ca = fs.readFileSync(path.join(this.dir, "tls/cert.pem"));
          if ((await this.request("GET", "/healthz")).status === 200) break;
        } catch (e) { /* not up yet */ }
      }
      if (this.server.exitCode !== null) throw new Error("server exited: " + fs.readFileSync(path.join(this.dir, "server.log"), "utf8"));
      await sleep(100);
    }
    this.adminKey = fs.readFileSync(path.join(this.dir, "admin.key"), "utf8").trim();
  }

  request(method, p, body, key, extraHeaders = {}) {
    return new Promise((resolve, reject) => {
      // A Buffer goes as it is (with its Content-Type in extraHeaders); anything else as JSON.
      const raw = Buffer.isBuffer(body);
      const data = body === undefined ? undefined : raw ? body : JSON.stringify(body);
      const headers = { ...extraHeaders };
      if (data && !raw) headers["Content-Type"] = "application/json";
      if (key) headers["Authorization"] = "Bearer " + key;
      const req = https.request(this.url + p, { method, ca: this.ca, headers, timeout: 10000 }, (res) => {
        let buf = "";
        res.on("data", (c) => (buf += c));
        res.on("end", () => {
          let json = null;
          try { json = JSON.parse(buf); } catch (e) { /* not JSON */ }
          resolve({ status: res.statusCode, body: buf, json });
        });
      });
      req.on("timeout", () => req.destroy(new Error("request timed out")));
      req.on("error", reject);
      if (data) req.write(data);
      req.end();
    });
  }

  async admin(method, p, body) {
    const r = await this.request(method, p, body, this.adminKey);
    if (r.status >= 300) throw new Error(`${method} ${p}: ${r.status} ${r.body}`);
    return r.json;
  }

  // Registers cars, one agent each (simulated rides, time_scale× faster than real time).
  async addCars(ids, { timeScale = 20, seed = 1 } = {}) {
    for (const [i, id] of ids.entries()) {
      await this.admin("POST", "/api/v1/cars", { car_id: id, label: id.replace(/^car-/, ""), car_class: "metro-zhou2009" });
      const dev = await this.admin("POST", `/api/v1/cars/${id}/devices`);
      const d = path.join(this.dir, "agents", id);
      fs.mkdirSync(d, { recursive: true });
      fs.writeFileSync(path.join(d, "token"), dev.token + "\n", { mode: 0o600 });
      fs.writeFileSync(path.join(d, "agent.json"), JSON.stringify({
        server_url: this.url, token_file: path.join(d, "token"), ca_file: path.join(this.dir, "tls/cert.pem"), car_id: id,
        device_id: dev.device_id, spool_dir: path.join(d, "spool"), interim_s: 20,
        source: { type: "simulator", seed: seed + i, realtime: true, time_scale: timeScale },
      }));
    }
  }

  startAgents(ids) {
    for (const id of ids) {
      const d = path.join(this.dir, "agents", id);
      const log = fs.openSync(path.join(d, "agent.log"), "a");
      this.procs.push(spawn(path.join(this.build, "agent/paxsense-agent"), ["--config", path.join(d, "agent.json")], { stdio: ["ignore", log, log] }));
    }
  }

  log() { return fs.readFileSync(path.join(this.dir, "server.log"), "utf8"); }

  async stop() {
    for (const p of this.procs.reverse()) {
      if (p.exitCode !== null || p.signalCode !== null) continue;
      try { p.kill("SIGCONT"); p.kill("SIGTERM"); } catch (e) { /* gone */ }
      const t0 = Date.now();
      while (p.exitCode === null && p.signalCode === null && Date.now() - t0 < 10000) await sleep(50);
      if (p.exitCode === null && p.signalCode === null) p.kill("SIGKILL");
    }
    fs.rmSync(this.dir, { recursive: true, force: true });
  }
}

export async function until(what, fn, timeoutMs) {
  const t0 = Date.now();
  let last;
  while (Date.now() - t0 < timeoutMs) {
    try {
      last = await fn();
      if (last) return last;
    } catch (e) { last = e; }
    await sleep(200);
  }
  throw new Error(`timed out after ${timeoutMs} ms waiting for ${what} (last: ${last})`);
}
