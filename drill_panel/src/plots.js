// The four live charts (uPlot): speeds, torques, WOB over the history window, and the bit-speed
// spectrum with its peak marked.
import uPlot from "../vendor/uPlot.esm.js";
import { tickLabels } from "./units.js";

export const COLORS = {
  top: "#ffd23f", bit: "#39e36b", setpoint: "#e6e6e6",
  tob: "#ff8c42", torque: "#4cc9f0", wob: "#f472d0",
  spectrum: "#39e36b", peak: "#ff4d4d",
};

const FONT = "12px system-ui, sans-serif";
// Tick labels with as many decimals as the tick spacing needs (uPlot's default rounds 0.0004 to 0).
const ticks = (u, splits, axisIdx, space, incr) => tickLabels(splits, incr);

const axis = (extra = {}) => ({
  stroke: "#c9d1d9",
  values: ticks,
  font: FONT,
  labelFont: FONT,
  grid: { stroke: "rgba(255,255,255,0.10)", width: 1 },
  ticks: { stroke: "rgba(255,255,255,0.25)", width: 1, size: 5 },
  ...extra,
});

const LEGEND_H = 30;

function sizeOf(el) {
  return { width: Math.max(200, el.clientWidth), height: Math.max(80, el.clientHeight - LEGEND_H) };
}

function autoResize(u, el) {
  new ResizeObserver(() => u.setSize(sizeOf(el))).observe(el);
}

// y from the data, padded, with zero kept in view when `zero` (a stuck bit sits at 0).
const yRange = (zero) => (u, min, max) => {
  if (min == null || max == null || !Number.isFinite(min) || !Number.isFinite(max)) return [0, 1];
  if (zero) {
    min = Math.min(0, min);
    max = Math.max(0, max);
  }
  if (max - min <= 1e-9 * Math.max(1, Math.abs(max))) {
    // Flat: zero in [0, 1], anything else within half its size either side.
    if (max === 0) return zero ? [0, 1] : [-1, 1];
    const half = Math.max(Math.abs(max) * 0.5, 1e-9);
    return [zero ? Math.min(0, max - half) : max - half, max + half];
  }
  const pad = Math.max((max - min) * 0.08, Math.abs(max) * 0.02, 1e-3);
  return [min - (min === 0 && zero ? 0 : pad), max + pad];
};

/** A time chart over the newest `windowS` s of `history`; `series`: [{field, label, stroke, dash}]. */
export function timeChart(el, history, series, { windowS, zero = false }) {
  const fields = series.map((s) => s.field);
  const opts = {
    ...sizeOf(el),
    scales: {
      // A strip chart: the newest windowS seconds, [0, windowS] until that much has run.
      x: { time: false, range: () => {
        const lo = Math.max(0, history.tEnd - windowS);
        return [lo, lo + windowS];
      } },
      y: { range: yRange(zero) },
    },
    series: [
      { label: "t [s]", value: (u, v) => (v == null ? "—" : v.toFixed(2)) },
      ...series.map((s) => ({
        label: s.label, stroke: s.stroke, width: s.width ?? 1.5, dash: s.dash,
        points: { show: false }, value: (u, v) => (v == null ? "—" : v.toFixed(2)),
      })),
    ],
    axes: [axis({ label: "sim time [s]", labelSize: 18, size: 34 }), axis({ size: 62 })],
    legend: { show: true, live: true },
    cursor: { drag: { x: false, y: false }, points: { show: false } },
  };
  const u = new uPlot(opts, history.data(fields), el);
  autoResize(u, el);
  return { redraw: () => u.setData(history.data(fields)), plot: u };
}

/** The spectrum chart; `update(msg)` takes a `spectrum` frame, `setSpan(Hz)` (0: everything). */
export function spectrumChart(el) {
  let span = 10;
  let fMax = 1;
  let peak = null;
  const opts = {
    ...sizeOf(el),
    scales: {
      x: { time: false, range: () => [0, span > 0 ? Math.min(span, fMax) || span : fMax] },
      y: { range: (u, min, max) => [0, (max > 0 ? max : 1) * 1.15] },
    },
    series: [
      { label: "f [Hz]", value: (u, v) => (v == null ? "—" : v.toFixed(3)) },
      { label: "|Ω_bit|", stroke: COLORS.spectrum, width: 1.5, fill: "rgba(57,227,107,0.10)",
        points: { show: false }, value: (u, v) => (v == null ? "—" : v.toPrecision(3)) },
      { label: "peak", stroke: COLORS.peak, width: 0, paths: () => null,
        points: { show: true, size: 11, width: 2, stroke: COLORS.peak, fill: COLORS.peak },
        value: (u, v) => (v == null ? "—" : v.toPrecision(3)) },
    ],
    axes: [axis({ label: "frequency [Hz]", labelSize: 18, size: 34 }), axis({ size: 62 })],
    legend: { show: true, live: true },
    cursor: { drag: { x: false, y: false } },
    hooks: {
      draw: [(u) => {
        if (!peak) return;
        const x = u.valToPos(peak.f, "x", true);
        const y = u.valToPos(peak.m, "y", true);
        if (!Number.isFinite(x) || !Number.isFinite(y)) return;
        const { ctx } = u;
        const dpr = devicePixelRatio || 1;
        ctx.save();
        ctx.font = `bold ${13 * dpr}px system-ui, sans-serif`;
        ctx.fillStyle = COLORS.peak;
        ctx.textAlign = "left"; // uPlot leaves the y axis' alignment set
        ctx.textBaseline = "alphabetic";
        const text = `peak ${peak.f.toFixed(2)} Hz`;
        const w = ctx.measureText(text).width;
        const right = u.bbox.left + u.bbox.width;
        const tx = x + 10 * dpr + w > right ? x - 10 * dpr - w : x + 10 * dpr;
        ctx.fillText(text, tx, Math.max(u.bbox.top + 14 * dpr, y - 6 * dpr));
        ctx.restore();
      }],
    },
  };
  const u = new uPlot(opts, [[0], [null], [null]], el);
  autoResize(u, el);
  return {
    plot: u,
    setSpan(s) {
      span = s;
      u.redraw(true);
    },
    update(msg) {
      const f = Array.isArray(msg.frequencies) ? msg.frequencies : [];
      const m = Array.isArray(msg.magnitudes) ? msg.magnitudes : [];
      const n = Math.min(f.length, m.length);
      fMax = n ? f[n - 1] : 1;
      const marks = new Array(n).fill(null);
      peak = null;
      if (n && Number.isFinite(msg.peak_frequency)) {
        let k = 0;
        for (let i = 1; i < n; i++) if (Math.abs(f[i] - msg.peak_frequency) < Math.abs(f[k] - msg.peak_frequency)) k = i;
        const pm = Number.isFinite(msg.peak_magnitude) ? msg.peak_magnitude : m[k];
        marks[k] = pm;
        peak = { f: msg.peak_frequency, m: pm };
      }
      u.setData([f.slice(0, n), m.slice(0, n), marks]);
    },
  };
}
