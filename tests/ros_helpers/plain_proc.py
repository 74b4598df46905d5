"""Test helper process without ROS (fast to start), for launcher mechanics.

--say-out TEXT / --say-err TEXT   print a line on stdout / stderr at start
--ignore SIGINT,SIGTERM           ignore these signals (to exercise escalation)
--exit-after S --code N           exit with code N after S seconds
--child                           spawn a grandchild (same process group) that sleeps; its pid
                                  is printed as "child pid N"
--linger S                        on SIGINT, wait S seconds before exiting
--log FILE NAME                   append "NAME interrupted T" and "NAME exits T" to FILE
                                  (T = time.monotonic(), one clock for every process)
Prints "ready" then sleeps until a signal ends it.
"""

import argparse
import signal
import subprocess
import sys
import time


def _log(args, event: str) -> None:
    if args.log:
        with open(args.log[0], "a") as f:
            f.write(f"{args.log[1]} {event} {time.monotonic()!r}\n")


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--say-out")
    ap.add_argument("--say-err")
    ap.add_argument("--ignore", default="")
    ap.add_argument("--exit-after", type=float)
    ap.add_argument("--code", type=int, default=0)
    ap.add_argument("--child", action="store_true")
    ap.add_argument("--linger", type=float, default=0.0)
    ap.add_argument("--log", nargs=2)
    args, _ = ap.parse_known_args()  # ignores --ros-args ...
    try:
        for name in filter(None, args.ignore.split(",")):
            signal.signal(getattr(signal, name), signal.SIG_IGN)
        if args.say_out:
            print(args.say_out, flush=True)
        if args.say_err:
            print(args.say_err, file=sys.stderr, flush=True)
        if args.child:
            child = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(600)"])
            print(f"child pid {child.pid}", flush=True)
        print("ready", flush=True)
        start = time.monotonic()
        while args.exit_after is None or time.monotonic() - start < args.exit_after:
            time.sleep(0.02)
    except KeyboardInterrupt:
        print("interrupted", flush=True)
        _log(args, "interrupted")
        time.sleep(args.linger)
        _log(args, "exits")
        return 0
    return args.code


if __name__ == "__main__":
    sys.exit(main())
