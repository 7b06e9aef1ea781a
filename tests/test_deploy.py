"""docs/deploy.md, environment.yml and .dockerignore: Binder and `make` build the same thing; the recipes hold.

- ``environment.yml`` installs exactly the pinned ``requirements.txt`` and the project, with a
  Python that ``requires-python`` allows and that ``make`` builds with (this venv's);
- the Zero to JupyterHub ``config.yaml`` is valid for the chart version the page names (the chart's own
  values schema and defaults, vendored in ``tests/data/``), sets an authenticator the chart's hub image
  ships with its allowed and admin users, and its memory and CPU are the sizing table's;
- the helm lines add the chart's repository and install that same chart version;
- the Dockerfile installs requirements.txt (with the Hub's jupyterhub), nbgitpuller pinned, the project,
  overrides.json into the Lab settings and the nbgrader panels off, as `make` does; what it COPYs is
  in the build context, and ``.dockerignore`` keeps the environments, build products and the class's
  private files out of it;
- integration: the Dockerfile's RUN lines, as the page has them, run in a fresh venv (pip resolving
  with ``--dry-run``); nbgitpuller, really installed at the Dockerfile's pin, pulls the link's branch
  twice, where a tag fails on the second click; Jupyter Server reads the optional kernel culling
  settings from the file the page mounts;
- the nbgitpuller, Binder and ``pip install`` links name the release, not ``main``, and open files
  that exist.

No container engine or cluster runs here: what is tested is the documents' form and what a Python
environment can show of them.
"""

from __future__ import annotations

import json
import os
import pathlib
import posixpath
import re
import shlex
import shutil
import subprocess
import sys
import tomllib
import urllib.parse

import jsonschema
import pytest
import yaml
from packaging.requirements import Requirement
from packaging.specifiers import SpecifierSet
from packaging.utils import canonicalize_name
from packaging.version import Version

ROOT = pathlib.Path(__file__).resolve().parent.parent
DEPLOY = (ROOT / "docs" / "deploy.md").read_text()
PYPROJECT = tomllib.loads((ROOT / "pyproject.toml").read_text())
VERSION = Version(PYPROJECT["project"]["version"])
DATA = ROOT / "tests" / "data"

# The three instructor panels `make` disables for students (Makefile, the $(STAMP) rule).
NBGRADER_PANELS = {"create-assignment", "formgrader", "course-list"}
SERVER_CONFIG = "jupyter-config/jupyter_server_config.d/cylplan.json"  # enables cylplan_lab_server
# What the build context must never hold: environments, build products, caches, the class's private files.
KEPT_OUT = [
    ".venv/bin/python", ".bench-extra/ompl/__init__.py", ".hub-node/node_modules/x.js", "classroom/notebooks",
    "build/lib/cylplan/arm.py", "firmware/build/host/cylplan_host", ".git/HEAD", "cylplan/__pycache__/arm.pyc",
    "tests/__pycache__/x.pyc", "cylplan/arm.cpython-311-x86_64-linux-gnu.so",
    "cylplan_compiled__mypyc.cpython-311-x86_64-linux-gnu.so", "lessons/gradebook.db",
    "lessons/submitted/alice/lesson-01-kinematics/lesson-01-kinematics.ipynb",
    "lessons/autograded/alice/lesson-01-kinematics/lesson-01-kinematics.ipynb",
    "lessons/feedback/alice/lesson-01-kinematics/lesson-01-kinematics.html",
    "lessons/source/lesson-01-kinematics/lesson-01-kinematics.ipynb", ".pytest_cache/README.md",
    ".hypothesis/examples/x", "demo/experiment-1.html", "docs/screens/00-welcome.png",
]
# Authenticator names (entry points) and the hub-image package each comes from.
AUTHENTICATOR_PACKAGES = {
    "native": "jupyterhub-nativeauthenticator", "nativeauthenticator.NativeAuthenticator": "jupyterhub-nativeauthenticator",
    "github": "oauthenticator", "generic-oauth": "oauthenticator", "azuread": "oauthenticator",
    "google": "oauthenticator", "cilogon": "oauthenticator", "ldapauthenticator": "jupyterhub-ldapauthenticator",
    "ltiauthenticator.lti13.auth.LTI13Authenticator": "jupyterhub-ltiauthenticator",
}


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


def pins(path: pathlib.Path) -> dict[str, Version]:
    """name -> exact version of a file of ``name==version`` lines (comments and blank lines skipped)."""
    found = {}
    for line in path.read_text().splitlines():
        line = line.split("#", 1)[0].strip()
        if line:
            requirement = Requirement(line)
            [specifier] = requirement.specifier
            assert specifier.operator == "==", line
            found[canonicalize_name(requirement.name)] = Version(specifier.version)
    return found


# --- the chart ------------------------------------------------------------------------------------------

def chart_version() -> str:
    """The chart version the page names in its text; it must be the one vendored in tests/data/."""
    named = set(re.findall(r"Zero to JupyterHub chart \*\*([0-9]+\.[0-9]+\.[0-9]+)\*\*", DEPLOY))
    assert len(named) == 1, f"docs/deploy.md names no single chart version: {named}"
    return named.pop()


def chart_data(version: str) -> pathlib.Path:
    folder = DATA / f"zero-to-jupyterhub-{version}"
    assert folder.is_dir(), f"the chart {version} named in docs/deploy.md has no vendored schema in {folder}"
    return folder


