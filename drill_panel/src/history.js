// The plots' history: the newest `windowS` seconds of sim time, decimated to at most one point
// every `minDt` s (a 1 kHz plant gives 60,000 samples a minute; the plots need a few thousand).
// The readouts use `last`, the newest sample undecimated.
export class History {
  constructor(fields, { windowS = 60, points = 6000 } = {}) {
    this.fields = fields;
    this.windowS = windowS;
    this.minDt = windowS / points;
    this.clear();
  }

  clear() {
    this.t = [];
    this.cols = Object.fromEntries(this.fields.map((f) => [f, []]));
    this.last = null;
  }

  /** Appends a `samples` frame: `t` and each field as arrays of equal length. */
  push(frame) {
    const t = frame.t || [];
    for (let i = 0; i < t.length; i++) {
      const ti = t[i];
      if (typeof ti !== "number" || !Number.isFinite(ti)) continue;
      const tl = this.t.length ? this.t[this.t.length - 1] : -Infinity;
      if (ti < tl - 1e-9) this.clear(); // sim time went back: the plant restarted
      const sample = { t: ti };
      for (const f of this.fields) {
        const v = frame[f] ? frame[f][i] : undefined;
        sample[f] = typeof v === "number" ? v : null;
      }
      this.last = sample;
      if (this.t.length && ti - this.t[this.t.length - 1] < this.minDt * (1 - 1e-6)) continue;
      this.t.push(ti);
      for (const f of this.fields) this.cols[f].push(sample[f]);
    }
    this.trim();
    return t.length;
  }

  trim() {
    if (!this.t.length) return;
    const from = this.t[this.t.length - 1] - this.windowS;
    let cut = 0;
    while (cut < this.t.length && this.t[cut] < from) cut++;
    if (cut > 0) {
      this.t.splice(0, cut);
      for (const f of this.fields) this.cols[f].splice(0, cut);
    }
  }

  /** uPlot's data for `fields`: [t, ...columns]. */
  data(fields) {
    return [this.t, ...fields.map((f) => this.cols[f])];
  }

  get tEnd() {
    return this.t.length ? this.t[this.t.length - 1] : 0;
  }
}
