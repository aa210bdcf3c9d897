// The participant's page of `coadapt serve`: reads the pad (Gamepad API) at the agent rate, sends it with
// this page's clock, plays the server's rumble with vibrationActuator.playEffect('dual-rumble'), draws
// the scene state the server streams on a canvas at the monitor's rate, and shows the study's pages.
// The server decides everything; this page only shows and reports (messages: coadapt_study/serve/messages.py).
"use strict";

const TICK_MS = 20;            // the agent rate (50 Hz): one input message per tick
const STICK_MENU = 0.6;        // a stick deflection past this is a menu move
const REPEAT_MS = [450, 150];  // a held move repeats after 450 ms, then every 150 ms
const PAD = { cross: 0, circle: 1, triangle: 3, options: 9, up: 12, down: 13, left: 14, right: 15 };

const el = (id) => document.getElementById(id);
const pageEl = el("page"), taskEl = el("task"), noticeEl = el("notice"), statusEl = el("status");
const waitingEl = el("waiting");  // shown until the session sends its first page or scene
const canvas = el("scene"), ctx = canvas.getContext("2d");
const token = location.pathname.split("/")[2] || "";
const clock = () => performance.timeOrigin + performance.now();

let ws = null, mode = "wait", page = null, ended = false, seq = 0;
let scenes = [], padSeen = { id: "", rumble: false }, lastButtons = [], held = {};
let frames = 0, fpsT0 = performance.now();
window.__coadapt = { fps: 0, fpsWindows: 0, drawMs: [], rumbles: 0, pages: [] };

// -- the pad ----------------------------------------------------------------------------------------------
function gamepad() {
  const pads = navigator.getGamepads ? Array.from(navigator.getGamepads()) : [];
  return pads.find((p) => p && p.connected !== false) || null;
}
function canRumble(gp) {
  const va = gp && gp.vibrationActuator;
  if (!va || typeof va.playEffect !== "function") return false;
  if (Array.isArray(va.effects)) return va.effects.includes("dual-rumble");
  return va.type === undefined || va.type === "dual-rumble";
}
function pressed(gp, i) { return !!(gp && gp.buttons[i] && gp.buttons[i].pressed); }
function edges(gp) {
  const now = gp ? gp.buttons.map((b) => b.pressed) : [];
  const out = now.map((p, i) => p && !lastButtons[i]);
  lastButtons = now;
  return out;
}

// -- the socket -------------------------------------------------------------------------------------------
function send(obj) { if (ws && ws.readyState === WebSocket.OPEN) ws.send(JSON.stringify(obj)); }
function hello() {
  const gp = gamepad();
  padSeen = { id: gp ? gp.id.slice(0, 256) : "", rumble: canRumble(gp) };
  send({ type: "hello", user_agent: navigator.userAgent.slice(0, 512), pad_id: padSeen.id,
         rumble: padSeen.rumble, t_client_ms: clock() });
}
function connect() {
  const scheme = location.protocol === "https:" ? "wss" : "ws";
  ws = new WebSocket(`${scheme}://${location.host}/s/${token}/ws`);
  ws.onopen = () => { statusEl.textContent = "Connected"; hello(); };
  ws.onmessage = (ev) => receive(JSON.parse(ev.data));
  ws.onclose = (ev) => {
    if (ended) return;
    if (ev.code === 4001 || ev.code === 1008) { statusEl.textContent = `Closed (${ev.code})`; return; }
    statusEl.textContent = "Connection lost: reconnecting…";
    setTimeout(connect, 2000);
  };
}
function receive(msg) {
  if (msg.type === "page" || msg.type === "scene" || msg.type === "end") waitingEl.hidden = true;
  switch (msg.type) {
    case "ping": send({ type: "pong", id: msg.id, t_client_ms: clock() }); break;
    case "page": showPage(msg); break;
    case "scene": showScene(msg); break;
    case "rumble": rumble(msg); break;
    case "notice": notice(msg); break;
    case "end": ended = true; endPage(msg.text); break;
  }
}
function rumble(msg) {
  const gp = gamepad();
  if (!canRumble(gp)) return;
  window.__coadapt.rumbles += 1;
  gp.vibrationActuator.playEffect("dual-rumble", { startDelay: 0, duration: msg.duration_ms,
    strongMagnitude: Math.min(1, msg.strong), weakMagnitude: Math.min(1, msg.weak) }).catch(() => {});
}
function notice(msg) {
  if (msg.kind === "resume") { noticeEl.hidden = true; return; }
  noticeEl.textContent = msg.text; noticeEl.hidden = false;
}