def hub_image_pins() -> dict[str, Version]:
    return pins(chart_data(chart_version()) / "hub-image-requirements.txt")


def helm_merge(defaults, overrides):
    """Helm's coalescing of a values file into the chart's defaults: maps merge, a null deletes, the rest replaces."""
    if not (isinstance(defaults, dict) and isinstance(overrides, dict)):
        return overrides
    merged = dict(defaults)
    for key, value in overrides.items():
        if value is None:
            merged.pop(key, None)
        else:
            merged[key] = helm_merge(defaults.get(key), value)
    return merged


def chart_yaml_blocks() -> tuple[dict, list[dict]]:
    """``config.yaml`` (the block that configures the hub) and the optional additions to it."""
    blocks = [yaml.safe_load(b) for b in fenced("yaml")]
    configs = [b for b in blocks if isinstance(b, dict) and "hub" in b and "singleuser" in b]
    assert len(configs) == 1, f"docs/deploy.md has {len(configs)} config.yaml blocks (with a hub: key)"
    return configs[0], [b for b in blocks if isinstance(b, dict) and b is not configs[0]]


def helm_commands() -> list[list[str]]:
    lines = []
    for block in fenced("sh"):
        for line in block.replace("\\\n", " ").splitlines():
            if line.strip().startswith("helm "):
                lines.append(shlex.split(line, comments=True))
    return lines


# --- the Dockerfile and its build context --------------------------------------------------------------

def dockerfile() -> list[tuple[str, str]]:
    """(INSTRUCTION, arguments) of the page's Dockerfile, continuation lines joined and comments dropped, as Docker does."""
    [text] = fenced("dockerfile")
    instructions, current = [], None
    for line in text.splitlines():
        if line.lstrip().startswith("#") or (current is None and not line.strip()):
            continue
        current = line if current is None else current + line  # Docker drops the backslash and the newline
        if current.endswith("\\"):
            current = current[:-1]
        else:
            word, _, rest = current.strip().partition(" ")
            instructions.append((word.upper(), rest.strip()))
            current = None
    assert current is None, "the Dockerfile ends in a continuation line"
    return instructions


def dockerfile_args() -> dict[str, str]:
    return dict(arg.split("=", 1) for word, arg in dockerfile() if word == "ARG")


def run_commands() -> list[str]:
    """Each ``&&``-separated command of every RUN, whitespace collapsed."""
    return [" ".join(part.split()) for word, run in dockerfile() if word == "RUN" for part in run.split("&&")]


def pip_installs() -> list[list[str]]:
    return [shlex.split(command)[2:] for command in run_commands() if command.startswith("pip install ")]


class DockerIgnore:
    """Docker's .dockerignore rules: root-anchored Go-style globs with ``**``; a match of a folder takes
    everything under it; the last matching line wins, ``!`` re-including."""

    def __init__(self, text: str):
        self.rules = []
        for line in text.splitlines():
            line = line.strip()
            if not line or line.startswith("#"):
                continue
            negate = line.startswith("!")
            pattern = posixpath.normpath(line.removeprefix("!").strip().lstrip("/"))
            self.rules.append((negate, re.compile(self._regex(pattern))))

    @staticmethod
    def _regex(pattern: str) -> str:
        out, i = "", 0
        while i < len(pattern):
            if pattern.startswith("**/", i):
                out, i = out + "(?:.*/)?", i + 3
            elif pattern.startswith("**", i):
                out, i = out + ".*", i + 2
            elif pattern[i] == "*":
                out, i = out + "[^/]*", i + 1
            elif pattern[i] == "?":
                out, i = out + "[^/]", i + 1
            elif pattern[i] == "[":
                end = pattern.index("]", i + 1)
                out, i = out + pattern[i:end + 1], end + 1
            elif pattern[i] == "\\":
                out, i = out + re.escape(pattern[i + 1]), i + 2
            else:
                out, i = out + re.escape(pattern[i]), i + 1
        return out + r"\Z"

    @property
    def negates(self) -> bool:
        return any(negate for negate, _ in self.rules)

    def excludes(self, path: str) -> bool:
        path = posixpath.normpath(path)
        candidates = [path] + [str(p) for p in pathlib.PurePosixPath(path).parents if str(p) != "."]
        excluded = False
        for negate, regex in self.rules:
            if any(regex.match(candidate) for candidate in candidates):
                excluded = not negate
        return excluded


def dockerignore() -> DockerIgnore:
    path = ROOT / ".dockerignore"
    assert path.is_file(), "the repository root has no .dockerignore: `docker build .` would send .venv/ too"
    return DockerIgnore(path.read_text())


def build_context() -> list[str]:
    """The files `docker build .` sends from this checkout: everything not excluded by .dockerignore."""
    ignore, found = dockerignore(), []
    assert not ignore.negates, "the walk below prunes excluded folders, which is only right without ! lines"
    for folder, dirs, files in os.walk(ROOT):
        relative = pathlib.Path(folder).relative_to(ROOT).as_posix()
        prefix = "" if relative == "." else relative + "/"
        dirs[:] = [d for d in dirs if not ignore.excludes(prefix + d)]
        found += [prefix + f for f in files if not ignore.excludes(prefix + f)]
    return found


# --- the links ------------------------------------------------------------------------------------------

