"""Live-graph benchmark: the real-time factor of ``arm run`` when the stage's compute is ~free.

Runs the live graph exactly as ``arm run`` does (:func:`arm_bringup.live.run`: player ->
stage node -> recorder, separate processes, one leased ROS domain, localhost discovery) on the
shipped sample, with

  standin   a messaging-only stand-in for the IK stage (:class:`MessagingStage`): it decodes
            /inceptor/collective with the real codec and publishes what the IK stage
            publishes (/arm/joint_states and /arm/joint_kinematics per sample, 7 joints, built
            and serialized with the real codecs; the 3-marker MarkerArray at 30 Hz of sample
            time; diagnostics) from trivially computed values, so per-sample compute is ~0 and
            what is left is the stage's codec work and the messaging of all three processes;
  real      (``--real``) the pipeline as shipped (the IK stage);
  baseline  (``--baseline REV``) the stand-in graph again with the messaging of git revision
            REV: arm_rostools and arm_pipeline's node base (node.py) from REV, put first on
            PYTHONPATH of every process; codecs and stage protocol as in the working tree, so
            the messaging before/after in one run.

Every variant runs in a process of its own, interleaved per repeat (the shared machine's load
changes; every variant sees the same mix). Printed per run: the real-time factor of the
summary (sample time / wall time from the first to the last progress report of the stage; at
rate 1 it cannot exceed ~1.0, so run at ``--rate`` > 1 too to see the headroom), the samples
dropped (per-sample topics recorded vs. input), the wall time, the longest time between two
progress changes (the stage reports every 0.25 s, so about 0.3 s is no stall) and the CPU of
each process during streaming (% of one core; "arm run" is this process: the run's
supervision and monitor). ``--profile DIR`` attaches py-spy (``pip install py-spy``) to the
player, the stage node and the recorder during streaming (``--native``: with C/C++ frames,
pausing the process per sample, which itself changes the timing) and prints where each spends
its time; ``--keep DIR`` keeps the bags (their receive times show when each message moved).
The numbers in ``docs/rostools/recorder.md`` and in ``arm_rostools.pump`` come from here.

Usage: .venv/bin/python bench/bench_live.py [--seconds S] [--rate R [R ...]] [--repeat N]
       [--real] [--baseline REV] [--profile DIR [--native]] [--keep DIR]
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import subprocess
import sys
import tempfile
import threading
import time
from collections import Counter, defaultdict
from pathlib import Path

import numpy as np

from arm_pipeline import topics
from arm_pipeline.codecs import collective
from arm_pipeline.codecs.kinematics import JointKinematics, encode, encode_joint_state
from arm_pipeline.markers import encode_arm_markers
from arm_pipeline.stage import SampleStage, StageConfig

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
SAMPLE = ROOT / "bags" / "liverpool_collective_sample.csv"
STANDIN = "bench_live:MessagingStage"
#: what ``--baseline REV`` takes from REV: the messaging, nothing of the stages or codecs
BASELINE_TREES = ("ros_ws/src/arm_rostools",)
BASELINE_FILES = ("ros_ws/src/arm_pipeline/arm_pipeline/node.py",)

# ----------------------------------------------------------------------------- the stand-in

_Q0 = np.radians([-30.0, 88.0, -20.0, -30.0, 50.0, 20.0, 0.0])
_NAMES = ("shoulder_elevation_plane", "shoulder_elevation", "shoulder_rotation",
          "elbow_flexion", "pronation", "wrist_flexion", "wrist_deviation")
_CHAIN = np.array([[0.0, -0.2, 0.0], [0.05, -0.2, -0.3], [0.3, -0.15, -0.35],
                   [0.35, -0.1, -0.4]])
_MUSCLES = np.linspace(0.0, 0.4, 25 * 2 * 3).reshape(25, 2, 3)
_RATIOS = np.linspace(0.8, 1.2, 25)


class MessagingStage(SampleStage):
    """Publishes what the IK stage publishes, from trivially computed values (no IK)."""

    name = "messaging_standin"
    diagnostic_name = "messaging_standin: IK stand-in without compute"
    input_topic = topics.COLLECTIVE
    output_topics = (topics.JOINT_STATES, topics.JOINT_KINEMATICS, topics.MARKERS)

    MARKER_RATE = 30.0

    def __init__(self, config: StageConfig = StageConfig()) -> None:
        super().__init__(config)
        self.hardware_id = "standin"
        self._marker_period_ns = int(round(1e9 / self.MARKER_RATE))
        self._next_marker: int | None = None

    def decode(self, data: bytes):
        sample = collective.decode(data)
        return sample.stamp_ns, sample

    def compute(self, stamp_ns: int, sample) -> list:
        q = _Q0.copy()
        q[3] += sample.angle  # "trivially computed": the lever angle moves the elbow
        qd = np.zeros(7)
        qd[3] = sample.rate
        qdd = np.zeros(7)
        qdd[3] = sample.acceleration
        out = [(topics.JOINT_STATES, encode_joint_state(stamp_ns, _NAMES, q, qd)),
               (topics.JOINT_KINEMATICS, encode(JointKinematics(stamp_ns, _NAMES, q, qd, qdd)))]
        if self._next_marker is None or stamp_ns >= self._next_marker:
            # the same bytes as the IK stage writes (encode_arm_markers)
            out.append((topics.MARKERS, encode_arm_markers(stamp_ns, _CHAIN[:3], _CHAIN,
                                                           _MUSCLES, _RATIOS)))
            self._next_marker = stamp_ns + self._marker_period_ns
        return out


def stage_cost_us(n: int = 3000) -> float:
    """In-process cost of the stand-in's process() per sample [us] (decode, build, serialize,
    no ROS): the part of the stage node that is not messaging."""
    from arm_bringup.inputs import read_collective

    data = [payload for _, payload in read_collective(SAMPLE).messages[:n]]
    stage = MessagingStage()
    t0 = time.perf_counter()
    for d in data:
        stage.process(d)
    return (time.perf_counter() - t0) / max(1, len(data)) * 1e6


# ----------------------------------------------------------------------------- one run

def _cut_log(seconds: float, folder: Path) -> Path:
    """The shipped sample cut to its first ``seconds`` (100 Hz rows)."""
    if seconds >= 60.0:
        return SAMPLE
    lines = SAMPLE.read_text().splitlines()
    header = [i for i, line in enumerate(lines) if line.startswith("time,")][0]
    path = folder / "cut.csv"
    path.write_text("\n".join(lines[:header + 1 + int(round(seconds * 100))]) + "\n")
    return path


def _role(cmdline: list[str]) -> str | None:
    text = " ".join(cmdline)
    if "--run-node" not in text:
        return None
    if "arm_rostools.play" in text:
        return "player"
    if "arm_rostools.record" in text:
        return "recorder"
    return "stage"


def _children() -> dict[int, str]:
    me = os.getpid()
    out = {}
    for entry in os.listdir("/proc"):
        if not entry.isdigit():
            continue
        try:
            with open(f"/proc/{entry}/stat", "rb") as fh:
                fields = fh.read().rsplit(b")", 1)[1].split()
            if int(fields[1]) != me:
                continue
            with open(f"/proc/{entry}/cmdline", "rb") as fh:
                cmd = fh.read().decode(errors="replace").split("\0")
        except OSError:
            continue
        role = _role(cmd)
        if role:
            out[int(entry)] = role
    return out


def _cpu_s(pid: int) -> float | None:
    try:
        with open(f"/proc/{pid}/stat", "rb") as fh:
            fields = fh.read().rsplit(b")", 1)[1].split()
        return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")
    except (OSError, IndexError):
        return None


class Watcher:
    """Samples the CPU time of the graph's processes; starts py-spy on them when asked."""

    def __init__(self, profile_dir: Path | None, profile_s: float, native: bool) -> None:
        self.native = native
        self.samples: dict[str, list[tuple[float, float]]] = defaultdict(list)
        self.pids: dict[str, int] = {}
        self.profile_dir = profile_dir
        self.profile_s = profile_s
        self.spies: list[subprocess.Popen] = []
        self.stream_start: float | None = None
        self.stream_end: float | None = None
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._loop, daemon=True)
        self._thread.start()

    def _loop(self) -> None:
        profiled = False
        while not self._stop.is_set():
            for pid, role in _children().items():
                self.pids.setdefault(role, pid)
            now = time.monotonic()
            # "arm run": this process (live.run's supervision and its RunMonitor; the
            # watcher's own polling is included, a fraction of a percent)
            for role, pid in (*self.pids.items(), ("arm run", os.getpid())):
                cpu = _cpu_s(pid)
                if cpu is not None:
                    self.samples[role].append((now, cpu))
            if (self.profile_dir is not None and not profiled and self.stream_start is not None
                    and now > self.stream_start + 1.0 and len(self.pids) == 3):
                profiled = True
                self._start_spies()
            self._stop.wait(0.1)

    def _start_spies(self) -> None:
        spy = shutil.which("py-spy") or str(Path(sys.executable).parent / "py-spy")
        self.profile_dir.mkdir(parents=True, exist_ok=True)
        for role, pid in self.pids.items():
            self.spies.append(subprocess.Popen(
                [spy, "record", "--pid", str(pid), "--rate", "200", "--duration",
                 str(int(self.profile_s)), *(["--native"] if self.native else ["--nonblocking"]),
                 "--format", "raw",
                 "--output", str(self.profile_dir / f"{role}.txt")],
                stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL))

    def close(self) -> None:
        self._stop.set()
        self._thread.join()
        for spy in self.spies:
            try:
                spy.wait(timeout=self.profile_s + 30)
            except subprocess.TimeoutExpired:
                spy.kill()

    def cpu_percent(self) -> dict[str, float]:
        """% of one core used by each process between the stream start and end."""
        out = {}
        if self.stream_start is None or self.stream_end is None:
            return out
        for role, samples in self.samples.items():
            ts = np.array([t for t, _ in samples])
            cs = np.array([c for _, c in samples])
            if len(ts) < 2:
                continue
            a, b = np.interp([self.stream_start, self.stream_end], ts, cs)
            out[role] = 100.0 * (b - a) / (self.stream_end - self.stream_start)
        return out


