"""Reads a wlr-studio .rrd back with the Rerun SDK of the same version (0.36.3) and checks it
against the run's trace.csv: entity paths, one row per control tick, first and last values,
the blueprint (every view's contents match logged entities). Or checks a screenshot of the
real viewer for the robot's torso. Prints one line per check; exits non-zero on the first
failure.

An A/B recording (`run --ab ... --rerun`) is checked the same way for each robot, A's paths
under /ab/a and B's under /ab/b against their own traces, with every plot showing each of its
signals for both robots and the 3D view both robots, A's shapes translucent (the ghost).
`--rows` prints, as JSON, the rows of the speed signal at each robot's path and the number of
blueprints (the window's stream switches blueprints when A is pinned and unpinned).

usage: python rerun_check.py RECORDING.rrd TRACE.csv
       python rerun_check.py --ab RECORDING.rrd TRACE_A.csv TRACE_B.csv
       python rerun_check.py --blueprint RECORDING.rrd
       python rerun_check.py --rows RECORDING.rrd
       python rerun_check.py --screenshot SHOT.png
       python rerun_check.py --meshes RECORDING.rrd TRIANGLES

`--meshes` checks a robot drawn with its own meshes: each link's meshes logged once, as static
Mesh3D (vertex positions, normals, triangle indices, an albedo), TRIANGLES of them in all, and
no shape of a link that has meshes.
"""
import json
import csv
import sys

from rerun.experimental import RrdReader

# The torso's colour as telemetry logs it (`rgb(palette::TORSO)`: [0.16, 0.32, 0.62] to sRGB).
TORSO_RGB = (110, 152, 205)

# The robots' path prefixes of an A/B recording (`telemetry::A_PREFIX`, `B_PREFIX`).
PREFIXES = ("/ab/a", "/ab/b")


def unprefixed(path):
    """A path without an A/B robot's prefix: the single robot's path of the same signal."""
    for pre in PREFIXES:
        if path.startswith(pre + "/"):
            return path[len(pre) :]
    return path


def blueprint_views(reader):
    """{view entity: {"class", "origin", "name", "queries", "tracking"}} of the first blueprint."""
    bps = reader.blueprints()
    assert len(bps) >= 1, "no blueprint in the recording"
    views = {}
    for c in reader.stream(store=bps[0]).to_chunks():
        path = str(c.entity_path)
        batch = c.to_record_batch()
        cols = {n: batch.column(n).to_pylist() for n in batch.schema.names if ":" in n}
        last = lambda name: cols[name][-1] if cols.get(name) else None
        parts = path.strip("/").split("/")
        if parts[0] != "view" or len(parts) < 2:
            continue
        v = views.setdefault(parts[1], {"queries": [], "tracking": None})
        if len(parts) == 2 and last("ViewBlueprint:class_identifier"):
            v["class"] = last("ViewBlueprint:class_identifier")[0]
            v["origin"] = (last("ViewBlueprint:space_origin") or ["/"])[0]
            v["name"] = (last("ViewBlueprint:display_name") or [""])[0]
        elif parts[2:] == ["ViewContents"] and last("ViewContents:query"):
            v["queries"] = last("ViewContents:query")
        elif parts[2:] == ["EyeControls3D"] and last("EyeControls3D:tracking_entity"):
            v["tracking"] = last("EyeControls3D:tracking_entity")[0]
    return {k: v for k, v in views.items() if "class" in v}


