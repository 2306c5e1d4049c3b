"""The docs' tables of the code agree with the tree by construction: the README's layout
and docs/architecture.md's layers list every package directory, and architecture.md's
tools table every console script of pyproject.toml."""

from __future__ import annotations

import re
import tomllib

from conftest import REPO


def packages() -> set[str]:
    """The project's package directories: hopper_sim's subpackages and hopper_asm."""
    subs = {f"hopper_sim/{p.parent.name}/" for p in (REPO / "hopper_sim").glob("*/__init__.py")}
    return subs | {"hopper_asm/"}


def table(text: str, heading: str) -> list[list[str]]:
    """The rows (cells) of the first table under ``heading`` (a Markdown heading line)."""
    lines = text.split(f"\n{heading}\n", 1)[1].splitlines()
    start = next(i for i, line in enumerate(lines) if line.startswith("|"))
    rows = []
    for line in lines[start + 2 :]:  # past the header and its rule
        if not line.startswith("|"):
            break
        rows.append([c.strip() for c in line.strip("|").split(" | ")])
    return rows


def first_column_names(rows: list[list[str]]) -> set[str]:
    """Every backticked name in the rows' first cells, up to a space or a pipe."""
    return {m.split(" ")[0].split("\\|")[0] for r in rows for m in re.findall(r"`([^`]+)`", r[0])}


def subpackages() -> dict[str, set[str]]:
    """hopper_sim's subpackage -> the packages inside it (``noise/`` of ``science/``)."""
    inner = {}
    for p in (REPO / "hopper_sim").glob("*/*/__init__.py"):
        inner.setdefault(f"hopper_sim/{p.parent.parent.name}/", set()).add(f"{p.parent.name}/")
    return inner


def missing(rows: list[list[str]]) -> list[str]:
    """The packages ``rows`` do not list: a row of their own, or named in their parent's."""
    listed = first_column_names(rows)
    out = sorted(packages() - listed)
    for parent, names in subpackages().items():
        row = " ".join(" ".join(r) for r in rows if parent in first_column_names([r]))
        out += [parent + n for n in sorted(names) if f"`{n}" not in row]
    return out


def test_the_readme_layout_lists_every_package():
    assert not missing(table((REPO / "README.md").read_text(), "## Layout"))


def test_the_architecture_layers_list_every_package():
    text = (REPO / "docs" / "architecture.md").read_text()
    assert not missing(table(text, "Lowest first:"))


def test_the_architecture_tools_table_lists_every_console_script():
    scripts = tomllib.loads((REPO / "pyproject.toml").read_text())["project"]["scripts"]
    text = (REPO / "docs" / "architecture.md").read_text()
    listed = first_column_names(table(text, "## Running the tools"))
    assert set(scripts) <= listed, set(scripts) - listed


def sweep_figures() -> list[str]:
    """The noise sweep's headline figures, from its committed summary.csv: each sigma's
    average and minimum distance as the docs state them, "mean +- standard error" (m)."""
    import csv
    import statistics

    rows = list(csv.DictReader((REPO / "results" / "noise_sweep" / "summary.csv").open()))
    out = []
    for sigma in sorted({float(r["sigma"]) for r in rows}):
        for key in ("mean_distance_m", "min_distance_m"):
            v = [float(r[key]) for r in rows if float(r["sigma"]) == sigma]
            out.append(f"{statistics.mean(v):.3f} +- {statistics.stdev(v) / len(v) ** 0.5:.3f}")
    return out


def test_the_noise_sweeps_figures_are_stated_on_one_page():
    """docs/experiments.md states the sweep's figures; the README and the other pages link
    to its table (a figure stated twice is a figure that can disagree with itself)."""
    pages = [REPO / "README.md", *sorted((REPO / "docs").glob("*.md"))]
    texts = {p.relative_to(REPO).as_posix(): p.read_text() for p in pages}
    figures = sweep_figures()
    assert len(figures) == 14, figures  # seven sigmas, two figures each
    # each stated there once: as often as the sweep has it (1.412 +- 0.000 at four sigmas)
    where = {f: sorted(name for name, text in texts.items() for _ in range(text.count(f)))
             for f in figures}  # fmt: skip
    assert all(w == ["docs/experiments.md"] * figures.count(f) for f, w in where.items()), where


def test_a_trials_duration_is_the_papers_once():
    """250 s (Sec. 4.1) is ``common.paper.TRIAL_DURATION_S``; the simulator node's YAML
    (its parameters' one source) holds the same, and no science config restates it."""
    import yaml

    from hopper_sim.common.paper import TRIAL_DURATION_S
    from hopper_sim.science.bearing.tune import load_config as bearing_config
    from hopper_sim.science.goal.candidates import load_config as goal_config
    from hopper_sim.science.noise.ladder import load_config as ladder_config

    configs = REPO / "hopper_sim" / "config"
    sim = yaml.safe_load((configs / "sim_node.yaml").read_text())
    assert sim["hopper_sim"]["ros__parameters"]["duration_s"] == TRIAL_DURATION_S
    for name, section in (("goal_search.yaml", None), ("bearing_tune.yaml", None),
                          ("noise_scale.yaml", "ladder")):  # fmt: skip
        raw = yaml.safe_load((configs / name).read_text())
        assert "duration_s" not in (raw[section] if section else raw), name
    assert goal_config()["duration_s"] == bearing_config()["duration_s"] == TRIAL_DURATION_S
    assert ladder_config()["ladder"]["duration_s"] == TRIAL_DURATION_S
