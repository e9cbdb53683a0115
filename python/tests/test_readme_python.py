"""The README's Python snippets for the package, each run as written (from the top directory,
as a reader would), with what they print checked."""
import re
import subprocess
import sys

import numpy as np

from conftest import ROOT

README = (ROOT / "README.md").read_text()
SNIPPETS = [b for b in re.findall(r"```python\n(.*?)```", README, re.S) if "import coaxsim" in b]


def run(code):
    r = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stdout + r.stderr
    return r.stdout


def test_there_are_three_snippets():
    assert len(SNIPPETS) == 3
    assert "Vehicle" in SNIPPETS[0] and "coaxsim.gym" in SNIPPETS[1] and "coaxsim.ray" in SNIPPETS[2]


def test_fly_your_own_controller_and_plot_it():
    out = run(SNIPPETS[0])
    pos = np.array([float(x) for x in out.strip().strip("[]").split()])
    np.testing.assert_allclose(pos, [8.0, 0.0, -7.0], atol=0.3)
    assert (ROOT / "out" / "track.png").stat().st_size > 10_000


def test_the_gymnasium_snippet():
    out = run(SNIPPETS[1])
    assert float(re.search(r"return (-?[\d.]+)", out).group(1)) > 5.0


def test_the_ray_snippet_prints_the_cli_envelope(coaxsim_bin, tmp_path):
    out = run(SNIPPETS[2])
    subprocess.run([coaxsim_bin, "sweep", "--kinds", "force-x,torque", "--durations", "0.1,0.5,1.5", "--horizon", "12",
                    "--out", str(tmp_path)], check=True, capture_output=True)
    assert out == (tmp_path / "envelope.csv").read_text() + "\n"
