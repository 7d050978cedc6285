"""The drift tools: ruff's configuration (ruff.toml, run by `make test`) keeps line length, unused imports and
blind excepts; each blind except it lets through says why."""

import re

import pytest

from ros_helpers import ROOT

pytestmark = pytest.mark.unit

REASON = re.compile(r"#\s*noqa:\s*BLE001(?P<rest>.*)$")


def unexplained_blind_excepts(name: str, text: str) -> list:
    """'file:line' of each blind-except noqa (BLE001) with no reason after it: ' - ' and why."""
    out = []
    for i, line in enumerate(text.splitlines(), 1):
        m = REASON.search(line)
        if m and not re.match(r"\s*-+\s*\S", m.group("rest")):
            out.append(f"{name}:{i}")
    return out


def python_files():
    for path in sorted(ROOT.rglob("*.py")):
        if not ({".venv", "build", "install", "log", "interfaces"} & set(path.relative_to(ROOT).parts)):
            yield path


def test_every_blind_except_says_why():
    found = [v for path in python_files()
             for v in unexplained_blind_excepts(str(path.relative_to(ROOT)), path.read_text())]
    assert found == []


def test_a_blind_except_without_a_reason_is_caught():
    noqa = "# noqa" + ": BLE001"                 # written apart, so that this file is not one of its own finds
    text = f"try:\n    f()\nexcept Exception:  {noqa}\n    pass\nexcept Exception:  {noqa} - why\n"
    assert unexplained_blind_excepts("a.py", text) == ["a.py:3"]


def test_ruff_is_configured_for_what_make_test_checks():
    import tomllib

    config = tomllib.loads((ROOT / "ruff.toml").read_text())
    assert config["line-length"] == 120 and {"F", "E", "BLE"} <= set(config["lint"]["select"])
    assert "ruff check" in (ROOT / "Makefile").read_text().split("\ntest:")[0].split("\nlint:")[1]
    assert re.search(r"^ruff==\d", (ROOT / "requirements-dev.txt").read_text(), re.M)
