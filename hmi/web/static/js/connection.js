// Talking to the server: the token, JSON requests and the live stream.

const TOKEN_KEY = "plcHmiToken";

export function getToken() {
  return sessionStorage.getItem(TOKEN_KEY) || "";
}

export function setToken(token) {
  if (token) sessionStorage.setItem(TOKEN_KEY, token);
  else sessionStorage.removeItem(TOKEN_KEY);
}

// A token given as #token=... is stored once and removed from the address bar.
export function takeTokenFromFragment() {
  const m = /(?:^#|&)token=([^&]*)/.exec(location.hash);
  if (!m) return;
  setToken(decodeURIComponent(m[1]));
  history.replaceState(null, "", location.pathname + location.search);
}

export async function getJson(path) {
  const r = await fetch(path, { cache: "no-store" });
  if (!r.ok) throw new Error(`${path}: HTTP ${r.status}`);
  return r.json();
}

// POST a JSON body with the bearer token; resolves to {ok, status, body} and never throws.
export async function postJson(path, body) {
  const headers = { "Content-Type": "application/json" };
  const token = getToken();
  if (token) headers.Authorization = `Bearer ${token}`;
  try {
    const r = await fetch(path, { method: "POST", headers, body: JSON.stringify(body) });
    let data = null;
    try { data = await r.json(); } catch { data = { error: r.statusText }; }
    return { ok: r.ok, status: r.status, body: data };
  } catch (err) {
    return { ok: false, status: 0, body: { error: `server unreachable (${err.message})` } };
  }
}

// Keep a WebSocket to /api/stream open, reconnecting with a growing delay (max 5 s).
// Returns {send(obj)}: sends a JSON message now if connected (onConnection(true) is the
// moment to send what a new connection must know).
export function openStream(onMessage, onConnection) {
  let delayMs = 500;
  let current = null;
  const connect = () => {
    const scheme = location.protocol === "https:" ? "wss:" : "ws:";
    const ws = new WebSocket(`${scheme}//${location.host}/api/stream`);
    current = ws;
    ws.onopen = () => { delayMs = 500; onConnection(true); };
    ws.onmessage = (ev) => {
      let msg;
      try { msg = JSON.parse(ev.data); } catch { return; }
      onMessage(msg);
    };
    ws.onclose = () => {
      current = null;
      onConnection(false);
      setTimeout(connect, delayMs);
      delayMs = Math.min(5000, delayMs * 2);
    };
  };
  connect();
  return {
    send(obj) {
      if (current && current.readyState === WebSocket.OPEN) current.send(JSON.stringify(obj));
    },
  };
}
