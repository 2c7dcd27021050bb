"""auvtrack.compile_notice: the callback runs once on a real numba compilation and not on a cached call."""

from __future__ import annotations

import numba
import pytest

from auvtrack.compile_notice import MESSAGE, announce_compilation


def _fresh():
    # a new function object each call: numba has compiled nothing of it yet (and cache=False: no disk cache)
    @numba.njit(cache=False)
    def inner(x):
        return x + 1.0

    @numba.njit(cache=False)
    def outer(x):
        return inner(x) * 2.0

    return outer


def test_first_compile_is_announced_once_and_a_compiled_call_is_not():
    calls = []
    f = _fresh()
    with announce_compilation(lambda: calls.append(1)):
        assert f(1.0) == 4.0  # compiles outer and inner: two compile events, one announcement
        assert f(2.0) == 6.0
    assert calls == [1]
    with announce_compilation(lambda: calls.append(2)):
        assert f(3.0) == 8.0  # already compiled for float64
    assert calls == [1]


def test_a_new_signature_is_a_compilation():
    calls = []
    f = _fresh()
    f(1.0)
    with announce_compilation(lambda: calls.append(1)):
        f(1)  # int64: a second compilation of the same dispatcher
    assert calls == [1]


def test_outside_the_block_nothing_is_called(capsys):
    calls = []
    with announce_compilation(lambda: calls.append(1)):
        pass
    _fresh()(1.0)
    assert calls == []


def test_default_callback_prints_the_message_on_stderr(capsys):
    with announce_compilation():
        _fresh()(1.0)
    err = capsys.readouterr().err
    assert err.count(MESSAGE) == 1


def test_the_envs_first_reset_announces_a_compilation_once(monkeypatch, capsys):
    pytest.importorskip("gymnasium")
    import auvtrack.gym.env as gym_env
    from auvtrack.gym import make
    from auvtrack.gym.compiled import reset_batch

    @numba.njit(cache=False)
    def fresh_reset(mask, model, a, ctl, bank, ref, d, g, task, ts, X0, CU, S, CSt, FZ, GS, ES_, RNG, OBS_):
        reset_batch(mask, model, a, ctl, bank, ref, d, g, task, ts, X0, CU, S, CSt, FZ, GS, ES_, RNG, OBS_)

    # a reset function this process has not compiled, as on a machine with a cold cache
    monkeypatch.setattr(gym_env, "reset_batch", fresh_reset)
    monkeypatch.setattr(gym_env, "_warm", set())
    monkeypatch.setattr(gym_env, "_announced", False)
    env = make("paper/comprehensive", max_steps=5, seed=0)
    env.reset()
    env.reset()
    env.step(env.action_space.sample())
    assert capsys.readouterr().err.count(MESSAGE) == 1
