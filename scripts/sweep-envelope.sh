#!/usr/bin/env bash
# docs/results.md's friction envelope through `wlr-studio sweep`: ground mu 0.1 to 1 (9 values, log
# scale) by target speed 1 to 6 m/s (6) by ramp time 1 to 4 s (4), 216 runs of
# assets/scenarios/envelope.toml with the predictor on, assuming the ground's mu. Writes
# out/sweep-envelope/ (sweep.csv, and per ramp time a map of mu by target for each metric),
# then prints each cell's verdict as a markdown table, judged as tests/envelope.rs judges it:
# no fall, no slip above 0.05 m/s lasting over 0.3 s (slip_longest_s), the plan reaching its
# target (reference_done_s), and the demanded F/N back under mu - eps within 0.7 s of each
# replanning (back_in_cone_max_s). Exits 1 if a cell fails. With --docs, copies the 1 s ramp's
# maps of the largest slip and of the time back in the cone to docs/sweep/.
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release --locked
out=out/sweep-envelope
./target/release/wlr-studio sweep assets/scenarios/envelope.toml \
  --param reference.ramp_s=1..4:4 \
  --param ground.mu=0.1..1:9 --log ground.mu \
  --param reference.target_mps=1..6:6 \
  --maps slip_longest_s,back_in_cone_max_s,slip_speed_max_mps \
  --out "$out"
python3 - "$out/sweep.csv" <<'PY' || status=$?
import csv, sys
rows = list(csv.DictReader(open(sys.argv[1])))
num = lambda r, k: float(r[k]) if r[k] not in ("", "null") else None
verdict, mus, targets, ramps = {}, set(), set(), set()
for r in rows:
    mu, v, ramp = num(r, "ground.mu"), num(r, "reference.target_mps"), num(r, "reference.ramp_s")
    mus.add(mu); targets.add(v); ramps.add(ramp)
    why = []
    if r["fell"] == "true":
        why.append("FELL")
    else:
        if num(r, "slip_longest_s") > 0.3:
            why.append(f"slip {num(r, 'slip_speed_max_mps'):.2f} m/s for {num(r, 'slip_longest_s'):.2f} s")
        if num(r, "reference_done_s") is None:
            why.append("target not reached")
        back = num(r, "back_in_cone_max_s")
        if back is None or back > 0.7:
            why.append("F/N not back in the cone within 0.7 s")
    verdict[(mu, v, ramp)] = "; ".join(why) or "pass"
ramps = sorted(ramps)
print("| mu | target (m/s) |" + "".join(f" ramp {r:g} s |" for r in ramps))
print("|---|---|" + "---|" * len(ramps))
for mu in sorted(mus):
    for v in sorted(targets):
        print(f"| {mu:.3g} | {v:g} |" + "".join(f" {verdict[(mu, v, r)]} |" for r in ramps))
passed = sum(x == "pass" for x in verdict.values())
print(f"\n{passed} of {len(verdict)} cells pass")
sys.exit(0 if passed == len(verdict) else 1)
PY
if [ "${1:-}" = --docs ]; then
  mkdir -p docs/sweep
  cp "$out/map_slip_speed_max_mps_reference.ramp_s_1.png" docs/sweep/envelope_slip_ramp_1s.png
  cp "$out/map_back_in_cone_max_s_reference.ramp_s_1.png" docs/sweep/envelope_back_in_cone_ramp_1s.png
fi
exit "${status:-0}"
