"""Every CLI verb with generated bad arguments and files: exit code 0, 1 or 2, never a traceback.

Arguments are drawn from the options of every verb, hostile values (names
with slashes, newlines, dollars, very long names; negative, zero and huge
counts; addresses of no scheduler) and files (broken, deep, huge, binary,
and small valid ones so that some runs succeed). The expensive successes are
kept small: ``bench perf`` measures tiny sizes, and no Dask cluster is started.
"""

from __future__ import annotations

import contextlib
import io
import itertools
import os
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from benchmarks import cli
from benchmarks.perf import targets as perf

pytestmark = pytest.mark.integration  # whole runs, subprocesses, workers, clusters or a browser

VALID_CASE = """
[[case]]
name = "fuzz-case"
mechanism = "dual-arm-2r"
path = { start = [0.5, -0.5], end = [0.5, 1.5], points = 11 }
loads = [[1.0, 2.0]]
lower = -2.0
upper = 2.0
"""
VALID_STUDY = """
[study]
name = "fuzz-study"
mechanism = "dual-arm-2r"
path = { start = [0.5, -0.5], end = [0.5, 1.5], points = 11 }
loads = [[1.0, 2.0]]
distributors = ["mu", "min-norm"]

[study.axes]
limit = [0, 1.5]
"""
BAD_FILES = {
    "syntax.toml": "[[case]\nname = ",
    "empty.toml": "",
    "binary.toml": "\x00\xff\xfe garbage",
    "deep.toml": "[[case]]\na = " + "[" * 20_000 + "]" * 20_000,
    "huge.toml": VALID_CASE.replace("points = 11", "points = 1000000000"),
    "wrong-types.toml": VALID_CASE.replace('"dual-arm-2r"', "3").replace("[[1.0, 2.0]]", '"heavy"'),
    "nan-limits.toml": VALID_CASE.replace("lower = -2.0", "lower = nan"),
    "bad-study.toml": VALID_STUDY.replace("limit = [0, 1.5]", 'limit = [[1, 2], "x"]'),
    "huge-study.toml": VALID_STUDY.replace("limit = [0, 1.5]", "\n".join(f"k{i} = [1, 2, 3, 4, 5, 6, 7, 8, 9]" for i in range(9))),
    "dollar-study.toml": VALID_STUDY.replace("limit = [0, 1.5]", 'description = ["$", "$x$", "a$b"]'),
}
FUZZ_SETTINGS = settings(
    max_examples=int(os.environ.get("FUZZ_EXAMPLES", "120")),
    deadline=None,
    derandomize="FUZZ_EXPLORE" not in os.environ,  # CI: the same examples every run; FUZZ_EXPLORE=1 explores anew
    database=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture],
)


@pytest.fixture(scope="module")
def files(tmp_path_factory) -> dict[str, str]:
    """Paths by label: the bad files, the valid case and study, a finished run, a damaged run, a folder that is no run."""
    root = tmp_path_factory.mktemp("fuzz-files")
    paths = {}
    for name, text in {**BAD_FILES, "case.toml": VALID_CASE, "study.toml": VALID_STUDY}.items():
        (root / name).write_bytes(text.encode("utf-8", "surrogateescape"))
        paths[name] = str(root / name)
    (root / "folder.toml").mkdir()
    paths["folder.toml"] = str(root / "folder.toml")
    runs = root / "runs"
    with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(io.StringIO()):
        arguments = ["--output", str(runs), "--quiet", "--no-report", "--jobs", "1"]
        assert cli.main(["run", paths["case.toml"], "--distributors", "mu", "qp", "--run-id", "done", *arguments]) == 0
        assert cli.main(["run", paths["case.toml"], "--distributors", "mu", "--run-id", "damaged", *arguments]) == 0
    (runs / "damaged" / "manifest.json").write_text("{ not json")
    (root / "not-a-run").mkdir()
    paths.update(runs=str(runs), done=str(runs / "done"), damaged=str(runs / "damaged"), not_a_run=str(root / "not-a-run"))
    return paths


