"""The documentation as a reader meets it: within its size budget, free of commit hashes, every
relative link and every docs/ reference in the code pointing at something that exists, and the
shell commands of the README, the tutorial and the how-tos run as written.

Each page's fenced ```bash blocks run in order in one bash process (so a node started in the
background in one block is stopped by a later one), in a fresh folder, with a ROS_DOMAIN_ID of
this test alone, `set -e -o pipefail`, and a timeout; the documented commands carry their own
short durations. A block that cannot run here is listed in SKIP with its reason; a SKIP entry
that matches no block fails, so the list cannot go stale."""
import os
import re
import shlex
import signal
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
DOCS = REPO / "docs"
RESULTS = DOCS / "results"
README = REPO / "README.md"

PAGE_BUDGET = 10_000        # characters of one page of docs/ (results/ excluded)
DOCS_BUDGET = 60_000        # all of them together
README_BUDGET = 15_000
COMMIT_HASH = re.compile(r"\b[0-9a-f]{7,40}\b")

# Pages whose shell commands must work as written.
RUNNABLE = ["README.md", "docs/tutorial.md", *sorted(
    str(p.relative_to(REPO)) for p in DOCS.glob("howto_*.md"))]

# (page, how the block's first command starts): why it does not run here.
SKIP = {
    ("README.md", "python3 -m venv .venv"): "installs packages",
    ("README.md", "python -m pytest -q"): "the whole suite (this test is part of it)",
    ("README.md", "ros2 launch sph_ros"): "needs a system ROS 2 install with colcon and launch",
    ("docs/tutorial.md", "python3 -m venv .venv"): "installs packages",
    ("docs/tutorial.md", "rerun sph_demo.rrd"): "opens a viewer",
    ("docs/howto_run_node.md", "colcon build"): "needs a system ROS 2 install with colcon",
    ("docs/howto_record.md", "rerun run.rrd"): "opens a viewer",
    ("docs/howto_benchmark.md", "sph_bench precision --quick"): "too long (minutes per plan)",
    ("docs/howto_benchmark.md", "python3 -m venv ~/peers-venv"): "installs packages",
    ("docs/howto_benchmark.md", "sph_bench precision --quick --out docs/results"):
        "too long, and rewrites the committed results",
    ("docs/howto_validate.md", "sph_bench precision --validation-only"): "too long (minutes)",
    ("docs/howto_validate.md", "python -m pytest -q test/test_impact.py"):
        "runs other tests of the suite (minutes)",
}
BLOCK_TIMEOUT = {"README.md": 30, "docs/tutorial.md": 90}     # seconds; others: DEFAULT_TIMEOUT
DEFAULT_TIMEOUT = 90


def pages() -> list[Path]:
    return sorted(p for p in DOCS.rglob("*.md") if RESULTS not in p.parents)


def bash_blocks(page: str) -> list[str]:
    text = (REPO / page).read_text()
    return re.findall(r"^```bash\n(.*?)^```", text, flags=re.S | re.M)


def first_command(block: str) -> str:
    return next(line.strip() for line in block.splitlines()
                if line.strip() and not line.strip().startswith("#"))


def skip_reason(page: str, block: str) -> str | None:
    command = first_command(block)
    matches = [(len(start), reason) for (p, start), reason in SKIP.items()
               if p == page and command.startswith(start)]
    return max(matches)[1] if matches else None


# ---- size, hashes, links ----------------------------------------------------------------------

def test_the_docs_fit_their_budget():
    sizes = {str(p.relative_to(REPO)): len(p.read_text()) for p in pages()}
    over = {p: n for p, n in sizes.items() if n > PAGE_BUDGET}
    assert not over, f"pages over {PAGE_BUDGET} characters: {over}"
    assert sum(sizes.values()) <= DOCS_BUDGET, f"docs/ holds {sum(sizes.values())} characters"
    assert len(README.read_text()) <= README_BUDGET


def test_no_commit_hash_outside_the_results():
    found = [f"{p.relative_to(REPO)}:{n}: {line.strip()}" for p in [README, *pages()]
             for n, line in enumerate(p.read_text().splitlines(), 1) if COMMIT_HASH.search(line)]
    assert not found, "\n".join(found)


def slug(heading: str) -> str:
    """GitHub's anchor of a Markdown heading."""
    text = re.sub(r"[`*_]", "", heading.strip().lower())
    return re.sub(r"[^\w\- ]", "", text).replace(" ", "-")


def anchors(page: Path) -> set[str]:
    return {slug(h) for h in re.findall(r"^#+ (.*)$", page.read_text(), flags=re.M)}