// -- input at the agent rate -----------------------------------------------------------------------------
let keyConfirm = false, keyEnd = false;
function tick() {
  const gp = gamepad();
  if (gp && (gp.id.slice(0, 256) !== padSeen.id || canRumble(gp) !== padSeen.rumble)) hello();
  if (!gp && padSeen.id) hello();
  const e = edges(gp);
  if (mode === "task") {
    send({ type: "input", seq: seq++, t_client_ms: clock(), axis: gp ? clamp(gp.axes[3] || 0) : 0,
           confirm: !!e[PAD.cross] || keyConfirm, end_early: !!e[PAD.triangle] || keyEnd,
           pause: !!e[PAD.options], connected: !!gp });
    keyConfirm = keyEnd = false;
  } else if (mode === "page" && gp) {
    if (e[PAD.cross]) menu("confirm");
    if (e[PAD.circle]) menu("back");
    const ax = gp.axes[0] || 0, ay = gp.axes[1] || 0;
    repeatMove("up", pressed(gp, PAD.up) || ay < -STICK_MENU);
    repeatMove("down", pressed(gp, PAD.down) || ay > STICK_MENU);
    repeatMove("left", pressed(gp, PAD.left) || ax < -STICK_MENU);
    repeatMove("right", pressed(gp, PAD.right) || ax > STICK_MENU);
  }
  if (page && page.page_id === "pad_check") padStatus();
}
function clamp(v) { return Math.max(-1, Math.min(1, v)); }
function repeatMove(action, down) {
  const t = performance.now(), h = held[action];
  if (!down) { delete held[action]; return; }
  if (!h) { held[action] = { next: t + REPEAT_MS[0] }; menu(action); }
  else if (t >= h.next) { h.next = t + REPEAT_MS[1]; menu(action); }
}
function menu(action, extra) { send({ type: "menu", action, ...(extra || {}) }); }

document.addEventListener("keydown", (ev) => {
  if (mode === "task") {
    if (ev.key === "Enter") keyConfirm = true;
    if (ev.key === "e" || ev.key === "E") keyEnd = true;
    return;
  }
  if (mode !== "page" || !page) return;
  const free = page.kind === "item" && page.item_type === "free_text";
  const keys = { ArrowUp: "up", ArrowDown: "down", ArrowLeft: "left", ArrowRight: "right", Enter: "confirm",
                 Escape: "back" };
  if (free && ev.key === "Backspace") { menu("erase"); ev.preventDefault(); return; }
  if (free && ev.key.length === 1 && !ev.ctrlKey && !ev.metaKey) { menu("text", { text: ev.key }); return; }
  if (ev.key === "Backspace") { menu("back"); ev.preventDefault(); return; }
  if (keys[ev.key]) {
    if ((ev.key === "ArrowUp" || ev.key === "ArrowDown") && (page.kind === "info" || page.kind === "consent")) {
      window.scrollBy(0, ev.key === "ArrowUp" ? -120 : 120);
    }
    menu(keys[ev.key]); ev.preventDefault();
  }
});
canvas.addEventListener("click", () => { if (mode === "task") keyConfirm = true; });