def release_tag() -> str:
    return f"v{VERSION}"


def release_branch() -> str:
    return f"release-{VERSION.major}.{VERSION.minor}"


def nbgitpuller_query() -> dict[str, str]:
    [link] = links("/hub/user-redirect/git-pull")
    return dict(urllib.parse.parse_qsl(urllib.parse.urlsplit(link).query, strict_parsing=True))


# --- environment.yml and the links (the checks this file had first) -------------------------------------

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
    config, _ = chart_yaml_blocks()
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


# --- the links name the release -------------------------------------------------------------------------

def test_the_links_and_the_image_name_the_release_not_main():
    """The image's cylplan and the notebooks students get must be one release: no link follows main."""
    [binder] = links("mybinder.org")
    ref = urllib.parse.urlsplit(binder).path.rsplit("/", 1)[1]
    assert ref == release_tag(), f"the Binder link launches {ref!r}, not the release tag {release_tag()}"
    [pip_line] = [line for block in fenced("") for line in block.splitlines() if line.startswith("pip install ")]
    url = Requirement(pip_line.removeprefix("pip install ").strip().strip('"')).url
    assert url.rsplit("@", 1)[1] == release_tag(), f"the pip line installs {url!r}, not the tag {release_tag()}"
    branch = nbgitpuller_query().get("branch")
    # nbgitpuller 1.3.0 cannot pull a tag twice (test_nbgitpuller_pulls_the_links_branch_again): the link
    # names the release branch, which the page has the maintainer make at the tag.
    assert branch == release_branch(), f"the nbgitpuller link follows {branch!r}, not {release_branch()}"
    assert f"git branch {release_branch()} {release_tag()}" in DEPLOY, "the page does not make the branch at the tag"
    assert f"--branch {release_tag()}" in DEPLOY, "the image is not built from a checkout of the release tag"
    config, _ = chart_yaml_blocks()
    assert config["singleuser"]["image"]["tag"] == str(VERSION), \
        f"the image tag {config['singleuser']['image']['tag']!r} is not the release {VERSION}"
    assert not re.search(r"[/@=]main\b", " ".join(links("") + [pip_line])), "a link still follows main"


# --- config.yaml against the chart ----------------------------------------------------------------------

def test_config_yaml_is_valid_for_the_chart_version_named():
    version = chart_version()
    folder = chart_data(version)
    schema = json.loads((folder / "values.schema.json").read_text())
    defaults = yaml.safe_load((folder / "values.yaml").read_text())
    validator = jsonschema.Draft7Validator(schema)
    assert not list(validator.iter_errors(defaults)), "the vendored defaults do not pass their own schema"
    config, additions = chart_yaml_blocks()
    values = helm_merge(defaults, config)
    errors = [f"{e.json_path}: {e.message}" for e in validator.iter_errors(values)]
    assert not errors, f"config.yaml fails the chart {version} values schema: {errors}"
    assert additions, "the page's optional config.yaml addition (idle kernels) is gone"
    for addition in additions:
        errors = [f"{e.json_path}: {e.message}" for e in validator.iter_errors(helm_merge(values, addition))]
        assert not errors, f"an addition to config.yaml fails the chart {version} values schema: {errors}"


def test_config_yaml_sets_an_authenticator_the_hub_image_ships():
    config, _ = chart_yaml_blocks()
    hub_config = config["hub"]["config"]
    authenticator = hub_config["JupyterHub"]["authenticator_class"]
    assert authenticator != "dummy", "the chart's default DummyAuthenticator lets anyone in with any name"
    package = AUTHENTICATOR_PACKAGES.get(authenticator)
    assert package, f"unknown authenticator {authenticator!r}"
    hub = hub_image_pins()
    assert canonicalize_name(package) in hub, f"the chart's hub image has no {package} for {authenticator!r}"
    users = hub_config["Authenticator"]
    assert users["admin_users"] and all(isinstance(u, str) for u in users["admin_users"]), users
    assert users["allowed_users"] and all(isinstance(u, str) for u in users["allowed_users"]), users
    assert not users.get("allow_all"), "allow_all would let in anyone who can sign up"
    if package == "jupyterhub-nativeauthenticator":
        assert hub_config["NativeAuthenticator"].get("open_signup") is False, \
            "open_signup authorizes every sign-up without an admin"
    assert f"`{package}` {hub[canonicalize_name(package)]}" in DEPLOY, \
        f"the page does not name the hub image's {package} {hub[canonicalize_name(package)]}"
    https = config["proxy"]["https"]
    [link] = links("/hub/user-redirect/git-pull")
    assert https["enabled"] is True and https["hosts"] == [urllib.parse.urlsplit(link).netloc], \
        "passwords cross plain HTTP, or the certificate is not for the Hub the links name"


