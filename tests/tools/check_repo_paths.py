#!/usr/bin/env python3
"""Every repository path that a comment, a doc or a script names must exist.

Usage: check_repo_paths.py REPO_ROOT

Scans the tracked text files (git ls-files, else a walk that skips build/, out/ and
node_modules/) for three kinds of reference and prints FILE:LINE: 'PATH' ... for each that
does not resolve, exiting 1 when there is one:
  - a path whose first part is a top-level entry of the repository (core/..., docs/...,
    .ci/..., firmware_host/...), taken from the repository root; `*` and `{a,b}` are expanded;
  - a relative link in Markdown, `[text](path)`, taken from the linking file's folder;
  - a bare Markdown file name (`TARGETS.md`), which must be the name of some file in the tree.
Generated folders (build/, out/) are not top-level entries of a clean tree, so paths into them
are not checked; neither are absolute paths (/dev/ttyUSB0, /etc/qservo).
"""
import fnmatch
import os
import re
import subprocess
import sys

TEXT_SUFFIXES = (".md", ".cpp", ".hpp", ".h", ".c", ".txt", ".cmake", ".yaml", ".yml", ".py", ".js",
                 ".json", ".in", ".sh", ".tsv", ".idl", ".service")
SKIP_DIRS = {"build", "out", "node_modules", ".git"}
# Inputs, not prose: the fuzzers' corpora are copies and mutations of files whatever they say.
NOT_SCANNED = ("fuzz/corpus/", "tests/tools/check_repo_paths")
# An all-capitals part is a placeholder (fuzz/corpus/NAME, tests/sim/PEER.py): any name matches.
PLACEHOLDER = re.compile(r"^[A-Z][A-Z_]{2,}(\.\w+)?$")

PATH_TOKEN = re.compile(r"(?<![\w./@:+-])((?:\.{1,2}/)?[A-Za-z0-9_.-]+(?:/[A-Za-z0-9_.*+{},-]+)+/?)")
MD_LINK = re.compile(r"\]\(([^)\s]+)\)")
MD_NAME = re.compile(r"(?<![\w./-])([A-Za-z0-9_-]+\.md)\b")


def tracked_files(root):
    try:
        # Tracked files and new ones not yet added (but not the ignored: build trees, node_modules).
        out = subprocess.run(["git", "-C", root, "ls-files", "-z", "--cached", "--others", "--exclude-standard"],
                             check=True, capture_output=True).stdout
        files = [f for f in out.decode().split("\0") if f]
        if files:
            return files
    except (OSError, subprocess.CalledProcessError):
        pass
    files = []
    for d, dirs, names in os.walk(root):
        dirs[:] = [x for x in dirs if x not in SKIP_DIRS]
        files += [os.path.relpath(os.path.join(d, n), root) for n in names]
    return files


def is_text(path):
    base = os.path.basename(path)
    return path.endswith(TEXT_SUFFIXES) or base == "CMakeLists.txt" or path.startswith(".ci/")


def expand_braces(p):
    m = re.search(r"\{([^{}]*)\}", p)
    if not m:
        return [p]
    out = []
    for alt in m.group(1).split(","):
        out += expand_braces(p[: m.start()] + alt + p[m.end():])
    return out


class Tree:
    def __init__(self, root, files):
        self.root = root
        self.files = set(files)
        self.dirs = set()
        for f in files:
            parts = f.split("/")
            for k in range(1, len(parts)):
                self.dirs.add("/".join(parts[:k]))
        self.top = {f.split("/")[0] for f in files}
        self.names = {os.path.basename(f) for f in files}

    def exists(self, rel):
        rel = os.path.normpath(rel).replace(os.sep, "/")
        if rel == ".":
            return True
        if any(c in rel for c in "*?"):
            return any(fnmatch.fnmatchcase(f, rel) for f in self.files) or any(
                fnmatch.fnmatchcase(d, rel) for d in self.dirs)
        return rel in self.files or rel in self.dirs


def check(root):
    files = tracked_files(root)
    tree = Tree(root, files)
    problems = []
    for f in sorted(files):
        if not is_text(f) or f.startswith(NOT_SCANNED):
            continue
        try:
            with open(os.path.join(root, f), encoding="utf-8") as handle:
                text = handle.read()
        except (UnicodeDecodeError, OSError):
            continue
        here = os.path.dirname(f)
        for lineno, line in enumerate(text.splitlines(), 1):
            if f.endswith(".md"):
                for m in MD_LINK.finditer(line):
                    target = m.group(1).split("#")[0]
                    if not target or re.match(r"^[a-z]+:", target) or target.startswith("/"):
                        continue
                    if not tree.exists(os.path.join(here, target)):
                        problems.append(f"{f}:{lineno}: link '{m.group(1)}' names no file (from {here or '.'}/)")
                line = MD_LINK.sub("]()", line)  # a link's target is checked once, as a link
            # An #include is the compiler's to resolve, from the include paths.
            for m in PATH_TOKEN.finditer("" if line.lstrip().startswith("#include") else line):
                token = m.group(1).rstrip(".,:;")
                if token.startswith("./"):
                    token = token[2:]
                first = token.split("/")[0]
                if first not in tree.top or first in ("..",):
                    continue
                token = "/".join("*" if PLACEHOLDER.match(part) else part for part in token.split("/"))
                for p in expand_braces(token):
                    # From the root; a CMakeLists.txt names its sources from its own folder.
                    if not tree.exists(p.rstrip("/")) and not (
                            os.path.basename(f) == "CMakeLists.txt" and tree.exists(os.path.join(here, p))):
                        problems.append(f"{f}:{lineno}: '{p}' is not in the repository")
            for m in MD_NAME.finditer(line):
                if m.group(1) not in tree.names:
                    problems.append(f"{f}:{lineno}: '{m.group(1)}' is no file of the repository")
    return problems


def main():
    root = sys.argv[1] if len(sys.argv) > 1 else "."
    problems = check(root)
    for p in problems:
        print(p)
    if problems:
        print(f"{len(problems)} named paths do not resolve (paths from the repository root; Markdown links from the page)")
        return 1
    print("every path named in comments, docs and scripts resolves")
    return 0


if __name__ == "__main__":
    sys.exit(main())