def check_blueprint(reader, chunks, ab=False):
    """Every time-series view's contents are explicit paths (or a trailing `/**`) that name
    logged scalar entities; the 3D view's eye tracks a logged camera. With `ab`, every view
    shows each of its signals for both robots, and the 3D view both robots."""
    scalars = set()
    pinholes = set()
    for c in chunks:
        names = c.to_record_batch().schema.names
        if not c.is_static and any(n.endswith(":scalars") for n in names):
            scalars.add(str(c.entity_path))
        if any(n.startswith("Pinhole:") for n in names):
            pinholes.add(str(c.entity_path))
    views = blueprint_views(reader)
    series_views = [v for v in views.values() if v["class"] == "TimeSeries"]
    assert len(series_views) >= 5, f"time-series views: {views}"
    for v in series_views:
        shown = set()
        for q in v["queries"]:
            rule = q.strip()
            sign, _, path = rule.partition(" ") if rule[:1] in "+-" else ("+", "", rule)
            path = path.strip().replace("$origin", v["origin"].rstrip("/"))
            subtree = path.endswith("/**")
            stem = path[: -len("/**")] if subtree else path
            # Rerun's query expressions take `*` only as a trailing `/**`
            assert "*" not in stem, f"view {v['name']!r}: {q!r} has a mid-path `*`"
            if sign == "-":
                continue
            if subtree:
                hits = {p for p in scalars if p == stem or p.startswith(stem.rstrip("/") + "/")}
                assert hits, f"view {v['name']!r}: {q!r} matches no logged scalar entity"
                shown |= hits
            else:
                assert path in scalars, f"view {v['name']!r}: {q!r} is not a logged scalar entity"
                shown.add(path)
        assert shown, f"view {v['name']!r} shows nothing: {v['queries']}"
        # s (a few m/s^2) and c-hat (up to 120 N) on one axis would flatten s to a line
        signals = {unprefixed(p) for p in shown}
        assert not {"/smc/s", "/smc/c_hat"} <= signals, f"view {v['name']!r}: s and c-hat share an axis"
        if ab:
            pairs = {pre + sig for sig in signals for pre in PREFIXES}
            assert shown == pairs, f"view {v['name']!r}: not both robots: {sorted(pairs - shown)}"
        print(f"view {v['name']!r}: {len(shown)} logged series")
    spatial = [v for v in views.values() if v["class"] == "3D"]
    assert len(spatial) == 1, f"3D views: {spatial}"
    eye = spatial[0]["tracking"]
    assert eye in pinholes, f"the 3D view's eye tracks {eye!r}, not a camera of {sorted(pinholes)}"
    if ab:
        queries = {q.strip() for q in spatial[0]["queries"]}
        for pre in PREFIXES:
            assert f"+ {pre}/world/**" in queries, f"the 3D view does not show {pre}: {queries}"
        assert eye.startswith("/ab/b/"), f"the 3D view's eye is not on B: {eye}"
    print(f"3D view {spatial[0]['name']!r}: eye follows {eye}")


def check_screenshot(png):
    """The robot's torso covers a readable area of the 3D view. The view is the left 55 % of
    the viewport, right of the 200-point left panel, between the top bar and the time panel:
    x in 14..49 %, y in 6..72 % of the 1500x950-point window. Torso pixels are those of the
    torso's hue under any shading: r/b and g/b within 0.06 of the torso colour's. The torso
    (0.3 x 0.2 m face) seen by the follow camera covers about 15,800 such pixels at 2 pixels per
    point; the whole-ground framing of the old blueprint showed it as a speck of 15. A minimum of
    2,000 (at 2 pixels per point, scaled by the pixel density) is a torso of about 22 x 22
    points: readable, with margin for a different framing."""
    import numpy as np
    from PIL import Image

    a = np.asarray(Image.open(png).convert("RGB")).astype(float)
    h, w, _ = a.shape
    view = a[int(0.06 * h) : int(0.72 * h), int(0.14 * w) : int(0.49 * w)]
    b = np.maximum(view[:, :, 2], 1.0)
    r_b, g_b = TORSO_RGB[0] / TORSO_RGB[2], TORSO_RGB[1] / TORSO_RGB[2]
    torso = (
        (view[:, :, 2] >= 60)
        & (np.abs(view[:, :, 0] / b - r_b) < 0.06)
        & (np.abs(view[:, :, 1] / b - g_b) < 0.06)
    )
    n = int(torso.sum())
    minimum = int(2000 * (w / 3000.0) ** 2)
    print(f"torso pixels in the 3D view: {n} (minimum {minimum}, image {w}x{h})")
    assert n >= minimum, f"the robot is not at a readable size: {n} torso pixels < {minimum}"


def series(chunks, path):
    """The (sim_time, value) rows of the scalar entity at `path`, in time order."""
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


def check_against_trace(chunks, trace, prefix=""):
    """The speed and reference at `prefix`'s paths: one row per control tick of `trace`, the
    first and last values those of the trace, bit for bit."""
    rows = list(csv.DictReader(open(trace)))
    speed = series(chunks, f"{prefix}/tracking/speed/actual")
    assert len(speed) == len(rows), f"{prefix} speed rows {len(speed)} vs ticks {len(rows)}"
    print(f"{prefix or '/'}: speed rows {len(speed)} = ticks in {trace}")
    first, last = float(rows[0]["v_true_mps"]), float(rows[-1]["v_true_mps"])
    assert abs(speed[0][1] - first) < 1e-12 and abs(speed[-1][1] - last) < 1e-12, (speed[0], speed[-1], first, last)
    print(f"{prefix or '/'}: first/last speed match: {first} / {last}")
    ref = series(chunks, f"{prefix}/tracking/speed/reference")
    assert abs(ref[-1][1] - float(rows[-1]["v_ref_mps"])) < 1e-12
    print(f"{prefix or '/'}: reference matches")
    return speed


def shape_alpha(chunks, path):
    """The alpha (0-255) of the shape logged at `path` (Rerun packs colours as 0xRRGGBBAA)."""
    for c in chunks:
        if str(c.entity_path) != path:
            continue
        batch = c.to_record_batch()
        cols = [n for n in batch.schema.names if n.endswith(":colors")]
        if cols:
            colour = batch.column(cols[0]).to_pylist()[-1][0]
            return colour & 0xFF
    raise AssertionError(f"no coloured shape at {path}")


