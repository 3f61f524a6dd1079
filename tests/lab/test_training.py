"""A smoke training run: a few thousand steps save a model that loads, normalises and acts."""

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

pytestmark = pytest.mark.slow  # training runs

ROOT = Path(__file__).resolve().parents[2]


@pytest.mark.parametrize(
    "algo, extra",
    [("ppo", "n_steps: 256\nbatch_size: 64\nn_epochs: 2\n"), ("sac", "learning_starts: 200\nbuffer_size: 5000\n")],
)
def test_smoke_training_saves_a_model_that_loads_and_acts(tmp_path, algo, extra):
    from coopenv.lab.common import CONFIG_DIR, load_leader

    base = (CONFIG_DIR / f"{algo}_reach.yml").read_text()
    cfg = tmp_path / "cfg.yml"
    overridden = {k.split(":")[0] for k in extra.splitlines()}
    kept = [line for line in base.splitlines() if line.split(":")[0].strip() not in overridden]
    cfg.write_text("\n".join(kept) + "\n" + extra)
    out = tmp_path / "run"
    cmd = [
        sys.executable,
        str(ROOT / "train" / "train_leader.py"),
        "--algo",
        algo,
        "--task",
        "reach",
        "--config",
        str(cfg),
        "--timesteps",
        "1024",
        "--n-envs",
        "2" if algo == "ppo" else "1",
        "--out",
        str(out),
        "--eval-freq",
        "512",
        "--eval-episodes",
        "1",
        "--no-progress",
    ]
    subprocess.run(cmd, check=True, cwd=ROOT, timeout=600)
    assert (out / "model.zip").is_file() and (out / "vecnormalize.pkl").is_file()
    run = json.loads((out / "run.json").read_text())
    assert run["timesteps"] >= 1024 and run["steps_per_second"] > 0
    predict, meta = load_leader(out)
    assert meta["algo"] == algo
    import gymnasium as gym

    env = gym.make("CoopManipReach-v0")
    obs, _ = env.reset(seed=10_001)
    for _ in range(3):
        action = predict(obs)
        assert action.shape == (6,) and np.all(np.abs(action) <= 1.0)
        obs, *_ = env.step(action)
    env.close()


def test_evaluate_runs_ppc_on_held_out_seeds(tmp_path):
    cmd = [
        sys.executable,
        str(ROOT / "train" / "evaluate.py"),
        "--task",
        "reach",
        "--episodes",
        "2",
        "--out",
        str(tmp_path),
    ]
    subprocess.run(cmd, check=True, cwd=ROOT, timeout=600)
    res = json.loads((tmp_path / "results.json").read_text())
    assert res["seeds"] == [10_000, 10_001]
    row = res["leaders"][0]
    assert row["leader"] == "ppc" and row["episodes"] == 2
    assert row["satisfaction_rate"] == 1.0  # PPC on reach: 100 % of held-out tasks is the docs' claim
    assert (tmp_path / "results.csv").is_file() and (tmp_path / "robustness.png").is_file()


def test_episodes_in_parallel_processes_are_the_serial_ones():
    """--jobs: the same episodes, in the same order, whether run here or in forked workers."""
    from coopenv.lab.evaluate import model_source, run_episodes

    source = model_source(ROOT / "train" / "reference" / "ppo_reach")
    meta = source[0]
    requests = [("CoopManipReach-v0", 10_000, "ppc", None, {})] + [
        (meta["env_id"], seed, "reference", source, meta["env_kwargs"]) for seed in (10_000, 10_001)
    ]
    serial, parallel = run_episodes(requests, jobs=1), run_episodes(requests, jobs=2)
    order = [(e["leader"], e["seed"]) for e in parallel]
    assert order == [("ppc", 10_000), ("reference", 10_000), ("reference", 10_001)]
    for a, b in zip(serial, parallel):
        assert a["robustness"] == b["robustness"] and np.array_equal(a["trace"]["p"], b["trace"]["p"])


def test_unknown_config_is_a_clear_error():
    from coopenv.lab.common import load_config

    with pytest.raises(ValueError, match="no hyperparameter file"):
        load_config("ppo", "juggling")
    with pytest.raises(ValueError, match="algo"):
        load_config("dqn", "reach")


