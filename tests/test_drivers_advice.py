"""How simulated drivers follow speed advice (``drivers.advice_lag_s``,
``drivers.advice_speed_noise``): late, at their own share, only while held; without SUMO,
and one real SUMO run."""

from __future__ import annotations

import numpy as np
import pytest

from gameplan_sumo.config import load_scenario
from gameplan_sumo.drivers.advice import NOISE_CLIP_SD, AdviceFollowing
from gameplan_sumo.model.commands import HoldAtStopLine, Release, SetSpeed, SetSpeedMode, SpeedMode
from gameplan_sumo.model.errors import ScenarioError

from .conftest import make_snapshot

HOLD = HoldAtStopLine("a", "S", 0, 145.0)


def snap(t: float, *vehicles: str):
    return make_snapshot(t, [(v, "S_0", 50.0, 10.0, "N") for v in vehicles])


def test_advice_to_a_held_driver_is_followed_a_lag_later_in_whole_steps():
    drivers = AdviceFollowing(lag_s=0.7, speed_noise=0.0, rng=np.random.default_rng(0))
    assert drivers.follow([HOLD], snap(0.0, "a")) == [HOLD], "the hold itself at once"
    assert drivers.follow([SetSpeed("a", 8.0)], snap(0.5, "a")) == []
    assert drivers.follow([SetSpeed("a", 7.0)], snap(1.0, "a")) == [], "0.5 s on: not yet"
    assert drivers.follow([], snap(1.5, "a")) == [SetSpeed("a", 8.0)], "the first step >= 0.7 s"
    assert drivers.follow([], snap(2.0, "a")) == [SetSpeed("a", 7.0)], "in the order told"
    assert drivers.follow([], snap(2.5, "a")) == []


def test_its_own_speed_back_and_a_release_take_effect_at_once_and_drop_pending_advice():
    drivers = AdviceFollowing(lag_s=2.0, speed_noise=0.0, rng=np.random.default_rng(0))
    drivers.follow([HOLD, SetSpeed("a", 8.0)], snap(0.0, "a"))
    back = SetSpeed("a", -1.0)
    assert drivers.follow([back], snap(0.5, "a")) == [back]
    assert drivers.follow([], snap(2.0, "a")) == [], "the advice it had not acted on is gone"
    drivers.follow([SetSpeed("a", 8.0)], snap(2.5, "a"))
    go = [SetSpeed("a", -1.0), Release("a"), SetSpeedMode("a", SpeedMode.released())]
    assert drivers.follow(go, snap(3.0, "a")) == go
    assert drivers.follow([], snap(5.0, "a")) == []
    assert "a" not in drivers.held
    slow = SetSpeed("a", 6.0)
    assert drivers.follow([slow], snap(5.5, "a")) == [slow], "not held: a yield, carried out"


def test_a_driver_who_breaks_form_or_leaves_acts_on_no_more_advice():
    drivers = AdviceFollowing(lag_s=1.0, speed_noise=0.0, rng=np.random.default_rng(0))
    drivers.follow([HOLD, HoldAtStopLine("b", "S", 0, 145.0)], snap(0.0, "a", "b"))
    drivers.follow([SetSpeed("a", 8.0), SetSpeed("b", 8.0)], snap(0.5, "a", "b"))
    drivers.forget("a")  # broke form
    assert drivers.follow([], snap(1.5, "a")) == [], "a broke form; b has left the network"


def test_flowing_traffic_told_to_yield_is_not_advice():
    drivers = AdviceFollowing(lag_s=1.0, speed_noise=0.2, rng=np.random.default_rng(0))
    yielding = SetSpeed("ring", 5.0)
    assert drivers.follow([yielding], snap(0.0, "ring")) == [yielding]
    # a driver whose hold failed (SUMO refused it: no release follows) is past its hold's
    # edge: a target speed there (yielding on a main road, say) is carried out at once
    drivers.follow([HOLD], snap(1.0, "a"))
    beyond = make_snapshot(9.0, [("a", "N_0", 20.0, 10.0, "")])
    assert drivers.follow([SetSpeed("a", 5.0)], beyond) == [SetSpeed("a", 5.0)]
    assert "a" not in drivers.held


