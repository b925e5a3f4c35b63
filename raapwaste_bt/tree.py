"""The sorting tree, built by a pure factory: no ROS, only the injected ports.

::

    Sorting controller                     (sequence, re-entered every tick)
    ├── Data to blackboard                 clock, joint state, gripper state
    ├── Hold while stopped                 RUNNING while the protective stop is latched
    ├── Prefetch next plan                 pipelining: the next plan while this one runs
    └── Sort or recover                    (selector with memory)
        ├── Sort one object                (sequence with memory)
        │   ├── Obtain plan                the pipelined plan, or a fresh request
        │   ├── Run and verify             (parallel, succeeds with Execute plan)
        │   │   ├── Execute plan
        │   │   └── Verify grasp           gripper must hold after the tracking segment
        │   └── Verify placed
        ├── Recover                        (sequence with memory)
        │   └── Await stopped, Note failure (skip after max_attempts), Release, Return home
        └── Back off                       sim-time pause when recovery itself failed
"""

from __future__ import annotations

import py_trees
from py_trees.common import Access, ParallelPolicy

from raapwaste_bt.behaviours import (
    NAMESPACE,
    AwaitStopped,
    DataToBlackboard,
    ExecutePlan,
    HoldWhileStopped,
    NoteFailure,
    ObtainPlan,
    PrefetchNextPlan,
    Release,
    ReturnHome,
    VerifyGrasp,
    VerifyPlaced,
    blackboard_defaults,
)
from raapwaste_bt.config import SortingConfig
from raapwaste_bt.ports import Ports
from raapwaste_bt.timing import SimTimeout, SimTimer


def reset_blackboard(namespace: str = NAMESPACE) -> None:
    """Set every key of the tree in ``namespace`` to its starting value."""
    client = py_trees.blackboard.Client(name='Sorting setup', namespace=namespace)
    for key, value in blackboard_defaults().items():
        client.register_key(key=key, access=Access.WRITE)
        client.set(key, value, overwrite=True)


def create_root(ports: Ports, config: SortingConfig | None = None) -> py_trees.behaviour.Behaviour:
    """Build the sorting tree on ``ports`` (and reset its blackboard keys)."""
    config = config or SortingConfig()
    reset_blackboard(ports.blackboard)
    clock = ports.clock
    execute = ExecutePlan(ports, config)
    run = py_trees.composites.Parallel(
        'Run and verify', policy=ParallelPolicy.SuccessOnSelected([execute], synchronise=True),
        children=[execute, VerifyGrasp(ports, config)])
    sort = py_trees.composites.Sequence('Sort one object', memory=True, children=[
        ObtainPlan(ports, config), run, VerifyPlaced(ports, config)])
    recover = py_trees.composites.Sequence('Recover', memory=True, children=[
        SimTimeout('Stop in time', AwaitStopped(ports, config), clock, config.home_timeout_s),
        NoteFailure(ports, config),
        SimTimeout('Release in time', Release(ports, config), clock, config.release_timeout_s),
        SimTimeout('Home in time', ReturnHome(ports, config), clock, config.home_timeout_s),
    ])
    work = py_trees.composites.Selector('Sort or recover', memory=True, children=[
        sort, recover, SimTimer('Back off', clock, config.retry_period_s)])
    return py_trees.composites.Sequence('Sorting controller', memory=False, children=[
        DataToBlackboard(ports, config), HoldWhileStopped(ports, config),
        PrefetchNextPlan(ports, config), work])


def snapshot(root: py_trees.behaviour.Behaviour) -> str:
    """The tree with each behaviour's status, as text (published by the node)."""
    return py_trees.display.unicode_tree(root, show_status=True)
