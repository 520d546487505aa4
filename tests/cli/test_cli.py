"""Smoke tests of every fsenav subcommand with a tiny budget, and its bad-input exits."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import pytest

from fsenav.bench.sim_bench import SimBenchConfig
from fsenav.cli import build_parser, main
from fsenav.core.observations import CameraConfig
from fsenav.demo.agent_demo import AgentDemoConfig
from fsenav.eval.methods import LEARNED, default_checkpoint
from fsenav.eval.runner import EvalConfig
from fsenav.rl.train import TrainConfig
from fsenav.viz.step_log import read_step_log

DATASET = Path(__file__).resolve().parents[2] / "data" / "objectnav"


def _last_json(capsys: pytest.CaptureFixture[str]) -> dict:
    return json.loads(capsys.readouterr().out.strip().splitlines()[-1])


def test_dataset_generate_writes_a_split(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """`dataset generate` writes the top file, one content file per house and the manifest;
    without --world its houses are the default world's, homes (the manifest says so)."""
    code = main(
        [
            "dataset",
            "generate",
            "--split",
            "tune",
            "--houses",
            "1",
            "--episodes-per-house",
            "3",
            "--out",
            str(tmp_path),
        ]
    )
    assert code == 0
    report = _last_json(capsys)
    assert report["episodes"] == 3 and report["world"] == "homes"
    assert json.loads((tmp_path / "tune" / "scenes.json").read_text())["world"] == "homes"
    assert (tmp_path / "tune" / "tune.json.gz").exists()
    assert len(list((tmp_path / "tune" / "content").glob("*.json.gz"))) == 1


