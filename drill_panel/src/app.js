// The operator station: wires the page's controls to drill_bridge's API and the live socket to
// the readouts and charts.
import { command, fetchConfig, Live, token } from "./api.js";
import { History } from "./history.js";
import { COLORS, spectrumChart, timeChart } from "./plots.js";
import { COLUMNS, sameSchedule, toCommand, toRows } from "./schedule.js";
import { fmt, parseNumber, radsToRpm, setpointToSend } from "./units.js";

const $ = (id) => document.querySelector(`[data-testid="${id}"]`);
const byId = (id) => document.getElementById(id);

// The thesis's rig names for the modes it had; the others under their own names.
const MODE_LABELS = {
  open_loop: "Manual (open loop)",
  pid_motor: "PID on motor speed",
  pid_pwm: "Rig PID (thesis, PWM)",
  gain_scheduled: "Auto (gain schedule)",
};
const MODE_ORDER = ["open_loop", "pid_motor", "pid_pwm", "gain_scheduled"];

const state = {
  config: null,
  status: null, // the node's last status frame
  scheduleDirty: false,
  scheduleRefresh: false,
  modePending: false,
  messageSeq: 0,
};

// ---------------------------------------------------------------- messages
function showMessage(ok, what, text) {
  const el = $("message");
  state.messageSeq += 1;
  el.dataset.seq = String(state.messageSeq);
  el.dataset.outcome = ok ? "success" : "refused";
  el.replaceChildren();
  const head = document.createElement("strong");
  head.textContent = ok ? `✔ ${what}: done` : `✖ ${what}: refused`;
  const body = document.createElement("span");
  // The header says "refused" already; the node's reason follows as it wrote it.
  const reason = ok ? text : String(text || "").replace(/^refused\s*[:—-]?\s*/i, "");
  body.textContent = reason ? `— ${reason}` : "";
  const when = document.createElement("time");
  when.textContent = new Date().toLocaleTimeString();
  el.append(head, body, when);
}

async function send(what, body, { input } = {}) {
  const reply = await command(body, !!(state.config && state.config.token_required));
  showMessage(reply.success, what, reply.message);
  if (input) input.classList.toggle("invalid", !reply.success);
  return reply;
}

// ---------------------------------------------------------------- controls
function setupModes(modes) {
  const sel = $("mode-select");
  const ordered = [...MODE_ORDER.filter((m) => modes.includes(m)), ...modes.filter((m) => !MODE_ORDER.includes(m))];
  sel.replaceChildren(...ordered.map((m) => new Option(MODE_LABELS[m] ? `${MODE_LABELS[m]} — ${m}` : m, m)));
  sel.selectedIndex = -1;
  sel.addEventListener("change", async () => {
    state.modePending = true;
    const reply = await send("mode", { op: "mode", value: sel.value });
    state.modePending = false;
    if (!reply.success && state.status) showMode(state.status.mode);
  });
}

function showMode(mode) {
  const sel = $("mode-select");
  if (mode && ![...sel.options].some((o) => o.value === mode)) sel.add(new Option(mode, mode));
  if (!state.modePending) sel.value = mode; // the node's mode, also after a refused change
  byId("mode-now").textContent = MODE_LABELS[mode] || mode || "—";
}

const unit = () => document.querySelector('input[name="sp-unit"]:checked').value;

function setupSetpoint() {
  const input = $("setpoint-input");
  const apply = async () => {
    await send("setpoint", { op: "setpoint", value: setpointToSend(input.value, unit()) }, { input });
  };
  $("setpoint-apply").addEventListener("click", apply);
  input.addEventListener("keydown", (e) => e.key === "Enter" && apply());
  input.addEventListener("input", () => input.classList.toggle("invalid", input.value.trim() !== "" && parseNumber(input.value) === null));
  // The unit says what the typed number means; the text itself is left as typed.
  for (const r of document.querySelectorAll('input[name="sp-unit"]')) {
    r.addEventListener("change", () => {
      input.placeholder = r.value === "rpm" ? "e.g. 76" : "e.g. 8";
    });
  }
}

function setupWob() {
  const input = $("wob-input");
  const apply = () => send("WOB", { op: "wob", value: input.value }, { input });
  $("wob-apply").addEventListener("click", apply);
  input.addEventListener("keydown", (e) => e.key === "Enter" && apply());
}

function setupBrake() {
  const force = $("brake-force-input");
  const ramp = $("brake-ramp-time-input");
  for (const mode of ["sudden", "ramp", "release"]) {
    $(`brake-${mode}`).addEventListener("click", () =>
      send(`brake ${mode}`, { op: "brake", mode, force: force.value, ramp_time: ramp.value }));
  }
  $("reset-trip").addEventListener("click", () => send("reset trip", { op: "reset_trip" }));
}

// ---------------------------------------------------------------- the gain schedule table
function renderSchedule(schedule) {
  const body = $("schedule-table").tBodies[0];
  body.replaceChildren();
  toRows(schedule).forEach((row, i) => addScheduleRow(row, i));
  byId("schedule-var").textContent = schedule && schedule.variable ? `on ${schedule.variable}` : "";
  setScheduleSource("node");
}