@pytest.mark.parametrize("sig", ["SIGINT", "SIGTERM"])
def test_an_interrupted_run_saves_everything_and_resumes(tmp_path, sig):
    """A signal mid-training saves model, VecNormalize and run.json; --resume carries the step
    count on to --timesteps."""
    import signal
    import time

    cfg = tmp_path / "cfg.yml"
    cfg.write_text(
        "env_id: CoopManipReach-v0\npolicy: MlpPolicy\nn_steps: 128\nbatch_size: 64\nn_epochs: 1\n"
        "normalize:\n  norm_obs: true\n  norm_reward: true\n"
    )
    out = tmp_path / "run"
    cmd = [sys.executable, str(ROOT / "train" / "train_leader.py"), "--algo", "ppo", "--config", str(cfg),
           "--timesteps", "100000", "--n-envs", "2", "--out", str(out), "--eval-freq", "0",
           "--checkpoint-freq", "256", "--no-progress"]
    proc = subprocess.Popen(cmd, cwd=ROOT)
    deadline = time.time() + 180
    while not list((out / "checkpoints").glob("model_*_steps.zip")) and time.time() < deadline:
        assert proc.poll() is None, "training ended before the signal"
        time.sleep(0.2)
    proc.send_signal(getattr(signal, sig))
    assert proc.wait(timeout=120) == 0
    run = json.loads((out / "run.json").read_text())
    assert run["interrupted_by"] == sig
    assert 256 <= run["timesteps"] < 100000
    assert (out / "model.zip").is_file() and (out / "vecnormalize.pkl").is_file()
    first = run["timesteps"]
    target = first + 512
    resume = [sys.executable, str(ROOT / "train" / "train_leader.py"), "--resume", str(out), "--timesteps", str(target),
              "--eval-freq", "0", "--no-progress"]
    subprocess.run(resume, check=True, cwd=ROOT, timeout=300)
    run = json.loads((out / "run.json").read_text())
    assert run["interrupted_by"] is None
    assert target <= run["timesteps"] < target + 512  # carried on, not restarted
    assert run["resumed_from"][0]["timesteps"] == first


def test_a_warmup_stage_trains_on_its_env_first_and_hands_over_its_normalisation(tmp_path):
    """The sequence config's curriculum: reaches first, then the main env, one model throughout."""
    from coopenv.lab.common import CONFIG_DIR

    base = (CONFIG_DIR / "ppo_sequence.yml").read_text().replace("timesteps: 360000", "timesteps: 512")
    cfg = tmp_path / "cfg.yml"
    kept = [line for line in base.splitlines() if line.split(":")[0].strip() not in ("n_steps", "batch_size")]
    cfg.write_text("\n".join(kept) + "\nn_steps: 256\nbatch_size: 64\n")
    out = tmp_path / "run"
    cmd = [sys.executable, str(ROOT / "train" / "train_leader.py"), "--algo", "ppo", "--task", "sequence",
           "--config", str(cfg), "--timesteps", "1024", "--n-envs", "1", "--out", str(out), "--eval-freq", "512",
           "--eval-episodes", "1", "--no-progress"]
    subprocess.run(cmd, check=True, cwd=ROOT, timeout=600)
    warm = json.loads((out / "warmup.json").read_text())
    run = json.loads((out / "run.json").read_text())
    # periodic evaluation (and the best model it keeps) is on the main env, during the warm-up too
    assert warm["evaluation_env_id"] == run["evaluation_env_id"] == "CoopManipSequence-v0"
    assert (out / "eval" / "evaluations.npz").is_file()
    assert warm["env_id"] == "CoopManipReach-v0" and warm["timesteps"] == run["warmup"]["timesteps"] == 512
    assert run["env_id"] == "CoopManipSequence-v0" and run["timesteps"] == 1024 and run["steps_missing"] == 0
    from stable_baselines3 import PPO

    # the fine-tuning step size of warmup.after took over from the config's learning_rate
    assert run["hyperparameters"]["learning_rate"] == 3.0e-4
    assert PPO.load(out / "model.zip", device="cpu").learning_rate == run["warmup"]["after"]["learning_rate"] == 1.0e-4


