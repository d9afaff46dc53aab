// Unit conversion for the setpoint. The page sends the user's text as typed; only a finite
// number typed in rpm is converted (1 rpm = 2 pi / 60 rad/s). Anything else goes raw, so that
// the bridge refuses it with its own reason.
export const RAD_S_PER_RPM = (2 * Math.PI) / 60;

/** A finite number written as plain decimal/exponent text, or null ("", "abc", "NaN", "1,5"). */
export function parseNumber(text) {
  const s = String(text).trim();
  if (!/^[+-]?(\d+\.?\d*|\.\d+)([eE][+-]?\d+)?$/.test(s)) return null;
  const v = Number(s);
  return Number.isFinite(v) ? v : null;
}

/** The setpoint text to send, in rad/s, for what the user typed in `unit` ("rad/s" or "rpm"). */
export function setpointToSend(text, unit) {
  if (unit !== "rpm") return String(text);
  const v = parseNumber(text);
  return v === null ? String(text) : String(v * RAD_S_PER_RPM);
}

export const radsToRpm = (w) => w / RAD_S_PER_RPM;

/** A number with `digits` decimals, or an em dash when there is none. */
export function fmt(x, digits = 2) {
  return typeof x === "number" && Number.isFinite(x) ? x.toFixed(digits) : "—";
}

/** Axis labels for ticks `splits` spaced `incr` apart: the fewest decimals that write the spacing
 *  exactly (0.025: 3); exponents, with as many digits as the spacing needs, for values below 1e-3. */
export function tickLabels(splits, incr) {
  const big = Math.max(0, ...splits.map((v) => Math.abs(v)));
  if (incr > 0 && big > 0 && big < 1e-3) {
    const digits = Math.min(4, Math.max(1, Math.ceil(Math.log10(big / incr) + 1e-9)));
    return splits.map((v) => (v === 0 ? "0" : v.toExponential(digits)));
  }
  let d = 0;
  while (d < 10 && incr > 0) {
    const x = incr * 10 ** d;
    if (Math.abs(Math.round(x) - x) <= 1e-6 * Math.max(1, x)) break;
    d++;
  }
  return splits.map((v) => v.toFixed(d));
}