// -- pages ------------------------------------------------------------------------------------------------
function node(tag, cls, text) {
  const n = document.createElement(tag);
  if (cls) n.className = cls;
  if (text !== undefined) n.textContent = text;
  return n;
}
function button(label, target, index, cls) {
  const b = node("button", cls || "", label);
  b.addEventListener("click", () => menu("click", { target, index: index || 0 }));
  return b;
}
function showPage(msg) {
  page = msg; mode = "page"; scenes = [];
  window.__coadapt.pages.push(msg.page_id);
  taskEl.hidden = true; pageEl.hidden = false; noticeEl.hidden = true;
  pageEl.replaceChildren();
  pageEl.dataset.pageId = msg.page_id;
  pageEl.append(node("h1", "", msg.title));
  if (msg.kind === "consent" || msg.kind === "info") {
    const body = node("div", "body");
    body.innerHTML = msg.body_html;  // Markdown of the protocol, rendered by the server with raw HTML escaped
    pageEl.append(body);
  }
  if (msg.kind === "consent") {
    const row = node("div", "buttons");
    msg.buttons.forEach((label, i) => row.append(button(`${i === 0 ? "◀ " : ""}${label}${i === 1 ? " ▶" : ""}`,
      i === 0 ? "agree" : "decline", 0, msg.focus === i ? "focus" : "")));
    pageEl.append(row);
  } else if (msg.kind === "info") {
    if (msg.page_id === "pad_check") pageEl.append(node("div", "padstatus"));
    const row = node("div", "buttons");
    row.append(button(`${msg.button} ✕`, "next", 0, "focus"));
    pageEl.append(row);
  } else if (msg.kind === "item") {
    pageEl.append(node("p", "instructions", msg.instructions));
    pageEl.append(node("p", "progress", `Question ${msg.number} of ${msg.total}${msg.optional ? " (optional)" : ""}`));
    pageEl.append(node("p", "question", msg.text));
    if (msg.item_type === "free_text") {
      pageEl.append(node("div", "freetext", msg.answer_text || "Type your answer…"));
    } else {
      const opts = node("div", `options ${msg.item_type}`);
      msg.options.forEach((o, i) => opts.append(button(o, "option", i, msg.selected === i ? "selected" : "")));
      pageEl.append(opts);
    }
    const row = node("div", "buttons");
    row.append(button("○ Back", "back"), button(msg.last ? "Review ✕" : "Next ✕", "next", 0, "focus"));
    pageEl.append(row);
  } else if (msg.kind === "review") {
    const table = node("table", "review");
    msg.rows.forEach((r, i) => {
      const tr = node("tr", msg.cursor === i ? "cursor" : "");
      tr.append(node("td", "", String(r.number)), node("td", "", r.text), node("td", "", r.answer));
      tr.addEventListener("click", () => menu("click", { target: "row", index: i }));
      table.append(tr);
    });
    pageEl.append(table);
    const row = node("div", "buttons");
    row.append(button(`${msg.submit} ✕`, "submit", 0, msg.cursor >= msg.rows.length ? "focus" : ""));
    pageEl.append(row);
  }
  pageEl.append(node("p", "message", msg.message || ""));
  if (msg.page_id === "pad_check") padStatus();
}
function padStatus() {
  const box = pageEl.querySelector(".padstatus");
  if (!box) return;
  const gp = gamepad();
  box.replaceChildren(node("span", gp ? "yes" : "no", gp ? `Controller found: ${gp.id}` : "No controller found yet"),
    node("br"), node("span", canRumble(gp) ? "yes" : "no",
      canRumble(gp) ? "This browser can make it vibrate." : "This browser cannot make a controller vibrate."));
}
function endPage(text) {
  mode = "end"; taskEl.hidden = true; pageEl.hidden = false; noticeEl.hidden = true;
  pageEl.replaceChildren(node("h1", "", "Thank you"), node("p", "", text));
  pageEl.dataset.pageId = "end";
  window.__coadapt.pages.push("end");
  statusEl.textContent = "Session ended";
  if (ws) ws.close(1000);
}