def recording_name(chunks):
    """The recording's name (its `RecordingInfo`), which the viewer lists it by."""
    for c in chunks:
        if str(c.entity_path) == "/__properties":
            batch = c.to_record_batch()
            if "RecordingInfo:name" in batch.schema.names:
                return batch.column("RecordingInfo:name").to_pylist()[-1][0]
    return None


def main_ab(rrd, trace_a, trace_b):
    reader = RrdReader(rrd)
    chunks = list(reader.stream().to_chunks())
    name = recording_name(chunks)
    assert name and name.endswith("-ab"), f"the recording's name: {name!r}"
    print(f"recording name: {name}")
    paths = {str(c.entity_path) for c in chunks}
    for pre in PREFIXES:
        for p in ["/tracking/speed/actual", "/smc/c_hat", "/world/robot/torso", "/world/robot/torso/shape", "/config/gains"]:
            assert pre + p in paths, f"missing entity {pre + p}"
    assert "/world/ground" in paths
    assert not any(p.startswith("/tracking") for p in paths), "a robot's trace outside /ab/a, /ab/b"
    print(f"entities: {len(paths)}, both robots' under {PREFIXES}")
    check_blueprint(reader, chunks, ab=True)
    speed_a = check_against_trace(chunks, trace_a, "/ab/a")
    speed_b = check_against_trace(chunks, trace_b, "/ab/b")
    assert [t for t, _ in speed_a] == [t for t, _ in speed_b], "A and B are not on one clock"
    print("A and B on one clock: the same sim_time rows")
    a, b = shape_alpha(chunks, "/ab/a/world/robot/torso/shape"), shape_alpha(chunks, "/ab/b/world/robot/torso/shape")
    assert a < 200 and b == 255, f"torso alpha: A {a}, B {b}"
    print(f"A's shapes translucent (alpha {a}), B's opaque")


def meshes(rrd, triangles):
    reader = RrdReader(rrd)
    chunks = list(reader.stream().to_chunks())
    found = {}
    for c in chunks:
        path = str(c.entity_path)
        if "/mesh/" not in path:
            continue
        batch = c.to_record_batch()
        names = batch.schema.names
        assert "Mesh3D:vertex_positions" in names, f"{path}: not a Mesh3D ({names})"
        for n in ("Mesh3D:vertex_normals", "Mesh3D:triangle_indices", "Mesh3D:albedo_factor"):
            assert n in names, f"{path}: no {n}"
        timelines = [n for n in names if n in ("sim_time", "log_time", "log_tick")]
        assert not timelines, f"{path}: logged on {timelines}, not as static data"
        tris = batch.column("Mesh3D:triangle_indices").to_pylist()
        assert len(tris) == 1, f"{path}: logged {len(tris)} times"
        found[path] = len(tris[0])
    total = sum(found.values())
    assert total == triangles, f"{total} triangles in {len(found)} meshes, expected {triangles}"
    print(f"meshes: {len(found)} static Mesh3D, {total} triangles")
    links = {p.split("/mesh/")[0] for p in found}
    paths = {str(c.entity_path) for c in chunks}
    doubled = [l for l in links if l + "/shape" in paths]
    assert not doubled, f"links with both meshes and a shape: {doubled}"
    print(f"links drawn by their meshes: {len(links)}, none also by a shape")


def rows(rrd):
    reader = RrdReader(rrd)
    chunks = list(reader.stream().to_chunks())
    counts = {pre or "/": len(series(chunks, f"{pre}/tracking/speed/actual")) for pre in ("",) + PREFIXES}
    print(json.dumps({"rows": counts, "blueprints": len(reader.blueprints())}))


def main(rrd, trace):
    reader = RrdReader(rrd)
    bps = reader.blueprints()
    assert len(bps) >= 1, "no blueprint in the recording"
    print(f"blueprints: {len(bps)}")
    chunks = list(reader.stream().to_chunks())
    name = recording_name(chunks)
    assert name, "the recording has no name (the viewer lists it as <unknown>)"
    print(f"recording name: {name}")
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
    check_blueprint(reader, chunks)
    check_against_trace(chunks, trace)


if __name__ == "__main__":
    if sys.argv[1] == "--screenshot":
        check_screenshot(sys.argv[2])
    elif sys.argv[1] == "--ab":
        main_ab(sys.argv[2], sys.argv[3], sys.argv[4])
    elif sys.argv[1] == "--meshes":
        meshes(sys.argv[2], int(sys.argv[3]))
    elif sys.argv[1] == "--rows":
        rows(sys.argv[2])
    elif sys.argv[1] == "--blueprint":
        r = RrdReader(sys.argv[2])
        check_blueprint(r, list(r.stream().to_chunks()))
    else:
        main(sys.argv[1], sys.argv[2])
