"""docs/layout.md names every module of src/recopt, each under its own package.

The page says it gives "every file of each package". Its block lists each top-level module
as ``name.py`` at the start of a line and each package as ``name/``, followed by that
package's modules (``name`` or ``name.py``) up to the next entry.
"""

import re

from helpers import ROOT

SRC = ROOT / "src" / "recopt"
ENTRY = re.compile(r"^  (\S+)")


def _entries():
    """Each entry of the layout block under src/recopt/: its name -> its text."""
    block = (ROOT / "docs" / "layout.md").read_text(encoding="utf-8").split("```")[1]
    entries, name = {}, None
    for line in block.split("src/recopt/", 1)[1].splitlines():
        found = ENTRY.match(line)
        if found:
            name = found.group(1)
            entries[name] = line[found.end():]
        elif name is not None and line.startswith("   "):
            entries[name] += " " + line.strip()
        elif line and not line.startswith(" "):  # the next top-level folder of the repository
            break
    return entries


def test_every_module_is_named_under_its_package():
    entries = _entries()
    missing = [p.name for p in sorted(SRC.glob("*.py")) if p.name not in entries]
    for package in sorted(d for d in SRC.iterdir() if (d / "__init__.py").exists()):
        text = entries.get(f"{package.name}/")
        if text is None:
            missing.append(f"{package.name}/")
            continue
        words = set(re.findall(r"[\w.]+", text))
        missing += [f"{package.name}/{p.name}" for p in sorted(package.glob("*.py"))
                    if p.stem != "__init__" and not {p.stem, p.name} & words]
    assert not missing, f"docs/layout.md does not name: {missing}"