def run_one(variant: str, rate: float, seconds: float, profile_dir: Path | None,
            profile_s: float, native: bool = False, keep: Path | None = None) -> dict:
    """One live run in this process (``--one``); returns its numbers."""
    import io

    from arm_bringup import live
    from arm_bringup.stages import PIPELINE, Pipeline, StageEntry

    if variant == "real":
        pipeline = PIPELINE
    else:
        path = os.pathsep.join([str(HERE), os.environ.get("PYTHONPATH", "")]).rstrip(os.pathsep)
        pipeline = Pipeline((StageEntry(STANDIN, node={"module": "arm_pipeline.node",
                                                       "args": [STANDIN],
                                                       "env": {"PYTHONPATH": path}}),))
    watcher = Watcher(profile_dir, profile_s, native)
    base = live.RunMonitor

    class TimedMonitor(base):
        """The run's monitor, noting when the stage's progress starts and ends (the same
        window the summary's real-time factor uses)."""

        def processed(self, name):
            done = super().processed(name)
            now = time.monotonic()
            if done and watcher.stream_start is None:
                watcher.stream_start = now
            if done:
                watcher.stream_end = now
            if not progress or progress[-1][1] != done:
                progress.append((now, done))
            return done

    progress: list[tuple[float, int]] = []
    live.RunMonitor = TimedMonitor
    log = io.StringIO()
    with tempfile.TemporaryDirectory(prefix="bench_live_") as tmp:
        source = _cut_log(seconds, Path(tmp))
        output = keep if keep is not None else Path(tmp) / "run"
        try:
            summary = live.run(source, output, rate=rate, pipeline=pipeline, out=log)
        finally:
            live.RunMonitor = base
            watcher.close()
    drops = sum(max(0, summary.input_samples - summary.counts.get(t, 0))
                for t in summary.per_sample if t != pipeline.input_topic)
    # the longest time without progress while streaming (a reliable-delivery stall shows here;
    # the stage reports progress every 0.25 s while it works)
    steps = [(t, d) for t, d in progress if d]
    stall = max((b[0] - a[0] for a, b in zip(steps, steps[1:])), default=0.0)
    import arm_rostools
    return {"variant": variant, "rate": rate, "samples": summary.input_samples,
            "stall_s": stall, "arm_rostools": arm_rostools.__file__,
            "sample_s": summary.sample_duration_s, "rtf": summary.real_time_factor,
            "drops": drops, "wall_s": summary.wall_s, "streaming_s": summary.streaming_s,
            "problems": summary.problems, "cpu": watcher.cpu_percent(),
            "counts": summary.counts}


