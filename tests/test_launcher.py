"""Graph launcher (arm_rostools.launch, `arm launch`): graph files, process handling, exits.

Most process-handling tests use tests/ros_helpers/plain_proc.py (no rclpy, starts in ~50 ms);
the crash test uses real ROS nodes.
"""

import os
import re
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest
import yaml

from arm_rostools.errors import GraphError, RosToolsError
from arm_rostools.launch import (
    EXIT_INTERRUPTED,
    EXIT_NODE_FAILED,
    Graph,
    NodeSpec,
    default_sink,
    launch,
)
from arm_rostools.ros_env import DomainLease

HELPERS = Path(__file__).parent / "ros_helpers"
PLAIN = str(HELPERS / "plain_proc.py")


class Sink:
    """Collects (node, stream, line) from a graph run."""

    def __init__(self):
        self.lines = []
        self.cond = threading.Condition()

    def __call__(self, name, stream, line):
        with self.cond:
            self.lines.append((name, stream, line))
            self.cond.notify_all()

    def wait_line(self, name, text, timeout=20.0):
        deadline = time.monotonic() + timeout
        with self.cond:
            while not any(n == name and text in line for n, _, line in self.lines):
                left = deadline - time.monotonic()
                assert left > 0, f"no line {text!r} from {name!r}; got {self.lines}"
                self.cond.wait(left)

    def of(self, name):
        return [line for n, _, line in self.lines if n == name]


def gone(pid):
    """True if pid no longer exists (not even as a zombie)."""
    return not Path(f"/proc/{pid}").exists()


def not_running(pid):
    """Gone, or a zombie (exited; reaping is its parent's business: here, after the launcher
    was killed, init's)."""
    try:
        stat = Path(f"/proc/{pid}/stat").read_text()
    except OSError:
        return True
    return stat[stat.rfind(")") + 2:].startswith("Z")


def wait_gone(pids, timeout=15.0, check=gone):
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline and not all(check(p) for p in pids):
        time.sleep(0.05)
    return [p for p in pids if not check(p)]


def started_pids(lines):
    return {m.group(1): int(m.group(2)) for m in
            (re.search(r"started '(\w+)' \(pid (\d+)\)", line) for line in lines) if m}


# --------------------------------------------------------------------------------------------
# Graph description


GRAPH_YAML = """\
name: demo
env: {GRAPH_VAR: "1"}
nodes:
  - name: talker
    script: ros_helpers/token_talker.py
    namespace: demo
    args: [--flag, 3]
    parameters:
      token: abc
      rate_hz: 20
      names: [a, b]
      gains: [1, 2.5]
      nested: {x: true}
    remappings: {/test/joint_states: /demo/js}
    env: {TOKEN: xyz}
  - name: relay
    function: arm_rostools.launch.child:run_node
    parameters: [params.yaml, {k: 1}]
    remappings: ["/test/relayed:=/demo/out"]
    on_exit: shutdown
"""


def _write_graph(tmp_path, text=GRAPH_YAML):
    (tmp_path / "ros_helpers").mkdir(exist_ok=True)
    (tmp_path / "ros_helpers" / "token_talker.py").write_text("# stub\n")
    (tmp_path / "params.yaml").write_text("/**:\n  ros__parameters: {k: 2}\n")
    path = tmp_path / "graph.yaml"
    path.write_text(text)
    return path