function addScheduleRow(row, i) {
  const tr = document.createElement("tr");
  const th = document.createElement("th");
  th.textContent = String(i + 1);
  tr.append(th);
  for (const c of COLUMNS) {
    const td = document.createElement("td");
    const input = document.createElement("input");
    input.type = "text";
    input.inputMode = "decimal";
    input.autocomplete = "off";
    input.spellcheck = false;
    input.value = row[c];
    input.dataset.col = c;
    input.dataset.row = String(i);
    input.name = `${c}-${i}`;
    input.setAttribute("aria-label", `${c} ${i + 1}`);
    input.addEventListener("input", () => {
      input.classList.toggle("invalid", parseNumber(input.value) === null);
      setScheduleSource("edited");
    });
    td.append(input);
    tr.append(td);
  }
  $("schedule-table").tBodies[0].append(tr);
}

function readScheduleRows() {
  return [...$("schedule-table").tBodies[0].rows].map((tr) =>
    Object.fromEntries([...tr.querySelectorAll("input")].map((i) => [i.dataset.col, i.value])));
}

// Where the table's cells come from: "node" (its last status), "edited" (typed, not applied),
// "sent" (accepted, until the node's status shows the new schedule).
const SOURCE_TEXT = { node: "as the node has it", edited: "edited — not applied yet", sent: "accepted — waiting for the node's status" };
function setScheduleSource(source) {
  state.scheduleDirty = source === "edited";
  state.scheduleRefresh = source === "sent";
  const table = $("schedule-table");
  table.dataset.source = source;
  table.dataset.dirty = String(source === "edited");
  byId("schedule-state").textContent = SOURCE_TEXT[source];
}

function setupSchedule() {
  $("schedule-apply").addEventListener("click", async () => {
    const reply = await send("gain schedule", toCommand(readScheduleRows()));
    // Refused: the node kept its schedule, so the table shows it again. Accepted: the next
    // status carries the node's new values.
    if (!reply.success) renderSchedule(state.status && state.status.schedule);
    else setScheduleSource("sent"); // the node's next status fills the table
  });
  byId("schedule-revert").addEventListener("click", () => renderSchedule(state.status && state.status.schedule));
  byId("schedule-add").addEventListener("click", () => {
    const rows = readScheduleRows();
    addScheduleRow(rows.length ? { ...rows[rows.length - 1] } : { breakpoints: "", kp: "", ki: "", kd: "" }, rows.length);
    setScheduleSource("edited");
  });
  byId("schedule-del").addEventListener("click", () => {
    const body = $("schedule-table").tBodies[0];
    if (body.rows.length) body.deleteRow(-1);
    setScheduleSource("edited");
  });
}

// ---------------------------------------------------------------- recording
function setupRecording() {
  $("record-toggle").addEventListener("click", () => {
    const active = !!(state.status && state.status.recording && state.status.recording.active);
    send(active ? "stop recording" : "start recording", { op: "record", action: active ? "stop" : "start" });
  });
}

function showRecording(rec) {
  const btn = $("record-toggle");
  const active = !!(rec && rec.active);
  btn.dataset.active = String(active);
  btn.querySelector(".label").textContent = active ? "Stop recording" : "Start recording";
  const el = $("record-status");
  el.dataset.active = String(active);
  const count = rec && Number.isFinite(rec.messages) ? `${rec.messages} messages` : "";
  if (active) el.textContent = `recording ${rec.path || "(no path)"} · ${count}`;
  else el.textContent = rec && rec.path ? `not recording · last ${rec.path} · ${count}` : "not recording";
}

// ---------------------------------------------------------------- token
function setupToken(required) {
  byId("token-group").hidden = !required;
  if (!required) return;
  const input = $("token-input");
  input.value = token.get();
  const use = () => {
    token.set(input.value.trim());
    live.reconnect();
  };
  input.addEventListener("change", use);
  byId("token-group").addEventListener("submit", (e) => {
    e.preventDefault();
    use();
  });
  if (!token.get()) showMessage(false, "access", "the bridge asks for the operator token: type it in Access");
}

// ---------------------------------------------------------------- live data
const SAMPLE_FIELDS = ["omega_top", "omega_bit", "setpoint", "tob", "torque", "wob"];
let history;
let charts = [];
let spectrum;
let dirty = false;
let live;

function showStatus(s) {
  const prev = state.status;
  state.status = s;
  showMode(s.mode);
  const sp = Number(s.setpoint);
  byId("setpoint-now").textContent = Number.isFinite(sp) ? `node: ${fmt(sp, 2)} rad/s = ${fmt(radsToRpm(sp), 1)} rpm` : "node: —";
  byId("wob-now").textContent = Number.isFinite(Number(s.wob_command)) ? `node: ${fmt(Number(s.wob_command), 0)} N` : "node: —";
  const changed = !prev || !sameSchedule(prev.schedule, s.schedule) || state.scheduleRefresh;
  if (!state.scheduleDirty && (changed || !$("schedule-table").tBodies[0].rows.length)) {
    renderSchedule(s.schedule);
  }
  showRecording(s.recording);
}

