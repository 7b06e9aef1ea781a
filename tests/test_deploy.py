"""docs/deploy.md and environment.yml: Binder and `make` build the same thing; the recipes are well formed.

- ``environment.yml`` installs exactly the pinned ``requirements.txt`` and the project, with a
  Python that ``requires-python`` allows and that ``make`` builds with (this venv's);
- the Zero to JupyterHub ``config.yaml`` snippet parses, and its memory and CPU are the sizing table's;
- the nbgitpuller link is well formed and opens a notebook that exists; the Binder link too;
- the ``pip install`` line for an existing image names this project.
"""

from __future__ import annotations

import pathlib
import re
import sys
import tomllib
import urllib.parse

import yaml
from packaging.requirements import Requirement
from packaging.specifiers import SpecifierSet
from packaging.version import Version

ROOT = pathlib.Path(__file__).resolve().parent.parent
DEPLOY = (ROOT / "docs" / "deploy.md").read_text()
PYPROJECT = tomllib.loads((ROOT / "pyproject.toml").read_text())


def fenced(language: str) -> list[str]:
    """The code blocks of docs/deploy.md whose fence names ``language`` ("" for none)."""
    blocks, current, kind = [], None, None
    for line in DEPLOY.splitlines():
        if line.startswith("```"):
            if current is None:
                current, kind = [], line[3:].strip()
            else:
                if kind == language:
                    blocks.append("\n".join(current) + "\n")
                current = None
        elif current is not None:
            current.append(line)
    assert current is None, "docs/deploy.md has an unclosed code block"
    return blocks


def links(fragment: str) -> list[str]:
    return re.findall(rf"<(https://[^>]*{re.escape(fragment)}[^>]*)>", DEPLOY)


def sizing_row(label: str) -> str:
    rows = [line for line in DEPLOY.splitlines() if line.startswith("| **" + label)]
    assert len(rows) == 1, f"the sizing table has {len(rows)} rows for {label!r}"
    return rows[0].split("|")[2]


def test_environment_yml_installs_exactly_the_pins_and_the_project():
    env = yaml.safe_load((ROOT / "environment.yml").read_text())
    assert env["channels"] == ["conda-forge"]
    conda = [d for d in env["dependencies"] if isinstance(d, str)]
    pip = [d for d in env["dependencies"] if isinstance(d, dict)]
    pythons = [d for d in conda if re.fullmatch(r"python\s*=+\s*[0-9.]+", d)]
    assert len(pythons) == 1 and sorted(conda) == sorted(pythons + ["pip"]), \
        f"conda installs only Python and pip (everything else comes from requirements.txt): {conda}"
    version = Version(re.split(r"=+", pythons[0])[1].strip())
    allowed = SpecifierSet(PYPROJECT["project"]["requires-python"])
    assert f"{version.major}.{version.minor}.0" in allowed, f"python {version} is outside requires-python {allowed}"
    assert (version.major, version.minor) == sys.version_info[:2], \
        f"Binder's python {version} is not the one make builds with ({sys.version_info[0]}.{sys.version_info[1]})"
    assert pip == [{"pip": ["-r requirements.txt", "-e ."]}], f"pip must install requirements.txt and the project: {pip}"
    for line in (ROOT / "requirements.txt").read_text().splitlines():
        if line.strip() and not line.startswith("#"):
            requirement = Requirement(line)
            assert len(requirement.specifier) == 1 and next(iter(requirement.specifier)).operator == "==", \
                f"requirements.txt pins exactly: {line!r}"


def test_binder_configuration_is_the_repository_root():
    assert not (ROOT / "binder").exists() and not (ROOT / ".binder").exists(), \
        "a binder/ folder would override the root's environment.yml"
    [link] = links("mybinder.org")
    parts = urllib.parse.urlsplit(link)
    assert re.fullmatch(r"/v2/gh/[\w.-]+/[\w.-]+/[\w.-]+", parts.path), link
    query = dict(urllib.parse.parse_qsl(parts.query, strict_parsing=True))
    assert urllib.parse.urlencode(query) == parts.query, f"the query is not URL-encoded as such: {parts.query}"
    assert query["urlpath"].startswith("lab/tree/")
    assert (ROOT / query["urlpath"].removeprefix("lab/tree/")).is_file(), query["urlpath"]


def test_the_nbgitpuller_link_is_well_formed():
    [link] = links("/hub/user-redirect/git-pull")
    parts = urllib.parse.urlsplit(link)
    assert parts.scheme == "https" and parts.netloc and parts.path == "/hub/user-redirect/git-pull", link
    query = dict(urllib.parse.parse_qsl(parts.query, strict_parsing=True))
    assert urllib.parse.urlencode(query) == parts.query, f"the query is not URL-encoded as such: {parts.query}"
    assert set(query) <= {"repo", "branch", "urlpath", "targetpath", "depth"} and {"repo", "urlpath"} <= set(query)
    repo = urllib.parse.urlsplit(query["repo"])
    assert repo.scheme == "https" and repo.netloc and repo.path.count("/") == 2, query["repo"]
    target = query.get("targetpath", repo.path.rsplit("/", 1)[1].removesuffix(".git"))
    prefix = f"lab/tree/{target}/"
    assert query["urlpath"].startswith(prefix), f"urlpath must open the clone's folder {target}: {query['urlpath']}"
    assert (ROOT / query["urlpath"].removeprefix(prefix)).is_file(), query["urlpath"]


def test_config_yaml_parses_with_the_sizing_tables_figures():
    blocks = [yaml.safe_load(b) for b in fenced("yaml")]
    [config] = [b for b in blocks if isinstance(b, dict) and "singleuser" in b]
    single = config["singleuser"]
    assert single["image"]["name"] and str(single["image"]["tag"])
    guarantee = re.search(r"\*\*([0-9]+) MiB\*\*", sizing_row("memory guarantee per user")).group(1)
    limit = re.search(r"\*\*([0-9]+) MiB\*\*", sizing_row("memory limit per user")).group(1)
    assert single["memory"] == {"guarantee": f"{guarantee}M", "limit": f"{limit}M"}, single["memory"]
    assert int(guarantee) < int(limit)
    per_core = float(re.search(r"\*\*([0-9.]+)\*\*", sizing_row("students per core")).group(1))
    assert per_core > 0 and single["cpu"]["guarantee"] == round(1 / per_core, 2), (per_core, single["cpu"])
    assert config["cull"]["enabled"] is True
    assert "SIZING_TABLE" not in DEPLOY, "the sizing table was never filled in"


def test_the_pip_line_installs_this_project():
    lines = [line for block in fenced("") for line in block.splitlines() if line.startswith("pip install ")]
    assert len(lines) == 1, lines
    requirement = Requirement(lines[0].removeprefix("pip install ").strip().strip('"'))
    assert requirement.name == PYPROJECT["project"]["name"] and requirement.url.startswith("git+https://")
