"""The paper tables to reproduce: which methods, which columns, which suite fills each cell.

Method keys are registered method names (`benchmark.agent.methods`); a key that is not registered
renders as "method not yet implemented". A column names a suite and a task (None = the mean over
the suite's tasks, computed per seed); a suite that is not registered renders as "suite not yet
implemented", or with its reason in `UNAVAILABLE`. Task columns of a registered suite come from its
domain's record, so they follow the domain.
"""

from __future__ import annotations

from dataclasses import dataclass

from benchmark import envs

#: Suites a paper table names that this code cannot run for a reason other than "not yet".
UNAVAILABLE = {"pickplace": "dataset not public"}

#: Why a column of a suite that is not registered (and not in `UNAVAILABLE`) is empty.
NOT_YET = "suite not yet implemented"


@dataclass(frozen=True)
class Column:
    """One task column (or aggregate column) of a table.

    Attributes:
        key: Key in ``paper_values.toml``.
        label: Header text.
        suite: Suite whose results fill it.
        task: Task within the suite; None = mean over the suite's tasks (per seed).
    """

    key: str
    label: str
    suite: str
    task: str | None


@dataclass(frozen=True)
class TableSpec:
    """A paper table.

    Attributes:
        id: File stem and ``paper_values.toml`` section.
        title: Heading.
        paper: Which paper and table.
        unit: How the paper prints its values: ``"fraction"`` (0-1) or ``"percent"``; every
            table shows percent (`benchmark.tables.render`).
        methods: (registry key, display label) pairs.
        columns: The task/aggregate columns.
        methods_as_rows: True: a row per method (the example-based layout); False: a row per
            column entry and a column per method (the data-sharing layout).
    """

    id: str
    title: str
    paper: str
    unit: str
    methods: tuple[tuple[str, str], ...]
    columns: tuple[Column, ...]
    methods_as_rows: bool


def _dd(with_antmaze: bool) -> tuple[Column, ...]:
    cols = [Column(t, t.replace("-", " "), "doordrawer", t) for t in envs.get("doordrawer").tasks]
    cols.append(Column("average", "average", "doordrawer", None))
    if with_antmaze:
        cols += [Column("antmaze-medium", "AntMaze medium (3 tasks)", "antmaze-medium", None),
                 Column("antmaze-large", "AntMaze large (7 tasks)", "antmaze-large", None)]
    return tuple(cols)


PICKPLACE_TASKS = ("lift-banana", "lift-bottle", "lift-sausage", "lift-milk", "lift-food",
                   "lift-can", "lift-carrot", "place-bowl", "place-plate", "place-divider-plate")

TABLES: tuple[TableSpec, ...] = (
    TableSpec(
        id="eb_table1", title="Multimodal Meta-World success rates",
        paper="Example-based offline RL without rewards, Table 1", unit="fraction",
        # "rce-examples": the example-based setting's RCE (separate success examples, no labels),
        # not the data-sharing paper's multi-task adaptation registered as "rce".
        methods=(("ceborl", "CEBORL"), ("rce-examples", "RCE"), ("oril", "ORIL"), ("bc", "BC"),
                 ("d-cql", "d-CQL")),
        columns=tuple(Column(t, t, "multimodal", t) for t in envs.get("multimodal").tasks)
        + (Column("all", "all", "multimodal", None),),
        methods_as_rows=True,
    ),
    TableSpec(
        id="ds_table1", title="Meta-World door/drawer and AntMaze, state observations",
        paper="Data sharing without rewards, Table 1", unit="percent",
        methods=(("cuds", "CUDS"), ("uds", "UDS"), ("vice", "VICE"), ("rce", "RCE"),
                 ("no-sharing", "No Sharing"), ("reward-predictor", "Reward Predictor")),
        columns=_dd(True), methods_as_rows=False,
    ),
    TableSpec(
        id="ds_table2", title="Vision pick-place",
        paper="Data sharing without rewards, Table 2", unit="percent",
        methods=(("cuds", "CUDS"), ("uds", "UDS"), ("no-sharing", "No Sharing"),
                 ("cds", "CDS (oracle)"), ("sharing-all", "Sharing All (oracle)")),
        columns=tuple(Column(t, t, "pickplace", t) for t in PICKPLACE_TASKS)
        + (Column("average", "average", "pickplace", None),),
        methods_as_rows=False,
    ),
    TableSpec(
        id="ds_table3", title="Oracle data sharing comparison",
        paper="Data sharing without rewards, Table 3", unit="percent",
        methods=(("cuds", "CUDS"), ("uds", "UDS"), ("cds", "CDS (oracle)"),
                 ("sharing-all", "Sharing All (oracle)")),
        columns=_dd(True), methods_as_rows=False,
    ),
    TableSpec(
        id="ds_table4", title="Representation learning (ACL) comparison",
        paper="Data sharing without rewards, Table 4", unit="percent",
        methods=(("cuds", "CUDS"), ("uds", "UDS"), ("acl", "ACL")),
        columns=_dd(False), methods_as_rows=False,
    ),
)