# ----------------------------------------------------------------------------- profiles

def _frame_name(frame: str) -> str:
    # py-spy raw frames: "function (file.py:line)"
    name, _, where = frame.partition(" (")
    where = where.rstrip(")")
    file = where.rsplit(":", 1)[0]
    return f"{name} ({Path(file).name})" if file else name


def profile_report(path: Path, top: int = 12) -> list[str]:
    """Self time per function and inclusive time of the listed functions, in % of the
    process's active samples."""
    if not path.exists():
        return [f"  (no profile: {path.name} missing)"]
    selfs: Counter[str] = Counter()
    incl: Counter[str] = Counter()
    total = 0
    for line in path.read_text().splitlines():
        stack, _, count = line.rpartition(" ")
        if not stack:
            continue
        n = int(count)
        frames = [_frame_name(f) for f in stack.split(";") if f]
        total += n
        if frames:
            selfs[frames[-1]] += n
        for f in set(frames):
            incl[f] += n
    if not total:
        return ["  (no samples)"]
    lines = [f"  {total} active samples; self time:"]
    lines += [f"    {100 * c / total:5.1f} %  {f}" for f, c in selfs.most_common(top)]
    lines.append("  inclusive time:")
    lines += [f"    {100 * c / total:5.1f} %  {f}" for f, c in incl.most_common(top + 8)]
    return lines


