#!/usr/bin/python3
"""README.md's API example is a copy of the region of a source file that the build compiles:
the fenced code block after the line `<!-- example: FILE -->` must equal the lines of FILE
between its two `// [readme-example]` markers, with their common indentation removed.

    readme_example_test.py README.md SOURCE_ROOT
"""

import os
import re
import sys

MARKER = "// [readme-example]"


def readme_blocks(readme_text):
    """(file, code) of every example block: the fence after an example comment."""
    lines = readme_text.split("\n")
    out = []
    for i, line in enumerate(lines):
        m = re.fullmatch(r"<!-- example: (\S+) -->", line.strip())
        if not m:
            continue
        if i + 1 >= len(lines) or not lines[i + 1].startswith("```"):
            sys.exit("README.md:%d: the example comment must be followed by a ``` fence" % (i + 1))
        end = next((k for k in range(i + 2, len(lines)) if lines[k].startswith("```")), None)
        if end is None:
            sys.exit("README.md:%d: the example's fence is not closed" % (i + 2))
        out.append((m.group(1), lines[i + 2:end]))
    return out


def source_region(path):
    with open(path) as f:
        lines = f.read().split("\n")
    at = [k for k, line in enumerate(lines) if line.strip() == MARKER]
    if len(at) != 2:
        sys.exit("%s: expected two %r lines, found %d" % (path, MARKER, len(at)))
    region = lines[at[0] + 1:at[1]]
    indent = min((len(line) - len(line.lstrip(" ")) for line in region if line.strip()), default=0)
    return [line[indent:] for line in region]


def main():
    if len(sys.argv) != 3:
        sys.exit(__doc__)
    readme, root = sys.argv[1], sys.argv[2]
    with open(readme) as f:
        blocks = readme_blocks(f.read())
    if not blocks:
        sys.exit("%s: no `<!-- example: FILE -->` block" % readme)
    failed = False
    for name, code in blocks:
        expected = source_region(os.path.join(root, name))
        if code != expected:
            failed = True
            sys.stderr.write("%s: the example block differs from %s (between the %r markers)\n" % (readme, name, MARKER))
            for k in range(max(len(code), len(expected))):
                a = code[k] if k < len(code) else "<missing>"
                b = expected[k] if k < len(expected) else "<missing>"
                if a != b:
                    sys.stderr.write("  line %d of the block:\n    README: %s\n    source: %s\n" % (k + 1, a, b))
                    break
        else:
            print("README.md's example is %s (%d lines)" % (name, len(code)))
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