def test_dataset_scenes_exports_glb(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """`dataset scenes` writes a .glb and its semantic JSON, which `view --scene` reads."""
    args = ["dataset", "scenes", "--split", "tune", "--houses", "1", "--world", "simple"]
    assert main([*args, "--out", str(tmp_path)]) == 0
    glb = next(tmp_path.glob("*.glb"))
    assert glb.with_suffix(".semantic.json").exists()
    assert main(["view", "--scene", str(glb), "--size", "64x48", "--out", str(tmp_path / "v")]) == 0
    assert (tmp_path / "v" / "house_map.png").stat().st_size > 10_000


def test_view_of_an_episode(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """`view --dataset-dir` draws the episode's map and sensor frames."""
    code = main(
        [
            "view",
            "--dataset-dir",
            str(DATASET),
            "--split",
            "val",
            "--episode",
            "3",
            "--size",
            "80x60",
            "--out",
            str(tmp_path),
        ]
    )
    assert code == 0
    assert {p.name for p in tmp_path.iterdir()} == {"house_map.png", "frames.png"}


def test_world_names_of_the_parsers_are_the_generator_worlds() -> None:
    """The names the --world help lists are exactly the generator's worlds, in its order
    (the default first, the old name last), and the CLI's default and old name are the
    generator's."""
    from fsenav.cli import common
    from fsenav.sim import houses

    assert tuple(houses.WORLDS) == common.WORLD_NAMES
    assert common.WORLD_NAMES[0] == common.DEFAULT_WORLD == houses.DEFAULT_WORLD == "homes"
    assert common.WORLD_NAMES[-1] == common.LEGACY_WORLD == houses.UNNAMED_WORLD == "default"


@pytest.mark.parametrize(
    ("command", "required"),
    [
        (["dataset", "generate"], ["--split", "val", "--houses", "1", "--episodes-per-house", "1"]),
        (["dataset", "scenes"], []),
        (["view"], ["--house-seed", "3"]),
        (["headroom"], []),
        (["train"], ["--method", "fse"]),
        (["bench", "sim"], []),
        (["bench", "train"], []),
        (["demo"], ["--tour"]),
    ],
)
def test_homes_is_the_default_world_of_every_command(
    command: list[str], required: list[str], capsys: pytest.CaptureFixture[str]
) -> None:
    """Every command taking --world builds homes houses unless told otherwise, and its help
    lists homes first and, last, default as the old name of simple."""
    out = ["--out", "o"] if command[0] != "bench" else []
    assert build_parser().parse_args([*command, *required, *out]).world == "homes"
    assert main([*command, "--help"]) == 0
    after = " ".join(capsys.readouterr().out.split()).split(" --world WORLD ", 1)[1]
    text = after[: after.index("(default: homes)")]
    assert text.index("homes") < text.index("simple") < text.index("default (the old name")


def test_the_configs_default_to_the_homes_world() -> None:
    """The library's configs behind those commands name the default world too (one
    constant), and its committed val split is the default dataset of eval and demo."""
    from fsenav.bench.train_bench import TrainBenchConfig
    from fsenav.demo.house_tour import TourConfig
    from fsenav.eval.runner import DEFAULT_DATASET_DIR, dataset_world
    from fsenav.rl.global_env import EpisodeSourceConfig

    configs = (EpisodeSourceConfig(), SimBenchConfig(), TrainBenchConfig(), TourConfig())
    assert {c.world for c in configs} == {"homes"}
    assert EvalConfig("fse", "val", Path("o")).dataset_dir == DEFAULT_DATASET_DIR
    assert AgentDemoConfig().dataset_dir == DEFAULT_DATASET_DIR == Path("data/objectnav-homes")
    assert dataset_world(DATASET.parent / "objectnav-homes", "val") == "homes"


def test_view_of_a_zoned_house_and_an_unknown_world(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """`view --house-seed --world zoned` draws that world's house; an unknown world is a
    one-line error."""
    out = tmp_path / "z"
    args = ["view", "--house-seed", "3", "--world", "zoned", "--size", "64x48", "--out", str(out)]
    assert main(args) == 0
    assert (out / "house_map.png").stat().st_size > 10_000
    capsys.readouterr()
    assert main(["view", "--house-seed", "3", "--world", "moon", "--out", str(tmp_path)]) != 0
    err = capsys.readouterr().err.strip()
    assert "unknown world 'moon'" in err and "\n" not in err


def test_eval_runs_and_resumes(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """`eval` writes JSONL, summary and table; a second run skips the finished episodes."""
    args = [
        "eval",
        "--method",
        "random-walk",
        "--split",
        str(DATASET / "val"),
        "--episodes",
        "2",
        "--workers",
        "1",
        "--out",
        str(tmp_path),
    ]
    assert main(args) == 0
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["episodes"] == 2 and set(summary["per_category"])
    assert (tmp_path / "results.md").read_text().startswith("# random-walk")
    assert main(args) == 0
    assert len((tmp_path / "episodes.jsonl").read_text().splitlines()) == 2


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["eval", "--method", "teleport", "--split", "val", "--out", "x"], "unknown method"),
        (["eval", "--method", "frontier", "--split", "nosuchsplit", "--out", "x"], "unknown split"),
        (
            [
                "dataset",
                "generate",
                "--split",
                "bogus",
                "--houses",
                "1",
                "--episodes-per-house",
                "1",
                "--out",
                "x",
            ],
            "unknown split",
        ),
        (["headroom", "--split", "val"], "evaluation only"),
        (["headroom", "--world", "moon"], "unknown world 'moon'"),
        (["headroom", "--choosers", "top1,best"], "unknown chooser"),
        (["headroom", "--method", "semexp", "--choosers", "top1"], "no top1 chooser"),
        (
            [
                "headroom",
                "--method",
                "semexp",
                "--checkpoint",
                str(DATASET.parents[1] / "src" / "fsenav" / "policy" / "weights" / "fse.pt"),
            ],
            "holds a 'fse' policy, expected semexp",
        ),
        (
            [
                "train",
                "--method",
                "semexp",
                "--preset",
                "debug",
                "--candidate-context",
                "--out",
                "x",
            ],
            "frontier channels",
        ),
        (["bench", "policy", "--method", "semexp", "--candidate-context"], "needs --method fse"),
        (
            [
                "dataset",
                "generate",
                "--split",
                "tune",
                "--houses",
                "1",
                "--episodes-per-house",
                "1",
                "--world",
                "moon",
                "--out",
                "x",
            ],
            "unknown world",
        ),
    ],
)
def test_bad_input_exits_2_with_one_line(
    args: list[str],
    message: str,
    tmp_path: Path,
    capsys: pytest.CaptureFixture[str],
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """Unknown names give exit code 2 and a single 'fsenav: error:' line."""
    monkeypatch.chdir(tmp_path)
    assert main(args) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("fsenav: error:") and message in err[0]


def test_malformed_episode_file_exits_2(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """A corrupt episode file is named in a one-line error."""
    split = tmp_path / "val"
    (split / "content").mkdir(parents=True)
    (split / "val.json.gz").write_bytes(b"not gzip")
    code = main(
        ["eval", "--method", "frontier", "--split", str(split), "--out", str(tmp_path / "o")]
    )
    assert code == 2
    assert "val.json.gz" in capsys.readouterr().err


def test_demo_tour_writes_video_and_pictures(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """`demo --tour` with a tiny budget writes its video, map and JSON summary."""
    args = ["demo", "--tour", "--world", "simple", "--size", "64x48", "--max-steps", "12"]
    assert main([*args, "--out", str(tmp_path)]) == 0
    assert json.loads((tmp_path / "tour.json").read_text())["world"] == "simple"
    names = {p.name for p in tmp_path.iterdir()}
    assert {"tour.mp4", "tour_map.png", "tour.json"} <= names


def test_demo_records_an_agent_episode(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """`demo` runs the trained FSE agent (committed policy and segmenter) on a homes val
    episode: video, stills, maps and metrics; what it prints and writes says that the policy
    was trained in the simple world and the segmenter in the homes world."""
    assert main(["demo", "--size", "160x120", "--out", str(tmp_path)]) == 0
    printed = capsys.readouterr().out
    assert "Policy fse.pt (committed, trained in the simple world)" in printed
    assert "segmenter rednet_homes.pt (committed, trained in the homes world)" in printed
    assert "episodes of the homes world" in printed
    metrics = json.loads((tmp_path / "metrics.json").read_text())
    assert metrics["episode_id"] == "house_1000002_005"  # val episode 45, as before
    assert metrics["config"]["method"] == "fse" and metrics["config"]["seg"] == "learned"
    assert metrics["config"]["checkpoint"] == str(default_checkpoint("fse", "homes"))
    assert metrics["provenance"]["episodes_world"] == "homes"
    assert metrics["provenance"]["policy"]["trained_in_world"] == "simple"
    assert metrics["provenance"]["segmenter"]["trained_in_world"] == "homes"
    assert metrics["steps"] >= 1 and 0.0 <= metrics["spl"] <= 1.0
    assert Path(metrics["video"]).stat().st_size > 1000
    assert (tmp_path / "house_map.png").exists()
    log = read_step_log(metrics["step_log"])  # one line per action, the steps in order
    assert [r["step"] for r in log] == list(range(1, metrics["steps"] + 1))
    assert log[0]["gps_m"] == [0.0, 0.0] and log[0]["distance_to_goal_m"] > 0


@pytest.mark.parametrize(
    ("args", "keys"),
    [
        (
            [
                "bench",
                "sim",
                "--houses",
                "1",
                "--frames",
                "3",
                "--env-steps",
                "3",
                "--world",
                "simple",
                "--json",
            ],
            {"scene_gen_s", "render_fps_640x480", "render_fps_160x120", "env_steps_per_s_640x480"},
        ),
        (["bench", "policy", "--json"], {"policy_ms", "parameters"}),
        (["bench", "seg", "--threads", "1", "--json"], {"median_ms"}),
    ],
)
def test_bench_prints_one_json_object(
    args: list[str], keys: set[str], capsys: pytest.CaptureFixture[str]
) -> None:
    """Each benchmark prints one JSON object holding its figures (values are not judged here)."""
    assert main(args) == 0
    result = _last_json(capsys)
    assert keys <= set(result)
    assert all(result[k] > 0 for k in keys)


def test_eval_video_writes_one_mp4_per_episode(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """`eval --video` records each episode of a map-based method as MP4 plus a final map."""
    from fsenav.sim.episodes import load_split

    episodes = load_split(DATASET, "val")
    easiest = min(episodes, key=lambda e: e.info.geodesic_distance)
    split = tmp_path / "one" / "val"
    from fsenav.sim.episodes import write_episode_file

    (split / "content").mkdir(parents=True)
    write_episode_file(split / "content" / easiest.scene_id.replace(".glb", ".json.gz"), [easiest])
    manifest = json.loads((DATASET / "val" / "scenes.json").read_text())
    name = easiest.scene_id.replace(".glb", "")
    manifest["scenes"] = {name: manifest["scenes"][name]}
    (split / "scenes.json").write_text(json.dumps(manifest))
    (split / "val.json.gz").write_bytes((DATASET / "val" / "val.json.gz").read_bytes())
    code = main(
        [
            "eval",
            "--method",
            "frontier",
            "--split",
            str(split),
            "--workers",
            "1",
            "--video",
            "--out",
            str(tmp_path / "o"),
        ]
    )
    assert code == 0
    summary = json.loads((tmp_path / "o" / "summary.json").read_text())
    assert summary["seg"] == "learned"  # the default perception of every map-based method
    videos = list((tmp_path / "o" / "videos").glob("*.mp4"))
    assert [v.stem for v in videos] == [easiest.episode_id]
    assert (tmp_path / "o" / "videos" / f"{easiest.episode_id}_map.png").exists()


def test_frame_sizes_parse_as_width_by_height() -> None:
    """'160x120' is (160, 120) for every command taking a size; malformed or tiny sizes are
    argparse errors."""
    import argparse

    from fsenav.cli.common import resolution

    assert resolution("160x120") == (160, 120) and resolution("640X480") == (640, 480)
    for bad in ("160", "ax b", "4x4"):
        with pytest.raises(argparse.ArgumentTypeError):
            resolution(bad)


def test_headroom_prints_a_table_and_writes_json(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """`headroom` with one house and one episode prints the chooser table and its run time,
    and writes both."""
    out = tmp_path / "headroom.json"
    args = ["headroom", "--houses", "1", "--episodes-per-house", "1", "--choosers", "top1"]
    assert main([*args, "--world", "simple", "--workers", "1", "--out", str(out)]) == 0
    printed = capsys.readouterr().out
    assert "| top1 | 1 |" in printed and "min with 1 worker(s)" in printed
    doc = json.loads(out.read_text())
    assert doc["world"] == "simple" and doc["results"][0]["episodes"] == 1
    assert doc["workers"] == 1 and doc["seconds"] > 0


def _children(pid: int) -> list[int]:
    """PIDs whose parent is ``pid`` (from /proc)."""
    found = []
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        if int(fields[1]) == pid and fields[0] != "Z":
            found.append(int(stat.parent.name))
    return found


def _alive(pid: int) -> bool:
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except OSError:
        return False
    return state != "Z"


def test_sigterm_stops_the_command_and_its_workers() -> None:
    """SIGTERM to a command with a worker pool exits 130 ("interrupted") and takes its
    worker processes with it (they used to live on after `kill` of the parent)."""
    import os
    import signal
    import subprocess
    import sys
    import time

    cmd = [sys.executable, "-c", "from fsenav.cli import run; run()", "headroom"]
    cmd += ["--houses", "3", "--episodes-per-house", "3", "--choosers", "top1,random"]
    cmd += ["--world", "simple"]
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        deadline = time.monotonic() + 60
        workers: list[int] = []
        while time.monotonic() < deadline and len(workers) < 2 and proc.poll() is None:
            time.sleep(0.5)
            workers = _children(proc.pid)
        assert len(workers) >= 2, "the pool did not start"
        time.sleep(2.0)  # let the workers get into their episodes
        os.kill(proc.pid, signal.SIGTERM)
        _, err = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 130 and "fsenav: interrupted" in err
    deadline = time.monotonic() + 20
    while time.monotonic() < deadline and any(_alive(p) for p in workers):
        time.sleep(0.2)
    assert not any(_alive(p) for p in workers)


def _one_line_usage_error(code: int, capsys: pytest.CaptureFixture[str]) -> str:
    """The single stderr line of a usage error (exit code 2)."""
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1, err
    return err[0]


def _help_of(flag: str, text: str) -> str:
    """The help text printed after ``flag`` in a ``--help`` page (whitespace normalised)."""
    words = " ".join(text.split())
    return words.split(f" {flag} ", 1)[1].split(" --", 1)[0]


@pytest.mark.parametrize(
    ("argv", "flag", "default"),
    [
        (["train"], "--frames", TrainConfig().frames),
        (["train"], "--workers", TrainConfig().workers),
        (["eval"], "--workers", EvalConfig("fse", "val", Path("o")).workers),
        (["eval"], "--seg", EvalConfig("fse", "val", Path("o")).seg),
        (["demo"], "--episode", AgentDemoConfig().episode),
        (["demo"], "--size", f"{CameraConfig().width_px}x{CameraConfig().height_px}"),
        (["bench", "sim"], "--env-steps", SimBenchConfig().env_steps),
        (["headroom"], "--workers", 2),
    ],
)
def test_help_shows_the_default_of_the_config(
    argv: list[str], flag: str, default: object, capsys: pytest.CaptureFixture[str]
) -> None:
    """`--help` of a command prints, in a flag's help, the default its config holds."""
    assert main([*argv, "--help"]) == 0
    assert f"(default: {default})" in _help_of(flag, capsys.readouterr().out)


def test_every_flag_of_every_command_has_help() -> None:
    """No option or positional argument of any (sub)command is left without help text."""

    def walk(parser: argparse.ArgumentParser, name: str) -> list[str]:
        missing = []
        for action in parser._actions:
            if isinstance(action, argparse._SubParsersAction):
                for sub_name, sub in action.choices.items():
                    missing += walk(sub, f"{name} {sub_name}")
            elif not action.help:
                missing.append(f"{name} {'/'.join(action.option_strings) or action.dest}")
        return missing

    assert walk(build_parser(), "fsenav") == []


def test_train_without_method_is_a_one_line_usage_error(
    capsys: pytest.CaptureFixture[str],
) -> None:
    """`fsenav train` without --method stops in the parser: exit 2, one line naming it."""
    line = _one_line_usage_error(main(["train", "--out", "x"]), capsys)
    assert line.startswith("fsenav train: error:") and "required: --method" in line


@pytest.mark.parametrize(
    ("argv", "old"),
    [
        (["headroom", "--processes", "1"], "--processes"),
        (["headroom", "--policy", "p.pt"], "--policy"),
        (["headroom", "--scenes", "1"], "--scenes"),
        (["decisions", "--shards", "s", "--policy", "p.pt"], "--policy"),
        (["view", "--scene", "a.glb", "--dataset", "d", "--out", "o"], "--dataset"),
        (["eval", "--method", "frontier", "--data", "d", "--out", "o"], "--data"),
        (["train", "--method", "fse", "--out", "o", "--plot", "r"], "--plot"),
        (["seg", "train", "--dataset-dir", "d", "--out", "o", "--data", "d"], "--data"),
        (["demo", "--scene-seed", "3"], "--scene-seed"),
    ],
)
def test_an_old_flag_name_is_rejected(
    argv: list[str], old: str, capsys: pytest.CaptureFixture[str]
) -> None:
    """The names of the old vocabulary are refused (not even taken as abbreviations of the
    new ones, as argparse would take --dataset for --dataset-dir)."""
    line = _one_line_usage_error(main(argv), capsys)
    assert f"unrecognized arguments: {old}" in line


def test_demo_loads_the_checkpoint_it_is_given(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """`demo --checkpoint FILE` runs the policy in FILE: a semexp checkpoint for --method fse
    is refused in one line before the episode starts."""
    code = main(["demo", "--checkpoint", str(LEARNED["semexp"]), "--out", str(tmp_path)])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and "holds a 'semexp' policy, expected fse" in err[0]


def test_map_based_methods_share_the_default_segmenter() -> None:
    """With default flags every map-based method of `eval` and `demo` runs the learned
    segmenter (as fse does), so two default runs differ only in the method; --seg gt picks
    ground truth."""
    parser = build_parser()
    for method in ("frontier", "random-sample", "fse-no-policy", "fse"):
        assert parser.parse_args(["eval", "--method", method, "--out", "o"]).seg == "learned"
        assert parser.parse_args(["demo", "--method", method]).seg == "learned"
    args = parser.parse_args(["eval", "--method", "frontier", "--seg", "gt", "--out", "o"])
    assert args.seg == "gt"


def test_dataset_stats_prints_a_table_and_json_and_refuses_bad_input(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """`dataset stats` prints a table, or with --json the figures of the split (one homes
    house, 3 episodes); an unknown world and a folder without episodes are one-line errors
    that name the choices."""
    base = ["dataset", "generate", "--split", "tune", "--houses", "1", "--out", str(tmp_path)]
    assert main([*base, "--episodes-per-house", "3", "--world", "homes"]) == 0
    capsys.readouterr()
    stats = ["dataset", "stats", "--split", "tune", "--dataset-dir", str(tmp_path)]
    assert main(stats) == 0
    table = capsys.readouterr().out
    assert "split tune (world homes): 1 houses, 3 episodes" in table
    assert main([*stats, "--json"]) == 0
    doc = _last_json(capsys)
    assert doc["episodes"] == 3 and doc["rooms_per_house"]["mean"] == 12.0
    assert main([*stats, "--world", "moon"]) != 0
    err = capsys.readouterr().err.strip()
    assert "unknown world 'moon'" in err and "homes" in err and "\n" not in err
    assert main(["dataset", "stats", "--split", "val", "--dataset-dir", str(tmp_path)]) != 0
    err = capsys.readouterr().err.strip()
    assert "no split 'val'" in err and "found: tune" in err and "\n" not in err
