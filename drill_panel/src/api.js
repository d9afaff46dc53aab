// drill_bridge's API, same origin: GET /api/config, POST /api/command, WebSocket /api/live.
const TOKEN_KEY = "drill_panel.token";

export const token = {
  get: () => sessionStorage.getItem(TOKEN_KEY) || "",
  set: (v) => (v ? sessionStorage.setItem(TOKEN_KEY, v) : sessionStorage.removeItem(TOKEN_KEY)),
};

export async function fetchConfig() {
  const r = await fetch("/api/config", { cache: "no-store" });
  if (!r.ok) throw new Error(`GET /api/config: HTTP ${r.status}`);
  return r.json();
}

/** POSTs one command; always resolves to {success, message} (a failure says what failed). */
export async function command(body, tokenRequired) {
  const headers = { "Content-Type": "application/json" };
  if (tokenRequired) headers["X-Drill-Token"] = token.get();
  let r;
  try {
    r = await fetch("/api/command", { method: "POST", headers, body: JSON.stringify(body), cache: "no-store" });
  } catch (e) {
    return { success: false, message: `no answer from the bridge (${e.message})` };
  }
  let reply = null;
  try {
    reply = await r.json();
  } catch {
    /* not JSON: said below */
  }
  if (reply && typeof reply.success === "boolean") {
    return { success: reply.success && r.ok, message: String(reply.message ?? ""), status: r.status };
  }
  return { success: false, message: `HTTP ${r.status} ${r.statusText} from the bridge`, status: r.status };
}

/** The live socket, reconnected after a close with a back-off of 0.5 s doubling to 5 s. The
 *  bridge sends a samples frame every ~40 ms, empty or not, so an open socket silent for
 *  STALE_MS is closed and reconnected too (a hung bridge or a half-open connection). */
const STALE_MS = 3000;

export class Live {
  constructor({ onMessage, onState, tokenRequired }) {
    this.onMessage = onMessage;
    this.onState = onState;
    this.tokenRequired = tokenRequired;
    this.delay = 500;
    this.ws = null;
    this.timer = null;
    this.lastFrame = 0;
    setInterval(() => {
      if (this.ws && this.ws.readyState === WebSocket.OPEN && performance.now() - this.lastFrame > STALE_MS) {
        this.drop();
      }
    }, 1000);
  }

  /** Closes the socket as if the bridge had: shown as disconnected, reconnected after the back-off. */
  drop() {
    const ws = this.ws;
    if (!ws) return;
    this.ws = null;
    ws.close();
    this.onState("disconnected");
    this.retry();
  }

  url() {
    const proto = location.protocol === "https:" ? "wss:" : "ws:";
    const q = this.tokenRequired && token.get() ? `?token=${encodeURIComponent(token.get())}` : "";
    return `${proto}//${location.host}/api/live${q}`;
  }

  connect() {
    clearTimeout(this.timer);
    this.onState("connecting");
    let ws;
    try {
      ws = new WebSocket(this.url());
    } catch {
      this.retry();
      return;
    }
    this.ws = ws;
    ws.onopen = () => {
      this.delay = 500;
      this.lastFrame = performance.now();
      this.onState("connected");
    };
    ws.onmessage = (ev) => {
      if (this.ws !== ws) return;
      this.lastFrame = performance.now();
      let msg;
      try {
        msg = JSON.parse(ev.data);
      } catch {
        return;
      }
      this.onMessage(msg);
    };
    ws.onclose = () => {
      if (this.ws !== ws) return; // replaced by reconnect()
      this.ws = null;
      this.onState("disconnected");
      this.retry();
    };
  }

  retry() {
    clearTimeout(this.timer);
    this.timer = setTimeout(() => this.connect(), this.delay);
    this.delay = Math.min(this.delay * 2, 5000);
  }

  /** A new socket now (the token changed). */
  reconnect() {
    const old = this.ws;
    this.ws = null;
    if (old) old.close();
    this.delay = 500;
    this.connect();
  }
}
