#!/usr/bin/env python3
"""Fails when a comment or a document cites a repository file that does not exist.

Scans the comments of source files (*.h, *.cc, *.proto: // and /* */; *.py, *.sh,
CMakeLists.txt: # comments and Python's triple-quoted strings) and the whole text of *.md files
for cited paths:

- paths under a top-level folder of the repository (`planner/plan.h`, `docs/formats.md`,
  `tests/data/real`, `tests/fuzz/*.dict`), resolved from the repository's root;
- a bare document name (`README.md`), which must be the name of a file somewhere
  in the repository (a bare source name, `service.cc`, is not read: it may be another
  project's file or a placeholder);
- Markdown link targets (`[text](path)`), resolved from the citing file's folder, which must
  stay inside the repository.

Generated and local folders (build*/, out/) are not checked. String literals in code are not
read: a message the program prints is code, not a citation. Prints one `file:line: ...` per
missing path and exits 1 if there is any, 0 otherwise.

Usage: python3 scripts/check_citations.py [REPO_ROOT]
"""

import glob
import os
import re
import sys

SOURCE_SUFFIXES = (".h", ".cc", ".proto")
HASH_SUFFIXES = (".py", ".sh")
SKIP_DIRS = {".git", "out"}
# Folders whose paths are cited; anything else with a slash (a URL, an include of a system
# header, a path on the user's machine) is not a repository path.
ROOTS = ("coverage", "docs", "dynamics", "maps", "planner", "proto", "scripts", "server",
         "tests", ".ci")
BARE_SUFFIXES = ("md",)

# A path under one of ROOTS: not preceded by a character that would make it part of a longer
# path or word (a path under /tmp or build/ is not a repository path).
ROOTED = re.compile(r"(?<![\w./-])((?:%s)/[\w.*/-]*[\w*])" % "|".join(re.escape(r) for r in ROOTS))
# A relative path going up a folder or more (`../x/y`).
UPWARD = re.compile(r"(?<![\w.])((?:\.\./)+[\w.-]+(?:/[\w.*-]+)*)")
BARE = re.compile(r"(?<![\w./<>*-])([\w-]+\.(?:%s))(?![\w/-])" % "|".join(BARE_SUFFIXES))
NAMES = set()  # every file name in the repository, for bare document names
LINK = re.compile(r"\]\(([^)\s]+)\)")


def c_comments(text):
    """Yields (line, comment text) for // and /* */ comments, skipping string literals."""
    i, line, n = 0, 1, len(text)
    while i < n:
        c = text[i]
        if c == "\n":
            line += 1
            i += 1
        elif text.startswith("//", i):
            j = text.find("\n", i)
            j = n if j < 0 else j
            yield line, text[i:j]
            i = j
        elif text.startswith("/*", i):
            j = text.find("*/", i + 2)
            j = n if j < 0 else j + 2
            for k, part in enumerate(text[i:j].split("\n")):
                yield line + k, part
            line += text.count("\n", i, j)
            i = j
        elif text.startswith('R"', i):  # raw string literal R"delim( ... )delim"
            k = text.find("(", i)
            delim = text[i + 2:k]
            j = text.find(")" + delim + '"', k)
            j = n if j < 0 else j + len(delim) + 2
            line += text.count("\n", i, j)
            i = j
        elif c in "\"'":
            j = i + 1
            while j < n and text[j] != c and text[j] != "\n":
                j += 2 if text[j] == "\\" else 1
            i = j + 1
        else:
            i += 1


def hash_comments(text, python):
    """Yields (line, text) for # comments (and, in Python, triple-quoted strings)."""
    in_doc = None
    for number, raw in enumerate(text.split("\n"), 1):
        if python and in_doc:
            yield number, raw
            if in_doc in raw:
                in_doc = None
            continue
        if python:
            stripped = raw.strip()
            for quote in ('"""', "'''"):
                if quote in stripped:
                    yield number, raw
                    if stripped.count(quote) == 1:
                        in_doc = quote
                    break
            if in_doc or '"""' in stripped or "'''" in stripped:
                continue
        # A # starts a comment at the line's start or after a space (not `${#x}` in a shell).
        m = re.search(r"(?:^|\s)#", raw)
        if m:
            yield number, raw[m.end() - 1:]