function showSafety(s) {
  const el = $("safety-state");
  const st = ["normal", "watchdog", "tripped"].includes(s.state) ? s.state : "unknown";
  el.dataset.state = st;
  el.textContent = s.reason ? `${s.state}: ${s.reason}` : String(s.state);
  el.title = s.reason || "";
  $("reset-trip").classList.toggle("attention", st === "tripped");
}

function onMessage(msg) {
  switch (msg.type) {
    case "samples":
      stats.sampleFrames += 1;
      stats.samples += history.push(msg);
      if (stats.samples) dirty = true;
      break;
    case "spectrum":
      stats.spectra += 1;
      spectrum.update(msg);
      $("spectrum-peak").textContent = Number.isFinite(msg.peak_frequency) ? `peak ${msg.peak_frequency.toFixed(2)} Hz` : "peak — Hz";
      byId("severity").textContent = fmt(msg.severity, 2);
      break;
    case "safety":
      showSafety(msg);
      break;
    case "status":
      showStatus(msg);
      break;
    default:
      break;
  }
}

function onConnection(st) {
  const el = $("connection");
  el.dataset.state = st;
  // The text is "connected" or "disconnected"; data-state also tells "connecting" apart.
  el.textContent = st === "connected" ? "connected" : "disconnected";
  el.title = st === "connecting" ? "connecting to /api/live…" : st;
}

function showReadouts() {
  const last = history.last;
  if (!last) return;
  $("omega-top").textContent = fmt(last.omega_top, 3);
  $("omega-bit").textContent = fmt(last.omega_bit, 3);
  byId("omega-top-rpm").textContent = `${fmt(radsToRpm(last.omega_top), 1)} rpm`;
  byId("omega-bit-rpm").textContent = `${fmt(radsToRpm(last.omega_bit), 1)} rpm`;
  byId("sim-time").textContent = `t = ${fmt(last.t, 1)} s`;
}

// Redraw at the display's frame rate, at most every 30 ms, only when new samples came.
let lastDraw = 0;
// Counters for a look from the browser's console or a test: window.drillPanel.stats.
const stats = { redraws: 0, sampleFrames: 0, samples: 0, spectra: 0 };
window.drillPanel = { stats };
function frame(now) {
  if (dirty && now - lastDraw >= 30) {
    dirty = false;
    lastDraw = now;
    showReadouts();
    for (const c of charts) c.redraw();
    stats.redraws += 1;
  }
  requestAnimationFrame(frame);
}

async function main() {
  let config;
  for (;;) {
    try {
      config = await fetchConfig();
      break;
    } catch (e) {
      onConnection("disconnected");
      showMessage(false, "configuration", `${e.message}; retrying`);
      await new Promise((r) => setTimeout(r, 2000));
    }
  }
  state.config = config;
  const windowS = Number(config.history_s) > 0 ? Number(config.history_s) : 60;
  const limits = config.limits || {};
  if (Number.isFinite(limits.max_top_drive_speed)) byId("setpoint-hint").textContent = `≤ ${limits.max_top_drive_speed} rad/s`;
  if (Number.isFinite(limits.max_weight_on_bit)) byId("wob-hint").textContent = `≤ ${limits.max_weight_on_bit} N`;
  if (Number.isFinite(limits.brake_max_force)) byId("brake-hint").textContent = `≤ ${limits.brake_max_force} N`;
  byId("nodes").textContent = [config.controller_node, config.plant_node].filter(Boolean).join(" · ");

  setupModes(Array.isArray(config.modes) ? config.modes : []);
  setupSetpoint();
  setupWob();
  setupBrake();
  setupSchedule();
  setupRecording();

  history = new History(SAMPLE_FIELDS, { windowS });
  const plot = (id) => byId(id).querySelector(".plot");
  charts = [
    timeChart(plot("chart-speed"), history, [
      { field: "omega_top", label: "top drive", stroke: COLORS.top },
      { field: "omega_bit", label: "bit", stroke: COLORS.bit },
      { field: "setpoint", label: "setpoint", stroke: COLORS.setpoint, dash: [6, 4], width: 1 },
    ], { windowS, zero: true }),
    timeChart(plot("chart-torque"), history, [
      { field: "tob", label: "torque on bit", stroke: COLORS.tob },
      { field: "torque", label: "string torque", stroke: COLORS.torque },
    ], { windowS }),
    timeChart(plot("chart-wob"), history, [{ field: "wob", label: "WOB", stroke: COLORS.wob }], { windowS, zero: true }),
  ];
  spectrum = spectrumChart(plot("chart-spectrum"));
  byId("spectrum-span").addEventListener("change", (e) => spectrum.setSpan(Number(e.target.value)));

  live = new Live({ onMessage, onState: onConnection, tokenRequired: !!config.token_required });
  setupToken(!!config.token_required);
  live.connect();
  requestAnimationFrame(frame);
}

main();
