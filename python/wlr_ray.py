#!/usr/bin/env python3
"""wlr-studio's Ray driver: runs the workbench's tasks on a Ray cluster.

The tasks are wlr-studio's own run specifications, one JSON line per run (`sweep
--emit-tasks`, or sent by `sweep`/`tune --backend ray` on stdin). They are cut into shards of
--batch runs; each shard is one Ray task that calls `wlr-studio run-batch - --threads 1` on
its node and returns its result lines, which this driver prints to stdout as each shard
finishes. Nothing here reads the results: the Rust side turns them into rows and costs.

Faults: a shard whose process fails (a crash, a killed worker, a lost node) is retried
--retries times by Ray; after that its runs are retried one by one, so that only a run that
fails alone becomes a failed result (`{"run": N, "error": ...}`). A run that wlr-studio refuses
(a bad override) is a failed result from run-batch itself, at once: the same input fails the
same way again. SIGINT or SIGTERM cancels what is still running and exits 130.

Modes:
  --tasks FILE   one round: run FILE's tasks, print their results, exit.
  --serve        rounds from stdin (what wlr-studio uses): task lines, each round ended by
                 {"round_end": true}; prints {"ready": ...} once connected, the results, and
                 {"round_done": true} after each round; exits at the end of stdin.

Without --address a local cluster is started on this machine's cores (--num-cpus).
"""

import argparse
import json
import os
import signal
import socket
import subprocess
import sys
import time

os.environ.setdefault("RAY_USAGE_STATS_ENABLED", "0")

# The results own standard output: Ray's own messages ("(raylet) A worker died ...") go to
# standard error, as does everything else this process prints.
RESULTS = os.fdopen(os.dup(1), "w")
os.dup2(2, 1)
sys.stdout = sys.stderr


def emit(obj_or_line):
    line = obj_or_line if isinstance(obj_or_line, str) else json.dumps(obj_or_line)
    RESULTS.write(line + "\n")
    RESULTS.flush()


def reachable(address, timeout_s=3.0):
    host, _, port = address.rpartition(":")
    try:
        with socket.create_connection((host or "127.0.0.1", int(port)), timeout=timeout_s):
            return True
    except (OSError, ValueError):
        return False


def connect(args):
    """ray.init on the cluster at --address (checked reachable first), or a local one."""
    if args.address:
        # Ray 2.59+ starts `ray start --head` clusters with token authentication, and a client
        # must use the same mode (read when ray is imported): token when a token is at hand,
        # unless the caller's RAY_AUTH_MODE says otherwise.
        token_file = os.path.expanduser("~/.ray/auth_token")
        if "RAY_AUTH_MODE" not in os.environ and (
                os.environ.get("RAY_AUTH_TOKEN") or os.environ.get("RAY_AUTH_TOKEN_PATH")
                or os.path.exists(token_file)):
            os.environ["RAY_AUTH_MODE"] = "token"
    try:
        import ray
    except ImportError as e:
        sys.exit(f"error: the Ray driver needs `ray` (pip install -r python/requirements.txt): {e}")
    if args.address:
        if not reachable(args.address):
            sys.exit(f"error: no Ray cluster reachable at {args.address} (nothing listens there; "
                     "start one with `ray start --head`)")
        try:
            ray.init(address=args.address, log_to_driver=False, logging_level="ERROR")
        except Exception as e:  # ray raises ConnectionError and others
            sys.exit(f"error: no Ray cluster reachable at {args.address}: {e}")
    else:
        ray.init(num_cpus=args.num_cpus or os.cpu_count(), include_dashboard=False,
                 log_to_driver=False, logging_level="ERROR")
    return ray


def make_runner(ray, binary, retries):
    @ray.remote(num_cpus=1)
    def run_shard(lines):
        p = subprocess.run([binary, "run-batch", "-", "--threads", "1"],
                           input="\n".join(lines) + "\n", capture_output=True, text=True)
        if p.returncode != 0:
            tail = p.stderr.strip()[-2000:]
            raise RuntimeError(f"run-batch exited with {p.returncode}: {tail}")
        return [line for line in p.stdout.splitlines() if line.strip()]

    def submit(lines):
        return run_shard.options(max_retries=retries, retry_exceptions=True).remote(lines)

    return submit


def run_of(line):
    return json.loads(line)["run"]


class Round:
    """One round of tasks in flight; cancelled on SIGINT or SIGTERM."""

    def __init__(self, ray, submit, retries):
        self.ray, self.submit, self.retries = ray, submit, retries
        self.pending = {}

    def run(self, lines, batch):
        for i in range(0, len(lines), batch):
            shard = lines[i:i + batch]
            self.pending[self.submit(shard)] = shard
        while self.pending:
            done, _ = self.ray.wait(list(self.pending), num_returns=1)
            ref = done[0]
            shard = self.pending.pop(ref)
            try:
                results = self.ray.get(ref)
            except Exception as e:  # the task failed after its retries
                if len(shard) > 1:
                    for line in shard:
                        self.pending[self.submit([line])] = [line]
                else:
                    message = str(e).strip().splitlines()[-1] if str(e).strip() else repr(e)
                    emit({"run": run_of(shard[0]),
                          "error": f"failed after {self.retries} retries: {message}"})
                continue
            seen = set()
            for line in results:
                seen.add(run_of(line))
                emit(line)
            for line in shard:  # never drop a run silently
                if run_of(line) not in seen:
                    emit({"run": run_of(line), "error": "run-batch returned no result for it"})

    def cancel(self):
        for ref in list(self.pending):
            try:
                self.ray.cancel(ref, force=True)
            except Exception:
                pass
        self.pending.clear()


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--binary", required=True, help="the wlr-studio binary (same path on every node)")
    ap.add_argument("--address", help="HOST:PORT of the cluster's head (ray start --head)")
    ap.add_argument("--batch", type=int, default=25, help="runs per Ray task")
    ap.add_argument("--retries", type=int, default=3, help="retries of a failed Ray task")
    ap.add_argument("--num-cpus", type=int, help="CPUs of a local cluster (default: all)")
    mode = ap.add_mutually_exclusive_group(required=True)
    mode.add_argument("--tasks", help="a tasks file: one round, then exit")
    mode.add_argument("--serve", action="store_true", help="rounds from stdin")
    args = ap.parse_args()
    if args.batch < 1:
        sys.exit("error: --batch must be >= 1")

    started = time.monotonic()
    ray = connect(args)
    submit = make_runner(ray, os.path.abspath(args.binary), args.retries)
    current = Round(ray, submit, args.retries)

    def on_signal(signum, _frame):
        current.cancel()
        ray.shutdown()
        os._exit(130)

    signal.signal(signal.SIGINT, on_signal)
    signal.signal(signal.SIGTERM, on_signal)

    if args.tasks:
        with open(args.tasks) as f:
            lines = [line.strip() for line in f if line.strip()]
        current.run(lines, args.batch)
        ray.shutdown()
        return
    nodes = [n for n in ray.nodes() if n.get("Alive")]
    emit({"ready": True, "nodes": len(nodes), "cpus": int(ray.cluster_resources().get("CPU", 0)),
          "connect_s": round(time.monotonic() - started, 2)})
    lines = []
    for raw in sys.stdin:
        line = raw.strip()
        if not line:
            continue
        if json.loads(line).get("round_end"):
            current.run(lines, args.batch)
            lines = []
            emit({"round_done": True})
        else:
            lines.append(line)
    ray.shutdown()


if __name__ == "__main__":
    main()
