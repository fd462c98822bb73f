"""The factorial study's own contrasts (issue 19), exactly as pre-registered in
docs/results/factorial/README.md ("Contrasts and tests (fixed)"), on its runs table.

The generic report compares every strategy with one baseline inside each sweep cell. The
factorial design is different: SUMO's rules are run once per demand mode (and junction-risk
level) and serve every cell; the matched-compliance arm is a cell of its own per demand mode
and hazard shape, compared only with the primary cells; collisions are compared by the exact
conditional rate-ratio test, not by Wilcoxon. Within each controlled cell (demand mode x
junction risk x hazard shape x complier risk x deployment share):

- (a) GamePlan against FIFO, random, money, the max-speed bid and the oracle;
- (b) every controlled arm against SUMO's rules;
- (c) in the primary cells only, every controlled arm against matched-compliance SUMO of the
  same demand mode and hazard shape.

(a) is on the three primary endpoints, (b) and (c) on conflicts and collisions; the secondary
endpoints (time loss, throughput) are read with the same three contrasts and form the second
Holm family. Paired endpoints: per-seed differences (arm - reference) on the seeds where
both arms finished, Wilcoxon signed-rank (``stats.paired_test``) and the t interval of the mean
difference. Collisions: ``stats.rate_ratio`` on the counts pooled over those seeds, exposure =
departed vehicles. Holm across each family at once (``stats.holm_family``).
The decision rule is :mod:`gameplan_sumo.study.factorial_decision`.
"""

from __future__ import annotations

import math
from collections.abc import Iterator
from dataclasses import asdict, dataclass

import numpy as np
import pandas as pd

from ..model.errors import ScenarioError
from .paired import ALPHA
from .runs_table import missing
from .stats import clopper_pearson, holm_family, paired_test, rate_ratio, t_estimate

#: Arms (labels of the runs table's ``arm`` column) and how the report names them.
ARM_NAMES = {
    "gameplan": "GamePlan",
    "max-speed": "max-speed bid",
    "oracle": "oracle",
    "fifo": "FIFO",
    "random": "random",
    "economic": "money",
    "sumo": "SUMO's rules",
    "sumo-matched": "matched-compliance SUMO",
}
CONTROLLED = ("gameplan", "max-speed", "oracle", "fifo", "random", "economic")
#: Contrast (a): GamePlan against each of these.
A_REFERENCES = ("fifo", "random", "economic", "max-speed", "oracle")

CONFLICTS = "ttc_conflicts_per_1000_veh"
DEFECTIONS = "defections"
COLLISIONS = "collisions_per_1000_veh"
TIME_LOSS = "mean_time_loss_s"
THROUGHPUT = "throughput_veh_h"
#: Endpoint -> (Holm family, unit); the pre-registered endpoints only.
ENDPOINTS = {
    CONFLICTS: ("primary", "per 1000 vehicles"),
    DEFECTIONS: ("primary", "per run"),
    COLLISIONS: ("primary", "per 1000 vehicles"),
    TIME_LOSS: ("secondary", "s"),
    THROUGHPUT: ("secondary", "veh/h"),
}
#: Endpoints of each contrast.
CONTRAST_ENDPOINTS = {
    "a": (CONFLICTS, DEFECTIONS, COLLISIONS, TIME_LOSS, THROUGHPUT),
    "b": (CONFLICTS, COLLISIONS, TIME_LOSS, THROUGHPUT),
    "c": (CONFLICTS, COLLISIONS, TIME_LOSS, THROUGHPUT),
}
#: Factor columns of a cell, with the level a run has when its block leaves the key unset.
FACTORS = {
    "junction_risk": ("param.drivers.junction_risk", "by-valuation"),
    "hazard_shape": ("param.incentive.hazard_shape", "proportional"),
    "complier_risk": ("param.incentive.complier_risk", "zeroed"),
    "commandable_share": ("param.drivers.commandable_share", 1.0),
}
#: The factors of the main grid (the decision rule names their levels).
MAIN_FACTORS = ("hazard_shape", "complier_risk", "commandable_share")
WILCOXON = "Wilcoxon signed-rank, t interval of the mean difference"
RATE_RATIO = "exact conditional rate ratio (exposure: departed vehicles), Clopper-Pearson"


@dataclass(frozen=True)
class Cell:
    """One controlled cell of the design."""

    mode: str
    junction_risk: str
    hazard_shape: str
    complier_risk: str
    commandable_share: float

    @property
    def primary(self) -> bool:
        """complier risk zeroed, every vehicle commandable, main grid (100 seeds)."""
        return (
            self.junction_risk == "by-valuation"
            and self.complier_risk == "zeroed"
            and self.commandable_share == 1.0
        )

    @property
    def scope(self) -> str:
        """``main`` (the main grid) or ``robustness`` (junction risk independent of v)."""
        return "main" if self.junction_risk == "by-valuation" else "robustness"


