"""Reads a wlr-studio .rrd back with the Rerun SDK of the same version (0.36.3) and checks it
against the run's trace.csv: entity paths, one row per control tick, first and last values,
the blueprint. Prints one line per check; exits non-zero on the first failure.

usage: python rerun_check.py RECORDING.rrd TRACE.csv
"""
import csv
import sys

from rerun.experimental import RrdReader


def main(rrd, trace):
    rows = list(csv.DictReader(open(trace)))
    reader = RrdReader(rrd)
    bps = reader.blueprints()
    assert len(bps) >= 1, "no blueprint in the recording"
    print(f"blueprints: {len(bps)}")
    chunks = list(reader.stream().to_chunks())
    paths = {str(c.entity_path) for c in chunks}
    expected = [
        "/tracking/speed/reference",
        "/tracking/speed/actual",
        "/tracking/height/actual",
        "/tracking/error/pitch",
        "/smc/s",
        "/smc/c_hat",
        "/wrench/total/fx",
        "/joints/knee_l/torque",
        "/joints/wheel_r/power",
        "/contact/left/N_true",
        "/contact/right/ratio_est",
        "/contact/limits/mu_minus_eps",
        "/slip/flag",
        "/world/robot/torso",
        "/world/robot/wheel_l",
        "/world/robot/torso/shape",
        "/config/gains",
    ]
    for p in expected:
        assert p in paths, f"missing entity {p}; have {sorted(paths)[:40]}"
    print(f"entities: {len(paths)}, all {len(expected)} expected present")

    def series(path, column="v_true_mps"):
        values = []
        for c in chunks:
            if str(c.entity_path) != path or c.is_static:
                continue
            batch = c.to_record_batch()
            names = batch.schema.names
            scalar = [n for n in names if n.endswith("Scalars:scalars") or n.endswith("scalars")]
            times = [n for n in names if n == "sim_time" or n.endswith("sim_time")]
            assert scalar and times, f"{path}: columns {names}"
            t = batch.column(times[0]).to_pylist()
            v = batch.column(scalar[0]).to_pylist()
            for ti, vi in zip(t, v):
                values.append((ti, vi[0] if isinstance(vi, list) else vi))
        values.sort(key=lambda x: x[0])
        return values

    speed = series("/tracking/speed/actual")
    assert len(speed) == len(rows), f"speed rows {len(speed)} vs ticks {len(rows)}"
    print(f"speed rows: {len(speed)} = ticks in trace.csv")
    first, last = float(rows[0]["v_true_mps"]), float(rows[-1]["v_true_mps"])
    assert abs(speed[0][1] - first) < 1e-12 and abs(speed[-1][1] - last) < 1e-12, (speed[0], speed[-1], first, last)
    print(f"first/last speed match trace.csv: {first} / {last}")
    ref = series("/tracking/speed/reference")
    assert abs(ref[-1][1] - float(rows[-1]["v_ref_mps"])) < 1e-12
    print("reference matches")


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2])
