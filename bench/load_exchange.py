#!/usr/bin/env python3
"""Load: 1e6 particles over the wire every interval for 1000 intervals (bench/load_exchange.md).

Runs the real coordinator and dem-node on bench/load_exchange/scene.yaml with --trace, samples
VmRSS and VmHWM of every process of the run from /proc once a second, and checks afterwards
that no message was lost or reordered:
  - the run ends "done" with exit code 0 (the messaging layer refuses a sequence gap, and the
    coordinator would end the run with exit 3);
  - the dem-node's trace: the sequence numbers of what it sent and of what it received on its
    command connection are 1, 2, 3, ... without a gap or a repeat; it sent one ParticleState
    per interval, of data tick 0, 1, ..., N in that order, and one Advanced per Advance, each
    for the target of the Advance before it;
  - every message the dem-node sent arrived (summary.json: the node's messages_sent equals the
    coordinator's count of messages from it);
  - results.h5: one probe sample per tick 0..N, in order, each counting every particle (the
    coordinator read each state's arrays).
No growth: the peak RSS (VmHWM) of each process after the first intervals and at the end, and
its RSS over the run. Writes bench/results/load_exchange_latest.md (or --out DIR).

Usage: /usr/bin/python3 bench/load_exchange.py [--bin build/ci/bin] [--intervals 1000]
       [--particles 1000000] [--work DIR] [--out DIR]
"""
import argparse
import datetime
import json
import os
import subprocess
import sys
import tempfile
import threading
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
SCENE = os.path.join(ROOT, "bench", "load_exchange", "scene.yaml")
DT = 1.0e-5  # dem.dt of the scene; one tick per interval (coupling.interval: 1)
# "No growth": the end's VmHWM exceeds the start's by less than this fraction. A lost array per
# interval would add 8-24 MB each time (gigabytes over the run); 1 % of the ~0.8 GB a process
# holds is 8 KB per interval over 1000 intervals, above the allocator's page-level noise.
GROWTH_LIMIT = 0.01
START_INTERVAL = 10  # "start": after this many intervals (the buffers are all allocated)


def loadavg():
    with open("/proc/loadavg") as f:
        return " ".join(f.read().split()[:3])


def status_kb(pid):
    """VmRSS and VmHWM of pid in kB, or None if it is gone."""
    try:
        with open("/proc/%d/status" % pid) as f:
            fields = dict(line.split(":", 1) for line in f if ":" in line)
        return int(fields["VmRSS"].split()[0]), int(fields["VmHWM"].split()[0])
    except (OSError, KeyError, ValueError):
        return None


def children(pid):
    """The processes whose parent is pid (the nodes the coordinator spawned)."""
    out = []
    for entry in os.listdir("/proc"):
        if not entry.isdigit():
            continue
        try:
            with open("/proc/%s/stat" % entry) as f:
                # pid (comm) state ppid ...: comm may hold spaces, so split after the ")"
                if int(f.read().rsplit(")", 1)[1].split()[1]) == pid:
                    out.append(int(entry))
        except (OSError, IndexError, ValueError):
            pass
    return out


def intervals_done(trace):
    """ParticleStates the dem-node has sent so far (minus the one of tick 0)."""
    try:
        with open(trace) as f:
            return sum('"dir":"send","type":"PARTICLE_STATE"' in line for line in f) - 1
    except OSError:
        return -1


class Sampler(threading.Thread):
    def __init__(self, proc, trace):
        super().__init__(daemon=True)
        self.proc, self.trace, self.samples, self.names = proc, trace, [], {}
        self.stop = False

    def run(self):
        while not self.stop and self.proc.poll() is None:
            pids = [self.proc.pid] + children(self.proc.pid)
            done = intervals_done(self.trace)
            row = {"t": time.monotonic(), "interval": done, "procs": {}}
            for pid in pids:
                if pid not in self.names:
                    try:
                        with open("/proc/%d/comm" % pid) as f:
                            self.names[pid] = f.read().strip()
                    except OSError:
                        continue
                kb = status_kb(pid)
                if kb:
                    row["procs"][self.names[pid]] = kb
            self.samples.append(row)
            time.sleep(1.0)


