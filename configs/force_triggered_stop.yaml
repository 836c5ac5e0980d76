# Remark 4: the safety stop is forced by the force alone. The timeline stays in AIM, but the
# human push grows as 5t N and crosses R = 15 N at t = 3 s: the robot stops there, and stays
# stopped (latched) when the push fades back to 1 N after t = 4 s.
name: force_triggered_stop
description: AIM timeline, force ramp crossing R at 3 s forces and latches SSM

robot:
  urdf: ../robots/two_link.urdf
  nominal:
    urdf: ../robots/two_link_nominal.urdf
  interaction_frame: tool

controller:
  R: 15.0

timeline:
  - mode: aim
    start: 0.0
    end: 8.0
    reference: [0.3, 0.2]
    force:
      piecewise:
        - until: 4.0
          signal: {poly: {coefficients: [0.0, [5.0, 0.0, 0.0]]}}   # [5t, 0, 0]
        - signal: {exp: {offset: [1.0, 0.0, 0.0], amplitude: [19.0, 0.0, 0.0], rate: -5.0, t0: 4.0}}

initial: {q: [0.3, 0.2], v: [0.0, 0.0]}
