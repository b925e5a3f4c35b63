"""Names of the ``/diagnostics`` statuses that one node reads from another, and of the nodes
that send them.

They are interfaces like topic names: the executor's protective stop (the sorting controller
holds while it is latched; the metrics count its late plans) and the sim's pacing (the metrics
put it in the report).
"""


EXECUTOR_STOP = 'raapwaste_executor: protective stop'
"""Values: ``protective_stop_latched`` ('True'/'False'), ``protective_stop_reason``, and
``outcome_<name>`` counts (``outcome_late``: plans refused as late)."""

def qualified_name(namespace: str, name: str) -> str:
    """Node ``name``'s name in ``namespace`` with no leading slash (``raapwaste_executor`` at
    the root, ``robot1/raapwaste_executor`` in a line): the ``hardware_id`` of its statuses,
    the name it reports its pace under."""
    namespace = namespace.strip('/')
    return f'{namespace}/{name}' if namespace else name


SIM_PACING = 'raapwaste_sim: pacing'
"""Values: ``raapwaste_sim.pacing.Pacer.summary`` flattened (``to_values``)."""

PLAN_NAME = 'raapwaste/executor/plan'
"""ManipulationPlan: each plan as the executor begins it (its first segment sent); relative, a
robot's own in a line (``/robot1/raapwaste/executor/plan``)."""
PLAN_TOPIC = '/' + PLAN_NAME
"""The plans of a robot alone (the root namespace): what a bag of one robot's trial holds."""

LINE_CLAIMS = 'raapwaste_sorting_controller: claims'
"""A robot of a line's claiming (``hardware_id`` its tree node's qualified name). Values:
``book.<field>`` of ``raapwaste_line.claims.ClaimCounts``, ``plans.<field>`` of
``raapwaste_bt.claiming.ClaimingStats``, ``robot_id``, ``peers``, ``malformed_announcements``."""

SIM_CONTACTS = 'raapwaste_sim: cell contacts'
"""Values: ``raapwaste_sim.contacts.ContactSummary.to_values`` (``count``, ``contact_<i>``)."""
