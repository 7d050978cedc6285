"""The documents' claims that a test can keep true: README stays a front door, every link resolves (its anchor
too), no document points outside the repository or tells history, every module is in the architecture's layout,
every benchmark is run by `make bench` and named in benchmarks/README.md, the disarmed start, the model sections
the code cites.  (docs/ros_interface.md against the code: test_parameters.)"""

import re
from pathlib import Path

import pytest
import yaml

from ros_helpers import ROOT

README = (ROOT / "README.md").read_text()
HISTORY = re.compile(r"this stop|at the start of this work|\bwas [0-9]|before this", re.I)
LINK = re.compile(r"\]\(([^)\s]+)\)")


def documents():
    """Every Markdown file a user who clones the repository reads."""
    return [ROOT / "README.md", ROOT / "CHANGELOG.md", ROOT / "benchmarks" / "README.md",
            *sorted((ROOT / "docs").glob("*.md"))]


def slug(heading: str) -> str:
    """GitHub's anchor of a heading: lower case, punctuation dropped, spaces to hyphens."""
    return re.sub(r"[^\w\- ]", "", heading.strip().lower()).replace(" ", "-")


def broken_links(path: Path, root: Path = ROOT) -> list:
    """The relative links of a Markdown file that name no file of the repository, or no heading of it."""
    out = []
    for target in LINK.findall(path.read_text()):
        if re.match(r"[a-z]+://", target):
            continue
        file, _, anchor = target.partition("#")
        dest = (path.parent / file).resolve() if file else path
        if root not in dest.parents and dest != root or not dest.exists():
            out.append(f"{path.relative_to(root)}: {target}")
            continue
        if anchor and dest.suffix == ".md":
            headings = {slug(h) for h in re.findall(r"^#+ (.+)$", dest.read_text(), re.M)}
            if anchor not in headings:
                out.append(f"{path.relative_to(root)}: {target} (no such heading)")
    return out


def test_readme_is_a_front_door():
    lines = README.splitlines()
    assert len(lines) <= 200, len(lines)
    assert "make run" in README and "make test" in README
    steps = re.findall(r"^\*\*(\d)\. ", README, re.M)
    assert steps == ["1", "2", "3", "4", "5"], steps          # the first five minutes, each with what you see
    assert "docs/figures/scene.png" in README


def test_every_link_resolves_and_a_broken_one_is_caught(tmp_path):
    assert [b for p in documents() for b in broken_links(p)] == []
    md = ".md"                                     # (names spelt apart: the text of this file is checked too)
    missing, other, probe = "nowhere" + md, tmp_path / ("other" + md), tmp_path / ("probe" + md)
    other.write_text("# Other\n\n## A heading\n")
    probe.write_text(f"# Probe\n\n[a]({missing}) [b]({other.name}#no-such-heading) [c](#probe) "
                     f"[d]({other.name}#a-heading)\n")
    found = broken_links(probe, tmp_path.resolve())
    assert len(found) == 2 and missing in found[0] and "no such heading" in found[1], found


def test_no_document_tells_history():
    told = [f"{p.relative_to(ROOT)}: {m.group(0)}" for p in documents() if p.name != "CHANGELOG.md"
            for m in HISTORY.finditer(p.read_text())]
    assert told == []
    assert HISTORY.search("it was 5 before")                     # the pattern does catch it


def modules_missing_from(layout: str, root: Path) -> list:
    """Modules of the package (by file name) that the layout text does not name."""
    names = [p for p in sorted((root / "aerostat_ros").rglob("*.py")) if p.name != "__init__.py"]
    return [p.relative_to(root).as_posix() for p in names if not re.search(rf"\b{re.escape(p.name)}\b", layout)]


def test_every_module_is_in_the_architectures_layout(tmp_path):
    layout = (ROOT / "docs" / "architecture.md").read_text()
    assert modules_missing_from(layout, ROOT) == []
    fake = tmp_path / "aerostat_ros" / "model"
    fake.mkdir(parents=True)
    (fake / "unlisted_room.py").write_text("")
    assert modules_missing_from(layout, tmp_path) == ["aerostat_ros/model/unlisted_room.py"]


def test_make_bench_runs_every_benchmark_and_its_readme_names_them_all():
    makefile = (ROOT / "Makefile").read_text()
    bench_block = makefile.split("\nbench:", 1)[1].split("\n\n", 1)[0]
    run = set(re.findall(r"benchmarks/(bench_\w+\.py)", bench_block))
    present = {p.name for p in (ROOT / "benchmarks").glob("bench_*.py")}
    assert run == present
    assert set(re.findall(r"bench_\w+\.py", (ROOT / "benchmarks" / "README.md").read_text())) == present


def test_the_sim_starts_disarmed_in_the_node_the_config_and_readme():
    from aerostat_ros.param import by_name
    from aerostat_ros.parameters.sim import PARAMS

    assert by_name(PARAMS)["start_armed"].default is False
    config = yaml.safe_load((ROOT / "config" / "aerostat_sim.yaml").read_text())
    assert (config["/**/aerostat_sim"]["ros__parameters"] or {}).get("start_armed", False) is False
    assert "The stack starts **disarmed**" in README


