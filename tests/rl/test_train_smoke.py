"""A tiny end-to-end training run: 2 workers, checkpoint, resume, fp16 export, learned selector."""

from __future__ import annotations

import argparse
import builtins
import json
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
import torch
from PIL import Image

from fsenav.agent import NavAgent
from fsenav.cli import main
from fsenav.cli.train import ppo_overrides
from fsenav.cli.train import register as register_train
from fsenav.core.errors import FsenavError
from fsenav.perception.segmenter import GroundTruthSegmenter
from fsenav.policy.checkpoint import PolicyCheckpointError, load_policy
from fsenav.policy.learned import LearnedFrontierSelector, LearnedSemExpSelector
from fsenav.rl.global_env import GlobalPolicyEnv
from fsenav.rl.train import PPOConfig, TrainError, saved_ppo, train
from simple_world import DEBUG_EPISODES, debug_env, debug_train


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("train")
    cfg = debug_train(
        "fse",
        frames=150,
        workers=2,
        out_dir=str(out),
        checkpoint_every=1,
        progress=False,
    )
    state = train(cfg)
    assert state.frames_done >= 150 and state.updates >= 1
    resumed = train(
        debug_train(
            "fse",
            frames=300,
            workers=2,
            out_dir=str(out),
            checkpoint_every=1,
            progress=False,
        ),
        resume=True,
    )
    assert resumed.frames_done >= 300 and resumed.runs == 2 and resumed.updates > state.updates
    return out


def test_training_writes_checkpoints_logs_and_export(run_dir: Path) -> None:
    """Checkpoint + config JSON + state, TensorBoard events of both runs, curves, and an fp16
    export well under 20 MB."""
    ck = run_dir / "checkpoints"
    assert (ck / "latest.zip").is_file() and (ck / "latest.json").is_file()
    assert len(list((run_dir / "logs").glob("run*/events.out.tfevents*"))) == 2
    assert (run_dir / "curves.png").stat().st_size > 1000
    doc = torch.load(run_dir / "policy.pt", weights_only=True)
    assert doc["method"] == "fse"
    assert all(
        v.dtype == torch.float16 for v in doc["state_dict"].values() if v.is_floating_point()
    )
    assert (run_dir / "policy.pt").stat().st_size < 20e6


def test_exported_policy_drives_a_learned_selector(run_dir: Path) -> None:
    """LearnedFrontierSelector loads the export and picks a valid frontier from a live context."""
    selector = LearnedFrontierSelector(run_dir / "policy.pt")
    env = GlobalPolicyEnv(debug_env("fse"))
    env.reset(seed=0)
    ctx = env.agent.global_step_context()
    action = selector.action(ctx)
    assert env.action_masks()[action]
    goal = selector.select(ctx)
    assert goal.cells_global_ij.shape == (1, 2)
    agent = NavAgent(selector, GroundTruthSegmenter(), env.config.agent)
    obs, _ = env.sim.reset(seed=0)
    agent.reset(seed=0)
    for _ in range(5):
        obs, _, term, trunc, _ = env.sim.step(agent.act(obs))
        if term or trunc:
            break
    assert selector.last_action is not None
    env.close()


def test_cli_plot(run_dir: Path, tmp_path: Path) -> None:
    """`fsenav curves DIR` rewrites DIR/curves.png; two runs go onto one sheet at --out; a
    folder that is no training run is a one-line error naming it."""
    import argparse

    from fsenav.cli import curves as cli_curves

    parser = argparse.ArgumentParser()
    cli_curves.register(parser.add_subparsers())
    (run_dir / "curves.png").unlink()
    args = parser.parse_args(["curves", str(run_dir)])
    assert args.func(args) == 0 and (run_dir / "curves.png").is_file()
    sheet = tmp_path / "both.png"
    two = [str(run_dir), str(run_dir)]
    args = parser.parse_args(["curves", *two, "--out", str(sheet)])
    assert args.func(args) == 0
    with Image.open(sheet) as img:
        pixels = np.asarray(img.convert("RGB")).reshape(-1, 3)
    assert img.size[0] > 800 and len(np.unique(pixels, axis=0)) > 50
    args = parser.parse_args(["curves", str(tmp_path)])
    with pytest.raises(FsenavError, match="not a training folder"):
        args.func(args)