NAMES = st.sampled_from(
    ["mu", "qp", "min-norm", "no-such-thing", "../escape", "a/b", ".", "", "x\n", "$", "é", "a" * 300, "done", "damaged", "-"]
)
NUMBERS = st.sampled_from(["-1", "0", "1", "2", "3", "10", "1e3", "nan", "99999999999999999999", "x", ""])
ADDRESSES = st.sampled_from(["tcp://127.0.0.1:1", "not-an-address", "inproc://x", "tcp://:1", "tls://h:99999", "ws://x:1"])
FILE_LABELS = [*BAD_FILES, "case.toml", "study.toml", "folder.toml", "missing.toml"]

OPTIONS = {
    "run": {
        "--distributors": NAMES, "--run-id": NAMES, "--resume": NAMES, "--jobs": NUMBERS, "--max-instances": NUMBERS,
        "--all": None, "--quiet": None, "--no-report": None,
    },
    "sweep": {
        "--workers": st.sampled_from(["-1", "0", "x", "1.5"]), "--scheduler": ADDRESSES, "--run-id": NAMES, "--resume": NAMES,
        "--max-instances": NUMBERS, "--max-combinations": NUMBERS, "--quiet": None, "--no-report": None,
    },
    "perf": {
        "--size": NUMBERS, "--solver-count": NUMBERS, "--loop-sample": NUMBERS, "--memory-size": st.sampled_from(["-1", "x"]),
        "--repeats": NUMBERS, "--run-id": NAMES, "--quiet": None, "--no-report": None, "--trajectory-calls": NUMBERS,
    },
    "export": {"--per-case": NUMBERS, "--max-instances": NUMBERS, "--quiet": None},
    "report": {"--output": st.sampled_from(["runs"])},
    "list": {"--quiet": None},
    "frobnicate": {"--all": None},
}  # fmt: skip


@st.composite
def command_lines(draw, files: dict[str, str]) -> list[str]:
    verb = draw(st.sampled_from(list(OPTIONS)))
    arguments = [verb]
    if verb in ("run", "sweep", "export"):
        labels = draw(st.lists(st.sampled_from(FILE_LABELS + ["paper-horizontal", "no-such-case"]), max_size=2))
        arguments += [files.get(label, label) if label.endswith(".toml") else label for label in labels]
    if verb == "report":
        arguments.append(draw(st.sampled_from([files["done"], files["damaged"], files["not_a_run"], "done", "nowhere"])))
    for option in draw(st.lists(st.sampled_from(list(OPTIONS[verb])), max_size=4)):
        values = OPTIONS[verb][option]
        arguments.append(option)
        if values is not None:
            value = draw(values)
            arguments.append(files["runs"] if value == "runs" else value)
    if verb in ("run", "sweep", "perf") and "--output" not in arguments:
        arguments += ["--output", files["runs"]]
    if verb == "export":
        arguments += ["--output", str(Path(files["runs"]) / f"set-{next(COUNTER)}")]
    return arguments


def small_measurements(size, **options):
    """``measure_all`` at tiny sizes: the fuzz checks the command, not the speed."""
    return REAL_MEASURE_ALL(
        100, solver_count=2, loop_sample=1, memory_size=0, repeats=1, latency_calls=0, study_rounds=0, trajectory_calls=0
    )


REAL_MEASURE_ALL = perf.measure_all


@pytest.fixture
def cheap(monkeypatch):
    monkeypatch.setattr(perf, "measure_all", small_measurements)
    monkeypatch.setattr(cli, "SCHEDULER_TIMEOUT", 2.0)


COUNTER = itertools.count()


