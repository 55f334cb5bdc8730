#!/usr/bin/env bash
# Instructions per simulated step, from callgrind's counts (which the machine's load does not
# move, unlike a timing): wlr-studio's `bench` loop (`bench::timed_fast_run`: the sensors, the
# hardware models, the controller and rapier's step, for its ideal and its realistic run) and
# MuJoCo's `mj_step` on the fair peer (../shared/anchors/mujoco; its small controller is outside
# `mj_step` and not counted), and where wlr-studio's go, grouped by module.
# usage: scripts/profile-step.sh [BIN=target/release/wlr-studio]   (needs valgrind; about 1 min)
set -euo pipefail
cd "$(dirname "$0")/.."
bin=$(realpath "${1:-target/release/wlr-studio}")
anchor=../shared/anchors/mujoco
work=${ANCHOR_WORK:-${TMPDIR:-/tmp}/wlr-anchor-mujoco}
command -v valgrind >/dev/null || { echo "profile-step.sh: valgrind not found (apt-get install valgrind)" >&2; exit 1; }
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT

valgrind --tool=callgrind --callgrind-out-file="$tmp/ours.cg" \
  --toggle-collect='wlr_studio::bench::timed_fast_run' "$bin" bench --runs 1 --json >"$tmp/ours.json" 2>"$tmp/ours.err"
python3 -c 'import json, sys; print(json.loads(open(sys.argv[1]).read().splitlines()[-1])["steps_per_run"])' \
  "$tmp/ours.json" >"$tmp/steps"
"$anchor/run.sh" 1 >/dev/null # builds the peer if needed
mj=$(ls -d "$work"/build-*/ | head -1)
valgrind --tool=callgrind --callgrind-out-file="$tmp/mj.cg" --toggle-collect=mj_step \
  "$mj/mjbench" "$mj/wlr_fair.xml" 1 >/dev/null 2>"$tmp/mj.err"
callgrind_annotate --threshold=100 --inclusive=yes "$tmp/ours.cg" >"$tmp/ours.incl" 2>/dev/null
callgrind_annotate --threshold=100 "$tmp/ours.cg" >"$tmp/ours.self" 2>/dev/null
callgrind_annotate "$tmp/mj.cg" >"$tmp/mj.self" 2>/dev/null

python3 - "$tmp" <<'EOF'
import re, sys
tmp = sys.argv[1]

def total(path):
    for line in open(path):
        m = re.match(r"\s*([\d,]+) \(100\.0%\)\s+PROGRAM TOTALS", line)
        if m:
            return int(m.group(1).replace(",", ""))
    raise SystemExit(f"no total in {path}")

def rows(path):
    # the function table only: from its header to the first blank line (what follows is the
    # annotated source, whose call lines would count twice)
    lines = open(path).read().split("\n")
    start = next(i for i, l in enumerate(lines) if l.strip().endswith("file:function"))
    for line in lines[start + 2:]:
        if not line.strip():
            break
        m = re.match(r"\s*([\d,]+) \(\s*[\d.]+%\)\s+(\S[^:]*):(.*?)( \[.*\])?$", line)
        if m:
            yield int(m.group(1).replace(",", "")), m.group(2), m.group(3)

def inclusive(name):
    return max((ir for ir, _, fn in rows(f"{tmp}/ours.incl") if fn.strip() == name), default=0)

# the steps the two timed runs made (`bench --json`'s steps_per_run each), not counting the
# settling steps of Session::new, whose instructions are taken out too
steps = 2 * int(open(f"{tmp}/steps").read())
setup = inclusive("wlr_studio::session::Session::new")
ours = total(f"{tmp}/ours.self") - setup
# mjbench: 300 untimed settling steps and 6,500 timed ones a run, all through mj_step
mj_steps = 300 + 6500
mj = total(f"{tmp}/mj.self")
print(f"wlr-studio: {ours / steps:,.0f} instructions per step "
      f"(bench::timed_fast_run less Session::new, over its {steps} timed steps: the ideal and the realistic run)")
print(f"MuJoCo 4.0.1 mj_step: {mj / mj_steps:,.0f} instructions per step (over {mj_steps} steps)")
print(f"ratio (MuJoCo / wlr-studio): {mj / mj_steps / (ours / steps):.2f}")
print()
print("wlr-studio's per step, by part (inclusive):")
for label, fn in [
    ("rapier's step (Sim::step less our own code in it)", "rapier3d::pipeline::physics_world::PhysicsWorld::step"),
    ("  the solver (constraints built and solved)", "rapier3d::dynamics::solver::staged_island_solver::worker::run_worker"),
    ("  the narrow phase (wheel contacts)", "rapier3d::geometry::narrow_phase::contacts::<impl rapier3d::geometry::narrow_phase::NarrowPhase>::compute_contacts"),
    ("Sim::step, all of it", "wlr_studio::sim::Sim::step"),
    ("Sim::sensors", "wlr_studio::sim::Sim::sensors"),
    ("Sim::fall_check", "wlr_studio::sim::Sim::fall_check"),
    ("Controller::tick", "wlr_studio::control::Controller::tick"),
    ("Hardware::measure", "wlr_studio::hardware::Hardware::measure"),
]:
    ir = inclusive(fn)
    print(f"  {label:<52} {ir / steps:>9,.0f}  ({100 * ir / ours:4.1f} %)")
print()
print("wlr-studio's per step, by module of the code that ran (self cost, inlined code counted")
print("in the function it was inlined into; top 12):")
groups = {}
for ir, _, fn in rows(f"{tmp}/ours.self"):
    fn = fn.strip()
    if fn.startswith("rapier3d::"):
        key = "::".join(re.split(r"::|<", fn)[:4])
    elif fn.startswith("wlr_studio::"):
        key = "::".join(fn.split("::")[:2])
    elif fn.startswith("parry3d::"):
        key = "parry3d"
    else:
        key = fn.split("::")[0] if "::" in fn else fn
    groups[key] = groups.get(key, 0) + ir
for key, ir in sorted(groups.items(), key=lambda kv: -kv[1])[:12]:
    print(f"  {key:<62} {ir / steps:>9,.0f}  ({100 * ir / ours:4.1f} %)")
EOF