def test_yaml_graph_equals_python_graph_and_builds_commands(tmp_path):
    path = _write_graph(tmp_path)
    from_file = Graph.from_yaml(path)
    in_python = Graph(name="demo", env={"GRAPH_VAR": "1"}, base_dir=tmp_path, nodes=[
        NodeSpec("talker", script="ros_helpers/token_talker.py", namespace="demo",
                 args=["--flag", 3],
                 parameters={"token": "abc", "rate_hz": 20, "names": ["a", "b"],
                             "gains": [1, 2.5], "nested": {"x": True}},
                 remappings={"/test/joint_states": "/demo/js"}, env={"TOKEN": "xyz"}),
        NodeSpec("relay", function="arm_rostools.launch.child:run_node",
                 parameters=["params.yaml", {"k": 1}], remappings=["/test/relayed:=/demo/out"],
                 on_exit="shutdown"),
    ])
    in_python.validate()
    assert from_file.nodes == in_python.nodes
    assert from_file.name == "demo" and from_file.env == {"GRAPH_VAR": "1"}
    talker = from_file.node("talker")
    assert talker.script == str((tmp_path / "ros_helpers" / "token_talker.py").resolve())
    assert talker.namespace == "/demo"
    assert talker.parameters[0]["gains"] == [1.0, 2.5]  # one ROS type: double array

    params_dir = tmp_path / "p"
    params_dir.mkdir()
    cmd = from_file.command("talker", params_dir)
    assert cmd[:6] == [sys.executable, "-m", "arm_rostools.launch", "--run-node", "script",
                       talker.script]
    ros = cmd.index("--ros-args")
    assert cmd[6:ros] == ["--flag", "3"]
    assert cmd[ros:ros + 7] == ["--ros-args", "-r", "__node:=talker", "-r", "__ns:=/demo",
                                "-r", "/test/joint_states:=/demo/js"]
    params_file = Path(cmd[cmd.index("--params-file") + 1])
    assert yaml.safe_load(params_file.read_text()) == {"/**": {"ros__parameters": {
        "token": "abc", "rate_hz": 20, "names": ["a", "b"], "gains": [1.0, 2.5],
        "nested": {"x": True}}}}

    cmd = from_file.command("relay", params_dir)
    assert cmd[4:6] == ["function", "arm_rostools.launch.child:run_node"]
    files = [cmd[i + 1] for i, a in enumerate(cmd) if a == "--params-file"]
    assert files[0] == str(tmp_path / "params.yaml")
    assert yaml.safe_load(Path(files[1]).read_text()) == {"/**": {"ros__parameters": {"k": 1}}}
    assert "/test/relayed:=/demo/out" in cmd


BAD_GRAPHS = [
    ("", "empty graph file"),
    ("nodes: [\n", "line 2, column 1: invalid YAML"),
    ("- a\n- b\n", "a graph is a mapping with a 'nodes' list, got a list"),
    ("name: x\n", "'nodes' must be a non-empty list"),
    ("nodes: []\n", "'nodes' must be a non-empty list"),
    ("nodes: [3]\n", "node 1: a node is a mapping, got int 3"),
    ("nodes:\n  - module: os\n", "node 1: missing 'name'"),
    ("nodes:\n  - {name: a, module: os, colour: red}\n", "node 'a': unknown key 'colour'"),
    ("nodes:\n  - {name: 9a, module: os}\n", "node name '9a' is not a valid ROS node name"),
    ("nodes:\n  - {name: a}\n", "node 'a': nothing to run"),
    ("nodes:\n  - {name: a, module: os, script: x.py}\n", "give only one of"),
    ("nodes:\n  - {name: a, module: no_such_pkg_xyz.node}\n",
     "Python package 'no_such_pkg_xyz' not found"),
    ("nodes:\n  - {name: a, module: 'os.path;rm'}\n", "is not a Python module name"),
    ("nodes:\n  - {name: a, function: os.path}\n", "must look like 'package.module:function'"),
    ("nodes:\n  - {name: a, script: missing.py}\n", "script 'missing.py' not found"),
    ("nodes:\n  - {name: a, executable: no_such_console_script_xyz}\n",
     "executable 'no_such_console_script_xyz' not found"),
    ("nodes:\n  - {name: a, module: os}\n  - {name: a, module: os}\n",
     "node 'a': duplicate node name"),
    ("nodes:\n  - {name: a, module: os, on_exit: restart}\n", "on_exit must be one of"),
    ("nodes:\n  - {name: a, module: os, parameters: {p: []}}\n",
     "parameter 'p': an empty list has no ROS parameter type"),
    ("nodes:\n  - {name: a, module: os, parameters: {p: [1, x]}}\n",
     "a list parameter needs elements of one type"),
    ("nodes:\n  - {name: a, module: os, parameters: {p: null}}\n", "unsupported value null"),
    ("nodes:\n  - {name: a, module: os, parameters: [nofile.yaml]}\n",
     "params file 'nofile.yaml' not found"),
    ("nodes:\n  - {name: a, module: os, remappings: [a-b]}\n", "must be 'from:=to'"),
    ("nodes:\n  - {name: a, module: os, remappings: {'in put': x}}\n", "invalid name 'in put'"),
    ("nodes:\n  - {name: a, module: os, namespace: '/a b'}\n", "is not a valid ROS namespace"),
    ("nodes:\n  - {name: a, module: os, args: [[1]]}\n", "must be a string or a number"),
    ("nodes:\n  - {name: a, module: os, env: {X: [1]}}\n", "variable 'X' must be a scalar"),
    ("nodes:\n  - {name: a, module: os, package: p}\n", "'package' only goes with 'executable'"),
]


