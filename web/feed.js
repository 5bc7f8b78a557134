// Live feed client shared by the signage and the dashboard (protocol: docs/feed.md).
// Connects to /api/v1/feed with a selection, reconnects with exponential backoff (1 s … 30 s,
// jittered), and calls the feed "stale" when nothing (not even a heartbeat) arrived for three
// heartbeat periods, so a display never shows old data as live.
"use strict";

class PaxFeed {
  // params: URLSearchParams-like object of the selection (train | line[&next] | all) and key.
  // handlers: onSnapshot(msg), onCar(car), onTrain(train), onTrainRemoved(id), onState(state)
  //   with state one of "connecting", "live", "stale", "lost".
  constructor(params, handlers) {
    this.params = params;
    this.h = handlers;
    this.backoff = 1000;
    this.heartbeatS = 10;
    this.lastMessage = 0;
    this.state = "";
    this.ws = null;
    this.timer = setInterval(() => this.check(), 500);
    this.connect();
  }

  url() {
    const proto = location.protocol === "https:" ? "wss:" : "ws:";
    const q = new URLSearchParams(this.params);
    return `${proto}//${location.host}/api/v1/feed?${q.toString()}`;
  }

  setState(s) {
    if (s === this.state) return;
    this.state = s;
    if (this.h.onState) this.h.onState(s);
  }

  connect() {
    this.setState(this.lastMessage ? "lost" : "connecting");
    let ws;
    try {
      ws = new WebSocket(this.url());
    } catch (e) {
      return this.retry();
    }
    this.ws = ws;
    ws.onmessage = (ev) => {
      let m;
      try {
        m = JSON.parse(ev.data);
      } catch (e) {
        return;
      }
      this.lastMessage = Date.now();
      this.backoff = 1000;
      if (m.type === "snapshot") {
        if (m.heartbeat_s) this.heartbeatS = m.heartbeat_s;
        if (this.h.onSnapshot) this.h.onSnapshot(m);
      } else if (m.type === "car" && this.h.onCar) this.h.onCar(m.car);
      else if (m.type === "train" && this.h.onTrain) this.h.onTrain(m.train);
      else if (m.type === "train_removed" && this.h.onTrainRemoved) this.h.onTrainRemoved(m.train_id);
      if (this.snapshotSeen || m.type === "snapshot") {
        this.snapshotSeen = true;
        this.setState("live");
      }
    };
    ws.onclose = (ev) => {
      if (this.ws !== ws) return;
      this.ws = null;
      this.snapshotSeen = false;
      if (this.h.onClose) this.h.onClose(ev.code, ev.reason);
      this.retry();
    };
    ws.onerror = () => {};  // onclose follows and reconnects
  }

  retry() {
    this.setState("lost");
    const wait = this.backoff * (0.75 + Math.random() * 0.5);
    this.backoff = Math.min(30000, this.backoff * 2);
    setTimeout(() => this.connect(), wait);
  }

  check() {
    if (this.state === "live" && Date.now() - this.lastMessage > 3 * this.heartbeatS * 1000) {
      this.setState("stale");
      // A connection that stays silent this long is dead even if the socket has not noticed.
      if (this.ws && Date.now() - this.lastMessage > 6 * this.heartbeatS * 1000) this.ws.close();
    }
  }

  // Seconds since the last message (heartbeats included); Infinity before the first.
  silenceS() {
    return this.lastMessage ? (Date.now() - this.lastMessage) / 1000 : Infinity;
  }
}
