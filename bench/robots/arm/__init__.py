"""A robot from a model file: any serial arm of hinges and slides, as MJCF (or URDF).

:class:`~bench.robots.arm.robot.ArmRobot` turns one model file into a robot of the benchmark.
Two models are built from it and checked against each other when the robot is constructed:

- **the plant** (MuJoCo, :mod:`bench.robots.arm.plant`): the scene file compiled with one ideal
  torque motor per joint and the effects of the arm's keys (:mod:`bench.robots.arm.params`:
  payload, added friction, motor lag) as edits of this model only;
- **the controller model** (Pinocchio): :class:`~dynamics.base_model.BaseParameterModel` of
  the nominal file (no payload, no added friction), built from MuJoCo's compiled model.

The modules, one concept each (import the names from them):

- :mod:`bench.robots.arm.check`: the consistency check of the file (MuJoCo against Pinocchio),
  :class:`~bench.robots.arm.check.ArmModelError`, the controller model of a file;
- :mod:`bench.robots.arm.pinocchio_model`: the controller's Pinocchio model from MuJoCo's
  compiled model;
- :mod:`bench.robots.arm.urdf`: a vendor's URDF made into the file MuJoCo compiles (controlled
  and locked joints, meshes, ROS blocks); :mod:`bench.robots.arm.urdf_tree`: its edits of the
  tree that keep the dynamics (a joint locked, a singular inertia merged);
  :mod:`bench.robots.arm.packages`: ``package://`` resolution;
- :mod:`bench.robots.arm.pose`: the start pose (by joint name, default q = 0 or mid-range);
- :mod:`bench.robots.arm.plant`: the plant's edits of the file and the plant;
- :mod:`bench.robots.arm.params`: the configuration keys of an arm;
- :mod:`bench.robots.arm.excitation`: the desired trajectory (a sum of sinusoids per joint
  with a C² start);
- :mod:`bench.robots.arm.gamma`: the default adaptation gain Γ⁻¹;
- :mod:`bench.robots.arm.robot`: the robot class;
- :mod:`bench.robots.arm.from_file`: :func:`~bench.robots.arm.from_file.arm_robot` (a robot
  from a file alone).

A robot is declared by subclassing ``ArmRobot`` (see :mod:`bench.robots.puma560`) or with
``arm_robot``.
"""
