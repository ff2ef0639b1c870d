# The named faults (capermoma_bt.faults.registry reads this file once, into FAULTS), in the order
# `capermoma bench faults` runs them. Each: its name in --faults, a one-line description of what goes
# wrong, the boundary it acts at, what the robot can sense of it (it is never told that a fault is
# active), and its parameters: name, default (its type, float, int or str, is the parameter's), the
# closed range [low, high] a number must lie in (left out: unbounded on that side) and a help line.
# docs/faults.md describes each fault.

- name: detector_miss
  description: "the detector misses objects: each detection is dropped with probability p"
  boundary: "detector output (wraps whichever detector plugin the trial uses)"
  sensed: "fewer detections: frames in which the target is in view but not reported"
  params:
    - {name: p, default: 0.3, low: 0.0, high: 1.0,
       help: "probability that a detection is dropped, per detection and frame"}

- name: detector_false_positive
  description: "the detector reports things that are not there: with probability p a frame gets one extra detection of the target's label, a random box anywhere in the image"
  boundary: "detector output (wraps whichever detector plugin the trial uses)"
  sensed: "detections of the target's label at places where it is not (on walls, floor, other objects)"
  params:
    - {name: p, default: 0.2, low: 0.0, high: 1.0,
       help: "probability that a frame gets a false detection"}
    - {name: size, default: 0.12, low: 0.01, high: 1.0,
       help: "the false box's largest side as a fraction of the image width"}

- name: depth_noise
  description: "the depth camera is noisier: the axial noise is `scale` times the sensor model's, with more pixels dropped"
  boundary: "camera output (the depth image of every frame)"
  sensed: "noisier depth and more invalid (NaN) pixels"
  params:
    - {name: scale, default: 3.0, low: 1.0, high: 20.0,
       help: "factor on the depth noise's standard deviation (1: the sensor model)"}
    - {name: dropout, default: 0.02, low: 0.0, high: 1.0,
       help: "extra fraction of depth pixels dropped (NaN), on top of the model's 1 %"}

- name: frame_drop
  description: "camera frames are lost: each new frame is dropped with probability p (the last delivered one stays the current frame)"
  boundary: "camera output (the frame stream)"
  sensed: "the frame's stamp stops advancing for a while"
  params:
    - {name: p, default: 0.3, low: 0.0, high: 0.95,
       help: "probability that a new frame is dropped"}

- name: frame_delay
  description: "camera frames arrive late: each frame is delivered `delay` simulated seconds after it was taken (with the pose it was taken from)"
  boundary: "camera output (the frame stream)"
  sensed: "frame stamps lag the clock by the delay; the image shows where things were"
  params:
    - {name: delay, default: 0.5, low: 0.0, high: 5.0,
       help: "latency of every frame, simulated seconds (0.5 s: 5 ticks at 10 Hz)"}

- name: grip_friction
  description: "the grasp slips: the finger pads' friction is lowered to `factor` times its value (a wet or greasy object)"
  boundary: "simulator contact model (the finger pads' friction coefficients)"
  sensed: "the object slides or drops between the fingers (the gripper's width and contacts)"
  params:
    - {name: factor, default: 0.15, low: 0.0, high: 1.0,
       help: "factor on the pads' lateral and spinning friction"}

- name: target_nudge
  description: "the target is pushed a few cm once, at a seeded moment while the base drives toward it"
  boundary: "simulator world (the target's pose, moved on its table)"
  sensed: "the target appears somewhere else in the camera images from then on"
  params:
    - {name: dist, default: 0.05, low: 0.0, high: 0.3,
       help: "how far the target is moved, m"}
    - {name: near, default: 0.6, low: 0.0, high: 10.0,
       help: "the push happens while the base is farther than this from the target, m"}
    - {name: far, default: 2.0, low: 0.0, high: 20.0,
       help: "... and nearer than a seeded distance in [near, far], m"}

- name: wheel_slip
  description: "the wheels slip: each base velocity command is achieved only in part (a seeded fraction in [1 - 2 loss, 1], mean 1 - loss, drawn for x-y and rotation apart)"
  boundary: "base actuation (the velocity commands the base carries out)"
  sensed: "the base pose (localisation) advances less than commanded"
  params:
    - {name: loss, default: 0.3, low: 0.0, high: 0.5,
       help: "mean fraction of the commanded motion that is lost"}

- name: planner_fail
  description: "the arm's motion planner fails: its first `calls` calls return no path"
  boundary: "planner call (GraspObject's OMPL path to the pre-grasp configuration)"
  sensed: "the planner reports no path (plan_failed)"
  params:
    - {name: calls, default: 1, low: 0, high: 100,
       help: "how many of the first calls fail"}

- name: skill_raise
  description: "a skill raises: the tick of node `node` raises an exception once (a bug, a driver error)"
  boundary: "skill tick (the node's step())"
  sensed: "the node fails with the exception as its reason"
  params:
    - {name: node, default: "GraspObject",
       help: "the node's name in the tree (or its type ID)"}
    - {name: tick, default: 0, low: 0, high: 100000,
       help: "which of the node's ticks raises, counted from 1 (0: a seeded one of the first 10)"}