def project_texts():
    """README, docs, code, config and contract: what a user who clones the repository reads."""
    for path in [*documents(), *ROOT.rglob("*.py"), *ROOT.glob("config/*.yaml"), *ROOT.glob("msg_schemas/*.yaml")]:
        if not ({".venv", "build", "install", "log"} & set(path.relative_to(ROOT).parts)):
            yield path, path.read_text()


def test_the_model_is_explained_in_the_repository_and_nothing_points_outside_it():
    """Every document named is one the repository has, and no path climbs out of it: a clone has nothing
    beside it."""
    assert (ROOT / "docs" / "model.md").exists() and "docs/model.md" in README
    have = {p.name for p in ROOT.rglob("*.md") if ".venv" not in p.parts}
    missing, climbing = [], []
    for path, text in project_texts():
        missing += [f"{path.relative_to(ROOT)}: {m}" for m in re.findall(r"[\w-]+\.md\b", text) if m not in have]
        for m in re.findall(r"\.\./[\w./-]+", text):
            dest = (path.parent / m).resolve()
            if ROOT not in dest.parents or not dest.exists():
                climbing.append(f"{path.relative_to(ROOT)}: {m}")
    assert not missing and not climbing, missing + climbing


@pytest.mark.parametrize("pattern", [r"docs/model\.md §(\d+(?:\.\d+)?)", r"model\.md §(\d+(?:\.\d+)?)"])
def test_every_section_the_code_and_docs_cite_exists_in_the_model_doc(pattern):
    headings = set(re.findall(r"^#{2,3} (\d+(?:\.\d+)?)\.? ", (ROOT / "docs" / "model.md").read_text(), re.M))
    cited = set()
    for path in [*ROOT.glob("aerostat_ros/**/*.py"), *ROOT.glob("test/*.py"), *ROOT.glob("benchmarks/*.py"),
                 *documents()]:
        cited |= set(re.findall(pattern, path.read_text()))
    assert cited and cited <= headings, cited - headings


def test_the_foxglove_layout_retargets_to_a_fleet_vehicle_as_the_docs_say():
    """viewing_and_recording.md's sed replaces '"/aerostat/' by '"/aerostat2/': that must reach every topic the
    layout names, and leave valid JSON."""
    import json

    doc = (ROOT / "docs" / "viewing_and_recording.md").read_text()
    assert """sed 's#"/aerostat/#"/aerostat2/#g' docs/foxglove_layout.json""" in doc
    layout = (ROOT / "docs" / "foxglove_layout.json").read_text()
    assert layout.count("/aerostat/") > 5
    retargeted = layout.replace('"/aerostat/', '"/aerostat2/')
    assert "/aerostat/" not in retargeted and json.loads(retargeted)


def test_the_readmes_parameter_count_is_the_mavlink_tables():
    """README's MAVProxy line says how many parameters a ground station receives: the MAVLink table's size."""
    from aerostat_ros.parameters.bridge import mavlink_table

    said = re.findall(r"Received (\d+) parameters", README)
    assert said and all(int(n) == len(mavlink_table()) for n in said), (said, len(mavlink_table()))


def test_what_the_readmes_steps_write_in_the_clone_is_ignored():
    """MAVProxy (the README's ground station) writes mav.tlog, mav.tlog.raw and mav.parm where it runs; git ignores
    them.  The failing case: a file of the package is not ignored."""
    import subprocess

    def ignored(name):
        return subprocess.run(["git", "check-ignore", "-q", name], cwd=ROOT).returncode == 0
    assert all(ignored(name) for name in ("mav.tlog", "mav.tlog.raw", "mav.parm"))
    assert not ignored("README.md")


def test_the_readme_says_how_long_the_first_call_takes():
    """A first `make run` spends minutes setting up before its banner (issue 39): the README says so, and what
    the time goes to, beside the two commands."""
    section = (ROOT / "README.md").read_text().split("## Two commands", 1)[1].split("\n## ", 1)[0]
    assert re.search(r"first call takes about\s+\w+\s+minutes", section)
    assert "interface packages" in section and "numba kernels" in section


VENV_COMMANDS = ("pip", "pip3", "python", "python3", "mavproxy.py")


def bare_commands(text: str) -> list:
    """The lines of a document's shell blocks that run this package's commands, pip or python as if a venv were
    activated (the README's convention is .venv/bin/...); a leading VAR=value is skipped."""
    out = []
    for m in re.finditer(r"```(\w*)\n(.*?)```", text, re.S):
        if m.group(1) not in ("", "sh", "bash", "shell", "console"):
            continue
        for line in m.group(2).splitlines():
            words = [w for w in line.split() if not re.fullmatch(r"[A-Z_]+=\S*", w)] or [""]
            first = words[0].rstrip("\\")
            if first in VENV_COMMANDS or (first.startswith("aerostat") and not first.endswith("/")):
                out.append(line.strip())
    return out


def test_every_command_in_the_docs_runs_from_the_venv_without_activating_it():
    """One convention throughout (issue 39): .venv/bin/<command>, as the README writes it; the machine's own pip
    and python are others.  The failing case: a bare command is caught."""
    found = {doc.name: bare_commands(doc.read_text()) for doc in documents()}
    assert not any(found.values()), {k: v for k, v in found.items() if v}
    assert bare_commands("```sh\npip install .[rl]\nPYTHONPATH=x aerostat-study rl-eval\n.venv/bin/python x\n```\n") \
        == ["pip install .[rl]", "PYTHONPATH=x aerostat-study rl-eval"]