@pytest.mark.parametrize("text,problem", BAD_GRAPHS, ids=[p for _, p in BAD_GRAPHS])
def test_bad_graph_file_is_one_line_error_naming_file(tmp_path, text, problem):
    path = tmp_path / "bad_graph.yaml"
    path.write_text(text)
    with pytest.raises(GraphError) as info:
        Graph.from_yaml(path)
    message = str(info.value)
    assert isinstance(info.value, RosToolsError)
    assert "\n" not in message
    assert message.startswith(f"{path}: "), message
    assert problem in message


def test_missing_and_unreadable_graph_files(tmp_path):
    with pytest.raises(GraphError, match=r"nope\.yaml: no such file$"):
        Graph.from_yaml(tmp_path / "nope.yaml")
    with pytest.raises(GraphError, match="is a directory"):
        Graph.from_yaml(tmp_path)
    binary = tmp_path / "bin.yaml"
    binary.write_bytes(b"\xff\xfe\x00nodes")
    with pytest.raises(GraphError, match="not UTF-8"):
        Graph.from_yaml(binary)


@pytest.mark.ros
def test_cli_bad_graph_exits_2_with_one_line(tmp_path):
    path = tmp_path / "bad.yaml"
    path.write_text("nodes:\n  - {name: a, module: os, colour: red}\n")
    res = subprocess.run([sys.executable, "-m", "arm_bringup.cli", "launch", str(path)],
                         capture_output=True, text=True, timeout=60)
    assert res.returncode == 2
    assert res.stderr.count("\n") == 1 and "Traceback" not in res.stderr
    assert res.stderr.startswith(f"arm: error: {path}: node 'a': unknown key 'colour'")
    assert res.stdout == ""


def test_register_adds_launch_subcommand(tmp_path):
    import argparse

    from arm_rostools.cli import launch as cli_launch

    parser = argparse.ArgumentParser(prog="arm")
    cli_launch.register(parser.add_subparsers(dest="command"))
    args = parser.parse_args(["launch", "g.yaml", "--domain-id", "7", "--sigint-timeout", "2"])
    assert args.func is cli_launch.cmd_launch
    assert (args.graph, args.domain_id, args.sigint_timeout) == ("g.yaml", 7, 2.0)
    (tmp_path / "g.yaml").write_text("nodes: 3\n")
    args.graph = str(tmp_path / "g.yaml")
    with pytest.raises(GraphError, match="'nodes' must be a non-empty list"):
        args.func(args)


# --------------------------------------------------------------------------------------------
# Running graphs


def _plain(name, *args, **kw):
    return NodeSpec(name, script=PLAIN, args=list(args), **kw)


