"""Every command line, fed random arguments and random bytes as its input files: never a
traceback, a bad input is exit 2 with one line on stderr, and nothing is written."""

from __future__ import annotations

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from hopper_sim.analysis.cli import main as analyze_main
from hopper_sim.experiments.calibrate import main as calibrate_main
from hopper_sim.experiments.characterize import main as characterize_main
from hopper_sim.experiments.demo import main as demo_main
from hopper_sim.experiments.steering import main as steering_main
from hopper_sim.recording.bag import main as bag_main
from hopper_sim.recording.replay import main as replay_main
from hopper_sim.viewing.cli import main as render_main

WORDS = st.sampled_from(["-1", "0", "nan", "1e9", "x", "5:1:0", "a,b", "", "*", "--", "-"])
TEXT = st.text(alphabet=st.characters(blacklist_categories=("Cs", "Cc", "Zl", "Zp")), max_size=12)
TOKEN = st.one_of(WORDS, TEXT)

# name -> (main, its options, what every argv must hold so that no valid run can start)
CLIS = {
    "hopper-bag": (bag_main, ["--out", "{work}"], ["{verb}", "{junk}"]),
    "hopper-replay": (replay_main, ["--rate", "--clock", "--topics", "--wait-for"], ["{junk}"]),
    "hopper-analyze": (analyze_main, ["--out", "--no-figures", "--characterization"], ["{junk}"]),
    "hopper-calibrate": (
        calibrate_main,
        ["--generations", "--reading", "--out"],
        ["--config", "{junk}"],
    ),
    "hopper-characterize": (
        characterize_main,
        ["--omegas", "--duration", "--out"],
        ["--model", "{junk}"],
    ),
    "hopper-steering": (
        steering_main,
        ["--duration", "--grid", "--jobs", "--out"],
        ["--model", "{junk}"],
    ),
    "hopper-render": (
        render_main,
        ["--speed", "--fps", "--start", "--end"],
        ["{junk}", "--out", "{work}/trial.mp4"],
    ),
    "hopper-demo": (
        demo_main,
        ["--sigma", "--duration", "--experiment", "--out"],
        ["--params", "{junk}"],
    ),
}


def run_cli(main, argv, capsys) -> tuple[int, str]:
    try:
        code = main(argv)
    except SystemExit as e:
        code = e.code if isinstance(e.code, int) else 2
    return code, capsys.readouterr().err


@pytest.mark.parametrize("name", list(CLIS))
@settings(
    max_examples=60, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(data=st.data(), junk=st.binary(max_size=200))
def test_random_arguments_and_files_never_end_in_a_traceback(name, data, junk, tmp_path, capsys):
    main, options, anchor = CLIS[name]
    work = tmp_path / "w"
    work.mkdir(exist_ok=True)
    junk_file = work / "junk.yaml"
    # hopper-demo must never find a valid run in it (it would start one): a NUL byte is
    # never valid YAML, whatever follows
    junk_file.write_bytes(b"\0" + junk if name in ("hopper-demo", "hopper-steering") else junk)
    before = sorted(p.name for p in work.rglob("*"))
    tokens = data.draw(
        st.lists(
            st.one_of(
                st.sampled_from(options),
                TOKEN.map(lambda t: t.replace("{", "(").replace("}", ")")),
                st.just(str(work / "out")),
            ),
            max_size=6,
        )
    )
    verb = data.draw(st.sampled_from(["info", "check", "recover"]))
    fill = {"junk": junk_file, "verb": verb, "work": work}
    argv = [a.format(**fill) for a in anchor] + [t.format(**fill) for t in tokens]
    if "--help" in argv or "-h" in argv:
        return
    code, err = run_cli(main, argv, capsys)
    assert "Traceback" not in err, (argv, err)
    assert code == 2, (argv, code, err)
    assert len(err.strip().splitlines()) == 1, (argv, err)
    assert sorted(p.name for p in work.rglob("*")) == before, argv


@pytest.mark.parametrize(
    "argv",
    [
        ["--foxglove-host", "0.0.0.0"],  # a host with no server
        ["--foxglove", "70000"],  # not a port
        ["--video", "--no-record"],  # nothing to render from
        ["--experiment", "noise-sweep", "--out", "x", "--foxglove"],  # one trial only
        ["--composition", "composed", "--foxglove"],  # nothing outside drives a composed trial
        ["--composition", "composed", "--controller", "none"],
    ],
)
def test_viewing_options_that_cannot_work_are_refused_before_anything_runs(argv, tmp_path, capsys):
    code, err = run_cli(demo_main, [*argv, "--bag", str(tmp_path / "run")], capsys)
    assert code == 2 and len(err.strip().splitlines()) == 1, err
    assert not (tmp_path / "run").exists()
