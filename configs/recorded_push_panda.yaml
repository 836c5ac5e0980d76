# The recorded push of configs/recorded_push.yaml on a 7-DOF Panda (example-robot-data, fingers
# locked, 20 % perturbed nominal model): the same sensor log (configs/data/push.csv, synthetic,
# see configs/data/make_push.py) and the same intention supervisor, at the hand's TCP.
name: recorded_push_panda
description: Panda, recorded push, intention supervisor (AIM <-> PIM on the force), latched stop
seed: 7

robot:
  urdf: panda
  locked_joints: {panda_finger_joint1: 0.0, panda_finger_joint2: 0.0}
  interaction_frame: panda_hand_tcp
  nominal:
    perturbation: {random: 0.2}

controller:
  R: 15.0
  convention: compliant
  # ours: each PIM stretch lasts 1-2.7 s between pushes, so PIM and AIM get a faster sliding
  # surface (k = 4) and integral (l3 = 30, l4 = 40) than the paper's Section 4 (2, 8, 4), whose
  # segments last 7 s: the task is caught again in about 0.5 s after each release
  # ours: l2 = 10 damps that integral: zeta = (l2/2) sqrt(g/l4) = 0.75 at the smallest input
  # gain g = (M^-1 M0)_jj = 0.907 the run visits (panda_joint4; the paper's l2 = 5 gave 0.38)
  aim: {k: 4.0, l2: 10.0, l3: 30.0, l4: 40.0, M_d: 1.0, B_d: 8.0, K_d: 16.0, handover: integral}
  pim: {k: 4.0, l2: 10.0, l3: 30.0, l4: 40.0}
  # ours: the shove forces the stop 68 ms after AIM was entered, with the wrist accelerating at
  # 4 rad/s^2: AIM takes the task's integral over (so the stop gets a learned one), and the
  # stop's transition ends within 50 ms (ϕ would carry AIM's yield for 0.4 s); the stop's
  # l1 = 6, l2 = 20 (recorded_push's) hold the surge of the damped AIM above to 1.05x
  ssm: {l1: 6.0, l2: 20.0, settle: 0.05}

supervisor:
  type: intention
  engage: 5.0
  release: 2.0
  dwell_engage: 0.1
  dwell_release: 0.3

timeline:
  - mode: pim
    start: 0.0
    end: 24.0
    reference:
      sum:
        - [0.0, -0.3, 0.0, -2.0, 0.0, 1.8, 0.8]
        - sin: {amplitude: 0.15, period: 12.0}
    force:
      file: {path: data/push.csv, time: t, columns: [fx, fy, fz], interpolation: linear}

initial: {q: [0.0, -0.3, 0.0, -2.0, 0.0, 1.8, 0.8]}
