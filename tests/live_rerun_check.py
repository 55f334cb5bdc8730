"""Reads the window's Rerun recording back with the Rerun SDK (0.36.3) and checks that the
`step` timeline of a traced signal holds one row per streamed control tick, and which texts
the event entities hold. Prints a JSON summary; exits non-zero on a failed check.

usage: python live_rerun_check.py RECORDING.rrd EXPECTED_ROWS EVERY
"""
import json
import sys

from rerun.experimental import RrdReader


def column(batch, suffix):
    names = batch.schema.names
    hit = [n for n in names if n == suffix or n.endswith(suffix)]
    assert hit, f"no column ending in {suffix}: {names}"
    return batch.column(hit[0]).to_pylist()


def main(rrd, expected_rows, every):
    chunks = list(RrdReader(rrd).stream().to_chunks())
    steps = []
    texts = {"/events": [], "/config/changes": []}
    for c in chunks:
        path = str(c.entity_path)
        if c.is_static:
            continue
        batch = c.to_record_batch()
        if path == "/tracking/speed/actual":
            steps.extend(column(batch, "step"))
        if path in texts:
            for t in column(batch, "text"):
                texts[path].append(t[0] if isinstance(t, list) else t)
    steps.sort()
    assert len(steps) == expected_rows, f"{len(steps)} rows on `step`, expected {expected_rows}"
    want = [k * every for k in range(expected_rows)]
    assert steps == want, f"steps are not every {every}-th tick: {steps[:5]} ... {steps[-5:]}"
    print(json.dumps({"rows": len(steps), "first": steps[0], "last": steps[-1], **texts}))


if __name__ == "__main__":
    main(sys.argv[1], int(sys.argv[2]), int(sys.argv[3]))
