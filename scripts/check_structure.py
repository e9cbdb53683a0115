#!/usr/bin/env python3
"""Checks that no two files of src/ import each other, directly or around a loop (reading every
`use crate::…` and `use super::…` outside comments and tests), and lists the longest files.
Exit code 1 on a cycle. Run by .ci/run."""
import glob
import re
import sys
files = glob.glob('src/**/*.rs', recursive=True)
def modpath(f):
    p = f[4:-3].split('/')
    if p[-1] in ('mod','lib','main'): p = p[:-1]
    return tuple(p)
mods = {modpath(f): f for f in files}
edges = {m: set() for m in mods}
for m, f in mods.items():
    src = open(f).read()
    src = src.split('#[cfg(test)]')[0]
    src = re.sub(r'//[^\n]*', '', src)
    for u in re.findall(r'(?:use\s+|[^\w:])((?:crate|super)(?:::\w+)+)', src):
        parts = u.split('::')
        if parts[0] == 'crate': base = ()
        else:
            base = m if f.endswith(('mod.rs','lib.rs')) else m[:-1]
            while parts and parts[0] == 'super':
                parts = parts[1:]
                if base is not m and parts and parts[0]=='super': base = base[:-1]
            parts = ['x'] + parts
        parts = parts[1:]
        # longest prefix that is a module
        for k in range(len(parts), 0, -1):
            t = tuple(base) + tuple(parts[:k])
            if t in mods and t != m and not (m[:len(t)] == t):
                edges[m].add(t); break
# find cycles via DFS (Tarjan)
index = {}; low = {}; st = []; on = set(); sccs = []; i = [0]
sys.setrecursionlimit(10000)
def sc(v):
    index[v] = low[v] = i[0]; i[0] += 1; st.append(v); on.add(v)
    for w in edges[v]:
        if w not in index: sc(w); low[v] = min(low[v], low[w])
        elif w in on: low[v] = min(low[v], index[w])
    if low[v] == index[v]:
        comp = []
        while True:
            w = st.pop(); on.discard(w); comp.append(w)
            if w == v: break
        if len(comp) > 1: sccs.append(comp)
for v in mods:
    if v not in index: sc(v)
print(f"{len(mods)} files, {sum(len(e) for e in edges.values())} imports between them")
for c in sccs: print("CYCLE:", sorted('::'.join(x) for x in c))
if not sccs: print("no cycles between files")
longest = sorted(((sum(1 for _ in open(f)), f) for f in files), reverse=True)[:3]
print("longest:", ", ".join(f"{f} ({n} lines)" for n, f in longest))
raise SystemExit(1 if sccs else 0)