def test_each_driver_follows_advice_at_its_own_share_drawn_once():
    noise = 0.1
    drivers = AdviceFollowing(lag_s=0.0, speed_noise=noise, rng=np.random.default_rng(3))
    ids = [f"v{k}" for k in range(2000)]
    s = snap(0.0, *ids)
    drivers.follow([HoldAtStopLine(v, "S", 0, 145.0) for v in ids], s)
    first = drivers.follow([SetSpeed(v, 10.0) for v in ids], s)
    again = drivers.follow([SetSpeed(v, 5.0) for v in ids], snap(0.5, *ids))
    shares = np.array([c.speed_m_s / 10.0 for c in first])
    assert [c.speed_m_s / 5.0 for c in again] == pytest.approx(shares), "drawn once a driver"
    assert shares.mean() == pytest.approx(1.0, abs=0.01)
    assert shares.std() == pytest.approx(noise, rel=0.1)
    assert abs(shares - 1.0).max() <= NOISE_CLIP_SD * noise + 1e-12
    same = AdviceFollowing(lag_s=0.0, speed_noise=noise, rng=np.random.default_rng(3))
    same.follow([HoldAtStopLine(v, "S", 0, 145.0) for v in ids], s)
    assert same.follow([SetSpeed(v, 10.0) for v in ids], s) == first, "reproducible"


def test_exact_following_changes_nothing():
    drivers = AdviceFollowing(lag_s=0.0, speed_noise=0.0, rng=np.random.default_rng(0))
    cmds = [HOLD, SetSpeed("a", 8.0), SetSpeed("a", -1.0), Release("a")]
    assert drivers.follow(cmds, snap(0.0, "a")) == cmds


@pytest.mark.parametrize(
    ("override", "key"),
    [
        ("drivers.advice_lag_s=-1", "drivers.advice_lag_s"),
        ("drivers.advice_lag_s=.nan", "drivers.advice_lag_s"),
        ("drivers.advice_speed_noise=0.5", "drivers.advice_speed_noise"),
        ("drivers.advice_speed_noise=-0.1", "drivers.advice_speed_noise"),
    ],
)
def test_bad_advice_settings_name_their_key(override, key):
    with pytest.raises(ScenarioError, match=key):
        load_scenario("intersection", [override])


@pytest.mark.sumo
def test_in_sumo_a_paced_driver_follows_the_advice_a_lag_later_at_its_own_share(tmp_path):
    from gameplan_sumo.model.seeds import SeedPlan

    from .test_pacing import STEP_S, Advised, _crossing

    late, held, lag_s, noise = Advised(), Advised(), 2.0, 0.1
    drivers = "{aggressive_share: 0, style_noise: 0, speed_dev: 0, advice_lag_s: 2}"
    (tmp_path / "a").mkdir(), (tmp_path / "b").mkdir()
    _crossing(tmp_path / "a", "advisory", late, drivers=drivers)  # (asserts no collision)
    _crossing(tmp_path / "b", "off", held, drivers=drivers)
    car, unpaced = late.frame("car")["speed"], held.frame("car")["speed"]
    advice = late.advice("car")
    first = min(advice)
    # the car is the first driver advised: its share is the advice stream's first draw
    z = float(np.clip(SeedPlan(1).rng("advice").standard_normal(), -3.0, 3.0))
    told = advice[first] * (1.0 + noise * z)
    until = slice(first + STEP_S, first + lag_s)
    assert car.loc[until].tolist() == unpaced.loc[until].tolist(), "as if not paced, for the lag"
    assert car.loc[first + lag_s + STEP_S] == pytest.approx(told, abs=0.01), "then at its share"
    assert told != pytest.approx(advice[first], abs=0.05), "not exactly what it was told"
