// The operator's page: it draws the console's frames and sends its inputs; the server decides.
"use strict";

const TWO_PI = 2 * Math.PI;
const COLOURS = {obstacle: "#3b3b3b", start: "#1a9641", target: "#d7191c", arm: "#2b83ba",
                 trace: "#2b83ba", reach: "#9e9e9e", stroke: "#7b3294", planner: "#9467bd"};
const KEYS = {ArrowRight: "right", ArrowLeft: "left", ArrowUp: "up", ArrowDown: "down",
              " ": "space", Enter: "enter", Escape: "escape", Home: "home", End: "end",
              Backspace: "backspace"};
const state = {trace: [], joints: null, obstacles: [], targets: [], overlays: [], panes: [],
               shown: [0, 1], image: null, reach: 1, started: false, closed: false};
const token = new URLSearchParams(window.location.search).get("token") || "";
const socket = new WebSocket(
  (location.protocol === "https:" ? "wss://" : "ws://") + location.host + "/ws?token=" +
  encodeURIComponent(token));

function send(message) {
  if (socket.readyState === WebSocket.OPEN && !state.closed) socket.send(JSON.stringify(message));
}

// -- coordinates ---------------------------------------------------------------------------
function worldToCanvas(canvas, p) {
  const s = canvas.width / (2.2 * state.reach);
  return [canvas.width / 2 + p[0] * s, canvas.height / 2 - p[1] * s];
}
function canvasToWorld(canvas, x, y) {
  const s = canvas.width / (2.2 * state.reach);
  return [(x - canvas.width / 2) / s, (canvas.height / 2 - y) / s];
}
function angleToCanvas(canvas, a, b) {
  const wa = ((a % TWO_PI) + TWO_PI) % TWO_PI, wb = ((b % TWO_PI) + TWO_PI) % TWO_PI;
  return [wa / TWO_PI * canvas.width, canvas.height - wb / TWO_PI * canvas.height];
}
function canvasToAngle(canvas, x, y) {
  return [x / canvas.width * TWO_PI, (canvas.height - y) / canvas.height * TWO_PI];
}
function eventPoint(canvas, event) {
  const box = canvas.getBoundingClientRect();
  const x = (event.clientX - box.left) * canvas.width / box.width;
  const y = (event.clientY - box.top) * canvas.height / box.height;
  return canvas.id === "wspace" ? canvasToWorld(canvas, x, y) : canvasToAngle(canvas, x, y);
}

// -- drawing -------------------------------------------------------------------------------
function drawWorld() {
  const canvas = document.getElementById("wspace"), g = canvas.getContext("2d");
  g.clearRect(0, 0, canvas.width, canvas.height);
  const centre = worldToCanvas(canvas, [0, 0]);
  g.strokeStyle = COLOURS.reach; g.setLineDash([2, 4]); g.beginPath();
  g.arc(centre[0], centre[1], canvas.width / 2.2, 0, TWO_PI); g.stroke(); g.setLineDash([]);
  g.fillStyle = COLOURS.obstacle; g.strokeStyle = "black";
  for (const polygons of state.obstacles) {
    for (const rings of polygons) {
      g.beginPath();
      for (const ring of rings) {
        ring.forEach((p, k) => { const c = worldToCanvas(canvas, p);
                                 k ? g.lineTo(c[0], c[1]) : g.moveTo(c[0], c[1]); });
        g.closePath();
      }
      g.fill("evenodd"); g.stroke();
    }
  }
  if (state.joints) {
    g.strokeStyle = COLOURS.arm; g.lineWidth = 4; g.beginPath();
    state.joints.forEach((p, k) => { const c = worldToCanvas(canvas, p);
                                     k ? g.lineTo(c[0], c[1]) : g.moveTo(c[0], c[1]); });
    g.stroke(); g.lineWidth = 1; g.fillStyle = "black";
    for (const p of state.joints) {
      const c = worldToCanvas(canvas, p); g.beginPath(); g.arc(c[0], c[1], 3, 0, TWO_PI); g.fill();
    }
  }
}

