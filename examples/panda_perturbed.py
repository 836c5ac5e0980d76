"""A 7-DOF Panda (example-robot-data) with a 20 % perturbed nominal model: AIM, PIM, stop.

Shows a scenario written in Python instead of YAML, and the metrics of the run.
"""

from __future__ import annotations

from ftic import build, load_scenario, segment_metrics, summary_table

scenario = load_scenario(
    {
        "name": "panda_perturbed",
        "robot": {
            "urdf": "panda",
            "locked_joints": {"panda_finger_joint1": 0.0, "panda_finger_joint2": 0.0},
            "interaction_frame": "panda_hand_tcp",
            "nominal": {"perturbation": {"random": 0.2, "seed": 7}},
        },
        "controller": {"R": 30.0, "convention": "compliant"},
        "timeline": [
            {
                "mode": "aim",
                "start": 0.0,
                "end": 3.0,
                "reference": [0.0, -0.3, 0.0, -2.0, 0.0, 1.8, 0.8],
                "force": {"sin": {"amplitude": [4.0, 0.0, 2.0], "omega": 1.0}},
            },
            {
                "mode": "pim",
                "start": 3.0,
                "end": 6.0,
                "reference": {
                    "sum": [
                        [0.0, -0.3, 0.0, -2.0, 0.0, 1.8, 0.8],
                        {"sin": {"amplitude": 0.2, "omega": 1.5}},
                    ]
                },
            },
            {"mode": "ssm", "start": 6.0, "end": 8.0},
        ],
        "initial": {"q": [0.0, -0.3, 0.0, -2.0, 0.0, 1.8, 0.8]},
    }
)
result = build(scenario).run()
print(summary_table(segment_metrics(result)))