def test_the_helm_lines_install_the_chart_version_named():
    version = chart_version()
    chart_data(version)
    commands = helm_commands()
    assert ["helm", "repo", "add", "jupyterhub", "https://hub.jupyter.org/helm-chart/"] in commands, commands
    assert ["helm", "repo", "update"] in commands, commands
    [upgrade] = [c for c in commands if c[1:2] == ["upgrade"]]
    assert {"--cleanup-on-fail", "--install", "--create-namespace"} <= set(upgrade), upgrade

    def option(name):
        assert upgrade.count(name) == 1, f"{name} is not given once: {upgrade}"
        return upgrade[upgrade.index(name) + 1]

    assert option("--version") == version, f"helm installs chart {option('--version')}, the page names {version}"
    assert option("--values") == "config.yaml" and option("--namespace")
    positional = [word for i, word in enumerate(upgrade[2:], 2)
                  if not word.startswith("-") and upgrade[i - 1] not in {"--namespace", "--version", "--values"}]
    assert positional[1:] == ["jupyterhub/jupyterhub"] and positional[0], positional
    hub = hub_image_pins()["jupyterhub"]
    assert f"runs **JupyterHub {hub}**" in DEPLOY, f"the page does not say that chart {version} runs JupyterHub {hub}"


# --- the Dockerfile ---------------------------------------------------------------------------------------

def test_the_image_runs_the_hubs_jupyterhub():
    """The single-user server's jupyterhub must be of the Hub's major version; the image takes the Hub's own."""
    hub = hub_image_pins()["jupyterhub"]
    image = Version(dockerfile_args()["JUPYTERHUB_VERSION"])
    assert image.major == hub.major, f"the image's jupyterhub {image} is not of the Hub's major version ({hub})"
    assert image == hub, f"the image's jupyterhub {image} is not the Hub's {hub}"
    assert "jupyterhub" in pins(ROOT / "requirements.txt"), "requirements.txt has no jupyterhub pin to replace"
    sed = [shlex.split(c) for c in run_commands() if c.startswith("sed ")]
    assert len(sed) == 1, "no single sed line sets the image's jupyterhub pin"
    [sed] = sed
    assert sed[1:3] == ["s/^jupyterhub==.*/jupyterhub==${JUPYTERHUB_VERSION}/", "requirements.txt"] and sed[-2] == ">", sed
    requirements = [i for i in pip_installs() if "-r" in i]
    assert len(requirements) == 1, f"no single pip line installs a requirements file: {pip_installs()}"
    [requirements] = requirements
    assert requirements[requirements.index("-r") + 1] == sed[-1], \
        f"pip installs {requirements}, not the file the sed writes ({sed[-1]})"


def test_the_dockerfile_installs_what_the_notebooks_need():
    instructions = dockerfile()
    assert instructions[0] == ("FROM", f"python:{sys.version_info[0]}.{sys.version_info[1]}-slim"), instructions[0]
    installs = pip_installs()
    requirements = [i for i in installs if "-r" in i]
    assert len(requirements) == 1, installs
    [requirements] = requirements
    extra = [Requirement(word) for word in requirements if not word.startswith("-") and word != requirements[requirements.index("-r") + 1]]
    assert [r.name for r in extra] == ["nbgitpuller"] and str(extra[0].specifier).startswith("=="), \
        f"nbgitpuller, pinned, resolves with the pins (so it cannot move one): {requirements}"
    [project] = [i for i in installs if "." in i]
    assert {"--no-deps", "--no-build-isolation"} <= set(project), project
    built = pins(ROOT / "requirements.txt")
    for requirement in map(Requirement, PYPROJECT["build-system"]["requires"]):
        name = canonicalize_name(requirement.name)
        assert name in built and built[name] in requirement.specifier, \
            f"--no-build-isolation builds with requirements.txt's {name} {built.get(name)}, outside {requirement}"
    commands = " ".join(run_commands())
    apt = re.search(r"apt-get install ([^&;]*)", commands).group(1).split()
    assert {"gcc", "libc6-dev", "git"} <= set(apt), f"mypyc needs gcc and libc6-dev, nbgitpuller git: {apt}"
    disabled = set(re.findall(r"for p in ([^;]*); do jupyter labextension disable --level=sys_prefix \"@jupyter/nbgrader:\$p\"", commands))
    assert len(disabled) == 1 and set(disabled.pop().split()) == NBGRADER_PANELS, commands
    makefile = (ROOT / "Makefile").read_text()
    assert set(re.search(r"for plugin in ([^;]*); do", makefile).group(1).split()) == NBGRADER_PANELS, \
        "make disables other nbgrader panels than this test knows"
    assert 'cp overrides.json "$settings/overrides.json"' in commands
    assert f'cp {SERVER_CONFIG} "$config/cylplan.json"' in commands, "the image does not enable cylplan_lab_server"
    assert "config=\"$(python -c 'import sys; print(sys.prefix)')/etc/jupyter/jupyter_server_config.d\"" in commands
    assert f"cp {SERVER_CONFIG} $(SERVER_CONFIG)/cylplan.json" in makefile, "make does not enable cylplan_lab_server"
    assert "settings=\"$(python -c 'import sys; print(sys.prefix)')/share/jupyter/lab/settings\"" in commands
    defaults = yaml.safe_load((chart_data(chart_version()) / "values.yaml").read_text())["singleuser"]
    assert f"useradd --create-home --uid {defaults['uid']} jovyan" in commands, "the chart runs user pods as uid 1000"
    assert ("USER", "jovyan") in instructions and ("WORKDIR", defaults["storage"]["homeMountPath"]) in instructions
    assert instructions[-1] == ("CMD", '["jupyterhub-singleuser"]') and defaults["cmd"] == "jupyterhub-singleuser"


