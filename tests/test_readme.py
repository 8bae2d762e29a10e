"""The README's Python examples run as written, its terminal transcripts are what the
commands print, and its commands match .ci/run."""
import re
import shlex
from pathlib import Path

from loopdyn import examples
from loopdyn.cli import main

ROOT = Path(__file__).resolve().parents[1]


def test_python_blocks_run():
    text = (ROOT / "README.md").read_text()
    blocks = re.findall(r"```python\n(.*?)```", text, re.S)
    assert len(blocks) >= 2
    namespace = {}
    for block in blocks:
        exec(compile(block, "README.md", "exec"), namespace)  # the project's own documentation
    assert namespace["tau"].tau.shape == (1001, 1)
    assert namespace["sim"].success


def test_ci_runs_the_readme_test_command():
    ci = (ROOT / ".ci" / "run").read_text()
    command = [line for line in ci.splitlines() if "pytest" in line and not line.startswith("#")][0].strip()
    assert command in (ROOT / "README.md").read_text()


# Transcript lines that report measured errors and evaluation counts: these follow the
# integrator's steps, so only their presence (the text before the first figure) is compared.
MEASURED = ("  forward round trip:",)


def _transcripts():
    """``[(argv, expected lines)]`` of every ``$ loopdyn …`` command shown in the README."""
    text = (ROOT / "README.md").read_text()
    out = []
    for lang, block in re.findall(r"^```(\w*)\n(.*?)^```", text, re.S | re.M):   # fence to fence, in pairs
        if lang:
            continue
        for chunk in re.split(r"^\$ ", block, flags=re.M)[1:]:
            command, *lines = chunk.rstrip("\n").split("\n")
            assert command.startswith("loopdyn "), command
            out.append((shlex.split(command)[1:], lines))
    return out


def _matches(expected, actual) -> bool:
    if expected.startswith(MEASURED):
        return actual.startswith(re.split(r"\d", expected, maxsplit=1)[0])
    return expected == actual


def _assert_shown(expected, actual, argv):
    """The README's lines appear in the output in order ('…' stands for lines left out)."""
    at = 0
    for line in expected:
        if line == "…":
            continue
        found = next((k for k in range(at, len(actual)) if _matches(line, actual[k])), None)
        assert found is not None, f"loopdyn {' '.join(argv)}: README line {line!r} not printed; printed:\n" + \
            "\n".join(actual)
        at = found + 1


def test_transcripts_are_what_the_commands_print(tmp_path, tmp_path_factory, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    monkeypatch.setenv("LOOPDYN_CACHE", str(tmp_path_factory.getbasetemp() / "cache"))
    shown = _transcripts()
    assert [argv[0] for argv, _ in shown] == ["demo", "examples", "info", "inverse-dynamics", "sweep", "plot"]
    for argv, expected in shown:
        assert main(argv + ["--quiet"] if argv[0] != "examples" else argv) == 0
        actual = capsys.readouterr().out.rstrip("\n").split("\n")
        if argv == ["examples"]:          # shown whole: every built-in example, as printed
            assert expected == actual
            assert [line.split()[0] for line in expected] == list(examples.CATALOGUE)
        else:
            _assert_shown(expected, actual, argv)