@pytest.mark.parametrize("after, match", [({"gamma": 0.9}, "only learning_rate"), ({"learning_rate": -1}, "positive")])
def test_a_bad_warmup_after_is_a_clear_error(tmp_path, after, match):
    from coopenv.lab import train_leader

    cfg = tmp_path / "cfg.yml"
    cfg.write_text(
        "env_id: CoopManipSequence-v0\npolicy: MlpPolicy\nwarmup:\n  env_id: CoopManipReach-v0\n  timesteps: 512\n"
        f"  after: {json.dumps(after)}\n"
    )
    args = train_leader.parse_args(["--config", str(cfg), "--task", "sequence", "--out", str(tmp_path / "run")])
    with pytest.raises(ValueError, match=match):
        train_leader.train(args)


@pytest.mark.parametrize("text, match", [
    ("warmup:\n  env_id: CoopManipReach-v0\n  fraction: 0.5\n", "warmup.timesteps"),
    ("warmup:\n  env_id: CoopManipReach-v0\n  timesteps: 0\n", "warmup.timesteps must be a positive int"),
    ("n_timesteps: 1.5e5\n", "n_timesteps must be a positive int"),
    ("sampling:\n  envs_per_worker: 0\n", "envs_per_worker"),
    ("sampling:\n  workers: 2\n", "unknown keys"),
    ("sampling:\n  overlap: 1\n", "overlap must be true or false"),
    ("lagrangian:\n  cost_limit: -1\n", "lagrangian.cost_limit"),
    ("lagrangian:\n  multiplier_lr: 0\n", "lagrangian.multiplier_lr"),
    ("lagrangian:\n  step: 1\n", "unknown keys"),
])
def test_a_bad_step_budget_or_sampling_is_a_clear_error(text, match):
    import yaml

    from coopenv.lab.train_leader import Plan

    cfg = yaml.safe_load("env_id: CoopManipSequence-v0\npolicy: MlpPolicy\n" + text)
    with pytest.raises(ValueError, match=match):
        Plan.from_config(cfg)


def _fast_config(tmp_path) -> Path:
    cfg = tmp_path / "cfg.yml"
    cfg.write_text(
        "env_id: CoopManipSequence-v0\nwrapper: target_relative\nn_timesteps: 1024\n"
        "warmup:\n  env_id: CoopManipReach-v0\n  timesteps: 512\n"
        "sampling:\n  envs_per_worker: 1\n  overlap: true\n"
        "policy: MlpPolicy\nn_steps: 256\nbatch_size: 128\nn_epochs: 1\n"
        "normalize:\n  norm_obs: true\n  norm_reward: true\n"
    )
    return cfg


class _SlowClock:
    """A wall clock on which every reading is an hour after the last: a very slow machine."""

    def __init__(self):
        self.now = 0.0

    def perf_counter(self):
        self.now += 3600.0
        return self.now


def test_the_warm_up_switches_at_its_step_count_whatever_the_wall_clock_says(tmp_path, monkeypatch):
    """Steps are the contract: on a machine where every step takes hours the curriculum is the
    same (warm-up to its 512 steps, then the main env to the config's n_timesteps)."""
    from coopenv.lab import train_leader

    monkeypatch.setattr(train_leader, "time", _SlowClock())
    out = tmp_path / "run"
    args = train_leader.parse_args(["--config", str(_fast_config(tmp_path)), "--task", "sequence", "--n-envs", "1",
                                    "--out", str(out), "--eval-freq", "0", "--no-progress"])
    run = train_leader.train(args)
    warm = json.loads((out / "warmup.json").read_text())
    assert warm["timesteps"] == 512 and warm["wall_seconds"] > 3600
    assert run["timesteps"] == run["timesteps_asked"] == 1024 and run["steps_missing"] == 0
    assert not run["stopped_by_max_minutes"] and run["raw_step_us"] > 0