def test_everything_the_dockerfile_copies_is_in_the_build_context():
    ignore = dockerignore()
    copies = [shlex.split(arguments) for word, arguments in dockerfile() if word == "COPY"]
    assert copies, "the Dockerfile copies nothing"
    for *sources, _ in copies:
        for source in sources:
            assert (ROOT / source).exists(), f"the Dockerfile copies {source}, which does not exist"
            assert not ignore.excludes(source), f"the Dockerfile copies {source}, which .dockerignore keeps out"
    copied = {source for *sources, _ in copies for source in sources}
    needed = {"requirements.txt", "overrides.json", "jupyter-config", "pyproject.toml", "setup.py",
              PYPROJECT["project"]["readme"], "cylplan", "cylplan_lab_server.py"}
    assert needed <= copied, f"the image build needs {needed - copied} too"


def test_dockerignore_keeps_heavy_and_private_paths_out():
    ignore = dockerignore()
    for path in KEPT_OUT:
        assert ignore.excludes(path), f".dockerignore lets {path} into the build context"
    tracked = subprocess.run(["git", "ls-files"], cwd=ROOT, capture_output=True, text=True, check=True).stdout.split()
    for path in tracked:
        if path.startswith(("cylplan/", "jupyter-config/")) or path in {"requirements.txt", "overrides.json",
                                                                         "pyproject.toml", "setup.py", "README.md",
                                                                         "LICENSE", "cylplan_lab_server.py"}:
            assert not ignore.excludes(path), f".dockerignore keeps out {path}, which the image build needs"
    context = build_context()
    heavy = [p for p in context if p.split("/")[0] in {".venv", ".git", ".bench-extra", ".hub-node", "build", "lessons"}
             or p.endswith((".so", ".pyc")) or "__pycache__" in p]
    assert not heavy, f"the build context holds {heavy[:5]}"
    size = sum((ROOT / p).stat().st_size for p in context if (ROOT / p).is_file())
    assert size < 20 * 2**20, f"the build context is {size / 2**20:.0f} MiB"


# --- integration: what a Python environment can show of the recipes -----------------------------------

OUTER_PIP = [sys.executable, "-m", "pip"]


def fresh_venv(path: pathlib.Path) -> pathlib.Path:
    """An empty venv (no pip: this environment's pip acts on it with --python)."""
    subprocess.run([sys.executable, "-m", "venv", "--without-pip", str(path)], check=True)
    return path / "bin" / "python"


def quiet_env(home: pathlib.Path) -> dict[str, str]:
    env = {k: v for k, v in os.environ.items() if k not in {"VIRTUAL_ENV", "PYTHONPATH", "PYTHONHOME"}}
    env.update(HOME=str(home), PIP_DISABLE_PIP_VERSION_CHECK="1", PIP_NO_INPUT="1")
    return env


