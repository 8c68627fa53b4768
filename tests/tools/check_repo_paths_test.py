#!/usr/bin/env python3
"""The path checker on small trees of its own: it finds what is broken and passes what is not."""
import os
import sys
import tempfile
import unittest

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import check_repo_paths  # noqa: E402


def tree(files):
    root = tempfile.mkdtemp(prefix="qservo-paths-")
    for name, text in files.items():
        path = os.path.join(root, name)
        os.makedirs(os.path.dirname(path), exist_ok=True)
        with open(path, "w", encoding="utf-8") as f:
            f.write(text)
    return root


class CheckRepoPaths(unittest.TestCase):
    def test_a_sound_tree_passes(self):
        root = tree({
            "core/a.hpp": "// see core/b.hpp, docs/{x,y}.md, config/*.yaml and fuzz/corpus/NAME\n",
            "core/b.hpp": "// #include below is the compiler's\n#include \"core/nowhere.hpp\"\n",
            "docs/x.md": "[y](y.md), [top](../core/a.hpp#L1), [web](https://example.invalid/a/b), /dev/ttyUSB0\n",
            "docs/y.md": "build/release/bin/qservo and out/demo.svg are generated\n",
            "config/d.yaml": "# x.md\n",
            "fuzz/corpus/NAME/f": "",
            "host/CMakeLists.txt": "add_library(a config/src/a.cpp)  # from its own folder\n",
            "host/config/src/a.cpp": "",
        })
        self.assertEqual(check_repo_paths.check(root), [])

    def test_each_kind_of_broken_reference_is_reported_with_file_and_line(self):
        root = tree({
            "core/a.hpp": "// fine\n// see core/gone.hpp\n",
            "docs/x.md": "[missing](nothere.md) and TARGETS.md\n",
            "config/d.yaml": "# the map: docs/reference/gone.md\n",
        })
        problems = check_repo_paths.check(root)
        self.assertEqual(len(problems), 4, problems)
        joined = "\n".join(problems)
        self.assertIn("core/a.hpp:2: 'core/gone.hpp'", joined)
        self.assertIn("docs/x.md:1: link 'nothere.md'", joined)
        self.assertIn("'TARGETS.md' is no file", joined)
        self.assertIn("config/d.yaml:1: 'docs/reference/gone.md'", joined)


if __name__ == "__main__":
    unittest.main()