# ----------------------------------------------------------------------------- driver

def _baseline_tree(rev: str, folder: Path) -> str:
    """PYTHONPATH entries that put the messaging of git revision ``rev`` in front: the whole
    arm_rostools package and arm_pipeline's node base at ``rev``, the rest of arm_pipeline
    (codecs, stage protocol) as in the working tree, so that only the messaging differs."""
    for path in BASELINE_TREES:
        archive = subprocess.run(["git", "-C", str(ROOT), "archive", rev, path],
                                 capture_output=True, check=True).stdout
        subprocess.run(["tar", "-x", "-C", str(folder)], input=archive, check=True)
    for path in BASELINE_FILES:
        package = Path(path).parts[:3]  # ros_ws/src/<package>
        target = folder.joinpath(*package)
        if not target.exists():
            shutil.copytree(ROOT.joinpath(*package), target,
                            ignore=shutil.ignore_patterns("__pycache__", "*.egg-info"))
        text = subprocess.run(["git", "-C", str(ROOT), "show", f"{rev}:{path}"],
                              capture_output=True, check=True).stdout
        (folder / path).write_bytes(text)
    packages = dict.fromkeys(Path(p).parts[:3] for p in (*BASELINE_TREES, *BASELINE_FILES))
    return os.pathsep.join(str(folder.joinpath(*p)) for p in packages)


def _spawn(variant: str, rate: float, args, pythonpath: str | None, profile: Path | None,
           log, keep: Path | None = None) -> dict:
    env = dict(os.environ)
    if pythonpath:
        env["PYTHONPATH"] = os.pathsep.join(
            p for p in (pythonpath, env.get("PYTHONPATH", "")) if p)
    cmd = [sys.executable, str(Path(__file__).resolve()), "--one", variant, "--rate", str(rate),
           "--seconds", str(args.seconds), "--profile-seconds", str(args.profile_seconds),
           *(["--native"] if args.native else [])]
    if profile is not None:
        cmd += ["--profile", str(profile)]
    if keep is not None:
        cmd += ["--keep", str(keep)]
    with tempfile.NamedTemporaryFile("r", suffix=".json") as out:
        cmd += ["--json", out.name]
        proc = subprocess.run(cmd, env=env, stdout=log, stderr=log, timeout=3600)
        text = Path(out.name).read_text()
    if proc.returncode != 0 or not text:
        return {"variant": variant, "rate": rate, "error": f"exit {proc.returncode}"}
    return json.loads(text)