def test_every_relative_link_resolves():
    broken = []
    for page in [README, *pages()]:
        text = re.sub(r"^```.*?^```", "", page.read_text(), flags=re.S | re.M)
        for target in re.findall(r"\]\(([^)\s]+)\)", text):
            if re.match(r"[a-z]+:", target):
                continue                                  # http(s), mailto
            path, _, anchor = target.partition("#")
            resolved = (page.parent / path).resolve() if path else page
            if not resolved.exists():
                broken.append(f"{page.relative_to(REPO)}: {target}")
            elif anchor and resolved.suffix == ".md" and anchor not in anchors(resolved):
                broken.append(f"{page.relative_to(REPO)}: {target} (no such heading)")
    assert not broken, "\n".join(broken)


def test_the_code_points_at_docs_that_exist():
    # comments, docstrings and messages cite a page by its path under docs/, optionally with
    # "Heading" after it
    cited = re.compile(r"(docs/[\w/]+\.md)(?:, \"([^\"]+)\")?")
    broken = []
    for path in [*REPO.glob("sph_ros/**/*.py"), *REPO.glob("tools/*.py"), *REPO.glob("test/*.py")]:
        for page, heading in cited.findall(path.read_text()):
            target = REPO / page
            if not target.exists():
                broken.append(f"{path.relative_to(REPO)}: {page}")
            elif heading and not any(h.startswith(heading) for h in
                                     re.findall(r"^#+ (.*)$", target.read_text(), flags=re.M)):
                broken.append(f"{path.relative_to(REPO)}: {page}, \"{heading}\"")
    assert not broken, "\n".join(broken)


# ---- the commands -----------------------------------------------------------------------------

def test_every_skip_names_a_block_that_exists():
    blocks = {(page, first_command(b)) for page in RUNNABLE for b in bash_blocks(page)}
    stale = [key for key in SKIP
             if not any(p == key[0] and c.startswith(key[1]) for p, c in blocks)]
    assert not stale, f"SKIP entries that match no block: {stale}"


def test_every_runnable_page_has_commands_that_run_here():
    for page in RUNNABLE:
        assert any(skip_reason(page, b) is None for b in bash_blocks(page)) or page == "README.md", \
            f"{page}: every command block is skipped"


def run_blocks(page: str, tmp_path: Path, domain_id: int) -> str:
    """Run the page's bash blocks (those not in SKIP) in one bash; the trace of what ran."""
    env = dict(os.environ, ROS_DOMAIN_ID=str(domain_id),
               ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST", PYTHONUNBUFFERED="1",
               PATH=os.pathsep.join([str(Path(sys.executable).parent), os.environ["PATH"]]))
    env["PYTHONPATH"] = os.pathsep.join(filter(None, [str(REPO), env.get("PYTHONPATH")]))
    blocks = [b for b in bash_blocks(page) if skip_reason(page, b) is None]
    script = ["set -e -o pipefail", "PS4='+ [$SECONDS s] '", "set -x"]
    for k, block in enumerate(blocks, 1):
        script += [f"echo \">>> block {k} at $SECONDS s:\" {shlex.quote(first_command(block))} >&2",
                   block]
    script.append("echo \">>> done at $SECONDS s\" >&2")
    timeout = BLOCK_TIMEOUT.get(page, DEFAULT_TIMEOUT) * max(1, len(blocks))
    proc = subprocess.Popen(["bash", "-c", "\n".join(script)], cwd=tmp_path, env=env,
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                            start_new_session=True)
    try:
        out, _ = proc.communicate(timeout=timeout)
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, signal.SIGKILL)
        out, _ = proc.communicate()
        pytest.fail(f"{page}: the commands ran past {timeout} s\n{out[-4000:]}")
    finally:
        try:                                  # whatever a failed block left in the background
            os.killpg(proc.pid, signal.SIGKILL)
        except ProcessLookupError:
            pass
    assert proc.returncode == 0, f"{page}: a command failed (exit {proc.returncode})\n{out[-6000:]}"
    return "\n".join(line for line in out.splitlines() if line.startswith(("+ [", ">>> ")))


@pytest.mark.ros
@pytest.mark.timeout(600)
@pytest.mark.parametrize("page", RUNNABLE)
def test_the_documented_commands_run(page, tmp_path, ros_domain_id):
    if not any(skip_reason(page, b) is None for b in bash_blocks(page)):
        pytest.skip("no block runs here (each one's reason is in SKIP)")
    print(run_blocks(page, tmp_path, ros_domain_id))


def test_the_python_api_reference_runs():
    # the reference page's example, as a reader would paste it: a renamed call fails here
    page = "docs/python_api.md"
    blocks = re.findall(r"^```python\n(.*?)^```", (REPO / page).read_text(), flags=re.S | re.M)
    assert blocks, f"{page} has no Python example"
    for block in blocks:
        out = subprocess.run([sys.executable, "-c", block], cwd=REPO, capture_output=True,
                             text=True, timeout=300)
        assert out.returncode == 0, f"{page}:\n{block}\n{out.stderr[-3000:]}"