def test_the_wall_clock_cap_stops_a_run_and_says_how_many_steps_it_missed(tmp_path, monkeypatch, capsys):
    from coopenv.lab import train_leader

    monkeypatch.setattr(train_leader, "time", _SlowClock())
    out = tmp_path / "run"
    assert train_leader.main(["--config", str(_fast_config(tmp_path)), "--task", "sequence", "--n-envs", "1",
                              "--out", str(out), "--eval-freq", "0", "--no-progress", "--max-minutes", "30"]) == 0
    run = json.loads((out / "run.json").read_text())
    assert run["stopped_by_max_minutes"] and run["timesteps"] < 512  # stopped in the warm-up
    assert run["steps_missing"] == 1024 - run["timesteps"] > 0
    assert f"{run['steps_missing']} steps missing" in capsys.readouterr().err


def test_evaluate_reports_the_obstacle_contrast_and_a_task_with_no_baseline(tmp_path):
    """avoid: PPC on the plan keeps out of the obstacle; PPC on the plan made as if there were
    none goes through it. A formula with no sound plan gets "no baseline", not a row of numbers."""
    from coopenv.lab.evaluate import PPC_BLIND, run_episode, summarise

    eps = {name: [run_episode("CoopManipAvoid-v0", seed, name) for seed in (10_000, 10_001)]
           for name in ("ppc", PPC_BLIND)}
    sound, blind = summarise("ppc", eps["ppc"], None), summarise(PPC_BLIND, eps[PPC_BLIND], None)
    assert sound["satisfaction_rate"] == 1.0 and sound["constraint_violations"] == 0
    from coopenv.stl.planning import PlanConfig

    assert sound["constraint_margin_min"] >= PlanConfig().margin  # the plan's promise: clear by the margin
    assert blind["constraint_violations"] == 2 and blind["satisfaction_rate"] == 0.0
    # a mixture: tasks without a keep-out or corridor do not count either way
    mixed = summarise("ppc", eps["ppc"] + [run_episode("CoopManipReach-v0", 10_000, "ppc")], None)
    assert mixed["constraint_violations"] == 0 and mixed["constraint_margin_min"] == sound["constraint_margin_min"]
    none = run_episode("CoopManip-v0", 10_000, "ppc",
                       env_kwargs={"task": "F[0,10](norm(p - [0.5,0,0.4]) <= 0.1) & F[0,10](norm(v) <= 0.1)"})
    assert "no sound funnel plan" in none["no_baseline"]
    row = summarise("ppc", [none], None)
    assert row["satisfaction_rate"] == "no baseline"


def test_the_lagrange_multiplier_penalises_the_rollout_in_place_and_follows_the_episodes_cost(tmp_path):
    from coopenv.lab.train_leader import _lagrange_multiplier_class

    multiplier = _lagrange_multiplier_class()(tmp_path / "lagrangian.csv", cost_limit=1.0, multiplier_lr=0.1,
                                              multiplier_init=0.5)
    multiplier.num_timesteps = 0
    multiplier._on_training_start()
    rewards = np.array([1.0, 1.0], dtype=np.float32)
    for step in range(4):  # env 0 pays a cost at every step, env 1 none; both episodes end at the fourth
        rewards[:] = 1.0
        multiplier.locals = {"infos": [{"cost": 1.0}, {"cost": 0.0}], "dones": np.array([step == 3, step == 3]),
                             "rewards": rewards}
        multiplier._on_step()
        np.testing.assert_allclose(rewards, [0.5, 1.0])  # r - lambda c, in the array the buffer stores
    multiplier._on_rollout_end()  # J_c = (4 + 0) / 2 = 2 > 1: lambda rises by 0.1 x (2 - 1)
    assert multiplier.value == pytest.approx(0.6)
    multiplier.locals = {"infos": [{"cost": 0.0}] * 2, "dones": np.array([True, True]), "rewards": rewards}
    multiplier._on_step()
    multiplier._on_rollout_end()  # J_c = 0 < 1: lambda falls, never below zero
    assert multiplier.value == pytest.approx(0.5)
    rows = (tmp_path / "lagrangian.csv").read_text().splitlines()
    assert rows[0] == "timesteps,episodes,episode_cost,multiplier" and len(rows) == 3
