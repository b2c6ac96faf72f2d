"""The Ray executor against a real local head (`ray start --head` on a free loopback port, 2 CPUs),
started and stopped (SIGTERM) by the test: its reports equal the local executor's byte for byte,
run timing aside. Skips without the [cluster] extra; .ci/run installs it."""

from __future__ import annotations

import json
import os
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import pytest

pytest.importorskip("ray", reason="Ray is not installed (the [cluster] extra: pip install -e \".[cluster]\")")

from app.sweep_ray import LOOPBACK_VARIABLE  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]
BIN = Path(sys.executable).parent
SPEC = """
name = "ray"
relations = ["right_of", "between"]
repetitions = 2
seeds = [0]
[configurations]
default = {{}}
gate_99 = {{ planning.gate = 0.99 }}
[[data]]
file = "{demos}"
"""


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


@pytest.fixture(scope="module")
def head():
    """A Ray head of this test's own on 127.0.0.1; every Ray process it started ends with it."""
    port = _free_port()
    temp = tempfile.mkdtemp(prefix="st-ray-", dir="/tmp")  # short: Ray's socket paths must fit 107 bytes
    env = os.environ | {"RAY_USAGE_STATS_ENABLED": "0", LOOPBACK_VARIABLE: "0"}
    log = open(Path(temp) / "head.log", "w")
    process = subprocess.Popen([str(BIN / "ray"), "start", "--head", "--block", "--port", str(port), "--node-ip-address",
                                "127.0.0.1", "--num-cpus", "2", "--include-dashboard", "false", "--disable-usage-stats",
                                "--temp-dir", temp], stdout=log, stderr=subprocess.STDOUT, env=env)
    try:
        deadline = time.monotonic() + 90
        while "Ray runtime started" not in (Path(temp) / "head.log").read_text(errors="replace"):
            assert process.poll() is None, (Path(temp) / "head.log").read_text(errors="replace")[-2000:]
            assert time.monotonic() < deadline, "the Ray head did not start in 90 s"
            time.sleep(0.5)
        yield f"127.0.0.1:{port}"
    finally:
        process.send_signal(signal.SIGTERM)
        try:
            process.wait(60)
        except subprocess.TimeoutExpired:
            process.kill()
            process.wait()
        log.close()
        shutil.rmtree(temp, ignore_errors=True)


def _sweep(spec: Path, out: Path, *where: str) -> None:
    done = subprocess.run([str(BIN / "spatial-teach"), "sweep", str(spec), "--out", str(out), "--no-plots", *where],
                          capture_output=True, text=True, timeout=600, env=os.environ | {"RAY_USAGE_STATS_ENABLED": "0"})
    assert done.returncode == 0, done.stderr[-3000:] + done.stdout[-2000:]


def _without_run(path: Path) -> bytes:
    """The report's bytes with its "run" section (timing, workers) cut out, as written."""
    report = json.loads(path.read_bytes())
    report.pop("run")
    return json.dumps(report, separators=(",", ":")).encode()


def test_ray_and_local_processes_give_byte_identical_reports(head, tmp_path):
    spec = tmp_path / "ray.toml"
    spec.write_text(SPEC.format(demos=ROOT / "data" / "demos.jsonl"))
    _sweep(spec, tmp_path / "local", "--workers", "1")
    _sweep(spec, tmp_path / "ray", "--ray", head)
    local = sorted((tmp_path / "local" / "cells").glob("*/report.json"))
    remote = sorted((tmp_path / "ray" / "cells").glob("*/report.json"))
    assert len(local) == 2 and [p.parent.name for p in local] == [p.parent.name for p in remote]
    for a, b in zip(local, remote):
        assert _without_run(a) == _without_run(b)
        # the bytes as written agree up to the run section, which json.dumps puts last
        assert a.read_bytes().split(b',"run":')[0] == b.read_bytes().split(b',"run":')[0]
    strip = lambda p: [line.rsplit(",", 3)[0] for line in p.read_text().splitlines()]  # noqa: E731 - plan time, key, error
    assert strip(tmp_path / "local" / "results.csv") == strip(tmp_path / "ray" / "results.csv")
