"""coopenv installed from its wheel, outside the checkout: the models, the configs and the compiled
kernels' cache are found from any folder, and the environments and the command line run.

The wheel is built from a copy of the package's sources (so the checkout gets no build/ folder),
installed with ``pip --target`` into a temporary folder, and imported from there (first on
``PYTHONPATH``, ahead of the editable install the suite runs in) by a process whose working folder
is not the checkout."""

import json
import os
import shutil
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
SOURCES = ("pyproject.toml", "README.md", "LICENSE", "coopenv", "urdf", "train/configs")

CHECK = textwrap.dedent("""
    import json, sys
    from pathlib import Path
    import gymnasium as gym
    import numpy as np
    import coopenv
    from coopenv.lab.configs import config_file
    from coopenv.lab.rllib_common import load_config
    from coopenv.sim import urdf_path

    site = Path(sys.argv[1]).resolve()
    env = gym.make("CoopManip-v0")
    obs, info = env.reset(seed=0)
    for _ in range(3):
        obs, reward, terminated, truncated, info = env.step(np.zeros(env.action_space.shape))
    env.close()
    penv = coopenv.parallel_env(n_followers=2, task="reach")
    observations, infos = penv.reset(seed=1)
    penv.step({a: np.zeros(penv.action_space(a).shape) for a in penv.agents})
    penv.close()
    print(json.dumps({
        "package": coopenv.__file__,
        "urdf": str(urdf_path("youbot.urdf")),
        "config": str(config_file("ppo_reach.yml")),
        "leader_config_keys": sorted(load_config("reach", roles=["leader"])),
        "observation": list(obs.shape),
        "in_site": Path(coopenv.__file__).resolve().is_relative_to(site),
    }))
""")


@pytest.fixture(scope="module")
def installed(tmp_path_factory):
    """(site folder, environment) of coopenv installed from a freshly built wheel."""
    work = tmp_path_factory.mktemp("wheel")
    src = work / "src"
    for name in SOURCES:
        origin = ROOT / name
        if origin.is_dir():
            shutil.copytree(origin, src / name, ignore=shutil.ignore_patterns("__pycache__", "*.nbi", "*.nbc"))
        else:
            (src / name).parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(origin, src / name)
    dist = work / "dist"
    pip = [sys.executable, "-m", "pip", "--disable-pip-version-check", "-q"]
    subprocess.run([*pip, "wheel", "--no-deps", "--no-build-isolation", "-w", str(dist), str(src)], check=True,
                   cwd=work, capture_output=True, timeout=300)
    wheel = next(dist.glob("coopenv-*.whl"))
    site = work / "site"
    subprocess.run([*pip, "install", "--no-deps", "--no-compile", "--target", str(site), str(wheel)], check=True,
                   cwd=work, capture_output=True, timeout=300)
    env = {**os.environ, "PYTHONPATH": str(site), "COOPENV_CACHE_DIR": str(work / "cache"), "MPLBACKEND": "Agg"}
    env.pop("NUMBA_CACHE_DIR", None)
    elsewhere = work / "elsewhere"
    elsewhere.mkdir()
    return site, env, elsewhere, work / "cache"


def test_the_wheel_carries_the_models_the_configs_and_the_command_line(installed):
    site, _, _, _ = installed
    assert (site / "coopenv" / "_urdf" / "youbot.urdf").is_file()
    assert (site / "coopenv" / "_urdf" / "slab.urdf").is_file()
    assert (site / "coopenv" / "_configs" / "rllib_reach_team_cloned.yml").is_file()
    assert (site / "coopenv" / "lab" / "train_multiagent.py").is_file()
    entry = next(site.glob("coopenv-*.dist-info")) / "entry_points.txt"
    assert "coopenv = coopenv.__main__:main" in entry.read_text()


@pytest.mark.slow
def test_the_installed_envs_reset_and_step_from_another_folder(installed):
    site, env, elsewhere, cache = installed
    out = subprocess.run([sys.executable, "-c", CHECK, str(site)], cwd=elsewhere, env=env, capture_output=True,
                         text=True, timeout=600)
    assert out.returncode == 0, out.stderr[-3000:]
    report = json.loads(out.stdout.strip().splitlines()[-1])
    assert report["in_site"], report["package"]
    assert Path(report["urdf"]).resolve().is_relative_to(site.resolve())
    assert Path(report["config"]).resolve().is_relative_to(site.resolve())
    assert "observation_filter" in report["leader_config_keys"]  # --roles leader: rllib_reach_leader.yml
    assert report["observation"] == [36]
    assert list(cache.rglob("*.nbi")), "the kernels were not cached in COOPENV_CACHE_DIR"
    assert not list((site / "coopenv").rglob("*.nbi")), "kernels cached inside the installed package"


def test_the_installed_command_line_runs_the_paper_simulation(installed):
    site, env, elsewhere, _ = installed
    out_dir = elsewhere / "ppc"
    run = subprocess.run([sys.executable, "-m", "coopenv", "ppc", "--duration", "1", "--no-plots", "--out",
                          str(out_dir)], cwd=elsewhere, env=env, capture_output=True, text=True, timeout=600)
    assert run.returncode == 0, run.stderr[-3000:]
    summary = json.loads((out_dir / "summary.json").read_text())
    assert summary["sim_seconds"] == pytest.approx(1.0, abs=0.01)
    listing = subprocess.run([sys.executable, "-m", "coopenv", "--help"], cwd=elsewhere, env=env,
                             capture_output=True, text=True, timeout=120)
    assert listing.returncode == 0 and "train-team" in listing.stdout
