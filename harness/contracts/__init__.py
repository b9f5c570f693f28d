"""The contracts a plug-in implements or receives: a world generator and its scene, a
policy and what it observes, a learner and its train split, a metric, the problem and
parameter models. `harness` names the public ones (`harness.__all__`)."""
