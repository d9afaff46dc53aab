// The gain schedule as the page shows it: one row per breakpoint, cells as the user's text.
export const COLUMNS = ["breakpoints", "kp", "ki", "kd"];

/** The node's schedule as rows of strings (the numbers as JavaScript prints them). */
export function toRows(schedule) {
  if (!schedule || !Array.isArray(schedule.breakpoints)) return [];
  return schedule.breakpoints.map((_, i) =>
    Object.fromEntries(COLUMNS.map((c) => [c, cell(schedule[c] ? schedule[c][i] : undefined)])));
}

const cell = (v) => (v === undefined || v === null ? "" : String(v));

/** The command body for rows of raw text: `{"op":"schedule", breakpoints: [...], ...}`. */
export function toCommand(rows) {
  const body = { op: "schedule" };
  for (const c of COLUMNS) body[c] = rows.map((r) => r[c]);
  return body;
}

/** Whether two schedules hold the same numbers (the node's status repeats itself at 1 Hz). */
export function sameSchedule(a, b) {
  return JSON.stringify(toRows(a)) === JSON.stringify(toRows(b)) && (a && a.variable) === (b && b.variable);
}
