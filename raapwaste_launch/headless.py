"""A sorting trial in one process without DDS: the graph's library objects on the sim clock.

What runs is what the nodes of ``config/launch/sorting_trial.yaml`` run, built from the same
merged parameters each node would get (:func:`node_parameters`), without their messages:

- ``raapwaste_sim``: :class:`~raapwaste_sim.world.SimWorld` (camera off), stepped as fast as
  the machine allows; ``/joint_states``, ``/gripper/state`` and the ground-truth detector at
  their configured rates of sim time;
- ``raapwaste_grasp_generator``: :class:`~raapwaste_perception.grasp.GraspGenerator`;
- ``raapwaste_scheduler``: :class:`~raapwaste_scheduler.scheduler.Scheduler` (push, decide);
- ``raapwaste_executor``: :class:`~raapwaste_executor.machine.PlanExecution` driven as the node
  drives it (:class:`~raapwaste_launch.headless_ports.InProcessExecutor`), on the sim's
  controller and gripper;
- ``raapwaste_sorting_controller``: the tree of :func:`raapwaste_bt.tree.create_root` on
  in-process ports (:class:`~raapwaste_launch.headless_ports.HeadlessPorts`), ticked at its rate;
- ``raapwaste_metrics``: :class:`~raapwaste_sim.metrics.MetricsAccumulator`, and the report in
  the shape of the metrics node's ``report.json`` plus ``mode`` and ``run``.

Planning time: in the graph, the sim keeps running while the scheduler thinks. Here the sim waits
for the decision and the answer is due ``planning_time_scale`` x its CPU time later in sim time
(1: as in the paced graph; 0: planning takes no sim time, fully reproducible). CPU time, not
wall time, so that a loaded machine does not slow the cell down.
"""

from __future__ import annotations

import argparse
import contextlib
import dataclasses
import functools
import json
import math
import sys
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import IO, Any

from raapwaste_bt.claiming import LineClaims
from raapwaste_bt.config import SortingConfig, check_claim_keep
from raapwaste_bt.ports import BLACKBOARD_NAMESPACE, GripperStatus, Ports
from raapwaste_bt.tree import create_root
from raapwaste_bt.tree import snapshot as tree_snapshot
from raapwaste_executor.config import ExecutorConfig, robot_limits
from raapwaste_launch import inprocess
from raapwaste_launch.headless_ports import HeadlessPorts, InProcessExecutor
from raapwaste_launch.headless_view import VIEW_PERIOD_S, HeadlessView
from raapwaste_launch.progress import ProgressReport
from raapwaste_launch.trial import (
    TRIAL_DESCRIPTION,
    TrialOptions,
    add_trial_arguments,
    check_failures,
    check_view,
    line_summary,
    summary,
)
from raapwaste_launch.viewer import VIEW_PORT, CellView
from raapwaste_line.claims import ClaimBook
from raapwaste_perception.config import grasp_config
from raapwaste_perception.grasp import GraspGenerator, GraspOutcome
from raapwaste_robots.collision import CollisionWorld
from raapwaste_robots.line import line_material_bins
from raapwaste_robots.loader import load_cell, load_robot
from raapwaste_robots.materials import SORTED_MATERIALS
from raapwaste_robots.model import CellDescription, RobotModel
from raapwaste_robots.plans import Plan
from raapwaste_runtime.quiet import VERBOSE_ENV
from raapwaste_runtime.scoped import environment, stdout_fd_to
from raapwaste_scheduler.clairvoyant import ClairvoyantBound, clairvoyant_bound
from raapwaste_scheduler.config import SchedulerConfig
from raapwaste_scheduler.parameters import parameter_specs
from raapwaste_scheduler.queue import PushOutcome
from raapwaste_scheduler.records import GraspCandidate
from raapwaste_scheduler.scheduler import Scheduler
from raapwaste_sim.contacts import CellContact, ContactSummary
from raapwaste_sim.events import ground_truth_detections
from raapwaste_sim.metrics import (
    MetricsAccumulator,
    MetricsReport,
    bound_entry,
    report_document,
)
from raapwaste_sim.rates import RateSchedule
from raapwaste_sim.settings import SimSettings, build_line_world, station_offsets
from raapwaste_sim.timeline import TimelineRecorder
from raapwaste_sim.world import SimWorld