function drawPath(g, canvas, path, colour, width) {
  const [i, j] = state.shown;
  g.strokeStyle = colour; g.lineWidth = width; g.beginPath();
  let last = null;
  for (const q of path) {
    const c = angleToCanvas(canvas, q[i], q[j]);
    if (last === null || Math.abs(c[0] - last[0]) > canvas.width / 2 ||
        Math.abs(c[1] - last[1]) > canvas.height / 2) g.moveTo(c[0], c[1]);
    else g.lineTo(c[0], c[1]);
    last = c;
  }
  g.stroke(); g.lineWidth = 1;
}

function drawCspace() {
  const canvas = document.getElementById("cspace"), g = canvas.getContext("2d");
  g.clearRect(0, 0, canvas.width, canvas.height);
  if (state.image) { g.imageSmoothingEnabled = false;
                     g.drawImage(state.image, 0, 0, canvas.width, canvas.height); }
  for (const overlay of state.overlays) {
    drawPath(g, canvas, overlay.path, overlay.colour || COLOURS[overlay.kind] || COLOURS.stroke, 2);
  }
  if (state.trace.length) {
    drawPath(g, canvas, state.trace, COLOURS.trace, 2);
    const [i, j] = state.shown;
    const s = angleToCanvas(canvas, state.trace[0][i], state.trace[0][j]);
    g.fillStyle = COLOURS.start; g.beginPath(); g.arc(s[0], s[1], 6, 0, TWO_PI); g.fill();
    for (const t of state.targets) {
      const c = angleToCanvas(canvas, t[i], t[j]);
      g.fillStyle = COLOURS.target; g.fillRect(c[0] - 5, c[1] - 5, 10, 10);
    }
    const q = state.trace[state.trace.length - 1], c = angleToCanvas(canvas, q[i], q[j]);
    g.fillStyle = "black"; g.beginPath(); g.arc(c[0], c[1], 5, 0, TWO_PI); g.fill();
  }
}

function showImage(png, done) {
  const image = new Image();
  image.onload = () => done(image);
  image.src = "data:image/png;base64," + png;
}

function drawOverview(overview) {
  const box = document.getElementById("overview");
  box.replaceChildren();
  overview.png.forEach((png, k) => {
    const canvas = document.createElement("canvas");
    canvas.width = 56; canvas.height = 56;
    canvas.title = "θ" + (overview.turned + 1) + " = " + overview.angles[k].toFixed(2);
    box.appendChild(canvas);
    showImage(png, (image) => { const g = canvas.getContext("2d");
                                g.imageSmoothingEnabled = false; g.drawImage(image, 0, 0, 56, 56); });
  });
}

function take(frame) {
  if (frame.type === "closed") { state.closed = true;
    document.getElementById("connection").textContent = frame.message; return; }
  if (frame.type !== "view") {  // a study's messages between and after the trials
    if (window.cspaceStudy) window.cspaceStudy(frame);
    return;
  }
  if (frame.trace_from === 0) state.trace = [];
  state.trace = state.trace.concat(frame.trace);
  state.panes = frame.panes; state.shown = frame.shown; state.overlays = frame.overlays;
  if (frame.targets) state.targets = frame.targets;
  if (frame.joints) {
    state.joints = frame.joints;
    let reach = 0;
    for (let k = 1; k < frame.joints.length; k++) {
      reach += Math.hypot(frame.joints[k][0] - frame.joints[k - 1][0],
                          frame.joints[k][1] - frame.joints[k - 1][1]);
    }
    state.reach = reach || 1;
  }
  if (frame.world) state.obstacles = frame.world.obstacles;
  document.getElementById("wspace-pane").classList.toggle("hidden", !frame.panes.includes("wspace"));
  document.getElementById("cspace-pane").classList.toggle("hidden", !frame.panes.includes("cspace"));
  document.getElementById("cspace-title").textContent =
    "C-space: θ" + (frame.shown[0] + 1) + " across, θ" + (frame.shown[1] + 1) + " up";
  document.getElementById("instruction").textContent = frame.instruction;
  document.getElementById("status").textContent = frame.status.join("  |  ");
  const controls = document.getElementById("controls");  // not in a trial, nor in a study
  if (controls) controls.classList.toggle("hidden", !frame.controls);
  if (frame.overview) drawOverview(frame.overview);
  if (frame.cspace) showImage(frame.cspace.png, (image) => { state.image = image; drawCspace(); });
  drawWorld(); drawCspace();
  // One local user: the page says when the task is shown. A study's server starts each trial
  // itself when its first frame has gone.
  if (!state.started && !document.body.dataset.study) { state.started = true;
                                                        send({type: "start"}); }
  if (frame.closed && !document.body.dataset.study) { state.closed = true;
    document.getElementById("connection").textContent = "Done: you may close this page."; }
}