@pytest.mark.ros
def test_output_is_forwarded_with_node_prefix(capfd):
    default_sink("talker", "stdout", "hello")
    default_sink("talker", "stderr", "oops")
    out, err = capfd.readouterr()
    assert out == "[talker] hello\n" and err == "[talker] oops\n"

    sink = Sink()
    graph = Graph([_plain("a", "--say-out", "to stdout", "--say-err", "to stderr"),
                   _plain("b", "--say-out", "b here", env={"X": "1"})])
    with DomainLease() as lease:
        run = graph.start(lease.domain_id, sink=sink)
        try:
            sink.wait_line("a", "ready")
            sink.wait_line("b", "ready")
        finally:
            result = run.stop()
    assert ("a", "stdout", "to stdout") in sink.lines
    assert ("a", "stderr", "to stderr") in sink.lines
    assert ("b", "stdout", "b here") in sink.lines
    assert run.output("a", "stderr") == ["to stderr"]
    assert result.ok and result.failed_node is None
    assert result.exit_codes == {"a": 0, "b": 0}  # plain_proc exits 0 on SIGINT
    assert run.processes_alive() == []
    assert all(gone(pid) for pid in run.pids.values())


@pytest.mark.ros
def test_node_environment_is_isolated_and_extended(tmp_path):
    script = tmp_path / "env_dump.py"
    script.write_text("import os\nfor k in ('ROS_DOMAIN_ID', 'ROS_AUTOMATIC_DISCOVERY_RANGE',"
                      " 'GRAPH_VAR', 'NODE_VAR', 'DROPPED'):\n"
                      "    print(k, os.environ.get(k))\n"
                      "print('pgid_is_pid', os.getpgid(0) == os.getpid())\n")
    os.environ["DROPPED"] = "still here"
    try:
        graph = Graph([NodeSpec("dump", script=str(script), on_exit="shutdown",
                                env={"NODE_VAR": "n", "DROPPED": None})],
                      env={"GRAPH_VAR": "g"})
        sink = Sink()
        with DomainLease() as lease:
            run = graph.start(lease.domain_id, sink=sink)
            result = run.wait(timeout=30) or run.stop()
            domain = lease.domain_id
    finally:
        del os.environ["DROPPED"]
    assert result.returncode == 0 and result.reason == "node 'dump' finished"
    assert sink.of("dump") == [f"ROS_DOMAIN_ID {domain}", "ROS_AUTOMATIC_DISCOVERY_RANGE LOCALHOST",
                               "GRAPH_VAR g", "NODE_VAR n", "DROPPED None", "pgid_is_pid True"]


@pytest.mark.ros
def test_crashing_ros_node_stops_the_graph_and_is_named():
    """A ROS node dies with exit code 3: launch() returns non-zero naming it, the talker is
    stopped (by SIGINT, cleanly) and no process is left. The crasher crashes 0.5 s after the
    talker's first message reached it, so the talker is running (spinning, its start line
    printed) however slowly the processes start."""
    sink = Sink()
    graph = Graph(name="crashy", nodes=[
        NodeSpec("talker", script=str(HELPERS / "token_talker.py"),
                 parameters={"token": "t", "rate_hz": 20.0}),
        NodeSpec("crasher", script=str(HELPERS / "crasher.py"),
                 parameters={"crash_after": 0.5, "exit_code": 3,
                             "trigger_topic": "/test/joint_states",
                             "trigger_type": "sensor_msgs/msg/JointState"}),
    ])
    rc = launch(graph, sink=sink)
    assert rc == EXIT_NODE_FAILED
    launch_lines = sink.of("launch")
    assert "node 'crasher' died unexpectedly (exit code 3); stopping the other nodes" \
        in launch_lines
    assert launch_lines[-1] == "graph 'crashy' failed: node 'crasher' died unexpectedly " \
                               "(exit code 3)"
    assert "crasher: crashing now" in sink.of("crasher")
    assert any("token_talker: token='t'" in line for line in sink.of("talker"))  # it ran
    assert not any("still running; sending" in line for line in launch_lines)  # SIGINT sufficed
    pids = started_pids(launch_lines)
    assert set(pids) == {"talker", "crasher"}
    assert all(gone(pid) for pid in pids.values())