MODE = 'headless (one process, no DDS)'
SAMPLE_PERIOD_S = 1.0
"""Sim seconds between the timeline's samples of ST and SR (the metrics node's publish period)."""
SIM_NODE = 'raapwaste_sim'
TRIAL_KEYS = ('robot', 'gripper', 'rule', 'placement_rate_per_min', 'seed', 'duration_s',
              'detector', 'cell', 'motion_profile')
"""The metrics node's ``trial`` entries, in its order."""


class HeadlessError(ValueError):
    """A trial the headless mode cannot run (the message names the option)."""


def node_parameters(options: TrialOptions,
                    description: Path = TRIAL_DESCRIPTION) -> dict[str, dict[str, Any]]:
    """Each node's merged parameters, as the launcher writes them for the graph's trial."""
    from raapwaste_launch.description import load_description

    overrides = options.description_overrides()
    overrides['real_time_factor'] = 0.0
    overrides['camera_enabled'] = False
    graph = load_description(description, overrides)
    return {node.name: node.merged_parameters() for node in graph.nodes}


def report_dict(report: MetricsReport, trial: Mapping[str, Any],
                run: Mapping[str, Any],
                timeline: Mapping[str, Any] | None = None,
                contacts: Sequence[CellContact] = (),
                bound: Mapping[str, Any] | None = None) -> dict[str, Any]:
    """The metrics node's ``report.json`` content, plus ``mode``, ``run`` (how it ran) and
    ``robot_cell_contacts`` (every contact of the robot with the cell, by the sim's ground
    truth): a trial with any is not ``valid``, whatever its figures."""
    document = report_document(report, trial, real_time_factor=run.get('real_time_factor'),
                               timeline=timeline, bound=bound,
                               contacts=ContactSummary.of(contacts))
    return {**document, 'mode': MODE, 'run': dict(run)}


def stream_bound(scheduler: Scheduler, stream: Sequence[GraspCandidate], duration_s: float,
                 sorting: SortingConfig) -> ClairvoyantBound:
    """The clairvoyant bound of a trial's stream, for its scheduler and tree: between two plans
    the tree pauses at least ``handover_margin_s`` (pipelined) or ``plan_lead_s`` (fresh)."""
    return clairvoyant_bound(scheduler, stream, duration_s,
                             pause_s=min(sorting.handover_margin_s, sorting.plan_lead_s))


@dataclass
class _Stack:
    """One robot's nodes in the trial: a line has one per robot, upstream first."""

    index: int
    name: str
    """``robot<k>``, k = 1 upstream: the robot's namespace in a line's graph."""
    model_name: str
    offset_m: float
    """Where the robot stands along the belt from where its cell file puts it
    (:mod:`raapwaste_robots.line`): its grasps are moved into its station frame by this."""
    generator: GraspGenerator
    scheduler: Scheduler
    executor: InProcessExecutor
    ports: HeadlessPorts
    sorting: SortingConfig
    robot: RobotModel
    cell: CellDescription
    """The cell the robot's scheduler plans for (its own file's, in its station frame)."""
    claims: LineClaims | None = None
    """The robot's claiming (a line of more than one robot), between its tree and its ports."""
    announce_now: bool = False
    dead: bool = False
    """Its stack has died (a failure injected): it does nothing any more, says nothing."""
    stream: list[GraspCandidate] = field(default_factory=list)
    """Each piece's grasp as the scheduler got it first: the robot's stream."""

    def tree_ports(self) -> Ports:
        ports = self.ports
        planner = ports if self.claims is None else self.claims
        executor = ports if self.claims is None else self.claims
        return Ports(ports, planner, executor, ports, ports, ports,
                     blackboard=f'/{self.name}{BLACKBOARD_NAMESPACE}' if self.claims
                     else BLACKBOARD_NAMESPACE)


@dataclass
class _Cell:
    """Everything one trial is made of."""

    world: SimWorld
    settings: SimSettings
    stacks: list[_Stack]
    metrics: MetricsAccumulator
    timeline: TimelineRecorder
    on_grasp: Callable[[GraspCandidate], None] | None = None

    @property
    def first(self) -> _Stack:
        return self.stacks[0]

    @property
    def line(self) -> bool:
        return len(self.stacks) > 1