def test_every_command_line_exits_0_1_or_2_without_a_traceback(files, cheap):
    @FUZZ_SETTINGS
    @given(arguments=command_lines(files))
    def check(arguments):
        if "--all" in arguments and arguments[0] == "run" and "--resume" not in arguments:
            arguments = [*arguments, "--distributors", "mu"]  # keep a run of every case to one cheap distributor
        stderr = io.StringIO()
        with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(stderr):
            try:
                code = cli.main(arguments)
            except SystemExit as exit_:  # argparse's own usage errors
                code = exit_.code
        assert code in (0, 1, 2), (arguments, code, stderr.getvalue()[-2000:])
        assert "Traceback" not in stderr.getvalue(), (arguments, stderr.getvalue()[-2000:])
        next(COUNTER)

    check()
    assert next(COUNTER) >= 100


def test_the_generated_files_cover_each_kind_of_failure(files):
    """The fuzz's bad files each fail as designed (so the suite above exercises those paths, not only argparse)."""
    with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(io.StringIO()) as stderr:
        for name in BAD_FILES:
            if "study" in name:
                code = cli.main(["sweep", files[name], "--output", files["runs"], "--quiet", "--no-report"])
            else:
                code = cli.main(["run", files[name], "--output", files["runs"], "--quiet", "--no-report"])
            expected = 0 if name == "dollar-study.toml" else 2
            assert code == expected, (name, stderr.getvalue()[-1000:])
    assert Path(files["done"], "summary.csv").is_file()


def _exit_code(arguments: list[str]) -> tuple[int, str]:
    stderr = io.StringIO()
    with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(stderr):
        try:
            code = cli.main(arguments)
        except SystemExit as exit_:
            code = exit_.code
    return code, stderr.getvalue()


HOSTILE_VALUES = ['"text"', "true", "[]", "[[1, 2], [3]]", "-1.0", "1e308", "{ a = 1 }", "nan"]
"""Values of the wrong kind, sign or size for a field of a URDF-chain case (TOML literals)."""
URDF_FIELDS = {
    "friction": "friction = 0.5",
    "min_normal": "min_normal = 0.05",
    "normal": "normal = ",
    "rest": "rest = [0.0, 0.7, -1.4]",
    "actuated": "actuated = ",
    "contact": 'contact = "point"',
    "tip_frame": 'tip_frame = "finger_tip_link"',
    "urdf": 'urdf = "finger_edu"',
    "mass": "mass = 0.094",
}


def _hostile_urdf_case(field: str, value: str) -> str:
    """The TriFinger case file of the URDF tests with one field of the first chain (or the object's mass) replaced."""
    import re

    from tests.benchmarks.suite.test_urdf_case_file import _case_text

    text = _case_text("finger_edu")
    marker = URDF_FIELDS[field]
    if marker.endswith("= "):  # a list value: replace up to its closing bracket
        start = text.index(marker)
        end = text.index("]", start) + 1
        return text[:start] + f"{marker}{value}" + text[end:]
    return re.sub(re.escape(marker), f"{marker.split('=')[0]}= {value}", text, count=1)


@pytest.mark.parametrize("field", list(URDF_FIELDS))
def test_every_urdf_chain_field_with_a_hostile_value_exits_cleanly(tmp_path, field):
    """Each field of a URDF-chain case file with each hostile value: exit 0, 1 or 2, never a traceback or a signal."""
    for number, value in enumerate(HOSTILE_VALUES):
        path = tmp_path / f"case-{number}.toml"
        path.write_text(_hostile_urdf_case(field, value), encoding="utf-8")
        code, stderr = _exit_code(
            ["run", str(path), "--distributors", "mu", "--output", str(tmp_path / "runs"), "--quiet", "--no-report"]
        )
        assert code in (0, 1, 2) and "Traceback" not in stderr, (field, value, code, stderr[-1500:])


CABLE_FIELDS = ("anchors", "attachments", "min_tension", "max_tension", "mass", "inertia")
"""Fields of a cable-platform case file, each given every hostile value in turn."""