def read_trace(path):
    with open(path) as f:
        return [json.loads(line) for line in f if line.strip()]


def check_trace(lines, intervals):
    """Returns a list of (check, ok, detail) for the dem-node's trace."""
    out = []
    # The trace leaves out SHM_RELEASE (the messaging layer handles it), whose numbers are
    # the gaps in what the node received; what it sent is numbered without a gap.
    seq = [e["seq"] for e in lines if e.get("dir") == "send"]
    out.append(("dem-node sent: sequence numbers 1..%d, no gap or repeat" % len(seq),
                seq == list(range(1, len(seq) + 1)), "%d messages" % len(seq)))
    seq = [e["seq"] for e in lines if e.get("dir") == "recv"]
    out.append(("dem-node received: sequence numbers strictly increasing (no repeat or "
                "reordering; the endpoint refuses a gap)",
                all(b > a for a, b in zip(seq, seq[1:])), "%d messages" % len(seq)))
    states = [e["data_tick"] for e in lines
              if e.get("dir") == "send" and e.get("type") == "PARTICLE_STATE"]
    ok = states == list(range(0, intervals + 1))
    out.append(("ParticleState data ticks 0..%d in order, once each" % intervals, ok,
                "%d sent" % len(states)))
    # Each Advanced answers the Advance received before it, with its target.
    target, pairs_ok, pairs = None, True, 0
    for e in lines:
        if e.get("dir") == "recv" and e.get("type") == "ADVANCE":
            pairs_ok &= target is None
            target = e.get("target_tick")
        elif e.get("dir") == "send" and e.get("type") == "ADVANCED":
            pairs_ok &= target is not None and e.get("tick_reached") == target
            target, pairs = None, pairs + 1
    out.append(("one Advanced per Advance, for its target tick", pairs_ok and target is None,
                "%d pairs" % pairs))
    return out


