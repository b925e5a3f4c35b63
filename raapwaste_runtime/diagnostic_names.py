"""Names of the ``/diagnostics`` statuses that one node reads from another.

They are interfaces like topic names: the executor's protective stop (the sorting controller
holds while it is latched; the metrics count its late plans) and the sim's pacing (the metrics
put it in the report).
"""

EXECUTOR_STOP = 'raapwaste_executor: protective stop'
"""Values: ``protective_stop_latched`` ('True'/'False'), ``protective_stop_reason``, and
``outcome_<name>`` counts (``outcome_late``: plans refused as late)."""

SIM_PACING = 'raapwaste_sim: pacing'
"""Values: ``raapwaste_sim.pacing.Pacer.summary`` flattened (``to_values``)."""

PLAN_TOPIC = '/raapwaste/executor/plan'
"""ManipulationPlan: each plan as the executor begins it (its first segment sent)."""

SIM_CONTACTS = 'raapwaste_sim: cell contacts'
"""Values: ``raapwaste_sim.contacts.ContactSummary.to_values`` (``count``, ``contact_<i>``)."""
