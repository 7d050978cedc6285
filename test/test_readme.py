"""README's claims that a test can keep true: the benchmarks `make bench` runs, the disarmed start, the model
documented in the repository (no pointer to a file a user who clones it does not have)."""

import re

import yaml

from ros_helpers import ROOT

README = (ROOT / "README.md").read_text()


def test_make_bench_runs_every_benchmark_and_readme_names_them_all():
    makefile = (ROOT / "Makefile").read_text()
    bench_block = makefile.split("\nbench:", 1)[1].split("\n\n", 1)[0]
    run = set(re.findall(r"benchmarks/(bench_\w+\.py)", bench_block))
    present = {p.name for p in (ROOT / "benchmarks").glob("bench_*.py")}
    assert run == present
    sentence = README.split("`make bench` prints the benchmarks", 1)[1].split(".\n", 1)[0]
    assert set(re.findall(r"bench_\w+\.py", sentence)) == present


def test_the_sim_starts_disarmed_in_the_node_the_config_and_readme():
    from aerostat_ros.param import by_name
    from aerostat_ros.parameters.sim import PARAMS

    assert by_name(PARAMS)["start_armed"].default is False
    config = yaml.safe_load((ROOT / "config" / "aerostat_sim.yaml").read_text())
    assert config["/**/aerostat_sim"]["ros__parameters"]["start_armed"] is False
    assert "The stack starts **disarmed**" in README and "the node starts disarmed" in README


def project_texts():
    """README, docs, code, config and contract: what a user who clones the repository reads."""
    for path in [ROOT / "README.md", *ROOT.glob("docs/*.md"), *ROOT.rglob("*.py"), *ROOT.glob("config/*.yaml"),
                 *ROOT.glob("msg_schemas/*.yaml")]:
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
        climbing += [f"{path.relative_to(ROOT)}: {m}" for m in re.findall(r"\.\./\w+", text)]
    assert not missing and not climbing, missing + climbing


def test_every_section_the_code_cites_exists_in_the_model_doc():
    headings = set(re.findall(r"^#{2,3} (\d+(?:\.\d+)?)\.? ", (ROOT / "docs" / "model.md").read_text(), re.M))
    cited = set()
    for path in [*ROOT.glob("aerostat_ros/**/*.py"), *ROOT.glob("test/*.py"), *ROOT.glob("benchmarks/*.py"),
                 ROOT / "README.md"]:
        cited |= set(re.findall(r"docs/model\.md §(\d+(?:\.\d+)?)", path.read_text()))
    assert cited and cited <= headings, cited - headings
