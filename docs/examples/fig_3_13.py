"""Thesis Fig. 3.13 from Python, cell by cell (`# %%` cells run in VS Code, Jupyter or as a
script): the field set, the open-loop run under load, its plot, and a small stick-slip map on a
Dask LocalCluster (python -m drill_experiments.study map does the same for whole maps).

    python docs/examples/fig_3_13.py [OUT_DIR]     # default bags/examples
"""

# %% The field string (thesis Table 3.1) and Fig. 3.13's run: open loop, 6 rad/s, mu 0.4, WOB at 2 s
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

import drill_core  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]
FIELD = ROOT / "params" / "field.yaml"
out = Path(sys.argv[1]) if len(sys.argv) > 1 else ROOT / "bags" / "examples"
out.mkdir(parents=True, exist_ok=True)

run = drill_core.simulate(FIELD, controller="open_loop", setpoint=6.0, mu=0.4, load_at=2.0, duration=100.0)
m = run.metrics
print(f"Fig. 3.13: {len(run)} samples; severity {m['severity']:.3f}, stick {100 * m['stick_fraction']:.1f} %, "
      f"dominant {m['dominant_frequency']:.3f} Hz over {m['window_from']}..{m['window_to']} s")

# %% Plot both speeds and the string torque, as drill_experiments.batch.plot_run does for the CSV
t = run["t"]
fig, (ax1, ax2) = plt.subplots(2, 1, sharex=True, figsize=(9, 6))
ax1.plot(t, run["omega_top"], label="top drive")
ax1.plot(t, run["omega_bit"], label="bit")
ax1.axhline(6.0, color="grey", linestyle=":", label="setpoint")
ax1.set_ylabel("speed [rad/s]")
ax1.legend(loc="upper right")
ax2.plot(t, run["string_torque"] / 1e3, color="tab:red")
ax2.set_ylabel("string torque [kN m]")
ax2.set_xlabel("t [s]")
fig.suptitle("Open loop, μ = 0.4, load at 2 s (cf. thesis Fig. 3.13)")
fig.savefig(out / "fig_3_13.png", dpi=100)
print(f"plot: {out / 'fig_3_13.png'}")

# %% The spectrum of the bit speed over the summary's window (the core's, Hann, mean removed)
window = t >= m["window_from"]
freqs, amps = drill_core.spectrum(run["omega_bit"][window], 1.0 / (t[1] - t[0]))
print(f"spectrum peak {freqs[1 + amps[1:].argmax()]:.3f} Hz")

# %% A small map of stiff_pi on a Dask LocalCluster: setpoint x mu, each cell drill_sim map's row
# Two in-process workers of one thread each: the bindings release the GIL while Rust simulates,
# so the threads run in parallel (and a script needs no __main__ guard, as worker processes would).
from dask.distributed import Client, LocalCluster  # noqa: E402

cells = [(sp, mu) for mu in (0.2, 0.4) for sp in (4.0, 8.0, 12.0)]
with LocalCluster(n_workers=2, threads_per_worker=1, processes=False, dashboard_address=None) as cluster, \
        Client(cluster) as client:
    futures = [client.submit(drill_core.map_cell, str(FIELD), controller="stiff_pi", setpoint=sp, mu=mu,
                             retries=1, pure=False) for sp, mu in cells]
    rows = client.gather(futures)
with open(out / "map_field_stiff_pi.csv", "w") as f:
    f.write(",".join(drill_core.MAP_COLUMNS) + "\n")
    f.writelines(r["row"] + "\n" for r in rows)
for r in rows:
    print(f"setpoint {r['setpoint']:5.1f} rad/s, mu {r['mu']}: severity {r['severity']:.3f}"
          f"{' stick-slip' if r['stick_slip'] else ''}")