@pytest.mark.parametrize("field", CABLE_FIELDS)
def test_every_cable_platform_field_with_a_hostile_value_exits_cleanly(tmp_path, field):
    import re

    from tests.benchmarks.suite.test_trajectories import CABLE_PARAMETERS

    head = '[[case]]\nname = "fuzz-cables"\nmechanism = "cable-platform"\n'
    head += "path = { start = [0, 0, 3, 0, 0, 0], end = [0.1, 0, 3, 0, 0, 0], points = 3 }\nloads = [[0, 0, 0, 0, 0, 0]]\n"
    for number, value in enumerate(HOSTILE_VALUES):
        pattern = rf"^{field} = .*?\]\]$" if field == "attachments" else rf"^{field} = .*$"  # attachments span two lines
        text = re.sub(pattern, f"{field} = {value}", CABLE_PARAMETERS, count=1, flags=re.MULTILINE | re.DOTALL)
        assert text != CABLE_PARAMETERS
        path = tmp_path / f"cables-{number}.toml"
        path.write_text(head + "weight = true\n" + text, encoding="utf-8")
        code, stderr = _exit_code(
            ["run", str(path), "--distributors", "qp", "--output", str(tmp_path / "runs"), "--quiet", "--no-report"]
        )
        assert code in (0, 1, 2) and "Traceback" not in stderr, (field, value, code, stderr[-1500:])


TIMED_CASE = (
    '[[case]]\nname = "fuzz-timed"\nmechanism = "cable-platform"\n'
    "path = { waypoints = WAYPOINTS, durations = DURATIONS, time_step = STEP }\n"
    "loads = LOADS\nweight = WEIGHT\ndynamics = DYNAMICS\nlower = LOWER\n"
)
TIMED_DEFAULTS = {
    "WAYPOINTS": "[[0, 0, 3, 0, 0, 0], [0.2, 0, 3, 0, 0, 0.1]]",
    "DURATIONS": "[0.5]",
    "STEP": "0.1",
    "LOADS": "[[0, 0, 0, 0, 0, 0]]",
    "WEIGHT": "true",
    "DYNAMICS": "true",
    "LOWER": "1.0",
}


@pytest.mark.parametrize("field", list(TIMED_DEFAULTS))
def test_every_timed_path_field_with_a_hostile_value_exits_cleanly(tmp_path, field):
    """The trajectory keys (waypoints, durations, time step), the loads, weight, dynamics and limits of a timed cable
    case, each with every hostile value."""
    from tests.benchmarks.suite.test_trajectories import CABLE_PARAMETERS

    for number, value in enumerate(HOSTILE_VALUES):
        text = TIMED_CASE
        for key, default in TIMED_DEFAULTS.items():
            text = text.replace(key, value if key == field else default)
        path = tmp_path / f"timed-{number}.toml"
        path.write_text(text + CABLE_PARAMETERS, encoding="utf-8")
        code, stderr = _exit_code(
            ["run", str(path), "--distributors", "qp", "--output", str(tmp_path / "runs"), "--quiet", "--no-report"]
        )
        assert code in (0, 1, 2) and "Traceback" not in stderr, (field, value, code, stderr[-1500:])


@pytest.mark.parametrize("value", HOSTILE_VALUES)
def test_every_study_axis_with_a_hostile_value_exits_cleanly(tmp_path, value):
    for number, axis in enumerate(("limit", '"parameters.lengths"', '"path.points"', "chunk")):
        text = VALID_STUDY.replace("limit = [0, 1.5]", f"{axis} = [{value}, {value}]")
        path = tmp_path / f"study-{number}.toml"
        path.write_text(text, encoding="utf-8")
        code, stderr = _exit_code(["sweep", str(path), "--output", str(tmp_path / "runs"), "--quiet", "--no-report"])
        assert code in (0, 1, 2) and "Traceback" not in stderr, (axis, value, code, stderr[-1500:])