@pytest.mark.ros
def test_crash_result_through_graph_run():
    sink = Sink()
    graph = Graph([_plain("steady"), _plain("dies", "--exit-after", "0.3", "--code", "7"),
                   _plain("optional", "--exit-after", "0.1", "--code", "5", on_exit="ignore")])
    with DomainLease() as lease:
        run = graph.start(lease.domain_id, sink=sink)
        result = run.wait(timeout=30)
        if result is None:
            result = run.stop()
    assert result.returncode == EXIT_NODE_FAILED
    assert result.failed_node == "dies"
    assert result.exit_codes == {"steady": 0, "dies": 7, "optional": 5}
    assert "node 'optional' exited (exit code 5); on_exit: ignore" in sink.of("launch")
    assert sink.of("steady")[-1] == "interrupted"  # stopped with SIGINT
    assert run.processes_alive() == []


@pytest.mark.ros
def test_stop_escalates_sigint_sigterm_sigkill():
    graph = Graph([_plain("polite"), _plain("deaf_int", "--ignore", "SIGINT"),
                   _plain("deaf_both", "--ignore", "SIGINT,SIGTERM")])
    sink = Sink()
    with DomainLease() as lease:
        run = graph.start(lease.domain_id, sink=sink, sigint_timeout=0.5, sigterm_timeout=0.5)
        for name in ("polite", "deaf_int", "deaf_both"):
            sink.wait_line(name, "ready")
        result = run.stop()
    assert result.ok  # a requested stop is not a failure, even when it needed SIGKILL
    assert result.escalated == {"deaf_int": "SIGTERM", "deaf_both": "SIGKILL"}
    assert result.exit_codes == {"polite": 0, "deaf_int": -signal.SIGTERM,
                                 "deaf_both": -signal.SIGKILL}
    assert run.processes_alive() == []


@pytest.mark.ros
def test_stop_last_nodes_are_stopped_after_the_others_exited(tmp_path):
    """A recorder (``stop_last``) gets its SIGINT only once the publishers have exited, so
    their last samples reach it; the others are still stopped all at once."""
    log = tmp_path / "events.log"
    graph = Graph([_plain("stage_a", "--linger", "0.4", "--log", str(log), "stage_a"),
                   _plain("stage_b", "--log", str(log), "stage_b"),
                   _plain("recorder", "--log", str(log), "recorder", stop_last=True)])
    sink = Sink()
    with DomainLease() as lease:
        run = graph.start(lease.domain_id, sink=sink)
        for name in ("stage_a", "stage_b", "recorder"):
            sink.wait_line(name, "ready")
        result = run.stop()
    assert result.ok and result.exit_codes == {"stage_a": 0, "stage_b": 0, "recorder": 0}
    events = {" ".join(line.split()[:2]): float(line.split()[2])
              for line in log.read_text().splitlines()}
    assert events["recorder interrupted"] > events["stage_a exits"]  # after the lingering one
    assert events["stage_b interrupted"] < events["stage_a exits"]  # the others together


@pytest.mark.ros
def test_process_groups_are_swept():
    """Grandchildren die with their node: on stop, and when the node exits by itself."""
    sink = Sink()
    graph = Graph([_plain("parent", "--child"),
                   _plain("quitter", "--child", "--exit-after", "0.5", on_exit="ignore")])
    with DomainLease() as lease:
        run = graph.start(lease.domain_id, sink=sink)
        sink.wait_line("parent", "ready")
        sink.wait_line("quitter", "ready")
        children = {name: int(next(line.split()[-1] for line in sink.of(name)
                                   if line.startswith("child pid")))
                    for name in ("parent", "quitter")}
        # the quitter exits on its own; its orphaned child must not survive it (once killed,
        # the orphan is init's to reap: a zombie counts as ended)
        assert wait_gone([run.pids["quitter"]]) == []
        assert wait_gone([children["quitter"]], check=not_running) == []
        assert run.running
        assert not gone(children["parent"])
        run.stop()
    assert wait_gone([children["parent"]], check=not_running) == []
    assert run.processes_alive() == []