def check_probes(results, intervals, particles):
    import h5py  # Debian python3-h5py (/usr/bin/python3)
    with h5py.File(results, "r") as f:
        ticks = list(f["series/cloud/tick"][:])
        counts = list(f["series/cloud/count"][:])
    ok = ticks == list(range(0, intervals + 1)) and all(c == particles for c in counts)
    return ("probe samples at ticks 0..%d in order, each counting %d particles"
            % (intervals, particles), ok, "%d samples" % len(ticks))


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--bin", default=os.path.join(ROOT, "build", "ci", "bin"))
    ap.add_argument("--intervals", type=int, default=1000)
    ap.add_argument("--particles", type=int, default=1000000)
    ap.add_argument("--work", default=None)
    ap.add_argument("--out", default=os.path.join(ROOT, "bench", "results"))
    a = ap.parse_args()
    work = a.work or tempfile.mkdtemp(prefix="load_exchange-")
    trace_dir = os.path.join(work, "trace")
    os.makedirs(trace_dir, exist_ok=True)
    trace = os.path.join(trace_dir, "dem.trace")
    cmd = [os.path.join(a.bin, "coordinator"), SCENE, "--out", os.path.join(work, "out"),
           "--trace", trace_dir, "--quiet", "--progress", "never",
           "--set", "scene.duration=%.10g" % (a.intervals * DT),
           "--set", "dem.particles.count=%d" % a.particles]
    la_before = loadavg()
    t0 = time.monotonic()
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    sampler = Sampler(proc, trace)
    sampler.start()
    log, _ = proc.communicate()
    sampler.stop = True
    sampler.join()
    wall = time.monotonic() - t0
    la_after = loadavg()

    with open(os.path.join(work, "out", "summary.json")) as f:
        summary = json.load(f)
    checks = [("the run ends done, exit code 0", proc.returncode == 0 and
               summary.get("status") == "done", "exit %d, %s" % (proc.returncode,
                                                                summary.get("status")))]
    lines = read_trace(trace)
    checks += check_trace(lines, a.intervals)
    dem = [n for n in summary.get("nodes", []) if n.get("role") == "dem"]
    if dem:
        n = dem[0]
        checks.append(("every message the dem-node sent reached the coordinator",
                       n["messages_sent"] == n["coordinator_messages_from"],
                       "%d sent, %d received" % (n["messages_sent"],
                                                 n["coordinator_messages_from"])))
    checks.append(check_probes(os.path.join(work, "out", "results.h5"), a.intervals,
                               a.particles))

    # RSS: the first sample at or after START_INTERVAL intervals, and the last sample.
    samples = [s for s in sampler.samples if s["procs"]]
    start = next((s for s in samples if s["interval"] >= START_INTERVAL), None)
    end = samples[-1] if samples else None
    rss_rows, growth_ok = [], start is not None and end is not None
    if growth_ok:
        for name in sorted(start["procs"]):
            if name not in end["procs"]:
                continue
            rss0, hwm0 = start["procs"][name]
            rss1, hwm1 = end["procs"][name]
            series = [s["procs"][name][0] for s in samples
                      if name in s["procs"] and s["interval"] >= START_INTERVAL]
            ok = hwm1 <= hwm0 * (1 + GROWTH_LIMIT)
            growth_ok &= ok
            rss_rows.append((name, start["interval"], end["interval"], rss0, hwm0, rss1, hwm1,
                             max(series), ok))
    checks.append(("no memory growth: VmHWM at the end within %.0f %% of VmHWM after %d "
                   "intervals, every process" % (100 * GROWTH_LIMIT, START_INTERVAL),
                   growth_ok, "%d processes" % len(rss_rows)))

    ok = all(c[1] for c in checks)
    commit = subprocess.run(["git", "-C", ROOT, "rev-parse", "--short", "HEAD"],
                            capture_output=True, text=True).stdout.strip()
    md = ["# Load exchange: latest run", "",
          "%s, commit %s, %d particles, %d intervals, %d /proc samples (1 s apart); "
          "wall %.0f s; load average before %s, after %s; `nproc` %d." %
          (datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%d %H:%M UTC"), commit,
           a.particles, a.intervals, len(samples), wall, la_before, la_after, os.cpu_count()),
          "", "Command: `/usr/bin/python3 bench/load_exchange.py --bin %s --intervals %d "
          "--particles %d`" % (os.path.relpath(a.bin, ROOT), a.intervals, a.particles), "",
          "## Memory (kB, from /proc/PID/status)", "",
          "| process | start: interval | VmRSS | VmHWM | end: interval | VmRSS | VmHWM | "
          "max VmRSS between | no growth |",
          "|---|---:|---:|---:|---:|---:|---:|---:|---|"]
    for name, i0, i1, rss0, hwm0, rss1, hwm1, mx, rok in rss_rows:
        md.append("| %s | %d | %d | %d | %d | %d | %d | %d | %s |" %
                  (name, i0, rss0, hwm0, i1, rss1, hwm1, mx, "yes" if rok else "**no**"))
    md += ["", "## Message integrity", "", "| check | holds | |", "|---|---|---|"]
    for what, cok, detail in checks:
        md.append("| %s | %s | %s |" % (what, "yes" if cok else "**no**", detail))
    md += ["", "Overall: **%s**." % ("pass" if ok else "FAIL"), ""]
    os.makedirs(a.out, exist_ok=True)
    path = os.path.join(a.out, "load_exchange_latest.md")
    with open(path, "w") as f:
        f.write("\n".join(md))
    print("\n".join(md))
    if not ok:
        print(log[-4000:], file=sys.stderr)
    print("wrote %s (work files in %s)" % (path, work))
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
