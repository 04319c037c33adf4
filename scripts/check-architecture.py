#!/usr/bin/env python3
"""Checks ARCHITECTURE.md against the workspace as Cargo sees it (`cargo metadata`):

- the "What may import what" table lists every workspace crate, and for each exactly the Sunlit crates it depends
  on (normal and build dependencies, optional ones included); dev-dependencies may add `sunlit-testdata` and any
  crate the table allows, and those it marks `(dev: …)`;
- the layer diagram names every crate after all the crates it depends on (dependencies point one way, down the
  diagram).

Usage: python3 scripts/check-architecture.py   (exit 1 with the differences when they disagree)
"""
import json
import pathlib
import re
import subprocess
import sys

root = pathlib.Path(__file__).resolve().parent.parent
doc = (root / "ARCHITECTURE.md").read_text()
meta = json.loads(
    subprocess.run(
        ["cargo", "metadata", "--format-version", "1", "--no-deps", "--offline"],
        cwd=root, check=True, capture_output=True, text=True,
    ).stdout
)
members = {p["name"]: p for p in meta["packages"]}


def short(name):
    return "sunlit" if name == "sunlit" else name.removeprefix("sunlit-")


def full(s):
    return "sunlit" if s == "sunlit" else f"sunlit-{s}"


# the table: | crate | may depend on |
section = doc.split("## What may import what", 1)[1].split("\n## ", 1)[0]
table = {}
dev_table = {}
for line in section.splitlines():
    cells = [c.strip() for c in line.strip().strip("|").split("|")]
    if len(cells) < 2 or not cells[0].startswith("sunlit") or set(cells[0]) <= {"-"}:
        continue
    dev_only = re.findall(r"\(dev: ([^)]*)\)", cells[1])
    deps = re.findall(r"[a-z0-9-]+", re.sub(r"\([^)]*\)", "", cells[1]))
    table[cells[0]] = {full(d) for d in deps}
    dev_table[cells[0]] = {full(d) for d in re.findall(r"[a-z0-9-]+", " ".join(dev_only))}

errors = []
for name, pkg in sorted(members.items()):
    normal = {d["name"] for d in pkg["dependencies"] if d["name"] in members and d["kind"] in (None, "build")}
    dev = {d["name"] for d in pkg["dependencies"] if d["name"] in members and d["kind"] == "dev"}
    if name == "sunlit-testdata":
        continue
    if name not in table:
        errors.append(f"{name}: not in ARCHITECTURE.md's import table")
        continue
    allowed = table[name]
    if normal != allowed:
        extra, missing = sorted(normal - allowed), sorted(allowed - normal)
        errors.append(f"{name}: depends on {extra or 'nothing more'} beyond the table; the table lists {missing or 'nothing more'} it does not use")
    stray = dev - allowed - dev_table[name] - {"sunlit-testdata"}
    if stray:
        errors.append(f"{name}: dev-dependencies {sorted(stray)} are not allowed by the table")
for name in table:
    if name not in members:
        errors.append(f"ARCHITECTURE.md's table names `{name}`, which is not a workspace crate")

# the diagram: the fenced block after the first paragraph; each line starting with a crate name is a layer entry
diagram = doc.split("```", 2)[1]
order = []
for line in diagram.splitlines():
    m = re.match(r"\s*(?:[├└]──\s*)?(sunlit[a-z-]*)\b", line)
    if m and m.group(1) in members:
        order.append(m.group(1))
pos = {n: i for i, n in enumerate(order)}
for name, pkg in members.items():
    if name not in pos:
        errors.append(f"{name}: missing from ARCHITECTURE.md's diagram")
        continue
    for d in pkg["dependencies"]:
        if d["name"] in members and d["kind"] in (None, "build") and pos.get(d["name"], -1) > pos[name]:
            errors.append(f"diagram: {name} is drawn above {d['name']}, which it depends on")

if errors:
    print("ARCHITECTURE.md disagrees with the workspace:", *errors, sep="\n  ")
    sys.exit(1)
print(f"ARCHITECTURE.md agrees with cargo metadata ({len(table)} crates)")