socket.onmessage = (event) => take(JSON.parse(event.data));
socket.onclose = (event) => {
  if (!state.closed && !state.done) document.getElementById("connection").textContent =
    "The connection closed" + (event.reason ? ": " + event.reason : "") + ". Reload to go on.";
};

// -- inputs --------------------------------------------------------------------------------
function keyName(event) {
  if (KEYS[event.key]) return KEYS[event.key];
  return event.key.length === 1 ? event.key.toLowerCase() : null;
}
const typing = (event) => event.target.tagName === "INPUT";  // the target box has the keys
window.addEventListener("keydown", (event) => {
  const key = keyName(event);
  if (key === null || event.ctrlKey || event.metaKey || event.altKey || typing(event)) return;
  event.preventDefault();
  send({type: "key", key: key, repeat: event.repeat});
});
window.addEventListener("keyup", (event) => {
  const key = keyName(event);
  if (key !== null && !typing(event)) send({type: "keyup", key: key});
});
// The buttons under the panes are their keys' commands; the target box sends its text.
for (const button of document.querySelectorAll("#controls button[data-key]")) {
  button.addEventListener("click", () => {
    send({type: "key", key: button.dataset.key, repeat: false});
    send({type: "keyup", key: button.dataset.key});
  });
}
const targetForm = document.getElementById("target-form");
if (targetForm) targetForm.addEventListener("submit", (event) => {
  event.preventDefault();
  send({type: "target", text: document.getElementById("target").value});
});
for (const id of ["wspace", "cspace"]) {
  const canvas = document.getElementById(id);
  let down = false;
  canvas.addEventListener("contextmenu", (event) => event.preventDefault());
  canvas.addEventListener("pointerdown", (event) => {
    down = true; canvas.setPointerCapture(event.pointerId);
    send({type: "press", pane: id, point: eventPoint(canvas, event), button: event.button + 1,
          shift: event.shiftKey});
  });
  canvas.addEventListener("pointermove", (event) => {
    if (down) send({type: "drag", pane: id, point: eventPoint(canvas, event),
                    shift: event.shiftKey});
  });
  canvas.addEventListener("pointerup", () => { down = false; send({type: "release", pane: id}); });
  canvas.addEventListener("wheel", (event) => {
    event.preventDefault();
    if (id === "cspace") send({type: "scroll", pane: id, notches: event.deltaY < 0 ? 1 : -1});
  }, {passive: false});
}

// -- a gamepad (the Gamepad API) -------------------------------------------------------------
// The left stick steers (the C-point, or the tip in tip mode), the right stick's x turns
// theta3 (three links); its speed is the server's: proportional to the deflection beyond the
// dead zone, up to the top speed. Buttons in the standard layout: A undo, B tip mode, X joint
// mode, Y C-space mode (the keys u, t, j, c; a trial's locks apply as to the keys).
const BUTTON_KEYS = {0: "u", 1: "t", 2: "j", 3: "c"};
let lastStick = "0,0,0";
const lastButtons = [];
function pollGamepad() {
  const pads = navigator.getGamepads ? Array.from(navigator.getGamepads()) : [];
  const pad = pads.find((p) => p);
  if (!pad || state.closed) return;
  const axis = (k) => (pad.axes.length > k && Number.isFinite(pad.axes[k]) ?
                       Math.max(-1, Math.min(1, pad.axes[k])) : 0);
  const axes = [axis(0), -axis(1), axis(2)].map((v) => Math.round(v * 100) / 100);
  const key = axes.join(",");
  if (key !== lastStick) { lastStick = key; send({type: "stick", axes: axes}); }
  pad.buttons.forEach((button, k) => {
    const was = lastButtons[k];
    lastButtons[k] = button.pressed;
    if (button.pressed && !was && BUTTON_KEYS[k]) send({type: "key", key: BUTTON_KEYS[k]});
  });
}
setInterval(pollGamepad, 50);
