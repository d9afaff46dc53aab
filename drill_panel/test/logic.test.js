// npm test: the page's pure logic, with Node's own test runner (no browser).
import { test } from "node:test";
import assert from "node:assert/strict";
import { parseNumber, setpointToSend, radsToRpm, fmt, tickLabels, RAD_S_PER_RPM } from "../src/units.js";
import { History } from "../src/history.js";
import { toRows, toCommand, sameSchedule } from "../src/schedule.js";

test("rpm is converted to rad/s, anything not a number goes raw", () => {
  assert.equal(Number(setpointToSend("60", "rpm")), 2 * Math.PI);
  assert.equal(setpointToSend("8", "rad/s"), "8");
  for (const raw of ["", "NaN", "abc", "1,5", "Infinity", " "]) assert.equal(setpointToSend(raw, "rpm"), raw);
  assert.equal(Number(setpointToSend("-1", "rpm")), -RAD_S_PER_RPM); // the bridge refuses it
  assert.equal(setpointToSend("  7 ", "rad/s"), "  7 "); // raw text, untouched
  assert.ok(Math.abs(radsToRpm(2 * Math.PI) - 60) < 1e-12);
  assert.equal(parseNumber("1e6"), 1e6);
  assert.equal(parseNumber("1e999"), null);
  assert.equal(fmt(1.005, 2), (1.005).toFixed(2));
  assert.equal(fmt(NaN), "—");
});

test("history keeps the window, decimates, and restarts when sim time goes back", () => {
  const h = new History(["a"], { windowS: 10, points: 100 }); // at most one point per 0.1 s
  const t = Array.from({ length: 2001 }, (_, i) => i * 0.01); // 0..20 s at 100 Hz
  h.push({ t, a: t.map((x) => 2 * x) });
  assert.ok(h.t.length <= 102 && h.t.length >= 99, `${h.t.length} points`);
  assert.ok(h.t[0] >= 10 - 1e-9);
  assert.equal(h.last.t, 20);
  assert.equal(h.last.a, 40);
  assert.equal(h.cols.a.length, h.t.length);
  h.push({ t: [1, 1.5], a: [5, 6] });
  assert.deepEqual(h.t, [1, 1.5]);
  assert.deepEqual(h.data(["a"]), [[1, 1.5], [5, 6]]);
  h.push({ t: [], a: [] });
  assert.equal(h.t.length, 2);
});

test("schedule rows round-trip to the command with raw cells", () => {
  const s = { variable: "bit_speed", breakpoints: [1, 5], kp: [10, 20], ki: [0.5, 1], kd: [0, 0] };
  const rows = toRows(s);
  assert.deepEqual(rows[1], { breakpoints: "5", kp: "20", ki: "1", kd: "0" });
  rows[0].kp = "abc";
  assert.deepEqual(toCommand(rows), { op: "schedule", breakpoints: ["1", "5"], kp: ["abc", "20"], ki: ["0.5", "1"], kd: ["0", "0"] });
  assert.ok(sameSchedule(s, { ...s, kp: [10, 20] }));
  assert.ok(!sameSchedule(s, { ...s, kp: [10, 21] }));
  assert.deepEqual(toRows(null), []);
});

test("tick labels carry the decimals their spacing needs", () => {
  assert.deepEqual(tickLabels([0, 0.025, 0.05], 0.025), ["0.000", "0.025", "0.050"]);
  assert.deepEqual(tickLabels([0, 10, 20], 10), ["0", "10", "20"]);
  assert.deepEqual(tickLabels([0.1, 0.2, 0.30000000000000004], 0.1), ["0.1", "0.2", "0.3"]);
  assert.deepEqual(tickLabels([0, 0.0002], 0.0002), ["0", "2.0e-4"]);
  assert.deepEqual(tickLabels([0.0295, 0.03, 0.0305], 0.0005), ["0.0295", "0.0300", "0.0305"]);
  assert.deepEqual(tickLabels([2.5e-11, 3e-11], 5e-12), ["2.5e-11", "3.0e-11"]);
});
