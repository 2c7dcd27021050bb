"""The observation's ``prev_*`` entries are the command the environment applied, in action units, always finite.

An action beyond a loop's range is clipped before the actuators; the next observation shows the clipped value
(the loop's bound over its action scale), not the raw number. A non-finite action is applied as given (NaN
diverges the vehicle and terminates the step with the penalty); its entry is written as 0, the rule the module
documents for non-finite values, so a vector env's ``NormalizeObservation`` statistics stay finite for all.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

gymnasium = pytest.importorskip("gymnasium")

from auvtrack.gym import OBS, make  # noqa: E402

SHORT = {"simulation.duration": 20.0}
PREV = slice(len(OBS), None)  # the previous-action entries (controlled = heading, depth)


def _env(**kw):
    return make("paper/comprehensive", reset_noise=0.0, dtype=np.float64, overrides=SHORT, **kw)


def test_a_clipped_action_is_observed_as_applied():
    env = _env()
    env.reset()
    obs, *_ = env.step(np.array([1e6, -1e6]))
    # heading: 1e6 x 1000 N m clipped to the 1000 N m rudder limit; depth: -1e6 x 30 deg clipped to -30 deg
    assert obs[PREV].tolist() == [1.0, -1.0]
    obs, *_ = env.step(np.array([0.3, -0.7]))  # inside the range: the action itself, exactly
    assert obs[PREV].tolist() == [0.3, -0.7]
    obs, *_ = env.step(np.array([math.inf, 2.0]))  # +inf is clipped like any number beyond the range
    assert obs[PREV].tolist() == [1.0, 1.0]


def test_physical_actions_are_observed_as_the_applied_command():
    env = _env(actions="physical")
    env.reset()
    hi = env.action_space.high.astype(float)
    obs, *_ = env.step(np.array([5e4, -3.0]))  # N m, rad: beyond the rudder and pitch-reference limits
    assert obs[PREV].tolist() == [hi[0], -hi[1]]
    assert hi[0] == 1000.0 and hi[1] == pytest.approx(math.radians(30.0), rel=1e-12)


def test_a_nan_action_terminates_and_the_observation_stays_finite():
    env = _env(terminal_penalty=9.0)
    env.reset()
    obs, rew, term, trunc, _ = env.step(np.array([math.nan, 0.25]))
    assert term and not trunc and rew == -9.0
    assert np.all(np.isfinite(obs))
    assert obs[PREV].tolist() == [0.0, 0.25]  # non-finite -> 0 (documented); the finite entry as applied


def test_vector_env_observes_what_each_environment_applied():
    from gymnasium.wrappers.vector import NormalizeObservation

    vec = NormalizeObservation(make("paper/comprehensive", num_envs=3, overrides=SHORT, reset_noise=0.0))
    vec.reset(seed=0)
    actions = np.array([[math.nan, 0.0], [1e6, 1e6], [0.5, -0.25]], dtype=np.float32)
    obs, _, term, _, _ = vec.step(actions)
    assert term.tolist() == [True, False, False]
    assert np.all(np.isfinite(obs))  # normalised with statistics that every environment fed
    assert np.all(np.isfinite(vec.obs_rms.mean)) and np.all(np.isfinite(vec.obs_rms.var))
    raw = vec.env._batch.observations()  # the unnormalised observations of the step
    assert raw[:, PREV].tolist() == [[0.0, 0.0], [1.0, 1.0], [0.5, -0.25]]
