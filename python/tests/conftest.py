"""Fixtures of the datnav Python tests (run by ctest as python_module).

Two small built-in rooms (datnav make-scene), a test episode file and a state
cache at 48 px, made once per session with the datnav CLI named by $DATNAV.
"""
import os
import subprocess

import pytest

DATNAV = os.environ.get("DATNAV", "datnav")
SIZE = 48


def run_cli(*args, check=True):
    """Runs the datnav CLI; returns the CompletedProcess (text)."""
    result = subprocess.run([DATNAV, *map(str, args)], capture_output=True, text=True)
    if check and result.returncode != 0:
        raise AssertionError("datnav %s failed: %s" % (" ".join(map(str, args)), result.stderr))
    return result


@pytest.fixture(scope="session")
def data(tmp_path_factory):
    root = tmp_path_factory.mktemp("datnav")
    scenes = root / "scenes"
    run_cli("make-scene", "--out", scenes / "living_room_22")
    run_cli("make-scene", "--out", scenes / "living_room_24", "--width", 5, "--depth", 7)
    episodes = root / "test.json.gz"
    run_cli("gen-episodes", "--scenes", scenes, "--split", "test", "--per-type", 8, "--seed", 4,
            "--out", episodes)
    cache = root / "cache"
    run_cli("cache", "--scenes", scenes, "--out", cache, "--size", SIZE, "--device", "cpu",
            "--jobs", 1, "--quiet")
    return {"root": root, "scenes": scenes, "episodes": episodes, "cache": cache, "size": SIZE}