@pytest.mark.ros
def test_shutdown_policy_ends_graph_successfully():
    graph = Graph([_plain("worker"), _plain("job", "--exit-after", "0.3", on_exit="shutdown")])
    with DomainLease() as lease:
        run = graph.start(lease.domain_id, sink=Sink())
        result = run.wait(timeout=30) or run.stop()
    assert result.returncode == 0 and result.reason == "node 'job' finished"
    assert result.exit_codes == {"worker": 0, "job": 0}
    assert run.processes_alive() == []


class Lines(list):
    """Output lines of a subprocess, appended by reader threads; :meth:`wait` blocks on a
    condition notified at each new line, so it ends as soon as the line is there."""

    def __init__(self):
        super().__init__()
        self.cond = threading.Condition()

    def add(self, line):
        with self.cond:
            self.append(line)
            self.cond.notify_all()

    def wait(self, predicate, timeout=30.0):
        with self.cond:
            if not self.cond.wait_for(lambda: predicate(self), timeout):
                raise AssertionError(f"timed out; output so far: {list(self)}")


def _launcher_process(tmp_path, nodes_yaml):
    path = tmp_path / "graph.yaml"
    path.write_text(nodes_yaml)
    proc = subprocess.Popen([sys.executable, "-m", "arm_bringup.cli", "launch", str(path),
                             "--sigint-timeout", "3"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    lines = Lines()

    def read(stream):
        for line in stream:
            lines.add(line.rstrip("\n"))

    threads = [threading.Thread(target=read, args=(s,), daemon=True)
               for s in (proc.stdout, proc.stderr)]
    for t in threads:
        t.start()
    return proc, lines, threads


GRAPH_OF_TWO = f"""\
nodes:
  - {{name: one, script: {PLAIN}, args: [--child]}}
  - {{name: two, script: {HELPERS / 'token_talker.py'}}}
"""


@pytest.mark.ros
def test_ctrl_c_of_arm_launch_stops_every_node(tmp_path):
    proc, lines, threads = _launcher_process(tmp_path, GRAPH_OF_TWO)
    try:
        lines.wait(lambda ls: "[one] ready" in ls
                   and any(line.startswith("[two] token_talker") for line in ls))
        proc.send_signal(signal.SIGINT)
        rc = proc.wait(timeout=30)
    finally:
        proc.kill()
        proc.wait()
    for t in threads:
        t.join(timeout=10)
    assert rc == EXIT_INTERRUPTED
    assert "[launch] interrupted: stopping every node (Ctrl-C again to kill)" in lines
    assert "[launch] graph 'graph' stopped: interrupted" in lines
    pids = started_pids(lines)
    child = int(next(line.split()[-1] for line in lines if line.startswith("[one] child pid")))
    assert wait_gone([*pids.values(), child]) == []
    assert re.search(r"ROS_DOMAIN_ID=\d+ \(localhost discovery\)", "\n".join(lines))


@pytest.mark.ros
def test_nodes_do_not_outlive_a_killed_launcher(tmp_path):
    """SIGKILL of the launcher: each node notices its watch pipe closing and interrupts its
    process group (grandchildren included)."""
    proc, lines, threads = _launcher_process(tmp_path, GRAPH_OF_TWO)
    try:
        lines.wait(lambda ls: "[one] ready" in ls
                   and any(line.startswith("[two] token_talker") for line in ls))
        pids = started_pids(lines)
        child = int(next(line.split()[-1] for line in lines
                         if line.startswith("[one] child pid")))
        proc.kill()
        proc.wait(timeout=10)
    finally:
        proc.kill()
        proc.wait()
    assert set(pids) == {"one", "two"}
    # The nodes are children of the killed launcher; once they exit, init reaps them.
    assert wait_gone([*pids.values(), child], timeout=30, check=not_running) == []


# --------------------------------------------------------------------------------------------
# python -m arm_rostools.launch: the command on its own, and the node entry


def _python_m_launch(*args):
    return subprocess.run([sys.executable, "-m", "arm_rostools.launch", *map(str, args)],
                          capture_output=True, text=True, timeout=60)


@pytest.mark.ros
def test_python_m_launch_runs_a_graph_to_its_end(tmp_path):
    path = tmp_path / "graph.yaml"
    path.write_text(f"""\
name: standalone
nodes:
  - {{name: job, script: {PLAIN}, args: [--say-out, hello, --exit-after, 0],
      on_exit: shutdown}}
""")
    res = _python_m_launch(path, "--sigint-timeout", "3")
    assert res.returncode == 0, res.stderr
    assert res.stdout.splitlines() == ["[job] hello", "[job] ready"]
    err = res.stderr.splitlines()
    assert re.fullmatch(r"\[launch\] graph 'standalone': 1 node\(s\), ROS_DOMAIN_ID=\d+ "
                        r"\(localhost discovery\)", err[0])
    # the node was started through the same module's --run-node entry
    assert re.search(r"started 'job' \(pid \d+\): \S+ -m arm_rostools\.launch --run-node "
                     r"script ", "\n".join(err))
    assert err[-1] == "[launch] graph 'standalone' stopped: node 'job' finished"


@pytest.mark.ros
def test_python_m_launch_exit_codes_of_a_failing_node_and_a_bad_graph(tmp_path):
    path = tmp_path / "graph.yaml"
    path.write_text(f"nodes:\n  - {{name: job, script: {PLAIN}, args: [--exit-after, 0, "
                    "--code, 3]}\n")
    res = _python_m_launch(path)
    assert res.returncode == EXIT_NODE_FAILED
    assert res.stderr.splitlines()[-1] == ("[launch] graph 'graph' failed: node 'job' died "
                                           "unexpectedly (exit code 3)")
    path.write_text("nodes:\n  - {name: a, module: os, colour: red}\n")
    res = _python_m_launch(path)
    assert res.returncode == 2 and res.stdout == ""
    assert res.stderr == (f"python -m arm_rostools.launch: error: {path}: node 'a': unknown "
                          "key 'colour' (allowed: args, env, executable, function, module, "
                          "name, namespace, on_exit, package, parameters, remappings, rename, "
                          "script, stop_last)\n")
    res = _python_m_launch("--run-node")
    assert res.returncode == 2
    assert res.stderr.startswith("usage: python -m arm_rostools.launch --run-node KIND TARGET")


@pytest.mark.integration
def test_fail_fast_kills_the_other_nodes_and_interrupts_the_stop_last_ones(tmp_path):
    """Graph.start(fail_fast=True): when a node dies, the others are killed at once (no
    SIGINT grace), while a stop_last node still gets SIGINT and exits by itself."""
    import textwrap

    from arm_rostools.launch import Graph, NodeSpec
    from arm_rostools.ros_env import DomainLease

    waits = tmp_path / "waits.py"
    waits.write_text(textwrap.dedent("""
        import signal, sys, time
        def on_int(*_):
            time.sleep(3.0)  # a long grace: fail_fast must not wait for it
            sys.exit(0)
        signal.signal(signal.SIGINT, on_int)
        print("ready", flush=True)
        while True:
            time.sleep(0.05)
    """))
    last = tmp_path / "last.py"
    last.write_text(textwrap.dedent("""
        import signal, sys, time
        signal.signal(signal.SIGINT, lambda *_: sys.exit(0))
        while True:
            time.sleep(0.05)
    """))
    dies = tmp_path / "dies.py"
    dies.write_text("import sys, time\ntime.sleep(1.0)\nsys.exit(5)\n")
    graph = Graph([NodeSpec("waits", script=str(waits)), NodeSpec("dies", script=str(dies)),
                   NodeSpec("last", script=str(last), stop_last=True)])
    with DomainLease() as lease:
        run = graph.start(lease.domain_id, fail_fast=True)
        result = run.wait(60.0)
        assert result is not None
    assert result.failed_node == "dies"
    assert result.exit_codes["dies"] == 5
    assert result.exit_codes["waits"] == -9  # killed, not interrupted
    assert result.exit_codes["last"] == 0  # interrupted, exited by itself