def _build(options: TrialOptions, planning_time_scale: float) -> _Cell:
    if options.detector != 'ground_truth':
        raise HeadlessError(f'--detector {options.detector!r}: headless mode runs the '
                            "ground-truth detector only (no camera); use --mode graph")
    options.check(graph=False)
    robots = options.robots
    params = [node_parameters(dataclasses.replace(options, robot=r)) for r in robots]
    sim_settings = [SimSettings.from_values(p[SIM_NODE]) for p in params]
    settings = sim_settings[0]
    offsets = station_offsets(sim_settings)
    world = build_line_world(sim_settings, offsets)
    names = [f'robot{k + 1}' for k in range(len(robots))] if len(robots) > 1 else list(robots)
    timeline = TimelineRecorder(names)
    generators: dict[str, GraspGenerator] = {}
    stacks = [_stack(k, names[k], robots[k], offsets[k], params[k], options, world,
                     planning_time_scale, timeline, generators)
              for k in range(len(robots))]
    if len(stacks) > 1:
        speed_mps = settings.sim.belt.speed_mps
        for stack in stacks:
            try:
                check_claim_keep(stack.sorting, offsets[-1] - stack.offset_m, speed_mps)
            except ValueError as err:
                raise HeadlessError(f'{stack.name}: {err}') from err
            _claiming(stack, world, stacks)
    right = line_material_bins([stack.cell for stack in stacks])
    bins = {m: right[m.value] for m in SORTED_MATERIALS}
    return _Cell(world, settings, stacks, MetricsAccumulator(bins), timeline)


def _stack(index: int, name: str, model_name: str, offset_m: float,
           params: Mapping[str, Mapping[str, Any]], options: TrialOptions, world: SimWorld,
           planning_time_scale: float, timeline: TimelineRecorder,
           generators: dict[str, GraspGenerator]) -> _Stack:
    """Robot ``index``'s nodes, from the parameters its own single-robot trial would have;
    robots whose grasp generators have the same parameters share one (``generators``, by
    their parameters)."""
    grasp_params = dict(params['raapwaste_grasp_generator'])
    key = repr(sorted(grasp_params.items()))
    if key not in generators:
        generators[key] = GraspGenerator(grasp_config(grasp_params))
    generator = generators[key]
    sched_params = params['raapwaste_scheduler']
    spec_names = {spec.name for spec in parameter_specs()}
    library = {k: v for k, v in sched_params.items() if k in spec_names}
    library['rule'] = str(library.get('rule', options.rule)).lower()
    robot, cell = _robot_and_cell(sched_params)
    scheduler = Scheduler(robot, CollisionWorld(cell, robot),
                          SchedulerConfig.from_parameters(library),
                          collision_factory=lambda: CollisionWorld(cell, robot), cell=cell)
    executor_params = params['raapwaste_executor']
    view = world.station_view(index)
    executor = InProcessExecutor(view, ExecutorConfig.from_values(executor_params),
                                 robot_limits(executor_params))
    sorting = SortingConfig.from_values(params['raapwaste_sorting_controller'])
    ports = HeadlessPorts(view, scheduler, executor, robot, sorting.home_lead_s,
                          planning_time_scale)
    executor.on_plan = lambda plan: timeline.add_plan(name, plan)
    return _Stack(index, name, model_name, offset_m, generator, scheduler, executor, ports,
                  sorting, robot, cell)


def _claiming(stack: _Stack, world: SimWorld, line: Sequence[_Stack]) -> None:
    """Give ``stack`` its claim book and claiming ports (a robot of a line). In one process
    an announcement reaches the others at once, so a change is announced, and acknowledged,
    before the call that made it returns."""
    def changed() -> None:
        stack.announce_now = True
        while any(s.announce_now and not s.dead for s in line):
            _exchange_claims(line, due=False)

    sorting = stack.sorting
    # It starts with the line: no peer to listen for first.
    book = ClaimBook(stack.index + 1, sorting.claim_lapse_s,
                     started_s=world.t_s - sorting.claim_lapse_s,
                     stale_after_s=sorting.claim_keep_s)
    stack.claims = LineClaims(book, stack.ports, stack.ports, stack.ports, changed,
                              commit_lead_s=sorting.claim_commit_lead_s)


