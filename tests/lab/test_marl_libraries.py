"""The MARL libraries on the ParallelEnv, unmodified: TorchRL's PettingZoo wrapper and its spec
check, a BenchMARL experiment on the shipped task, SuperSuit's parameter sharing for SB3."""

import numpy as np
import pytest

torchrl = pytest.importorskip("torchrl")
pytest.importorskip("benchmarl")
pytest.importorskip("supersuit")

pytestmark = pytest.mark.xdist_group("marl")


def test_torchrl_wraps_the_parallel_env_as_it_comes_and_its_specs_check():
    from torchrl.envs.utils import check_env_specs

    from coopenv.lab.benchmarl_task import torchrl_env

    env = torchrl_env(task="reach")
    assert env.group_map == {"follower": ["follower_0", "follower_1"], "leader": ["leader_0"]}
    spec = env.observation_spec
    assert spec["follower", "observation"].shape == (2, 28) and spec["leader", "observation"].shape == (1, 36)
    assert spec["state"].shape == (69,)
    assert "cost" in spec["leader", "info"].keys() and "termination" in spec["follower", "info"].keys()
    check_env_specs(env)
    rollout = env.rollout(3)
    assert rollout["next", "leader", "info", "cost"].shape == (3, 1)
    env.close()


def test_a_benchmarl_mappo_experiment_collects_and_trains_a_batch_and_its_actor_plays(tmp_path):
    from benchmarl.algorithms import MappoConfig
    from benchmarl.experiment import Experiment, ExperimentConfig
    from benchmarl.models import MlpConfig

    import coopenv
    from coopenv.lab.benchmarl_task import CoopManipTask, export_policy, load_role_policy

    task = CoopManipTask.TEAM_REACH.get_task(config={"baseline_roles": ["leader"]})
    assert task.config["observation_dtype"] == "float32" and task.max_steps(None) == 600
    config = ExperimentConfig.get_from_yaml()
    config.loggers, config.evaluation, config.render, config.create_json = [], False, False, False
    config.max_n_frames = config.on_policy_collected_frames_per_batch = 100
    config.on_policy_n_envs_per_worker, config.on_policy_minibatch_size, config.on_policy_n_minibatch_iters = 1, 50, 1
    config.save_folder, config.checkpoint_at_end = str(tmp_path), False
    experiment = Experiment(task=task, algorithm_config=MappoConfig.get_from_yaml(),
                            model_config=MlpConfig.get_from_yaml(), critic_model_config=MlpConfig.get_from_yaml(),
                            seed=0, config=config)
    assert experiment.group_map == {"follower": ["follower_0", "follower_1"]}
    experiment.run()
    assert experiment.total_frames == 100
    folder = export_policy(experiment, tmp_path / "policy")
    penv = coopenv.parallel_env(task="reach")
    obs, _ = penv.reset(seed=10000)
    act = load_role_policy(folder, "follower", penv)
    action = act(obs["follower_0"])
    assert action.shape == (6,) and np.all(np.abs(action) <= 1.0)
    assert np.array_equal(action, act(obs["follower_0"]))  # deterministic: the distribution's mode
    with pytest.raises(ValueError, match="leader"):
        load_role_policy(folder, "leader", penv)
    penv.close()


@pytest.mark.parametrize("roles", ["follower", "team"])
def test_supersuit_parameter_sharing_trains_one_sb3_policy_for_the_agents(roles):
    from stable_baselines3 import PPO

    from coopenv.lab.parameter_sharing import shared_policy_vec_env

    venv = shared_policy_vec_env(roles, task="reach")
    rows, size = (2, 28) if roles == "follower" else (3, 36 + 2)  # the team: padded, with the role one-hot
    assert venv.num_envs == rows and venv.observation_space.shape == (size,)
    model = PPO("MlpPolicy", venv, n_steps=32, batch_size=32, n_epochs=1, device="cpu", seed=0)
    model.learn(64)
    obs = venv.reset()
    assert obs.shape == (rows, size) and model.predict(obs, deterministic=True)[0].shape == (rows, 6)
    venv.close()