def _line(r: dict) -> str:
    if "error" in r:
        return f"  {r['variant']:<9} rate {r['rate']:g}: FAILED ({r['error']}; see the log)"
    cpu = ", ".join(f"{k} {v:.0f} %" for k, v in sorted(r["cpu"].items()))
    state = "OK" if not r["problems"] else "FAILED: " + "; ".join(r["problems"])
    return (f"  {r['variant']:<9} rate {r['rate']:g}: RTF {r['rtf']:.2f}, drops {r['drops']}, "
            f"wall {r['wall_s']:.1f} s (streaming {r['streaming_s']:.1f} s for "
            f"{r['sample_s']:.1f} s of samples, longest stall {r['stall_s']:.2f} s); CPU {cpu}; "
            f"{state}")


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=60.0,
                        help="cut the sample to its first S seconds (default: all 60 s)")
    parser.add_argument("--rate", type=float, nargs="+", default=[1.0],
                        help="playback rate(s) (default 1)")
    parser.add_argument("--repeat", type=int, default=1, help="runs per variant and rate")
    parser.add_argument("--real", action="store_true", help="also the real IK stage")
    parser.add_argument("--baseline", metavar="REV",
                        help="also the stand-in with the messaging packages of git REV")
    parser.add_argument("--no-standin", action="store_true", help=argparse.SUPPRESS)
    parser.add_argument("--profile", type=Path, metavar="DIR",
                        help="py-spy each process during streaming (first repeat, first rate)")
    parser.add_argument("--profile-seconds", type=float, default=15.0)
    parser.add_argument("--native", action="store_true",
                        help="py-spy --native (C/C++ frames too; pauses the process per sample)")
    parser.add_argument("--log", type=Path, help="node output of every run (default: a "
                                                 "temporary file, printed on failure)")
    parser.add_argument("--keep", type=Path, metavar="DIR",
                        help="keep the recorded bags under DIR (<variant>_rate<R>_<k>)")
    parser.add_argument("--one", help=argparse.SUPPRESS)
    parser.add_argument("--json", type=Path, help=argparse.SUPPRESS)
    args = parser.parse_args()

    if args.one:
        result = run_one(args.one, args.rate[0], args.seconds, args.profile,
                         args.profile_seconds, args.native, args.keep)
        args.json.write_text(json.dumps(result))
        return 0

    variants: list[tuple[str, str | None]] = []
    with tempfile.TemporaryDirectory(prefix="bench_live_base_") as tmp:
        if args.baseline:
            variants.append(("baseline", _baseline_tree(args.baseline, Path(tmp))))
        if not args.no_standin:
            variants.append(("standin", None))
        if args.real:
            variants.append(("real", None))
        log_path = args.log or Path(tmp) / "nodes.log"
        print(f"live graph on {args.seconds:g} s of {SAMPLE.name}, rates {args.rate}, "
              f"{args.repeat} repeat(s), variants {[v for v, _ in variants]}"
              + (f" (baseline: messaging packages at {args.baseline})" if args.baseline else ""),
              flush=True)
        print(f"stand-in stage, in-process cost per sample (decode, build, serialize): "
              f"{stage_cost_us():.0f} us", flush=True)
        results: list[dict] = []
        with open(log_path, "w") as log:
            for k in range(args.repeat):
                for rate in args.rate:
                    for variant, pythonpath in variants:
                        profile = None
                        if args.profile is not None and k == 0 and rate == args.rate[0]:
                            profile = args.profile / f"{variant}_rate{rate:g}"
                        keep = None
                        if args.keep is not None:
                            args.keep.mkdir(parents=True, exist_ok=True)
                            keep = args.keep / f"{variant}_rate{rate:g}_{k}"
                        r = _spawn(variant, rate, args, pythonpath, profile, log, keep)
                        results.append(r)
                        print(_line(r), flush=True)
                        if profile is not None:
                            for role in ("player", "stage", "recorder"):
                                print(f"  profile of the {role} ({variant}, rate {rate:g}):")
                                print("\n".join(profile_report(profile / f"{role}.txt")))
        failed = [r for r in results if "error" in r or r.get("problems")]
        if failed and args.log is None:
            print("node output of the runs:\n" + log_path.read_text()[-20000:])
    print("summary (min-max over repeats):")
    for rate in args.rate:
        ref = None
        for variant, _ in variants:
            runs = [r for r in results if r["variant"] == variant and r["rate"] == rate]
            rs = [r for r in runs if "error" not in r and not r["problems"]]
            bad = len(runs) - len(rs)
            if not rs:
                print(f"  rate {rate:g} {variant:<9} every run failed")
                continue
            rtf = [r["rtf"] for r in rs]
            drops = [r["drops"] for r in rs]
            cpu = {role: [r["cpu"].get(role, float("nan")) for r in rs]
                   for role in ("player", "stage", "recorder", "arm run")}
            print(f"  rate {rate:g} {variant:<9} RTF {min(rtf):.2f}-{max(rtf):.2f} "
                  f"(median {np.median(rtf):.2f}), drops {min(drops)}-{max(drops)}, "
                  f"wall {min(r['wall_s'] for r in rs):.1f}-{max(r['wall_s'] for r in rs):.1f} s"
                  f"; CPU " + ", ".join(f"{k} {min(v):.0f}-{max(v):.0f} %"
                                        for k, v in cpu.items())
                  + (f"; {bad} failed run(s) left out" if bad else ""))
            if variant == "baseline":
                ref = runs
            elif variant == "standin" and ref:
                pairs = [s["rtf"] / b["rtf"] for b, s in zip(ref, runs)
                         if "error" not in b and "error" not in s and b["rtf"]]
                print(f"  rate {rate:g} standin / baseline RTF ratio per repeat: "
                      + ", ".join(f"{p:.2f}" for p in pairs))
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