def _exchange_claims(stacks: Sequence[_Stack], due: bool) -> None:
    """Deliver the announcements of the robots that announce now (all when ``due``, else those
    whose book changed) to every other robot, at once: one process, no transport to lose them.
    An announcement that asks for an acknowledgement makes its listeners announce next."""
    speakers = [s for s in stacks
                if s.claims is not None and not s.dead and (due or s.announce_now)]
    for speaker in speakers:
        speaker.announce_now = False
        assert speaker.claims is not None
        announcement = speaker.claims.announcement()
        for listener in stacks:
            if listener is not speaker and listener.claims is not None and not listener.dead:
                listener.announce_now |= listener.claims.hear(announcement)


def _robot_and_cell(sched_params: Mapping[str, Any]) -> tuple[RobotModel, CellDescription]:
    """The robot and the cell the trial's scheduler plans for."""
    robot = load_robot(str(sched_params['robot']), str(sched_params['gripper']),
                       cell=str(sched_params['cell']),
                       motion_profile=str(sched_params['motion_profile']))
    return robot, load_cell(name=str(sched_params['cell']))


def trial_view(options: TrialOptions, port: int = VIEW_PORT) -> CellView:
    """The live view of the trial ``options`` describe: its robot, its cell, its scheduler's
    projections (the caller closes it)."""
    try:
        check_view(options)
    except ValueError as err:
        raise HeadlessError(str(err)) from err
    sched_params = node_parameters(options)['raapwaste_scheduler']
    robot, cell = _robot_and_cell(sched_params)
    return CellView(robot, cell, port, projections=(int(sched_params['projection_count']),
                                                    float(sched_params['projection_step_s'])))


def _live_view(cell: _Cell, view: CellView, out: IO[str] | None) -> HeadlessView:
    """The Foxglove view of the trial, fed by the trial's own objects."""
    live = HeadlessView(view, cell.world, cell.settings.sim.belt.speed_mps)
    previous = cell.first.executor.on_plan

    def on_plan(plan: Plan) -> None:
        if previous is not None:
            previous(plan)
        live.on_plan(plan)
    cell.first.executor.on_plan = on_plan
    cell.on_grasp = live.on_grasp
    if out is not None:
        print(f'Foxglove live view on ws://127.0.0.1:{view.port} (layout: '
              'config/foxglove/raapwaste.json)', file=out, flush=True)
    return live


def _detect(cell: _Cell, reported: set[int], counts: dict[str, int]) -> None:
    """The sim's ground-truth detector → each robot's grasp generator → its scheduler's queue
    (the grasp moved into the robot's station frame)."""
    world = cell.world
    new = [d for d in ground_truth_detections(world.t_s, world.object_snapshots(),
                                              world.camera.belt_x_range_m())
           if d.object_id not in reported]
    for detection in new:
        reported.add(detection.object_id)
        cell.metrics.add_detection(detection.object_id, True)
        outcomes: dict[int, GraspOutcome] = {}  # by generator: robots may share one
        for stack in cell.stacks:
            outcome = outcomes.get(id(stack.generator))
            if outcome is None:
                outcome = outcomes[id(stack.generator)] = stack.generator.generate(
                    detection.contour_m, object_id=detection.object_id,
                    material=detection.material, stamp_s=detection.stamp_s,
                    height_m=detection.top_z_m)
            if outcome.candidate is None:
                counts['grasps_refused'] += 1
                continue
            grasp = inprocess.scheduler_grasp(outcome.candidate).in_station_frame(stack.offset_m)
            if grasp.gripper_kind is not stack.ports.kind:
                counts['grasps_rejected'] += 1
                continue
            if cell.on_grasp is not None and stack.index == 0:
                cell.on_grasp(grasp)
            result = stack.scheduler.push(grasp)
            if result.outcome is PushOutcome.ADDED:
                stack.stream.append(grasp)
            counts['grasps_rejected' if result.outcome is PushOutcome.REJECTED
                   else 'grasps_queued'] += 1


def trial_stream(options: TrialOptions) -> list[GraspCandidate]:
    """The stream of a trial: each piece's grasp as the scheduler gets it, from the trial's
    world stepped for ``options.duration_s`` with the robot idle at home, and the ground-truth
    detector. The camera and the spawning lie upstream of every robot's reach, so the robot
    does not change the stream (to round-off: ``tests/raapwaste_launch/test_trial_bound.py``
    checks it against a trial's)."""
    return _idle_stream(options)[1]