def markdown_lines(text):
    for number, raw in enumerate(text.split("\n"), 1):
        yield number, raw


def exists(root, base_dir, token):
    """Whether token names a file or folder of the repository, from base_dir or the root."""
    token = token.split("#", 1)[0].rstrip(".,;:")
    if not token:
        return True
    for start in (base_dir, root):
        path = os.path.normpath(os.path.join(start, token))
        if os.path.relpath(path, root).startswith(".."):
            continue  # outside the repository
        if any(ch in token for ch in "*?["):
            if glob.glob(path):
                return True
        elif os.path.exists(path) or glob.glob(glob.escape(path) + ".*"):
            return True  # the file, or a target named after its source (a fuzz target, for its .cc)
    return False


def basenames(root):
    names = set()
    for rel, name in files(root):
        names.add(name)
    return names


def check_line(root, rel, text, problems, number, markdown):
    base_dir = os.path.join(root, os.path.dirname(rel))
    seen = set()
    if markdown:
        for target in LINK.findall(text):
            if re.match(r"[a-z]+:", target) or target.startswith("#"):
                continue  # a URL or an anchor in the same page
            seen.add(target)
            if not exists(root, base_dir, target) or os.path.relpath(
                    os.path.normpath(os.path.join(base_dir, target.split("#")[0])),
                    root).startswith(".."):
                problems.append("%s:%d: link to %s, which is not in the repository"
                                % (rel, number, target))
    for token in ROOTED.findall(text):
        token = token.rstrip(".")
        if token in seen:
            continue
        seen.add(token)
        if not exists(root, root, token):
            problems.append("%s:%d: cites %s, which does not exist" % (rel, number, token))
    for token in BARE.findall(text):
        if token in seen:
            continue
        seen.add(token)
        if token not in NAMES:
            problems.append("%s:%d: cites %s, which does not exist" % (rel, number, token))
    # A relative path that climbs out of the repository names a file users do not have.
    for token in UPWARD.findall(text):
        target = os.path.normpath(os.path.join(base_dir, token))
        if os.path.relpath(target, root).startswith(".."):
            problems.append("%s:%d: %s points outside the repository" % (rel, number, token))


def files(root):
    for dirpath, dirnames, filenames in os.walk(root):
        dirnames[:] = sorted(d for d in dirnames
                             if d not in SKIP_DIRS and not d.startswith("build"))
        for name in sorted(filenames):
            path = os.path.join(dirpath, name)
            yield os.path.relpath(path, root), name


def main():
    root = os.path.abspath(sys.argv[1] if len(sys.argv) > 1 else
                           os.path.join(os.path.dirname(__file__), ".."))
    problems = []
    scanned = 0
    NAMES.update(basenames(root))
    for rel, name in files(root):
        if name.endswith(SOURCE_SUFFIXES):
            lines, markdown = c_comments, False
        elif name.endswith(HASH_SUFFIXES) or name == "CMakeLists.txt":
            python = name.endswith(".py")
            lines, markdown = (lambda t, p=python: hash_comments(t, p)), False
        elif name.endswith(".md"):
            lines, markdown = markdown_lines, True
        else:
            continue
        with open(os.path.join(root, rel), encoding="utf-8", errors="replace") as f:
            text = f.read()
        scanned += 1
        for number, part in lines(text):
            check_line(root, rel, part, problems, number, markdown)
    for p in problems:
        print(p)
    print("check_citations: %d files scanned, %d missing citation%s"
          % (scanned, len(problems), "" if len(problems) == 1 else "s"),
          file=sys.stderr)
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
