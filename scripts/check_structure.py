#!/usr/bin/env python3
"""Checks the shape of src/, as docs/ARCHITECTURE.md draws it. Run by .ci/run; exit code 1 on
any of:

- a cycle: two files of src/ that import each other, directly or around a loop (reading every
  `use crate::…`, `use super::…` and, in the binary, `coaxsim::…` outside comments and tests);
- an import from a higher room: each top-level folder of src/ stands on a floor (FLOORS), and a
  file may import only from its own folder or from a folder on a lower floor; inside src/link/
  the same holds for its rooms (LINK_FLOORS);
- a file over MAX_LINES lines (the parameter table and files of tests aside);
- docs/ARCHITECTURE.md out of step with the tree: a path it names that does not exist, or a
  file of src/link/ that its table of rooms does not name in its room's row.

Prints the longest files."""
import glob
import re
import sys

MAX_LINES = 400
# Files exempt from the size limit: the parameter table, and tests kept in files of their own.
SIZE_EXEMPT = {'src/model/params.rs'}
# The crate's floors, bottom up: a folder imports only from folders on lower floors.
FLOORS = {
    'model': 0,
    'control': 1, 'fit': 1,
    'sim': 2,
    'link': 3, 'record': 3,
    'sitl': 4, 'scenario': 4, 'sweep': 4, 'web': 4,
    'daemon': 5,
    'cli': 6,       # the binary's subcommands
    'bench': 7,     # the binary's `coaxsim bench` (prints through cli::out)
    'main': 8, 'lib': 8,
}
# The rooms of src/link/, bottom up (docs/ARCHITECTURE.md, "The MAVLink side").
LINK_FLOORS = {
    'wire': 0,
    'vehicle': 1,
    'pilot': 2,
    'params': 3, 'telemetry': 3, 'mission': 3, 'ftp': 3,
    'command': 4,
    'protocol': 5, 'clock': 5,
}
BINARY = ('main', 'cli', 'bench')

files = sorted(glob.glob('src/**/*.rs', recursive=True))


def modpath(f):
    p = f[4:-3].split('/')
    if p[-1] in ('mod', 'lib', 'main'):
        p = p[:-1] or [p[-1]]
    return tuple(p)


mods = {modpath(f): f for f in files}
# Files included with #[path] (tests kept beside their module) are not modules of their own.
included = set()
for f in files:
    for p in re.findall(r'#\[path\s*=\s*"([^"]+)"\]', open(f).read()):
        included.add(f.rsplit('/', 1)[0] + '/' + p)
edges = {m: set() for m in mods}
for m, f in mods.items():
    if f in included:
        continue
    src = open(f).read()
    src = src.split('#[cfg(test)]')[0]
    src = re.sub(r'//[^\n]*', '', src)
    prefixes = 'crate|super|coaxsim' if m[0] in BINARY else 'crate|super'
    for u in re.findall(r'(?:use\s+|[^\w:])((?:%s)(?:::\w+)+)' % prefixes, src):
        parts = u.split('::')
        if parts[0] == 'crate':
            base = ()
        elif parts[0] == 'coaxsim':
            base = ()
        else:
            base = m if f.endswith(('mod.rs', 'lib.rs')) else m[:-1]
            while parts and parts[0] == 'super':
                parts = parts[1:]
                if base is not m and parts and parts[0] == 'super':
                    base = base[:-1]
            parts = ['x'] + parts
        parts = parts[1:]
        # longest prefix that is a module
        for k in range(len(parts), 0, -1):
            t = tuple(base) + tuple(parts[:k])
            if t in mods and t != m and not (m[:len(t)] == t):
                edges[m].add(t)
                break

problems = []

# Cycles, by Tarjan's strongly connected components.
index = {}
low = {}
st = []
on = set()
sccs = []
counter = [0]
sys.setrecursionlimit(10000)


def sc(v):
    index[v] = low[v] = counter[0]
    counter[0] += 1
    st.append(v)
    on.add(v)
    for w in edges[v]:
        if w not in index:
            sc(w)
            low[v] = min(low[v], low[w])
        elif w in on:
            low[v] = min(low[v], index[w])
    if low[v] == index[v]:
        comp = []
        while True:
            w = st.pop()
            on.discard(w)
            comp.append(w)
            if w == v:
                break
        if len(comp) > 1:
            sccs.append(comp)


for v in mods:
    if v not in index:
        sc(v)
for c in sccs:
    problems.append("CYCLE: " + ", ".join(sorted('::'.join(x) for x in c)))


def room(m):
    """The (floor table, room) a module stands in: its top folder, or its room of link/."""
    if m[0] == 'link' and len(m) > 1:
        return 'link', m[1]
    return 'crate', m[0]


for m, targets in sorted(edges.items()):
    for t in sorted(targets):
        (ka, ra), (kb, rb) = room(m), room(t)
        if m[0] != t[0]:
            ka, ra, kb, rb = 'crate', m[0], 'crate', t[0]
        table = FLOORS if ka == 'crate' else LINK_FLOORS
        if ra == rb:
            continue
        if ra not in table or rb not in table:
            problems.append(f"UNPLACED: {'::'.join(m)} imports {'::'.join(t)}; give "
                            f"{ra if ra not in table else rb} a floor in scripts/check_structure.py")
        elif table[rb] >= table[ra]:
            problems.append(f"UPWARD: {mods[m]} imports {'::'.join(t)} ({rb} is not below {ra})")

# docs/ARCHITECTURE.md names the files as they are.
doc = open('docs/ARCHITECTURE.md').read()
folders = '|'.join(sorted(FLOORS))
for p in sorted(set(re.findall(r'(?<![\w/.])(?:src/)?((?:%s)/[\w/]+\.rs)' % folders, doc))):
    if not glob.glob('src/' + p):
        problems.append(f"STALE DOC: docs/ARCHITECTURE.md names {p}, which is not in src/")
rows = {}
for line in doc.split('\n'):
    m = re.match(r'\| `(\w+)(?:/|\.rs)` \|', line)
    if m:
        rows[m.group(1)] = line
for f in files:
    p = f.split('/')
    if p[1] != 'link' or len(p) < 4 or f in included or p[-1] == 'mod.rs':
        continue
    if p[2] not in rows or f"`{p[3]}`" not in rows[p[2]]:
        problems.append(f"STALE DOC: docs/ARCHITECTURE.md's table of link's rooms does not "
                        f"name {p[3]} in the row of {p[2]}/")
for r in LINK_FLOORS:
    if r not in rows:
        problems.append(f"STALE DOC: docs/ARCHITECTURE.md's table of link's rooms has no row "
                        f"for {r}")

lengths = sorted(((sum(1 for _ in open(f)), f) for f in files), reverse=True)
for n, f in lengths:
    if n > MAX_LINES and f not in SIZE_EXEMPT and f not in included and not f.endswith('_tests.rs'):
        problems.append(f"TOO LONG: {f} has {n} lines (at most {MAX_LINES}): split it along a seam")

print(f"{len(mods)} files, {sum(len(e) for e in edges.values())} imports between them")
print("longest:", ", ".join(f"{f} ({n} lines)" for n, f in lengths[:3]))
for p in problems:
    print(p)
if not problems:
    print("no cycles, no upward imports, no file over", MAX_LINES, "lines")
raise SystemExit(1 if problems else 0)