def _arm(strategy: object, profile: object, matched: object) -> str:
    if strategy == "sumo":
        return "sumo" if missing(matched) else "sumo-matched"
    if strategy == "gameplan" and profile == "max-speed-ratio":
        return "max-speed"
    if strategy == "gameplan" and not missing(profile) and profile != "cmetric+speed":
        return f"gameplan@{profile}"  # not an arm of the design: in no contrast
    return str(strategy)


def label_runs(runs: pd.DataFrame) -> pd.DataFrame:
    """``runs`` with the columns ``arm``, ``mode`` and every factor of ``FACTORS`` (a block
    that leaves a factor unset runs its default level). ScenarioError naming a missing
    column."""
    for column in ("param.strategy", "param.demand.mode", "seed", "status"):
        if column not in runs:
            raise ScenarioError(f"factorial report: the runs table has no {column!r} column")

    def col(name: str) -> pd.Series:
        return runs[name] if name in runs else pd.Series(None, index=runs.index, dtype=object)

    arm = [
        _arm(s, p, m)
        for s, p, m in zip(
            runs["param.strategy"],
            col("param.behavior.profile"),
            col("param.drivers.sumo_rule_breaking"),
            strict=True,
        )
    ]
    out = runs.assign(arm=arm, mode=runs["param.demand.mode"].astype(str))
    for name, (column, default) in FACTORS.items():
        values = col(column).astype(object).where(col(column).notna(), default)
        out[name] = values.astype(float) if isinstance(default, float) else values.astype(str)
    return out


def cells(labelled: pd.DataFrame) -> list[Cell]:
    """The controlled cells of a labelled runs table, in the table's order."""
    controlled = labelled[labelled["arm"].isin(CONTROLLED)]
    keys = ["mode", *FACTORS]
    return [Cell(*k) for k in controlled[keys].drop_duplicates().itertuples(index=False)]


@dataclass(frozen=True)
class Contrast:
    """One planned test: ``arm`` minus (or over) ``reference`` on ``endpoint`` in ``cell``."""

    contrast: str
    arm: str
    reference: str
    endpoint: str
    cell: Cell


def planned(cell: Cell) -> Iterator[Contrast]:
    """Every contrast the pre-registration makes in ``cell``."""
    for endpoint in CONTRAST_ENDPOINTS["a"]:
        for ref in A_REFERENCES:
            yield Contrast("a", "gameplan", ref, endpoint, cell)
    for name, reference in (("b", "sumo"), ("c", "sumo-matched")):
        if name == "c" and not cell.primary:
            continue
        for endpoint in CONTRAST_ENDPOINTS[name]:
            for arm in CONTROLLED:
                yield Contrast(name, arm, reference, endpoint, cell)


def _runs_of(labelled: pd.DataFrame, arm: str, cell: Cell) -> pd.DataFrame:
    """The runs of ``arm`` that serve ``cell``: SUMO's rules of the cell's demand mode and
    junction risk; the matched arm of its mode and hazard shape; else the cell's own."""
    g = labelled[(labelled["arm"] == arm) & (labelled["mode"] == cell.mode)]
    if arm == "sumo":
        return g[g["junction_risk"] == cell.junction_risk]
    if arm == "sumo-matched":
        return g[(g["hazard_shape"] == cell.hazard_shape) & (g["junction_risk"] == "by-valuation")]
    same = np.ones(len(g), dtype=bool)
    for name in FACTORS:
        same &= (g[name] == getattr(cell, name)).to_numpy()
    return g[same]


def _by_seed(runs: pd.DataFrame, columns: tuple[str, ...]) -> dict[int, tuple[float, ...]]:
    """seed -> the columns' values, for the finished runs where every one is a number
    (empty when a column is missing)."""
    if not set(columns) <= set(runs):
        return {}
    done = runs[runs["status"] == "done"]
    values = done[list(columns)].to_numpy(dtype=float)
    ok = ~np.isnan(values).any(axis=1)
    return {int(s): tuple(v) for s, v in zip(done["seed"].to_numpy()[ok], values[ok], strict=True)}


def _columns(endpoint: str) -> tuple[str, ...]:
    return ("collisions", "vehicles_departed") if endpoint == COLLISIONS else (endpoint,)


