#!/usr/bin/env python3
"""Checks docker/Dockerfile without a Docker engine (none can pull base images here).

1. Parses the Dockerfile (line continuations, stages, instructions) and checks: the build
   stage builds the dependencies from Cargo.toml and Cargo.lock alone before it copies any
   source; `.dockerignore` keeps target/ out of the build context; the final stage runs as a
   non-root USER.
2. Replays the build stage outside a container: in an empty directory standing in for its
   WORKDIR it copies what each COPY names from the repository and runs each RUN with sh, in
   order, so the exact build commands of the image (the stub dependency build, then
   `cargo build --release --locked`) are run as written; then checks that the binary the
   final stage copies exists and runs.

Usage: scripts/check_dockerfile.py [--parse-only]
"""

import os
import shlex
import shutil
import subprocess
import sys
import tempfile

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def instructions(path):
    """(line, INSTRUCTION, argument text) for each instruction, continuations joined."""
    out, buf, start = [], "", 0
    with open(path) as f:
        for n, raw in enumerate(f, 1):
            line = raw.rstrip("\n")
            if not buf and (not line.strip() or line.lstrip().startswith("#")):
                continue
            if not buf:
                start = n
            if line.endswith("\\"):
                buf += line[:-1] + " "
                continue
            buf += line
            word, _, rest = buf.strip().partition(" ")
            out.append((start, word.upper(), rest.strip()))
            buf = ""
    return out


def stages(instrs):
    """Lists of instructions per stage, each starting with its FROM."""
    result = []
    for ins in instrs:
        if ins[1] == "FROM":
            result.append([ins])
        elif result:
            result[-1].append(ins)
    return result


def fail(msg):
    print(f"check_dockerfile: {msg}", file=sys.stderr)
    sys.exit(1)


def check_structure(build, final):
    copies_before_build = []
    for _, word, arg in build:
        if word == "COPY":
            copies_before_build.extend(shlex.split(arg)[:-1])
        if word == "RUN" and "cargo build" in arg:
            break
    else:
        fail("the build stage never runs cargo build")
    if sorted(copies_before_build) != ["Cargo.lock", "Cargo.toml"]:
        fail(f"the first cargo build must see only Cargo.toml and Cargo.lock, it sees {copies_before_build}")
    users = [arg for _, word, arg in final if word == "USER"]
    if not users or users[-1].split(":")[0] in ("root", "0"):
        fail("the final stage must switch to a non-root USER")
    ignore = os.path.join(ROOT, ".dockerignore")
    if not os.path.exists(ignore):
        fail(".dockerignore is missing")
    patterns = [l.strip().rstrip("/") for l in open(ignore) if l.strip() and not l.startswith("#")]
    if "target" not in patterns:
        fail(".dockerignore must exclude target/")
    print(f"check_dockerfile: structure ok (dependency layer, .dockerignore, USER {users[-1]})")


def copy(args, wd):
    """Docker's COPY: a directory's contents go into the destination; a file goes into it when
    it is a directory (ends in /, is ., or several sources are given), else becomes it."""
    *srcs, dest = args
    target = os.path.normpath(os.path.join(wd, dest))
    into_dir = dest.endswith("/") or dest == "." or len(srcs) > 1
    for src in srcs:
        s = os.path.join(ROOT, src)
        if os.path.isdir(s):
            shutil.copytree(s, target, dirs_exist_ok=True)
        elif into_dir:
            os.makedirs(target, exist_ok=True)
            shutil.copy2(s, os.path.join(target, os.path.basename(src)))
        else:
            os.makedirs(os.path.dirname(target), exist_ok=True)
            shutil.copy2(s, target)


def replay_build(build, final):
    work = tempfile.mkdtemp(prefix="coaxsim-docker-")
    try:
        wd = work
        for line, word, arg in build[1:]:
            if word == "WORKDIR":
                wd = os.path.join(work, arg.lstrip("/"))
                os.makedirs(wd, exist_ok=True)
            elif word == "COPY":
                copy(shlex.split(arg), wd)
            elif word == "RUN":
                print(f"check_dockerfile: line {line}: RUN {arg}", flush=True)
                r = subprocess.run(["sh", "-c", arg], cwd=wd)
                if r.returncode != 0:
                    fail(f"line {line}: RUN exited with {r.returncode}")
        for _, word, arg in final:
            if word == "COPY" and arg.startswith("--from="):
                src = shlex.split(arg)[1]
                path = os.path.join(work, src.lstrip("/"))
                if not os.path.isfile(path):
                    fail(f"the final stage copies {src}, which the build did not produce")
                v = subprocess.run([path, "--version"], capture_output=True, text=True)
                if v.returncode != 0:
                    fail(f"{src} --version failed")
                print(f"check_dockerfile: build stage ok, {src}: {v.stdout.strip()}")
    finally:
        shutil.rmtree(work, ignore_errors=True)


def main():
    instrs = instructions(os.path.join(ROOT, "docker", "Dockerfile"))
    st = stages(instrs)
    if len(st) < 2:
        fail("expected a build stage and a runtime stage")
    check_structure(st[0], st[-1])
    if "--parse-only" not in sys.argv:
        replay_build(st[0], st[-1])


if __name__ == "__main__":
    main()
