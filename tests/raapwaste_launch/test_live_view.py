"""The live view: a Foxglove WebSocket client connects to a short headless trial's view,
subscribes to every advertised channel and decodes what it is sent."""

from __future__ import annotations

import base64
import json
import struct
import threading
import time
from collections import defaultdict
from typing import Any

import numpy as np
from google.protobuf import descriptor_pb2, descriptor_pool, message_factory
from websockets.sync.client import connect

from raapwaste_launch.headless import run_headless_trial, trial_view
from raapwaste_launch.trial import TrialOptions
from raapwaste_launch.viewer import TOPICS, CellView, prism_vertices
from raapwaste_robots import load_cell
from raapwaste_robots.loader import load_robot

MESSAGE_DATA = 0x01  # the Foxglove WebSocket protocol's binary opcode of a message


def _decoder(channel: dict[str, Any]) -> Any:
    """A function from a message's bytes to a value, by the channel's encoding and schema."""
    if channel['encoding'] == 'json':
        return lambda data: json.loads(data)
    assert channel['encoding'] == 'protobuf'
    files = descriptor_pb2.FileDescriptorSet.FromString(base64.b64decode(channel['schema']))
    pool = descriptor_pool.DescriptorPool()
    for proto in files.file:
        pool.Add(proto)
    cls = message_factory.GetMessageClass(pool.FindMessageTypeByName(channel['schemaName']))
    return cls.FromString


def test_a_client_decodes_every_channel_of_a_short_trial() -> None:
    view = CellView(load_robot('delta'), load_cell(), port=0)
    received: dict[str, list[Any]] = defaultdict(list)
    try:
        with connect(f'ws://127.0.0.1:{view.port}',
                     subprotocols=['foxglove.sdk.v1', 'foxglove.websocket.v1']) as ws:
            channels: dict[int, dict[str, Any]] = {}
            deadline = time.monotonic() + 30
            while len(channels) < len(TOPICS) and time.monotonic() < deadline:
                text = ws.recv(timeout=30)
                if isinstance(text, str) and json.loads(text)['op'] == 'advertise':
                    for channel in json.loads(text)['channels']:
                        channels[channel['id']] = channel
            assert {c['topic'] for c in channels.values()} == set(TOPICS)
            subscriptions = dict(enumerate(channels.values()))
            ws.send(json.dumps({'op': 'subscribe', 'subscriptions': [
                {'id': sid, 'channelId': c['id']} for sid, c in subscriptions.items()]}))
            decoders = {sid: _decoder(c) for sid, c in subscriptions.items()}
            trial = threading.Thread(target=run_headless_trial, args=(TrialOptions(
                robot='delta', placement_rate_per_min=30.0, duration_s=12.0, seed=2), 0.0),
                kwargs={'view': view})
            trial.start()
            while trial.is_alive() or time.monotonic() < deadline:
                try:
                    frame = ws.recv(timeout=1)
                except TimeoutError:
                    if not trial.is_alive():
                        break
                    continue
                if isinstance(frame, bytes) and frame[0] == MESSAGE_DATA:
                    sid, _stamp_ns = struct.unpack_from('<IQ', frame, 1)
                    received[subscriptions[sid]['topic']].append(decoders[sid](frame[13:]))
                deadline = time.monotonic() + 2
            trial.join()
    finally:
        view.close()
    # the camera is off headless: its channel is advertised, and nothing is sent on it
    assert '/camera/image' not in received
    for topic in TOPICS[:5]:
        assert received[topic], topic
        entity = received[topic][-1].entities[0]
        assert entity.frame_id == 'conveyor'
    cell = received['/raapwaste/view/cell'][0]
    assert {e.id for e in cell.entities} == {'belt', 'bins'} and cell.entities[1].cubes
    robot = received['/raapwaste/view/robot'][-1].entities[0]
    assert robot.id == 'robot' and len(robot.cylinders) + len(robot.cubes) >= 3
    assert any(u.entities[0].triangles for u in received['/raapwaste/view/pieces'])
    assert any(u.entities[0].arrows for u in received['/raapwaste/view/grasps'])
    paths = [u.entities[0].lines[0].points for u in received['/raapwaste/view/plan']]
    assert max(len(p) for p in paths) > 10  # a pick's TCP path (the first plan goes home)
    metrics = received['/raapwaste/view/metrics']
    assert metrics[-1]['t_s'] > 10.0 and 'st_per_min' in metrics[-1]
    tree = received['/raapwaste/view/tree'][-1]
    assert 'tree' in tree and tree['tree']


def test_a_held_piece_is_drawn_between_its_base_and_its_top() -> None:
    outline = [(0.0, 0.0), (0.1, 0.0), (0.1, 0.05)]
    vertices = prism_vertices(outline, top_z=0.5, base_z=0.42)
    assert len(vertices) == 3 * (2 * len(outline) + len(outline) - 2)
    assert {z for _, _, z in vertices} == {0.42, 0.5}


def test_the_view_draws_the_cell_the_trial_runs_in() -> None:
    own = trial_view(TrialOptions(robot='ur5e'), port=0)
    shared = trial_view(TrialOptions(robot='ur5e', cell='shared'), port=0)
    try:
        for view, name in ((own, 'ur5e'), (shared, 'shared')):
            expected = load_cell(name=name).bins
            assert view.cell.bins.keys() == expected.keys()
            assert all(np.array_equal(view.cell.bins[b], expected[b]) for b in expected)
        assert not all(np.array_equal(own.cell.bins[b], shared.cell.bins[b])
                       for b in own.cell.bins)
    finally:
        own.close()
        shared.close()
