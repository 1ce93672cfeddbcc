"""Your own robot: Talos from its URDF and SRDF (the example-robot-data package), standing on the
stack the built-in humanoid uses, pushed with 60 N for 0.1 s at 1 s.

Run: python examples/talos_balance.py [seconds] [--html talos.html]
"""

import sys

import robots
from wbc.behaviours import Push, run
from wbc.behaviours.stand import Stand

args = sys.argv[1:]
html = args[args.index("--html") + 1] if "--html" in args else None
duration = float(args[0]) if args and not args[0].startswith("-") else 2.5

folder = robots.example_robot_data() / "talos_data"
robot = robots.load(folder / "robots" / "talos_reduced.urdf", srdf=folder / "srdf" / "talos.srdf")
frames = robot.frames  # inferred from the link names; pass robots.load(..., frames=HumanoidFrames(...)) to choose
print(f"{robot}; soles {frames.soles['left'].frame!r} {frames.soles['left'].size[0]:.3f} × "
      f"{frames.soles['left'].size[1]:.3f} m, pelvis {frames.pelvis!r}, torso {frames.torso!r}; "
      f"poses {robot.configuration_names}")

result = run(Stand(robot, duration), pushes=[Push(1.0, (60.0, 0.0, 0.0), 0.1, body=frames.torso)], html=html)
print(f"fell: {result['fell']}; CoM error RMS {1e3 * result['com_rms_m']:.2f} mm, largest {1e3 * result['com_error_max_m']:.2f} mm; "
      f"largest torque step {result['torque_jump_max']:.1f} N·m; {result['warnings_total']} warnings")
if html:
    print(f"recording written to {result['html']}")