def seed_bound(options: TrialOptions) -> ClairvoyantBound:
    """The clairvoyant bound of a trial's seed: of :func:`trial_stream`, for the trial's
    scheduler and tree (what a graph trial's report carries; a headless trial's own stream is
    the same). Computed once per process for the trials that differ only in their rule, their
    pace or their report folder (a sweep's): none of these changes it."""
    return _seed_bound(dataclasses.replace(options, rule=TrialOptions.rule, report_dir='',
                                           real_time_factor=TrialOptions.real_time_factor))


@functools.lru_cache(maxsize=16)
def _seed_bound(options: TrialOptions) -> ClairvoyantBound:
    cell, stream = _idle_stream(options)
    return stream_bound(cell.first.scheduler, stream, options.duration_s, cell.first.sorting)


def add_seed_bound(report_path: Path, options: TrialOptions) -> dict[str, Any]:
    """A graph trial's ``report.json`` with the clairvoyant bound of its seed added
    (:func:`seed_bound`: the metrics node sees no grasps), written back; the report. The bound
    is one robot's: a line's report keeps ``bound`` null, as headless's does."""
    report: dict[str, Any] = json.loads(report_path.read_text())
    if len(options.robots) > 1:
        report['bound'] = None
        return report
    bound = {**seed_bound(options).summary(), 'stream': 'ground_truth'}
    report['bound'] = bound_entry(report['metrics']['sorting_throughput_per_min'], bound)
    report_path.write_text(json.dumps(report, indent=2, sort_keys=True))
    return report


def _idle_stream(options: TrialOptions) -> tuple[_Cell, list[GraspCandidate]]:
    cell = _build(dataclasses.replace(options, detector='ground_truth'), 0.0)
    world, s = cell.world, cell.settings
    counts = {'grasps_queued': 0, 'grasps_rejected': 0, 'grasps_refused': 0}
    reported: set[int] = set()
    rates = RateSchedule({'truth': s.ground_truth_rate_hz})
    world.setup()
    try:
        while world.t_s < options.duration_s - 1e-9:
            cell.metrics.add_events(world.step())
            if rates.is_due('truth', world.t_s):
                _detect(cell, reported, counts)
    finally:
        world.close()
        for stack in cell.stacks:
            stack.scheduler.close()
    return cell, cell.first.stream


