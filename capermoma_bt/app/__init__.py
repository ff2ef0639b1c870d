"""The application layer: the ``capermoma`` command's wiring of the layers below it.

Each ``cli_*`` module adds one command group (``register(subparsers)``) and joins what the command
needs: the framework (tree files, plugins, runner), a robot (the stand-in of
:mod:`capermoma_bt.robot.standin`, or a PyBullet session of :mod:`capermoma_bt.sim`) and the
experiments (trials, campaigns, reports). Nothing below this package imports it: the framework
knows no robot, simulator or experiment (docs/architecture.md, "Layers").

Modules that stand on heavy libraries (the simulator, the trial runner) are named with
:func:`capermoma_bt.lazy_modules.lazy_module`, so that ``capermoma --help`` and the tree commands
import none of them.
"""
