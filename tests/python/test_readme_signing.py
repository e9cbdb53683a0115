"""The pymavlink signing snippet of docs/security.md, run exactly as written (only the port changed)
against a daemon with the README's passphrase."""
import re
import subprocess
import sys

from conftest import ROOT, Daemon


def snippet():
    text = (ROOT / "docs" / "security.md").read_text()
    m = re.search(r"<!-- signing-snippet:.*?-->\s*```python\n(.*?)```", text, re.S)
    assert m, "the README's signing snippet"
    return "\n".join(line[2:] if line.startswith("  ") else line for line in m.group(1).splitlines())


def test_the_readme_signing_snippet_arms_the_vehicle():
    d = Daemon("--signing-passphrase", "correct-horse")
    try:
        code = snippet().replace("tcp:127.0.0.1:5760", f"tcp:127.0.0.1:{d.port}")
        assert code.count(f"{d.port}") == 1
        r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
        assert r.returncode == 0, r.stderr
        assert "arm: 0" in r.stdout, r.stdout + r.stderr
    finally:
        d.stop()