@pytest.mark.integration
def test_the_dockerfiles_install_lines_run_in_a_clean_venv(tmp_path):
    """The Dockerfile as the page has it, in order: COPY from the build context, RUN under /bin/sh, with a
    fresh venv as the image's Python. pip only resolves (--dry-run, --report): a real install of the pins
    takes minutes, but a missing or mistyped package or version fails the resolve all the same. `jupyter`
    only records its arguments; apt-get's RUN (the system packages) is skipped."""
    home = tmp_path / "home"
    home.mkdir()
    image = tmp_path / "image"
    venv_python = fresh_venv(tmp_path / "venv")
    venv = venv_python.parent.parent
    env = quiet_env(home)
    # The project's line builds with --no-build-isolation, importing setuptools from the environment that the
    # requirements line (only resolved here) would have filled: install that one pin for real.
    setuptools = pins(ROOT / "requirements.txt")["setuptools"]
    subprocess.run(OUTER_PIP + ["--python", str(venv_python), "install", "--quiet", f"setuptools=={setuptools}"],
                   check=True, env=env, capture_output=True)
    shims, reports, jupyter_log = tmp_path / "shims", tmp_path / "reports", tmp_path / "jupyter.log"
    shims.mkdir()
    reports.mkdir()
    # A script, not a symlink: Python finds its venv from the path it is started by.
    (shims / "python").write_text(f'#!/bin/sh\nexec {shlex.quote(str(venv_python))} "$@"\n')
    (shims / "pip").write_text(
        "#!/bin/sh\n"
        f'report={shlex.quote(str(reports))}/$(ls {shlex.quote(str(reports))} | wc -l).json\n'
        f'exec {shlex.join(OUTER_PIP)} --python {shlex.quote(str(venv_python))} "$@" --dry-run --quiet --report "$report"\n')
    (shims / "jupyter").write_text(f'#!/bin/sh\necho "$*" >> {shlex.quote(str(jupyter_log))}\n')
    for shim in ("python", "pip", "jupyter"):
        (shims / shim).chmod(0o755)
    env["PATH"] = f"{shims}:/usr/local/bin:/usr/bin:/bin"
    env.update(dockerfile_args())
    prefix = subprocess.run(["python", "-c", "import sys; print(sys.prefix)"], env=env, capture_output=True, text=True,
                            check=True).stdout.strip()
    assert pathlib.Path(prefix) == venv, f"the image's python is not the fresh venv but {prefix}"

    ignore, workdir, runs = dockerignore(), image, []
    for word, arguments in dockerfile():
        if word == "USER":
            break  # what follows runs as the student
        if word == "WORKDIR":
            workdir = image / arguments.lstrip("/")
            workdir.mkdir(parents=True, exist_ok=True)
        elif word == "COPY":
            *sources, destination = shlex.split(arguments)
            target = workdir / destination
            for source in sources:
                if (ROOT / source).is_dir():
                    for file in (ROOT / source).rglob("*"):
                        relative = file.relative_to(ROOT).as_posix()
                        if file.is_file() and not ignore.excludes(relative):
                            (target / file.relative_to(ROOT / source)).parent.mkdir(parents=True, exist_ok=True)
                            shutil.copy2(file, target / file.relative_to(ROOT / source))
                else:
                    target.mkdir(parents=True, exist_ok=True)
                    shutil.copy2(ROOT / source, target / pathlib.Path(source).name)
        elif word == "RUN":
            if "apt-get" in arguments:
                continue
            runs.append(arguments)
            done = subprocess.run(["/bin/sh", "-ec", arguments], cwd=workdir, env=env, capture_output=True, text=True,
                                  timeout=300)
            assert done.returncode == 0, f"RUN {arguments}\nfailed:\n{done.stdout}\n{done.stderr}"
    assert len(runs) >= 2, runs

    [requirements_report, project_report] = [json.loads((reports / f"{i}.json").read_text()) for i in range(2)]
    # setuptools, installed above, is already satisfied: the report lists only what it would install.
    resolved = {"setuptools": setuptools} | {canonicalize_name(i["metadata"]["name"]): Version(i["metadata"]["version"])
                                             for i in requirements_report["install"]}
    expected = pins(ROOT / "requirements.txt") | {"jupyterhub": Version(dockerfile_args()["JUPYTERHUB_VERSION"])}
    [nbgitpuller] = [Requirement(w) for i in pip_installs() for w in i if w.startswith("nbgitpuller")]
    expected["nbgitpuller"] = Version(next(iter(nbgitpuller.specifier)).version)
    assert resolved == expected, {n: (resolved.get(n), expected.get(n)) for n in resolved.keys() | expected.keys()
                                  if resolved.get(n) != expected.get(n)}
    [project] = project_report["install"]
    assert project["metadata"]["name"] == PYPROJECT["project"]["name"]
    assert Version(project["metadata"]["version"]) == VERSION

    disabled = jupyter_log.read_text().splitlines()
    assert sorted(disabled) == sorted(f"labextension disable --level=sys_prefix @jupyter/nbgrader:{p}"
                                      for p in NBGRADER_PANELS), disabled

    from jupyterlab.commands import get_app_dir
    settings = pathlib.Path(get_app_dir()).relative_to(sys.prefix) / "settings" / "overrides.json"
    assert (venv / settings).is_file(), f"overrides.json is not where JupyterLab reads it, sys.prefix/{settings}"
    assert (venv / settings).read_text() == (ROOT / "overrides.json").read_text()
    assert_server_extension_enabled(venv)


def assert_server_extension_enabled(venv: pathlib.Path) -> None:
    """The environment's Jupyter servers load cylplan_lab_server: its config is where jupyter_server reads it."""
    from jupyter_core.paths import ENV_CONFIG_PATH

    folder = pathlib.Path(ENV_CONFIG_PATH[0]).relative_to(sys.prefix) / "jupyter_server_config.d"
    installed = venv / folder / "cylplan.json"
    assert installed.is_file(), f"cylplan.json is not where jupyter_server reads it, sys.prefix/{folder}"
    assert installed.read_text() == (ROOT / SERVER_CONFIG).read_text()
    assert json.loads(installed.read_text())["ServerApp"]["jpserver_extensions"] == {"cylplan_lab_server": True}


def git(*args, cwd, env):
    return subprocess.run(["git", *args], cwd=cwd, env=env, check=True, capture_output=True, text=True)


