# A recorded interaction replayed through the controller (issue 8): the human force comes from
# a sensor log (configs/data/push.csv, synthetic, see configs/data/make_push.py) and the mode
# from the human's intention (Fig. 1, Remark 4): AIM while they hold and push the arm, back to
# the task (PIM on its trajectory) when they let go; a shove above R forces and latches the stop.
name: recorded_push
description: paper arm, recorded push, intention supervisor (AIM <-> PIM on the force), latched stop

robot:
  urdf: ../robots/two_link.urdf
  nominal: {urdf: ../robots/two_link_nominal.urdf}
  interaction_frame: tool

controller:
  R: 15.0                 # the shove at 19 s peaks at 20 N
  convention: compliant   # the arm yields with the push
  # ours: each PIM stretch lasts 1-2.7 s between pushes, so PIM and AIM get a faster sliding
  # surface (k = 4) and integral (l3 = 30, l4 = 40) than the paper's Section 4 (2, 8, 4), whose
  # segments last 7 s: after each of the four releases the task error e_p is below 1e-2
  # within 0.6-0.93 s; in the two stretches of 2.4 s and more it is below 1e-3 within 1.2-1.4 s
  # (the others, 1.1-1.5 s long, end at 1.2e-3 to 2.0e-3)
  # ours: l1 = 6, l2 = 20 (the stop's) damp that integral: the loop r' = -g(l2 r + z), z' = l4 r
  # has zeta = (l2/2) sqrt(g/l4) = 0.73 at the smallest input gain g = (M^-1 M0)_jj = 0.216 the
  # run visits (joint 2; the paper's l2 = 5 gave 0.18, and e_im rang for seconds in AIM)
  aim: {k: 4.0, l1: 6.0, l2: 20.0, l3: 30.0, l4: 40.0, M_d: 1.0, B_d: 8.0, K_d: 16.0}
  pim: {k: 4.0, l1: 6.0, l2: 20.0, l3: 30.0, l4: 40.0}
  ssm: {l1: 6.0, l2: 20.0, l3: 30.0, l4: 40.0}  # a stiffer stop: the shove meets the arm accelerating, and
                                                # the nominal model has 0.3-0.5 of its inertia

supervisor:
  type: intention
  engage: 5.0             # AIM when ‖f_h‖ > 5 N for 0.1 s (the human takes hold)
  release: 2.0            # the task again when ‖f_h‖ < 2 N for 0.3 s (they let go)
  dwell_engage: 0.1
  dwell_release: 0.3
  # release_after: 2.0    # a timed release of the latched stop (off by default)

# The task: a slow circle in joint space (AIM's q_d too: the arm returns to it when let go).
timeline:
  - mode: pim
    start: 0.0
    end: 24.0
    reference:
      stack:
        - cos: {offset: 0.6, amplitude: 0.2, period: 12.0}
        - sin: {offset: 0.6, amplitude: 0.2, period: 12.0}
    force:
      file: {path: data/push.csv, time: t, columns: [fx, fy, fz], interpolation: linear}

initial: {q: [0.8, 0.6], v: [0.0, 0.0]}