def run_headless_trial(options: TrialOptions, planning_time_scale: float = 1.0,
                       out: IO[str] | None = None,
                       view: CellView | None = None,
                       failures: Mapping[str, float] | None = None) -> dict[str, Any]:
    """Run one trial headless; the report (see :func:`report_dict`).

    Args:
        options: The trial (as ``raapwaste run`` takes it; ``real_time_factor`` is ignored:
            as fast as possible). With ``report_dir`` set, ``report.json`` is written there.
        planning_time_scale: Sim seconds per CPU second of each scheduler decision.
        out: Where the progress lines go (None: nowhere).
        view: The live view in Foxglove to feed (None: none); the caller closes it.
        failures: In a line, robots whose stack dies (``robot1``) at a sim time (s): from
            then on its tree, executor and claims are silent, its arm finishes the segment
            it had and holds still, and the others go on.

    Raises:
        HeadlessError: The detector is not ``ground_truth``.
        ValueError: A bad option or parameter (the message names it).
    """
    if not planning_time_scale >= 0.0:
        raise HeadlessError(f'planning_time_scale must be >= 0, got {planning_time_scale}')
    wall0 = time.perf_counter()
    cell = _build(options, planning_time_scale)
    fail_at = _failure_times(cell, failures or {})
    if out is not None:
        print(f'RaapWaste trial, {MODE}: {options.robot} + {options.gripper}, rule '
              f'{options.rule}, PR {options.placement_rate_per_min:g}/min, '
              f'{options.duration_s:g} s sim time, seed {options.seed}', file=out, flush=True)
    world, s, stacks = cell.world, cell.settings, cell.stacks
    counts = {'grasps_queued': 0, 'grasps_rejected': 0, 'grasps_refused': 0}
    reported: set[int] = set()
    # the sim node's rates (the same schedule) and the executor's and the tree's timers: each
    # robot's at its own rates
    first = cell.first
    rates = RateSchedule({'joints': s.joint_states_rate_hz, 'gripper': s.gripper_state_rate_hz,
                          'truth': s.ground_truth_rate_hz,
                          'claims': 1.0 / first.sorting.claim_announce_period_s})
    robot_rates = [RateSchedule({'monitor': st.executor.config.monitor_rate_hz,
                                 'tree': st.sorting.tick_rate_hz}) for st in stacks]
    roots = [create_root(st.tree_ports(), st.sorting) for st in stacks]
    root = roots[0]
    progress = None if out is None else ProgressReport(options.duration_s, 'trial', 's sim',
                                                       out)
    next_sample_s = SAMPLE_PERIOD_S
    live = None if view is None else _live_view(cell, view, out)
    next_view_s = 0.0
    world.setup()
    try:
        world_wall0 = time.perf_counter()
        while world.t_s < options.duration_s - 1e-9:
            if live is not None and world.t_s >= next_view_s:
                next_view_s += VIEW_PERIOD_S
                live.update()
            if world.t_s >= next_sample_s:  # as the metrics node's timer: ST, SR so far
                next_sample_s += SAMPLE_PERIOD_S
                now = cell.metrics.report(world.t_s)
                cell.timeline.add_sample(world.t_s, now.st_per_min, now.sr_percent)
                if live is not None:
                    live.metrics(world.t_s, now)
                    live.tree(world.t_s, lambda: tree_snapshot(root))
                if progress is not None:
                    progress.update_to(world.t_s, f'ST {now.st_per_min:.1f}/min, SR '
                                                  f'{now.sr_percent:.0f} %')
            events = world.step()
            cell.metrics.add_events(events)
            cell.timeline.add_events(events)
            t = world.t_s
            joints, gripper = rates.is_due('joints', t), rates.is_due('gripper', t)
            for stack in stacks:
                stack.dead = t >= fail_at[stack.index]
            alive = [st for st in stacks if not st.dead]
            for stack in alive:
                stack.executor.poll_controller()
                robot, ports = stack.ports.world, stack.ports
                if joints:
                    state = robot.joint_state()
                    ports.latest_state = state
                    stack.executor.on_joint_state(state)
                if gripper:
                    held = robot.gripper.held_object_id
                    ports.latest_gripper = GripperStatus(held >= 0, max(held, 0), t)
                    stack.executor.on_gripper_state(held >= 0, t)
            if rates.is_due('truth', t):
                _detect(cell, reported, counts)
            if cell.line:
                _exchange_claims(stacks, rates.is_due('claims', t))
            for stack, robot_root, robot_rate in zip(stacks, roots, robot_rates):
                if stack.dead:
                    continue
                if robot_rate.is_due('monitor', t):
                    stack.executor.on_tick()
                if robot_rate.is_due('tree', t):
                    robot_root.tick_once()
        loop_wall_s = time.perf_counter() - world_wall0
        contacts = world.cell_contacts
    finally:
        if progress is not None:
            progress.update_to(world.t_s)
            progress.close()
        world.close()
        for stack in stacks:
            stack.scheduler.close()
    report = cell.metrics.report(options.duration_s)
    cell.timeline.add_sample(options.duration_s, report.st_per_min, report.sr_percent)
    timeline = cell.timeline.document(options.duration_s, s.sim.belt.speed_mps,
                                      {st.name: st.robot for st in stacks},
                                      {st.name: st.offset_m for st in stacks})
    # The bound is one robot's (a line's is not built): a line's report carries none.
    bound = None if cell.line else stream_bound(first.scheduler, first.stream,
                                                options.duration_s, first.sorting)
    wall_s = time.perf_counter() - wall0
    run = {'wall_s': wall_s, 'real_time_factor': options.duration_s / max(loop_wall_s, 1e-9),
           'planning_time_scale': planning_time_scale, **_stack_run(first),
           'sim_riding': world.riding_counts, **counts}
    trial = {**asdict(options), 'cell': cell.settings.cell}
    trial = {k: trial[k] for k in TRIAL_KEYS}
    result = report_dict(report, trial, run, timeline, contacts,
                         None if bound is None else bound.summary())
    if cell.line:
        result['line'] = _line_entry(cell, options.duration_s)
        result['line']['failures'] = [{'robot': st.name, 't_s': fail_at[st.index]}
                                      for st in stacks if fail_at[st.index] < math.inf]
    if options.report_dir:
        path = Path(options.report_dir) / 'report.json'
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(json.dumps(result, indent=2, sort_keys=True))
        from raapwaste_launch.report_plots import draw_report
        draw_report(result, path.parent)
    if out is not None:
        print(f'result ({MODE}): {summary(result)}   [{wall_s:.1f} s wall, real-time factor '
              f"{run['real_time_factor']:.1f}]" + (f'\nreport: {options.report_dir}/report.json'
                                                   f'\npictures: {options.report_dir}/'
                                                   'timeline.png, metrics.png'
                                                   if options.report_dir else ''),
              file=out, flush=True)
        if cell.line:
            print(line_summary(result['line']), file=out, flush=True)
    return result