@pytest.mark.integration
def test_nbgitpuller_pulls_the_links_branch_again(tmp_path):
    """nbgitpuller at the Dockerfile's pin, really installed: the link's release branch clones on the first
    click and merges an update on the next, keeping the student's edit; the release tag clones, and then
    fails on the next click (why the link names a branch). Its server extension is on once installed."""
    [pinned] = [Requirement(w) for i in pip_installs() for w in i if w.startswith("nbgitpuller")]
    home = tmp_path / "home"
    home.mkdir()
    env = quiet_env(home) | {"GIT_CONFIG_NOSYSTEM": "1", "GIT_AUTHOR_NAME": "maintainer", "GIT_COMMITTER_NAME": "maintainer",
                             "GIT_AUTHOR_EMAIL": "m@example.edu", "GIT_COMMITTER_EMAIL": "m@example.edu"}
    venv_python = fresh_venv(tmp_path / "venv")
    subprocess.run(OUTER_PIP + ["--python", str(venv_python), "install", "--quiet", "--no-deps", str(pinned)],
                   check=True, env=env, capture_output=True)
    venv = venv_python.parent.parent
    extension = json.loads((venv / "etc/jupyter/jupyter_server_config.d/nbgitpuller.json").read_text())
    assert extension == {"ServerApp": {"jpserver_extensions": {"nbgitpuller": True}}}
    [site] = (venv / "lib").glob("python*/site-packages")
    # nbgitpuller's own dependencies (jupyter_server, tornado) are this environment's, the same pins as the image's.
    pull_env = env | {"PYTHONPATH": str(site)}

    upstream = tmp_path / "upstream"
    upstream.mkdir()
    git("init", "--quiet", "--initial-branch=main", cwd=upstream, env=env)
    (upstream / "notebooks").mkdir()
    shutil.copy2(ROOT / "notebooks" / "00-welcome.ipynb", upstream / "notebooks")
    git("add", ".", cwd=upstream, env=env)
    git("commit", "--quiet", "-m", "release", cwd=upstream, env=env)
    git("tag", "-a", release_tag(), "-m", release_tag(), cwd=upstream, env=env)
    git("branch", release_branch(), release_tag(), cwd=upstream, env=env)
    url = upstream.as_uri()

    def click(branch, folder):
        # nbgitpuller's command line (gitpuller URL BRANCH DIR), what its /git-pull handler runs in the server
        return subprocess.run([sys.executable, "-c", "from nbgitpuller.pull import main; main()", url, branch, str(folder)],
                              env=pull_env, capture_output=True, text=True, timeout=120)

    branch = nbgitpuller_query()["branch"]
    student = home / "cylplan"
    first = click(branch, student)
    assert first.returncode == 0, first.stdout + first.stderr
    with open(student / "notebooks" / "00-welcome.ipynb", "a") as notebook:
        notebook.write("\n")  # the student's edit
    edited = (student / "notebooks" / "00-welcome.ipynb").read_text()
    git("checkout", "--quiet", branch, cwd=upstream, env=env)
    (upstream / "notebooks" / "fix.txt").write_text("a fix release\n")
    git("add", ".", cwd=upstream, env=env)
    git("commit", "--quiet", "-m", "fix", cwd=upstream, env=env)
    again = click(branch, student)
    assert again.returncode == 0, again.stdout + again.stderr
    assert (student / "notebooks" / "fix.txt").is_file(), "the second click did not merge the update"
    assert (student / "notebooks" / "00-welcome.ipynb").read_text() == edited, "the second click lost the student's edit"

    by_tag = home / "by-tag"
    assert click(release_tag(), by_tag).returncode == 0, "nbgitpuller no longer clones a tag"
    assert click(release_tag(), by_tag).returncode != 0, \
        "nbgitpuller now pulls a tag again: the link may name the tag itself (docs/deploy.md says it cannot)"


@pytest.mark.integration
def test_jupyter_server_reads_the_kernel_culling_file(tmp_path):
    """The optional addition mounts MappingKernelManager settings where Jupyter Server reads its config:
    ``jupyter_server_config.json`` in ``sys.prefix/etc/jupyter`` (``/usr/local`` in the python image)."""
    from jupyter_core.paths import jupyter_config_path
    from jupyter_server.services.kernels.kernelmanager import MappingKernelManager

    _, additions = chart_yaml_blocks()
    files = [f for a in additions for f in a.get("singleuser", {}).get("extraFiles", {}).values()]
    [entry] = [f for f in files if "MappingKernelManager" in f.get("data", {})]
    mount = pathlib.PurePosixPath(entry["mountPath"])
    assert mount.name == "jupyter_server_config.json", f"Jupyter Server reads no config from {mount}"
    assert mount.parent == pathlib.PurePosixPath("/usr/local/etc/jupyter"), mount
    assert os.path.join(sys.prefix, "etc", "jupyter") in jupyter_config_path(), "sys.prefix/etc/jupyter is no config folder"
    settings = entry["data"]["MappingKernelManager"]
    unknown = set(settings) - set(MappingKernelManager.class_trait_names(config=True))
    assert not unknown, f"MappingKernelManager has no settings {unknown}"

    folder = tmp_path / "etc" / "jupyter"
    (folder / "jupyter_server_config.d").mkdir(parents=True)
    (folder / mount.name).write_text(json.dumps(entry["data"]))
    # The same settings in the .d folder are not read: that folder only enables extensions.
    (folder / "jupyter_server_config.d" / "ignored.json").write_text(json.dumps({"MappingKernelManager": {"cull_interval": 7}}))
    read = subprocess.run(
        [sys.executable, "-c", "import json; from jupyter_server.serverapp import ServerApp; app = ServerApp(); "
         "app.load_config_file(); print(json.dumps(dict(app.config.MappingKernelManager)))"],
        env=quiet_env(tmp_path) | {"JUPYTER_CONFIG_PATH": str(folder), "JUPYTER_CONFIG_DIR": str(tmp_path / "user")},
        capture_output=True, text=True, timeout=60, check=True)
    assert json.loads(read.stdout.strip().splitlines()[-1]) == settings, read.stdout + read.stderr


@pytest.mark.integration
def test_binders_postbuild_installs_the_lab_settings_make_lab_installs(tmp_path):
    """repo2docker runs postBuild after environment.yml: it must put overrides.json where that Python's Lab
    reads it (here a fresh venv stands for Binder's environment)."""
    venv = tmp_path / "binder-env"
    subprocess.run([sys.executable, "-m", "venv", "--without-pip", str(venv)], check=True, timeout=120)
    env = dict(os.environ, PATH=f"{venv / 'bin'}{os.pathsep}{os.environ['PATH']}")
    done = subprocess.run(["bash", str(ROOT / "postBuild")], cwd=ROOT, env=env, capture_output=True, text=True,
                          timeout=120)
    assert done.returncode == 0, done.stderr
    installed = venv / "share" / "jupyter" / "lab" / "settings" / "overrides.json"
    assert installed.read_text() == (ROOT / "overrides.json").read_text()
    settings = json.loads(installed.read_text())
    assert settings["@jupyter-widgets/jupyterlab-manager:plugin"]["saveState"] is True
    assert_server_extension_enabled(venv)


