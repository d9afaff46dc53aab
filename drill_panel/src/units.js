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