def evaluate(c: Contrast, arm_runs: pd.DataFrame, ref_runs: pd.DataFrame, memo=None) -> dict:
    """One contrast's row: the estimate, its interval, the unadjusted p, the seeds both
    arms finished (``n``) of the seeds both were planned on (``planned_seeds``). ``memo``:
    (arm, endpoint) -> per-seed values, shared by a cell's contrasts."""
    family, unit = ENDPOINTS[c.endpoint]
    memo = {} if memo is None else memo
    for arm, runs in ((c.arm, arm_runs), (c.reference, ref_runs)):
        if (arm, c.endpoint) not in memo:
            memo[arm, c.endpoint] = _by_seed(runs, _columns(c.endpoint))
    a, b = memo[c.arm, c.endpoint], memo[c.reference, c.endpoint]
    seeds = sorted(a.keys() & b.keys())
    row = {
        **{k: v for k, v in asdict(c.cell).items()},
        "primary_cell": c.cell.primary,
        "scope": c.cell.scope,
        "contrast": c.contrast,
        "arm": c.arm,
        "reference": c.reference,
        "endpoint": c.endpoint,
        "unit": unit,
        "holm_family": family,
        "n": len(seeds),
        "planned_seeds": len(set(arm_runs["seed"]) & set(ref_runs["seed"])),
    }
    nan = math.nan
    if c.endpoint == COLLISIONS:
        row |= _collisions(seeds, a, b, arm_runs, ref_runs)
    else:
        x = {s: a[s][0] for s in seeds}
        y = {s: b[s][0] for s in seeds}
        test = paired_test(x, y)
        e = t_estimate([x[s] - y[s] for s in seeds])
        row |= {
            "estimate": test.mean_difference,
            "ci_low": e.ci_low if seeds else nan,
            "ci_high": e.ci_high if seeds else nan,
            "estimate_kind": "difference",
            "arm_value": float(np.mean(list(x.values()))) if seeds else nan,
            "reference_value": float(np.mean(list(y.values()))) if seeds else nan,
            "p_value": test.p_value,
            "test": WILCOXON,
        }
    return row


def _collisions(seeds, a, b, arm_runs, ref_runs) -> dict:
    nan = math.nan
    counts = [sum(d[s][0] for s in seeds) for d in (a, b)]
    exposure = [sum(d[s][1] for s in seeds) for d in (a, b)]
    out = {"estimate_kind": "rate ratio", "test": RATE_RATIO}
    if min(exposure) <= 0:
        return out | dict.fromkeys(("estimate", "ci_low", "ci_high", "p_value"), nan)
    rr = rate_ratio(round(counts[0]), exposure[0], round(counts[1]), exposure[1])
    out |= {
        "estimate": rr.ratio,
        "ci_low": rr.ci_low,
        "ci_high": rr.ci_high,
        "arm_value": 1000 * counts[0] / exposure[0],
        "reference_value": 1000 * counts[1] / exposure[1],
        "arm_collisions": rr.count_a,
        "reference_collisions": rr.count_b,
        "p_value": rr.p_value,
    }
    for side, runs in (("arm", arm_runs), ("reference", ref_runs)):
        out |= _episode_rate(side, runs, seeds)
    return out


def _episode_rate(side: str, runs: pd.DataFrame, seeds: list[int]) -> dict:
    """Episodes with a collision, pooled over ``seeds``, with the Clopper-Pearson interval."""
    if not {"episodes_with_collision", "episodes"} <= set(runs):
        return {}
    g = runs[(runs["status"] == "done") & runs["seed"].isin(seeds)]
    k, n = float(g["episodes_with_collision"].sum()), float(g["episodes"].sum())
    if not n > 0:
        return {}
    low, high = clopper_pearson(round(k), round(n))
    return {
        f"{side}_episode_collision_rate": k / n,
        f"{side}_episode_ci_low": low,
        f"{side}_episode_ci_high": high,
    }


def contrasts(runs: pd.DataFrame) -> pd.DataFrame:
    """Every pre-registered contrast of a factorial runs table (every status: a failed run
    counts in ``planned_seeds``, never in ``n``), Holm-adjusted across each family at once:
    ``p_adjusted``, ``family_tests`` (tests with a p value) and ``family_planned``."""
    labelled = label_runs(runs)
    groups = {key: g for key, g in labelled.groupby(["arm", "mode"], sort=False)}
    rows = []
    for cell in cells(labelled):
        served = {
            arm: _runs_of(groups.get((arm, cell.mode), labelled.iloc[:0]), arm, cell)
            for arm in ARM_NAMES
        }
        memo: dict = {}
        for c in planned(cell):
            rows.append(evaluate(c, served[c.arm], served[c.reference], memo))
    if not rows:
        return pd.DataFrame()
    table = pd.DataFrame(rows)
    table["p_adjusted"] = math.nan
    for _, g in table.groupby("holm_family", sort=False):
        adjusted = holm_family(g["p_value"].to_dict())
        table.loc[g.index, "p_adjusted"] = pd.Series(adjusted)
        table.loc[g.index, "family_tests"] = int(g["p_value"].notna().sum())
        table.loc[g.index, "family_planned"] = len(g)
    table["significant"] = table["p_adjusted"] < ALPHA
    return table.astype({"family_tests": int, "family_planned": int})