// -- the task screen --------------------------------------------------------------------------------------
function showScene(msg) {
  if (mode !== "task") {
    mode = "task"; page = null; pageEl.hidden = true; taskEl.hidden = false;
    frames = 0; fpsT0 = performance.now();  // the frame rate of the task screen only
  }
  msg.recv = performance.now();
  window.__coadapt.prompt = msg.state.prompt;
  scenes.push(msg);
  if (scenes.length > 2) scenes.shift();
}
function lerp(a, b, f) { return a + (b - a) * f; }
function draw() {
  requestAnimationFrame(draw);
  if (mode !== "task" || !scenes.length) return;
  const t0 = performance.now();
  const b = scenes[scenes.length - 1], a = scenes.length > 1 ? scenes[0] : b;
  const span = Math.max(1, b.recv - a.recv), f = Math.min(1, (performance.now() - b.recv) / span);
  // drawn in 1280 x 720 units onto the canvas's own resolution (index.html: 960 x 540, scaled by CSS)
  const W = 1280, H = 720, sceneW = W * 0.62;
  ctx.setTransform(canvas.width / W, 0, 0, canvas.height / H, 0, 0);
  ctx.fillStyle = "#1d2127"; ctx.fillRect(0, 0, W, H);
  // world (x right, z up, m) -> the scene panel: 0.35 m left of the base to 1.0 m right, 0 to 1.2 m up
  const s = Math.min(sceneW / 1.35, H / 1.25), X = (x) => (x + 0.35) * s, Z = (z) => H - 20 - z * s;
  const pt = (p, q) => [lerp(p[0], q[0], f), lerp(p[1], q[1], f)];
  const sf = b.surface;
  ctx.fillStyle = "#8c6b4d"; ctx.fillRect(X(sf.x0), Z(sf.z), (sf.x1 - sf.x0) * s, 14);
  if (b.tip) {
    ctx.strokeStyle = "#d9dde3"; ctx.lineWidth = 16; ctx.lineCap = "round"; ctx.lineJoin = "round";
    ctx.beginPath();
    b.links.forEach((p, i) => {
      const [x, z] = pt(a.links[i] || p, p);
      if (i) ctx.lineTo(X(x), Z(z)); else ctx.moveTo(X(x), Z(z));
    });
    const tip = pt(a.tip || b.tip, b.tip);
    ctx.lineTo(X(tip[0]), Z(tip[1])); ctx.stroke();
    ctx.fillStyle = "#405a8c"; ctx.beginPath(); ctx.arc(X(tip[0]), Z(tip[1]), 9, 0, 2 * Math.PI); ctx.fill();
  }
  if (b.marker) { ctx.fillStyle = "#e60d0d"; ctx.beginPath(); ctx.arc(X(b.marker[0]), Z(b.marker[1]), 14, 0, 2 * Math.PI); ctx.fill(); }
  panel(b.state, sceneW, W, H);
  frames += 1;
  const t = performance.now();
  const cost = window.__coadapt.drawMs;  // the last 120 frames' drawing time, ms
  cost.push(t - t0);
  if (cost.length > 120) cost.shift();
  if (t - fpsT0 >= 1000) {
    window.__coadapt.fps = frames * 1000 / (t - fpsT0); window.__coadapt.fpsWindows += 1;
    frames = 0; fpsT0 = t;
  }
}
function panel(st, x0, W, H) {
  const x = x0 + 30, w = W - x0 - 60;
  ctx.fillStyle = "#eceff3"; ctx.font = "28px DejaVu Sans, sans-serif"; ctx.fillText(st.task, x, 60);
  ctx.font = "22px DejaVu Sans, sans-serif"; ctx.fillStyle = "#9aa3ad";
  ctx.fillText(`Trial ${st.episode} of ${st.episode_limit}`, x, 100);
  ctx.fillStyle = "#f2c14e"; ctx.fillText(st.prompt, x, 140);
  bar(x, 200, w, "Your input", Math.min(1, st.human_force_n / st.force_max_n), "#4f8fe6",
      `${st.human_force_n.toFixed(0)} N`);
  if (st.dominance !== null) {
    bar(x, 300, w, "Who leads: you ◀ ▶ robot", st.dominance, "#3fb27f", "");
    ctx.fillStyle = "#eceff3"; ctx.fillRect(x + st.dominance * w - 2, 318, 4, 36);
  }
  if (st.progress !== null) bar(x, 400, w, "The robot is learning", st.progress, "#c58af0", `${Math.round(100 * st.progress)} %`);
  ctx.fillStyle = "#9aa3ad"; ctx.font = "18px DejaVu Sans, sans-serif";
  ctx.fillText(st.contact ? "Contact" : "No contact", x, H - 60);
}
function bar(x, y, w, label, frac, color, value) {
  ctx.fillStyle = "#9aa3ad"; ctx.font = "20px DejaVu Sans, sans-serif"; ctx.fillText(label, x, y);
  ctx.fillStyle = "#333a44"; ctx.fillRect(x, y + 18, w, 36);
  ctx.fillStyle = color; ctx.fillRect(x, y + 18, w * Math.max(0, Math.min(1, frac)), 36);
  ctx.fillStyle = "#eceff3"; ctx.fillText(value, x + w - 70, y);
}

setInterval(tick, TICK_MS);
requestAnimationFrame(draw);
connect();
