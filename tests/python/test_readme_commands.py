"""Every command in the README, run as written: each line of its `sh` blocks (`coaxsim` and
`cargo run --release --` are the binary under test), the daemon's commands started, checked
to be up and stopped; its Python snippets against the vehicle the recipes start from."""
import os
import re
import shlex
import signal
import subprocess
import sys
import time

from conftest import ROOT, coaxsim_bin

README = (ROOT / "README.md").read_text()
# The daemon's commands: they run until stopped.
LONG_RUNNING = {"run", "view"}


def blocks(lang):
    return re.findall(rf"```{lang}\n(.*?)```", README, re.S)


def mavsdk_blocks():
    """The README's MAVSDK snippet (the package's snippets are python/tests/test_readme_python.py's)."""
    return [b for b in blocks("python") if "mavsdk" in b]


def sh_commands():
    """Each command line of the README's sh blocks, without its comment."""
    out = []
    for block in blocks("sh"):
        for line in block.splitlines():
            line = line.split("  #")[0].strip()
            if line and not line.startswith("#"):
                out.append(line)
    return out


def argv(line):
    words = shlex.split(line)
    if words[:4] == ["cargo", "run", "--release", "--"]:
        return [coaxsim_bin()] + words[4:]
    if words[0] == "coaxsim":
        return [coaxsim_bin()] + words[1:]
    return words


def start_vehicle():
    """`coaxsim run` as the recipes start from (5x real time, so the flights are quick)."""
    p = subprocess.Popen([coaxsim_bin(), "run", "--speedup", "5"], cwd=ROOT,
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    time.sleep(1.5)
    assert p.poll() is None, p.stderr.read().decode()
    return p


def stop(p):
    p.send_signal(signal.SIGTERM)
    out, err = p.communicate(timeout=20)
    assert p.returncode == 0, err.decode()
    return out.decode(), err.decode()


def test_the_readme_has_the_commands_this_test_runs():
    cmds = sh_commands()
    assert cmds[0] == "cargo run --release -- run" and cmds[1] == "scripts/test.sh"
    assert any("fly_square.py" in c for c in cmds)
    assert len(mavsdk_blocks()) == 1


def test_every_sh_command_runs_as_written():
    for line in sh_commands():
        if line == "scripts/test.sh" or "fly_square.py" in line:
            continue  # this very run; the flight needs the vehicle (next test)
        cmd = argv(line)
        if cmd[1] in LONG_RUNNING:
            p = subprocess.Popen(cmd, cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE)
            time.sleep(3)
            assert p.poll() is None, f"{line}: exited {p.returncode}: {p.stderr.read().decode()}"
            _, err = stop(p)
            assert "error" not in err.lower().replace("errors", ""), f"{line}: {err}"
        else:
            r = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, timeout=600)
            assert r.returncode == 0, f"{line}: {r.stderr}"


def test_the_python_recipes_fly_the_vehicle():
    p = start_vehicle()
    try:
        square = next(c for c in sh_commands() if "fly_square.py" in c)
        words = shlex.split(square)
        words[0] = sys.executable
        r = subprocess.run(words, cwd=ROOT, capture_output=True, text=True, timeout=300)
        assert r.returncode == 0, r.stdout + r.stderr
        r = subprocess.run([sys.executable, "-c", mavsdk_blocks()[0]], cwd=ROOT,
                           capture_output=True, text=True, timeout=120)
        assert r.returncode == 0 and "armed" in r.stdout, r.stdout + r.stderr
    finally:
        stop(p)