def test_the_exchange_addition_names_the_course_and_the_mounted_exchange(tmp_path):
    """The nbgrader config the exchange addition mounts is read by nbgrader and names the mounted folder."""
    from jupyter_core.paths import SYSTEM_CONFIG_PATH

    _, additions = chart_yaml_blocks()
    storage = [a["singleuser"]["storage"] for a in additions if "storage" in a.get("singleuser", {})]
    [mount] = [m["mountPath"] for s in storage for m in s["extraVolumeMounts"]]
    files = [f for a in additions for f in a.get("singleuser", {}).get("extraFiles", {}).values()]
    [config] = [f for f in files if f["mountPath"].endswith("nbgrader_config.py")]
    assert str(pathlib.PurePosixPath(config["mountPath"]).parent) in SYSTEM_CONFIG_PATH
    path = tmp_path / "nbgrader_config.py"
    path.write_text(config["stringData"])
    from traitlets.config.loader import PyFileConfigLoader

    loaded = PyFileConfigLoader(path.name, str(tmp_path)).load_config()
    assert loaded.Exchange.root == mount and loaded.CourseDirectory.course_id == "cylplan"


def test_the_instructors_run_as_a_uid_of_their_own():
    """The chart addition's uid hook gives admins (the instructors) 1001 and everyone else the image's 1000."""
    from types import SimpleNamespace

    from traitlets.config import Config

    _, additions = chart_yaml_blocks()
    [hook] = [a["hub"]["extraConfig"]["instructor-uid"] for a in additions if "extraConfig" in a.get("hub", {})]
    config = Config()
    exec(compile(hook, "instructor-uid", "exec"), {"c": config})  # the hub runs extraConfig this way
    server_uid = config.KubeSpawner.uid
    assert server_uid(SimpleNamespace(user=SimpleNamespace(admin=True, name="instructor"))) == 1001
    assert server_uid(SimpleNamespace(user=SimpleNamespace(admin=False, name="student01"))) == 1000


def as_student(*command: str) -> subprocess.CompletedProcess:
    """A command run as uid 1000 (every student's server on the chart), not as the instructor."""
    return subprocess.run(["setpriv", "--reuid=1000", "--regid=100", "--clear-groups", *command],
                          capture_output=True, text=True, timeout=30)


def test_a_student_uid_cannot_list_the_exchange_s_submissions_or_feedback(tmp_path):
    """nbgrader's own release, then uid 1000: it can fetch and submit, and list neither inbound/ nor feedback/."""
    if os.getuid() != 0 or not shutil.which("setpriv"):
        pytest.skip("acting as a second uid needs root and util-linux's setpriv")
    import tempfile

    top = pathlib.Path(tempfile.mkdtemp(prefix="cylplan-exchange-"))  # outside pytest's root-only folder
    try:
        top.chmod(0o755)
        course, exchange = top / "course", top / "exchange"
        released = course / "release" / "lesson-01-kinematics"
        released.mkdir(parents=True)
        notebook = ROOT / "lessons" / "release" / "lesson-01-kinematics" / "lesson-01-kinematics.ipynb"
        shutil.copy(notebook, released)
        exchange.mkdir()
        exchange.chmod(0o777)
        feedback = course / "feedback" / "student01" / "lesson-01-kinematics"
        feedback.mkdir(parents=True)
        (feedback / "lesson-01-kinematics.html").write_text("<p>5 of 5</p>")
        (feedback / "timestamp.txt").write_text("2026-12-18 10:00:00.000000 UTC")
        (feedback / "submission_secret.txt").write_text("a secret made at submission")
        from nbgrader.coursedir import CourseDirectory
        from nbgrader.exchange.default import ExchangeReleaseAssignment, ExchangeReleaseFeedback
        from traitlets.config import Config

        config = Config()  # what `nbgrader release_assignment|release_feedback lesson-01-kinematics` run with
        config.CourseDirectory.root, config.CourseDirectory.course_id = str(course), "cylplan"
        config.CourseDirectory.assignment_id, config.Exchange.root = "lesson-01-kinematics", str(exchange)
        for step in (ExchangeReleaseAssignment, ExchangeReleaseFeedback):  # nbgrader's own, in this process
            step(coursedir=CourseDirectory(config=config), config=config).start()
        shared = exchange / "cylplan"
        outbound = shared / "outbound" / "lesson-01-kinematics" / notebook.name
        assert as_student("cat", str(outbound)).returncode == 0  # fetching works
        submission = shared / "inbound" / "student01+lesson-01-kinematics+2026-12-18 10:00:00.000000 UTC+Xq3r"
        added = as_student("sh", "-c", f"echo submitted > '{submission}'")
        assert added.returncode == 0, added.stderr  # submitting works
        for folder in ("inbound", "feedback"):
            listed = as_student("ls", str(shared / folder))
            assert listed.returncode != 0 and "Permission denied" in listed.stderr, (folder, listed)
            assert submission.name not in listed.stdout
    finally:
        shutil.rmtree(top, ignore_errors=True)