def _failure_times(cell: _Cell, failures: Mapping[str, float]) -> dict[int, float]:
    """Each robot's time of death (inf: none), from ``{robot<k>: t_s}``.

    Raises:
        HeadlessError: A failure names no robot of the line, or its time is not a number ≥ 0.
    """
    try:
        checked = check_failures(tuple(st.model_name for st in cell.stacks), failures)
    except ValueError as err:
        raise HeadlessError(str(err)) from err
    return {st.index: checked.get(st.name, math.inf) for st in cell.stacks}


def _stack_run(stack: _Stack) -> dict[str, Any]:
    """How one robot's nodes ran: its planner port, executor and tree."""
    import py_trees  # the tree's statistics live on its blackboard

    ports, namespace = stack.ports, stack.tree_ports().blackboard
    return {'plan_requests': ports.stats.requests, 'plans': ports.stats.plans,
            'claims_released': ports.stats.claims_released,
            'decision_wall_s': ports.stats.decision_wall_s,
            'executor_outcomes': dict(stack.executor.outcomes),
            'tree': dict(py_trees.blackboard.Blackboard.get(f'{namespace}/stats'))}


def _line_entry(cell: _Cell, duration_s: float) -> dict[str, Any]:
    """A line's report section (:meth:`MetricsAccumulator.line_entry`): each robot's figures,
    its claiming, its nodes' run."""
    robots = {}
    for stack in cell.stacks:
        claims = stack.claims
        assert claims is not None
        robots[stack.name] = {
            'robot': stack.model_name, 'offset_m': stack.offset_m,
            'claims': asdict(claims.book.counts), 'claiming': asdict(claims.stats),
            'run': _stack_run(stack)}
    return cell.metrics.line_entry(robots, duration_s)


def main(argv: Sequence[str] | None = None) -> int:
    """``python -m raapwaste_launch.headless [raapwaste run options]``: one headless trial."""
    parser = argparse.ArgumentParser(prog='raapwaste-headless', description=__doc__.split(
        '\n')[0])
    add_trial_arguments(parser)
    parser.add_argument('--planning-time-scale', type=float, default=1.0,
                        help='sim s per CPU s of planning (0 = planning takes no sim time), '
                             'in [0, 100]')
    parser.add_argument('--json', action='store_true', help='print the report as JSON')
    args = parser.parse_args(argv)
    options = TrialOptions(
        robot=args.robot, gripper=args.gripper, rule=args.rule,
        placement_rate_per_min=args.placement_rate, duration_s=args.duration_s, seed=args.seed,
        real_time_factor=0.0, detector=args.detector, report_dir=args.report_dir,
        cell=args.cell, motion_profile=args.motion_profile)
    if not 0.0 <= args.planning_time_scale <= 100.0:  # also refuses nan
        print(f'error: --planning-time-scale must be in [0, 100], got '
              f'{args.planning_time_scale}', file=sys.stderr)
        return 2
    try:
        # pybullet prints its build time and URDF warnings on fd 1: with --json, stdout holds
        # the one JSON object only
        view = trial_view(options) if args.view else None
        with stdout_fd_to(2) if args.json else contextlib.nullcontext(), \
                environment(**{VERBOSE_ENV: '1'}) if args.verbose else contextlib.nullcontext():
            try:
                result = run_headless_trial(options, args.planning_time_scale,
                                            out=sys.stderr if args.json else sys.stdout,
                                            view=view, failures=dict(args.fail_robot))
            finally:
                if view is not None:
                    view.close()
    except ValueError as err:
        print(f'error: {err}', file=sys.stderr)
        return 2
    if args.json:
        print(json.dumps(result, sort_keys=True))
    contacts = result['robot_cell_contacts']
    if contacts['count']:
        print(f"trial FAILED: the robot touched the cell {contacts['count']} times (first: "
              f"{contacts['first'][0]})", file=sys.stderr)
        from raapwaste_launch.launcher import LaunchExit

        return int(LaunchExit.CELL_CONTACT)
    return 0


if __name__ == '__main__':
    sys.exit(main())