def test_curves_table_summarises_what_the_logs_hold(
    run_dir: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """`fsenav curves --table --json`: the first/last success rates are those of the monitor's
    episodes and the medians those of the logged updates."""
    import argparse
    import csv

    from fsenav.cli import curves as cli_curves
    from fsenav.rl.curves import read_monitor

    parser = argparse.ArgumentParser()
    cli_curves.register(parser.add_subparsers())
    args = parser.parse_args(["curves", str(run_dir), "--table", "--json", "--window", "2"])
    assert args.func(args) == 0
    doc = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    episodes = read_monitor(run_dir)
    assert doc["episodes"] == len(episodes["success"]) > 0
    assert doc["success_first"] == pytest.approx(np.mean(episodes["success"][:2]))
    assert doc["success_last"] == pytest.approx(np.mean(episodes["success"][-2:]))
    assert doc["frames_per_s"] > 0
    kls = []
    for path in sorted((run_dir / "logs").glob("run*/progress.csv")):
        with open(path, encoding="utf-8") as f:
            kls += [
                float(r["train/approx_kl"]) for r in csv.DictReader(f) if r.get("train/approx_kl")
            ]
    assert doc["updates"] == len(kls)  # SB3 writes an update's losses with the next rollout
    if kls:
        assert doc["medians"]["approx_kl"] == pytest.approx(np.median(kls[-2:]))
    else:
        assert np.isnan(doc["medians"]["approx_kl"])
    args = parser.parse_args(["curves", str(run_dir), "--table"])
    assert args.func(args) == 0
    table = capsys.readouterr().out.strip().splitlines()
    assert len(table) == 3 and table[2].startswith(f"| {run_dir} |")
    args = parser.parse_args(["curves", str(run_dir), "--json"])
    with pytest.raises(FsenavError, match="--json goes with --table"):
        args.func(args)


def test_run_summary_of_known_logs(tmp_path: Path) -> None:
    """summarize_run on hand-written logs in SB3's formats: the first and last episodes'
    rates, the medians of the last updates (the rollout row without losses skipped, runs in
    order) and the last frames-per-second figure."""
    from fsenav.rl.curves import summarize_run

    (tmp_path / "monitor").mkdir()
    rows = [(9.0, 1.0, 0.5), (2.0, 0.0, 0.0), (3.0, 0.0, 0.0), (8.0, 1.0, 0.4), (7.0, 1.0, 0.2)]
    lines = ['#{"t_start": 0.0, "env_id": "None"}', "r,l,t,success,spl,episode_frames"]
    lines += [f"{r},3,1.0,{ok},{spl},40" for r, ok, spl in rows]
    (tmp_path / "monitor" / "run000.monitor.csv").write_text("\n".join(lines) + "\n")
    head = "charts/frames,charts/frames_per_s,train/approx_kl,train/explained_variance\n"
    for run, body in (
        ("run000", "40,10.0,,\n80,12.0,0.1,0.5\n"),
        ("run001", "120,9.0,0.3,0.1\n160,11.0,0.2,0.3\n"),
    ):
        (tmp_path / "logs" / run).mkdir(parents=True)
        (tmp_path / "logs" / run / "progress.csv").write_text(head + body)
    summary = summarize_run(tmp_path, window=2)
    assert (summary.episodes, summary.frames, summary.updates) == (5, 200, 3)
    assert (summary.success_first, summary.success_last) == (0.5, 1.0)
    assert summary.spl_first == pytest.approx(0.25) and summary.spl_last == pytest.approx(0.3)
    assert summary.medians["approx_kl"] == pytest.approx(0.25)  # of 0.3 and 0.2
    assert summary.medians["explained_variance"] == pytest.approx(0.2)
    assert np.isnan(summary.medians["value_loss"])  # never logged
    assert summary.frames_per_s == 11.0


def test_wrong_method_missing_file_and_foreign_files_raise_one_line(
    run_dir: Path, tmp_path: Path
) -> None:
    """A fse checkpoint for semexp, a missing file, a foreign file: one-line errors naming it."""
    with pytest.raises(PolicyCheckpointError) as err:
        LearnedSemExpSelector(run_dir / "policy.pt")
    assert "policy.pt" in str(err.value) and "semexp" in str(err.value)
    assert "\n" not in str(err.value)
    missing = tmp_path / "none.pt"
    with pytest.raises(PolicyCheckpointError, match=r"none\.pt"):
        load_policy(missing, ["fse"])
    foreign = tmp_path / "foreign.pt"
    torch.save({"weights": 1}, foreign)
    with pytest.raises(PolicyCheckpointError, match="not an fsenav"):
        load_policy(foreign, ["fse"])


def test_wrong_shape_raises_one_line(run_dir: Path, tmp_path: Path) -> None:
    """Weights that do not fit the described network: one line naming the file."""
    doc = torch.load(run_dir / "policy.pt", weights_only=True)
    doc["net"]["feature_dim"] = 64
    bad = tmp_path / "bad.pt"
    torch.save(doc, bad)
    with pytest.raises(PolicyCheckpointError, match=r"bad\.pt.*do not fit") as err:
        load_policy(bad, ["fse"])
    assert "\n" not in str(err.value)


def test_fresh_run_refuses_to_overwrite(run_dir: Path) -> None:
    """Starting a new run in a folder with a checkpoint asks for --resume."""
    cfg = debug_train("fse", frames=10, out_dir=str(run_dir))
    with pytest.raises(TrainError, match="resume"):
        train(cfg)


class _Payload:
    """Stands for a zip entry that runs code when read: sets ``builtins.fsenav_payload_ran``."""

    def __reduce__(self) -> tuple[object, tuple[str]]:
        return (exec, ("import builtins; builtins.fsenav_payload_ran = True",))


def _rewrite_data(source: Path, target: Path, **entries: object) -> None:
    """Copy an SB3 zip, replacing ``data`` entries by cloudpickles of ``entries``."""
    import base64
    import json
    import pickle
    import zipfile

    with zipfile.ZipFile(source) as zin, zipfile.ZipFile(target, "w") as zout:
        for name in zin.namelist():
            raw = zin.read(name)
            if name == "data":
                data = json.loads(raw)
                for key, value in entries.items():
                    data[key] = {":serialized:": base64.b64encode(pickle.dumps(value)).decode()}
                raw = json.dumps(data).encode()
            zout.writestr(name, raw)


def test_resume_loads_what_sb3_loads_without_unpickling(run_dir: Path) -> None:
    """load_checkpoint gives SB3's own load: same counters, episode windows and weights."""
    from sb3_contrib import MaskablePPO

    from fsenav.rl.train import load_checkpoint, make_vec_env

    cfg = debug_train("fse", workers=1, out_dir=str(run_dir), progress=False)
    latest = run_dir / "checkpoints" / "latest.zip"
    venv = make_vec_env(cfg, 0)
    try:
        ours = load_checkpoint(latest, cfg, venv)
        theirs = MaskablePPO.load(str(latest), env=venv, device=cfg.device)
    finally:
        venv.close()
    assert ours.num_timesteps == theirs.num_timesteps and ours._n_updates == theirs._n_updates
    assert list(ours.ep_info_buffer) == list(theirs.ep_info_buffer) and ours.ep_info_buffer
    assert type(ours.policy) is type(theirs.policy)
    for a, b in zip(ours.policy.parameters(), theirs.policy.parameters(), strict=True):
        assert torch.equal(a, b)
    assert ours.clip_range(1.0) == theirs.clip_range(1.0)
    assert ours.lr_schedule(1.0) == theirs.lr_schedule(1.0)


def test_truncated_or_tampered_resume_zip_gives_one_line_unrun(
    run_dir: Path, tmp_path: Path
) -> None:
    """A cut zip, and zips whose episode window or policy class would run code: one-line
    TrainError, and the code never runs."""
    from fsenav.rl.train import load_checkpoint, make_vec_env

    latest = run_dir / "checkpoints" / "latest.zip"
    cut = tmp_path / "cut.zip"
    cut.write_bytes(latest.read_bytes()[:3000])
    window = tmp_path / "window.zip"
    _rewrite_data(latest, window, ep_info_buffer=_Payload())
    foreign = tmp_path / "foreign.zip"
    _rewrite_data(latest, foreign, my_hook=_Payload())
    cfg = debug_train("fse", workers=1, out_dir=str(tmp_path), progress=False)
    venv = make_vec_env(cfg, 0)
    vars(builtins).pop("fsenav_payload_ran", None)
    try:
        for path in (cut, window, foreign):
            with pytest.raises(TrainError, match=rf"{path.stem}\.zip") as err:
                load_checkpoint(path, cfg, venv)
            assert "\n" not in str(err.value)
        policy_class = tmp_path / "policy_class.zip"
        _rewrite_data(latest, policy_class, policy_class=_Payload())
        load_checkpoint(policy_class, cfg, venv)  # the class is rebuilt from the config
    finally:
        venv.close()
    assert not hasattr(builtins, "fsenav_payload_ran")


def test_ppo_flags_set_a_fresh_run_and_a_resume_keeps_the_saved_ones(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """--n-steps / --minibatches / --epochs / --learning-rate / --ent-coef / --normalize-reward
    replace the preset's fields; with --resume, or with a non-positive step size, they are
    one-line errors; the PPO settings saved in OUT/config.json are what a resume uses, whatever
    the preset says."""
    parser = argparse.ArgumentParser()
    subs = parser.add_subparsers()
    register_train(subs)
    base = ["train", "--method", "fse", "--out", str(tmp_path)]
    args = parser.parse_args([*base, "--n-steps", "128", "--minibatches", "4", "--epochs", "8"])
    ppo = ppo_overrides(args, PPOConfig.preset("cpu"))
    assert (ppo.n_steps, ppo.num_minibatches, ppo.learning_rate) == (128, 4, 2.5e-4)
    assert ppo.n_epochs == 8
    assert not ppo.normalize_reward
    normalized = ppo_overrides(parser.parse_args([*base, "--normalize-reward"]), ppo)
    assert normalized == replace(ppo, normalize_reward=True)
    with pytest.raises(FsenavError, match="--normalize-reward: a resumed run keeps"):
        ppo_overrides(parser.parse_args([*base, "--normalize-reward", "--resume"]), ppo)
    unchanged = parser.parse_args(base)
    assert ppo_overrides(unchanged, PPOConfig.preset("cpu")) == PPOConfig.preset("cpu")
    with pytest.raises(FsenavError, match="--n-steps: a resumed run keeps the PPO settings"):
        ppo_overrides(parser.parse_args([*base, "--n-steps", "64", "--resume"]), ppo)
    lam = ppo_overrides(parser.parse_args([*base, "--gamma", "0.9", "--gae-lambda", "0.5"]), ppo)
    assert (lam.gamma, lam.gae_lambda) == (0.9, 0.5)
    with pytest.raises(FsenavError, match=r"--gae-lambda must be in \[0, 1\]"):
        ppo_overrides(parser.parse_args([*base, "--gae-lambda", "1.5"]), ppo)
    with pytest.raises(FsenavError, match="--learning-rate must be > 0"):
        ppo_overrides(parser.parse_args([*base, "--learning-rate", "0"]), ppo)
    assert main([*base, "--preset", "debug", "--ent-coef", "-1"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--ent-coef must be >= 0" in err[0]
    saved = debug_train("fse", out_dir=str(tmp_path))
    saved = replace(saved, ppo=replace(saved.ppo, n_steps=7))
    (tmp_path / "config.json").write_text(json.dumps(saved.to_json()))
    asked = debug_train("fse", out_dir=str(tmp_path))
    assert saved_ppo(asked) == replace(PPOConfig.preset("debug"), n_steps=7)
    (tmp_path / "config.json").write_text(json.dumps({"ppo": {"n_step": 3}}))
    with pytest.raises(TrainError, match=r"config\.json: ppo is not a PPOConfig"):
        saved_ppo(asked)


def test_normalized_reward_scale_is_saved_and_restored_on_resume(tmp_path: Path) -> None:
    """--normalize-reward: the checkpoint keeps the running return statistics and a resume
    scales rewards with them (not with fresh ones); the episode log keeps raw returns."""
    from stable_baselines3.common.vec_env import VecMonitor

    from fsenav.rl.train import make_vec_env, restore_reward_scale

    cfg = debug_train(
        "fse", frames=100, workers=1, out_dir=str(tmp_path), progress=False, sim="map"
    )
    cfg = replace(cfg, ppo=replace(cfg.ppo, normalize_reward=True))
    train(cfg)
    doc = json.loads((tmp_path / "checkpoints" / "latest.json").read_text(encoding="utf-8"))
    scale = doc["reward_scale"]
    assert scale["count"] > 4 and scale["var"] > 0
    venv = make_vec_env(cfg, 0)
    try:
        assert isinstance(venv.venv, VecMonitor)  # the episode log sees the raw rewards
        assert venv.ret_rms.count < 1  # fresh statistics...
        restore_reward_scale(venv, scale)
        assert venv.ret_rms.count == scale["count"]  # ... replaced by the saved ones
        assert float(venv.ret_rms.var) == pytest.approx(scale["var"])
    finally:
        venv.close()
    resumed = train(replace(cfg, frames=200), resume=True)
    assert resumed.frames_done >= 200
    later = json.loads((tmp_path / "checkpoints" / "latest.json").read_text(encoding="utf-8"))
    assert later["reward_scale"]["count"] > scale["count"]  # continued, not restarted


@pytest.mark.parametrize("saved_world", ["default", None])
def test_a_resume_keeps_the_saved_runs_world(
    saved_world: str | None, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """A run of generated simple-world houses, saved under the old name ``default`` or
    before the worlds had names (no ``world``), resumes with --world simple or default; with
    the new default world, homes, it is a TrainError, and from the CLI exit 2 with one line
    naming --world simple (it would otherwise go on in other houses)."""
    from fsenav.rl.train import TrainConfig, _check_resume

    ck = tmp_path / "checkpoints"
    ck.mkdir()
    (ck / "latest.zip").write_bytes(b"")
    (ck / "state.json").write_text(json.dumps({"frames_done": 0}))
    saved = debug_train("fse", out_dir=str(tmp_path)).to_json()
    if saved_world is None:
        del saved["env"]["episodes"]["world"]
    else:
        saved["env"]["episodes"]["world"] = saved_world
    (tmp_path / "config.json").write_text(json.dumps(saved))
    assert _check_resume(debug_train("fse", out_dir=str(tmp_path)))
    old_name = replace(DEBUG_EPISODES, world="default")
    assert _check_resume(TrainConfig.from_preset("fse", "debug", old_name, out_dir=str(tmp_path)))
    homes = TrainConfig.from_preset("fse", "debug", out_dir=str(tmp_path))
    assert homes.env.episodes.world == "homes"
    with pytest.raises(TrainError, match="trained in the simple world, not 'homes'"):
        _check_resume(homes)
    args = ["train", "--method", "fse", "--preset", "debug", "--out", str(tmp_path), "--resume"]
    assert main(args) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "resume with --world simple" in err[0]
